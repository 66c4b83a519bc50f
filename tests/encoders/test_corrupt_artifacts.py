"""Damaged encoder artifacts: every file of the artifact is checked where it is read, and a missing, truncated,
garbled or inconsistent one is a FileNotFoundError / ValueError naming it -- from ``load_encoder``, from
``musclewalk see report`` and from ``musclewalk act train --encoder`` (CLI: ``musclewalk: error: ...``, exit 2)."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from musclewalk.cli import main
from musclewalk.encoders import load_encoder, make_encoder

DIM = 296


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _edit_meta(path: Path, **fields: object) -> None:
    meta = json.loads((path / "artifact.json").read_text())
    meta.update(fields)
    (path / "artifact.json").write_text(json.dumps(meta))


@pytest.fixture(scope="module")
def artifacts(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A tiny PCA and a tiny AE artifact (8-dim codes of random 296-dim data, test metrics recorded)."""
    rng = np.random.default_rng(0)
    x = (rng.normal(size=(200, DIM)) * rng.uniform(0.1, 10.0, DIM)).astype(np.float32)
    root = tmp_path_factory.mktemp("corrupt_enc")
    out = {}
    for kind, cfg in (("pca", {"latent_dim": 8}), ("ae", {"latent_dim": 8, "epochs": 1, "n_layers": 2})):
        enc = make_encoder(kind, cfg).fit(x, x[:50])
        enc.evaluate(x[:50], "test")
        out[kind] = enc.save(root / kind)
    return out


def _damaged(artifacts: dict[str, Path], tmp_path: Path, kind: str, damage: Callable[[Path], None]) -> Path:
    d = Path(shutil.copytree(artifacts[kind], tmp_path / f"{kind}_damaged"))
    damage(d)
    return d


# (id, kind, damage, exception, file named in the message, what the message says was expected)
CASES = [
    ("ae-truncated-weights", "ae", lambda d: _truncate(d / "weights.pt"), ValueError, "weights.pt",
     "torch state_dict"),
    ("ae-garbage-weights", "ae", lambda d: (d / "weights.pt").write_bytes(b"not a torch file" * 8), ValueError,
     "weights.pt", "torch state_dict"),
    ("ae-missing-weights", "ae", lambda d: (d / "weights.pt").unlink(), FileNotFoundError, "weights.pt", "missing"),
    ("pca-truncated-weights", "pca", lambda d: _truncate(d / "pca.joblib"), ValueError, "pca.joblib",
     "scikit-learn PCA"),
    ("pca-wrong-object", "pca", lambda d: __import__("joblib").dump({"a": 1}, d / "pca.joblib"), ValueError,
     "pca.joblib", "not a scikit-learn PCA"),
    ("truncated-normalisation", "pca", lambda d: _truncate(d / "normalisation.npz"), ValueError,
     "normalisation.npz", "mean (I,)"),
    ("garbage-normalisation", "pca", lambda d: (d / "normalisation.npz").write_bytes(b"garbage" * 20), ValueError,
     "normalisation.npz", "mean (I,)"),
    ("normalisation-missing-array", "pca", lambda d: np.savez(d / "normalisation.npz", mean=np.zeros(DIM)),
     ValueError, "normalisation.npz", "'std'"),
    ("normalisation-wrong-shape", "pca",
     lambda d: np.savez(d / "normalisation.npz", mean=np.zeros((DIM, 2)), std=np.ones(DIM), floor=1e-6,
                        constant=np.zeros(DIM, bool)), ValueError, "normalisation.npz", "expected (296,)"),
    ("missing-artifact-json", "pca", lambda d: (d / "artifact.json").unlink(), FileNotFoundError, "artifact.json",
     "is missing"),
    ("malformed-artifact-json", "pca", lambda d: (d / "artifact.json").write_text('{"format": 1, "kind'),
     ValueError, "artifact.json", "not valid JSON"),
    ("artifact-json-not-an-object", "pca", lambda d: (d / "artifact.json").write_text("[1, 2]"), ValueError,
     "artifact.json", "JSON object"),
    ("artifact-json-without-kind", "pca", lambda d: _edit_meta(d, kind=None), ValueError, "artifact.json",
     "field 'kind'"),
    ("artifact-json-bad-input-dim", "pca", lambda d: _edit_meta(d, input_dim="296"), ValueError, "artifact.json",
     "field 'input_dim'"),
    ("artifact-json-latent-mismatch", "pca", lambda d: _edit_meta(d, latent_dim=9), ValueError, "artifact.json",
     "field 'latent_dim'"),
    ("pca-weights-of-another-config", "pca",
     lambda d: _edit_meta(d, latent_dim=9, config={**json.loads((d / "artifact.json").read_text())["config"],
                                                  "latent_dim": 9}),
     ValueError, "pca.joblib", "expected shape (9, 296)"),
]


