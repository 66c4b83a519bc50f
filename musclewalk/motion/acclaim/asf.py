"""Acclaim ASF skeleton parsing: :func:`read_asf` and the skeleton data classes.

What is read, section by section (each section's lines go to one small handler, ``_SECTION_HANDLERS``):

* ``:units``: ``mass``, ``length`` (a number) and ``angle`` (``deg`` or ``rad``). All angles in the ASF
  (bone ``axis``, root ``orientation``, rotational ``limits``) and, unless the AMC says ``:DEGREES`` /
  ``:RADIANS``, in the AMC are in that unit.
* **Length unit.** The values are converted to metres with ``metres_per_unit``. By default this is
  ``0.0254 / length``: the VICON/CMU convention is that lengths are inches multiplied by the ``length``
  value. The CMU FAQ (mocap.cs.cmu.edu/faqs.php) gives ``(1.0/0.45)*2.54/100 = 0.056444`` m per unit for
  ``length 0.45``. Pass ``metres_per_unit`` for files that follow another convention.
* ``:root``: ``order`` (the AMC root columns, e.g. ``TX TY TZ RX RY RZ``, and the order in which the root
  rotations are applied about fixed axes), ``axis`` (rotation order of ``orientation``), ``position`` and
  ``orientation`` (a preset offset: root rotation ``O @ M``, root position ``position + T``; VICON writes
  zeros).
* ``:bonedata``: ``begin``/``end`` blocks with ``id``, ``name``, ``direction`` (unit vector in world axes in
  the rest pose), ``length``, ``axis ax ay az ORDER`` (the bone's local frame ``C``: rotations about X, Y, Z
  by ``ax``, ``ay``, ``az``, applied in ``ORDER`` about fixed axes), ``dof`` (``rx``/``ry``/``rz`` in the
  order of the AMC values) and ``limits`` (one ``(lo hi)`` pair per dof, stored, not enforced).
  ``bodymass`` / ``cofmass`` are ignored. Bone translation/stretch dofs (``tx``, ``ty``, ``tz``, ``l``) are
  not supported.
* ``:hierarchy``: ``begin``/``end`` with lines ``parent child child ...``.
* ``#`` starts a comment; commas and parentheses count as spaces. Other sections (``:version``, ``:name``,
  ``:documentation``, ``:skin`` ...) are kept or skipped.

Reading happens in three steps: the sections are parsed into raw records (file units, line numbers kept), the
records are checked (required sections, complete and unique bones, limits per dof, a hierarchy that reaches
every bone from the root), then converted to SI units (m, rad) in hierarchy order.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from musclewalk.motion.acclaim._common import (
    ErrorFactory,
    FloatArray,
    euler_matrix,
    order_token,
    parse_float,
    parses,
    read_lines,
    read_only,
    tokens,
)
from musclewalk.motion.acclaim.errors import AcclaimFileError

__all__ = ["INCH", "AsfBone", "AsfRoot", "AsfSkeleton", "read_asf"]

INCH = 0.0254
"""Metres per inch."""

_ROOT_TOKENS = ("tx", "ty", "tz", "rx", "ry", "rz")
_BONE_DOFS = ("rx", "ry", "rz")
_UNIQUE_SECTIONS = (":units", ":root", ":bonedata", ":hierarchy")
_REQUIRED_SECTIONS = (":root", ":bonedata", ":hierarchy")


# ------------------------------------------------------------------------------------------------------
# Data classes


@dataclass(frozen=True)
class AsfRoot:
    """The ``:root`` section, in SI units.

    Attributes:
        order: the AMC root columns, lower case (e.g. ``("tx", "ty", "tz", "rx", "ry", "rz")``); the
            rotation tokens also give the order in which the root rotations are applied (fixed axes).
        axis_order: rotation order of ``orientation`` (e.g. ``"XYZ"``).
        position: shape ``(3,)``, preset root translation (m).
        orientation: shape ``(3,)``, preset rotations about X, Y, Z (rad).
    """

    order: tuple[str, ...]
    axis_order: str
    position: FloatArray
    orientation: FloatArray


@dataclass(frozen=True)
class AsfBone:
    """One bone of the ``:bonedata`` section, in SI units.

    Attributes:
        name: bone name.
        id: the ``id`` field, or ``None``.
        direction: shape ``(3,)``, unit vector from the bone's start to its end in world axes (rest pose).
        length: m.
        axis: shape ``(3,)``, rotations about X, Y, Z (rad) giving the bone's local frame ``C``.
        axis_order: the order in which ``axis`` is applied (fixed axes), e.g. ``"XYZ"``.
        dof: the bone's degrees of freedom in AMC column order, subset of ``rx ry rz``.
        limits: shape ``(len(dof), 2)``, rad (``inf`` allowed); ``nan`` where the file gives none.
        parent: ``"root"`` or the parent bone's name.
        line: line of the bone's ``begin``.
    """

    name: str
    id: int | None
    direction: FloatArray
    length: float
    axis: FloatArray
    axis_order: str
    dof: tuple[str, ...]
    limits: FloatArray
    parent: str
    line: int

    @property
    def local_frame(self) -> FloatArray:
        """``C``: shape ``(3, 3)``, the bone's local axes (columns) in world axes in the rest pose."""
        return euler_matrix(self.axis_order, self.axis)


