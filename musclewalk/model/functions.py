"""OpenSim scalar functions of one coordinate: Constant, LinearFunction and SimmSpline.

All functions are pure and vectorised over numpy arrays. The argument is a coordinate value in the
coordinate's SI unit (rad for rotational, m for translational); the value is in the unit of whatever the
function drives (m for a translation or a path-point location, rad for a rotation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Constant:
    """``f(q) = value``."""

    value: float

    def __call__(self, q: ArrayLike) -> FloatArray:
        return np.full(np.shape(q), self.value, dtype=float)

    def derivative(self, q: ArrayLike) -> FloatArray:
        return np.zeros(np.shape(q), dtype=float)


@dataclass(frozen=True)
class LinearFunction:
    """``f(q) = slope * q + intercept`` (OpenSim ``<coefficients> slope intercept``)."""

    slope: float
    intercept: float

    def __call__(self, q: ArrayLike) -> FloatArray:
        return self.slope * np.asarray(q, dtype=float) + self.intercept

    def derivative(self, q: ArrayLike) -> FloatArray:
        return np.full(np.shape(q), self.slope, dtype=float)


@dataclass(frozen=True)
class SimmSpline:
    """OpenSim's ``SimmSpline``: an interpolating cubic spline with Forsythe-Malcolm-Moler end conditions.

    The end conditions match the third derivative of the cubic through the first (last) four knots, as in
    FMM's ``spline`` routine that SIMM and OpenSim use. Two knots give a straight line; outside the knots
    the spline is extended linearly with the end slope, as OpenSim does.

    Attributes:
        x: knot abscissae, shape (n,), strictly increasing.
        y: knot values, shape (n,).
    """

    x: tuple[float, ...]
    y: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.x) != len(self.y):
            raise ValueError(f"SimmSpline: {len(self.x)} x values but {len(self.y)} y values")
        if len(self.x) < 2:
            raise ValueError("SimmSpline: needs at least 2 knots")
        if np.any(np.diff(self.x) <= 0):
            raise ValueError(f"SimmSpline: x values must be strictly increasing, got {self.x}")

    def coefficients(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return (b, c, d), each shape (n,): ``y_i + b_i dx + c_i dx^2 + d_i dx^3`` on knot interval i."""
        x = np.asarray(self.x, dtype=float)
        y = np.asarray(self.y, dtype=float)
        n = len(x)
        b = np.zeros(n)
        c = np.zeros(n)
        d = np.zeros(n)
        if n < 3:
            b[:] = (y[1] - y[0]) / (x[1] - x[0])
            return b, c, d
        nm1 = n - 1
        d[0] = x[1] - x[0]
        c[1] = (y[1] - y[0]) / d[0]
        for i in range(1, nm1):
            d[i] = x[i + 1] - x[i]
            b[i] = 2.0 * (d[i - 1] + d[i])
            c[i + 1] = (y[i + 1] - y[i]) / d[i]
            c[i] = c[i + 1] - c[i]
        b[0] = -d[0]
        b[nm1] = -d[n - 2]
        c[0] = 0.0
        c[nm1] = 0.0
        if n > 3:
            c[0] = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0])
            c[nm1] = c[n - 2] / (x[nm1] - x[n - 3]) - c[n - 3] / (x[n - 2] - x[n - 4])
            c[0] = c[0] * d[0] * d[0] / (x[3] - x[0])
            c[nm1] = -c[nm1] * d[n - 2] * d[n - 2] / (x[nm1] - x[n - 4])
        for i in range(1, n):
            t = d[i - 1] / b[i - 1]
            b[i] -= t * d[i - 1]
            c[i] -= t * c[i - 1]
        c[nm1] /= b[nm1]
        for i in range(n - 2, -1, -1):
            c[i] = (c[i] - d[i] * c[i + 1]) / b[i]
        b[nm1] = (y[nm1] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[nm1])
        for i in range(nm1):
            b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i])
            d[i] = (c[i + 1] - c[i]) / d[i]
            c[i] = 3.0 * c[i]
        c[nm1] = 3.0 * c[nm1]
        d[nm1] = d[n - 2]
        return b, c, d

    def _locate(self, q: ArrayLike) -> tuple[FloatArray, NDArray[np.intp], FloatArray]:
        x = np.asarray(self.x, dtype=float)
        qa = np.asarray(q, dtype=float)
        idx = np.clip(np.searchsorted(x, qa, side="right") - 1, 0, len(x) - 2)
        return qa, idx, qa - x[idx]

    def __call__(self, q: ArrayLike) -> FloatArray:
        b, c, d = self.coefficients()
        x = np.asarray(self.x, dtype=float)
        y = np.asarray(self.y, dtype=float)
        qa, idx, dx = self._locate(q)
        val = y[idx] + dx * (b[idx] + dx * (c[idx] + dx * d[idx]))
        below = qa < x[0]
        above = qa > x[-1]
        val = np.where(below, y[0] + (qa - x[0]) * b[0], val)
        val = np.where(above, y[-1] + (qa - x[-1]) * b[-1], val)
        return np.asarray(val, dtype=float)

    def derivative(self, q: ArrayLike) -> FloatArray:
        b, c, d = self.coefficients()
        x = np.asarray(self.x, dtype=float)
        qa, idx, dx = self._locate(q)
        val = b[idx] + dx * (2.0 * c[idx] + 3.0 * dx * d[idx])
        val = np.where(qa < x[0], b[0], val)
        val = np.where(qa > x[-1], b[-1], val)
        return np.asarray(val, dtype=float)


Function = Constant | LinearFunction | SimmSpline
