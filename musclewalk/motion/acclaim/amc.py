"""Acclaim AMC motion parsing: :func:`read_amc` and :class:`AmcMotion`.

An AMC file is a header of ``:keyword`` lines (``:FULLY-SPECIFIED``, ``:DEGREES`` / ``:RADIANS``, ...) and
then one block per frame: a line with the frame number, then one line per bone, ``name v1 v2 ...``, with
the bone's values in the order of its ASF ``dof`` (the root: in the order of ``:root order``). Every bone
with dofs must appear once per frame; bones without dofs may appear with no values. Angles are in the AMC's
``:DEGREES`` / ``:RADIANS`` unit if given, else in the skeleton's ``:units angle``; root translations are in
the skeleton's length unit. Both are converted to SI (rad, m).

The frame rate is not in the file: it is an argument (120 Hz for the CMU database). Time is
``(frame_number - first_frame_number) / fps``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from musclewalk.motion.acclaim._common import FloatArray, parses, read_lines, read_only, tokens
from musclewalk.motion.acclaim.asf import AsfSkeleton
from musclewalk.motion.acclaim.errors import AcclaimFileError

__all__ = ["CMU_FPS", "AmcMotion", "read_amc"]

CMU_FPS = 120.0
"""Frame rate of the CMU Graphics Lab Motion Capture Database (Hz)."""


@dataclass(frozen=True)
class AmcMotion:
    """An AMC motion, in SI units.

    Attributes:
        path: the file.
        frame_numbers: shape ``(n_frames,)``, the frame numbers as written (strictly increasing).
        values: bone name (and ``"root"``) -> shape ``(n_frames, n_values)``; the AMC values in the file's
            column order (``root``: ``skeleton.root.order``; a bone: its ``dof``), rad / m. Read-only.
        fps: frame rate (Hz).
        angles_in_degrees: whether the file's angles were in degrees.
    """

    path: str
    frame_numbers: NDArray[np.int64]
    values: Mapping[str, FloatArray]
    fps: float
    angles_in_degrees: bool

    @property
    def n_frames(self) -> int:
        return int(self.frame_numbers.shape[0])

    @property
    def time(self) -> FloatArray:
        """Shape ``(n_frames,)``, s: ``(frame_number - first frame number) / fps``."""
        return (self.frame_numbers - self.frame_numbers[0]).astype(np.float64) / self.fps


@dataclass
class _Frames:
    """The frames read so far, in file units, and the frame being read.

    Attributes:
        path: the file.
        expected: bone name (and ``"root"``) -> number of values on its line.
        dof_names: bone name (and ``"root"``) -> its dof names, for error messages.
        in_degrees: the angle unit (the skeleton's, until a ``:DEGREES`` / ``:RADIANS`` keyword).
        numbers: the frame numbers.
        rows: bone with dofs -> one list of values per finished frame.
        current: bone -> values of the frame being read (``None`` before the first frame number).
        frame_line: line of the current frame's number.
    """

    path: Path
    expected: dict[str, int]
    dof_names: dict[str, tuple[str, ...]]
    in_degrees: bool
    numbers: list[int] = field(default_factory=list)
    rows: dict[str, list[list[float]]] = field(default_factory=dict)
    current: dict[str, list[float]] | None = None
    frame_line: int = 0

    @classmethod
    def for_skeleton(cls, path: Path, skeleton: AsfSkeleton) -> _Frames:
        expected = {"root": len(skeleton.root.order)}
        expected.update({n: len(b.dof) for n, b in skeleton.bones.items()})
        dof_names = {"root": tuple(t.upper() for t in skeleton.root.order)}
        dof_names.update({n: b.dof for n, b in skeleton.bones.items()})
        frames = cls(path, expected, dof_names, skeleton.angle_unit == "deg")
        frames.rows = {n: [] for n in frames.required}
        return frames

    @property
    def required(self) -> list[str]:
        """The bones (and ``"root"``) with values: each must appear in every frame."""
        return [n for n, k in self.expected.items() if k > 0]

    def keyword(self, key: str) -> None:
        """A header ``:keyword``: ``:DEGREES`` / ``:RADIANS`` set the angle unit; others are ignored."""
        kw = key.upper()
        if kw == ":DEGREES":
            self.in_degrees = True
        elif kw == ":RADIANS":
            self.in_degrees = False

    def start(self, number: int, line: int) -> None:
        """A frame-number line: finish the current frame and start frame ``number``."""
        self.finish()
        if self.numbers and number <= self.numbers[-1]:
            raise AcclaimFileError(self.path, line, f"frame {number}",
                                   f"frame number {number} does not follow frame {self.numbers[-1]}")
        self.numbers.append(number)
        self.current = {}
        self.frame_line = line

    def finish(self) -> None:
        """Store the current frame (if any); every required bone must be in it."""
        if self.current is None:
            return
        missing = [n for n in self.required if n not in self.current]
        if missing:
            raise AcclaimFileError(self.path, self.frame_line, f"frame {self.numbers[-1]}",
                                   f"missing bones {missing}")
        for n in self.required:
            self.rows[n].append(self.current[n])

    def bone_line(self, line: int, tok: list[str]) -> None:
        """A ``name v1 v2 ...`` line of the current frame."""
        assert self.current is not None
        key = tok[0]
        section = f"frame {self.numbers[-1]}, bone {key!r}"
        if key not in self.expected:
            raise AcclaimFileError(self.path, line, section, "unknown bone (not in the skeleton)")
        if key in self.current:
            raise AcclaimFileError(self.path, line, section, "bone appears twice in the frame")
        n_exp = self.expected[key]
        got = len(tok) - 1
        if got != n_exp:
            dofs = " ".join(self.dof_names[key]) or "none"
            plural = "value" if n_exp == 1 else "values"
            raise AcclaimFileError(self.path, line, section, f"expected {n_exp} {plural} (dof {dofs}), got {got}")
        vals = [_value(self.path, line, section, j, t) for j, t in enumerate(tok[1:])]
        if n_exp:
            self.current[key] = vals


def _value(p: Path, line: int, section: str, j: int, tok: str) -> float:
    """Value number ``j`` (0-based) of a bone line: a finite number."""
    try:
        v = float(tok)
    except ValueError:
        raise AcclaimFileError(p, line, section, f"value #{j + 1}: non-numeric {tok!r}") from None
    if not math.isfinite(v):
        raise AcclaimFileError(p, line, section, f"value #{j + 1}: non-finite {tok!r}")
    return v


def _parse_frames(p: Path, lines: list[str], skeleton: AsfSkeleton) -> _Frames:
    """Hand each non-blank line to the header, a new frame or the current frame."""
    frames = _Frames.for_skeleton(p, skeleton)
    for i, raw in enumerate(lines, start=1):
        tok = tokens(raw)
        if not tok:
            continue
        key = tok[0]
        if frames.current is None and key.startswith(":"):
            frames.keyword(key)  # :FULLY-SPECIFIED and other keywords: ignored
        elif len(tok) == 1 and parses(key, int):
            frames.start(int(key), i)
        elif frames.current is None:
            raise AcclaimFileError(p, i, "header", f"expected a ':keyword' or a frame number, got {raw.strip()!r}")
        else:
            frames.bone_line(i, tok)
    frames.finish()
    if not frames.numbers:
        raise AcclaimFileError(p, max(len(lines), 1), "frames", "no frames (no frame-number line)")
    return frames


def _si_values(frames: _Frames, skeleton: AsfSkeleton) -> dict[str, FloatArray]:
    """Bone (and ``"root"``) -> read-only ``(n_frames, n_values)`` array in rad / m (root translations times
    ``skeleton.metres_per_unit``, angles times pi/180 if the file was in degrees)."""
    ang = math.pi / 180.0 if frames.in_degrees else 1.0
    n_frames = len(frames.numbers)
    values: dict[str, FloatArray] = {}
    for n in frames.required:
        a = np.asarray(frames.rows[n], dtype=np.float64).reshape(n_frames, frames.expected[n])
        if n == "root":
            scale = np.array([skeleton.metres_per_unit if t.startswith("t") else ang for t in skeleton.root.order])
            a = a * scale
        else:
            a = a * ang
        values[n] = read_only(a)
    return values


def read_amc(path: str | os.PathLike[str], skeleton: AsfSkeleton, *, fps: float = CMU_FPS) -> AmcMotion:
    """Read an Acclaim motion file for ``skeleton``.

    Args:
        path: the ``.amc`` file.
        skeleton: its skeleton (:func:`~musclewalk.motion.acclaim.asf.read_asf`).
        fps: frame rate (Hz); the file does not store it (CMU: 120).

    Returns:
        The motion, angles in rad and root translations in m. The angle unit is the AMC's ``:DEGREES`` /
        ``:RADIANS`` keyword if present, else the skeleton's ``:units angle``.

    Raises:
        AcclaimFileError: no frames, a line before the first frame number that is not a keyword or comment,
            a non-increasing frame number, an unknown or repeated bone, a wrong number of values for a bone,
            a non-numeric or non-finite value, or a frame that lacks a bone with dofs.
        ValueError: ``fps`` is not a positive finite number.
        OSError: the file cannot be read.
    """
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps must be > 0 Hz, got {fps!r}")
    p = Path(path)
    frames = _parse_frames(p, read_lines(p), skeleton)
    values = _si_values(frames, skeleton)
    fn = np.asarray(frames.numbers, dtype=np.int64)
    fn.setflags(write=False)
    return AmcMotion(os.fspath(p), fn, MappingProxyType(values), float(fps), frames.in_degrees)