@dataclass(frozen=True)
class AsfSkeleton:
    """An ASF skeleton.

    Attributes:
        path: the file.
        name: the ``:name`` field ("" if absent).
        length_unit: the ``:units length`` value as written.
        mass_unit: the ``:units mass`` value as written.
        angle_unit: ``"deg"`` or ``"rad"``.
        metres_per_unit: metres per file length unit used for the conversion.
        root: the root section.
        bones: bone name -> bone, parents before children (hierarchy order). Read-only.
    """

    path: str
    name: str
    length_unit: float
    mass_unit: float
    angle_unit: str
    metres_per_unit: float
    root: AsfRoot
    bones: Mapping[str, AsfBone]

    @property
    def bone_names(self) -> tuple[str, ...]:
        """Bone names, parents first (``root`` not included)."""
        return tuple(self.bones)

    def children(self, name: str) -> tuple[str, ...]:
        """Names of the bones whose parent is ``name`` (``"root"`` or a bone)."""
        return tuple(b.name for b in self.bones.values() if b.parent == name)

    def n_values(self, name: str) -> int:
        """Number of AMC values on a ``name`` line (``root``: ``len(root.order)``)."""
        return len(self.root.order) if name == "root" else len(self.bones[name].dof)


# ------------------------------------------------------------------------------------------------------
# Raw records (file units) and the parser state


class _Line(NamedTuple):
    """One non-blank line: its 1-based number, its tokens (:func:`tokens`) and its text."""

    number: int
    tok: list[str]
    raw: str


@dataclass
class _RawRoot:
    """The ``:root`` section as written: lengths in file units, angles in the file's angle unit."""

    line: int
    order: tuple[str, ...] | None = None
    axis: str = "XYZ"
    position: tuple[float, ...] = (0.0, 0.0, 0.0)
    orientation: tuple[float, ...] = (0.0, 0.0, 0.0)


@dataclass
class _RawBone:
    """A ``:bonedata`` block as written: lengths in file units, angles in the file's angle unit."""

    line: int
    end_line: int = 0
    id: int | None = None
    name: str | None = None
    direction: tuple[float, float, float] | None = None
    length: float | None = None
    axis: tuple[float, float, float] | None = None
    axis_order: str = "XYZ"
    dof: tuple[str, ...] = ()
    limits: list[float] | None = None
    limits_line: int = 0

    @property
    def where(self) -> str:
        """The error section: ``:bonedata, bone 'name'`` (or ``bone at line N`` before its name is read)."""
        return f":bonedata, bone {self.name!r}" if self.name else f":bonedata, bone at line {self.line}"


