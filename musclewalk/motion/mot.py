"""Reader and writer for OpenSim motion files (``.mot`` / ``.sto``, storage format version 1).

File layout::

    <name>                      first line: the table name (free text)
    version=1                   key=value header lines (any order)
    nRows=211                   required: number of data rows
    nColumns=24                 required: number of columns, ``time`` included
    inDegrees=yes               optional (yes/no, default no): rotational columns are in degrees
    Units are S.I. units ...    other header lines are kept as free-text comments
    endheader                   required
    time<TAB>pelvis_tilt...     column names, tab- or whitespace-separated, first one ``time``
    0.5<TAB>4.76...             nRows numeric rows of nColumns values each

Every problem found while reading raises :class:`MotionFileError` (a ``ValueError``) whose message names
the file, the 1-based line number and the column (``column -`` where the problem is in the header and
not tied to a column), e.g. ``walk.mot:14: column 'knee_angle_r' (#11): non-numeric value 'abc'``.

Rotational vs translational columns: every column except ``time``, ``pelvis_tx/ty/tz`` and columns whose
name ends in ``_tx``, ``_ty`` or ``_tz`` is rotational (deg or rad); translational columns are in metres.
:func:`to_radians` / :func:`to_degrees` convert the rotational columns only.

:func:`table_from_rollout` builds a table from simulated coordinates in SI units (rad, m) with the rotations
converted to degrees and ``inDegrees=yes``, which is what the OpenSim GUI expects for a motion to load
onto a model.
"""

from __future__ import annotations

import math
import os
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from musclewalk.atomic_io import atomic_path

__all__ = [
    "MAX_RADIANS",
    "MotionFileError",
    "check_angle_units",
    "MotionTable",
    "is_rotational",
    "read_mot",
    "table_from_rollout",
    "to_degrees",
    "to_radians",
    "write_mot",
]

_TRANSLATION_SUFFIXES = ("_tx", "_ty", "_tz")
_STRUCTURAL_KEYS = ("nRows", "nColumns", "inDegrees")
_TRUE = ("yes", "true", "1")
_FALSE = ("no", "false", "0")


