import dataclasses
import json
import math
import pickle

import numpy as np
import pytest

from musclewalk.control.optimize import (
    LOG_COLUMNS,
    EpisodeRecord,
    OptimizeConfig,
    env_id_for,
    episode_cost,
    flat_fraction,
    gait_terms,
    heel_shortfall,
    optimize,
    read_log,
)
from musclewalk.control.params import ReflexParams

TINY = dict(popsize=4, generations=3, episode_s=0.3, workers=1, progress=False, sigma0=0.2)


def record(n=400, dt=0.01, speed=1.0, fell=False, horizon=4.0, lean=0.0, effort=2.0, period=1.0):
    t = np.arange(n) * dt
    x = np.r_[0.0, speed * (t + dt)]
    # each foot loaded for 60 % of a 1 s cycle, the left half a cycle later: symmetric steps
    gr = np.where((t % period) < 0.6 * period, 600.0, 0.0)
    gl = np.where(((t + 0.5 * period) % period) < 0.6 * period, 600.0, 0.0)
    joints = {f"{j}_{s}": np.zeros(n) for j in ("hip_flexion", "knee_angle", "ankle_angle") for s in "rl"}
    return EpisodeRecord(dt, horizon, fell, x, np.full(n, lean), np.full(n, effort), gr, gl, False, joints)


def test_env_ids():
    assert env_id_for("Walk2D") == "musclewalk/Walk2D-v2" and env_id_for("Walk3D") == "musclewalk/Walk3D-v3"
    assert env_id_for("Walk3D-v2") == "musclewalk/Walk3D-v2"
    assert env_id_for("musclewalk/Walk3D-v1") == "musclewalk/Walk3D-v1"
    with pytest.raises(ValueError, match="--env must be Walk2D, Walk3D"):
        env_id_for("Hopper")


def test_cost_terms_by_hand():
    cfg = OptimizeConfig(speed=1.25, fall_weight=100, speed_weight=20, effort_weight=0.2, symmetry_weight=10,
                         lean_weight=20, lean_free=0.1)
    # survives the whole 4 s at 1.0 m/s, symmetric, upright: speed and effort terms only
    r = episode_cost(record(), cfg)
    assert not r.fell and r.duration == pytest.approx(4.0) and r.speed == pytest.approx(1.0)
    assert r.symmetry == pytest.approx(0.0, abs=1e-9)
    assert r.cost == pytest.approx(20 * 0.25 + 0.2 * 2.0)
    # falls after 2 s of 4, leaning 0.3 rad (0.2 beyond the free 0.1)
    r = episode_cost(record(n=200, fell=True, lean=0.3), cfg)
    assert r.fell and r.cost == pytest.approx(100 * 0.5 + 20 * 0.25 + 0.2 * 2.0 + 20 * 0.2, rel=1e-6)
    # no steps at all: symmetry charged 1
    rec = record(n=50)
    r = episode_cost(EpisodeRecord(rec.dt, 4.0, True, rec.x, rec.lean, rec.effort, np.zeros(50), np.zeros(50)), cfg)
    assert math.isnan(r.symmetry) and r.cost == pytest.approx(100 * (1 - 0.5 / 4) + 20 * 0.25 + 0.4 + 10.0)
    # lateral drift: the largest excursion from the start, m
    base = record()
    z = 0.3 * np.sin(np.linspace(0, 3 * np.pi, len(base.x)))
    rec = EpisodeRecord(base.dt, base.horizon_s, False, base.x, base.lean, base.effort, base.grf_r, base.grf_l,
                        False, base.joints, z)
    r = episode_cost(rec, OptimizeConfig(**{**cfg.to_dict(), "drift_weight": 10.0}))
    assert r.drift == pytest.approx(0.3, abs=1e-3) and r.cost == pytest.approx(20 * 0.25 + 0.4 + 10 * r.drift)
    # fall_survival_only: a fall pays survival and speed only, and more than fall_weight / 5
    only = OptimizeConfig(**{**cfg.to_dict(), "fall_survival_only": True})
    r = episode_cost(record(n=200, fell=True, lean=0.3), only)
    assert r.cost == pytest.approx(100 * (1.2 - 0.5) + 20 * 0.25, rel=1e-6)
    assert episode_cost(record(), only).cost == pytest.approx(20 * 0.25 + 0.2 * 2.0)  # a walk: unchanged


