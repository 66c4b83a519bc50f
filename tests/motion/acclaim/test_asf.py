"""ASF stage: each section handler on hand-written lines, :func:`read_asf` on a hand-written file with
hand-derived SI values, and malformed sections (the error names the file, the line and the section)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from musclewalk.motion.acclaim import AcclaimFileError, read_asf
from musclewalk.motion.acclaim._common import tokens
from musclewalk.motion.acclaim.asf import _SECTION_HANDLERS, _AsfState, _Line, _RawRoot

# ------------------------------------------------------------------------------------------------------
# Section handlers, one at a time


def _feed(st: _AsfState, section: str, *lines: str) -> None:
    """Hand ``lines`` (numbered from 1) to the handler of the parser's current section."""
    st.section = section
    for i, raw in enumerate(lines, start=1):
        _SECTION_HANDLERS[st.section](st, _Line(i, tokens(raw), raw))


def _handler_error(section: str, *lines: str, root: bool = False) -> AcclaimFileError:
    st = _AsfState(Path("hand.asf"))
    if root:
        st.root = _RawRoot(line=0)
    with pytest.raises(AcclaimFileError) as info:
        _feed(st, section, *lines)
    return info.value


def test_there_is_one_handler_per_section() -> None:
    assert {":units", ":root", ":bonedata", ":hierarchy"} <= set(_SECTION_HANDLERS)
    assert ":documentation" not in _SECTION_HANDLERS  # free text: skipped


def test_units_handler() -> None:
    st = _AsfState(Path("hand.asf"))
    assert st.units == {"mass": 1.0, "length": 1.0} and st.angle_unit == "deg"  # the defaults
    _feed(st, ":units", "  mass 2.5", "  length 0.45", "  angle rad", "  weight 3  # not in the spec: ignored")
    assert st.units == {"mass": 2.5, "length": 0.45} and st.angle_unit == "rad"
    _feed(st, ":units", "angle degrees")
    assert st.angle_unit == "deg"


@pytest.mark.parametrize(
    ("lines", "line", "reason"),
    [
        (("mass 1", "length 0"), 2, "length '0' must be a positive number"),
        (("mass",), 1, "'mass' needs one value, got 0"),
        (("length 1 2",), 1, "'length' needs one value, got 2"),
        (("length x",), 1, "length: non-numeric value 'x'"),
        (("length inf",), 1, "length: non-finite value 'inf'"),
        (("angle grad",), 1, "angle unit must be 'deg' or 'rad', got 'grad'"),
    ],
)
def test_units_handler_errors(lines: tuple[str, ...], line: int, reason: str) -> None:
    e = _handler_error(":units", *lines)
    assert (e.line, e.section, e.reason) == (line, ":units", reason)
    assert str(e) == f"hand.asf:{line}: section :units: {reason}"


