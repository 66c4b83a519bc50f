"""ConditionalPathPoint stage: the representation rules, the retraction geometry on hand-made rays, the score
and choice on hand-made path lengths, and the fit on one muscle against the committed model."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from musclewalk.model.assets import MODELS
from musclewalk.model.build.conditional import (
    choose,
    fit_retraction,
    fit_retractors,
    representation,
    representation_scores,
    retraction,
    retraction_direction,
    scoring_range,
    working_range,
)
from musclewalk.model.build.emit import Emitter
from musclewalk.model.build.options import BuildError, BuildOptions
from musclewalk.model.build.pipeline import conditional_point_choices
from musclewalk.model.osim import ConditionalPathPoint
from tests.model.build.two_body import coordinate

POINT = ConditionalPathPoint("c", "shank", (0.0, 0.0, 0.0), coordinate="knee", range=(-1.0, 0.0))


@pytest.mark.parametrize("mode, default, expect", [
    ("retract", 0.0, "retract"), ("always", 0.0, "always"), ("never", 0.0, "never"), ("auto", 0.0, "retract"),
    ("default_pose", -0.5, "always"), ("default_pose", 0.5, "never")])
def test_representation_rules(mode, default, expect):
    coords = {"knee": coordinate("knee", default=default)}
    assert representation(POINT, mode, {}, coords) == expect
    assert representation(POINT, mode, {"c": "never", "other": "always"}, coords) == "never"  # a decision wins


def test_unknown_representation_rule():
    with pytest.raises(BuildError, match="conditional_points must be"):
        representation(POINT, "sometimes", {}, {})


def test_working_and_scoring_ranges(tiny):
    # HipLimit: limits -0.5 and 0.5 rad, transition 0.05 rad, inside the hip's range (-1, 1)
    assert working_range(tiny, "hip") == pytest.approx((-0.55, 0.55))
    assert working_range(tiny, "knee") == (-2.0, 0.0)  # no limit force: the coordinate's range
    options = BuildOptions(range_of_motion_deg=(("knee", -90.0, 10.0),))
    assert scoring_range(tiny, options, "knee") == pytest.approx((-math.pi / 2, 0.0))
    assert scoring_range(tiny, options, "hip") == pytest.approx((-0.55, 0.55))


def test_retraction_onto_the_line_between_the_neighbours():
    """Neighbours at (-1, 1, 0) and (1, 1, 0) m from the point: the line's closest point is (0, 1, 0), so the
    slide runs along +y and retracts 1 m; neighbours further along the same line give the same direction."""
    rays = [(np.array([-1.0, 1.0, 0.0]), np.array([1.0, 1.0, 0.0])),
            (np.array([-2.0, 0.5, 0.0]), np.array([3.0, 0.5, 0.0]))]
    n = retraction_direction(rays)
    np.testing.assert_allclose(n, [0, 1, 0], atol=1e-12)
    assert retraction(*rays[0], n) == pytest.approx(1.0)
    assert retraction(*rays[1], n) == pytest.approx(0.5)


def test_retraction_stops_at_the_far_neighbour():
    """A segment from (0.5, 1, 0) to (2, 1, 0) never reaches the y axis: its end nearest to it wins."""
    n = np.array([0.0, 1.0, 0.0])
    assert retraction(np.array([0.5, 1.0, 0.0]), np.array([2.0, 1.0, 0.0]), n) == pytest.approx(1.0)


def test_fit_retraction_recovers_a_polynomial():
    qs = np.linspace(-2.0, 0.0, 241)
    target = 0.01 + 0.02 * qs - 0.003 * qs**2
    coef = fit_retraction(qs, qs < -1.0, target, 0.0, 4)
    np.testing.assert_allclose(coef, [0.01, 0.02, -0.003, 0, 0], atol=1e-10)


def test_scores_and_choice_on_hand_made_lengths():
    """OpenSim's length L = 0.3 - 0.02 q: "retract" follows it (0), "always" is 0.01 m off (0.01), "never" has
    the wrong moment arm (0.02 m) and length (mean |0.02 q| = 0.02 over q in [-2, 0]): 0.04."""
    qs = np.linspace(-2.0, 0.0, 2001)
    ref = 0.3 - 0.02 * qs
    lengths = {"opensim": ref, "retract": ref.copy(), "always": ref + 0.01, "never": np.full_like(qs, 0.3)}
    scores = representation_scores(lengths, qs, (-5.0, 5.0))  # switches outside the range: nothing left out
    assert scores == pytest.approx({"retract": 0.0, "always": 0.01, "never": 0.04}, abs=1e-6)
    assert choose({"c": scores}) == {"c": "retract"}
    # ties (to 1e-9 m) go to "retract", then to the first of always / never
    assert choose({"a": {"retract": 0.02, "always": 0.02, "never": 0.01},
                   "b": {"retract": 0.02 + 1e-12, "always": 0.02, "never": 0.03},
                   "c": {"retract": 0.05, "always": 0.02, "never": 0.02}}) == {"a": "never", "b": "retract",
                                                                               "c": "always"}


@pytest.fixture(scope="module")
def committed3d() -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(MODELS["gait14dof22musc"][0]))


def test_retractor_fit_of_semimembranosus_equals_the_committed_model(osim3d, committed3d):
    """The fit on the emitted spec (every conditional point a retractor) gives the committed semimem_r-P2:
    slide axis, body position, coupling polynomial (the file keeps 6 significant digits)."""
    emitter = Emitter(osim3d, BuildOptions(), decisions={})
    emitter.emit()
    spec = emitter.spec
    assert list(spec.joint("semimem_r-P2_retract").axis) == [1.0, 0.0, 0.0]  # a placeholder until fitted
    fit_retractors(spec, osim3d, BuildOptions(), emitter.retractors)
    name = "semimem_r-P2"
    for got, want in [(spec.joint(f"{name}_retract").axis, committed3d.joint(f"{name}_retract").axis),
                      (spec.body(name).pos, committed3d.body(name).pos),
                      (spec.equality(f"{name}_retract_coupling").data[:5],
                       committed3d.equality(f"{name}_retract_coupling").data[:5])]:
        np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=6e-6, atol=1e-12)
    np.testing.assert_allclose(committed3d.joint(f"{name}_retract").axis, [0.111715, -0.992704, -0.0453785])


def test_auto_choices_are_the_committed_representations(osim3d, committed3d):
    """Each conditional point is what the committed model has: a retracting site, a fixed site or none."""
    def committed(p: ConditionalPathPoint) -> str:
        if committed3d.site(p.name) is None:
            return "never"
        return "retract" if committed3d.joint(f"{p.name}_retract") is not None else "always"

    points = [p for m in osim3d.muscles for p in m.path if isinstance(p, ConditionalPathPoint)]
    assert len(points) == 10
    choices = conditional_point_choices(osim3d)
    assert choices == {p.name: committed(p) for p in points}
    assert choices["semimem_r-P2"] == "retract" and choices["rect_fem_r-P2"] == "never"
