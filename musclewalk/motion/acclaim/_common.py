"""Helpers shared by the Acclaim stages: line splitting, checked number parsing, read-only arrays, Euler
rotation matrices. Private to :mod:`musclewalk.motion.acclaim`."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from musclewalk.motion.acclaim.errors import AcclaimFileError

FloatArray = NDArray[np.float64]

ErrorFactory = Callable[[str], AcclaimFileError]
"""Builds the :class:`AcclaimFileError` of one place in a file (path, line, section) from a reason."""

ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
"""The rotation orders (permutations of XYZ)."""


def euler_matrix(order: str, angles_xyz: ArrayLike) -> FloatArray:
    """Rotation matrix, shape ``(..., 3, 3)``: rotations about X, Y, Z by ``angles_xyz[..., 0..2]`` (rad),
    applied in ``order`` about fixed axes (first letter first)."""
    a = np.asarray(angles_xyz, dtype=np.float64)
    idx = ["XYZ".index(c) for c in order]
    return Rotation.from_euler(order.lower(), a[..., idx]).as_matrix()


def tokens(line: str) -> list[str]:
    """Split a line: ``#`` starts a comment; commas and parentheses are white space."""
    text = line.split("#", 1)[0]
    for ch in ",()":
        text = text.replace(ch, " ")
    return text.split()


def read_lines(path: Path) -> list[str]:
    """The file's lines (Latin-1, any newline convention); a folder is an :class:`AcclaimFileError`."""
    if Path(path).is_dir():
        raise AcclaimFileError(path, 1, "file", "is a folder, expected an Acclaim .asf / .amc text file")
    with open(path, encoding="latin-1", newline=None) as f:
        return f.read().splitlines()


def parse_float(tok: str, err: ErrorFactory, what: str, *, allow_inf: bool = False) -> float:
    """``float(tok)``; raises ``err(...)`` naming ``what`` if it is non-numeric, NaN or (unless ``allow_inf``)
    infinite."""
    try:
        v = float(tok)
    except ValueError:
        raise err(f"{what}: non-numeric value {tok!r}") from None
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise err(f"{what}: non-finite value {tok!r}")
    return v


def order_token(tok: str, err: ErrorFactory, what: str) -> str:
    """A rotation order token (e.g. ``xyz``), upper case; raises ``err(...)`` if it is not a permutation of
    XYZ."""
    order = tok.upper()
    if order not in ORDERS:
        raise err(f"{what}: rotation order {tok!r} is not a permutation of XYZ")
    return order


def parses(tok: str, kind: type = float) -> bool:
    """Whether ``kind(tok)`` (float or int) parses."""
    try:
        kind(tok)
    except ValueError:
        return False
    return True


def read_only(a: ArrayLike) -> FloatArray:
    """A read-only float64 copy of ``a``."""
    arr = np.array(a, dtype=np.float64, copy=True)
    arr.setflags(write=False)
    return arr
