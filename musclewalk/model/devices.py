"""Exoskeleton devices worn on the gait14dof22musc model: joint-torque sources with torque limits and cuffs.

An :class:`ExoDevice` is a set of bilateral joint actuators (hip flexion, knee, ankle: the OpenSim coordinate
each one drives, and its peak torque) and the mass its cuffs and drives add to the body segments. Two parts:

- **Mass** (:func:`add_cuffs`, a spec edit before compiling): one welded child body ``exo_cuff_<segment>``
  per worn segment, at that segment's centre of mass, with the added mass and the inertia of a thin-walled
  cylinder (radius 0.07 m, length 0.15 m) about the segment's long (y) axis. It shows in the model's mass and
  in the whole-body centre of mass the observation reports; it has no geometry (no contacts, no render).
- **Torque**: an ideal joint-torque source per coordinate, applied as a generalised force on the coordinate's
  degree of freedom (equal and opposite on the two segments the joint links, as a motor at the joint does),
  clipped to ``[-peak_torque, peak_torque]`` N m, and optionally rate-limited (``rate_limit`` N m/s, the
  drive's slew rate). :class:`musclewalk.envs.exo.ExoWalkEnv` applies it through
  :meth:`musclewalk.envs.physics.WalkPhysics.external` (musclewalk's steppers own ``qfrc_applied``).

Defaults are near commercial and research devices: 60 N m at hip and knee (e.g. hip-knee exoskeletons for gait
rehabilitation, Ekso / ReWalk class: 40-100 N m), 50 N m at the ankle (tethered ankle exoskeleton emulators
reach 120 N m; portable ankle exos about 30-60 N m); cuffs of 0.5-1.0 kg per segment and 2.5 kg of drives and
battery at the pelvis.

The devices (:data:`DEVICES`; ``musclewalk model info --device NAME`` lists one): ``hip``, ``ankle``,
``hip_knee``, ``hip_knee_ankle``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

#: The thin-walled cylinder of a cuff (m): radius and length along the segment.
CUFF_RADIUS, CUFF_LENGTH = 0.07, 0.15


@dataclass(frozen=True)
class ExoDevice:
    """A bilateral exoskeleton.

    Attributes:
        name: device name.
        description: what it is.
        joints: ``(coordinate, peak_torque)`` pairs: the OpenSim coordinate each actuator drives and its torque
            limit (N m, > 0), in action order.
        cuffs: ``(segment, mass)`` pairs: the body each cuff or drive is worn on and its mass (kg, >= 0).
        rate_limit: the drives' torque slew rate (N m/s), or None for none.
    """

    name: str
    description: str
    joints: tuple[tuple[str, float], ...]
    cuffs: tuple[tuple[str, float], ...] = ()
    rate_limit: float | None = None

    def __post_init__(self) -> None:
        if not self.joints:
            raise ValueError(f"device {self.name!r} drives no joint")
        for c, t in self.joints:
            if not (math.isfinite(t) and t > 0):
                raise ValueError(f"device {self.name!r}: peak torque of {c!r} must be > 0 N m, got {t!r}")
        for b, mass in self.cuffs:
            if not (math.isfinite(mass) and mass >= 0):
                raise ValueError(f"device {self.name!r}: cuff mass on {b!r} must be >= 0 kg, got {mass!r}")
        if self.rate_limit is not None and not (math.isfinite(self.rate_limit) and self.rate_limit > 0):
            raise ValueError(f"device {self.name!r}: rate_limit must be > 0 N m/s or None, got {self.rate_limit!r}")

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(c for c, _ in self.joints)

    @property
    def peak_torque(self) -> NDArray[np.float64]:
        """Torque limits (N m), shape ``(n_joints,)``, action order."""
        return np.array([t for _, t in self.joints], dtype=np.float64)

    @property
    def added_mass(self) -> float:
        """Total mass of cuffs and drives (kg)."""
        return float(sum(m for _, m in self.cuffs))

    def to_dict(self) -> dict[str, object]:
        return {"name": self.name, "description": self.description,
                "joints": [{"coordinate": c, "peak_torque_N_m": t} for c, t in self.joints],
                "cuffs": [{"segment": b, "mass_kg": m} for b, m in self.cuffs], "added_mass_kg": self.added_mass,
                "rate_limit_N_m_per_s": self.rate_limit}


def _bilateral(*pairs: tuple[str, float]) -> tuple[tuple[str, float], ...]:
    return tuple((f"{n}_{s}", v) for s in ("r", "l") for n, v in pairs)


#: The devices (module docstring).
DEVICES: dict[str, ExoDevice] = {
    "hip": ExoDevice("hip", "bilateral hip flexion-extension exoskeleton, 60 N m, drives at the waist",
                     _bilateral(("hip_flexion", 60.0)), (("pelvis", 2.5), *_bilateral(("femur", 0.5))),
                     rate_limit=2000.0),
    "ankle": ExoDevice("ankle", "bilateral ankle plantar-/dorsiflexion exoskeleton, 50 N m",
                       _bilateral(("ankle_angle", 50.0)), _bilateral(("tibia", 1.0), ("calcn", 0.3)),
                       rate_limit=2000.0),
    "hip_knee": ExoDevice("hip_knee", "bilateral hip and knee exoskeleton, 60 N m each",
                          _bilateral(("hip_flexion", 60.0), ("knee_angle", 60.0)),
                          (("pelvis", 2.5), *_bilateral(("femur", 1.0), ("tibia", 0.5))), rate_limit=2000.0),
    "hip_knee_ankle": ExoDevice("hip_knee_ankle", "bilateral hip, knee and ankle exoskeleton, 60 / 60 / 50 N m",
                                _bilateral(("hip_flexion", 60.0), ("knee_angle", 60.0), ("ankle_angle", 50.0)),
                                (("pelvis", 2.5), *_bilateral(("femur", 1.0), ("tibia", 1.0), ("calcn", 0.3))),
                                rate_limit=2000.0),
}


def load_device(name: str) -> ExoDevice:
    """A device of :data:`DEVICES` by name (ValueError listing them otherwise)."""
    if name not in DEVICES:
        raise ValueError(f"unknown device {name!r}; devices: {', '.join(DEVICES)}")
    return DEVICES[name]


def cuff_inertia(mass: float) -> tuple[float, float, float]:
    """Principal inertia (kg m^2) of a thin-walled cylinder of ``mass`` (kg), :data:`CUFF_RADIUS` and
    :data:`CUFF_LENGTH`, its axis along y: ``(I_x, I_y, I_z) = (m (r^2/2 + L^2/12), m r^2, m (r^2/2 + L^2/12))``."""
    r2, l2 = CUFF_RADIUS ** 2, CUFF_LENGTH ** 2
    side = mass * (r2 / 2.0 + l2 / 12.0)
    return side, mass * r2, side


def add_cuffs(spec: mujoco.MjSpec, device: ExoDevice) -> mujoco.MjSpec:
    """Add ``device``'s cuffs to ``spec`` in place (module docstring); returns ``spec``.

    Raises:
        ValueError: a worn segment is not a body of the model.
    """
    bodies = {b.name: b for b in spec.bodies}
    for segment, mass in device.cuffs:
        if segment not in bodies:
            raise ValueError(f"device {device.name!r}: segment {segment!r} is not a body of the model")
        if mass == 0:
            continue
        parent = bodies[segment]
        cuff = parent.add_body(name=f"exo_cuff_{segment}", pos=list(parent.ipos))
        cuff.explicitinertial = True
        cuff.mass = mass
        cuff.inertia = list(cuff_inertia(mass))
    return spec


def device_dofs(model: mujoco.MjModel, device: ExoDevice) -> NDArray[np.intp]:
    """The degree-of-freedom address of each of ``device``'s coordinates in ``model``, shape ``(n_joints,)``.

    Raises:
        ValueError: a coordinate is not a joint of the model, or one the model locks.
    """
    out = []
    for c in device.coordinates:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, c)
        if jid < 0:
            raise ValueError(f"device {device.name!r}: coordinate {c!r} is not a joint of the model")
        out.append(int(model.jnt_dofadr[jid]))
    return np.array(out, dtype=np.intp)


def rate_limited(previous: NDArray[np.float64], command: NDArray[np.float64], max_step: float | None
                 ) -> NDArray[np.float64]:
    """``command`` moved towards from ``previous`` by at most ``max_step`` per entry (N m; None: ``command``)."""
    if max_step is None:
        return command
    return previous + np.clip(command - previous, -max_step, max_step)
