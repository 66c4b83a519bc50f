import math

import numpy as np
import pytest

from musclewalk.control.gait import evaluate_params, gait_metrics, summarise
from musclewalk.control.params import ReflexParams
from musclewalk.envs.rollout import Rollout

COORDS = ("pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz", "hip_flexion_r",
          "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r", "hip_flexion_l", "hip_adduction_l",
          "hip_rotation_l", "knee_angle_l", "ankle_angle_l", "lumbar_extension")


def synthetic(T=6.0, dt=0.01, period=1.0, stance=0.6, speed=1.2, knee_peak=60.0):
    """A hand-made walk: 1 s cycles, each foot loaded 60 % of its cycle (left half a cycle later), the knee
    flexing to ``knee_peak`` deg in swing, the foot toes-up at each strike."""
    t = np.arange(0, T + dt / 2, dt)
    n = len(t)
    q = np.zeros((n, len(COORDS)))
    q[:, COORDS.index("pelvis_tx")] = speed * t
    q[:, COORDS.index("pelvis_tz")] = 0.05 * np.sin(t)
    ph_r = (t % period) / period
    ph_l = ((t + 0.5 * period) % period) / period
    for s, ph in (("r", ph_r), ("l", ph_l)):
        swing = np.clip((ph - stance) / (1 - stance), 0, 1)
        q[:, COORDS.index(f"knee_angle_{s}")] = -np.deg2rad(knee_peak) * np.sin(np.pi * swing)
    grf = lambda ph: np.c_[np.zeros(n), np.where((ph > 0.005) & (ph < stance), 700.0, 0.0), np.zeros(n)]  # noqa
    r = Rollout(time=t, phase=t, coordinate_names=COORDS, free_coordinates=COORDS, tracked_coordinates=(),
                coordinates=q, reference=q.copy(), muscles=("a",), activation=np.zeros((n, 1)),
                fiber_force=np.zeros((n, 1)), grf_r=grf(ph_r), grf_l=grf(ph_l), cycle_duration=period)
    extra = {"foot_pitch_r": np.full(n, 0.1), "foot_pitch_l": np.full(n, -0.1), "torso_pitch": np.full(n, -0.1)}
    return r, extra


def test_gait_metrics_of_a_hand_made_walk():
    r, extra = synthetic()
    ref = {j: np.zeros(101) for j in ("hip_flexion", "knee_angle", "ankle_angle")}
    m, cycles = gait_metrics(r, extra, ref)
    assert m["speed"] == pytest.approx(1.2) and not m["fell"]
    assert m["stride_time_r"] == pytest.approx(1.0, abs=0.01) and m["stride_length_r"] == pytest.approx(1.2, abs=0.02)
    assert m["stance_fraction_r"] == pytest.approx(0.6, abs=0.02)
    assert m["stance_fraction_l"] == pytest.approx(0.6, abs=0.02)
    assert m["symmetry_index"] == pytest.approx(0.0, abs=0.02)
    assert m["knee_swing_peak_r"] == pytest.approx(60.0, abs=0.5)
    assert m["heel_strike_first_r"] == 1.0 and m["heel_strike_first_l"] == 0.0   # left foot lands toes-down
    assert m["trunk_lean_mean"] == pytest.approx(math.degrees(0.1))
    assert m["lateral_drift"] == pytest.approx(0.05, abs=1e-3)
    assert cycles["knee_angle_r"].shape[1] == 101 and m["rmse_hip_flexion_r"] == 0.0
    s = summarise([m])
    assert s["targets_met"]["stance_fraction"] and s["targets_met"]["knee_swing_peak"]
    assert s["targets_met"]["speed"] and not s["targets_met"]["heel_strike_first"]


def test_asymmetric_steps_show_in_the_index():
    r, extra = synthetic()
    # shift the left foot's loading 0.1 s later: right steps 0.6 s, left steps 0.4 s -> SI = 2 * 0.2 / 1.0
    n = len(r.time)
    ph_l = ((r.time + 0.4) % 1.0)
    r.grf_l[:, 1] = np.where((ph_l > 0.005) & (ph_l < 0.6), 700.0, 0.0)
    m, _ = gait_metrics(r, extra, {j: np.zeros(101) for j in ("hip_flexion", "knee_angle", "ankle_angle")})
    assert m["symmetry_index"] == pytest.approx(0.4, abs=0.03) and n > 0


