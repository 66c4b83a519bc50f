"""Retargeting of an ASF/AMC motion to the gait14dof22musc coordinates: :func:`retarget_gait14dof22musc`.

Method, for a VICON/CMU skeleton (world +Y up; in the rest pose the subject faces +Z with its left side at
+X):

1. *OpenSim axes.* The fixed rotation ``A`` (90 deg about +Y) maps the file's axes onto OpenSim's (X
   forward, Y up, Z right): ``X_os = z``, ``Y_os = y``, ``Z_os = -x``. The walking direction is the root's
   horizontal displacement from the first to the last frame (or the mean pelvis facing direction if it
   moves less than 0.2 m, or the ``walk_direction`` argument); a rotation ``H`` about the vertical turns it
   onto +X. World vectors map as ``W = H @ A``.
2. *Segment frames* (columns: anterior, superior, right, in OpenSim world axes): pelvis ``W @ R_root @ A.T``;
   femur and tibia ``W @ R_bone @ C_bone @ A.T`` (their ASF local frames have -Y down the bone and Z
   forward, so the long axis is the bone itself: the CMU rest pose has the legs spread about 20 deg, which
   shows as hip abduction, as it should); torso ``W @ R_thorax @ A.T`` (upright in the rest pose).
3. *Joint angles*, following the model's joint axes (intrinsic Z-X-Y, as in the MJCF and the OpenSim
   CustomJoints): ``pelvis_tilt, pelvis_list, pelvis_rotation`` = Z-X-Y Euler angles of the pelvis frame;
   ``hip_flexion, hip_adduction, hip_rotation`` = Z-X-Y Euler angles of ``pelvis.T @ femur`` (adduction and
   rotation negated on the left, whose model axes are -X and -Y); ``knee_angle`` = the Z angle of the Z-X-Y
   decomposition of ``femur.T @ tibia`` (negative in flexion, as in the model; for the CMU knee hinge it
   is exactly ``-tibia rx``); ``lumbar_extension`` = the Z angle of ``pelvis.T @ torso``.
4. *Ankle*: the pitch of the foot bone's direction (ankle to toe base) in the tibia's sagittal plane,
   ``atan2(u_y, u_x)`` with ``u`` the direction in the tibia frame, minus the same pitch in the ASF rest
   pose, which is taken as neutral (0 deg; VICON calibrates the rest pose from a static standing trial. For
   CMU 02 the foot bone points 17.5 deg (right) / 15.0 deg (left) below the shank's perpendicular there;
   the model's ankle-to-toe-joint line is 18.7 deg below). Dorsiflexion is positive.
5. *Pelvis translation*: the midpoint of the two hip joint centres (the femurs' proximal ends) plus the
   model's hip-centre-to-pelvis-origin offset ``(0.0707, 0.0661, 0)`` m in the pelvis frame (gait14dof22musc
   femur offsets), in OpenSim world axes. ``pelvis_tx`` and ``pelvis_tz`` start at 0; ``pelvis_ty`` is the
   height above the file's floor (y = 0) and is not rescaled to the model's leg length.

Angles are computed in radians and unwrapped in time; the returned table is in degrees (the .mot
convention). No filtering is applied.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from musclewalk.motion.acclaim._common import FloatArray
from musclewalk.motion.acclaim.amc import AmcMotion
from musclewalk.motion.acclaim.asf import AsfSkeleton
from musclewalk.motion.acclaim.kinematics import Kinematics, forward_kinematics
from musclewalk.motion.data import GAIT14DOF22MUSC_COORDINATES
from musclewalk.motion.mot import MotionTable, to_degrees

__all__ = ["CMU_BONES", "HIP_TO_PELVIS_ORIGIN", "BoneMap", "retarget_gait14dof22musc"]

HIP_TO_PELVIS_ORIGIN: tuple[float, float, float] = (0.0707, 0.0661, 0.0)
"""Pelvis origin relative to the hip-centre midpoint in the pelvis frame (m), from gait14dof22musc."""

_VICON_TO_OPENSIM = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""VICON/CMU world axes (x left, y up, z forward) -> OpenSim axes (X forward, Y up, Z right)."""

_PRODUCER = "musclewalk.motion.asf_amc"
"""The producer named in the .mot header (unchanged by the move to :mod:`musclewalk.motion.acclaim`, so
that regenerated files stay byte-identical)."""


@dataclass(frozen=True)
class BoneMap:
    """Which skeleton bones stand for the model's segments (defaults: the CMU/VICON names).

    ``torso`` may be ``None``: ``lumbar_extension`` is then 0.
    """

    pelvis: str = "root"
    femur_r: str = "rfemur"
    tibia_r: str = "rtibia"
    foot_r: str = "rfoot"
    femur_l: str = "lfemur"
    tibia_l: str = "ltibia"
    foot_l: str = "lfoot"
    torso: str | None = "thorax"


CMU_BONES = BoneMap()
"""The bone names of the CMU/VICON skeletons."""


