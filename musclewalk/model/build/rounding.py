"""Rounding of every number the builder writes, so that rebuilt MJCF files are byte-identical across machines."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def sig(x: float, digits: int = 10) -> float:
    """``x`` rounded to ``digits`` significant digits (zero, a signed zero and non-finite values unchanged)."""
    if x == 0 or not math.isfinite(x):
        return float(x)
    return float(f"{x:.{digits}g}")


def sigv(v: ArrayLike, digits: int = 10) -> list[float]:
    """:func:`sig` of every element of ``v`` (any array-like, flattened), as a list."""
    return [sig(float(x), digits) for x in np.ravel(v)]
