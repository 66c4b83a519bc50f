"""Fibre read-outs of the rigid-tendon muscles: fibre length, velocity and force from the musculotendon state.

MuJoCo's muscle acts along the tendon path; OpenSim reports the fibre. With a rigid tendon of slack length
``l_TS`` and the constant-thickness pennation model of Thelen (2003) and OpenSim (``l_M sin(alpha) =
l_opt sin(alpha_opt)``), the fibre follows from the musculotendon length ``L`` and its rate ``dL/dt``::

    x     = L - l_TS                      (fibre projection on the tendon line, m)
    l_M   = sqrt(x^2 + (l_opt sin alpha_opt)^2)
    cos a = x / l_M
    v_M   = (x / l_M) dL/dt               (d l_M / dt, m/s)
    F_M   = F_T / cos a                   (tension along the fibre, N; F_T the tension along the tendon)

``x`` is floored at ``1e-6 * l_opt`` so a slack path (``L < l_TS``, outside the physiological range) gives a
tiny fibre instead of a division by zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk.model.build import MUSCLE_PARAMETERS, MUSCLE_PARAMETERS_PREFIX

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class MuscleParameters:
    """OpenSim parameters of a built model's muscles, one entry per actuator (shape ``(nu,)`` each).

    Attributes:
        names: actuator (= OpenSim muscle) names.
        max_isometric_force: N.
        optimal_fiber_length: m.
        tendon_slack_length: m.
        pennation_angle_at_optimal: rad.
        max_contraction_velocity: optimal fibre lengths per s.
    """

    names: tuple[str, ...]
    max_isometric_force: FloatArray
    optimal_fiber_length: FloatArray
    tendon_slack_length: FloatArray
    pennation_angle_at_optimal: FloatArray
    max_contraction_velocity: FloatArray

    @property
    def fiber_width(self) -> FloatArray:
        """``l_opt sin(alpha_opt)`` (m): the constant height of the pennated fibre."""
        return self.optimal_fiber_length * np.sin(self.pennation_angle_at_optimal)


def muscle_parameters(model: mujoco.MjModel) -> MuscleParameters:
    """Read the ``opensim_muscle_NAME`` numerics that :mod:`musclewalk.model.build` stores per muscle."""
    names = tuple(model.actuator(i).name for i in range(model.nu))
    rows = []
    for n in names:
        key = MUSCLE_PARAMETERS_PREFIX + n
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, key) < 0:
            raise KeyError(f"model has no numeric {key!r}: was it built by musclewalk >= 0.1 (`musclewalk model "
                           "build`)?")
        rows.append(np.asarray(model.numeric(key).data, dtype=np.float64))
    table = np.array(rows).reshape(len(names), len(MUSCLE_PARAMETERS))
    cols = {f: table[:, k].copy() for k, f in enumerate(MUSCLE_PARAMETERS)}
    return MuscleParameters(names=names, **cols)


def fiber_state(params: MuscleParameters, mtu_length: FloatArray, mtu_velocity: FloatArray,
                tendon_force: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Fibre length (m), fibre velocity (m/s, lengthening > 0) and fibre force (N, tension > 0).

    Args:
        params: the muscles' parameters (``nu`` muscles).
        mtu_length: shape ``(..., nu)``, musculotendon path length ``L`` (m).
        mtu_velocity: shape ``(..., nu)``, ``dL/dt`` (m/s).
        tendon_force: shape ``(..., nu)``, tension along the path (N, >= 0; MuJoCo's ``-actuator_force``).

    Returns:
        ``(fiber_length, fiber_velocity, fiber_force)``, each of shape ``(..., nu)``.
    """
    x = np.maximum(np.asarray(mtu_length) - params.tendon_slack_length, 1e-6 * params.optimal_fiber_length)
    w = params.fiber_width
    length = np.sqrt(x * x + w * w)
    cos_a = x / length
    return length, cos_a * np.asarray(mtu_velocity), np.asarray(tendon_force) / cos_a
