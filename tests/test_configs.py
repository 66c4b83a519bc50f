"""musclewalk.configs: atomic writes, dataclass options and config files."""

import dataclasses
import os
import stat

import pytest

from musclewalk.configs import (
    atomic_write_json,
    atomic_write_text,
    dataclass_from_dict,
    load_config,
    reject_unknown_keys,
)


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
    with pytest.raises(ValueError, match=r"bad.json: unknown _Cfg field\(s\) \['zz'\]; valid: \['a', 'b'\]"):
        load_config(_Cfg, tmp_path / "bad.json")


@dataclasses.dataclass(frozen=True)
class _Checked:
    n: int = 1
    widths: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.n, int):
            raise TypeError(f"n must be an int, got {self.n!r}")
        if self.n < 1:
            raise ValueError(f"n must be >= 1, got {self.n}")


def test_dataclass_from_dict_is_the_one_dict_to_dataclass():
    assert dataclass_from_dict(_Checked, {"n": 2, "widths": [3, 4]}) == _Checked(2, (3, 4))  # optional tuple
    with pytest.raises(ValueError, match=r"^cfg.json: unknown _Checked field\(s\) \['m', 'z'\]; valid: \['n', 'w"):
        dataclass_from_dict(_Checked, {"z": 1, "m": 2}, "cfg.json")
    with pytest.raises(TypeError, match=r"^unknown _Checked field\(s\) \['z'\]; valid: .* newer\?$"):
        dataclass_from_dict(_Checked, {"z": 1}, error=TypeError, hint=" newer?")
    # with a source, the dataclass's own checks name it; without, they pass through as they are
    with pytest.raises(ValueError, match=r"^cfg.json: a field has a value of the wrong type for _Checked: n must"):
        dataclass_from_dict(_Checked, {"n": "x"}, "cfg.json")
    with pytest.raises(ValueError, match=r"^cfg.json: n must be >= 1"):
        dataclass_from_dict(_Checked, {"n": 0}, "cfg.json")
    with pytest.raises(TypeError, match=r"^n must be an int"):
        dataclass_from_dict(_Checked, {"n": "x"})
    with pytest.raises(ValueError, match=r"^src: unknown Split field\(s\) \['q'\]"):
        reject_unknown_keys({"a": 1, "q": 2}, {"a", "b"}, "Split", "src")
    reject_unknown_keys({"a": 1}, {"a", "b"}, "Split")
