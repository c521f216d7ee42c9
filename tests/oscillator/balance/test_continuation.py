"""Tests of oscillator.balance.continuation on a smooth problem with folds (Duffing)."""

import collections

import numpy as np
import pytest

from oscillator.balance.continuation import newton, tangent, trace_branch

# Duffing oscillator x'' + c x' + k x + g x^3 = P cos(w t), single-term HB with
# x = A cos(w t) + B sin(w t).  Closed-form frequency response (independent
# reference): [(k - w^2 + 3/4 g r^2)^2 + (c w)^2] r^2 = P^2, r^2 = A^2 + B^2.
K, C, G, P = 1.0, 0.05, 0.2, 0.3


def duffing(x):
    A, B, w = x
    r2 = A * A + B * B
    e = K - w * w + 0.75 * G * r2
    R = np.array([e * A + C * w * B - P, e * B - C * w * A])
    J = np.array([[e + 1.5 * G * A * A, C * w + 1.5 * G * A * B, -2 * w * A + C * B],
                  [1.5 * G * A * B - C * w, e + 1.5 * G * B * B, -2 * w * B - C * A]])
    return R, J


def frf_residual(w, r):
    return ((K - w * w + 0.75 * G * r * r) ** 2 + (C * w) ** 2) * r * r - P * P


def test_newton_quadratic():
    res = newton(duffing, np.array([0.4, 0.0, 0.5]), tol=1e-14)
    assert res.success and res.iterations <= 8
    assert abs(frf_residual(0.5, np.hypot(*res.x[:2]))) < 1e-13


def test_newton_reports_failure():
    res = newton(duffing, np.array([0.4, 0.0, 0.5]), tol=1e-14, maxit=1)
    assert not res.success and "no convergence" in res.message


def test_tangent_is_null_vector():
    res = newton(duffing, np.array([0.4, 0.0, 0.5]), tol=1e-14)
    s = np.array([0.1, 0.1, 0.01])
    t = tangent(res.J, s)
    assert np.linalg.norm(t) == pytest.approx(1.0)
    assert np.abs((res.J * s) @ t).max() < 1e-12
    assert t[-1] > 0
    t2 = tangent(res.J, s, -t)
    np.testing.assert_allclose(t2, -t, atol=1e-12)


def test_continuation_through_two_folds():
    grid = np.linspace(0.5, 2.5, 201)
    x0 = np.array([P / (K - 0.25), 0.0, 0.5])
    br = trace_branch(duffing, x0, grid, y_scale=lambda x: 0.05 * max(np.hypot(x[0], x[1]), 0.1))
    assert br.success, br.message
    X = np.array([p.x for p in br.points])
    r = np.hypot(X[:, 0], X[:, 1])
    # every point is on the closed-form response curve
    assert np.max(np.abs(frf_residual(X[:, 2], r))) < 1e-9
    # two turning points (hardening Duffing: the peak bends right)
    assert len(br.folds) == 2
    w_folds = sorted(0.5 * (br.points[i - 1].x[2] + br.points[i].x[2]) for i in br.folds)
    # jump-down and jump-up frequencies from the closed form (discriminant of the cubic in r^2):
    # located here to the local step; independent check by a dense scan of the closed form
    ws = np.linspace(0.5, 2.5, 200001)
    nroots = []
    for w in ws[::1000]:
        co = [(0.75 * G) ** 2, 2 * 0.75 * G * (K - w * w), (K - w * w) ** 2 + (C * w) ** 2, -P * P]
        rr = np.roots(co)
        nroots.append(np.sum((np.abs(rr.imag) < 1e-9) & (rr.real > 0)))
    three = ws[::1000][np.array(nroots) == 3]
    assert w_folds[0] == pytest.approx(three.min(), abs=0.02)
    assert w_folds[1] == pytest.approx(three.max(), abs=0.02)
    # all grid points reached; three solutions at grid values inside the folded range
    on = [p.grid_index for p in br.points if p.on_grid]
    assert set(on) == set(range(grid.size))
    counts = collections.Counter(on)
    inside = [i for i in range(grid.size) if three.min() + 0.01 < grid[i] < three.max() - 0.01]
    assert inside and all(counts[i] == 3 for i in inside)
    # the peak of the upper branch is reached (no jump): max r vs closed-form backbone
    assert r.max() == pytest.approx(P / (C * np.sqrt(K + 0.75 * G * r.max() ** 2)), rel=2e-2)


def test_branch_stops_cleanly_on_failure():
    def bad(x):
        R, J = duffing(x)
        if x[2] > 1.0:
            return R * np.nan, J
        return R, J
    grid = np.linspace(0.5, 1.5, 41)
    br = trace_branch(bad, np.array([P / (K - 0.25), 0.0, 0.5]), grid,
                      y_scale=lambda x: 0.05 * max(np.hypot(x[0], x[1]), 0.1))
    assert not br.success and br.message
    assert max(p.x[2] for p in br.points) <= 1.0
