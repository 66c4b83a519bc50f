"""A training aid for 3-D walking: virtual frontal-plane assistance that fades out (a curriculum).

A controller tuned on the planar model walks the 3-D model once its frontal plane is held, and falls within
1-3 s when it is not. Yu, Turk & Liu ("Learning symmetric and low-energy locomotion", ACM TOG 2018) train 3-D
walking with a virtual assistant whose help is lowered step by step; ``WalkConfig.frontal_assist`` is that
assistant's strength. Each control step it applies generalised forces (spring-dampers, scaled by
``frontal_assist``) on

- ``pelvis_list`` toward 0 and ``pelvis_rotation`` toward its value at the reset (external torques on the
  pelvis: a hand that keeps it level and on heading),
- ``pelvis_tz`` against its speed (damping only: lateral drift is slowed, not undone),
- ``hip_adduction_r`` / ``hip_adduction_l`` toward 0 (joint torques),

with the gains of :data:`FRONTAL_ASSIST_GAINS` at ``frontal_assist = 1`` (held nearly planar). It is off (0) in
every registered environment; what is tuned with it must be tuned again at 0 before it counts as walking.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: The coordinate pulled toward its value at the reset (the heading); the others are pulled toward 0.
HEADING = "pelvis_rotation"

#: Coordinate: (stiffness, damping) at ``frontal_assist = 1`` (N m/rad and N m s/rad; pelvis_tz: N/m, N s/m).
#: The list stiffness is twice the model's gravitational toppling stiffness (m g h = 75 kg 9.81 m/s^2 1 m).
FRONTAL_ASSIST_GAINS: dict[str, tuple[float, float]] = {
    "pelvis_list": (1500.0, 150.0),
    "pelvis_rotation": (300.0, 30.0),
    "pelvis_tz": (0.0, 300.0),
    "hip_adduction_r": (500.0, 20.0),
    "hip_adduction_l": (500.0, 20.0),
}


def assist_targets(names: tuple[str, ...], q0: FloatArray) -> FloatArray:
    """Where each assisted coordinate is pulled (rad, m), shape ``(k,)``: :data:`HEADING` to its value ``q0`` at
    the reset, every other to 0. ``names`` and ``q0`` (the coordinates' values at the reset) in the same order."""
    return np.where(np.array([n == HEADING for n in names]), q0, 0.0)


def assist_forces(q: FloatArray, qd: FloatArray, target: FloatArray, stiffness: FloatArray, damping: FloatArray,
                  scale: float) -> FloatArray:
    """``-scale (stiffness (q - target) + damping qd)``: the assistance on each assisted coordinate (pure).

    Args:
        q, qd: the assisted coordinates' values and speeds (rad, rad/s; m, m/s), shape ``(k,)``.
        target: where each is pulled (rad, m), shape ``(k,)``.
        stiffness, damping: gains at scale 1 (:data:`FRONTAL_ASSIST_GAINS`), shape ``(k,)``.
        scale: ``frontal_assist`` (>= 0).

    Returns:
        Generalised forces (N m, N), shape ``(k,)``.
    """
    return -scale * (stiffness * (q - target) + damping * qd)
