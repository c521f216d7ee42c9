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


# --- the LAPACK solves (issue 20): same Newton steps and tangents as a reference ----------

def _linear(J, b):
    """``ev`` of the affine ``R(x) = J x - b``: one Newton step from any ``x0`` is exact."""
    return lambda x: (J @ x - b, J)


def _near_fold(rng, n, smallest):
    """``J`` (n, n + 1) whose ``J_y`` (first n columns) has the singular value ``smallest``
    (a fold in ``lam``: the null vector of ``J`` is almost ``(v, 0)``), and its null vector."""
    U, _ = np.linalg.qr(rng.normal(size=(n, n)))
    V, _ = np.linalg.qr(rng.normal(size=(n, n)))
    s = np.concatenate([rng.uniform(1.0, 3.0, n - 1), [smallest]])
    Jy = (U * s) @ V.T
    col = U @ rng.normal(size=n) + U[:, -1]              # dR/dlam, not in the range of J_y at s = 0
    J = np.column_stack([Jy, col])
    _, _, vt = np.linalg.svd(J)
    return J, vt[-1]


@pytest.mark.parametrize("n", [1, 5, 40])
@pytest.mark.parametrize("seed", [0, 1])
def test_newton_step_equals_numpy_solve(n, seed):
    """One Newton step of an affine problem = ``numpy.linalg.solve`` of the same (bordered)
    system (reference: LAPACK gesv through numpy; tolerance: a few ulps times the condition
    number, about 1e2 here)."""
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(n, n + 1)) + 3.0 * np.eye(n, n + 1)
    b, x0, c = rng.normal(size=n), rng.normal(size=n + 1), rng.normal(size=n + 1)
    c[-1] += 3.0
    fixed = newton(_linear(J, b), x0, tol=1e-300, maxit=1)
    ref = np.linalg.solve(J[:, :n], b - J[:, n] * x0[n])
    np.testing.assert_allclose(fixed.x[:n], ref, rtol=1e-11, atol=1e-12)
    assert fixed.x[n] == x0[n]
    target = 0.7
    bord = newton(_linear(J, b), x0, constraint=c, target=target, tol=1e-300, maxit=1)
    ref = np.linalg.solve(np.vstack([J, c]), np.concatenate([b, [target]]))
    np.testing.assert_allclose(bord.x, ref, rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("smallest", [1e-3, 1e-8, 0.0])
def test_bordered_solves_at_a_fold(smallest):
    """At (and near) a fold ``J_y`` is (nearly) singular but the bordered matrix is regular:
    the pseudo-arclength Newton step and the tangent (with and without ``prev``) equal
    ``numpy.linalg.solve`` and the SVD null vector (reference) to 1e-10."""
    rng = np.random.default_rng(3)
    n = 30
    J, v = _near_fold(rng, n, smallest)
    assert abs(v[-1]) < 10 * smallest + 1e-14
    sigma = rng.uniform(0.5, 2.0, n + 1)
    ts = v / sigma                                       # null vector of J diag(sigma), scaled
    ts /= np.linalg.norm(ts)
    prev = ts + 0.05 * rng.normal(size=n + 1)
    t = tangent(J, sigma, prev)
    np.testing.assert_allclose(t, ts * np.sign(ts @ prev), rtol=0, atol=1e-10)
    t0 = tangent(J, sigma)                               # border e_lam is singular here: SVD
    np.testing.assert_allclose(abs(t0 @ ts), 1.0, rtol=0, atol=1e-10)
    b, x0 = rng.normal(size=n), rng.normal(size=n + 1)
    c = v + 0.1 * rng.normal(size=n + 1)
    r = newton(_linear(J, b), x0, constraint=c, target=0.3, tol=1e-300, maxit=1)
    ref = np.linalg.solve(np.vstack([J, c]), np.concatenate([b, [0.3]]))
    np.testing.assert_allclose(r.x, ref, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tangent_without_prev_equals_svd(seed):
    """Away from a fold the tangent bordered by ``e_lam`` is the SVD null vector with
    ``t_lam > 0`` (reference: ``numpy.linalg.svd``; tolerance 1e-12 for these well-conditioned
    matrices)."""
    rng = np.random.default_rng(seed)
    n = 25
    J = rng.normal(size=(n, n + 1)) + 4.0 * np.eye(n, n + 1)
    sigma = rng.uniform(0.5, 2.0, n + 1)
    _, _, vt = np.linalg.svd(J * sigma)
    ref = vt[-1] * np.sign(vt[-1][-1])
    np.testing.assert_allclose(tangent(J, sigma), ref, rtol=0, atol=1e-12)


def test_tangent_with_tiny_scales(recwarn):
    """``sigma`` at the floor of the y-scale (1e-300, a zero response): the tangent is solved
    in scaled coordinates, so nothing overflows (no warning), and it is ``z / sigma``
    normalised, ``z`` the null vector of ``J`` (reference: ``numpy.linalg.svd`` of the
    well-scaled ``J``; 1e-12)."""
    rng = np.random.default_rng(5)
    n = 6
    J = rng.normal(size=(n, n + 1)) + 3.0 * np.eye(n, n + 1)
    sigma = np.full(n + 1, 1e-300)
    sigma[-1] = 0.01
    z = np.linalg.svd(J)[2][-1]
    ref = z * (1e-300 / sigma)
    ref /= np.linalg.norm(ref)
    prev = 1e10 * (ref + 0.1)              # a previous tangent rescaled by sigma_old / sigma
    ref *= np.sign(ref @ prev)
    np.testing.assert_allclose(tangent(J, sigma, prev), ref, rtol=0, atol=1e-12)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]