class MotionFileError(ValueError):
    """A malformed motion file.

    Attributes:
        path: the file.
        line: 1-based line number of the problem (for a missing ``endheader``: the last line of the file).
        column: the column concerned (its name, or ``#k`` for a 1-based position beyond the named columns),
            or ``None`` for a header problem that is not tied to a column.
        reason: what is wrong.
    """

    def __init__(self, path: str | os.PathLike[str], line: int, column: str | None, reason: str) -> None:
        self.path = os.fspath(path)
        self.line = line
        self.column = column
        self.reason = reason
        where = "column -" if column is None else f"column {column}"
        super().__init__(f"{self.path}:{line}: {where}: {reason}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.path, self.line, self.column, self.reason))


def is_rotational(column: str) -> bool:
    """Whether ``column`` holds an angle (True) rather than ``time`` or a translation in metres (False)."""
    if column == "time" or column in ("pelvis_tx", "pelvis_ty", "pelvis_tz"):
        return False
    return not column.endswith(_TRANSLATION_SUFFIXES)


@dataclass(frozen=True, eq=False)
class MotionTable:
    """An OpenSim motion table.

    Attributes:
        name: the table name (first line of the file).
        columns: column names, ``columns[0] == "time"``; shape ``(n_columns,)``.
        data: float64 array of shape ``(n_rows, n_columns)``, ``data[:, 0]`` is time in s; rotational
            columns in degrees if ``in_degrees`` else radians; translations in m. Read-only copy.
        in_degrees: the ``inDegrees`` header flag.
        header: the other ``key=value`` header lines (e.g. ``version``), in file order. ``nRows``,
            ``nColumns`` and ``inDegrees`` are not stored here: they follow from ``data`` and ``in_degrees``.
        comments: free-text header lines (not ``key=value``), blank lines dropped.

    Two tables compare equal when all fields are equal and ``data`` is element-wise identical.
    """

    name: str
    columns: tuple[str, ...]
    data: NDArray[np.float64]
    in_degrees: bool = True
    header: Mapping[str, str] = field(default_factory=lambda: {"version": "1"})
    comments: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        columns = tuple(str(c) for c in self.columns)
        data = np.array(self.data, dtype=np.float64, copy=True)
        if data.ndim != 2:
            raise ValueError(f"data must be 2-D (n_rows, n_columns), got shape {data.shape}")
        if not columns or columns[0] != "time":
            raise ValueError(f"the first column must be 'time', got {columns[:1]}")
        if data.shape[1] != len(columns):
            raise ValueError(f"data has {data.shape[1]} columns but {len(columns)} names were given")
        seen: set[str] = set()
        for c in columns:
            if not c or any(ch.isspace() for ch in c):
                raise ValueError(f"invalid column name {c!r}")
            if c in seen:
                raise ValueError(f"duplicate column {c!r}")
            seen.add(c)
        if "\n" in self.name or "\r" in self.name:
            raise ValueError("name must be a single line")
        header = {str(k): str(v) for k, v in self.header.items()}
        for k in header:
            if k in _STRUCTURAL_KEYS or "=" in k or not k.strip():
                raise ValueError(f"header key {k!r} is not allowed (nRows/nColumns/inDegrees are derived)")
        data.setflags(write=False)
        object.__setattr__(self, "columns", columns)
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "in_degrees", bool(self.in_degrees))
        object.__setattr__(self, "header", header)
        object.__setattr__(self, "comments", tuple(str(c) for c in self.comments))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MotionTable):
            return NotImplemented
        return (
            self.name == other.name
            and self.columns == other.columns
            and self.in_degrees == other.in_degrees
            and dict(self.header) == dict(other.header)
            and self.comments == other.comments
            and self.data.shape == other.data.shape
            and bool(np.array_equal(self.data, other.data))
        )

    __hash__ = None  # type: ignore[assignment]

    @property
    def n_rows(self) -> int:
        return int(self.data.shape[0])

    @property
    def time(self) -> NDArray[np.float64]:
        """Time in s, shape ``(n_rows,)``."""
        return self.data[:, 0]

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """All column names except ``time``."""
        return self.columns[1:]

    def index(self, column: str) -> int:
        """Position of ``column`` in ``columns`` (``KeyError`` if absent)."""
        try:
            return self.columns.index(column)
        except ValueError:
            raise KeyError(f"no column {column!r} in motion {self.name!r}") from None

    def column(self, column: str) -> NDArray[np.float64]:
        """The values of one column, shape ``(n_rows,)`` (read-only view)."""
        return self.data[:, self.index(column)]

    def select(self, columns: Sequence[str]) -> MotionTable:
        """A table with ``time`` followed by ``columns`` (in that order)."""
        names = ("time", *[c for c in columns if c != "time"])
        idx = [self.index(c) for c in names]
        return MotionTable(self.name, names, self.data[:, idx], self.in_degrees, self.header, self.comments)

    def with_data(
        self, data: ArrayLike, *, in_degrees: bool | None = None, name: str | None = None
    ) -> MotionTable:
        """A copy with new ``data`` (same columns), optionally a new ``in_degrees`` flag / name."""
        return MotionTable(
            self.name if name is None else name,
            self.columns,
            np.asarray(data, dtype=np.float64),
            self.in_degrees if in_degrees is None else in_degrees,
            self.header,
            self.comments,
        )


def _rotational_mask(columns: Sequence[str]) -> NDArray[np.bool_]:
    return np.array([is_rotational(c) for c in columns], dtype=bool)


def to_radians(table: MotionTable) -> MotionTable:
    """The table with rotational columns in radians (``in_degrees=False``); unchanged if already radians."""
    if not table.in_degrees:
        return table
    data = table.data.copy()
    mask = _rotational_mask(table.columns)
    data[:, mask] = np.deg2rad(data[:, mask])
    return table.with_data(data, in_degrees=False)


def to_degrees(table: MotionTable) -> MotionTable:
    """The table with rotational columns in degrees (``in_degrees=True``); unchanged if already degrees."""
    if table.in_degrees:
        return table
    data = table.data.copy()
    mask = _rotational_mask(table.columns)
    data[:, mask] = np.rad2deg(data[:, mask])
    return table.with_data(data, in_degrees=True)