def test_yaw_and_foot_flat_terms_by_hand():
    base = record()
    n = len(base.x)
    yaw = np.r_[0.1, 0.1 + 0.25 * np.sin(np.linspace(0, 2 * np.pi, n - 1))]  # +-0.25 rad about the start
    # right foot: heel alone 0-99, heel and toes 100-199, toes alone 200-299, off 300-399 -> flat 1/3;
    # left foot: heel and toes on every step it is loaded (both > 20 N) -> flat 1
    heel_r = np.r_[np.full(200, 300.0), np.zeros(200)]
    toe_r = np.r_[np.zeros(100), np.full(200, 300.0), np.full(100, 10.0)]   # 10 N: below SPHERE_LOAD
    loads = {"heel_r": heel_r, "toe_r": toe_r, "heel_l": np.full(400, 50.0), "toe_l": np.full(400, 25.0)}
    rec = EpisodeRecord(base.dt, base.horizon_s, False, base.x, base.lean, base.effort, base.grf_r, base.grf_l,
                        False, base.joints, np.zeros(n), yaw, loads)
    assert flat_fraction(rec) == pytest.approx((1 / 3 + 1) / 2)
    cfg = OptimizeConfig(speed=1.0, effort_weight=0, symmetry_weight=0, yaw_weight=4.0, flat_weight=30.0)
    r = episode_cost(rec, cfg)
    assert r.yaw == pytest.approx(0.25, abs=1e-3) and r.flat_fraction == pytest.approx(2 / 3)
    assert r.cost == pytest.approx(4.0 * r.yaw + 30.0 * abs(2 / 3 - 0.4))
    # not recorded: NaN, charged as 0 flat (the whole 0.4)
    assert math.isnan(flat_fraction(base))
    assert episode_cost(base, OptimizeConfig(speed=1.0, effort_weight=0, symmetry_weight=0, flat_weight=10.0)
                        ).cost == pytest.approx(10.0 * 0.4)


def test_heel_pitch_term_by_hand():
    base = record()  # strikes: right at t = 0 (the reset build-up, no strike), 1, 2, 3 s; left at 0.5, 1.5, ...
    t = np.arange(len(base.grf_r)) * base.dt
    # right foot lands toes-up 0.15 rad (no shortfall below 0.1), then flat (0.1), then toes first (-0.05 -> 0.15);
    # the left foot always 0.04 rad toes-up (0.06 short)
    pr = np.select([t < 1.5, t < 2.5], [0.15, 0.0], -0.05)
    rec = EpisodeRecord(base.dt, base.horizon_s, False, base.x, base.lean, base.effort, base.grf_r, base.grf_l,
                        False, base.joints, foot_pitch={"r": pr, "l": np.full(len(t), 0.04)})
    assert heel_shortfall(rec, 0.1) == pytest.approx(((0.0 + 0.1 + 0.15) / 3 + 0.06) / 2)
    cfg = OptimizeConfig(speed=1.0, effort_weight=0, symmetry_weight=0, heel_weight=100.0, heel_pitch=0.1)
    r = episode_cost(rec, cfg)
    assert r.heel_shortfall == pytest.approx(heel_shortfall(rec, 0.1))
    assert r.cost == pytest.approx(100.0 * heel_shortfall(rec, 0.1))
    assert episode_cost(rec, OptimizeConfig(speed=1.0, effort_weight=0, symmetry_weight=0)).cost == pytest.approx(0)
    # not recorded: NaN, charged the whole heel_pitch; a foot without strikes: the whole heel_pitch too
    assert math.isnan(heel_shortfall(base, 0.1)) and episode_cost(base, cfg).cost == pytest.approx(10.0)
    still = EpisodeRecord(base.dt, base.horizon_s, False, base.x, base.lean, base.effort, base.grf_r,
                          np.zeros(len(t)), False, base.joints, foot_pitch=rec.foot_pitch)
    assert heel_shortfall(still, 0.1) == pytest.approx(((0.0 + 0.1 + 0.15) / 3 + 0.1) / 2)
    with pytest.raises(ValueError, match="heel_weight must be finite and >= 0"):
        OptimizeConfig(heel_weight=-1.0)
    # the worst strike of either foot: the right foot's toes-first landing, 0.15 rad short
    assert heel_shortfall(rec, 0.1, worst=True) == pytest.approx(0.15)
    worst = OptimizeConfig(speed=1.0, effort_weight=0, symmetry_weight=0, heel_worst_weight=200.0, heel_pitch=0.1)
    assert episode_cost(rec, worst).cost == pytest.approx(200.0 * 0.15)
    assert heel_shortfall(still, 0.1, worst=True) == pytest.approx(0.15)  # a foot without strikes: heel_pitch
    assert episode_cost(base, worst).cost == pytest.approx(200.0 * 0.1)   # no pitch recorded: the whole


