"""The committed reflex parameter files still do what their README says on today's physics (regression)."""

import pytest

from musclewalk.control.optimize import run_episode
from musclewalk.control.params import ReflexParams
from musclewalk.model.assets import ASSETS_DIR

CONTROLLERS = ASSETS_DIR / "controllers"


@pytest.mark.parametrize("name, seconds, phases", [
    ("reflex_2d_1.25_v2_footflat.json", 10.0, (0.0, 0.6)),
    ("reflex_2d_1.25_v2.json", 10.0, (0.0,)),
    # found from the nominal parameters in 3.8 min (30 s from 5 of 5 phases at 1.16-1.21 m/s)
    ("reflex_2d_1.25_v2_from_nominal.json", 30.0, (0.4,)),
    # v4's physics (Walk2D-v4): 30 s from 5 of 5 phases at 1.21-1.25 m/s, every issue-12 target met
    ("reflex_2d_1.25_v4.json", 10.0, (0.2,)),
    # the 3-D draft walks 15-20 s from phases 0, 0.4, 0.6, 0.8 (assets/controllers/README.md); 10 s here
    ("reflex_3d_1.25_v3_draft.json", 10.0, (0.0, 0.6)),
    # draft2 (steering, version 2): 20 s from phases 0 and 0.4 and from 10 of 20 random ones
    ("reflex_3d_1.25_v3_draft2.json", 10.0, (0.0, 0.4)),
])
def test_shipped_walker_walks(name, seconds, phases):
    p = ReflexParams.load(CONTROLLERS / name)
    for phase in phases:
        rec = run_episode(p, p.env_id, p.env_kwargs, seconds, phase)
        speed = (rec.x[-1] - rec.x[0]) / rec.duration
        assert not rec.fell and rec.duration == pytest.approx(seconds), (name, phase, rec.duration)
        assert 1.15 < speed < 1.45, (name, phase, speed)


def test_draft3_walks_straight_from_perturbed_starts():
    """draft3 (tuned on 16 perturbed starts at phase 0.4), on the perturbed protocol of ``control evaluate``
    (reset seeds 0 and 3): it walks 20 s at 1.15-1.35 m/s with a lateral drift under 0.3 m (README: 0.17-0.24 m on
    seeds 0-4; draft2 drifts 0.48 m from seed 3)."""
    from musclewalk.control.gait import evaluate_params

    res = evaluate_params(CONTROLLERS / "reflex_3d_1.25_v3_draft3.json", seconds=20.0, phases=(0.4,),
                          reset_noise=0.01, reset_seeds=(0, 3))
    for e in res["episodes"]:
        seed = e["reset_seed"]
        assert not e["fell"] and e["duration"] == pytest.approx(20.0), (seed, e["duration"])
        assert 1.15 < e["speed"] < 1.35, (seed, e["speed"])
        assert e["lateral_drift"] < 0.3, (seed, e["lateral_drift"])
    assert [e["reset_seed"] for e in res["episodes"]] == [0, 3]


def test_footflat_walker_stands_on_heel_and_toes():
    """The foot-flat retune's point: heel and toe spheres both loaded on ~40 % of stance (the v2 file: ~10 %)."""
    from musclewalk.control.optimize import flat_fraction

    flat = {}
    for name in ("reflex_2d_1.25_v2_footflat.json", "reflex_2d_1.25_v2.json"):
        p = ReflexParams.load(CONTROLLERS / name)
        flat[name] = flat_fraction(run_episode(p, p.env_id, p.env_kwargs, 6.0, 0.0))
    assert flat["reflex_2d_1.25_v2_footflat.json"] > 0.3 > 0.15 > flat["reflex_2d_1.25_v2.json"]


def test_clock_walker_keeps_the_reference_clock():
    """The clock retune's point: over 10 s its hip / knee / ankle RMSE against the reference on the episode's
    clock is ~14 deg where the foot-flat walker it started from drifts out of phase (~22 deg)."""
    from musclewalk.control.optimize import clock_rmse, reference_motion

    ref = reference_motion()
    rmse = {}
    for name in ("reflex_2d_1.25_v2_clock.json", "reflex_2d_1.25_v2_footflat.json"):
        p = ReflexParams.load(CONTROLLERS / name)
        rec = run_episode(p, p.env_id, p.env_kwargs, 10.0, 0.2)
        assert not rec.fell and 1.1 < (rec.x[-1] - rec.x[0]) / rec.duration < 1.35, name
        rmse[name] = clock_rmse(rec, 0.2, ref)
    assert rmse["reflex_2d_1.25_v2_clock.json"] < 16.0 < 20.0 < rmse["reflex_2d_1.25_v2_footflat.json"]


