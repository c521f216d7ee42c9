"""oscillator.timeint.periodicity: the one Poincare criterion and the post-processing.

Reference values: closed forms (a geometric sequence of residuals, whose tail
is ``r rho / (1 - rho)``; the fundamental of a sampled ellipse, which the
rectangle rule resolves exactly).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from oscillator.model import decompose_ellipse
from oscillator.timeint.periodicity import (fundamental_fields, periodicity_fields,
                                            periodicity_message, poincare_update, scaled_change)


def test_scaled_change_is_the_largest_relative_change():
    new = np.array([1.0, 2.0, 3.0, 10.0])
    old = np.array([1.5, 2.0, 2.0, 0.0])
    assert scaled_change(new, old, 0, 3, 2.0, 0.0) == 0.5
    assert scaled_change(new, old, 0, 3, 2.0, 0.7) == 0.7     # earlier parts kept
    assert scaled_change(new, old, 3, 4, 5.0, 0.7) == 2.0
    assert scaled_change(new, old, 1, 1, 5.0, 0.25) == 0.25   # empty part


def test_scaled_change_propagates_nan():
    """A non-finite state is never periodic."""
    new = np.array([np.nan, 1.0])
    old = np.zeros(2)
    assert math.isnan(scaled_change(new, old, 0, 2, 1.0, 0.0))
    assert math.isnan(scaled_change(np.array([1.0, 2.0]), np.array([1.0, 2.0]), 0, 2, 1.0, math.nan))


def test_geometric_residuals_extrapolate_to_their_tail():
    """r_p = r_1 rho^(p-1): estimate r_p rho / (1 - rho), the remaining sum of the series."""
    rho, r1, tol = 0.5, 1e-3, 1e-6
    hist = np.zeros(40)
    p = 0
    while True:
        p += 1
        res = r1 * rho ** (p - 1)
        got_rho, est, periodic = poincare_update(hist, p, res, 3, tol)
        if p == 1:
            assert math.isnan(got_rho) and est == math.inf and not periodic
            continue
        assert got_rho == pytest.approx(rho, rel=1e-12)
        assert est == pytest.approx(res * rho / (1 - rho), rel=1e-12)
        if periodic:
            break
    assert res < tol and est < tol and p == 11     # first p with r_p = 1e-3 / 2^(p-1) < 1e-6
    assert hist[p - 1] == res and np.all(hist[:p] > 0) and np.all(hist[p:] == 0)


@pytest.mark.parametrize("prev,res,p,min_periods,expect", [
    (0.0, 0.0, 2, 2, (math.nan, 0.0, True)),        # exactly periodic: zero residual and estimate
    (1e-8, 2e-8, 2, 2, (2.0, 2e-8, True)),  # not contracting (round-off level): estimate = residual
    (None, 1e-8, 1, 1, (math.nan, math.inf, False)),  # first period: no estimate
    (1e-12, 1e-13, 2, 3, (0.1, 1e-13 * 0.1 / 0.9, False)),  # fewer than min_periods
])
def test_edge_cases(prev, res, p, min_periods, expect):
    hist = np.zeros(5)
    if prev is not None:
        hist[p - 2] = prev
    rho, est, periodic = poincare_update(hist, p, res, min_periods, 1e-6)
    assert (math.isnan(rho) and math.isnan(expect[0])) or rho == pytest.approx(expect[0])
    assert est == pytest.approx(expect[1]) and periodic == expect[2]


def test_fundamental_of_a_sampled_ellipse():
    """x = Re(X e^{i w t}), y = Re(Y e^{i w t}) sampled at M points: X, Y to round-off."""
    M, f = 64, 1.3
    w, h = 2 * np.pi * f, 1.0 / (f * M)
    t = np.arange(M) * h
    X, Y = 0.3 - 0.2j, -0.05 + 0.1j
    x = np.real(X * np.exp(1j * w * t)) + 0.01 * np.cos(3 * w * t)    # plus a third harmonic
    y = np.real(Y * np.exp(1j * w * t))
    d = fundamental_fields(x, y, w, h)
    assert d["X"] == pytest.approx(X, abs=1e-15) and d["Y"] == pytest.approx(Y, abs=1e-15)
    assert d["amp_x"] == abs(d["X"]) and d["amp_y"] == abs(d["Y"])
    el = decompose_ellipse(np.array([d["X"], d["Y"]]))
    assert (d["a"], d["b"], d["aspect_ratio"]) == (el.a, el.b, el.aspect_ratio)
    assert d["amp_x_p2p"] == 0.5 * (x.max() - x.min()) and d["amp_y_p2p"] == 0.5 * (y.max() - y.min())


def test_messages_and_fields():
    assert periodicity_message(True, 7, 3e-10, 1e-10, 1e-9) == "periodic after 7 periods (residual 3.00e-10)"
    msg = periodicity_message(False, 4, 2e-3, 5e-3, 1e-9)
    assert msg == "not periodic after 4 periods: residual 2.00e-03, estimate 5.00e-03 > tol 1.0e-09"
    hist = np.arange(1.0, 6.0)
    d = periodicity_fields(True, 3, 1e-10, 2e-11, 1e-9, hist)
    assert d["cycles"] == 3 and d["success"] is True and np.array_equal(d["residual_history"], [1, 2, 3])
    d["residual_history"][0] = 9.0
    assert hist[0] == 1.0                                          # a copy
