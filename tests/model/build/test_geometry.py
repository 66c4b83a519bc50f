"""Frames and rotations: hand-derived quaternions, scipy's Rotation as an independent reference."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from musclewalk.model.build.geometry import (
    axis_angle_quat,
    euler_xyz_body_fixed_quat,
    quat_conjugate,
    quat_mul,
    quat_rotate,
    quat_z_to,
    rotation_matrix,
)

H = math.sqrt(0.5)


def test_euler_quarter_turn_about_z():
    np.testing.assert_allclose(euler_xyz_body_fixed_quat((0.0, 0.0, math.pi / 2)), [H, 0, 0, H], atol=1e-15)


def test_euler_quarter_turns_about_x_then_new_y():
    # (c, s, 0, 0) * (c, 0, s, 0) with c = s = sqrt(1/2): w = c c, x = s c, y = c s, z = s s
    np.testing.assert_allclose(euler_xyz_body_fixed_quat((math.pi / 2, math.pi / 2, 0.0)), [0.5] * 4, atol=1e-15)


def test_euler_is_scipys_intrinsic_sequence():
    rng = np.random.default_rng(0)
    for angles in rng.uniform(-math.pi, math.pi, (50, 3)):
        q = euler_xyz_body_fixed_quat(tuple(angles))
        ref = Rotation.from_euler("XYZ", angles).as_quat()  # scipy: upper case is intrinsic; (x, y, z, w)
        ref = np.array([ref[3], *ref[:3]])
        assert np.allclose(q, ref, atol=1e-12) or np.allclose(q, -ref, atol=1e-12)


def test_euler_equals_the_former_composition_bit_for_bit():
    """mju_euler2Quat("xyz") is the product of the three axis-angle quaternions it replaced, signed zeros too."""
    rng = np.random.default_rng(1)
    cases = [tuple(a) for a in rng.uniform(-4.0, 4.0, (500, 3))]
    cases += [(0.0, 0.0, -math.pi / 2), (-0.0, 0.0, 0.0), (0.0, 0.0, -0.0872665), (math.pi, -math.pi / 2, 0.0)]
    for angles in cases:
        q = np.array([1.0, 0.0, 0.0, 0.0])
        for ax, ang in zip(np.eye(3), angles):
            step = np.zeros(4)
            mujoco.mju_axisAngle2Quat(step, ax, ang)
            out = np.zeros(4)
            mujoco.mju_mulQuat(out, q, step)
            q = out
        got = euler_xyz_body_fixed_quat(angles)
        assert np.array_equal(got, q) and np.array_equal(np.signbit(got), np.signbit(q)), angles


def test_rotation_matrix_quarter_turn_about_z():
    np.testing.assert_allclose(rotation_matrix([0, 0, 1], math.pi / 2), [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
                               atol=1e-15)


def test_rotation_matrix_is_scipy_rotvec():
    rng = np.random.default_rng(2)
    for _ in range(20):
        ax = rng.normal(size=3)
        ax /= np.linalg.norm(ax)
        ang = float(rng.uniform(-3, 3))
        np.testing.assert_allclose(rotation_matrix(ax, ang), Rotation.from_rotvec(ax * ang).as_matrix(), atol=1e-12)


def test_quat_rotate_conjugate_and_product():
    qz = axis_angle_quat([0, 0, 1], math.pi / 2)
    np.testing.assert_allclose(quat_rotate(qz, [1, 0, 0]), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(quat_rotate(quat_conjugate(qz), [0, 1, 0]), [1, 0, 0], atol=1e-15)
    np.testing.assert_array_equal(quat_conjugate([0.5, 0.5, -0.5, 0.0]), [0.5, -0.5, 0.5, -0.0])
    # two quarter turns about z make a half turn
    np.testing.assert_allclose(quat_mul(qz, qz), [0, 0, 0, 1], atol=1e-15)


@pytest.mark.parametrize("normal, expect", [((0.0, 1.0, 0.0), (H, -H, 0.0, 0.0)), ((0.0, 0.0, 1.0), (1, 0, 0, 0))])
def test_quat_z_to(normal, expect):
    q = quat_z_to(normal)
    np.testing.assert_allclose(q, expect, atol=1e-15)
    np.testing.assert_allclose(quat_rotate(q, [0, 0, 1]), normal, atol=1e-15)


def test_opensim_ground_half_space_normal_is_y_up():
    """OpenSim's ground half-space (orientation (0, 0, -pi/2)) has normal -x turned to +y: the plane's quat
    (sqrt(1/2), -sqrt(1/2), 0, 0) as in the committed model."""
    normal = quat_rotate(euler_xyz_body_fixed_quat((0.0, 0.0, -math.pi / 2)), [-1.0, 0.0, 0.0])
    np.testing.assert_allclose(normal, [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(quat_z_to(normal), [H, -H, 0, 0], atol=1e-15)