@dataclass
class _AsfState:
    """What has been parsed so far, and where the parser is (section, open bone, open hierarchy block)."""

    path: Path
    units: dict[str, float] = field(default_factory=lambda: {"mass": 1.0, "length": 1.0})
    angle_unit: str = "deg"
    name: str = ""
    root: _RawRoot | None = None
    bones: list[_RawBone] = field(default_factory=list)
    hierarchy: list[tuple[int, list[str]]] = field(default_factory=list)
    seen_sections: dict[str, int] = field(default_factory=dict)
    section: str = ""
    bone: _RawBone | None = None
    in_block: bool = False  # inside :hierarchy begin/end

    def error(self, line: int, section: str) -> ErrorFactory:
        """The error factory for ``line`` of ``section``."""
        return lambda reason: AcclaimFileError(self.path, line, section, reason)

    def close_section(self, line: int) -> None:
        """Leave the current section at ``line``; an open bone or hierarchy block is an error."""
        if self.section == ":bonedata" and self.bone is not None:
            raise AcclaimFileError(self.path, line, f":bonedata, bone at line {self.bone.line}",
                                   "'begin' without 'end'")
        if self.section == ":hierarchy" and self.in_block:
            raise AcclaimFileError(self.path, line, ":hierarchy", "'begin' without 'end'")


# ------------------------------------------------------------------------------------------------------
# Section keywords


def _open_name(st: _AsfState, ln: _Line) -> None:
    st.name = " ".join(ln.tok[1:])


def _open_root(st: _AsfState, ln: _Line) -> None:
    st.root = _RawRoot(line=ln.number)


_SECTION_OPENERS: dict[str, Callable[[_AsfState, _Line], None]] = {":name": _open_name, ":root": _open_root}
"""Section keyword -> what its keyword line itself sets (other keywords: nothing)."""


def _open_section(st: _AsfState, ln: _Line) -> None:
    """A ``:keyword`` line: close the current section, reject a repeated unique section, enter the new one."""
    st.close_section(ln.number)
    kw = ln.tok[0].lower()
    if kw in st.seen_sections and kw in _UNIQUE_SECTIONS:
        raise st.error(ln.number, kw)(f"duplicate section (first at line {st.seen_sections[kw]})")
    st.seen_sections.setdefault(kw, ln.number)
    st.section = kw
    st.bone, st.in_block = None, False
    opener = _SECTION_OPENERS.get(kw)
    if opener is not None:
        opener(st, ln)


# ------------------------------------------------------------------------------------------------------
# :units


def _units_line(st: _AsfState, ln: _Line) -> None:
    """``mass X`` / ``length X`` (positive numbers) or ``angle deg|rad``; other unit names are ignored (they
    are not in the specification)."""
    err = st.error(ln.number, ":units")
    tok = ln.tok
    unit = tok[0].lower()
    if unit in ("mass", "length"):
        if len(tok) != 2:
            raise err(f"'{unit}' needs one value, got {len(tok) - 1}")
        v = parse_float(tok[1], err, unit)
        if v <= 0:
            raise err(f"{unit} {tok[1]!r} must be a positive number")
        st.units[unit] = v
    elif unit == "angle":
        if len(tok) != 2 or tok[1].lower() not in ("deg", "rad", "degrees", "radians"):
            raise err(f"angle unit must be 'deg' or 'rad', got {' '.join(tok[1:])!r}")
        st.angle_unit = tok[1].lower()[:3]


# ------------------------------------------------------------------------------------------------------
# :root


def _root_order(root: _RawRoot, tok: list[str], err: ErrorFactory) -> None:
    order = tuple(t.lower() for t in tok[1:])
    bad = [t for t in order if t not in _ROOT_TOKENS]
    if not order or bad:
        raise err(f"order tokens must be among TX TY TZ RX RY RZ, got {' '.join(tok[1:])!r}")
    if len(set(order)) != len(order):
        raise err(f"duplicate token in order {' '.join(tok[1:])!r}")
    root.order = order


def _root_axis(root: _RawRoot, tok: list[str], err: ErrorFactory) -> None:
    if len(tok) != 2:
        raise err("axis needs one rotation-order token, e.g. XYZ")
    root.axis = order_token(tok[1], err, "axis")


