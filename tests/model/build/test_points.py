"""MovingPathPoint planning on a hand-made point that travels on a circle."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from musclewalk.model.build.options import BuildError, BuildOptions
from musclewalk.model.build.points import moving_axes, plan_mover
from musclewalk.model.functions import Constant
from musclewalk.model.osim import MovingPathPoint
from tests.model.build.two_body import coordinate

CENTRE = (0.1, 0.2)
RADIUS = 0.05


def _point(z_fn=None) -> MovingPathPoint:
    """x = 0.1 + 0.05 cos q, y = 0.2 + 0.05 sin q (m) for q in [-1, 1] rad: a circle about (0.1, 0.2)."""
    return MovingPathPoint("p", "shank", (0.0, 0.0, 0.03),
                           x_coordinate="q", x_location=lambda q: CENTRE[0] + RADIUS * np.cos(q),
                           y_coordinate="q", y_location=lambda q: CENTRE[1] + RADIUS * np.sin(q),
                           z_coordinate="q" if z_fn else "", z_location=z_fn)


COORDS = {"q": coordinate("q", rng=(-1.0, 1.0))}


def test_circle_becomes_a_hinge_at_its_centre():
    plan = plan_mover(_point(), COORDS, BuildOptions(mover_armature=2.0))
    assert (plan.name, plan.parent) == ("p", "shank")
    np.testing.assert_allclose(plan.body_pos, [0.1, 0.2, 0.03], atol=1e-9)
    np.testing.assert_allclose(plan.site_pos, [0.05, 0.0, 0.0], atol=1e-9)  # the point at q = 0
    [joint] = plan.joints
    assert joint.name == "p_angle" and joint.type == mujoco.mjtJoint.mjJNT_HINGE
    assert joint.axis == [0.0, 0.0, 1.0]  # e_x cross e_y: a positive angle turns x towards y
    assert joint.armature == pytest.approx(2.0 * RADIUS**2, rel=1e-8)
    [c] = plan.couplings
    assert (c.slide, c.coordinate) == ("p_angle", "q")
    np.testing.assert_allclose(c.polycoef, [0, 1, 0, 0, 0], atol=1e-8)  # the angle is q itself


def test_slides_when_asked():
    plan = plan_mover(_point(), COORDS, BuildOptions(moving_points="slides"))
    assert [(j.name, j.type, j.axis, j.armature) for j in plan.joints] == [
        ("p_x", mujoco.mjtJoint.mjJNT_SLIDE, [1.0, 0.0, 0.0], 1.0),
        ("p_y", mujoco.mjtJoint.mjJNT_SLIDE, [0.0, 1.0, 0.0], 1.0)]
    np.testing.assert_allclose(plan.body_pos, [0.15, 0.2, 0.03])  # the point at q = 0
    assert plan.site_pos == [0.0, 0.0, 0.0]
    # over the symmetric range x - x(0) = 0.05 (cos q - 1) is even in q and y - y(0) = 0.05 sin q is odd
    px, py = plan.couplings[0].polycoef, plan.couplings[1].polycoef
    np.testing.assert_allclose(px[[1, 3]], 0.0, atol=1e-12)
    np.testing.assert_allclose(py[[2, 4]], 0.0, atol=1e-12)
    q = np.linspace(-1.0, 1.0, 101)
    np.testing.assert_allclose(np.polyval(px[::-1], q), RADIUS * (np.cos(q) - 1.0), atol=5e-5)
    np.testing.assert_allclose(np.polyval(py[::-1], q), RADIUS * np.sin(q), atol=5e-5)

def test_an_axis_that_does_not_move_is_left_out():
    loc, axes = moving_axes(_point(z_fn=Constant(0.07)), COORDS)
    assert [a.name for a in axes] == ["x", "y"]
    np.testing.assert_allclose(loc, [0.15, 0.2, 0.07])


def test_pivot_residual_moves_the_path():
    """A residual of +0.01 m along x (for coordinate q) shifts the fitted circle's centre by as much."""
    residual = ("q", lambda q: np.array([0.01, 0.0, 0.0]))
    plan = plan_mover(_point(), COORDS, BuildOptions(), residual)
    np.testing.assert_allclose(plan.body_pos, [0.11, 0.2, 0.03], atol=1e-9)


def test_unknown_moving_points_option():
    with pytest.raises(BuildError, match="moving_points must be hinge or slides"):
        plan_mover(_point(), COORDS, BuildOptions(moving_points="rails"))