def test_frontal_assist_reaches_the_env_only_when_set():
    assert "frontal_assist" not in OptimizeConfig(env="Walk3D").env_kwargs
    assert OptimizeConfig(env="Walk3D", frontal_assist=0.25).env_kwargs["frontal_assist"] == 0.25
    with pytest.raises(ValueError, match="frontal_assist must be finite and >= 0"):
        OptimizeConfig(frontal_assist=-0.1)


def test_gait_terms_against_a_flat_reference():
    ref = {j: np.full(101, 10.0) for j in ("hip_flexion", "knee_angle", "ankle_angle")}
    rmse, sf = gait_terms(record(), ref)
    assert rmse == pytest.approx(10.0)           # every joint at 0 deg against a flat 10 deg reference
    assert sf == pytest.approx(0.6, abs=0.02)
    cfg = OptimizeConfig(gait_weight=0.5, stance_weight=20.0, symmetry_weight=0, effort_weight=0, speed=1.0)
    assert episode_cost(record(), cfg, reference=ref).cost == pytest.approx(0.5 * 10.0 + 20 * abs(sf - 0.6))
    with pytest.raises(ValueError, match="needs the reference"):
        episode_cost(record(), cfg)


@pytest.mark.parametrize("kw, match", [
    (dict(popsize=1), "popsize must be >= 2"), (dict(workers=0), "workers must be an integer >= 1"),
    (dict(sigma0=0), "sigma0 must be > 0"), (dict(phases=()), "at least one starting phase"),
    (dict(env="Hopper"), "--env must be"), (dict(speed_weight=-1), "speed_weight must be finite and >= 0"),
    (dict(excitation_noise=0.6), "excitation_noise must be in"), (dict(excitation_noise=-0.01), "excitation_noise"),
    (dict(phases=(0.1, 0.2), noisy_starts=3), r"noisy_starts must be an integer in \[1, 2\]"),
    (dict(noisy_starts=0), "noisy_starts"),
])
def test_config_errors(kw, match):
    with pytest.raises(ValueError, match=match):
        OptimizeConfig(**kw)


def test_tiny_run_writes_every_artifact(tmp_path):
    cfg = OptimizeConfig(**TINY)
    r = optimize(cfg, tmp_path / "run", command="musclewalk control optimize ...")
    run = tmp_path / "run"
    assert r.generation == 3 and r.episodes == 12
    log = read_log(run / "log.csv")
    assert [row["generation"] for row in log] == [1, 2, 3] and list(log[0]) == list(LOG_COLUMNS)
    assert all(b <= a for a, b in zip([x["best_cost"] for x in log], [x["best_cost"] for x in log][1:]))
    best = ReflexParams.load(run / "best.json")
    assert best.dimension == 2 and best.provenance["seed"] == 0 and best.provenance["generation"] == 3
    # the generation that found the best: the first whose running best is the final one
    final = log[-1]["best_cost"]
    assert best.provenance["best_generation"] == next(x["generation"] for x in log if x["best_cost"] == final)
    assert best.env_kwargs == {"init": "reference", "init_activation": 0.1}
    assert json.loads((run / "config.json").read_text())["popsize"] == 4
    assert (run / "curve.png").stat().st_size > 1000
    assert not [p for p in run.iterdir() if p.name.startswith(".")]  # no temporary file left behind
    # the best episode's survival is what the log says
    assert log[-1]["best_duration_s"] == pytest.approx(np.mean([e.duration for e in r.best_results]))