def _root_vector(root: _RawRoot, tok: list[str], err: ErrorFactory) -> None:
    """``position`` (file length units) or ``orientation`` (file angle unit): 3 values."""
    field_ = tok[0].lower()
    if len(tok) != 4:
        raise err(f"{field_} needs 3 values, got {len(tok) - 1}")
    setattr(root, field_, tuple(parse_float(t, err, field_) for t in tok[1:]))


_ROOT_FIELDS: dict[str, Callable[[_RawRoot, list[str], ErrorFactory], None]] = {
    "order": _root_order,
    "axis": _root_axis,
    "position": _root_vector,
    "orientation": _root_vector,
}


def _root_line(st: _AsfState, ln: _Line) -> None:
    assert st.root is not None
    handler = _ROOT_FIELDS.get(ln.tok[0].lower())
    err = st.error(ln.number, ":root")
    if handler is None:
        raise err(f"unknown :root field {ln.tok[0]!r}")
    handler(st.root, ln.tok, err)


# ------------------------------------------------------------------------------------------------------
# :bonedata


def _bone_begin_again(bone: _RawBone, ln: _Line, err: ErrorFactory) -> None:
    raise err("'begin' inside a bone (missing 'end')")


def _bone_id(bone: _RawBone, ln: _Line, err: ErrorFactory) -> None:
    if len(ln.tok) != 2:
        raise err("id needs one value")
    try:
        bone.id = int(ln.tok[1])
    except ValueError:
        raise err(f"id: non-integer value {ln.tok[1]!r}") from None


def _bone_name(bone: _RawBone, ln: _Line, err: ErrorFactory) -> None:
    if len(ln.tok) != 2:
        raise err("name needs one token")
    bone.name = ln.tok[1]


def _bone_direction(bone: _RawBone, ln: _Line, err: ErrorFactory) -> None:
    tok = ln.tok
    if len(tok) != 4:
        raise err(f"direction needs 3 values, got {len(tok) - 1}")
    x, y, z = (parse_float(t, err, "direction") for t in tok[1:])
    bone.direction = (x, y, z)


def _bone_length(bone: _RawBone, ln: _Line, err: ErrorFactory) -> None:
    """``length`` in file length units, ``>= 0``."""
    tok = ln.tok
    if len(tok) != 2:
        raise err("length needs one value")
    v = parse_float(tok[1], err, "length")
    if v < 0:
        raise err(f"length {tok[1]!r} must be >= 0")
    bone.length = v


def _bone_axis(bone: _RawBone, ln: _Line, err: ErrorFactory) -> None:
    """``axis ax ay az ORDER``, angles in the file's angle unit."""
    tok = ln.tok
    if len(tok) != 5:
        raise err(f"axis needs 3 values and a rotation order, got {' '.join(tok[1:])!r}")
    ax, ay, az = (parse_float(t, err, "axis") for t in tok[1:4])
    bone.axis = (ax, ay, az)
    bone.axis_order = order_token(tok[4], err, "axis")


def _bone_dof(bone: _RawBone, ln: _Line, err: ErrorFactory) -> None:
    dof = tuple(t.lower() for t in ln.tok[1:])
    if not dof:
        raise err("dof needs at least one token")
    for d in dof:
        if d in ("tx", "ty", "tz", "l"):
            raise err(f"dof {d!r} (bone translation/stretch) is not supported")
        if d not in _BONE_DOFS:
            raise err(f"unknown dof {d!r} (expected rx, ry, rz)")
    if len(set(dof)) != len(dof):
        raise err(f"duplicate dof in {' '.join(ln.tok[1:])!r}")
    bone.dof = dof


def _bone_limits(bone: _RawBone, ln: _Line, err: ErrorFactory) -> None:
    """``limits (lo hi)``: the first pair (more may follow on continuation lines); ``inf`` allowed."""
    bone.limits = [parse_float(t, err, "limits", allow_inf=True) for t in ln.tok[1:]]
    bone.limits_line = ln.number