@pytest.mark.parametrize(("kind", "damage", "exc", "name", "expected"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_load_encoder_names_the_damaged_file(artifacts, tmp_path, kind, damage, exc, name, expected):
    d = _damaged(artifacts, tmp_path, kind, damage)
    with pytest.raises(exc) as info:
        load_encoder(d)
    msg = str(info.value)
    assert str(d / name) in msg and expected in msg, msg


REPORT_CASES = [c for c in CASES if c[0] in ("ae-truncated-weights", "pca-truncated-weights",
                                             "truncated-normalisation", "artifact-json-not-an-object",
                                             "missing-artifact-json")]


@pytest.mark.parametrize(("kind", "damage", "exc", "name", "expected"), [c[1:] for c in REPORT_CASES],
                         ids=[c[0] for c in REPORT_CASES])
def test_see_report_refuses_a_damaged_artifact(artifacts, tmp_path, capsys, kind, damage, exc, name, expected):
    d = _damaged(artifacts, tmp_path, kind, damage)
    assert main(["see", "report", str(d), "--out", str(tmp_path / "rep"), "--no-latent"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("musclewalk: error: ") and str(d / name) in err and expected in err, err
    assert not (tmp_path / "rep").exists()  # nothing reported on an encoder that cannot be loaded


def test_see_report_of_sound_artifacts(artifacts, tmp_path):
    assert main(["see", "report", str(artifacts["pca"]), str(artifacts["ae"]), "--out", str(tmp_path / "rep"),
                 "--no-latent"]) == 0


TRAIN_CASES = [c for c in CASES if c[0] in ("pca-truncated-weights", "truncated-normalisation",
                                            "garbage-normalisation", "artifact-json-without-kind")]


def _tiny_train(encoder, run):
    """``act train`` of a few steps on ``encoder`` into ``run``."""
    return ["act", "train", "--env", "musclewalk/Walk2D-v1", "--encoder", str(encoder), "--out", str(run),
            "--n-envs", "1", "--n-steps", "32", "--batch-size", "32", "--total-timesteps", "32",
            "--max-episode-steps", "20", "--no-progress-bar"]


@pytest.mark.parametrize(("kind", "damage", "exc", "name", "expected"), [c[1:] for c in TRAIN_CASES],
                         ids=[c[0] for c in TRAIN_CASES])
def test_act_train_refuses_a_damaged_encoder(artifacts, tmp_path, capsys, kind, damage, exc, name, expected):
    d = _damaged(artifacts, tmp_path, kind, damage)
    run = tmp_path / "run"
    assert main(_tiny_train(d, run)) == 2
    err = capsys.readouterr().err
    # the run's copy of the artifact (RUN/encoder) is what is checked; the failed start leaves no run behind
    assert err.startswith("musclewalk: error: ") and name in err and expected in err, err
    assert str(run / "encoder" / name) in err or str(d / name) in err, err
    assert not run.exists()


def test_act_train_names_a_malformed_artifact_json(artifacts, tmp_path, capsys):
    d = _damaged(artifacts, tmp_path, "pca", lambda p: (p / "artifact.json").write_text('{"format": 1, "kind'))
    run = tmp_path / "run"
    assert main(_tiny_train(d, run)) == 2
    err = capsys.readouterr().err
    assert "artifact.json" in err and "not valid JSON" in err, err