def table_from_rollout(
    time: ArrayLike,
    coordinate_names: Sequence[str],
    positions: ArrayLike,
    *,
    name: str = "rollout",
) -> MotionTable:
    """A motion table (degrees, ``inDegrees=yes``) from simulated coordinates, ready for :func:`write_mot`.

    Args:
        time: shape ``(n_frames,)``, s, strictly increasing.
        coordinate_names: the model's coordinate names, length ``n_coords``.
        positions: shape ``(n_frames, n_coords)``, rad for rotational and m for translational coordinates
            (see :func:`is_rotational`).
        name: the table name written on the first line.
    """
    t = np.asarray(time, dtype=np.float64)
    q = np.asarray(positions, dtype=np.float64)
    if t.ndim != 1 or q.ndim != 2 or q.shape != (t.shape[0], len(coordinate_names)):
        raise ValueError(
            f"expected time (n,) and positions (n, {len(coordinate_names)}), got {t.shape} and {q.shape}"
        )
    if not np.all(np.isfinite(q)) or not np.all(np.isfinite(t)):
        raise ValueError("time and positions must be finite")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("time must be strictly increasing")
    table = MotionTable(name, ("time", *coordinate_names), np.column_stack([t, q]), in_degrees=False)
    return to_degrees(table)


def _parse_bool(text: str) -> bool | None:
    v = text.strip().lower()
    if v in _TRUE:
        return True
    if v in _FALSE:
        return False
    return None


def _column_label(columns: Sequence[str], j: int) -> str:
    """``'name' (#k)`` for a named column, ``#k (beyond the last column 'x')`` otherwise (k 1-based)."""
    if j < len(columns):
        return f"{columns[j]!r} (#{j + 1})"
    last = f" {columns[-1]!r}" if columns else ""
    return f"#{j + 1} (beyond the last column{last})"


@dataclass(frozen=True)
class _Header:
    """The header of a storage file: its fields (and their 1-based lines), comments, and the 0-based index of the
    ``endheader`` line."""

    name: str
    fields: dict[str, str]
    lines: dict[str, int]
    comments: tuple[str, ...]
    end: int


def _decode(p: Path, content: bytes) -> list[str]:
    try:
        return content.decode("utf-8-sig").splitlines()
    except UnicodeDecodeError as exc:
        raise MotionFileError(p, content[: exc.start].count(b"\n") + 1, None,
                              f"not a text file (expected UTF-8 OpenSim storage text): byte {exc.start} is "
                              f"{content[exc.start:exc.start + 1]!r}") from None


def _read_header(p: Path, lines: Sequence[str]) -> _Header:
    """The name line, then ``key=value`` fields and comment lines up to ``endheader``."""
    if not lines:
        raise MotionFileError(p, 1, None, "empty file (expected a name line, a header and 'endheader')")
    fields: dict[str, str] = {}
    at: dict[str, int] = {}
    comments: list[str] = []
    for i in range(1, len(lines)):
        text = lines[i].strip()
        if text.lower() == "endheader":
            return _Header(lines[0].strip(), fields, at, tuple(comments), i)
        if not text:
            continue
        if "=" not in text:
            comments.append(text)
            continue
        key, value = (s.strip() for s in text.split("=", 1))
        if not key:
            raise MotionFileError(p, i + 1, None, f"header line {text!r} has no key")
        if key in fields:
            raise MotionFileError(p, i + 1, None, f"duplicate header field {key!r}")
        fields[key], at[key] = value, i + 1
    raise MotionFileError(p, len(lines), None, "no 'endheader' line: the header never ends")


def _header_int(p: Path, h: _Header, key: str) -> int:
    if key not in h.fields:
        raise MotionFileError(p, h.end + 1, None, f"header field {key!r} is missing (expected before 'endheader')")
    try:
        value = int(h.fields[key])
    except ValueError:
        raise MotionFileError(p, h.lines[key], None,
                              f"header field {key}={h.fields[key]!r} is not an integer") from None
    if value < 0:
        raise MotionFileError(p, h.lines[key], None, f"header field {key}={value} is negative")
    return value


def _in_degrees(p: Path, h: _Header) -> bool:
    if "inDegrees" not in h.fields:
        return False
    flag = _parse_bool(h.fields["inDegrees"])
    if flag is None:
        raise MotionFileError(p, h.lines["inDegrees"], None, f"inDegrees={h.fields['inDegrees']!r} is not yes/no")
    return flag


