"""The Hunt-Crossley law against OpenSim 4.6's own forces (tests/data/opensim_hunt_crossley.csv)."""

import csv
from pathlib import Path

import numpy as np
import pytest

from musclewalk.model.contact_law import depth_for_force, effective_stiffness, hunt_crossley_normal_force

DATA = Path(__file__).resolve().parents[1] / "data" / "opensim_hunt_crossley.csv"


def test_law_matches_opensim_over_depth_and_rate():
    rows = list(csv.DictReader(DATA.open()))
    assert len(rows) == 488 and {r["sphere"] for r in rows} == {"r_heel", "r_toe1"}
    for r in rows:
        want = float(r["normal_force_n"])
        got = hunt_crossley_normal_force(float(r["radius_m"]), float(r["depth_m"]), float(r["penetration_rate_m_s"]),
                                         float(r["stiffness"]), float(r["dissipation_s_m"]))
        assert got == pytest.approx(want, rel=1e-9, abs=1e-9), r


def test_hand_values_and_inverse():
    # 4/3 * (5e5 / 2^1.5) * sqrt(0.05) * 0.01^1.5 = 52.70 N; the damping term at 0.5 m/s multiplies by 1.75
    assert effective_stiffness(5e5) == pytest.approx(5e5 / 2 ** 1.5)
    assert float(hunt_crossley_normal_force(0.05, 0.01)) == pytest.approx(52.705, abs=1e-3)
    assert float(hunt_crossley_normal_force(0.05, 0.01, 0.5)) == pytest.approx(1.75 * 52.705, abs=1e-3)
    assert float(hunt_crossley_normal_force(0.05, -0.001)) == 0.0                # out of contact
    assert float(hunt_crossley_normal_force(0.05, 0.01, -1.0)) == 0.0            # damping would pull: clipped
    d = np.array([0.002, 0.01, 0.03])
    np.testing.assert_allclose(depth_for_force(0.025, hunt_crossley_normal_force(0.025, d)), d, rtol=1e-12)
    with pytest.raises(ValueError, match="radius must be > 0"):
        hunt_crossley_normal_force(0.0, 0.01)
