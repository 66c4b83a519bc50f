"""Damaged datasets: a truncated, garbled or mismatched shard (or dataset.json) read by ``load_dataset`` and
``musclewalk see fit --data`` is an error naming the file and what was expected (CLI: exit 2), and ``see collect``
collects a damaged shard again instead of crashing on it."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from musclewalk.cli import main
from musclewalk.datasets.collect import DATASET_FILE, collect, load_dataset, shard_path
from tests.datasets._helpers import TINY


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _rewrite_shard(path: Path, **change: Callable[[np.ndarray], np.ndarray]) -> None:
    with np.load(path) as f:
        arrays = dict(f)
    for k, fn in change.items():
        arrays[k] = fn(arrays[k])
    np.savez(path, **arrays)


def _edit_meta(d: Path, **fields: object) -> None:
    meta = json.loads((d / DATASET_FILE).read_text())
    meta.update(fields)
    (d / DATASET_FILE).write_text(json.dumps(meta))


def _single_array(path: Path) -> None:
    """A plain .npy under the shard's name."""
    with open(path, "wb") as f:
        np.save(f, np.zeros((3, 296), np.float32))


def _shard0(damage: Callable[[Path], None]) -> Callable[[Path], None]:
    return lambda d: damage(shard_path(d, 0))


# (id, damage, file named ("shard0" or "dataset.json"), what the message says)
CASES = [
    ("truncated-shard", _shard0(_truncate), "shard0", "not a readable .npz"),
    ("garbage-shard", _shard0(lambda p: p.write_bytes(b"garbage!" * 64)), "shard0", "observations (n, I) float32"),
    ("empty-shard", _shard0(lambda p: p.write_bytes(b"")), "shard0", "not a readable .npz"),
    ("single-array-shard", _shard0(_single_array), "shard0", "single array"),
    ("shard-missing-array", _shard0(lambda p: np.savez(p, observations=np.zeros((3, 296), np.float32))), "shard0",
     "'episode'"),
    ("shard-fewer-rows", _shard0(lambda p: _rewrite_shard(p, observations=lambda a: a[:5], episode=lambda a: a[:5],
                                                          step=lambda a: a[:5])), "shard0", "rows"),
    ("shard-of-other-episodes", lambda d: shutil.copy(shard_path(d, 1), shard_path(d, 0)), "shard0", "episodes"),
    ("shards-not-a-list", lambda d: _edit_meta(d, shards={"file": "x"}), "dataset.json", "field 'shards'"),
    ("shard-entry-without-file", lambda d: _edit_meta(d, shards=[{"rows": 3}]), "dataset.json", "'shards[0]'"),
]


def _damaged(tiny_dataset: Path, tmp_path: Path, damage: Callable[[Path], None]) -> Path:
    d = Path(shutil.copytree(tiny_dataset, tmp_path / "ds"))
    damage(d)
    return d


def _named(d: Path, which: str) -> str:
    return str(shard_path(d, 0) if which == "shard0" else d / DATASET_FILE)


@pytest.mark.parametrize(("damage", "which", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_load_dataset_names_the_damaged_file(tiny_dataset, tmp_path, damage, which, expected):
    d = _damaged(tiny_dataset, tmp_path, damage)
    with pytest.raises(ValueError) as info:
        load_dataset(d)
    assert _named(d, which) in str(info.value) and expected in str(info.value), str(info.value)


@pytest.mark.parametrize(("damage", "which", "expected"), [c[1:] for c in CASES[:3] + CASES[5:6]],
                         ids=[c[0] for c in CASES[:3] + CASES[5:6]])
def test_see_fit_names_the_damaged_shard(tiny_dataset, tmp_path, capsys, damage, which, expected):
    d = _damaged(tiny_dataset, tmp_path, damage)
    out = tmp_path / "enc"
    assert main(["see", "fit", "--kind", "pca", "--data", str(d), "--out", str(out), "--latent-dim", "4"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("musclewalk: error: ") and _named(d, which) in err and expected in err, err
    assert not out.exists()


def test_see_collect_collects_a_truncated_shard_again(tiny_dataset, tmp_path):
    d = _damaged(tiny_dataset, tmp_path, _shard0(_truncate))
    ref = load_dataset(tiny_dataset)
    r = collect(TINY, d)
    assert (r.shards_written, r.shards_skipped) == (1, 2)
    assert np.array_equal(load_dataset(d).observations, ref.observations)


def test_see_collect_names_a_malformed_dataset_json(tiny_dataset, tmp_path):
    d = _damaged(tiny_dataset, tmp_path, lambda p: (p / DATASET_FILE).write_text('{"format": 1, '))
    with pytest.raises(ValueError) as info:
        collect(TINY, d)
    assert str(d / DATASET_FILE) in str(info.value) and "not valid JSON" in str(info.value)
