"""Validation and keep-best (``act train --eval-freq``): the order of validations, the saved best policy being the
one recorded (re-evaluated by act evaluate on the same seed), early stopping, and the record read back on resume."""

from __future__ import annotations

import json
import math
import shutil

import pytest

from musclewalk.envs.run_folder import BEST_MODEL_FILE, BEST_RECORD_FILE, check_model_file, vecnormalize_for
from musclewalk.training.callbacks import BestPolicyCallback
from musclewalk.training.train import train
from tests.training._helpers import tiny_config


def _entry(steps: int, walking: int, rmse: float) -> dict[str, float]:
    return {"num_timesteps": steps, "walking_10s": walking, "cumulative_rmse_deg": rmse}


def test_more_walking_episodes_beat_a_lower_rmse_and_nan_is_last():
    s = BestPolicyCallback.score
    assert s(_entry(1, 5, 120.0)) > s(_entry(2, 4, 80.0))
    assert s(_entry(1, 5, 90.0)) > s(_entry(2, 5, 95.0))
    assert s(_entry(1, 0, math.nan)) < s(_entry(2, 0, 1e6))
    assert max([_entry(1, 3, 99.0), _entry(2, 4, 130.0), _entry(3, 4, 101.0)], key=s)["num_timesteps"] == 3


def test_patience_needs_validations():
    with pytest.raises(ValueError, match="eval_patience 2 needs eval_freq"):
        tiny_config(eval_patience=2)
    with pytest.raises(ValueError, match="eval_episodes must be >= 1"):
        tiny_config(eval_freq=64, eval_episodes=0)


@pytest.fixture(scope="module")
def validated_run(tmp_path_factory):
    """4 rollouts of 64 steps, validated (1 episode of at most 50 steps) at each rollout start past 64."""
    return train(tiny_config(eval_freq=64, eval_episodes=1, eval_seed=1000), tmp_path_factory.mktemp("v") / "run")


def test_the_saved_best_is_the_recorded_best(validated_run):
    from musclewalk.evaluation.evaluate import evaluate_run

    run = validated_run.run_dir
    rec = json.loads((run / BEST_RECORD_FILE).read_text())
    assert [v["num_timesteps"] for v in rec["validations"]] == [64, 128, 192]
    best = max(rec["validations"], key=BestPolicyCallback.score)
    assert rec["best"]["num_timesteps"] == best["num_timesteps"] and not rec["stopped_early"]
    path = run / BEST_MODEL_FILE
    assert check_model_file(path) == best["num_timesteps"] and vecnormalize_for(path).is_file()
    # the same policy, statistics, env and seed as the validation: act evaluate reads the same tracking error
    ev = json.loads(evaluate_run(run, episodes=1, checkpoint=str(path), seed=1000,
                                 out=run.parent / "ev_best").read_text())
    assert ev["cumulative_rmse_deg"] == pytest.approx(best["cumulative_rmse_deg"], rel=1e-9)
    assert ev["walking_10s"] == best["walking_10s"] == 0  # 50 steps are not 10 s


def test_patience_stops_training(tmp_path, monkeypatch):
    monkeypatch.setattr(BestPolicyCallback, "score", staticmethod(lambda e: (0, 0.0)))  # never a new best
    r = train(tiny_config(eval_freq=64, eval_episodes=1, eval_patience=1), tmp_path / "run")
    rec = json.loads((tmp_path / "run" / BEST_RECORD_FILE).read_text())
    assert [v["num_timesteps"] for v in rec["validations"]] == [64, 128] and rec["stopped_early"]
    assert rec["best"]["num_timesteps"] == 64 and check_model_file(tmp_path / "run" / BEST_MODEL_FILE) == 64
    assert r.num_timesteps < 256  # stopped at the first step after the second validation


def test_a_resumed_run_keeps_the_saved_best(tmp_path, validated_run):
    """Killed between writing the record and the model: the record names a best whose file was not written; the
    run goes on from the validation whose policy the file holds."""
    run = tmp_path / "run"
    shutil.copytree(validated_run.run_dir, run)
    rec = json.loads((run / BEST_RECORD_FILE).read_text())
    saved = check_model_file(run / BEST_MODEL_FILE)
    other = next(v for v in rec["validations"] if v["num_timesteps"] != saved)
    rec["best"] = other
    (run / BEST_RECORD_FILE).write_text(json.dumps(rec))
    cb = BestPolicyCallback(run, lambda: None, 64)
    cb.num_timesteps = 128  # resumed from the checkpoint at 128: the validation at 192 is done again
    cb._on_training_start()
    assert cb.best is not None and cb.best["num_timesteps"] == saved
    assert [v["num_timesteps"] for v in cb.validations] == [64, 128]


def test_validation_leaves_training_unchanged(tmp_path, validated_run):
    """The validation episodes run on their own env and draw no random numbers of PPO's: the same config without
    them trains the same policy, bit for bit."""
    import torch

    from musclewalk.envs.run_folder import MODEL_FILE, load_run

    plain = train(tiny_config(), tmp_path / "plain")
    a = load_run(validated_run.run_dir, validated_run.run_dir / MODEL_FILE).model.policy.state_dict()
    b = load_run(plain.run_dir, plain.run_dir / MODEL_FILE).model.policy.state_dict()
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