def _read_columns(p: Path, lines: Sequence[str], h: _Header, n_columns: int, known: Collection[str] | None,
                  required: Collection[str]) -> tuple[list[str], int]:
    """The column names (the first non-blank line after ``endheader``), checked, and that line's 0-based index."""
    i = h.end + 1
    while i < len(lines) and not lines[i].strip():
        i += 1
    if i >= len(lines):
        raise MotionFileError(p, len(lines), None, "no column-name line after 'endheader'")
    line = i + 1
    raw = lines[i].strip()
    columns = [c.strip() for c in raw.split("\t")] if "\t" in raw else raw.split()
    for j, c in enumerate(columns):
        if not c:
            raise MotionFileError(p, line, f"#{j + 1}", "empty column name")
    if columns[0] != "time":
        raise MotionFileError(p, line, _column_label(columns, 0),
                              f"the first column must be 'time', not {columns[0]!r}")
    seen: dict[str, int] = {}
    for j, c in enumerate(columns):
        if c in seen:
            raise MotionFileError(p, line, _column_label(columns, j), f"duplicate column (also column #{seen[c] + 1})")
        seen[c] = j
        if known is not None and j > 0 and c not in known:
            raise MotionFileError(p, line, _column_label(columns, j), "unknown column")
    for c in required:
        if c not in seen:
            raise MotionFileError(p, line, repr(c), "required column is missing")
    if len(columns) != n_columns:
        raise MotionFileError(p, line, _column_label(columns, min(len(columns), n_columns)),
                              f"nColumns={n_columns} (line {h.lines['nColumns']}) but {len(columns)} columns are "
                              "named")
    return columns, i


def _parse_row(p: Path, line: int, tokens: Sequence[str], columns: Sequence[str], out: NDArray[np.float64],
               allow_nonfinite: bool) -> None:
    """One data row's values into ``out`` (shape ``(n_columns,)``)."""
    if len(tokens) != len(columns):
        raise MotionFileError(p, line, _column_label(columns, min(len(tokens), len(columns))),
                              f"ragged row: {len(tokens)} values, expected {len(columns)}")
    for j, tok in enumerate(tokens):
        try:
            v = float(tok)
        except ValueError:
            raise MotionFileError(p, line, _column_label(columns, j), f"non-numeric value {tok!r}") from None
        if not allow_nonfinite and not math.isfinite(v):
            raise MotionFileError(p, line, _column_label(columns, j), f"non-finite value {tok!r}")
        out[j] = v


def _read_data(p: Path, lines: Sequence[str], first: int, columns: Sequence[str], n_rows: int,
               allow_nonfinite: bool) -> NDArray[np.float64]:
    """The ``(n_rows, n_columns)`` data from line index ``first`` on (blank lines skipped), time strictly
    increasing."""
    data = np.empty((n_rows, len(columns)), dtype=np.float64)
    row = 0
    last_line = first
    for k in range(first, len(lines)):
        tokens = lines[k].split()
        if not tokens:
            continue
        line = k + 1
        if row >= n_rows:
            raise MotionFileError(p, line, _column_label(columns, 0), f"more data rows than nRows={n_rows}")
        _parse_row(p, line, tokens, columns, data[row], allow_nonfinite)
        if row > 0 and not data[row, 0] > data[row - 1, 0]:
            raise MotionFileError(p, line, _column_label(columns, 0), f"time {float(data[row, 0])!r} is not after "
                                  f"the previous row's {float(data[row - 1, 0])!r}")
        row += 1
        last_line = line
    if row != n_rows:
        raise MotionFileError(p, last_line, _column_label(columns, 0),
                              f"nRows={n_rows} but the file has {row} data rows")
    return data


