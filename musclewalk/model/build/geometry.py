"""Frames and rotations, on MuJoCo's quaternion helpers (``mju_*``; quaternions are (w, x, y, z)).

Angles in rad, vectors in m (or unit axes). These are MuJoCo's own routines, so a frame computed here is the
frame MuJoCo computes from the written MJCF, bit for bit; the tests check them against
:class:`scipy.spatial.transform.Rotation`.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

IDENTITY_QUAT: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


def axis_angle_quat(axis: ArrayLike, angle: float) -> FloatArray:
    """Quaternion of a rotation by ``angle`` (rad) about the unit vector ``axis``."""
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, dtype=float), angle)
    return q


def quat_mul(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """The product ``a * b``: rotate by ``b`` first in ``a``'s frame (body-fixed composition)."""
    q = np.zeros(4)
    mujoco.mju_mulQuat(q, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return q


def quat_conjugate(q: ArrayLike) -> FloatArray:
    """The conjugate (the inverse of a unit quaternion): (w, -x, -y, -z)."""
    out = np.zeros(4)
    mujoco.mju_negQuat(out, np.asarray(q, dtype=float))
    return out


def quat_rotate(q: ArrayLike, v: ArrayLike) -> FloatArray:
    """``v`` rotated by the unit quaternion ``q``."""
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, dtype=float), np.asarray(q, dtype=float))
    return out


def euler_xyz_body_fixed_quat(angles: tuple[float, float, float]) -> FloatArray:
    """Quaternion (w, x, y, z) of OpenSim's XYZ body-fixed Euler angles (rad): about x, then the new y, then
    the new z (MuJoCo's intrinsic ``"xyz"``; ``Rotation.from_euler("XYZ", ...)`` in scipy, where upper case is
    intrinsic)."""
    q = np.zeros(4)
    mujoco.mju_euler2Quat(q, np.asarray(angles, dtype=float), "xyz")
    return q


def rotation_matrix(axis: ArrayLike, angle: float) -> FloatArray:
    """The 3x3 matrix of a rotation by ``angle`` (rad) about the unit vector ``axis``."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, axis_angle_quat(axis, angle))
    return mat.reshape(3, 3)


def quat_z_to(vec: ArrayLike) -> FloatArray:
    """The minimal rotation that turns the z axis onto the direction of ``vec`` (a plane's normal)."""
    q = np.zeros(4)
    mujoco.mju_quatZ2Vec(q, np.asarray(vec, dtype=float))
    return q