def test_resume_equals_an_uninterrupted_run(tmp_path):
    cfg = OptimizeConfig(**TINY)
    full = optimize(cfg, tmp_path / "full")
    part = optimize(cfg, tmp_path / "part", stop_after=1)   # "killed" after the first generation's checkpoint
    assert part.generation == 1
    with open(tmp_path / "part" / "state.pkl", "rb") as f:
        assert pickle.load(f).generation == 1
    np.random.seed(12345)                                   # whatever ran in between must not matter
    resumed = optimize(cfg, tmp_path / "part")
    assert resumed.generation == 3 and resumed.episodes == full.episodes
    assert resumed.best_cost == full.best_cost
    assert np.array_equal(resumed.best.multipliers, full.best.multipliers)
    a, b = read_log(tmp_path / "full" / "log.csv"), read_log(tmp_path / "part" / "log.csv")
    for ra, rb in zip(a, b):
        assert {k: v for k, v in ra.items() if k != "wall_min"} == {k: v for k, v in rb.items() if k != "wall_min"}


def test_resume_refuses_a_changed_config(tmp_path):
    cfg = OptimizeConfig(**TINY)
    optimize(cfg, tmp_path / "run", stop_after=1)
    with pytest.raises(ValueError, match=r"differs: speed: 1.25 -> 1.5"):
        optimize(OptimizeConfig(**{**TINY, "speed": 1.5}), tmp_path / "run")
    # generations may change on a resume
    r = optimize(OptimizeConfig(**{**TINY, "generations": 2}), tmp_path / "run")
    assert r.generation == 2


def test_start_from_a_2d_file_in_3d(tmp_path):
    x = np.full(37, 1.1)
    ReflexParams(2, x).save(tmp_path / "p2.json")
    cfg = OptimizeConfig(**{**TINY, "env": "Walk3D", "generations": 1, "init_params": str(tmp_path / "p2.json"),
                            "frontal_sigma": 0.5})
    r = optimize(cfg, tmp_path / "run3d")
    assert r.best.dimension == 3 and r.best.multipliers.shape == (47,)
    with open(tmp_path / "run3d" / "state.pkl", "rb") as f:
        es = pickle.load(f).es
    assert es.x0[0] == pytest.approx(1.1) and es.x0[40] == pytest.approx(1.0)


def test_generation_phases_jitter_is_seeded_per_generation():
    from musclewalk.control.optimize import generation_phases

    fixed = OptimizeConfig(**TINY, phases=(0.0, 0.5))
    assert generation_phases(fixed, 7) == (0.0, 0.5)
    cfg = OptimizeConfig(**TINY, phases=(0.0, 0.5), phase_jitter=0.05, seed=3)
    g0, g1 = generation_phases(cfg, 0), generation_phases(cfg, 1)
    assert g0 == generation_phases(cfg, 0) and g0 != g1            # reproducible, fresh every generation
    for ph, base in zip(g0 + g1, (0.0, 0.5, 0.0, 0.5)):
        assert 0.0 <= ph < 1.0
        assert min(abs(ph - base), 1 - abs(ph - base)) <= 0.05      # within the jitter, wrapped around the cycle
    with pytest.raises(ValueError, match="phase_jitter must be in"):
        OptimizeConfig(**TINY, phase_jitter=0.7)


