"""``act evaluate`` end to end on a tiny run, and the recording's consistency with the env."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from musclewalk.cli import main
from musclewalk.envs.rollout import Rollout, record_episode
from musclewalk.envs.run_folder import read_run_config
from musclewalk.evaluation.evaluate import load_evaluation, load_rollouts, run_label
from musclewalk.motion.mot import read_mot

from ._helpers import ENV_ID, ENV_KWARGS, MAX_EPISODE_STEPS


def test_rollout_matches_the_env_reward_and_reference(tmp_path: Path) -> None:
    from musclewalk.envs.make import make_env

    env = make_env(ENV_ID, ENV_KWARGS)
    r = record_episode(env, lambda obs: np.zeros(22, dtype=np.float32), seed=3, max_steps=15)
    u = env.unwrapped
    assert r.n_steps == 15 and r.coordinates.shape == (16, 17) and r.activation.shape == (16, 22)
    assert r.fiber_force.shape == (16, 22) and r.grf_r.shape == (16, 3) and r.rewards["reward"].shape == (15,)
    cols = [r.coordinate_names.index(c) for c in u.tracked_coordinates]
    for k in (0, 7, 15):  # the recorded reference is the env's, on its phase clock
        np.testing.assert_allclose(r.reference[k, cols], u.reference_state(k)[0], atol=1e-9)
    # the recorded coordinates reproduce the reward's position error (step k's reward <-> frame k + 1)
    mse = np.mean((r.coordinates[1:, cols] - r.reference[1:, cols]) ** 2, axis=1)
    np.testing.assert_allclose(mse, r.rewards["mse_pos"], rtol=1e-5, atol=1e-8)
    path = r.save_npz(tmp_path / "r.npz")
    back = Rollout.load_npz(path)
    np.testing.assert_array_equal(back.coordinates, r.coordinates)
    assert back.muscles == r.muscles and back.rewards.keys() == r.rewards.keys() and back.seed == 3
    env.close()


def test_evaluate_end_to_end(tiny_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ev"
    assert main(["act", "evaluate", str(tiny_run), "--episodes", "2", "--out", str(out)]) == 0
    assert "evaluation written to" in capsys.readouterr().out
    ev = load_evaluation(out)
    assert ev["label"] == "PPO" and ev["episodes"] == 2 and len(ev["episode_list"]) == 2
    assert all(e["steps"] <= MAX_EPISODE_STEPS for e in ev["episode_list"])  # the run's training time limit
    assert ev["mean_episode_duration_s"] == pytest.approx(
        np.mean([e["steps"] for e in ev["episode_list"]]) * ev["control_dt_s"])
    assert len(ev["rmse_per_dof"]) == 14  # the free coordinates of gait14dof22musc
    rot = [v for c, v in ev["rmse_per_dof"].items() if ev["rmse_units"][c] == "deg"]
    assert len(rot) == 11 and ev["cumulative_rmse_deg"] == pytest.approx(sum(rot))
    assert set(ev["activation_sum"]) == {"bifemsh", "vasti", "soleus", "tib_ant"}
    assert all(0 < v <= 2 for v in ev["activation_sum"].values())
    assert (out / "evaluation.md").read_text().startswith("# Evaluation: PPO")
    rollouts = load_rollouts(ev)
    r = rollouts[0]
    assert r.total_reward == pytest.approx(ev["episode_list"][0]["total_reward"])
    np.testing.assert_allclose(np.mean(r.activation[1:, r.muscles.index("soleus_r")]
                                       + r.activation[1:, r.muscles.index("soleus_l")]),
                               ev["episode_list"][0]["activation_sum"]["soleus"])
    # speed: the pelvis' forward displacement over the duration, recomputed from the recording
    e0 = ev["episode_list"][0]
    tx = r.coordinate("pelvis_tx")
    assert e0["speed_m_s"] == pytest.approx((tx[-1] - tx[0]) / (r.n_steps * ev["control_dt_s"]))
    assert e0["walks_10s"] is False and ev["walking_10s"] == 0  # a 40-step episode is no 10 s walk
    assert ev["mean_speed_m_s"] == pytest.approx(np.mean([e["speed_m_s"] for e in ev["episode_list"]]))
    mot = read_mot(out / ev["episode_list"][0]["files"]["mot"])
    assert mot.in_degrees and mot.n_rows == r.coordinates.shape[0]
    np.testing.assert_allclose(mot.column("knee_angle_r"), np.rad2deg(r.coordinate("knee_angle_r")))
    np.testing.assert_allclose(mot.column("pelvis_ty"), r.coordinate("pelvis_ty"))  # metres stay metres
    # deterministic: the same seeds give the same rollouts
    out2 = tmp_path / "ev2"
    assert main(["act", "evaluate", str(tiny_run), "--episodes", "1", "--out", str(out2)]) == 0
    np.testing.assert_array_equal(load_rollouts(load_evaluation(out2))[0].coordinates, r.coordinates)


def test_run_labels(tiny_run: Path, tiny_run_ae: Path, tmp_path: Path) -> None:
    """The label is the kind of the run's encoder copy (RUN/encoder) and its reward, from what act train writes."""
    raw, ae = read_run_config(tiny_run), read_run_config(tiny_run_ae)
    assert raw.encoder is None and run_label(tiny_run) == run_label(raw) == "PPO"
    assert ae.encoder is not None and ae.encoder.kind == "ae" and ae.encoder.path == tiny_run_ae / "encoder"
    assert run_label(tiny_run_ae) == "AE"
    assert run_label(dataclasses.replace(raw, reward="amp")) == "AMP"
    assert run_label(dataclasses.replace(ae, reward="amp")) == "AE-AMP"
    assert run_label(dataclasses.replace(raw, reward="goal")) == "PPO (goal only)"
    res = dataclasses.replace(raw, env_id="musclewalk/ResidualWalk2D-v0")
    assert run_label(res) == "PPO residual" and run_label(dataclasses.replace(res, reward="amp")) == "AMP residual"
    # the run's own copy, never the artifact its config records: without the copy, an error naming it
    moved = Path(shutil.copytree(tiny_run_ae, tmp_path / "ae"))
    shutil.rmtree(moved / "encoder")
    with pytest.raises(FileNotFoundError, match=r"encoder is missing: .*config\.json names the encoder"):
        run_label(moved)
    (moved / "encoder").mkdir()
    (moved / "encoder" / "artifact.json").write_text(json.dumps({"format": 1}))
    with pytest.raises(ValueError, match=r"artifact\.json: field 'kind' is None"):
        run_label(moved)


