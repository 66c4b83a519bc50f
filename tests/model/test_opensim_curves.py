"""Musculotendon lengths and moment arms against OpenSim 4.6 (tests/data/gait14dof22musc_mtu_curves.csv)."""

import csv
import math
from collections import defaultdict

import mujoco
import numpy as np
import pytest

from musclewalk.model.kinematics import mtu_length_and_moment_arm, set_coordinates

from ._helpers import DATA

WALKING_DEG = {"hip_flexion": (-30, 60), "knee_angle": (-90, 0), "ankle_angle": (-30, 20), "hip_adduction": (-20, 15)}
FULL_DEG = {"hip_flexion": (-30, 90), "knee_angle": (-120, 0), "ankle_angle": (-40, 20), "hip_adduction": (-30, 20)}


def _curves():
    rows = defaultdict(list)
    with open(DATA / "gait14dof22musc_mtu_curves.csv") as f:
        for r in csv.DictReader(f):
            rows[(r["muscle"], r["coordinate"])].append(
                (float(r["coordinate_value_rad"]), float(r["mtu_length_m"]), float(r["moment_arm_m"])))
    return rows


def rmse_table(model, ranges):
    """{(muscle, coordinate): (length RMSE, moment-arm RMSE)} in m over ``ranges`` (degrees)."""
    d = mujoco.MjData(model)
    out = {}
    for (mus, coord), pts in _curves().items():
        lo, hi = ranges[coord[:-2]]
        errs = []
        for q, length, arm in pts:
            if not lo - 1e-6 <= math.degrees(q) <= hi + 1e-6:
                continue
            mujoco.mj_resetData(model, d)
            set_coordinates(model, d, {coord: q})
            ours_l, ours_a = mtu_length_and_moment_arm(model, d, mus, coord)
            errs.append((ours_l - length, ours_a - arm))
        e = np.asarray(errs)
        out[(mus, coord)] = tuple(np.sqrt(np.mean(e**2, axis=0)))
    return out


@pytest.fixture(scope="module")
def walking(model3d):
    return rmse_table(model3d, WALKING_DEG)


def test_every_pair_is_covered(walking):
    assert len(walking) == 40


def test_walking_range_rmse_at_most_3_mm(walking):
    bad = {k: (round(a * 1e3, 2), round(b * 1e3, 2)) for k, (a, b) in walking.items() if a > 3e-3 or b > 3e-3}
    assert not bad, bad


def test_full_range_reported_and_bounded(model3d):
    full = rmse_table(model3d, FULL_DEG)
    arms = np.array([v[1] for v in full.values()])
    # measured: mean 0.82 mm, worst 4.0 mm (rect_fem in deep flexion); MyoConverter reports 2.6-9.8 mm mean
    assert arms.mean() < 1e-3
    assert arms.max() < 6e-3


def test_a_wrong_conditional_point_rule_is_caught():
    """Dropping every conditional point (a plausible simplification) fails the walking-range check."""
    from musclewalk.model.assets import MODELS
    from musclewalk.model.build import BuildOptions, build_spec
    from musclewalk.model.osim import read_osim

    spec = build_spec(read_osim(MODELS["gait14dof22musc"][1]), BuildOptions(conditional_points="never"))
    table = rmse_table(spec.compile(), WALKING_DEG)
    assert max(b for _, b in table.values()) > 3e-3


def test_biarticular_muscles_on_two_coordinate_grids(model3d):
    """OpenSim 4.6 on hip x knee and knee x ankle grids (tests/data/gait14dof22musc_moment_arms_2d.csv). The
    knee moment arms carry the fixed knee pivot's and the quadriceps' path-point error (3.0-4.3 mm RMSE over
    -120..10 deg, the open part of the fidelity issue): bounded here so it cannot grow."""
    from musclewalk.model.fidelity import moment_arms_2d

    rows = {g.muscle: g for g in moment_arms_2d(model3d, DATA / "gait14dof22musc_moment_arms_2d.csv")}
    assert set(rows) == {"hamstrings_r", "rect_fem_r", "gastroc_r"}
    assert rows["hamstrings_r"].n == rows["rect_fem_r"].n == 13 * 14 and rows["gastroc_r"].n == 14 * 7
    for g in rows.values():
        assert g.length_rmse <= 2e-3
    assert rows["hamstrings_r"].moment_arm_rmse[0] <= 1e-3 and rows["rect_fem_r"].moment_arm_rmse[0] <= 1e-3
    assert max(rows["gastroc_r"].moment_arm_rmse) <= 3e-3
    assert rows["hamstrings_r"].moment_arm_rmse[1] <= 3.5e-3 and rows["rect_fem_r"].moment_arm_rmse[1] <= 4.5e-3