def test_reset_noise_draws_fresh_seeded_perturbations_each_generation():
    """reset_noise > 0: one reset seed per start, drawn from (seed, generation, 1), fresh every generation and the
    same on a resume; 0: every start resets with seed 0 (the reference state exactly). The episodes get the
    env's reset_noise_scale; a tuned parameter file's env_kwargs do not."""
    from musclewalk.control.optimize import evaluate_candidate, generation_reset_seeds

    fixed = OptimizeConfig(**TINY, phases=(0.0, 0.5))
    assert generation_reset_seeds(fixed, 4) == (0, 0) and not fixed.robust_starts
    assert "reset_noise_scale" not in fixed.episode_env_kwargs
    cfg = OptimizeConfig(**TINY, phases=(0.3, 0.3, 0.3), reset_noise=0.02, seed=3)
    want = tuple(int(v) for v in np.random.default_rng([3, 2, 1]).integers(0, 2**31, 3))
    assert generation_reset_seeds(cfg, 2) == want and len(set(want)) == 3
    assert generation_reset_seeds(cfg, 3) != want and cfg.robust_starts
    assert cfg.episode_env_kwargs["reset_noise_scale"] == 0.02 and "reset_noise_scale" not in cfg.env_kwargs
    with pytest.raises(ValueError, match="reset_noise must be in"):
        OptimizeConfig(**TINY, reset_noise=0.8)
    x = ReflexParams.nominal(2).multipliers
    rs = evaluate_candidate(x, cfg, (0.3, 0.3, 0.3), (5, 6, 5))
    assert [r.reset_seed for r in rs] == [5, 6, 5]
    assert rs[0].cost == rs[2].cost and rs[0].cost != rs[1].cost  # a seed is one perturbation, another differs
    with pytest.raises(ValueError, match="3 start phases but 2 reset seeds"):
        evaluate_candidate(x, cfg, (0.3, 0.3, 0.3), (5, 6))


def test_clock_rmse_by_hand():
    """Joints that follow the reference on the episode's clock cost 0; a constant 0.1 rad offset 5.73 deg; the
    reference played 5 % fast drifts out of phase; the term enters the cost with its weight."""
    from musclewalk.control.optimize import clock_rmse, reference_motion

    ref = reference_motion("overground")
    n, dt, phase = 600, 0.01, 0.3
    names = [f"{j}_{s}" for j in ("hip_flexion", "knee_angle", "ankle_angle") for s in "rl"]

    def rec_following(rate, offset=0.0):
        pos, _ = ref.sample(phase + rate * np.arange(1, n + 1) * dt / ref.cycle_duration)
        joints = {c: pos[:, ref.index(c)] + offset for c in names}
        base = record(n=n, dt=dt)
        return EpisodeRecord(dt, 6.0, False, base.x, base.lean, base.effort, base.grf_r, base.grf_l, False, joints)

    assert clock_rmse(rec_following(1.0), phase, ref) == pytest.approx(0.0, abs=1e-9)
    assert clock_rmse(rec_following(1.0, 0.1), phase, ref) == pytest.approx(math.degrees(0.1), rel=1e-9)
    assert clock_rmse(rec_following(1.05), phase, ref) > 5.0
    on = OptimizeConfig(clock_weight=2.0, symmetry_weight=0, effort_weight=0, speed=1.0, lean_weight=0)
    off = OptimizeConfig(symmetry_weight=0, effort_weight=0, speed=1.0, lean_weight=0)
    r = rec_following(1.0, 0.1)
    res = episode_cost(r, on, phase)
    assert res.clock_rmse == pytest.approx(math.degrees(0.1), rel=1e-9)
    assert res.cost - episode_cost(r, off, phase).cost == pytest.approx(2.0 * math.degrees(0.1), rel=1e-9)


def test_excitation_noise_is_one_seeded_draw_per_start():
    from musclewalk.control.optimize import excitation_noise

    a = excitation_noise(0.01, 3, 0.25, 50, 22)
    assert a.shape == (50, 22)
    np.testing.assert_array_equal(a, excitation_noise(0.01, 3, 0.25, 50, 22))   # every candidate: the same noise
    np.testing.assert_allclose(excitation_noise(0.03, 3, 0.25, 50, 22), 3 * a)  # sd scales one standard draw
    assert not np.allclose(a, excitation_noise(0.01, 3, 0.26, 50, 22))          # another start, another draw
    assert not np.allclose(a, excitation_noise(0.01, 4, 0.25, 50, 22))          # another seed, another draw
    np.testing.assert_array_equal(a, excitation_noise(0.01, 3, 0.25, 50, 22, 0))  # reset seed 0: as before
    b = excitation_noise(0.01, 3, 0.25, 50, 22, 7)                                # the same phase, another reset
    assert not np.allclose(a, b) and not np.allclose(b, excitation_noise(0.01, 3, 0.25, 50, 22, 8))
    assert abs(float(np.std(excitation_noise(0.02, 0, 0.5, 2000, 22))) - 0.02) < 0.001
    np.testing.assert_array_equal(excitation_noise(0.0, 3, 0.25, 5, 22), np.zeros((5, 22)))