def _bone_ignored(bone: _RawBone, ln: _Line, err: ErrorFactory) -> None:
    """``bodymass`` / ``cofmass``: not used."""


_BONE_FIELDS: dict[str, Callable[[_RawBone, _Line, ErrorFactory], None]] = {
    "begin": _bone_begin_again,
    "id": _bone_id,
    "name": _bone_name,
    "direction": _bone_direction,
    "length": _bone_length,
    "axis": _bone_axis,
    "dof": _bone_dof,
    "limits": _bone_limits,
    "bodymass": _bone_ignored,
    "cofmass": _bone_ignored,
}
"""Bone field keyword (lower case) -> its handler. ``end`` closes the bone (:func:`_bonedata_line`)."""


def _bonedata_line(st: _AsfState, ln: _Line) -> None:
    """``begin``, a bone field, a ``limits`` continuation line (numbers only) or ``end``."""
    bone = st.bone
    if bone is None:
        if ln.tok[0].lower() != "begin" or len(ln.tok) != 1:
            raise st.error(ln.number, ":bonedata")(f"expected 'begin', got {ln.raw.strip()!r}")
        st.bone = _RawBone(line=ln.number)
        return
    err = st.error(ln.number, bone.where)
    key = ln.tok[0]
    handler = _BONE_FIELDS.get(key.lower())
    if key.lower() == "end":
        bone.end_line = ln.number
        st.bones.append(bone)
        st.bone = None
    elif handler is not None:
        handler(bone, ln, err)
    elif bone.limits is not None and bone.limits_line and parses(key):
        bone.limits.extend(parse_float(t, err, "limits", allow_inf=True) for t in ln.tok)
    else:
        raise err(f"unknown bone field {key!r}")


# ------------------------------------------------------------------------------------------------------
# :hierarchy


def _hierarchy_line(st: _AsfState, ln: _Line) -> None:
    """``begin``, ``parent child child ...`` or ``end`` (after which the section accepts no more lines)."""
    err = st.error(ln.number, ":hierarchy")
    key = ln.tok[0].lower()
    if not st.in_block:
        if key != "begin" or len(ln.tok) != 1:
            raise err(f"expected 'begin', got {ln.raw.strip()!r}")
        st.in_block = True
    elif key == "end":
        st.in_block = False
        st.section = ":hierarchy-done"
    elif len(ln.tok) < 2:
        raise err(f"line {ln.raw.strip()!r} names a parent but no children")
    else:
        st.hierarchy.append((ln.number, ln.tok))


def _after_hierarchy_line(st: _AsfState, ln: _Line) -> None:
    raise st.error(ln.number, ":hierarchy")(f"text after 'end': {ln.raw.strip()!r}")


def _header_line(st: _AsfState, ln: _Line) -> None:
    raise st.error(ln.number, "header")(f"expected a ':keyword', got {ln.raw.strip()!r}")


_SECTION_HANDLERS: dict[str, Callable[[_AsfState, _Line], None]] = {
    "": _header_line,
    ":units": _units_line,
    ":root": _root_line,
    ":bonedata": _bonedata_line,
    ":hierarchy": _hierarchy_line,
    ":hierarchy-done": _after_hierarchy_line,
}
"""Section -> handler of its non-keyword lines. Other sections (``:version``, ``:name``, ``:documentation``,
``:skin``, unknown ones) are skipped."""


def _parse_sections(p: Path, lines: list[str]) -> _AsfState:
    """Split the file into sections and hand each non-blank line to its section's handler."""
    st = _AsfState(p)
    for i, raw in enumerate(lines, start=1):
        if st.section == ":documentation" and not raw.lstrip().startswith(":"):
            continue  # free text
        tok = tokens(raw)
        if not tok:
            continue
        ln = _Line(i, tok, raw)
        if tok[0].startswith(":"):
            _open_section(st, ln)
            continue
        handler = _SECTION_HANDLERS.get(st.section)
        if handler is not None:
            handler(st, ln)
    st.close_section(max(len(lines), 1))
    return st


