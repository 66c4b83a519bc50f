"""musclewalk.configs: atomic writes, dataclass options and config files."""

import dataclasses
import os
import stat

import pytest

from musclewalk.configs import atomic_write_json, atomic_write_text, load_config


@dataclasses.dataclass(frozen=True)
class _Cfg:
    a: int = 1
    b: tuple[str, ...] = ("x",)


def test_atomic_write_leaves_no_temp_file_and_plain_permissions(tmp_path):
    p = atomic_write_text(tmp_path / "sub" / "f.txt", "hello")
    assert p.read_text() == "hello"
    assert [q.name for q in p.parent.iterdir()] == ["f.txt"]
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~mask  # not mkstemp's 0o600


def test_load_config_names_unknown_fields_and_file(tmp_path):
    atomic_write_json(tmp_path / "c.json", {"a": 3, "b": ["p", "q"]})
    assert load_config(_Cfg, tmp_path / "c.json") == _Cfg(3, ("p", "q"))
    atomic_write_json(tmp_path / "bad.json", {"a": 3, "zz": 1})
    with pytest.raises(ValueError, match=r"bad.json: unknown field\(s\) \['zz'\]"):
        load_config(_Cfg, tmp_path / "bad.json")