def test_evaluate_writes_its_report(tmp_path):
    f = ReflexParams.nominal(2, env_kwargs={"init_activation": 0.1}).save(tmp_path / "p.json")
    ev = evaluate_params(f, seconds=0.5, phases=(0.3,), out=tmp_path / "ev")
    assert ev["summary"]["episodes"] == 1 and ev["episodes"][0]["duration"] == pytest.approx(0.5)
    for name in ("evaluation.json", "evaluation.md", "gait_cycles.png", "episode_0_phase_0.30.mot"):
        assert (tmp_path / "ev" / name).stat().st_size > 0
    assert "| no fall |" in (tmp_path / "ev" / "evaluation.md").read_text()


def test_random_starts_are_numpys_uniform_draw_and_reach_the_cli(tmp_path, capsys):
    import json

    from musclewalk.cli import main
    from musclewalk.control.gait import random_phases

    want = np.random.default_rng(2026).uniform(0.0, 1.0, 3)
    assert random_phases(3, 2026) == tuple(float(x) for x in want) and all(0 <= p < 1 for p in want)
    assert random_phases(3, 2026) != random_phases(3, 2027)
    with pytest.raises(ValueError, match="integer >= 1"):
        random_phases(0)
    f = ReflexParams.nominal(2, env_kwargs={"init_activation": 0.1}).save(tmp_path / "p.json")
    assert main(["control", "evaluate", str(f), "--seconds", "0.2", "--random-starts", "2", "--seed", "5",
                 "--out", str(tmp_path / "ev")]) == 0
    ev = json.loads((tmp_path / "ev" / "evaluation.json").read_text())
    assert ev["phases"] == list(random_phases(2, 5))
    capsys.readouterr()
    assert main(["control", "evaluate", str(f), "--random-starts", "2", "--phases", "0.1"]) == 2
    assert "not both" in capsys.readouterr().err


def test_perturbed_starts_differ_by_reset_seed_and_reach_the_cli(tmp_path, capsys):
    """--reset-noise S --perturbed N: N episodes per phase from env reset seeds 0..N-1, each start moved by at
    most S on every free rotational coordinate (so the episodes differ, and seed 0 again repeats seed 0)."""
    import json

    from musclewalk.cli import main
    from musclewalk.control.gait import load_controller, record

    f = ReflexParams.nominal(2, env_kwargs={"init_activation": 0.1}).save(tmp_path / "p.json")
    clean = record(load_controller(f), 0.05, 0.3)[0].coordinates[0]
    ctrl = load_controller(f, reset_noise=0.02)
    assert ctrl.env_kwargs["reset_noise_scale"] == 0.02
    q0, q1, q0b = (record(ctrl, 0.05, 0.3, seed=s)[0].coordinates[0] for s in (0, 1, 0))
    rot = [k for k, n in enumerate(COORDS[:17]) if n in ("pelvis_tilt", "knee_angle_r", "hip_flexion_l")]
    assert np.array_equal(q0, q0b) and not np.allclose(q0[rot], q1[rot])
    assert 0 < np.max(np.abs(q0[rot] - clean[rot])) <= 0.02 + 1e-9
    with pytest.raises(ValueError, match="reset noise must be in"):
        load_controller(f, reset_noise=-0.1)
    with pytest.raises(ValueError, match="without reset noise"):
        evaluate_params(f, seconds=0.1, phases=(0.3,), reset_seeds=(0, 1))
    assert main(["control", "evaluate", str(f), "--seconds", "0.2", "--phases", "0.3", "0.6", "--reset-noise", "0.01",
                 "--perturbed", "2", "--out", str(tmp_path / "ev")]) == 0
    ev = json.loads((tmp_path / "ev" / "evaluation.json").read_text())
    assert [(e["phase"], e["reset_seed"]) for e in ev["episodes"]] == [(0.3, 0), (0.3, 1), (0.6, 0), (0.6, 1)]
    assert ev["reset_noise"] == 0.01 and ev["summary"]["episodes"] == 4
    md = (tmp_path / "ev" / "evaluation.md").read_text()
    assert "reset seeds 0, 1" in md and "| 0.60 (seed 1) |" in md
    assert (tmp_path / "ev" / "episode_3_phase_0.60_seed_1.mot").is_file()
    capsys.readouterr()
    assert main(["control", "evaluate", str(f), "--phases", "0.3", "--perturbed", "3"]) == 2
    assert "needs --reset-noise" in capsys.readouterr().err