def _zxy(m: FloatArray) -> FloatArray:
    """Intrinsic Z-X-Y Euler angles (rad) of rotation matrices ``(n, 3, 3)``, unwrapped in time: ``(n, 3)``."""
    e = Rotation.from_matrix(m).as_euler("ZXY")
    return np.unwrap(e, axis=0)


def _heading_rotation(direction_os: FloatArray) -> FloatArray:
    """Rotation about +Y taking the horizontal part of ``direction_os`` (OpenSim axes) onto +X."""
    x, z = float(direction_os[0]), float(direction_os[2])
    th = math.atan2(z, x)
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _sagittal_pitch(frame: FloatArray, vec: FloatArray) -> FloatArray:
    """Angle (rad) of ``vec`` (``(n, 3)``) above the X axis of ``frame`` (``(n, 3, 3)``) in its X-Y plane."""
    u = np.einsum("nij,ni->nj", frame, vec)  # frame.T @ vec
    return np.arctan2(u[:, 1], u[:, 0])


def _check_bone_map(skeleton: AsfSkeleton, bones: BoneMap) -> None:
    """Every bone named in ``bones`` is in the skeleton (``KeyError`` if not)."""
    for fld in ("pelvis", "femur_r", "tibia_r", "foot_r", "femur_l", "tibia_l", "foot_l", "torso"):
        bn = getattr(bones, fld)
        if bn is not None and bn != "root" and bn not in skeleton.bones:
            raise KeyError(f"bone {bn!r} ({fld}) is not in skeleton {skeleton.path}")


def _check_rest_pose(skeleton: AsfSkeleton, bones: BoneMap) -> None:
    """The retargeting assumes a VICON/CMU rest pose: +Y up, facing +Z, left at +X."""
    rest = forward_kinematics(skeleton, {}, n_frames=1)
    fr = rest.end[0, rest.index(bones.foot_r)] - rest.start[0, rest.index(bones.foot_r)]
    fl = rest.end[0, rest.index(bones.foot_l)] - rest.start[0, rest.index(bones.foot_l)]
    hip_r = rest.start[0, rest.index(bones.femur_r)]
    hip_l = rest.start[0, rest.index(bones.femur_l)]
    knee = rest.end[0, rest.index(bones.femur_r)]
    ok = fr[2] > abs(fr[0]) and fl[2] > abs(fl[0]) and hip_l[0] > hip_r[0] and knee[1] < hip_r[1]
    if not ok:
        raise ValueError(
            f"{skeleton.path}: the rest pose does not face +Z with +Y up and the left side at +X "
            "(VICON/CMU convention); retargeting needs that convention"
        )


def _world_rotation(kin: Kinematics, pelvis: str, walk_direction: ArrayLike | None) -> FloatArray:
    """``W = H @ A``: file world axes -> OpenSim axes, turned so that the walking direction is +X.

    The walking direction (file axes) is ``walk_direction``, else the pelvis' horizontal displacement from
    the first to the last frame, or its mean facing direction (+Z) if that is under 0.2 m.
    """
    if walk_direction is not None:
        d = np.asarray(walk_direction, dtype=np.float64).reshape(3)
    else:
        root_pos = kin.position(pelvis)
        d = root_pos[-1] - root_pos[0]
        d[1] = 0.0
        if np.linalg.norm(d) < 0.2:
            forward = kin.rotation[:, kin.index(pelvis)] @ np.array([0.0, 0.0, 1.0])
            d = forward.mean(axis=0)
            d[1] = 0.0
    d_os = _VICON_TO_OPENSIM @ d
    if math.hypot(d_os[0], d_os[2]) == 0:
        raise ValueError("walk_direction has no horizontal component")
    return _heading_rotation(d_os) @ _VICON_TO_OPENSIM


def _ankle_angle(
    kin: Kinematics, rest: Kinematics, W: FloatArray, tibia: FloatArray, tibia_bone: str, foot_bone: str
) -> FloatArray:
    """Ankle dorsiflexion (rad): the foot bone's pitch in the tibia's sagittal plane (``tibia``: the tibia
    frame in OpenSim world axes) minus that pitch in the rest pose."""
    jf = kin.index(foot_bone)
    vec = (W @ (kin.end[:, jf] - kin.start[:, jf]).T).T
    jt = rest.index(tibia_bone)
    rest_tibia = (rest.local_frame[:, jt] @ _VICON_TO_OPENSIM.T)
    rest_vec = rest.end[:, jf] - rest.start[:, jf]
    neutral = _sagittal_pitch(rest_tibia, rest_vec)[0]
    return np.unwrap(_sagittal_pitch(tibia, vec) - neutral)


def _pelvis_origin(kin: Kinematics, bones: BoneMap, W: FloatArray, pelvis: FloatArray,
                   pelvis_offset: ArrayLike) -> FloatArray:
    """Pelvis origin, shape ``(n, 3)``, m, OpenSim world axes: hip-centre midpoint plus ``pelvis_offset`` (m,
    pelvis frame); X and Z start at 0."""
    hips = 0.5 * (kin.start[:, kin.index(bones.femur_r)] + kin.start[:, kin.index(bones.femur_l)])
    origin = (W @ hips.T).T + pelvis @ np.asarray(pelvis_offset, dtype=np.float64)
    origin[:, [0, 2]] -= origin[0, [0, 2]]
    return origin


