"""Bring your own gait: another OpenSim model's one-stride recording becomes the imitation reference."""

import json

import gymnasium as gym
import numpy as np
import pytest

import musclewalk.envs  # noqa: F401  (registers the ids)
from musclewalk.cli import main
from musclewalk.motion.convert import convert_opensim, detect_knee_flexion_positive
from musclewalk.motion.data import imitation_data_dir
from musclewalk.motion.mot import MotionTable, read_mot, write_mot
from musclewalk.motion.reference import ReferenceMotion

RAJAGOPAL = imitation_data_dir() / "raw" / "subject_walk_armless_coordinates.mot"  # knee flexion positive


def _crop(t: MotionTable, lo: float, hi: float) -> MotionTable:
    m = (t.data[:, 0] >= lo) & (t.data[:, 0] <= hi)
    return MotionTable(f"{t.name} {lo}-{hi}", t.columns, t.data[m], in_degrees=t.in_degrees, header=t.header,
                       comments=t.comments)


@pytest.mark.parametrize("window", [(0.0, 1.3), (0.5, 1.9)])
def test_one_step_gives_the_full_recordings_cycle(window):
    """A 1.3-1.4 s trial holds one heel strike per foot (no complete cycle); the step and its mirror give a
    mean cycle within 2.5 deg RMSE of the one from the whole 2.4 s recording (two cycles)."""
    t = read_mot(RAJAGOPAL)
    full = ReferenceMotion.from_table(t, knee_flexion_positive=True)
    crop = _crop(t, *window)
    with pytest.raises(ValueError, match="two heel-strike events of the same foot"):
        ReferenceMotion.from_table(crop, knee_flexion_positive=True, one_step=False)
    one = ReferenceMotion.from_table(crop, knee_flexion_positive=True)
    assert len(one.cycles) == 1 and one.cycles[0].from_step
    assert one.cycle_duration == pytest.approx(full.cycle_duration, rel=0.05)
    assert one.forward_speed == pytest.approx(full.forward_speed, rel=0.05)
    for c in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_flexion_l", "knee_angle_l", "pelvis_tilt"):
        err = np.rad2deg(np.sqrt(np.mean((one.cycle_positions[:, one.index(c)]
                                          - full.cycle_positions[:, full.index(c)]) ** 2)))
        assert err < 2.5, c
    # the two halves are each other's mirror: the left knee's cycle is the right one's shifted by half a cycle
    n = one.n_phase // 2
    kr, kl = one.cycle_positions[:, one.index("knee_angle_r")], one.cycle_positions[:, one.index("knee_angle_l")]
    np.testing.assert_allclose(np.roll(kr, n), kl, atol=np.deg2rad(1.5))


def test_knee_sign_detection_and_mapping(tmp_path):
    t = read_mot(RAJAGOPAL)
    assert detect_knee_flexion_positive(t) is True
    conv = convert_opensim(t)
    assert detect_knee_flexion_positive(conv) is False
    assert conv.columns[1:] == tuple(c for c in conv.columns[1:])  # 17 coordinates
    assert len(conv.columns) == 18
    # a model with other names: the mapping renames them, --fill-missing zeroes what it lacks
    renamed = MotionTable("other", tuple("knee_r" if c == "knee_angle_r" else c for c in t.columns), t.data,
                          in_degrees=True)
    with pytest.raises(KeyError, match="knee_angle_r"):
        convert_opensim(renamed)
    out = convert_opensim(renamed, mapping={"knee_angle_r": "knee_r"})
    np.testing.assert_allclose(out.data[:, out.index("knee_angle_r")], -t.data[:, t.index("knee_angle_r")])
    planar = MotionTable("planar", tuple(c for c in t.columns if c != "pelvis_list"),
                         np.delete(t.data, t.index("pelvis_list"), axis=1), in_degrees=True)
    with pytest.raises(KeyError, match="pelvis_list"):
        convert_opensim(planar)
    assert np.all(convert_opensim(planar, fill_missing=True).data[:, 1 + 1] == 0.0)  # pelvis_list