def test_root_handler() -> None:
    st = _AsfState(Path("hand.asf"))
    st.root = _RawRoot(line=10)
    assert (st.root.order, st.root.axis, st.root.position, st.root.orientation) == (
        None, "XYZ", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # the defaults
    _feed(st, ":root", "order TX TY TZ RZ RY RX", "axis zyx", "position 1 2 3", "orientation (0, 90, 0)")
    assert st.root.order == ("tx", "ty", "tz", "rz", "ry", "rx")  # lower case, file order
    assert st.root.axis == "ZYX"
    assert st.root.position == (1.0, 2.0, 3.0)  # file units: converted by read_asf
    assert st.root.orientation == (0.0, 90.0, 0.0)


@pytest.mark.parametrize(
    ("line", "reason"),
    [
        ("order TX TW", "order tokens must be among TX TY TZ RX RY RZ, got 'TX TW'"),
        ("order", "order tokens must be among TX TY TZ RX RY RZ, got ''"),
        ("order TX TX", "duplicate token in order 'TX TX'"),
        ("axis XYQ", "axis: rotation order 'XYQ' is not a permutation of XYZ"),
        ("axis X Y Z", "axis needs one rotation-order token, e.g. XYZ"),
        ("position 1 2", "position needs 3 values, got 2"),
        ("orientation 0 nan 0", "orientation: non-finite value 'nan'"),
        ("scale 2", "unknown :root field 'scale'"),
    ],
)
def test_root_handler_errors(line: str, reason: str) -> None:
    e = _handler_error(":root", "order TX TY TZ", line, root=True)
    assert (e.line, e.section, e.reason) == (2, ":root", reason)


BONE_BLOCK = (
    "begin",                   # 1
    "  id 7",                  # 2
    "  name femur",            # 3
    "  direction 0 -1 0",      # 4
    "  length 2.5",            # 5
    "  axis 0 0 20 XYZ",       # 6
    "  dof rx ry",             # 7
    "  limits (-160.0 20.0)",  # 8
    "         (-inf inf)",     # 9: continuation line
    "  bodymass 3.0",          # 10: ignored
    "end",                     # 11
)


def test_bonedata_handler() -> None:
    st = _AsfState(Path("hand.asf"))
    _feed(st, ":bonedata", *BONE_BLOCK, "begin", "  name knee", "end")
    assert st.bone is None and [b.name for b in st.bones] == ["femur", "knee"]
    b = st.bones[0]
    assert (b.line, b.end_line, b.id, b.name) == (1, 11, 7, "femur")
    assert b.direction == (0.0, -1.0, 0.0) and b.length == 2.5  # as written (file units)
    assert b.axis == (0.0, 0.0, 20.0) and b.axis_order == "XYZ"  # as written (file angle unit)
    assert b.dof == ("rx", "ry")
    assert b.limits == [-160.0, 20.0, -math.inf, math.inf] and b.limits_line == 8
    knee = st.bones[1]
    assert (knee.line, knee.end_line, knee.id, knee.dof, knee.limits) == (12, 14, None, (), None)


@pytest.mark.parametrize(
    ("replace", "new", "section", "reason"),
    [
        (2, "  id 7.5", ":bonedata, bone at line 1", "id: non-integer value '7.5'"),  # before its name
        (4, "  direction 0 -1", ":bonedata, bone 'femur'", "direction needs 3 values, got 2"),
        (5, "  length -1", ":bonedata, bone 'femur'", "length '-1' must be >= 0"),
        (6, "  axis 0 0 20", ":bonedata, bone 'femur'", "axis needs 3 values and a rotation order, got '0 0 20'"),
        (7, "  dof rx tx", ":bonedata, bone 'femur'", "dof 'tx' (bone translation/stretch) is not supported"),
        (7, "  dof rw", ":bonedata, bone 'femur'", "unknown dof 'rw' (expected rx, ry, rz)"),
        (7, "  dof rx rx", ":bonedata, bone 'femur'", "duplicate dof in 'rx rx'"),
        (8, "  limits (-160 twenty)", ":bonedata, bone 'femur'", "limits: non-numeric value 'twenty'"),
        (10, "  colour red", ":bonedata, bone 'femur'", "unknown bone field 'colour'"),
        (11, "begin", ":bonedata, bone 'femur'", "'begin' inside a bone (missing 'end')"),
    ],
)
def test_bonedata_handler_errors(replace: int, new: str, section: str, reason: str) -> None:
    lines = list(BONE_BLOCK)
    lines[replace - 1] = new
    e = _handler_error(":bonedata", *lines)
    assert (e.line, e.section, e.reason) == (replace, section, reason)


def test_bonedata_handler_needs_begin() -> None:
    e = _handler_error(":bonedata", "  name femur")
    assert (e.line, e.section, e.reason) == (1, ":bonedata", "expected 'begin', got 'name femur'")


def test_hierarchy_handler() -> None:
    st = _AsfState(Path("hand.asf"))
    _feed(st, ":hierarchy", "begin", "  root a c", "  a b", "end")
    assert st.hierarchy == [(2, ["root", "a", "c"]), (3, ["a", "b"])]
    assert st.section == ":hierarchy-done" and not st.in_block
    with pytest.raises(AcclaimFileError) as info:
        _SECTION_HANDLERS[st.section](st, _Line(5, ["c", "d"], "  c d"))
    assert (info.value.line, info.value.section, info.value.reason) == (5, ":hierarchy", "text after 'end': 'c d'")


@pytest.mark.parametrize(
    ("lines", "line", "reason"),
    [
        (("root a",), 1, "expected 'begin', got 'root a'"),
        (("begin", "root a", "a"), 3, "line 'a' names a parent but no children"),
    ],
)
def test_hierarchy_handler_errors(lines: tuple[str, ...], line: int, reason: str) -> None:
    e = _handler_error(":hierarchy", *lines)
    assert (e.line, e.section, e.reason) == (line, ":hierarchy", reason)


# ------------------------------------------------------------------------------------------------------
# read_asf on a whole hand-written file

HAND_ASF = """\
# hand-written: lengths in units of 0.5 inch, angles in degrees
:version 1.10
:name tiny skel
:units
  mass 2.5
  length 0.5
  angle deg
:documentation
  free text, with begin and end: not parsed
:root
  order TX TY TZ RZ RY RX
  axis ZYX
  position 1 2 3
  orientation 0 90 0
:bonedata
  begin
    id 1
    name a
    direction 0 3 4
    length 2
    axis 90 0 0 XYZ
    dof rx rz
    limits (-90 90)
           (-inf inf)
    bodymass 3.0
  end
  begin
    id 2
    name b
    direction 1 0 0
    length 1
    axis 0 0 0 XYZ
  end
  begin
    name c
    direction 0 -1 0
    length 4
    axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root a c
    a b
  end
"""
MPU = 0.0254 / 0.5
"""Metres per unit of HAND_ASF (VICON/CMU: inches times ``length``)."""


def _write(tmp_path: Path, text: str, name: str = "hand.asf") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _edit(text: str, line: int, new: str | None) -> str:
    """``text`` with (1-based) ``line`` replaced by ``new`` (deleted if ``None``)."""
    lines = text.splitlines()
    if new is None:
        del lines[line - 1]
    else:
        lines[line - 1] = new
    return "\n".join(lines) + "\n"


def test_read_asf_hand_written(tmp_path: Path) -> None:
    sk = read_asf(_write(tmp_path, HAND_ASF))
    assert sk.path == str(tmp_path / "hand.asf") and sk.name == "tiny skel"
    assert (sk.mass_unit, sk.length_unit, sk.angle_unit) == (2.5, 0.5, "deg")
    assert sk.metres_per_unit == pytest.approx(0.0508)
    # :root: position in m, orientation in rad
    assert sk.root.order == ("tx", "ty", "tz", "rz", "ry", "rx") and sk.root.axis_order == "ZYX"
    np.testing.assert_allclose(sk.root.position, [0.0508, 0.1016, 0.1524])
    np.testing.assert_allclose(sk.root.orientation, [0.0, math.pi / 2, 0.0])
    # hierarchy order: the root's children (a, c), then a's (b)
    assert sk.bone_names == ("a", "c", "b")
    assert sk.children("root") == ("a", "c") and sk.children("a") == ("b",) and sk.children("b") == ()
    a, b, c = sk.bones["a"], sk.bones["b"], sk.bones["c"]
    assert (a.parent, b.parent, c.parent) == ("root", "a", "root")
    assert (a.id, b.id, c.id) == (1, 2, None) and (a.line, b.line, c.line) == (16, 27, 34)
    np.testing.assert_allclose(a.direction, [0.0, 0.6, 0.8])  # (0, 3, 4) / 5
    assert a.length == pytest.approx(2 * 0.0508) and c.length == pytest.approx(4 * 0.0508)
    np.testing.assert_allclose(a.axis, [math.pi / 2, 0, 0])
    np.testing.assert_allclose(a.local_frame, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)  # Rx(90 deg)
    assert a.dof == ("rx", "rz") and b.dof == ()
    np.testing.assert_allclose(a.limits, [[-math.pi / 2, math.pi / 2], [-math.inf, math.inf]])
    assert b.limits.shape == (0, 2)
    assert sk.n_values("root") == 6 and sk.n_values("a") == 2 and sk.n_values("b") == 0
    assert not a.direction.flags.writeable and not sk.root.position.flags.writeable
    with pytest.raises(TypeError):
        sk.bones["d"] = a  # type: ignore[index]


def test_read_asf_radians_and_metres_per_unit(tmp_path: Path) -> None:
    text = HAND_ASF.replace("angle deg", "angle rad").replace("orientation 0 90 0", "orientation 0 1.5 0")
    text = text.replace("axis 90 0 0 XYZ", "axis 0.25 0 0 XYZ").replace("(-90 90)", "(-1 1)")
    sk = read_asf(_write(tmp_path, text), metres_per_unit=0.01)
    assert sk.angle_unit == "rad" and sk.metres_per_unit == 0.01
    np.testing.assert_allclose(sk.root.orientation, [0, 1.5, 0])
    np.testing.assert_allclose(sk.root.position, [0.01, 0.02, 0.03])
    np.testing.assert_allclose(sk.bones["a"].axis, [0.25, 0, 0])
    np.testing.assert_allclose(sk.bones["a"].limits[0], [-1, 1])
    assert sk.bones["a"].length == pytest.approx(0.02)
    with pytest.raises(ValueError, match=r"metres_per_unit must be > 0, got 0\.0"):
        read_asf(_write(tmp_path, HAND_ASF), metres_per_unit=0.0)


def test_read_asf_root_defaults(tmp_path: Path) -> None:
    text = _edit(_edit(_edit(HAND_ASF, 14, None), 13, None), 12, None)  # no axis / position / orientation
    sk = read_asf(_write(tmp_path, text))
    assert sk.root.axis_order == "XYZ"
    np.testing.assert_array_equal(sk.root.position, [0, 0, 0])
    np.testing.assert_array_equal(sk.root.orientation, [0, 0, 0])


# ------------------------------------------------------------------------------------------------------
# Malformed sections: the error names the file, the line and the section


@pytest.mark.parametrize(
    ("edits", "line", "section", "reason"),
    [
        # a malformed :root line
        ([(13, "  position 1 2")], 13, ":root", "position needs 3 values, got 2"),
        # a malformed :units line
        ([(6, "  length -0.5")], 6, ":units", "length '-0.5' must be a positive number"),
        # text before the first section
        ([(1, "units")], 1, "header", "expected a ':keyword', got 'units'"),
        # one limits pair for two dofs (the continuation line dropped)
        ([(24, None)], 23, ":bonedata, bone 'a'", "limits: 2 values for 2 dof (expected 4)"),
        # a's 'end' dropped: b's 'begin' is inside a
        ([(26, None)], 26, ":bonedata, bone 'a'", "'begin' inside a bone (missing 'end')"),
        # c's 'end' dropped: the next section closes an open bone
        ([(39, None)], 39, ":bonedata, bone at line 34", "'begin' without 'end'"),
        # the hierarchy's 'end' dropped: the end of the file closes an open block
        ([(44, None)], 43, ":hierarchy", "'begin' without 'end'"),
        # incomplete bone: no length (reported at its 'end')
        ([(37, None)], 38, ":bonedata, bone 'c'", "missing 'length'"),
        ([(36, "    direction 0 0 0")], 34, ":bonedata, bone 'c'", "direction is the zero vector"),
        ([(35, "    name a")], 34, ":bonedata, bone 'a'", "duplicate bone name (also at line 16)"),
        ([(35, "    name ROOT")], 34, ":bonedata, bone 'ROOT'", "'root' is reserved for the :root section"),
        ([(11, None)], 10, ":root", "missing 'order' line"),
        ([(43, "    a b x")], 43, ":hierarchy", "unknown bone 'x'"),
        ([(43, "    a b c")], 43, ":hierarchy", "bone 'c' has two parents ('root' at line 42 and 'a')"),
        ([(42, "    root a")], 34, ":bonedata, bone 'c'", "bone is not in the :hierarchy"),
        ([(42, "    root a"), (43, "    a b\n    c c")], 44, ":hierarchy",
         "bone 'c' is not connected to the root (cycle)"),
        ([(44, "  end\n  root a")], 45, ":hierarchy", "text after 'end': 'root a'"),
        ([(44, "  end\n:units")], 45, ":units", "duplicate section (first at line 4)"),
    ],
)
def test_malformed_section_names_file_and_line(
    tmp_path: Path, edits: list[tuple[int, str | None]], line: int, section: str, reason: str
) -> None:
    text = HAND_ASF
    for ln, new in sorted(edits, reverse=True):  # from the bottom up: line numbers above stay valid
        text = _edit(text, ln, new)
    p = _write(tmp_path, text, "bad.asf")
    with pytest.raises(AcclaimFileError) as info:
        read_asf(p)
    e = info.value
    assert str(e) == f"{p}:{line}: section {section}: {reason}"
    assert (e.path, e.line, e.section, e.reason) == (str(p), line, section, reason)


def test_missing_sections_are_reported_at_the_last_line(tmp_path: Path) -> None:
    lines = HAND_ASF.splitlines()
    p = _write(tmp_path, "\n".join(lines[:39]) + "\n", "nohier.asf")  # lines 40-44 (:hierarchy) dropped
    with pytest.raises(AcclaimFileError, match=rf"^{p}:39: section :hierarchy: missing :hierarchy section$"):
        read_asf(p)
    p = _write(tmp_path, "", "empty.asf")
    with pytest.raises(AcclaimFileError, match=rf"^{p}:1: section :root: missing :root section$"):
        read_asf(p)
