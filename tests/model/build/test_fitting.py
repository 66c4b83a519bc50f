"""Least-squares fits against functions whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from musclewalk.model.build.fitting import (
    corrected,
    coupling_reference,
    fit_circle,
    fit_coupling,
    fit_pivot,
    is_constant_over,
    is_identity_linear,
    pivot_residual,
)
from musclewalk.model.functions import Constant, LinearFunction, SimmSpline
from tests.model.build.two_body import coordinate


def test_fit_coupling_recovers_a_cubic():
    """f(q) = 2 + 0.5 q - 0.1 q^3 about q0 = 0: polycoef (0, 0.5, 0, -0.1, 0), no error."""
    poly, err = fit_coupling(lambda q: 2.0 + 0.5 * q - 0.1 * q**3, 0.0, -1.0, 1.0, 4)
    np.testing.assert_allclose(poly, [0, 0.5, 0, -0.1, 0], atol=1e-10)
    assert err < 1e-10


def test_fit_coupling_about_a_reference():
    """q^2 about q0 = 1 is 2 (q - 1) + (q - 1)^2."""
    poly, err = fit_coupling(lambda q: q**2, 1.0, 0.0, 2.0, 2)
    np.testing.assert_allclose(poly, [0, 2, 1, 0, 0], atol=1e-10)
    assert err < 1e-10


def test_fit_coupling_rounds_and_reports_the_rounded_error():
    poly, err = fit_coupling(lambda q: q / 3.0, 0.0, -1.0, 1.0, 1)
    assert poly[1] == 0.3333333333
    assert err == pytest.approx(1.0 / 3.0 - 0.3333333333, rel=1e-3)


@pytest.mark.parametrize("degree", [0, 5])
def test_fit_coupling_degree_is_what_mujoco_takes(degree):
    with pytest.raises(ValueError, match="degree 1..4"):
        fit_coupling(lambda q: q, 0.0, -1.0, 1.0, degree)


def _translations_of_pivot(j: np.ndarray) -> list:
    """Translations t(q) = (I - R_z(q)) j along x and y: a body turning about the fixed point j."""
    def tx(q):
        return j[0] - (np.cos(q) * j[0] - np.sin(q) * j[1])

    def ty(q):
        return j[1] - (np.sin(q) * j[0] + np.cos(q) * j[1])

    return [(np.array([1.0, 0.0, 0.0]), tx), (np.array([0.0, 1.0, 0.0]), ty)]


def test_fit_pivot_finds_the_fixed_point():
    j = np.array([0.1, -0.2, 0.0])
    trans = _translations_of_pivot(j)
    pivot, err = fit_pivot(trans, np.array([0.0, 0.0, 1.0]), -1.5, 0.0)
    np.testing.assert_allclose(pivot, j, atol=1e-12)
    assert err < 1e-12
    residual = pivot_residual(trans, np.array([0.0, 0.0, 1.0]), pivot)
    for q in (-1.2, -0.3, 0.0):
        np.testing.assert_allclose(residual(q), 0.0, atol=1e-12)


def test_pivot_residual_of_a_pure_slide():
    """A translation (0.01 q along x) no pivot can make: at q = 0.5, R^T (0.005, 0, 0) with a zero pivot."""
    trans = [(np.array([1.0, 0.0, 0.0]), LinearFunction(0.01, 0.0))]
    residual = pivot_residual(trans, np.array([0.0, 0.0, 1.0]), np.zeros(3))
    q = 0.5
    np.testing.assert_allclose(residual(q), [0.005 * math.cos(q), -0.005 * math.sin(q), 0.0], atol=1e-15)
    fn = corrected(Constant(0.1), residual, 0)
    np.testing.assert_allclose(fn(np.array([0.0, q])), [0.1, 0.1 + 0.005 * math.cos(q)], atol=1e-15)


def test_fit_circle():
    t = np.linspace(-1.0, 2.0, 50)
    centre, radius = fit_circle(np.stack([1.0 + 0.5 * np.cos(t), 2.0 + 0.5 * np.sin(t)], axis=1))
    np.testing.assert_allclose(centre, [1.0, 2.0], atol=1e-10)
    assert radius == pytest.approx(0.5, abs=1e-10)


def test_function_predicates():
    assert is_identity_linear(LinearFunction(1.0, 0.0))
    assert not is_identity_linear(LinearFunction(1.0, 0.1)) and not is_identity_linear(Constant(0.0))
    assert is_constant_over(Constant(3.0), -1.0, 1.0)
    assert is_constant_over(SimmSpline((-2.0, -1.0, 1.0, 2.0), (0.0, 0.2, 0.2, 0.0)), -0.5, 0.5) is False
    assert is_constant_over(LinearFunction(0.0, 0.3), -1.0, 1.0)


def test_coupling_reference():
    assert coupling_reference(coordinate("knee", default=-0.3)) == 0.0
    assert coupling_reference(coordinate("ty", default=0.9, motion_type="translational")) == 0.9