def test_excitation_noise_reaches_the_muscles():
    """The same start with and without noise: the excitations (and so the trajectory) differ, and the noisy
    episode is deterministic."""
    from musclewalk.control.optimize import run_episode

    p = ReflexParams.load("assets/controllers/reflex_2d_1.25_v2.json")
    kw = dict(p.env_kwargs)
    clean = run_episode(p, p.env_id, kw, 0.5, 0.1)
    noisy = run_episode(p, p.env_id, kw, 0.5, 0.1, noise_sd=0.05, noise_seed=1)
    again = run_episode(p, p.env_id, kw, 0.5, 0.1, noise_sd=0.05, noise_seed=1)
    assert not np.allclose(clean.x, noisy.x)
    np.testing.assert_array_equal(noisy.x, again.x)
    np.testing.assert_array_equal(noisy.effort, again.effort)


def test_noisy_starts_leave_the_first_starts_clean():
    """noisy_starts 1 of 3: the first two starts cost what they cost without noise, the last what it costs with
    the noise of its own (seed, phase) on every start."""
    from musclewalk.control.optimize import evaluate_candidate

    x = ReflexParams.load("assets/controllers/reflex_2d_1.25_v2.json").multipliers
    base = dict(env="Walk2D", phases=(0.1, 0.3, 0.6), episode_s=0.5, init_activation=0.05, workers=1, progress=False)
    clean = evaluate_candidate(x, OptimizeConfig(**base))
    every = evaluate_candidate(x, OptimizeConfig(**base, excitation_noise=0.05))
    mixed = evaluate_candidate(x, OptimizeConfig(**base, excitation_noise=0.05, noisy_starts=1))
    cost = [[r.cost for r in rs] for rs in (clean, every, mixed)]
    assert cost[2] == [cost[0][0], cost[0][1], cost[1][2]]
    assert all(a != b for a, b in zip(cost[0], cost[1]))                 # the noise changes every start
    assert OptimizeConfig(**base, excitation_noise=0.05).start_noise(0, 3) == 0.05
    assert [OptimizeConfig(**base, excitation_noise=0.05, noisy_starts=2).start_noise(i, 3) for i in range(3)] \
        == [0.0, 0.05, 0.05]


def test_jittered_run_re_evaluates_its_best(tmp_path):
    """With phase_jitter the incumbent is evaluated again every generation: one extra candidate's episodes per
    generation after the first, and the best's cost is the mean of its evaluations."""
    seen = []
    cfg = OptimizeConfig(**TINY, phase_jitter=0.1)
    r = optimize(cfg, tmp_path / "run", on_generation=lambda st: seen.append((st.best_evaluations, st.best_cost)))
    assert r.generation == 3 and r.episodes == 3 * 4 + 2           # 4 candidates x 1 start, + the best twice
    assert all(n >= 1 for n, _ in seen) and seen[0][0] == 1
    # every generation either keeps the best (one more evaluation) or replaces it (a fresh count of 1)
    assert all(b == a + 1 or b == 1 for (a, _), (b, _) in zip(seen, seen[1:]))
    prov = json.loads((tmp_path / "run" / "best.json").read_text())["provenance"]
    assert prov["cost_evaluations"] == seen[-1][0] and 1 <= prov["best_generation"] <= 3