def _coordinates(
    kin: Kinematics, rest: Kinematics, bones: BoneMap, W: FloatArray, pelvis_offset: ArrayLike
) -> dict[str, FloatArray]:
    """The gait14dof22musc coordinates (rad, m), each shape ``(n,)`` (steps 2-5 of the module docstring)."""

    def seg(bone: str, use_local: bool) -> FloatArray:
        j = kin.index(bone)
        r = kin.local_frame[:, j] if use_local else kin.rotation[:, j]
        return W @ r @ _VICON_TO_OPENSIM.T

    pelvis = seg(bones.pelvis, use_local=False)
    femur = {"r": seg(bones.femur_r, True), "l": seg(bones.femur_l, True)}
    tibia = {"r": seg(bones.tibia_r, True), "l": seg(bones.tibia_l, True)}
    tibia_bone = {"r": bones.tibia_r, "l": bones.tibia_l}
    foot_bone = {"r": bones.foot_r, "l": bones.foot_l}

    q: dict[str, FloatArray] = {}
    e = _zxy(pelvis)
    q["pelvis_tilt"], q["pelvis_list"], q["pelvis_rotation"] = e[:, 0], e[:, 1], e[:, 2]
    for s in ("r", "l"):
        sign = 1.0 if s == "r" else -1.0
        hip = _zxy(np.swapaxes(pelvis, 1, 2) @ femur[s])
        q[f"hip_flexion_{s}"] = hip[:, 0]
        q[f"hip_adduction_{s}"] = sign * hip[:, 1]
        q[f"hip_rotation_{s}"] = sign * hip[:, 2]
        q[f"knee_angle_{s}"] = _zxy(np.swapaxes(femur[s], 1, 2) @ tibia[s])[:, 0]
        q[f"ankle_angle_{s}"] = _ankle_angle(kin, rest, W, tibia[s], tibia_bone[s], foot_bone[s])
    if bones.torso is not None:
        torso = seg(bones.torso, use_local=False)
        q["lumbar_extension"] = _zxy(np.swapaxes(pelvis, 1, 2) @ torso)[:, 0]
    else:
        q["lumbar_extension"] = np.zeros(kin.start.shape[0])
    origin = _pelvis_origin(kin, bones, W, pelvis, pelvis_offset)
    q["pelvis_tx"], q["pelvis_ty"], q["pelvis_tz"] = origin[:, 0], origin[:, 1], origin[:, 2]
    return q


def retarget_gait14dof22musc(
    skeleton: AsfSkeleton,
    motion: AmcMotion,
    *,
    bones: BoneMap = CMU_BONES,
    walk_direction: ArrayLike | None = None,
    pelvis_offset: ArrayLike = HIP_TO_PELVIS_ORIGIN,
    name: str | None = None,
) -> MotionTable:
    """Joint angles of the gait14dof22musc model from an ASF/AMC motion (method: the module docstring of
    :mod:`musclewalk.motion.acclaim.retarget`).

    Args:
        skeleton: the skeleton (VICON/CMU rest pose: +Y up, facing +Z, left side at +X).
        motion: its motion.
        bones: the skeleton's bones for pelvis, femurs, tibias, feet and torso.
        walk_direction: shape ``(3,)``, walking direction in the file's world axes; default: the root's
            horizontal displacement over the motion (the mean pelvis facing direction if under 0.2 m).
        pelvis_offset: shape ``(3,)``, m, pelvis origin relative to the hip-centre midpoint in the pelvis
            frame (OpenSim axes).
        name: the table name (default: the AMC file's stem).

    Returns:
        Table ``("time", *GAIT14DOF22MUSC_COORDINATES)`` in degrees (``inDegrees=yes``) and metres, knee
        flexion negative, time from 0 s at ``motion.fps``.

    Raises:
        KeyError: a bone of ``bones`` is not in the skeleton.
        ValueError: the rest pose does not follow the VICON/CMU axis convention, or ``walk_direction`` has
            no horizontal component.
    """
    _check_bone_map(skeleton, bones)
    _check_rest_pose(skeleton, bones)
    kin = forward_kinematics(skeleton, motion)
    rest = forward_kinematics(skeleton, {}, n_frames=1)
    W = _world_rotation(kin, bones.pelvis, walk_direction)
    q = _coordinates(kin, rest, bones, W, pelvis_offset)

    data = np.column_stack([motion.time, *[q[c] for c in GAIT14DOF22MUSC_COORDINATES]])
    table = MotionTable(
        Path(motion.path).stem if name is None else name,
        ("time", *GAIT14DOF22MUSC_COORDINATES),
        data,
        in_degrees=False,
        header={"version": "1"},
        comments=(
            f"Retargeted by {_PRODUCER} from {Path(motion.path).name} "
            f"with skeleton {Path(skeleton.path).name} at {motion.fps:g} Hz",
            "Units are S.I. units (second, meters, Newtons, ...)",
            "Angles are in degrees.",
        ),
    )
    return to_degrees(table)