def _reference_walker(lag=0.0, hip_offset_deg=0.0, phase0=0.3, seconds=10.0):
    """A walker that is the reference's mean cycle itself, ``lag`` cycles behind the env's clock, with a constant
    ``hip_offset_deg`` on hip_flexion_r; the right foot is loaded for 60 % of each of its cycles."""
    from musclewalk.envs.walk import load_reference

    ref = load_reference("overground")
    T = ref.cycle_duration
    t = np.arange(0.0, seconds + 0.005, 0.01)
    clock = phase0 + t / T
    names = tuple(ref.coordinate_names)
    reference = ref.sample(clock, cumulative=True)[0]
    q = ref.sample(clock - lag, cumulative=True)[0]
    q[:, names.index("pelvis_tx")] = reference[:, names.index("pelvis_tx")]
    q[:, names.index("hip_flexion_r")] += np.deg2rad(hip_offset_deg)
    walker_phase = (clock - lag) % 1.0
    loaded = np.where((walker_phase > 0.002) & (walker_phase < 0.6), 700.0, 0.0)
    grf_r = np.c_[np.zeros(len(t)), loaded, np.zeros(len(t))]
    free = tuple(c for c in names if not c.startswith("lumbar") and "hip_rotation" not in c)
    n = len(t)
    r = Rollout(time=t, phase=clock, coordinate_names=names, free_coordinates=free, tracked_coordinates=free,
                coordinates=q, reference=reference, muscles=("a",), activation=np.zeros((n, 1)),
                fiber_force=np.zeros((n, 1)), grf_r=grf_r, grf_l=grf_r[::-1].copy(), cycle_duration=T,
                rewards={"reward": np.zeros(n - 1)})
    strikes = np.array([(k + lag - phase0) * T for k in range(1, 20) if 0 < (k + lag - phase0) * T < seconds])
    return r, ref, strikes, free


def test_aligned_rmse_sees_the_shape_and_not_the_lag():
    from musclewalk.control.gait import aligned_cumulative_rmse

    # the reference itself, 0.08 cycle late: on its own cycles nothing is left but the cycles' linear interpolation
    # between 10-ms frames (0.01-0.04 deg per coordinate, 11 coordinates)
    r, ref, strikes, _ = _reference_walker(lag=0.08)
    base, offset = aligned_cumulative_rmse(r, strikes, ref)
    assert offset == pytest.approx(0.0, abs=1e-9) and base < 0.25
    # hip 1 deg more flexed: 1 deg more
    r, ref, strikes, _ = _reference_walker(lag=0.08, hip_offset_deg=1.0)
    total, offset = aligned_cumulative_rmse(r, strikes, ref)
    assert offset == pytest.approx(0.0, abs=1e-9) and total == pytest.approx(1.0 + base, abs=0.03)
    # the cycles cut 0.05 cycle after the strikes: the best offset finds them again
    total2, offset2 = aligned_cumulative_rmse(r, strikes + 0.05 * ref.cycle_duration, ref)
    assert offset2 == pytest.approx(0.05, abs=1e-9) and total2 == pytest.approx(total, abs=0.05)
    assert aligned_cumulative_rmse(r, strikes[:1], ref) != aligned_cumulative_rmse(r, strikes[:1], ref)  # NaN


def test_clock_rmse_counts_the_lag_as_act_evaluate_does():
    from musclewalk.control.gait import clock_cumulative_rmse
    from musclewalk.motion.gait_metrics import TRANSLATIONS

    r0, _, _, _ = _reference_walker(lag=0.0, hip_offset_deg=2.0)
    assert clock_cumulative_rmse(r0) == pytest.approx(2.0, abs=1e-9)  # in phase: the offset alone
    # 0.08 cycle late over 8 whole cycles: each coordinate's RMSE is that of the mean cycle against itself moved by
    # 0.08, which a dense sampling of one cycle gives independently
    r, ref, _, free = _reference_walker(lag=0.08)
    seconds = 8 * ref.cycle_duration
    u = np.linspace(0.0, 1.0, 20000, endpoint=False)
    a, b = ref.sample(u)[0], ref.sample(u - 0.08)[0]
    want = sum(np.rad2deg(np.sqrt(np.mean((a[:, ref.index(c)] - b[:, ref.index(c)]) ** 2)))
               for c in free if c not in TRANSLATIONS)
    assert clock_cumulative_rmse(r, seconds) == pytest.approx(want, rel=0.01)
    assert want > 20.0
    with pytest.raises(ValueError, match="no policy frame"):
        clock_cumulative_rmse(r, 0.0)