def test_stride_time_and_cadence_term_by_hand():
    """The test record's feet strike every `period` s: stride time 1.0 s; against the reference's 1.145-s cycle
    the cadence term costs weight x 0.145; a record without strikes costs weight x the whole cycle."""
    from musclewalk.control.optimize import reference_motion, stride_time

    cycle = reference_motion("overground").cycle_duration
    assert cycle == pytest.approx(1.145, abs=0.01)
    r = record(n=600)
    assert stride_time(r) == pytest.approx(1.0, abs=1e-9)
    assert stride_time(record(n=600, period=1.2)) == pytest.approx(1.2, abs=1e-9)
    on = OptimizeConfig(cadence_weight=30.0, symmetry_weight=0, effort_weight=0, speed=1.0, lean_weight=0)
    off = OptimizeConfig(symmetry_weight=0, effort_weight=0, speed=1.0, lean_weight=0)
    res = episode_cost(r, on)
    assert res.stride_time == pytest.approx(1.0, abs=1e-9)
    assert res.cost - episode_cost(r, off).cost == pytest.approx(30.0 * (cycle - 1.0), rel=1e-9)
    still = record(n=600)
    still = dataclasses.replace(still, grf_r=np.full(600, 600.0), grf_l=np.full(600, 600.0))  # no strike
    assert math.isnan(stride_time(still))
    assert episode_cost(still, on).cost - episode_cost(still, off).cost == pytest.approx(30.0 * cycle, rel=1e-9)
    # a stage's own target: 1.05 s instead of the reference's cycle; the record's 1.0-s strides pay 0.05 s
    stage = OptimizeConfig(cadence_weight=30.0, stride_time=1.05, symmetry_weight=0, effort_weight=0, speed=1.0,
                           lean_weight=0)
    assert episode_cost(r, stage).cost - episode_cost(r, off).cost == pytest.approx(30.0 * 0.05, rel=1e-9)
    with pytest.raises(ValueError, match="cadence_weight"):
        OptimizeConfig(cadence_weight=-1.0)
    with pytest.raises(ValueError, match="stride_time must be in"):
        OptimizeConfig(stride_time=0.0)


def test_knee_peak_term_by_hand():
    """Right knee flexed 80 deg and left 75 deg over the middle of every 1-s cycle: knee_peak is their mean, 77.5
    deg, and knee_weight 2 beyond 70 deg costs 2 x 7.5; a peak under the bound costs nothing, and a record
    without strikes is not charged (its other terms are)."""
    from musclewalk.control.optimize import knee_peak
    from musclewalk.motion.gait_metrics import knee_swing_peak

    r = record(n=600)
    t = np.arange(600) * 0.01
    mid = ((t % 1.0) > 0.3) & ((t % 1.0) < 0.7)
    r.joints["knee_angle_r"] = np.where(mid, -np.deg2rad(80.0), 0.0)
    r.joints["knee_angle_l"] = np.where(mid, -np.deg2rad(75.0), 0.0)
    assert knee_peak(r) == pytest.approx(77.5, abs=1e-9)
    assert knee_swing_peak(t, np.where(mid, -80.0, 0.0), [0.0, 1.0, 2.0]) == pytest.approx(80.0)
    assert math.isnan(knee_swing_peak(t, np.zeros(600), [1.0]))
    on = OptimizeConfig(knee_weight=2.0, symmetry_weight=0, effort_weight=0, speed=1.0, lean_weight=0)
    off = OptimizeConfig(symmetry_weight=0, effort_weight=0, speed=1.0, lean_weight=0)
    res = episode_cost(r, on)
    assert res.knee_peak == pytest.approx(77.5, abs=1e-9)
    assert res.cost - episode_cost(r, off).cost == pytest.approx(2.0 * 7.5, rel=1e-9)
    loose = OptimizeConfig(knee_weight=2.0, knee_peak_max=80.0, symmetry_weight=0, effort_weight=0, speed=1.0,
                           lean_weight=0)
    assert episode_cost(r, loose).cost == pytest.approx(episode_cost(r, off).cost)
    still = dataclasses.replace(r, grf_r=np.full(600, 600.0), grf_l=np.full(600, 600.0))
    assert math.isnan(episode_cost(still, on).knee_peak)
    assert episode_cost(still, on).cost == pytest.approx(episode_cost(still, off).cost)
    with pytest.raises(ValueError, match="knee_weight"):
        OptimizeConfig(knee_weight=-1.0)
