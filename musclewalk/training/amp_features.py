"""The AMP feature map phi(s): a compact, heading-invariant description of the walking state.

The discriminator of :mod:`musclewalk.training.amp` sees transitions ``(phi(s), phi(s'))``. ``phi`` is computed
from MuJoCo state (``model``, ``data``), by the same code for policy states (the env's ``physics.data`` after a
step) and for reference states (a scratch ``MjData`` posed at the reference cycle), so both sides agree by
construction. Features, in order (``AMPFeatureMap.names``; entries for coordinates the model locks are left
out, e.g. the planar model has no list / rotation / adduction / lateral entries):

====================  ======  ==================================================================================
name                  units   content
====================  ======  ==================================================================================
pelvis_height         m       height of the pelvis origin above the ground (``xpos`` y)
pelvis_tilt/list/rot  rad     pelvis orientation coordinates (``pelvis_tilt``, ``pelvis_list``, ``pelvis_rotation``)
pelvis_v_fwd/up/lat   m/s     pelvis linear velocity (``pelvis_tx/ty/tz`` speeds) in the heading frame
*_speed (pelvis)      rad/s   speeds of the pelvis orientation coordinates
hip/knee/ankle        rad     ``hip_flexion``, ``hip_adduction``, ``knee_angle``, ``ankle_angle`` (right, left)
hip/knee/ankle speed  rad/s   their speeds
calcn_{r,l}.fwd/up/lat m      calcn origin minus pelvis origin, in the heading frame
====================  ======  ==================================================================================

The heading frame is the ground frame (Y up, X forward, Z right) turned about Y by the pelvis heading
``theta = atan2(-R[2, 0], R[0, 0])`` (the pelvis x axis projected on the ground), so walking in another
direction gives the same velocity and foot features.

Reference pelvis height: the reference's ``pelvis_ty`` comes from the recording's lab frame, where the model's
foot contact spheres float 2.5-3.6 cm above the ground. :func:`reference_features` removes one constant offset,
the cycle mean of the lowest contact sphere's clearance, so the reference keeps the recording's vertical
pelvis motion and its feet touch the ground on average, as in the env (whose resets put the lowest sphere on
the ground).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from musclewalk.model.kinematics import apply_couplings
from musclewalk.model.simulate import contact_geoms
from musclewalk.motion.reference import ReferenceMotion

FloatArray = NDArray[np.float64]

#: Pelvis orientation coordinates of the feature map (kept when the model has the joint).
PELVIS_ROTATIONS: tuple[str, ...] = ("pelvis_tilt", "pelvis_list", "pelvis_rotation")
#: Joint coordinates of the feature map (kept when the model has the joint).
JOINT_COORDINATES: tuple[str, ...] = (
    "hip_flexion_r", "hip_adduction_r", "knee_angle_r", "ankle_angle_r",
    "hip_flexion_l", "hip_adduction_l", "knee_angle_l", "ankle_angle_l",
)
#: Bodies whose origins (relative to the pelvis) are features.
FOOT_BODIES: tuple[str, ...] = ("calcn_r", "calcn_l")
_TRANSLATIONS = ("pelvis_tx", "pelvis_ty", "pelvis_tz")


def _has_joint(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0


class AMPFeatureMap:
    """``phi(s)`` for one compiled model (indices resolved once; see the module docstring for the features).

    Args:
        model: a model built by :mod:`musclewalk.model.build` (3-D or planar), e.g. ``env.unwrapped.physics
            .model``. The pelvis must have slide joints ``pelvis_tx``/``pelvis_ty`` (``pelvis_tz`` optional).

    Attributes:
        names: feature names, length ``n_features``.
        lateral: whether the model moves sideways (has ``pelvis_tz``); without it lateral entries are dropped.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        for n in ("pelvis_tx", "pelvis_ty"):
            if not _has_joint(model, n):
                raise ValueError(f"model has no {n!r} joint: not a musclewalk walking model")
        self.lateral = _has_joint(model, "pelvis_tz")
        self.rotations = tuple(c for c in PELVIS_ROTATIONS if _has_joint(model, c))
        self.joints = tuple(c for c in JOINT_COORDINATES if _has_joint(model, c))
        coords = self.rotations + self.joints
        self._qadr = np.array([model.joint(c).qposadr[0] for c in coords], dtype=np.intp)
        self._dadr = np.array([model.joint(c).dofadr[0] for c in coords], dtype=np.intp)
        nr = len(self.rotations)
        self._n_rot = nr
        self._vel_dof = np.array([model.joint(c).dofadr[0] if _has_joint(model, c) else -1 for c in _TRANSLATIONS],
                                 dtype=np.intp)
        self._pelvis = int(model.body("pelvis").id)
        self._feet = np.array([model.body(b).id for b in FOOT_BODIES], dtype=np.intp)
        self._axes = np.array([0, 1, 2] if self.lateral else [0, 1], dtype=np.intp)
        axes = ("fwd", "up", "lat")[: len(self._axes)]
        self.names: tuple[str, ...] = (
            ("pelvis_height",) + self.rotations + tuple(f"pelvis_v_{a}" for a in axes)
            + tuple(f"{c}_speed" for c in self.rotations) + self.joints + tuple(f"{c}_speed" for c in self.joints)
            + tuple(f"{b}.{a}" for b in FOOT_BODIES for a in axes)
        )

    @property
    def n_features(self) -> int:
        return len(self.names)

    def __call__(self, data: mujoco.MjData) -> FloatArray:
        """``phi`` of the state in ``data``, shape ``(n_features,)``, float64 (units in the module docstring).

        ``data`` must have its position stage computed (``xpos``, ``xmat`` belong to ``qpos``: after
        ``mj_kinematics``/``mj_forward``, or a :class:`~musclewalk.envs.physics.WalkPhysics` step).
        """
        q, qd = data.qpos, data.qvel
        R = data.xmat[self._pelvis]  # row-major 3x3
        theta = np.arctan2(-R[6], R[0])
        c, s = np.cos(theta), np.sin(theta)
        v = np.array([qd[i] if i >= 0 else 0.0 for i in self._vel_dof])
        origin = data.xpos[self._pelvis]
        feet = data.xpos[self._feet] - origin  # (2, 3), ground axes
        v_loc = np.array([c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]])
        f_loc = np.stack([c * feet[:, 0] - s * feet[:, 2], feet[:, 1], s * feet[:, 0] + c * feet[:, 2]], axis=1)
        nr = self._n_rot
        angles, speeds = q[self._qadr], qd[self._dadr]
        return np.concatenate([
            [origin[1]], angles[:nr], v_loc[self._axes], speeds[:nr], angles[nr:], speeds[nr:],
            f_loc[:, self._axes].ravel(),
        ])


