"""JSON config files (``--config FILE`` of ``act train``, ``see fit``, ``see collect``) that are not valid JSON,
not UTF-8, not an object or hold a value of the wrong type: an error naming the file (CLI: exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest

from musclewalk.cli import main
from musclewalk.configs import load_config, read_json_object
from musclewalk.datasets.collect import CollectConfig

# (id, file content, what the message says)
BAD = [
    ("not-json", b'{"n_epochs": 1,', "not valid JSON"),
    ("truncated", b'{"n_epochs": 1, "n_envs": 2', "not valid JSON"),
    ("a-list", b"[1, 2]", "JSON object"),
    ("a-string", b'"n_epochs"', "JSON object"),
    ("not-utf8", b"\xff\xfe{\x00}\x00", "UTF-8"),
]


def _write(tmp_path: Path, content: bytes) -> Path:
    p = tmp_path / "conf.json"
    p.write_bytes(content)
    return p


@pytest.mark.parametrize(("content", "expected"), [c[1:] for c in BAD], ids=[c[0] for c in BAD])
def test_read_json_object_names_the_file(tmp_path, content, expected):
    p = _write(tmp_path, content)
    with pytest.raises(ValueError) as info:
        read_json_object(p)
    assert str(p) in str(info.value) and expected in str(info.value), str(info.value)


def test_missing_or_directory_config(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"nope\.json does not exist"):
        read_json_object(tmp_path / "nope.json")
    with pytest.raises(FileNotFoundError, match="is a directory"):
        read_json_object(tmp_path)


@pytest.mark.parametrize(("content", "expected"), [c[1:] for c in BAD], ids=[c[0] for c in BAD])
def test_act_train_and_see_fit_config(tmp_path, capsys, content, expected):
    p = _write(tmp_path, content)
    args = ["act", "train", "--env", "musclewalk/Walk2D-v1", "--out", str(tmp_path / "run"), "--config", str(p)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("musclewalk: error: ") and str(p) in err and expected in err, err
    assert not (tmp_path / "run").exists()
    args = ["see", "fit", "--kind", "pca", "--data", str(tmp_path), "--out", str(tmp_path / "enc"), "--config", str(p)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert str(p) in err and expected in err, err


def test_values_of_the_wrong_type_name_the_file(tmp_path, capsys):
    p = _write(tmp_path, b'{"episodes": "many"}')
    with pytest.raises(ValueError, match=r"conf\.json: a field has a value of the wrong type for CollectConfig"):
        load_config(CollectConfig, p)
    p.write_text('{"episodes": 0}')
    with pytest.raises(ValueError, match=r"conf\.json: episodes must be >= 1"):
        load_config(CollectConfig, p)
    p.write_text('{"latent_dim": "eight"}')
    args = ["see", "fit", "--kind", "pca", "--data", str(tmp_path), "--out", str(tmp_path / "enc"), "--config", str(p)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert str(p) in err and "wrong type for PCAConfig" in err, err
