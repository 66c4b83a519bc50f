"""Tests for the OpenSim .mot/.sto reader and writer."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from musclewalk.motion import mot as mot_module
from musclewalk.motion.convert import imitation_data_dir
from musclewalk.motion.mot import (
    MotionFileError,
    MotionTable,
    is_rotational,
    read_mot,
    table_from_rollout,
    to_degrees,
    to_radians,
    write_mot,
)

RAW = imitation_data_dir() / "raw"

GOOD = """\
walk
version=1
nRows=3
nColumns=4
inDegrees=yes
Angles are in degrees.
endheader
time\tpelvis_tx\tknee_angle_r\thip_flexion_r
0.00\t0.10\t-5.0\t20.0
0.01\t0.11\t-6.0\t21.0
0.02\t0.12\t-7.0\t22.0
"""


def _write(tmp_path: Path, text: str, name: str = "bad.mot") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _error(path: Path, **kwargs: object) -> MotionFileError:
    with pytest.raises(MotionFileError) as info:
        read_mot(path, **kwargs)  # type: ignore[arg-type]
    return info.value


def _assert_names(e: MotionFileError, path: Path, line: int, column: str | None) -> None:
    msg = str(e)
    assert isinstance(e, ValueError)
    assert str(path) in msg
    assert f":{line}:" in msg
    assert e.line == line
    if column is None:
        assert "column -" in msg
        assert e.column is None
    else:
        assert f"column '{column}'" in msg
        assert e.column is not None and column in e.column


def test_read_good(tmp_path: Path) -> None:
    t = read_mot(_write(tmp_path, GOOD, "good.mot"))
    assert t.name == "walk"
    assert t.columns == ("time", "pelvis_tx", "knee_angle_r", "hip_flexion_r")
    assert t.data.shape == (3, 4) and t.data.dtype == np.float64
    assert t.in_degrees
    assert t.header == {"version": "1"}
    assert t.comments == ("Angles are in degrees.",)
    np.testing.assert_array_equal(t.column("knee_angle_r"), [-5.0, -6.0, -7.0])
    assert not t.data.flags.writeable


@pytest.mark.parametrize("name", ["subject01_walk1_ik.mot", "subject_walk_armless_coordinates.mot"])
def test_round_trip_real_files(tmp_path: Path, name: str) -> None:
    t = read_mot(RAW / name)
    out = tmp_path / "copy.mot"
    write_mot(out, t)
    assert read_mot(out) == t


def test_round_trip_exact_floats(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    data = rng.normal(size=(20, 5)) * 10.0 ** rng.integers(-8, 8, size=(20, 5))
    data[:, 0] = np.cumsum(rng.uniform(1e-3, 2e-2, size=20))
    t = MotionTable("rt", ("time", "a", "b_tx", "c", "d"), data, in_degrees=False,
                    header={"version": "1", "DataType": "double"}, comments=("free text",))
    out = tmp_path / "rt.sto"
    write_mot(out, t)
    back = read_mot(out)
    assert back == t
    assert np.array_equal(back.data, data)
    assert not back.in_degrees


def test_write_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    good = read_mot(_write(tmp_path, GOOD, "good.mot"))
    out = tmp_path / "out.mot"
    write_mot(out, good)
    before = out.read_bytes()

    def boom(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(mot_module.os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        write_mot(out, good.with_data(good.data * 2.0))
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.mot", "out.mot"]  # no temp file left


def test_missing_nrows(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("nRows=3\n", ""))
    e = _error(p)
    _assert_names(e, p, 6, None)  # endheader is now line 6
    assert "nRows" in str(e)


def test_missing_ncolumns(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("nColumns=4\n", ""))
    e = _error(p)
    _assert_names(e, p, 6, None)
    assert "nColumns" in str(e)


def test_missing_endheader(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("endheader\n", ""))
    e = _error(p)
    _assert_names(e, p, len(GOOD.splitlines()) - 1, None)
    assert "endheader" in str(e)


def test_ragged_row_short(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("0.01\t0.11\t-6.0\t21.0", "0.01\t0.11\t-6.0"))
    e = _error(p)
    _assert_names(e, p, 10, "hip_flexion_r")
    assert "ragged" in str(e)


def test_ragged_row_long(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("0.02\t0.12\t-7.0\t22.0", "0.02\t0.12\t-7.0\t22.0\t1.0"))
    e = _error(p)
    assert str(p) in str(e) and ":11:" in str(e) and "column #5" in str(e) and "'hip_flexion_r'" in str(e)


def test_duplicate_column(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("hip_flexion_r\n", "knee_angle_r\n"))
    e = _error(p)
    _assert_names(e, p, 8, "knee_angle_r")
    assert "duplicate" in str(e)


def test_unknown_column(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD)
    e = _error(p, known_columns={"pelvis_tx", "knee_angle_r"})
    _assert_names(e, p, 8, "hip_flexion_r")
    assert "unknown" in str(e)


def test_required_column_missing(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD)
    e = _error(p, required_columns=("ankle_angle_r",))
    _assert_names(e, p, 8, "ankle_angle_r")


def test_non_numeric_value(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("-6.0", "abc"))
    e = _error(p)
    _assert_names(e, p, 10, "knee_angle_r")
    assert "non-numeric" in str(e) and "'abc'" in str(e)


def test_non_finite_value(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("21.0", "nan"))
    _assert_names(_error(p), p, 10, "hip_flexion_r")
    assert np.isnan(read_mot(p, allow_nonfinite=True).data[1, 3])


def test_nrows_mismatch(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("nRows=3", "nRows=4"))
    e = _error(p)
    _assert_names(e, p, 11, "time")
    assert "nRows=4" in str(e)
    p2 = _write(tmp_path, GOOD.replace("nRows=3", "nRows=2"), "bad2.mot")
    _assert_names(_error(p2), p2, 11, "time")


def test_ncolumns_mismatch(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("nColumns=4", "nColumns=5"))
    e = _error(p)
    assert str(p) in str(e) and ":8:" in str(e) and "column #5" in str(e) and "nColumns=5" in str(e)
    p2 = _write(tmp_path, GOOD.replace("nColumns=4", "nColumns=3"), "bad2.mot")
    _assert_names(_error(p2), p2, 8, "hip_flexion_r")


def test_bad_header_value(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("nRows=3", "nRows=three"))
    _assert_names(_error(p), p, 3, None)
    p2 = _write(tmp_path, GOOD.replace("inDegrees=yes", "inDegrees=maybe"), "bad2.mot")
    _assert_names(_error(p2), p2, 5, None)


def test_time_not_increasing(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("0.02\t0.12", "0.01\t0.12"))
    _assert_names(_error(p), p, 11, "time")


def test_first_column_must_be_time(tmp_path: Path) -> None:
    p = _write(tmp_path, GOOD.replace("time\t", "t\t"))
    _assert_names(_error(p), p, 8, "t")


def test_whitespace_separated_and_crlf(tmp_path: Path) -> None:
    text = GOOD.replace("\t", "   ").replace("\n", "\r\n")
    t = read_mot(_write(tmp_path, text, "ws.mot"))
    assert t.columns[-1] == "hip_flexion_r" and t.data.shape == (3, 4)


def test_error_pickles() -> None:
    import pickle

    e = MotionFileError("x.mot", 3, "'a' (#2)", "bad")
    e2 = pickle.loads(pickle.dumps(e))
    assert str(e2) == str(e) and e2.line == 3


def test_is_rotational() -> None:
    assert not is_rotational("time")
    for c in ("pelvis_tx", "pelvis_ty", "pelvis_tz", "foo_tx", "bar_ty", "baz_tz"):
        assert not is_rotational(c)
    for c in ("pelvis_tilt", "knee_angle_r", "lumbar_extension", "knee_angle_r_beta"):
        assert is_rotational(c)


def test_to_radians_rotational_only(tmp_path: Path) -> None:
    t = read_mot(_write(tmp_path, GOOD, "good.mot"))
    r = to_radians(t)
    assert not r.in_degrees
    np.testing.assert_array_equal(r.time, t.time)
    np.testing.assert_array_equal(r.column("pelvis_tx"), t.column("pelvis_tx"))
    np.testing.assert_allclose(r.column("knee_angle_r"), np.deg2rad(t.column("knee_angle_r")))
    assert to_radians(r) is r
    np.testing.assert_allclose(to_degrees(r).data, t.data)


def test_rollout_file_is_opensim_style(tmp_path: Path) -> None:
    time = np.arange(5) * 0.01
    q = np.column_stack([np.linspace(0, 1, 5), np.linspace(0.0, -1.0, 5)])
    table = table_from_rollout(time, ["pelvis_tx", "knee_angle_r"], q, name="rollout")
    out = tmp_path / "rollout.mot"
    write_mot(out, table)
    lines = out.read_text().splitlines()
    assert lines[0] == "rollout"
    assert "inDegrees=yes" in lines and "nRows=5" in lines and "nColumns=3" in lines
    assert lines[lines.index("endheader") + 1] == "time\tpelvis_tx\tknee_angle_r"
    back = read_mot(out)
    assert back.in_degrees
    np.testing.assert_allclose(back.column("knee_angle_r"), np.rad2deg(q[:, 1]))
    np.testing.assert_allclose(back.column("pelvis_tx"), q[:, 0])
    with pytest.raises(ValueError):
        table_from_rollout(time, ["a"], q)


def test_table_validation() -> None:
    with pytest.raises(ValueError):
        MotionTable("x", ("t", "a"), np.zeros((2, 2)))
    with pytest.raises(ValueError):
        MotionTable("x", ("time", "a", "a"), np.zeros((2, 3)))
    with pytest.raises(ValueError):
        MotionTable("x", ("time", "a"), np.zeros((2, 3)))


def test_write_relative_path(tmp_path: Path) -> None:
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path)
        t = table_from_rollout([0.0, 0.1], ["a"], [[0.0], [1.0]])
        write_mot("rel.mot", t)
        assert read_mot("rel.mot") == t
    finally:
        os.chdir(cwd)


def test_a_folder_or_a_missing_file_is_a_clear_error(tmp_path, capsys):
    from musclewalk.cli import main

    with pytest.raises(ValueError, match="is a folder, not an OpenSim"):
        read_mot(tmp_path)
    with pytest.raises(FileNotFoundError, match="no-such.mot does not exist"):
        read_mot(tmp_path / "no-such.mot")
    assert main(["motion", "info", str(tmp_path)]) == 2  # no traceback: the CLI names the folder
    assert "is a folder" in capsys.readouterr().err