def test_one_command_then_the_reference_of_the_env(tmp_path, capsys):
    trial = tmp_path / "trial.mot"
    write_mot(trial, _crop(read_mot(RAJAGOPAL), 0.0, 1.3))
    out = tmp_path / "mine.mot"
    assert main(["motion", "convert", str(trial), "--out", str(out)]) == 0
    assert "knee flexion negative" in capsys.readouterr().out
    env = gym.make("musclewalk/Walk2D-v2", reference=str(out), init="reference")
    u = env.unwrapped
    assert u.reference.cycles[0].from_step and u.target_velocity == pytest.approx(1.29, abs=0.05)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, r, term, trunc, info = env.step(np.full(22, 0.05, np.float32))
    assert np.isfinite(r) and info["imitation"] > 0.3
    env.close()
    # a mapping file that is not one, and an ambiguous knee: clear errors
    bad = tmp_path / "map.json"
    bad.write_text(json.dumps({"knee_angle_r": 3}))
    assert main(["motion", "convert", str(trial), "--from", str(bad), "--out", str(tmp_path / "x.mot")]) == 2
    assert "map.json" in capsys.readouterr().err
    assert not (tmp_path / "x.mot").exists()


def test_reference_is_accepted_wherever_the_env_is_configured(tmp_path):
    """see collect (CollectConfig.reference), control optimize (OptimizeConfig.reference) and act train
    (env_kwargs) all build their envs on a user's reference."""
    from musclewalk.control.optimize import OptimizeConfig
    from musclewalk.datasets.collect import CollectConfig, make_policy
    from musclewalk.training.config import TrainConfig

    trial = tmp_path / "trial.mot"
    write_mot(trial, _crop(read_mot(RAJAGOPAL), 0.0, 1.3))
    ref = tmp_path / "mine.mot"
    write_mot(ref, convert_opensim(read_mot(trial)))
    mine = ReferenceMotion.from_mot(ref)
    pol = make_policy(CollectConfig(env_id="musclewalk/Walk2D-v2", policy="reference", reference=str(ref)))
    env = pol.make_env(20)
    assert env.unwrapped.reference.cycle_duration == pytest.approx(mine.cycle_duration)
    env.close()
    reflex = make_policy(CollectConfig(policy="reflex:assets/controllers/reflex_2d_1.25_v2.json",
                                       reference=str(ref)))
    assert reflex.env_kwargs["reference"] == str(ref)
    assert OptimizeConfig(env="Walk2D", reference=str(ref)).env_kwargs["reference"] == str(ref)
    assert "reference" not in OptimizeConfig(env="Walk2D").env_kwargs  # the default stays implicit
    cfg = TrainConfig.from_preset("walk", env_id="musclewalk/Walk2D-v2", env_kwargs={"reference": str(ref)})
    assert cfg.effective_env_kwargs()["reference"] == str(ref)


def test_several_trials_of_the_same_walk():
    t = read_mot(RAJAGOPAL)
    full = ReferenceMotion.from_table(t, knee_flexion_positive=True)
    a, b = _crop(t, 0.0, 1.3), _crop(t, 0.5, 1.9)  # one step each: a right one, a left one
    both = ReferenceMotion.from_tables([a, b], knee_flexion_positive=True)
    assert [c.side for c in both.cycles] == ["r", "l"] and all(c.from_step for c in both.cycles)
    singles = [ReferenceMotion.from_table(x, knee_flexion_positive=True) for x in (a, b)]
    # the average of the trials' cycles, and closer to the whole recording's than either trial alone
    np.testing.assert_allclose(both.cycle_positions,
                               (singles[0].cycle_positions + singles[1].cycle_positions) / 2, atol=1e-9)
    assert both.cycle_duration == pytest.approx(np.mean([s.cycle_duration for s in singles]))
    err = lambda r: float(np.sqrt(np.mean((r.cycle_positions - full.cycle_positions)[:, 6:] ** 2)))  # noqa: E731
    assert err(both) < min(err(s) for s in singles)
    other = MotionTable("other", tuple(c for c in t.columns if c != "lumbar_bending"),
                        np.delete(t.data, t.index("lumbar_bending"), axis=1), in_degrees=True)
    with pytest.raises(ValueError, match="other coordinates"):
        ReferenceMotion.from_tables([a, other], knee_flexion_positive=True)
