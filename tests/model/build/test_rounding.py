"""The 10-significant-digit rounding of written numbers."""

from __future__ import annotations

import math

import numpy as np

from musclewalk.model.build.rounding import sig, sigv


def test_sig_keeps_ten_significant_digits():
    assert sig(1.0 / 3.0) == 0.3333333333
    assert sig(123456789012.0) == 123456789000.0
    assert sig(-2.0 / 3.0e-5) == -66666.66667
    assert sig(0.12345, digits=3) == 0.123


def test_sig_leaves_zero_and_non_finite():
    assert math.copysign(1.0, sig(-0.0)) == -1.0
    assert sig(math.inf) == math.inf and math.isnan(sig(math.nan))


def test_sigv_flattens():
    assert sigv(np.array([[1 / 3, 2.0], [0.0, -1 / 7]])) == [0.3333333333, 2.0, 0.0, -0.1428571429]
    assert all(type(x) is float for x in sigv([np.float32(0.5)]))
