"""Damaged run folders: ``load_run`` (``act evaluate``) and ``act train --resume`` check every file they read,
and a missing, truncated or mismatched one is a FileNotFoundError / ValueError naming it (CLI: ``musclewalk:
error: ...``, exit 2) -- never a pickle / zip traceback, never a policy run without the VecNormalize statistics
or the encoder its config records."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from musclewalk.cli import main
from musclewalk.training.run import load_run
from musclewalk.training.train import TrainResult, train
from tests.training._helpers import tiny_config


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


@pytest.fixture(scope="module")
def raw(tmp_path_factory: pytest.TempPathFactory) -> TrainResult:
    """A finished raw-observation run (VecNormalize): model.zip, vecnormalize.pkl, checkpoints at 64..192."""
    return train(tiny_config(), tmp_path_factory.mktemp("corrupt_raw") / "run")


@pytest.fixture(scope="module")
def encoded(tmp_path_factory: pytest.TempPathFactory) -> TrainResult:
    """A finished run on a frozen PCA encoder (no VecNormalize); the source artifact stays where it was."""
    from musclewalk.encoders import make_encoder

    root = tmp_path_factory.mktemp("corrupt_enc_run")
    x = np.random.default_rng(0).normal(size=(200, 296)).astype(np.float32)
    enc = make_encoder("pca", {"latent_dim": 8}).fit(x, x[:50]).save(root / "pca8")
    return train(tiny_config(encoder=str(enc), total_timesteps=64, checkpoint_freq=64), root / "run")


def _copy(res: TrainResult, tmp_path: Path, damage: Callable[[Path], None]) -> Path:
    run = Path(shutil.copytree(res.run_dir, tmp_path / "run"))
    damage(run)
    return run


def _only_checkpoint(name: str, damage: Callable[[Path], None]) -> Callable[[Path], None]:
    """Remove the final model (as if training was killed) and damage checkpoint file ``name``."""
    def f(run: Path) -> None:
        (run / "model.zip").unlink()
        (run / "vecnormalize.pkl").unlink()
        damage(run / "checkpoints" / name)
    return f


def _flip_bytes(path: Path) -> None:
    """Corrupt the data of one member (the zip's directory stays intact: only the CRC check finds it)."""
    data = bytearray(path.read_bytes())
    i = data.find(b"policy.pth") + 200  # inside the first member after its local header
    data[i : i + 8] = bytes(b ^ 0xFF for b in data[i : i + 8])
    path.write_bytes(bytes(data))


# (id, damage, exception, file named, what the message says)
RAW_CASES = [
    ("truncated-vecnormalize", lambda r: _truncate(r / "vecnormalize.pkl"), ValueError, "vecnormalize.pkl",
     "VecNormalize"),
    ("garbage-vecnormalize", lambda r: (r / "vecnormalize.pkl").write_bytes(b"garbage"), ValueError,
     "vecnormalize.pkl", "VecNormalize"),
    ("truncated-model", lambda r: _truncate(r / "model.zip"), ValueError, "model.zip", "'policy.pth'"),
    ("corrupt-model-member", lambda r: _flip_bytes(r / "model.zip"), ValueError, "model.zip", "corrupt"),
    ("truncated-checkpoint", _only_checkpoint("ppo_192_steps.zip", _truncate), ValueError,
     "checkpoints/ppo_192_steps.zip", "'policy.pth'"),
    ("truncated-checkpoint-vecnormalize", _only_checkpoint("vecnormalize_192_steps.pkl", _truncate), ValueError,
     "checkpoints/vecnormalize_192_steps.pkl", "VecNormalize"),
    ("missing-vecnormalize", lambda r: (r / "vecnormalize.pkl").unlink(), FileNotFoundError, "vecnormalize.pkl",
     "obs_normalization 'vecnormalize'"),
    ("missing-checkpoint-vecnormalize", _only_checkpoint("vecnormalize_192_steps.pkl", lambda p: p.unlink()),
     FileNotFoundError, "checkpoints/vecnormalize_192_steps.pkl", "obs_normalization 'vecnormalize'"),
    ("malformed-config", lambda r: (r / "config.json").write_text('{"env_id": '), ValueError, "config.json",
     "not valid JSON"),
    ("config-missing-field", lambda r: _edit_config(r, obs_normalization=None), ValueError, "config.json",
     "field 'obs_normalization' is missing"),
    ("config-ill-typed-field", lambda r: _edit_config(r, action_transform="squash"), ValueError, "config.json",
     "field 'action_transform' is 'squash', expected one of ['clip', 'tanh']"),
]


def _edit_config(run: Path, **fields: object) -> None:
    """Set (None: remove) fields of RUN/config.json."""
    path = run / "config.json"
    cfg = json.loads(path.read_text())
    for k, v in fields.items():
        if v is None:
            del cfg[k]
        else:
            cfg[k] = v
    path.write_text(json.dumps(cfg))


@pytest.mark.parametrize(("damage", "exc", "name", "expected"), [c[1:] for c in RAW_CASES],
                         ids=[c[0] for c in RAW_CASES])
def test_load_run_names_the_damaged_file(raw, tmp_path, damage, exc, name, expected):
    run = _copy(raw, tmp_path, damage)
    with pytest.raises(exc) as info:
        load_run(run)
    msg = str(info.value)
    assert str(run / name) in msg and expected in msg, msg


def test_act_evaluate_names_the_damaged_file(raw, tmp_path, capsys):
    run = _copy(raw, tmp_path, lambda r: _truncate(r / "vecnormalize.pkl"))
    assert main(["act", "evaluate", str(run), "--episodes", "1", "--max-steps", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("musclewalk: error: ") and str(run / "vecnormalize.pkl") in err, err
    run2 = _copy(raw, tmp_path / "b", lambda r: (r / "vecnormalize.pkl").unlink())
    assert main(["act", "evaluate", str(run2), "--episodes", "1", "--max-steps", "2"]) == 2
    err = capsys.readouterr().err
    assert str(run2 / "vecnormalize.pkl") in err and "is missing" in err, err


def test_sound_run_and_helpers(raw):
    from musclewalk.encoders.base import ARTIFACT_FILE
    from musclewalk.envs.run_folder import ENCODER_ARTIFACT_FILE
    from musclewalk.training.run import check_model_file, read_train_config, read_vecnormalize

    run = raw.run_dir
    loaded = load_run(run)
    assert loaded.vecnormalize is not None and loaded.vecnormalize.obs_rms.mean.shape == (298,)
    # one record, two readings: the consumers' typed view and training's TrainConfig
    assert read_train_config(run) == tiny_config().resolved()
    c = loaded.config
    assert (c.env_id, c.action_transform, c.max_episode_steps, c.obs_normalization, c.encoder) == (
        "musclewalk/Walk2D-v1", "clip", 50, "vecnormalize", None)
    assert c.record == read_train_config(run).to_dict() and loaded.observation_size == 298
    assert ENCODER_ARTIFACT_FILE == ARTIFACT_FILE
    assert check_model_file(run / "model.zip") == 256
    assert read_vecnormalize(run / "vecnormalize.pkl").venv is None


def test_vecnormalize_of_another_env_is_refused(raw, tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from musclewalk.envs.make import make_env
    from musclewalk.training.run import load_vecnormalize

    venv = DummyVecEnv([lambda: make_env("musclewalk/Walk2D-v1")])  # 296 entries, the run's env has 298
    try:
        with pytest.raises(ValueError, match=r"vecnormalize\.pkl: VecNormalize statistics of \(298,\)"):
            load_vecnormalize(raw.run_dir / "vecnormalize.pkl", venv)
    finally:
        venv.close()


def test_missing_encoder_copy_is_not_replaced_by_the_recorded_path(encoded, tmp_path):
    run = _copy(encoded, tmp_path, lambda r: shutil.rmtree(r / "encoder"))
    # the source artifact still exists: the model file's stored policy kwargs would silently load it
    with pytest.raises(FileNotFoundError) as info:
        load_run(run)
    assert str(run / "encoder") in str(info.value) and "names the encoder" in str(info.value)


@pytest.mark.parametrize(("name", "expected"), [("pca.joblib", "scikit-learn PCA"),
                                                ("normalisation.npz", "normalisation"),
                                                ("artifact.json", "not valid JSON")])
def test_damaged_encoder_copy_is_named(encoded, tmp_path, name, expected):
    run = _copy(encoded, tmp_path, lambda r: _truncate(r / "encoder" / name))
    with pytest.raises(ValueError) as info:
        load_run(run)
    assert str(run / "encoder" / name) in str(info.value) and expected in str(info.value), str(info.value)


RESUME_CASES = [c for c in RAW_CASES if c[0] in ("truncated-vecnormalize", "truncated-model",
                                                 "truncated-checkpoint", "truncated-checkpoint-vecnormalize")]


@pytest.mark.parametrize(("damage", "exc", "name", "expected"), [c[1:] for c in RESUME_CASES],
                         ids=[c[0] for c in RESUME_CASES])
def test_act_train_resume_names_the_damaged_file(raw, tmp_path, capsys, damage, exc, name, expected):
    run = _copy(raw, tmp_path, damage)
    assert main(["act", "train", "--resume", str(run), "--total-timesteps", "320", "--no-progress-bar"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("musclewalk: error: ") and str(run / name) in err and expected in err, err
