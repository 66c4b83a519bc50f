"""musclewalk.atomic_io: atomic file and folder writes (and their compatibility names in musclewalk.configs)."""

import os
import stat

import pytest

from musclewalk import atomic_io, configs
from musclewalk.atomic_io import atomic_path, atomic_write_bytes, atomic_write_dir, atomic_write_json


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_configs_re_exports_the_same_writers():
    for name in ("atomic_path", "atomic_write", "atomic_write_bytes", "atomic_write_text", "atomic_write_json",
                 "default_mode"):
        assert getattr(configs, name) is getattr(atomic_io, name)


def test_file_writes_replace_atomically_and_clean_up(tmp_path):
    p = atomic_write_json(tmp_path / "a" / "f.json", {"x": [1, 2], "p": tmp_path})
    assert p.read_text() == f'{{\n  "x": [\n    1,\n    2\n  ],\n  "p": "{tmp_path}"\n}}\n'
    (tmp_path / "a" / ".f.json.stale.tmp").write_text("left by a writer killed with -9")
    atomic_write_bytes(p, b"new")
    assert p.read_bytes() == b"new" and [q.name for q in p.parent.iterdir()] == ["f.json"]
    with pytest.raises(RuntimeError), atomic_path(p, ".png") as tmp:
        tmp.write_bytes(b"half")
        raise RuntimeError("interrupted")
    assert p.read_bytes() == b"new" and [q.name for q in p.parent.iterdir()] == ["f.json"]


def test_atomic_write_dir(tmp_path):
    target = tmp_path / "art"

    def write(d):
        (d / "a.txt").write_text("a")
        (d / "sub").mkdir()
        (d / "sub" / "b.txt").write_text("b")  # nested files are fsynced too

    assert atomic_write_dir(target, write) == target
    assert (target / "sub" / "b.txt").read_text() == "b"
    assert stat.S_IMODE(target.stat().st_mode) == 0o777 & ~_umask()  # not mkdtemp's 0o700
    with pytest.raises(FileExistsError, match="is not a replaceable folder; refusing to replace it"):
        atomic_write_dir(target, write)  # not empty, and nothing says it may be replaced
    atomic_write_dir(target, lambda d: (d / "c.txt").write_text("c"), replaceable=lambda p: (p / "a.txt").is_file())
    assert sorted(q.name for q in target.iterdir()) == ["c.txt"]

    def boom(d):
        (d / "partial").write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write_dir(target, boom, replaceable=lambda p: True)
    assert sorted(q.name for q in tmp_path.iterdir()) == ["art"] and (target / "c.txt").is_file()


def test_atomic_write_dir_recovers_from_a_kill_between_the_renames(tmp_path):
    target = tmp_path / "art"
    old = tmp_path / ".art.old-x1"
    (old / "artifact").mkdir(parents=True)
    (old / "artifact" / "kept.txt").write_text("old")
    (tmp_path / ".art.tmp-x2").mkdir()
    with pytest.raises(FileExistsError, match="is not an encoder artifact"):  # the old folder is put back first
        atomic_write_dir(target, lambda d: None, what="an encoder artifact")
    assert (target / "kept.txt").read_text() == "old"
    assert sorted(q.name for q in tmp_path.iterdir()) == ["art"]


def test_remove_temp_files_only_takes_hidden_temporaries(tmp_path):
    from musclewalk.atomic_io import remove_temp_files

    for name in (".model.zip.x1y2.tmp", "notes.tmp", ".hidden.json", "model.zip"):
        (tmp_path / name).write_text("x")
    assert [p.name for p in remove_temp_files(tmp_path)] == [".model.zip.x1y2.tmp"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [".hidden.json", "model.zip", "notes.tmp"]
    assert remove_temp_files(tmp_path / "absent") == []