def test_optimizer_reads_the_strike_pitch_as_control_evaluate_does():
    """control optimize's heel term and control evaluate's heel-strike-first share read the same foot pitch at the
    same strikes: on draft3's perturbed start with reset seed 4, where evaluate finds one left strike of 22 landing
    toes-first, run_episode's record gives the same share, and the shortfall below 0.1 rad is charged."""
    import numpy as np

    from musclewalk.control.gait import evaluate_params
    from musclewalk.control.optimize import heel_shortfall
    from musclewalk.motion.gait_metrics import heel_strikes_from_grf

    name = CONTROLLERS / "reflex_3d_1.25_v3_draft3.json"
    e = evaluate_params(name, seconds=20.0, phases=(0.4,), reset_noise=0.01, reset_seeds=(4,))["episodes"][0]
    p = ReflexParams.load(name)
    rec = run_episode(p, p.env_id, {**p.env_kwargs, "reset_noise_scale": 0.01}, 20.0, 0.4, reset_seed=4)
    t = np.arange(len(rec.grf_l)) * rec.dt
    for s, grf in (("r", rec.grf_r), ("l", rec.grf_l)):
        st = heel_strikes_from_grf(t, grf)
        assert len(rec.foot_pitch[s]) == len(grf) and st.size == e[f"strikes_{s}"]
        assert np.mean(np.interp(st, t, rec.foot_pitch[s]) > 0) == pytest.approx(e[f"heel_strike_first_{s}"])
    assert e["heel_strike_first_l"] == pytest.approx(21 / 22)
    assert 0.03 < heel_shortfall(rec, 0.1) < 0.08  # the mean pitch at strike is 2.4-3.3 deg, 0.1 rad is 5.7


def test_v4_walker_swings_the_knee_as_humans_and_strikes_heel_first():
    """reflex_2d_1.25_v4 on Walk2D-v4: knee flexion peak 63 deg in swing (target 45-70; the first stage from
    nominal, without the knee term, swung it to 79) and every strike heel first (README: v4 section)."""
    from musclewalk.control.gait import evaluate_params

    res = evaluate_params(CONTROLLERS / "reflex_2d_1.25_v4.json", seconds=30.0, phases=(0.6,))
    e = res["episodes"][0]
    assert not e["fell"]
    for s in "rl":
        assert 55.0 < e[f"knee_swing_peak_{s}"] < 70.0, (s, e[f"knee_swing_peak_{s}"])
        assert e[f"heel_strike_first_{s}"] == 1.0
        assert 0.55 <= e[f"stance_fraction_{s}"] <= 0.65


def test_v4_3d_draft_walks_from_perturbed_starts():
    """reflex_3d_1.25_v4_draft on Walk3D-v4's perturbed protocol (reset seeds 5 and 9, outside its 8 training draws
    of each generation): 20 s at 1.15-1.35 m/s, drift under 0.3 m, knee peak within 45-70 deg (README: 10 of 10
    seeds)."""
    from musclewalk.control.gait import evaluate_params

    res = evaluate_params(CONTROLLERS / "reflex_3d_1.25_v4_draft.json", seconds=20.0, phases=(0.4,),
                          reset_noise=0.01, reset_seeds=(5, 9))
    for e in res["episodes"]:
        assert not e["fell"] and e["duration"] == pytest.approx(20.0), e["reset_seed"]
        assert 1.15 < e["speed"] < 1.35 and e["lateral_drift"] < 0.3, e["reset_seed"]
        assert 45.0 < e["knee_swing_peak_r"] < 70.0 and 45.0 < e["knee_swing_peak_l"] < 70.0


def test_v4_3d_heel_walker_lands_heel_first_where_the_draft_does_not():
    """reflex_3d_1.25_v4_heel (the draft retuned with the worst strike's pitch charged): from reset seed 4 of the
    perturbed protocol the draft's first left strike, 0.1 s after the start, lands toes-down; the heel walker's
    every strike of both feet lands heel first, and it walks the 20 s within issue 12's bands (README: every target
    on seeds 0-4, 9 of 10 seeds walk)."""
    from musclewalk.control.gait import evaluate_params

    kw = dict(seconds=20.0, phases=(0.4,), reset_noise=0.01, reset_seeds=(4,))
    heel = evaluate_params(CONTROLLERS / "reflex_3d_1.25_v4_heel.json", **kw)["episodes"][0]
    draft = evaluate_params(CONTROLLERS / "reflex_3d_1.25_v4_draft.json", **kw)["episodes"][0]
    assert draft["heel_strike_first_l"] < 1.0
    assert heel["heel_strike_first_r"] == heel["heel_strike_first_l"] == 1.0
    assert not heel["fell"] and 1.15 < heel["speed"] < 1.35 and heel["lateral_drift"] < 0.3
    assert 45.0 < heel["knee_swing_peak_r"] < 70.0 and 45.0 < heel["knee_swing_peak_l"] < 70.0
    assert heel["symmetry_index"] < 0.1 and heel["trunk_lean_mean"] < 10.0
    for s in "rl":
        assert 0.55 <= heel[f"stance_fraction_{s}"] <= 0.65


def test_v4_clock_walker_keeps_the_reference_clock():
    """The v4 demonstrator for PPO: over 10 s from phase 0.2 its RMSE on the reference's clock is about 12 deg where
    the v4 walker it started from drifts (about 19; README, v4 clock section)."""
    from musclewalk.control.optimize import clock_rmse, reference_motion

    ref = reference_motion()
    rmse = {}
    for name in ("reflex_2d_1.25_v4_clock.json", "reflex_2d_1.25_v4.json"):
        p = ReflexParams.load(CONTROLLERS / name)
        assert p.env_id == "musclewalk/Walk2D-v4"
        rec = run_episode(p, p.env_id, p.env_kwargs, 10.0, 0.2)
        assert not rec.fell, name
        rmse[name] = clock_rmse(rec, 0.2, ref)
    assert rmse["reflex_2d_1.25_v4_clock.json"] < 14.0 < 17.0 < rmse["reflex_2d_1.25_v4.json"]