def amp_features(model: mujoco.MjModel, data: mujoco.MjData, feature_map: AMPFeatureMap | None = None
                 ) -> FloatArray:
    """``phi`` of ``data``'s state, shape ``(n_features,)`` (builds an :class:`AMPFeatureMap` unless given)."""
    fm = feature_map if feature_map is not None else AMPFeatureMap(model)
    return fm(data)


def amp_features_from_physics(physics: Any, feature_map: AMPFeatureMap | None = None) -> FloatArray:
    """``phi`` of a :class:`~musclewalk.envs.physics.WalkPhysics`' current state (``env.unwrapped.physics``),
    shape ``(n_features,)``. Pass ``feature_map`` (built once for ``physics.model``) in a loop."""
    return amp_features(physics.model, physics.data, feature_map)


def _free_reference_columns(reference: ReferenceMotion, model: mujoco.MjModel) -> list[tuple[int, int, int]]:
    """(reference column, qpos address, dof address) of every reference coordinate that is a joint of ``model``."""
    out = []
    for k, name in enumerate(reference.coordinate_names):
        if _has_joint(model, name):
            j = model.joint(name)
            out.append((k, int(j.qposadr[0]), int(j.dofadr[0])))
    return out


def reference_features(reference: ReferenceMotion, phases: ArrayLike, model: mujoco.MjModel,
                       feature_map: AMPFeatureMap | None = None, *, ground_offset: bool = True) -> FloatArray:
    """``phi`` of the reference mean cycle at ``phases``.

    Each phase's positions and velocities (:meth:`ReferenceMotion.sample`, ``cumulative=False``) are written
    into a scratch ``MjData`` of ``model`` (coordinates the model lacks are ignored, coupled slides made
    consistent), the position stage is run (``mj_kinematics``) and the feature map applied.

    Args:
        reference: the reference motion (gait14dof22musc coordinates).
        phases: shape ``(n,)``, gait phase in cycles (wrapped; phase 0 and 1 give equal features).
        model: the env's model (``env.unwrapped.physics.model``).
        feature_map: an :class:`AMPFeatureMap` of ``model`` (built if None).
        ground_offset: shift ``pelvis_height`` by one constant so the cycle mean of the lowest foot contact
            sphere's clearance is 0 (see the module docstring); False keeps the recording's ``pelvis_ty``.

    Returns:
        shape ``(n, n_features)``, float64.
    """
    fm = feature_map if feature_map is not None else AMPFeatureMap(model)
    ph = np.atleast_1d(np.asarray(phases, dtype=np.float64))
    if ph.ndim != 1:
        raise ValueError(f"phases must be 1-D, got shape {ph.shape}")
    pos, vel = reference.sample(ph)
    cols = _free_reference_columns(reference, model)
    data = mujoco.MjData(model)
    feats = np.empty((ph.size, fm.n_features))
    for i in range(ph.size):
        data.qpos[:] = model.qpos0
        data.qvel[:] = 0.0
        for k, qa, da in cols:
            data.qpos[qa] = pos[i, k]
            data.qvel[da] = vel[i, k]
        apply_couplings(model, data)
        mujoco.mj_kinematics(model, data)
        feats[i] = fm(data)
    if ground_offset:
        feats[:, 0] -= _mean_clearance(reference, model)
    return feats


