import numpy as np
import pytest

from musclewalk.model.functions import Constant, LinearFunction, SimmSpline


def test_constant_and_linear():
    assert Constant(2.5)(np.array([0.0, 1.0])).tolist() == [2.5, 2.5]
    f = LinearFunction(2.0, -1.0)
    assert f(3.0) == 5.0
    assert f.derivative(7.0) == 2.0


def test_spline_interpolates_knots():
    x = (-2.0944, -1.22173, -0.523599, -0.349066, -0.174533, 0.159149, 2.0944)
    y = (-0.4226, -0.4082, -0.399, -0.3976, -0.3966, -0.395264, -0.396)
    s = SimmSpline(x, y)
    np.testing.assert_allclose(s(np.array(x)), y, atol=1e-12)


def test_fmm_end_conditions_reproduce_a_cubic_exactly():
    # FMM's end conditions match third derivatives of the cubic through the end knots, so a cubic
    # is reproduced everywhere (a natural spline would not: its end curvature is forced to zero).
    x = np.array([0.0, 0.3, 1.0, 1.7, 2.5, 3.0])
    f = lambda t: 0.5 * t**3 - 2 * t**2 + t - 1  # noqa: E731
    s = SimmSpline(tuple(x), tuple(f(x)))
    t = np.linspace(0, 3, 101)
    np.testing.assert_allclose(s(t), f(t), atol=1e-10)
    np.testing.assert_allclose(s.derivative(t), 1.5 * t**2 - 4 * t + 1, atol=1e-9)


def test_two_knots_is_a_line_and_extrapolation_is_linear():
    s = SimmSpline((0.0, 2.0), (1.0, 5.0))
    assert s(1.0) == pytest.approx(3.0)
    assert s(-1.0) == pytest.approx(-1.0)
    x = (0.0, 1.0, 2.0, 3.0)
    s4 = SimmSpline(x, (0.0, 1.0, 4.0, 9.0))
    slope = float(s4.derivative(3.0))
    assert s4(4.0) == pytest.approx(9.0 + slope)


def test_bad_knots_rejected():
    with pytest.raises(ValueError, match="increasing"):
        SimmSpline((0.0, 0.0, 1.0), (1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="y values"):
        SimmSpline((0.0, 1.0), (1.0,))