# ------------------------------------------------------------------------------------------------------
# Checks of the parsed records


def _check_sections(st: _AsfState, last: int) -> _RawRoot:
    """The required sections and the root ``order`` are there; returns the root record."""
    for kw in _REQUIRED_SECTIONS:
        if kw not in st.seen_sections:
            raise AcclaimFileError(st.path, last, kw, f"missing {kw} section")
    assert st.root is not None
    if st.root.order is None:
        raise AcclaimFileError(st.path, st.seen_sections[":root"], ":root", "missing 'order' line")
    return st.root


def _metres_per_unit(length_unit: float, metres_per_unit: float | None) -> float:
    """Metres per file length unit: ``metres_per_unit``, or ``INCH / length_unit`` (VICON/CMU)."""
    mpu = INCH / length_unit if metres_per_unit is None else float(metres_per_unit)
    if not (mpu > 0 and math.isfinite(mpu)):
        raise ValueError(f"metres_per_unit must be > 0, got {metres_per_unit!r}")
    return mpu


def _check_bone(p: Path, b: _RawBone, by_name: Mapping[str, _RawBone]) -> str:
    """A bone is complete, named neither ``root`` nor like an earlier bone, has a non-zero direction and one
    limits pair per dof; returns its name."""
    where = b.where
    for fld in ("name", "direction", "length", "axis"):
        if getattr(b, fld) is None:
            raise AcclaimFileError(p, b.end_line, where, f"missing '{fld}'")
    assert b.name is not None and b.direction is not None
    if b.name.lower() == "root":
        raise AcclaimFileError(p, b.line, where, "'root' is reserved for the :root section")
    if b.name in by_name:
        raise AcclaimFileError(p, b.line, where, f"duplicate bone name (also at line {by_name[b.name].line})")
    if np.linalg.norm(b.direction) == 0:
        raise AcclaimFileError(p, b.line, where, "direction is the zero vector")
    if b.limits is not None and len(b.limits) != 2 * len(b.dof):
        raise AcclaimFileError(
            p, b.limits_line, where,
            f"limits: {len(b.limits)} values for {len(b.dof)} dof (expected {2 * len(b.dof)})",
        )
    return b.name


def _check_bones(p: Path, bones: list[_RawBone]) -> dict[str, _RawBone]:
    """Bone name -> bone, in file order (:func:`_check_bone` on each)."""
    by_name: dict[str, _RawBone] = {}
    for b in bones:
        by_name[_check_bone(p, b, by_name)] = b
    return by_name


def _parents(
    p: Path, hierarchy: list[tuple[int, list[str]]], by_name: Mapping[str, _RawBone]
) -> tuple[dict[str, str], dict[str, int]]:
    """Child -> parent and child -> hierarchy line, from the ``parent child ...`` lines (known bones, one
    parent each)."""
    parent_of: dict[str, str] = {}
    parent_line: dict[str, int] = {}
    for line, tok in hierarchy:
        parent, children = tok[0], tok[1:]
        if parent != "root" and parent not in by_name:
            raise AcclaimFileError(p, line, ":hierarchy", f"unknown bone {parent!r}")
        for c in children:
            if c not in by_name:
                raise AcclaimFileError(p, line, ":hierarchy", f"unknown bone {c!r}")
            if c in parent_of:
                raise AcclaimFileError(
                    p, line, ":hierarchy",
                    f"bone {c!r} has two parents ({parent_of[c]!r} at line {parent_line[c]} and {parent!r})",
                )
            parent_of[c] = parent
            parent_line[c] = line
    return parent_of, parent_line


def _breadth_first(parent_of: Mapping[str, str]) -> list[str]:
    """The bones reachable from ``root``, generation by generation (parents before children)."""
    ordered: list[str] = []
    frontier = ["root"]
    while frontier:
        nxt = []
        for par in frontier:
            for c in parent_of:
                if parent_of[c] == par:
                    ordered.append(c)
                    nxt.append(c)
        frontier = nxt
    return ordered


