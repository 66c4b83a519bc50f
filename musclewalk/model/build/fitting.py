"""Least-squares fits of OpenSim's coordinate functions to what MuJoCo can represent (no MjSpec here).

* :func:`fit_coupling`: a joint-equality polynomial (degree 1..4) for a function of one coordinate.
* :func:`fit_pivot`: a fixed hinge pivot that reproduces coordinate-driven translations (the knee).
* :func:`fit_circle`: the circle a planar moving path point travels on.
* :class:`Coupling`: a fitted joint equality to emit, referenced at :func:`coupling_reference`.

Every fitted value is rounded (:func:`~musclewalk.model.build.rounding.sigv`) before its error is measured,
so the errors are those of the numbers written to the MJCF. Lengths in m, angles in rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from musclewalk.model.build.geometry import rotation_matrix
from musclewalk.model.build.rounding import sigv
from musclewalk.model.functions import Constant, Function, LinearFunction
from musclewalk.model.osim import Coordinate

FloatArray = NDArray[np.float64]
#: (axis in the body frame, function of the hinge angle q in rad giving a length in m along it)
Translation = tuple[FloatArray, Function]


@dataclass
class Coupling:
    """A joint equality to emit: joint ``slide`` (m or rad) follows ``coordinate`` as
    ``slide - slide_0 = polycoef(coordinate - coordinate_0)`` (MuJoCo's ``mjEQ_JOINT``; ``_0`` is qpos0)."""

    slide: str
    coordinate: str
    polycoef: FloatArray


def coupling_reference(coordinate: Coordinate) -> float:
    """The value the couplings of ``coordinate`` are referenced at: its qpos0 in the built model, 0 for a
    rotational coordinate (rad: hinges keep ref 0) and the default value for a translational one (m)."""
    return 0.0 if coordinate.motion_type == "rotational" else coordinate.default_value


def is_identity_linear(fn: Function) -> bool:
    """Whether ``fn`` is the coordinate itself (a LinearFunction with slope 1 and intercept 0)."""
    return isinstance(fn, LinearFunction) and fn.slope == 1.0 and fn.intercept == 0.0


def is_constant_over(fn: Function, lo: float, hi: float) -> bool:
    """Whether ``fn`` is constant (a Constant, or a spread under 1e-12 on 201 samples) over [lo, hi]."""
    if isinstance(fn, Constant):
        return True
    q = np.linspace(lo, hi, 201)
    vals = fn(q)
    return bool(np.ptp(vals) < 1e-12)


def fit_coupling(fn: Function, q0: float, lo: float, hi: float, degree: int) -> tuple[FloatArray, float]:
    """Fit ``fn(q) - fn(q0) ~ sum_k a_k (q - q0)^k`` (k = 1..degree) over [lo, hi] (400 samples).

    Returns (polycoef, max_abs_error) with polycoef = (a0=0, a1, ..., a4) as MuJoCo's joint equality wants
    (``y1 - y1_0 = poly(y2 - y2_0)``); the error is in the unit of ``fn`` (m).
    """
    if not 1 <= degree <= 4:
        raise ValueError("MuJoCo joint couplings are polynomials of degree 1..4")
    q = np.linspace(lo, hi, 400)
    dq = q - q0
    target = fn(q) - float(fn(q0))
    basis = np.stack([dq**k for k in range(1, degree + 1)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, target, rcond=None)
    coef = np.array(sigv(coef))
    err = float(np.max(np.abs(basis @ coef - target)))
    poly = np.zeros(5)
    poly[1 : degree + 1] = coef
    return poly, err


def _displacement(translations: list[Translation], q: float) -> FloatArray:
    """t(q) - t(0): the body origin's displacement (m) by the translations at hinge angle ``q`` (rad)."""
    return sum(np.asarray(a) * (float(fn(q)) - float(fn(0.0))) for a, fn in translations)  # type: ignore[return-value]


def fit_pivot(translations: list[Translation], axis: FloatArray, lo: float,
              hi: float) -> tuple[FloatArray, float]:
    """Fold coordinate-driven translations of a hinge's body into a fixed pivot of the hinge.

    ``translations`` are (axis in the body frame, function of the hinge angle q); the hinge rotates by q
    about ``axis`` (body frame). Finds the pivot j (body frame, perpendicular to ``axis``) for which
    ``(I - R(q)) j`` best matches ``t(q) - t(0)`` in least squares over [lo, hi] (rad, 261 samples); returns
    (j in m, max error in m over [lo, hi]).
    """
    qs = np.linspace(lo, hi, 261)
    t = np.array([_displacement(translations, q) for q in qs])
    basis = np.concatenate([np.eye(3) - rotation_matrix(axis, q) for q in qs])
    j, *_ = np.linalg.lstsq(basis, t.ravel(), rcond=None)
    j = np.array(sigv(j))
    err = np.linalg.norm((basis @ j).reshape(-1, 3) - t, axis=1)
    return j, float(err.max())


def pivot_residual(translations: list[Translation], axis: FloatArray, pivot: FloatArray) -> Function:
    """q -> R(q)^T (t(q) - t(0) - (I - R(q)) pivot): the OpenSim body origin's offset (m) from the pivoted one,
    in the body frame (shape (3,) for a scalar q in rad)."""

    def residual(q: float) -> FloatArray:
        rot = rotation_matrix(axis, q)
        t = _displacement(translations, q)
        return rot.T @ (t - (np.eye(3) - rot) @ pivot)

    return residual  # type: ignore[return-value]


def corrected(fn: Function, residual: Function, i: int) -> Function:
    """``fn`` plus component ``i`` of ``residual`` (vectorised over q)."""

    def out(q: object) -> object:
        qa = np.asarray(q, dtype=float)
        extra = np.array([residual(float(x))[i] for x in np.ravel(qa)]).reshape(qa.shape)
        return np.asarray(fn(qa)) + extra

    return out  # type: ignore[return-value]


def fit_circle(points: FloatArray) -> tuple[FloatArray, float]:
    """Least-squares circle through 2-D ``points`` (algebraic fit, then 20 Gauss-Newton steps on the centre).

    Returns (the centre, rounded; the radius: the points' mean distance from the unrounded centre), in the
    points' unit (m).
    """
    x, y = points[:, 0], points[:, 1]
    a = np.stack([2 * x, 2 * y, np.ones_like(x)], axis=1)
    (cx, cy, _k), *_ = np.linalg.lstsq(a, x**2 + y**2, rcond=None)
    c = np.array([cx, cy])
    for _ in range(20):
        d = points - c
        rho = np.linalg.norm(d, axis=1)
        jac = np.concatenate([-d / rho[:, None], -np.ones((len(rho), 1))], axis=1)
        res = rho - rho.mean()
        step, *_ = np.linalg.lstsq(jac, -res, rcond=None)
        c = c + step[:2]
    return np.array(sigv(c)), float(np.linalg.norm(points - c, axis=1).mean())
