"""CustomJoint planning on hand-made joints: folded rotations, hinges, slides, couplings, pivots."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from musclewalk.model.build.joints import (
    coordinate_armature,
    fit_hinge_pivot,
    fold_rotations,
    in_body_frame,
    pivot_range,
    plan_translations,
)
from musclewalk.model.build.options import BuildError, BuildOptions
from musclewalk.model.functions import Constant, LinearFunction
from tests.model.build.two_body import IDENTITY, X, Y, Z, axis, constant_translations, coordinate, custom_joint


def _coords(*cs):
    return {c.name: c for c in cs}


def test_locked_leading_rotation_is_folded_and_the_free_one_hinged(tiny):
    hip_j = tiny.joints[0]
    rot = fold_rotations(hip_j, {c.name: c for c in tiny.coordinates})
    np.testing.assert_allclose(rot.fold, [math.cos(0.05), math.sin(0.05), 0, 0], atol=1e-15)
    assert [(h.name, tuple(h.axis)) for h in rot.hinges] == [("hip", Z)]
    assert rot.locked == {"hip_adduction": 0.1}


def test_constant_leading_rotation_is_folded():
    q = coordinate("q")
    j = custom_joint("j", "ground", "b", (0, 0, 0), (0, 0, 0), (q,),
                     (axis("rotation1", Z, Constant(math.pi / 2)), axis("rotation2", X, IDENTITY, "q"),
                      axis("rotation3", Y, Constant(0.0)), *constant_translations()))
    rot = fold_rotations(j, _coords(q))
    np.testing.assert_allclose(rot.fold, [math.sqrt(0.5), 0, 0, math.sqrt(0.5)], atol=1e-15)
    assert [h.name for h in rot.hinges] == ["q"] and rot.locked == {}
    # a joint-frame x axis is the body frame's -y once the quarter turn about z is undone
    np.testing.assert_allclose(in_body_frame(rot.fold, np.array(X)), [0, -1, 0], atol=1e-15)


@pytest.mark.parametrize("second, message", [
    (axis("rotation2", Z, Constant(0.3)), "constant rotation after a free one"),
    (axis("rotation2", Z, IDENTITY, "locked"), "locked coordinate 'locked' at a non-zero value"),
    (axis("rotation2", Z, LinearFunction(2.0, 0.0), "r"), "must be the coordinate itself"),
])
def test_rotations_that_cannot_be_represented(second, message):
    cs = _coords(coordinate("q"), coordinate("locked", default=0.2, locked=True), coordinate("r"))
    j = custom_joint("j", "ground", "b", (0, 0, 0), (0, 0, 0), tuple(cs.values()),
                     (axis("rotation1", X, IDENTITY, "q"), second, axis("rotation3", Y, Constant(0.0))))
    with pytest.raises(BuildError, match=message):
        fold_rotations(j, cs)


def _translating_joint():
    """Hinge q about z; translation1 constant 0.1 m along x; translation2 the translational coordinate ty
    (default 0.9 m) along y; translation3 0.5 q along z."""
    q = coordinate("q", rng=(-1.0, 1.0))
    ty = coordinate("ty", default=0.9, rng=(0.0, 2.0), clamped=True, motion_type="translational")
    j = custom_joint("j", "ground", "b", (0, 0, 0), (0, 0, 0), (q, ty),
                     (axis("rotation1", Z, IDENTITY, "q"), axis("translation1", X, Constant(0.1)),
                      axis("translation2", Y, IDENTITY, "ty"), axis("translation3", Z, LinearFunction(0.5, 0.0), "q")))
    return j, _coords(q, ty)


def test_translations_with_slides():
    j, cs = _translating_joint()
    rot = fold_rotations(j, cs)
    tr = plan_translations(j, rot.hinges, cs, BuildOptions(coupled_translations="slides"))
    np.testing.assert_allclose(tr.offset, [0.1, 0.9, 0.0])
    assert [(s.name, tuple(s.axis), s.ref) for s in tr.slides] == [("ty", Y, 0.9), ("q_translation3", Z, 0.0)]
    assert [(c.slide, c.coordinate) for c in tr.couplings] == [("q_translation3", "q")]
    np.testing.assert_allclose(tr.couplings[0].polycoef, [0, 0.5, 0, 0, 0], atol=1e-12)
    assert tr.pivoted == []


def test_translations_of_the_only_hinge_go_to_the_pivot():
    j, cs = _translating_joint()
    rot = fold_rotations(j, cs)
    tr = plan_translations(j, rot.hinges, cs, BuildOptions())
    assert [s.name for s in tr.slides] == ["ty"] and tr.couplings == []
    assert len(tr.pivoted) == 1 and tuple(tr.pivoted[0][0]) == Z


def test_unknown_coupled_translations_option():
    j, cs = _translating_joint()
    with pytest.raises(BuildError, match="coupled_translations must be pivot or slides"):
        plan_translations(j, [], cs, BuildOptions(coupled_translations="springs"))


def test_hinge_pivot_of_a_body_turning_about_a_point():
    """Translations (I - R_z(q)) p with p = (0.02, -0.4, 0): the pivot is p, and points need no correction."""
    p = np.array([0.02, -0.4, 0.0])
    q = coordinate("knee_angle_x", rng=(-2.0, 0.2))
    j = custom_joint("j", "ground", "b", (0, 0, 0), (0, 0, 0), (q,),
                     (axis("rotation1", Z, IDENTITY, "knee_angle_x"),
                      axis("translation1", X, lambda t: p[0] - (np.cos(t) * p[0] - np.sin(t) * p[1]), "knee_angle_x"),
                      axis("translation2", Y, lambda t: p[1] - (np.sin(t) * p[0] + np.cos(t) * p[1]),
                           "knee_angle_x")))
    cs = _coords(q)
    rot = fold_rotations(j, cs)
    options = BuildOptions(pivot_range_deg=(("knee_angle", -90.0, 0.0),))
    tr = plan_translations(j, rot.hinges, cs, options)
    pivot = fit_hinge_pivot(rot.hinges[0], tr.pivoted, rot.fold, options)
    np.testing.assert_allclose(pivot.position, p, atol=1e-12)
    assert pivot.error < 1e-12
    np.testing.assert_allclose(pivot.residual(-0.7), 0.0, atol=1e-12)


def test_pivot_range_and_armature_by_prefix():
    knee = coordinate("knee_angle_r", rng=(-2.0943951, 0.17453293))
    assert pivot_range(knee, BuildOptions()) == pytest.approx((-math.pi / 2, 0.0))
    assert pivot_range(dataclasses.replace(knee, name="hip"), BuildOptions()) == knee.range
    options = BuildOptions(coordinate_armature=(("ankle", 0.001), ("ankle_angle", 0.002)))
    assert coordinate_armature("ankle_angle_r", options) == 0.002  # the last matching prefix
    assert coordinate_armature("knee_angle_r", options) is None