def _hierarchy_order(
    p: Path, hierarchy: list[tuple[int, list[str]]], by_name: Mapping[str, _RawBone]
) -> tuple[list[str], dict[str, str]]:
    """The bones in hierarchy order and child -> parent; every bone must be in the hierarchy and reachable
    from the root."""
    parent_of, parent_line = _parents(p, hierarchy, by_name)
    ordered = _breadth_first(parent_of)
    reached = set(ordered)
    for name in by_name:
        if name not in parent_of:
            raise AcclaimFileError(p, by_name[name].line, f":bonedata, bone {name!r}",
                                   "bone is not in the :hierarchy")
        if name not in reached:
            raise AcclaimFileError(p, parent_line[name], ":hierarchy",
                                   f"bone {name!r} is not connected to the root (cycle)")
    return ordered, parent_of


# ------------------------------------------------------------------------------------------------------
# Conversion to SI units


def _si_bone(b: _RawBone, parent: str, mpu: float, ang: float) -> AsfBone:
    """The bone in SI units: length times ``mpu`` (m per file unit), angles times ``ang`` (rad per file
    angle unit), direction normalised."""
    assert b.name is not None and b.direction is not None and b.length is not None and b.axis is not None
    d = np.asarray(b.direction, dtype=np.float64)
    limits = np.full((len(b.dof), 2), np.nan)
    if b.limits is not None:
        limits = np.asarray(b.limits, dtype=np.float64).reshape(len(b.dof), 2) * ang
    return AsfBone(
        name=b.name,
        id=b.id,
        direction=read_only(d / np.linalg.norm(d)),
        length=float(b.length) * mpu,
        axis=read_only(np.asarray(b.axis) * ang),
        axis_order=b.axis_order,
        dof=b.dof,
        limits=read_only(limits),
        parent=parent,
        line=b.line,
    )


def _si_root(root: _RawRoot, mpu: float, ang: float) -> AsfRoot:
    """The root in SI units: position times ``mpu`` (m per file unit), orientation times ``ang`` (rad per
    file angle unit)."""
    assert root.order is not None
    return AsfRoot(
        order=root.order,
        axis_order=root.axis,
        position=read_only(np.asarray(root.position) * mpu),
        orientation=read_only(np.asarray(root.orientation) * ang),
    )


def read_asf(path: str | os.PathLike[str], *, metres_per_unit: float | None = None) -> AsfSkeleton:
    """Read an Acclaim skeleton file.

    Args:
        path: the ``.asf`` file.
        metres_per_unit: metres per file length unit; default ``0.0254 / length`` (``:units length``, the
            VICON/CMU convention: lengths in inches times ``length``).

    Returns:
        The skeleton in SI units (m, rad).

    Raises:
        AcclaimFileError: a missing ``:root`` / ``:bonedata`` / ``:hierarchy`` section or root ``order``, a
            bad unit, a non-numeric value, a malformed or incomplete bone, a duplicate bone, a limits count
            that does not match the dofs, an unknown bone in the hierarchy, a bone with two parents, a cycle,
            or a bone missing from the hierarchy.
        ValueError: ``metres_per_unit`` is not a positive finite number.
        OSError: the file cannot be read.
    """
    p = Path(path)
    lines = read_lines(p)
    st = _parse_sections(p, lines)
    root = _check_sections(st, max(len(lines), 1))
    length_unit = float(st.units["length"])
    mpu = _metres_per_unit(length_unit, metres_per_unit)
    ang = math.pi / 180.0 if st.angle_unit == "deg" else 1.0
    by_name = _check_bones(p, st.bones)
    ordered, parent_of = _hierarchy_order(p, st.hierarchy, by_name)
    bones = {name: _si_bone(by_name[name], parent_of[name], mpu, ang) for name in ordered}
    return AsfSkeleton(
        path=os.fspath(p),
        name=st.name,
        length_unit=length_unit,
        mass_unit=float(st.units["mass"]),
        angle_unit=st.angle_unit,
        metres_per_unit=mpu,
        root=_si_root(root, mpu, ang),
        bones=MappingProxyType(bones),
    )