def _mean_clearance(reference: ReferenceMotion, model: mujoco.MjModel, n: int = 100) -> float:
    """Cycle mean (``n`` phases) of the lowest foot contact sphere's height above the ground (m) with the
    reference's ``pelvis_ty``."""
    spheres = np.array([g for g in contact_geoms(model) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE])
    if spheres.size == 0:
        return 0.0
    pos, _ = reference.sample(np.arange(n) / n)
    cols = _free_reference_columns(reference, model)
    data = mujoco.MjData(model)
    lows = np.empty(n)
    for i in range(n):
        data.qpos[:] = model.qpos0
        for k, qa, _ in cols:
            data.qpos[qa] = pos[i, k]
        apply_couplings(model, data)
        mujoco.mj_kinematics(model, data)
        lows[i] = np.min(data.geom_xpos[spheres, 1] - model.geom_size[spheres, 0])
    return float(lows.mean())


def reference_transitions(reference: ReferenceMotion, dt: float, model: mujoco.MjModel, n: int | None = None,
                          *, feature_map: AMPFeatureMap | None = None, ground_offset: bool = True) -> FloatArray:
    """Reference transitions ``(phi(s), phi(s'))`` for the discriminator, ``dt`` apart.

    Start phases are ``k / n`` (k = 0..n-1, uniform over the cycle); the successor of phase ``p`` is
    ``p + dt / cycle_duration``.

    Args:
        reference: the reference motion.
        dt: s between ``s`` and ``s'``: the env's control step (``env.unwrapped.dt``, 0.01 s).
        model: the env's model.
        n: number of transitions (default: 4 per control step of the cycle, ``4 * ceil(T / dt)``).
        feature_map, ground_offset: as in :func:`reference_features`.

    Returns:
        shape ``(n, 2 * n_features)``, float32: ``[phi(s), phi(s')]`` per row.
    """
    if not dt > 0:
        raise ValueError(f"dt must be > 0 s, got {dt!r}")
    T = reference.cycle_duration
    count = int(n) if n is not None else 4 * int(np.ceil(T / dt))
    if count < 1:
        raise ValueError(f"n must be >= 1, got {n!r}")
    fm = feature_map if feature_map is not None else AMPFeatureMap(model)
    start = np.arange(count) / count
    both = reference_features(reference, np.concatenate([start, start + dt / T]), model, fm,
                              ground_offset=ground_offset)
    return np.concatenate([both[:count], both[count:]], axis=1).astype(np.float32)


def feature_names(model: mujoco.MjModel) -> Sequence[str]:
    """Names of ``phi``'s entries for ``model`` (length ``n_features``)."""
    return AMPFeatureMap(model).names