def test_evaluate_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["act", "evaluate", str(tmp_path), "--episodes", "1"]) == 2
    assert "not a musclewalk run folder" in capsys.readouterr().err


def test_evaluate_env_overrides(tiny_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--env-kwargs`` replaces some of the run's env_kwargs for the evaluation only: a tracking-error
    termination of 1e-6 rad ends every episode at its first step (the run's own config has none), and the
    evaluation records what it replaced; a field the env does not have is an error naming it."""
    out = tmp_path / "ev"
    assert main(["act", "evaluate", str(tiny_run), "--episodes", "2", "--out", str(out),
                 "--env-kwargs", '{"max_tracking_rmse": 1e-6}']) == 0
    ev = load_evaluation(out)
    assert [e["steps"] for e in ev["episode_list"]] == [1, 1]
    assert ev["env_overrides"] == {"max_tracking_rmse": 1e-6} and ev["env_kwargs"]["max_tracking_rmse"] == 1e-6
    assert "max_tracking_rmse" not in read_run_config(tiny_run).env_kwargs  # the run folder is untouched
    capsys.readouterr()
    assert main(["act", "evaluate", str(tiny_run), "--episodes", "1", "--out", str(tmp_path / "bad"),
                 "--env-kwargs", '{"max_tracking_rmsd": 0.5}']) == 2
    assert "max_tracking_rmsd" in capsys.readouterr().err