def read_mot(
    path: str | os.PathLike[str],
    *,
    known_columns: Collection[str] | None = None,
    required_columns: Collection[str] = (),
    allow_nonfinite: bool = False,
) -> MotionTable:
    """Read an OpenSim ``.mot`` / ``.sto`` file (storage version 1).

    Args:
        path: the file.
        known_columns: if given, every column other than ``time`` must be one of these; any other is an
            "unknown column" error.
        required_columns: columns that must be present.
        allow_nonfinite: accept ``nan`` / ``inf`` values (default: they are errors).

    Returns:
        The table, with data exactly as in the file (degrees or radians per ``inDegrees``).

    Raises:
        MotionFileError: missing ``nRows`` / ``nColumns`` / ``endheader``, a bad header value, ``nRows`` or
            ``nColumns`` not matching the data, a ragged row, an empty / unknown / duplicate / missing column,
            a non-numeric (or non-finite) value, a time column that is not strictly increasing, or bytes that
            are not UTF-8 text.
        ValueError: ``path`` is a folder.
        FileNotFoundError: there is no such file.
        OSError: the file cannot be read.
    """
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{p} is a folder, not an OpenSim .mot / .sto motion file")
    if not p.is_file():
        raise FileNotFoundError(f"motion file {p} does not exist")
    lines = _decode(p, p.read_bytes())
    h = _read_header(p, lines)
    n_rows, n_columns = _header_int(p, h, "nRows"), _header_int(p, h, "nColumns")
    in_degrees = _in_degrees(p, h)
    columns, names_at = _read_columns(p, lines, h, n_columns, known_columns, required_columns)
    data = _read_data(p, lines, names_at + 1, columns, n_rows, allow_nonfinite)
    extra = {k: v for k, v in h.fields.items() if k not in _STRUCTURAL_KEYS}
    return MotionTable(h.name, tuple(columns), data, in_degrees, extra, h.comments)


#: The largest magnitude (rad) a rotational coordinate of a motion in radians may reach before its values are taken
#: for degrees flagged as radians (``inDegrees=no``): two full turns.
MAX_RADIANS = 4.0 * math.pi


def check_angle_units(table: MotionTable, source: str | os.PathLike[str], *, limit: float = MAX_RADIANS) -> None:
    """Raise :class:`MotionFileError` naming ``source`` (the file) and the column when ``table`` says its angles
    are radians (``inDegrees=no``) but a rotational column reaches more than ``limit`` rad: degrees flagged as
    radians (a walk's joint angles stay well within a turn). A table in degrees passes."""
    if table.in_degrees:
        return
    for j, c in enumerate(table.columns):
        if is_rotational(c) and table.n_rows:
            worst = float(np.max(np.abs(table.data[:, j])))
            if worst > limit:
                raise MotionFileError(source, 1, repr(c), f"inDegrees=no, but the column reaches {worst:.4g} rad "
                                      f"({math.degrees(worst):.4g} deg): are these degrees? Set inDegrees=yes "
                                      "in the header if so")


def _format(value: float, precision: int | None) -> str:
    if precision is None:
        return repr(float(value))  # shortest string that round-trips exactly
    return f"{value:.{precision}f}"


def write_mot(path: str | os.PathLike[str], table: MotionTable, *, precision: int | None = None) -> None:
    """Write ``table`` as an OpenSim storage-version-1 file, atomically.

    The file is written through :func:`musclewalk.atomic_io.atomic_path` (a temporary file in the destination
    folder, fsynced, then renamed over ``path``), so readers never see a partial file; an existing file keeps
    its permissions.

    Args:
        path: destination (``.mot`` or ``.sto``).
        table: the table; written with its own ``in_degrees`` flag (use :func:`to_degrees` first for
            the OpenSim GUI convention ``inDegrees=yes``).
        precision: digits after the decimal point; ``None`` (default) writes the shortest representation that
            reads back bit-identical.
    """
    p = Path(path)
    out = [table.name or p.stem]
    header = dict(table.header)
    out.append(f"version={header.pop('version', '1')}")
    out.append(f"nRows={table.n_rows}")
    out.append(f"nColumns={len(table.columns)}")
    out.append(f"inDegrees={'yes' if table.in_degrees else 'no'}")
    out.extend(f"{k}={v}" for k, v in header.items())
    out.extend(table.comments)
    out.append("endheader")
    out.append("\t".join(table.columns))
    for r in table.data:
        out.append("\t".join(_format(v, precision) for v in r))
    text = "\n".join(out) + "\n"

    try:  # an existing file keeps its permissions
        mode: int | None = os.stat(p).st_mode & 0o777
    except FileNotFoundError:
        mode = None
    with atomic_path(p, mode=mode) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
