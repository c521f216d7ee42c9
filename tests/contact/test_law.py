"""Tests of the contact element :class:`contact.Contact2D` and :func:`contact.simulate_batch`, and
the invariants it shares with :class:`contact.law3d.Contact3D` (section "both dimensions": one test
each, parametrised by the dimension; the 3D contact's separation physics and references are in
``tests/contact/test_law3d.py``, whose module docstring lists the 3D sources).

Reference values and their sources
----------------------------------
* 1D motion: the Jenkins element (elastic spring in series with a Coulomb
  slider), closed form ``f = clip(f_prev + k ds, -mu n, mu n)`` on every
  monotone piece; loop area ``4 mu n (A - mu n / k)`` per cycle.
* Small motion: eq. (2) of Yang & Menq (1998), ``f = k (u - u0) + f0``.
* Circle: eqs. (17)-(21), ``phi = theta + acos(1/a)`` with ``a = k r / (mu n)``
  and the slip speed ``c = omega sqrt(a^2 - 1)`` (eq. 20).
* Invariants (|f| <= mu n, energy, rotation/reflection, subdivision, state
  carry) follow from the model (eqs. 1-3) and the exact segment update.

Default parameters: ``k = 10 N/m``, ``mu = 0.5``, ``n = 2 N``, so that
``mu n = 1 N`` and the stick length scale ``mu n / k = 0.1 m``.

Round-off tolerance ``ROUND = 1e-12`` (relative to ``mu n``): every step of the
exact kernel is a handful of floating-point operations with relative error
``~1e-16``; paths here have at most a few hundred steps and the force is
bounded by ``mu n``, so accumulated round-off stays below ``1e-13 mu n``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import contact
from contact import Contact2D, ContactState, FrictionInputError, simulate_batch
from contact import _law3d_kernels as k3
from contact.law3d import PHASES, Contact3D

K0 = 10.0          # [N/m]
MU = 0.5           # [1]
NL = 2.0           # [N]
F = MU * NL        # slip load [N]
ELL = F / K0       # stick length scale [m]
ROUND = 1e-12      # relative round-off tolerance (see module docstring)
KANISO = np.array([[20.0, 5.0], [5.0, 10.0]])

HYP = dict(deadline=None, max_examples=40)
# time-varying normal loads [N]: zero or within [1e-3, 3]; far smaller slip
# loads are a known bug (see test_extreme_slip_load_scale)
LOADS = st.one_of(st.just(0.0), st.floats(1e-3, 3.0))


# --------------------------------------------------------------------------- helpers
def _finite(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)


@st.composite
def paths(draw, min_n=1, max_n=30, scales=(0.03, 0.3, 1.0, 3.0, 10.0)):
    """Random piecewise-linear path; step size ``scale * mu n / k``."""
    n = draw(st.integers(min_n, max_n))
    scale = draw(st.sampled_from(scales)) * ELL
    steps = draw(hnp.arrays(np.float64, (n, 2), elements=_finite(-1.0, 1.0)))
    u0 = draw(hnp.arrays(np.float64, (2,), elements=_finite(-1.0, 1.0)))
    return u0 + scale * np.cumsum(steps, axis=0)


@st.composite
def spd_matrices(draw):
    """Symmetric positive definite 2x2 stiffness, eigenvalues in [2, 40] N/m."""
    k1 = draw(_finite(2.0, 40.0))
    k2 = draw(_finite(2.0, 40.0))
    a = draw(_finite(0.0, math.pi))
    c, s = math.cos(a), math.sin(a)
    kxy = (k1 - k2) * c * s
    return np.array([[k1 * c * c + k2 * s * s, kxy], [kxy, k1 * s * s + k2 * c * c]])


def stiffnesses():
    return st.one_of(st.just(K0), spd_matrices())


def kmat(k):
    k = np.asarray(k, float)
    return k * np.eye(2) if k.ndim == 0 else k


def rot(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def refl(a):
    """Reflection across the line through the origin at angle ``a``."""
    return np.array([[math.cos(2 * a), math.sin(2 * a)], [math.sin(2 * a), -math.cos(2 * a)]])


def subdivide(u, m):
    """Split every segment of ``u`` into ``m`` equal pieces; sample ``i`` lands at ``i*m``."""
    n = u.shape[0]
    out = np.empty(((n - 1) * m + 1, u.shape[1]))
    out[0] = u[0]
    t = np.arange(1, m) / m
    for i in range(1, n):
        out[(i - 1) * m + 1:i * m] = u[i - 1] + t[:, None] * (u[i] - u[i - 1])
        out[i * m] = u[i]  # the vertices themselves, not re-rounded
    return out


def jenkins(s, k, Fs, f0=0.0):
    """Jenkins element on a 1D coordinate path ``s`` (closed form, per monotone piece)."""
    f = np.empty_like(s)
    f[0] = f0
    for i in range(1, len(s)):
        f[i] = min(Fs, max(-Fs, f[i - 1] + k * (s[i] - s[i - 1])))
    return f


def radial_return(u, k, Fs, f0):
    """A radial-return (backward Euler) scheme, for contrast only."""
    f = np.empty_like(u)
    f[0] = f0
    for i in range(1, len(u)):
        t = f[i - 1] + k * (u[i] - u[i - 1])
        nt = math.hypot(*t)
        f[i] = t if nt <= Fs else t * (Fs / nt)
    return f


def ellipse(A, B, n_per_cycle, cycles):
    th = np.linspace(0.0, 2 * np.pi * cycles, n_per_cycle * cycles + 1)
    return np.c_[A * np.cos(th), B * np.sin(th)]


# ====================================================================== closed forms
@pytest.mark.parametrize("angle", [0.0, 0.3, math.pi / 2, 2.0, -2.7])
@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.37, -1.3)])
@pytest.mark.parametrize("k, mu, n", [(K0, MU, NL), (250.0, 0.3, 7.0), (1.0, 1.0, 1e-3)])
def test_jenkins_1d_back_and_forth(angle, offset, k, mu, n):
    """Motion on a line: Jenkins element; force along the line, clipped at mu n.

    Reference: closed form of the Jenkins element.  The amplitudes (3.7, 2.3
    and 5.1 stick lengths) and the step 0.13 stick lengths never put a sample
    exactly on the limit.  Tolerance ``ROUND * mu n``.
    """
    Fs = mu * n
    ell = Fs / k
    legs = [0.0, 3.7, -2.3, 5.1, -5.1, 5.1, 0.4]
    s = [np.array([0.0])]
    for a, b in zip(legs[:-1], legs[1:]):
        m = int(math.ceil(abs(b - a) / 0.13))
        s.append(np.linspace(a, b, m + 1)[1:])
    s = np.concatenate(s) * ell
    e = np.array([math.cos(angle), math.sin(angle)])
    u = np.asarray(offset) + s[:, None] * e
    res = Contact2D(k, mu, n).simulate_path(u)
    fs = jenkins(s, k, Fs)
    np.testing.assert_allclose(res.f, fs[:, None] * e, rtol=0, atol=ROUND * Fs)
    # slipped length on each segment: |ds| minus the stick part (closed form)
    stick = np.abs(np.diff(fs)) / k
    slip = np.abs(np.diff(s)) - np.where(np.abs(np.abs(fs[1:]) - Fs) < 1e-9 * Fs, stick, np.abs(np.diff(s)))
    np.testing.assert_allclose(res.slip[1:], slip, rtol=0, atol=ROUND * ell)
    # energy over one full steady cycle +5.1 -> -5.1 -> +5.1 (saturated at +mu n
    # at both ends): loop area 4 F (A - F/k)
    i0, i1 = np.flatnonzero(s == 5.1 * ell)
    A = 5.1 * ell
    np.testing.assert_allclose(res.energy[i1] - res.energy[i0], 4 * Fs * (A - ell), rtol=1e-12)


@pytest.mark.parametrize("frac", [0.25, 0.5, 0.999, 1.001, 1.5, 3.0])
def test_jenkins_reversal_stick_length(frac):
    """After saturation at +mu n, reversing sticks for exactly ``2 mu n / k``.

    Closed form (Jenkins): reverse travel ``d`` gives ``f = mu n - k d`` for
    ``d <= 2 mu n / k`` and ``-mu n`` beyond.  Motion along x (no round-off in
    the direction).
    """
    d = frac * 2 * ELL
    u = np.array([[0.0, 0.0], [3 * ELL, 0.0], [3 * ELL - d, 0.0]])
    res = Contact2D(K0, MU, NL).simulate_path(u)
    expect = max(F - K0 * d, -F)
    np.testing.assert_allclose(res.f[1], [F, 0.0], rtol=0, atol=ROUND * F)
    np.testing.assert_allclose(res.f[2], [expect, 0.0], rtol=0, atol=ROUND * F)
    assert res.slipping[2] == (frac > 1)
    np.testing.assert_allclose(res.slip[2], max(d - 2 * ELL, 0.0), rtol=0, atol=ROUND * ELL)


@settings(**HYP)
@given(k=stiffnesses(), data=st.data())
def test_stuck_small_motion(k, data):
    """Small motion sticks: ``f = k (u - u0) + f0`` (eq. 2), no slip, no energy.

    ``|f0| <= 0.5 mu n`` and ``|u - u0| <= 0.45 mu n / k_max`` keep
    ``|f| <= 0.95 mu n``.  Tolerance ``ROUND * mu n``.
    """
    K = kmat(k)
    kmax = np.linalg.eigvalsh(K).max()
    n = data.draw(st.integers(1, 30))
    r = data.draw(hnp.arrays(np.float64, (n,), elements=_finite(0.0, 0.45))) * F / kmax
    a = data.draw(hnp.arrays(np.float64, (n,), elements=_finite(-4.0, 4.0)))
    u0 = np.array([0.3, -0.2])
    u = u0 + np.c_[r * np.cos(a), r * np.sin(a)]
    u[0] = u0
    fa = data.draw(_finite(-4.0, 4.0))
    f0 = data.draw(_finite(0.0, 0.5)) * F * np.array([math.cos(fa), math.sin(fa)])
    res = Contact2D(k, MU, NL).simulate_path(u, f0=f0)
    np.testing.assert_allclose(res.f, (u - u0) @ K.T + f0, rtol=0, atol=ROUND * F)
    assert not res.slipping.any()
    assert np.all(res.slip == 0.0) and np.all(res.energy == 0.0)
    np.testing.assert_allclose(res.w, np.broadcast_to(u0 - np.linalg.solve(K, f0), u.shape),
                               rtol=0, atol=ROUND * ELL)


def _circle_run(a, n_per_cycle, cycles=2):
    r = a * ELL
    th = np.linspace(0.0, 2 * np.pi * cycles, n_per_cycle * cycles + 1)
    u = r * np.c_[np.cos(th), np.sin(th)]
    alpha = math.acos(1.0 / a)
    fe = F * np.c_[np.cos(th + alpha), np.sin(th + alpha)]   # eq. (21)
    res = Contact2D(K0, MU, NL).simulate_path(u, f0=fe[0])
    return res, fe, th


@pytest.mark.parametrize("a", [1.05, 1.5, 3.0, 10.0])
def test_circle_steady_state_eq19(a):
    """Circle of radius ``r = a mu n / k``, CCW: steady slip at ``|f| = mu n``.

    Paper eq. (19): ``phi = theta + acos(1/a)`` -- the force is rotated by
    ``acos(mu n / (k r))`` from the radial direction *towards the direction of
    motion* (it leads ``u`` in phase; it lags the velocity by ``asin(1/a)``).
    Eq. (20): the contact never sticks, and the slip speed is
    ``omega sqrt(r^2 - (mu n/k)^2)``, so the energy per cycle is
    ``2 pi mu n sqrt(r^2 - (mu n/k)^2)``.

    The path is a polygon with N vertices on the circle; the exact segment
    update makes the force at the vertices converge at second order in the
    sample spacing (measured ratio of errors for N = 200 vs 400 is
    3.98-4.00 for a in [1.05, 10]).  Checked: observed order in [1.9, 2.1],
    and the error at N = 400 below ``1.1 * e_200 / 4``.
    """
    errs, derrs = [], []
    r = a * ELL
    D_exact = 2 * np.pi * F * math.sqrt(r * r - ELL * ELL)
    for n in (200, 400):
        res, fe, _ = _circle_run(a, n)
        np.testing.assert_allclose(np.hypot(*res.f.T), F, rtol=ROUND)
        assert res.slipping[1:].all()
        errs.append(np.hypot(*(res.f - fe).T).max() / F)
        derrs.append(abs(res.energy[n] - D_exact) / D_exact)
    p = math.log2(errs[0] / errs[1])
    assert 1.9 < p < 2.1, (errs, p)
    assert errs[1] < 1.1 * errs[0] / 4
    assert errs[1] < 1e-3
    pe = math.log2(derrs[0] / derrs[1])
    assert 1.9 < pe < 2.1, (derrs, pe)


@pytest.mark.parametrize("a", [1.5, 3.0, 10.0])
def test_circle_from_rest_reaches_eq19(a):
    """Starting at rest on the circle, the force converges to eq. (19).

    Before the first slip (eq. 2) ``f = k (u - u0)``; slip starts at
    ``theta_1 = 2 asin(1/(2a))``.  Writing ``delta = phi - theta``, eq. (17)
    gives ``d delta/d theta = a cos(delta) - 1``; at onset
    ``delta_0 = pi/2 - theta_1/2`` and ``delta`` decreases to
    ``delta* = acos(1/a)``, and concavity of cos on [0, pi/2] bounds
    ``delta - delta* <= (delta_0 - delta*) exp(-sqrt(a^2-1) (theta - theta_1))``.
    Compared with the run started on the steady state (same polygon), with
    a factor 2 for the polygon's slightly different contraction rate.
    """
    n = 400
    r = a * ELL
    th = np.linspace(0.0, 8 * np.pi, 4 * n + 1)
    u = r * np.c_[np.cos(th), np.sin(th)]
    rest = Contact2D(K0, MU, NL).simulate_path(u)
    steady, _, _ = _circle_run(a, n, cycles=4)
    th1 = 2 * math.asin(1 / (2 * a))
    stuck = th < th1 * (1 - 1e-9)
    np.testing.assert_allclose(rest.f[stuck], K0 * (u[stuck] - u[0]), rtol=0, atol=ROUND * F)
    assert not rest.slipping[stuck].any()
    late = th > th1 + 2 * np.pi / n
    np.testing.assert_allclose(np.hypot(*rest.f[late].T), F, rtol=ROUND)
    d0 = math.pi / 2 - th1 / 2 - math.acos(1 / a)
    bound = 2 * F * d0 * np.exp(-math.sqrt(a * a - 1) * (th - th1)) + ROUND * F
    diff = np.hypot(*(rest.f - steady.f).T)
    check = th > np.pi
    assert np.all(diff[check] <= bound[check])
    assert diff[-1] < 1e-8 * F   # "steady state within a few cycles" (paper, Section 3)


# ========================================================================= invariants
@settings(deadline=None, max_examples=25)
@given(u=paths(min_n=2, max_n=15))
def test_energy_balance_by_fine_quadrature(u):
    """Work ``int f . du`` = change of ``|f|^2 / (2k)`` + dissipated energy (isotropic k).

    Independent computation: the path is cut into m = 200 pieces per segment
    (exact forces there by subdivision invariance) and ``int f . du`` is
    integrated by the trapezoidal rule.  Tolerance from the trapezoid error on
    each segment of length L, h = L/m: with ``g = f . e``, stick is linear
    (exact), slip has ``|g''| <= 2 k^2 / (mu n) max(sin^2 cos) = 0.77 k^2/(mu n)``
    (error ``L h^2 |g''| / 12``), and the single stick-to-slip kink per segment
    has a slope jump ``<= k`` (error ``k h^2 / 8``); times 2 for safety.
    """
    m = 200
    res = Contact2D(K0, MU, NL).simulate_path(u)
    uf = subdivide(u, m)
    ff = Contact2D(K0, MU, NL).simulate(uf, f0=res.f[0])
    du = np.diff(uf, axis=0)
    work = np.sum(0.5 * (ff[1:] + ff[:-1]) * du)
    stored = (np.sum(res.f[-1] ** 2) - np.sum(res.f[0] ** 2)) / (2 * K0)
    L = np.hypot(*np.diff(u, axis=0).T)
    h = L / m
    tol = 2 * np.sum(0.77 * K0 ** 2 / F * L * h ** 2 / 12 + K0 * h ** 2 / 8)
    tol += ROUND * (F * L.sum() + F * ELL)
    assert abs(work - stored - res.energy[-1]) <= tol


@settings(**HYP)
@given(u=paths(), angle=_finite(-math.pi, math.pi), reflect=st.booleans(),
       shift=hnp.arrays(np.float64, (2,), elements=_finite(-1.0, 1.0)))
def test_rotation_reflection_translation_invariance(u, angle, reflect, shift):
    """Isotropic k: ``f(Q u + c) = Q f(u)`` for rotations and reflections Q.

    Eqs. (1)-(3) contain only Euclidean quantities.  Tolerance ``ROUND mu n``;
    the shift changes the rounding of the increments by ``~eps |u| k``.
    """
    Q = refl(angle) if reflect else rot(angle)
    base = Contact2D(K0, MU, NL).simulate_path(u)
    moved = Contact2D(K0, MU, NL).simulate_path(u @ Q.T + shift)
    np.testing.assert_allclose(moved.f, base.f @ Q.T, rtol=0, atol=ROUND * F)
    np.testing.assert_allclose(moved.energy, base.energy, rtol=ROUND, atol=ROUND * F * ELL)


@settings(**HYP)
@given(K=spd_matrices(), u=paths(), angle=_finite(-math.pi, math.pi), reflect=st.booleans())
def test_anisotropic_covariance(K, u, angle, reflect):
    """Anisotropic k: ``f(Q u; Q k Q^T) = Q f(u; k)`` (the return mapping is covariant).

    Tolerance ``1e-11 mu n``: Newton's method converges to round-off but the
    two eigen-decompositions round differently.
    """
    Q = refl(angle) if reflect else rot(angle)
    KQ = Q @ K @ Q.T
    KQ = 0.5 * (KQ + KQ.T)
    if KQ[0, 1] == 0.0 and KQ[0, 0] == KQ[1, 1]:
        return
    f1 = Contact2D(K, MU, NL).simulate(u)
    f2 = Contact2D(KQ, MU, NL).simulate(u @ Q.T)
    np.testing.assert_allclose(f2, f1 @ Q.T, rtol=0, atol=1e-11 * F)


@settings(**HYP)
@given(u=paths(), alpha=st.sampled_from([1e-3, 0.1, 7.0, 1e4]), beta=st.sampled_from([1e-2, 3.0, 1e3]))
def test_dimensionless_form(u, alpha, beta):
    """The paper's scaling ``u_bar = k u / mu n``, ``f_bar = f / mu n``.

    Multiplying the slip load by ``alpha`` and the stiffness by ``beta`` while
    scaling ``u`` by ``alpha / beta`` multiplies the force by ``alpha``.
    """
    f1 = Contact2D(K0, MU, NL).simulate(u)
    f2 = Contact2D(K0 * beta, MU, NL * alpha).simulate(u * (alpha / beta))
    np.testing.assert_allclose(f2 / alpha, f1, rtol=0, atol=ROUND * F)


def test_radial_return_is_not_subdivision_invariant():
    """Contrast for :func:`test_subdivision_invariance` (numbers from its docstring)."""
    u = np.array([[0.0, 0.0], [ELL, 0.0]])
    f0 = np.array([0.0, F])
    exact = 2 * math.atan(math.exp(-1.0))   # eq. (9) on a straight segment
    ours = Contact2D(K0, MU, NL).simulate(subdivide(u, 2), f0=f0)
    rr1 = radial_return(u, K0, F, f0)
    rr2 = radial_return(subdivide(u, 2), K0, F, f0)
    angle = lambda f: math.atan2(f[1], f[0])  # noqa: E731
    assert abs(angle(ours[-1]) - exact) < 1e-14
    assert abs(angle(rr1[-1]) - math.pi / 4) < 1e-14
    assert abs(angle(rr2[-1]) - angle(rr1[-1])) > 0.025   # 1.64 deg


@settings(**HYP)
@given(k=stiffnesses(), u=paths(min_n=2), data=st.data(), vary=st.booleans())
def test_state_carry_exact(k, u, data, vary):
    """Two chunks with the state passed on equal one call, bit for bit."""
    n = u.shape[0]
    j = data.draw(st.integers(1, n - 1))
    nl = data.draw(hnp.arrays(np.float64, (n,), elements=LOADS)) if vary else None
    c = Contact2D(k, MU, NL, substeps=2)
    whole = c.simulate_path(u, normal_load=nl)
    a = c.simulate_path(u[:j], normal_load=None if nl is None else nl[:j])
    b = c.simulate_path(u[j:], a.state, normal_load=None if nl is None else nl[j:])
    for name in ("f", "slipping", "slip", "energy"):
        np.testing.assert_array_equal(np.concatenate([getattr(a, name), getattr(b, name)]),
                                      getattr(whole, name), err_msg=name)
    # w = u - f @ inv(k).T is a NumPy matmul whose rounding depends on the array
    # length (SIMD blocking), so it matches to one ulp only
    np.testing.assert_allclose(np.concatenate([a.w, b.w]), whole.w, rtol=0, atol=ROUND * ELL)
    np.testing.assert_array_equal(b.state.u, whole.state.u)
    np.testing.assert_array_equal(b.state.f, whole.state.f)
    assert b.state.energy == whole.state.energy
    np.testing.assert_array_equal(whole.state.u, u[-1])
    np.testing.assert_array_equal(whole.state.f, whole.f[-1])
    assert whole.state.energy == whole.energy[-1]


@pytest.mark.parametrize("k", [K0, KANISO])
def test_simulate_path_outputs(k):
    """``f[0] == f0``; ``w = u - k^-1 f`` (eq. 1); ``simulate`` equals ``simulate_path().f``."""
    u = ellipse(0.3, 0.1, 50, 2)
    f0 = np.array([0.3, -0.4]) * F
    c = Contact2D(k, MU, NL)
    res = c.simulate_path(u, f0=f0)
    assert isinstance(res.state, ContactState)
    np.testing.assert_array_equal(res.f[0], f0)
    np.testing.assert_allclose(res.w, u - res.f @ np.linalg.inv(kmat(k)).T, rtol=0, atol=ROUND * ELL)
    # simulate's force-only loop takes a shortcut for continuing slip and
    # fuses multiply-adds: equal to simulate_path to round-off, not bitwise
    np.testing.assert_allclose(c.simulate(u, f0), res.f, rtol=0, atol=ROUND * F)
    assert c.slip_limit == F
    # one sample: nothing moves
    one = c.simulate_path(u[:1], f0=f0)
    np.testing.assert_array_equal(one.f, f0[None])
    assert one.energy[0] == 0.0 and not one.slipping[0]


def test_isotropic_matrix_uses_exact_kernel():
    """``k = 10 I`` given as a matrix gives exactly the scalar result."""
    u = ellipse(0.5, 0.2, 40, 2)
    c = Contact2D([[K0, 0.0], [0.0, K0]], MU, NL, substeps=7)
    assert c.isotropic
    np.testing.assert_array_equal(c.simulate(u), Contact2D(K0, MU, NL).simulate(u))


@pytest.mark.parametrize("axis", [0, 1])
@pytest.mark.parametrize("angle", [0.0, 0.6])
def test_anisotropic_along_eigenvector_is_jenkins(axis, angle):
    """Motion along an eigenvector of k is 1D: Jenkins with that eigenvalue.

    The return mapping keeps f on the eigen-line and is exact there.
    Tolerance ``1e-11 mu n`` (the eigen-decomposition is recomputed by the
    kernel, rounding the eigenvectors at ``~1e-16``).
    """
    Q = rot(angle)
    K = Q @ np.diag([20.0, 10.0]) @ Q.T
    K = 0.5 * (K + K.T)
    e = Q[:, axis]
    ke = [20.0, 10.0][axis]
    s = np.concatenate([np.linspace(0, 0.23, 24), np.linspace(0.23, -0.31, 55)[1:], np.linspace(-0.31, 0.05, 37)[1:]])
    res = Contact2D(K, MU, NL).simulate_path(s[:, None] * e)
    np.testing.assert_allclose(res.f, jenkins(s, ke, F)[:, None] * e, rtol=0, atol=1e-11 * F)


# ================================================================ time-varying load
@settings(**HYP)
@given(k=stiffnesses(), u=paths(), data=st.data())
def test_time_varying_load_bound(k, u, data):
    """``|f_i| <= mu n_i`` with the load ``n_i`` of the segment ending at sample i."""
    n = u.shape[0]
    nl = data.draw(hnp.arrays(np.float64, (n,), elements=LOADS))
    res = Contact2D(k, MU, NL).simulate_path(u, normal_load=nl)
    fn = np.hypot(*res.f.T)
    assert np.all(fn <= MU * nl * (1 + ROUND))
    assert np.all(res.f[nl == 0.0] == 0.0)
    assert np.all(np.diff(res.energy) >= 0)


def _saturated_state(c):
    """Slip along an arc so that f is saturated in a generic direction."""
    th = np.linspace(0.0, 1.0, 30)
    res = c.simulate_path(0.4 * np.c_[np.cos(th), np.sin(th)] - [0.4, 0.0])
    assert abs(math.hypot(*res.state.f) - c.slip_limit) <= ROUND * c.slip_limit
    return res.state


@pytest.mark.parametrize("ratio", [0.9, 0.5, 1e-3])
def test_load_drop_isotropic_closed_form(ratio):
    """A drop of n at rest: instantaneous slip along f to the new limit.

    Isotropic k: ``w`` moves along ``f`` (eq. 3), so ``f`` keeps its direction
    and shrinks to ``mu n_new``; slip ``(|f| - mu n_new)/k``, dissipation
    ``mu n_new`` times that.  A later rise of n changes nothing at rest.
    """
    c = Contact2D(K0, MU, NL)
    st0 = _saturated_state(c)
    u = np.repeat(st0.u[None], 3, axis=0)
    nl = np.array([NL * ratio, NL * ratio, NL])
    res = c.simulate_path(u, st0, normal_load=nl)
    Fn = MU * NL * ratio
    np.testing.assert_allclose(res.f[0], st0.f * (Fn / F), rtol=0, atol=ROUND * F)
    np.testing.assert_allclose(res.f[1:], res.f[[0, 0]], rtol=0, atol=ROUND * F)
    assert res.slipping[0]
    assert np.all(res.slip[1:] <= ROUND * ELL)   # see the known-bug test for exact zero
    np.testing.assert_allclose(res.slip[0], (F - Fn) / K0, rtol=1e-12)
    np.testing.assert_allclose(res.energy[0] - st0.energy, Fn * (F - Fn) / K0, rtol=1e-12)


def test_load_drop_anisotropic():
    """Anisotropic k: after the drop ``|f| = mu n_new`` and backward Euler of eq. (3):
    ``f_old = (I + gamma k) f_new`` with ``gamma >= 0`` (residual at round-off)."""
    c = Contact2D(KANISO, MU, NL)
    st0 = _saturated_state(c)
    res = c.simulate_path(st0.u[None], st0, normal_load=np.array([NL / 2]))
    fnew = res.f[0]
    np.testing.assert_allclose(math.hypot(*fnew), F / 2, rtol=ROUND)
    # gamma from the x-component, then the y-component must agree
    v = KANISO @ fnew
    gamma = np.dot(st0.f - fnew, v) / np.dot(v, v)
    assert gamma > 0
    np.testing.assert_allclose(fnew + gamma * v, st0.f, rtol=0, atol=1e-12 * F)
    np.testing.assert_allclose(res.slip[0], gamma * F / 2, rtol=1e-12)


@pytest.mark.parametrize("k", [K0, KANISO])
def test_zero_load_in_path_gives_zero_force_then_restick(k):
    """n = 0 on some segments: f = 0 there; afterwards stick restarts from f = 0."""
    c = Contact2D(k, MU, NL)
    u = ellipse(0.4, 0.2, 100, 1)   # |k du| <= 0.63 mu n: the restart sticks
    nl = np.full(len(u), NL)
    nl[10:15] = 0.0
    res = c.simulate_path(u, normal_load=nl)
    assert np.all(res.f[10:15] == 0.0)
    np.testing.assert_allclose(res.f[15], kmat(k) @ (u[15] - u[14]), rtol=0, atol=ROUND * F)
    np.testing.assert_allclose(res.slip[10:15], np.hypot(*np.diff(u, axis=0)[9:14].T), rtol=1e-15)
    assert np.all(res.energy[10:15] == res.energy[9])


def test_moving_load_drop_reaches_new_limit():
    """Drop while slipping outward: the force is at the new limit at the end."""
    c = Contact2D(K0, MU, NL)
    u = np.array([[0.0, 0.0], [0.3, 0.0], [0.4, 0.05], [0.5, 0.1]])
    nl = np.array([NL, NL, NL / 4, NL / 4])
    res = c.simulate_path(u, normal_load=nl)
    np.testing.assert_allclose(np.hypot(*res.f.T)[1:], MU * nl[1:], rtol=ROUND)


# ======================================================================= anisotropic
def _aniso_error(n_per_cycle, A=0.3, B=0.15, ref_substeps=1000):
    u = ellipse(A, B, n_per_cycle, 2)
    ref = Contact2D(KANISO, MU, NL, substeps=ref_substeps).simulate(u)
    f = Contact2D(KANISO, MU, NL).simulate(u)
    last = slice(n_per_cycle, None)
    err = np.hypot(*(f - ref)[last].T).max()
    kdu = np.hypot(*(np.diff(u, axis=0) @ KANISO.T).T).max()
    return err, kdu


def test_anisotropic_first_order_and_constant():
    """Return mapping converges at first order; the constant C of the docstring.

    Reference: the same kernel with 1000 substeps on the same polygon (its own
    error is 1000 times smaller, i.e. < 0.1 % of the errors measured here).
    Ellipse ``u = (0.3 cos t, 0.15 sin t)`` m (``|k u| / mu n`` up to 6.7),
    k = [[20, 5], [5, 10]] N/m, mu n = 1 N, second cycle.

    Measured ``C = max|f - f_ref| / max|k du|`` (force error per unit of
    ``|k du| / (mu n)``, in units of ``mu n``): 0.129 at N = 100, 0.139 at
    N = 200 per cycle (-> ~0.147 at N = 800).  Over ellipses of other sizes and
    aspect ratios the measured C ranged 0.004-0.22 (largest for a circle near
    the slip onset, ``|k u| ~ 2.3 mu n``); for an isotropic k on a circle the
    leading term is ``C = 1/(2a)`` (see the next test), so "C of order 0.5" in
    the Contact2D docstring is an upper bound reached only as ``a -> 1``.
    """
    e1, kdu1 = _aniso_error(100)
    e2, kdu2 = _aniso_error(200)
    order = math.log2(e1 / e2)
    assert 0.85 < order < 1.15, order
    C1, C2 = e1 / kdu1, e2 / kdu2
    assert 0.12 < C1 < 0.14 and 0.13 < C2 < 0.15, (C1, C2)
    assert C2 < 0.5


@pytest.mark.parametrize("a", [1.2, 3.0, 10.0])
def test_return_mapping_constant_on_circle(a):
    """Isotropic k (as a matrix with 1e-9 anisotropy, so the return-mapping
    kernel runs): on a circle started on its steady state the force error
    tends to ``C |k du|`` with ``C = 1/(2a)``.

    Derivation: with ``beta`` the angle between f and the chord and
    ``delta = k |du| / mu n``, one radial-return step turns f by
    ``delta sin b - delta^2 sin b cos b + ...``, the exact update (eq. 9) by
    ``delta sin b - delta^2 sin b cos b / 2 + ...``; balancing the difference
    gives an angle offset ``delta sin(beta) / 2`` with ``sin beta = 1/a``
    (eq. 19).  The next-order term is O(delta): at N = 400 per cycle the
    measured ratio to 1/(2a) is 0.97-0.99; tolerance 5 %.
    """
    n = 400
    r = a * ELL
    th = np.linspace(0.0, 4 * np.pi, 2 * n + 1)
    u = r * np.c_[np.cos(th), np.sin(th)]
    al = math.acos(1 / a)
    f0 = F * np.array([math.cos(al), math.sin(al)])
    exact = Contact2D(K0, MU, NL).simulate(u, f0)
    rm = Contact2D([[K0, 1e-9], [1e-9, K0]], MU, NL).simulate(u, f0)
    err = np.hypot(*(rm - exact)[n:].T).max()
    kdu = K0 * np.hypot(*np.diff(u, axis=0).T).max()
    np.testing.assert_allclose(err / kdu, 1 / (2 * a), rtol=0.05)


def test_nearly_isotropic_substeps_converge_to_exact():
    """k = [[20, 1e-9], [1e-9, 20]]: the aniso kernel with substeps -> exact iso result.

    First order: the error times ``substeps`` is constant (ratios within
    10 %), and below the docstring's ``0.5 |k du| / substeps`` (C <= 0.5);
    the 1e-9 anisotropy itself changes f by ``~1e-10 mu n``.
    """
    u = ellipse(0.12, 0.08, 60, 2)
    kdu = 20.0 * np.hypot(*np.diff(u, axis=0).T).max()
    exact = Contact2D(20.0, MU, NL).simulate(u)
    errs = []
    for sub in (10, 100, 1000):
        c = Contact2D([[20.0, 1e-9], [1e-9, 20.0]], MU, NL, substeps=sub)
        assert not c.isotropic
        errs.append(np.abs(c.simulate(u) - exact).max())
        assert errs[-1] < 0.5 * kdu / sub
    assert 9.0 < errs[0] / errs[1] < 11.0 and 9.0 < errs[1] / errs[2] < 11.0, errs


# ========================================================================== zero load
@pytest.mark.parametrize("mu, n", [(0.0, NL), (MU, 0.0), (0.0, 0.0)])
@pytest.mark.parametrize("k", [K0, KANISO])
def test_zero_slip_limit(mu, n, k):
    """``mu n == 0`` is valid: the element transmits no force and dissipates nothing."""
    u = ellipse(0.3, 0.2, 20, 1)
    c = Contact2D(k, mu, n)
    assert c.slip_limit == 0.0
    res = c.simulate_path(u)
    assert np.all(res.f == 0.0) and np.all(res.energy == 0.0)
    np.testing.assert_array_equal(res.w, u)
    assert np.all(simulate_batch(k, mu, n, np.stack([u, -u])) == 0.0)
    with pytest.raises(FrictionInputError, match="`f0`"):
        c.simulate(u, f0=[1e-3, 0.0])


def test_f0_on_the_limit_accepted():
    """``|f0| = mu n (1 + 1e-13)`` is round-off and accepted; the result obeys the bound."""
    c = Contact2D(K0, MU, NL)
    f0 = np.array([0.6, 0.8]) * F * (1 + 1e-13)
    f = c.simulate(np.array([[0.0, 0.0], [0.01, 0.0]]), f0=f0)
    assert np.all(np.hypot(*f[1:].T) <= F * (1 + ROUND))


# ========================================================================== bad input
U_OK = np.array([[0.0, 0.0], [0.1, 0.2]])


@pytest.mark.parametrize("f0, match", [
    ([1.5 * F, 0.0], r"`f0` must satisfy \|f0\| <= mu\*normal_load"),
    ([0.8 * F, 0.8 * F], r"`f0` must satisfy"),
    ([F * (1 + 1e-9), 0.0], r"`f0` must satisfy"),
    ([np.nan, 0.0], r"`f0` must be finite"),
    ([0.0, np.inf], r"`f0` must be finite"),
    ([0.1, 0.2, 0.3], r"`f0` must have shape \(2,\), got shape \(3,\)"),
    (0.1, r"`f0` must have shape \(2,\)"),
])
@pytest.mark.parametrize("k", [K0, KANISO])
def test_bad_f0(f0, match, k):
    c = Contact2D(k, MU, NL)
    with pytest.raises(FrictionInputError, match=match):
        c.simulate(U_OK, f0=f0)
    with pytest.raises(FrictionInputError, match=match):
        c.simulate_path(U_OK, f0=f0)
    with pytest.raises(FrictionInputError, match=match):
        c.initial_state(U_OK[0], f0)


@pytest.mark.parametrize("nl, match", [
    ([NL, -1.0], r"`normal_load` must be finite and >= 0, got .*-1\.0"),
    ([np.nan, NL], r"`normal_load` must be finite and >= 0, got .*nan"),
    ([np.inf, NL], r"`normal_load` must be finite and >= 0, got .*inf"),
    ([NL], r"`normal_load` must have shape \(2,\), got shape \(1,\)"),
    (NL, r"`normal_load` must have shape \(2,\)"),
])
def test_bad_time_varying_load(nl, match):
    with pytest.raises(FrictionInputError, match=match):
        Contact2D(K0, MU, NL).simulate_path(U_OK, normal_load=nl)


def test_bad_state_arguments():
    c = Contact2D(K0, MU, NL)
    st0 = c.initial_state()
    with pytest.raises(FrictionInputError, match=r"`f0` must not be given together with `state`"):
        c.simulate_path(U_OK, st0, f0=[0.0, 0.0])
    with pytest.raises(FrictionInputError, match=r"`state` must be a ContactState, got tuple"):
        c.simulate_path(U_OK, (np.zeros(2), np.zeros(2), 0.0))
    with pytest.raises(FrictionInputError, match=r"`u` must have shape \(N, 2\), got shape \(1, 2, 2\)"):
        c.simulate_path(U_OK[None])
    with pytest.raises(FrictionInputError, match=r"`u0` must have shape \(2,\)"):
        c.initial_state([0.0, 0.0, 0.0])
    with pytest.raises(FrictionInputError, match=r"`u0` must be finite"):
        c.initial_state([0.0, np.nan])


def test_error_class():
    assert issubclass(FrictionInputError, ValueError)
    assert {"Contact2D", "ContactState", "FrictionInputError", "PathResult",
            "simulate_batch"} <= set(contact.__all__)


# ====================================================================== simulate_batch
def _batch_case(m=4, n=120, seed=0):
    rng = np.random.default_rng(seed)
    u = np.cumsum(rng.normal(scale=0.4 * ELL, size=(m, n, 2)), axis=1)
    mu = rng.uniform(0.2, 0.8, m)
    nl = rng.uniform(0.5, 3.0, m)
    return u, mu, nl


@pytest.mark.parametrize("kind", ["scalar", "scalars", "matrix", "matrices"])
@pytest.mark.parametrize("f0kind", [None, "one", "each"])
@pytest.mark.parametrize("substeps", [1, 3])
def test_batch_matches_individual_calls(kind, f0kind, substeps):
    """M paths with different k, mu and n: equal to individual ``simulate`` calls.

    Same kernels, same arithmetic: equality is exact (checked bitwise).
    """
    m = 4
    u, mu, nl = _batch_case(m)
    ks = {"scalar": K0,
          "scalars": np.array([10.0, 3.0, 40.0, 7.5]),
          "matrix": KANISO,
          "matrices": np.array([KANISO, 15.0 * np.eye(2), [[8.0, -2.0], [-2.0, 30.0]], 4.0 * np.eye(2)])}[kind]
    Fm = mu * nl
    f0 = {None: None,
          "one": np.array([0.1, -0.05]),
          "each": 0.7 * Fm[:, None] * np.c_[np.cos(np.arange(m)), np.sin(np.arange(m))]}[f0kind]
    fb = simulate_batch(ks, mu, nl, u, f0, substeps=substeps)
    assert fb.shape == u.shape
    for i in range(m):
        ki = ks if np.ndim(ks) == 0 or np.shape(ks) == (2, 2) else ks[i]
        f0i = None if f0 is None else (f0 if f0.shape == (2,) else f0[i])
        fi = Contact2D(ki, mu[i], nl[i], substeps=substeps).simulate(u[i], f0i)
        np.testing.assert_array_equal(fb[i], fi)


def test_batch_scalar_mu_and_load_and_3d_simulate():
    """Scalar mu, n broadcast; ``Contact2D.simulate`` on (M, N, 2) equals the loop."""
    u, _, _ = _batch_case(3)
    for k in (K0, KANISO):
        c = Contact2D(k, MU, NL, substeps=2)
        f3 = c.simulate(u, f0=[0.2, 0.1])
        fb = simulate_batch(k, MU, NL, u, [0.2, 0.1], substeps=2)
        np.testing.assert_array_equal(f3, fb)
        for i in range(3):
            np.testing.assert_array_equal(f3[i], c.simulate(u[i], [0.2, 0.1]))


@pytest.mark.parametrize("args, match", [
    (dict(u=U_OK), r"`u` must have shape \(M, N, 2\), got shape \(2, 2\)"),
    (dict(k=[1.0, 2.0, 3.0]), r"`k` must be a scalar or have shape \(2, 2\), \(2,\) or \(2, 2, 2\)"),
    (dict(k=[10.0, -1.0]), r"`k\[1\]` must be > 0"),
    (dict(k=[KANISO, [[1.0, 2.0], [2.0, 1.0]]]), r"`k\[1\]` must be symmetric positive definite"),
    (dict(k=[[np.nan, 0.0], [0.0, 1.0]]), r"`k` must be finite"),
    (dict(mu=[0.1, 0.2, 0.3]), r"`mu` must be a scalar or have shape \(2,\)"),
    (dict(mu=[0.1, -0.2]), r"`mu` must be finite and >= 0, got .*-0\.2"),
    (dict(mu=np.nan), r"`mu` must be finite and >= 0"),
    (dict(normal_load=[1.0, np.inf]), r"`normal_load` must be finite and >= 0, got .*inf"),
    (dict(f0=[5.0, 0.0]), r"`f0` must satisfy \|f0\| <= mu\*normal_load"),
    (dict(f0=[[0.0, 0.0], [0.0, 5.0]]), r"`f0` must satisfy .*f0\[1\]"),
    (dict(f0=[0.0, np.nan]), r"`f0` must be finite"),
    (dict(f0=np.zeros((3, 2))), r"`f0` must be finite with shape \(2,\) or \(2, 2\)"),
    (dict(substeps=0), r"`substeps` must be an integer >= 1"),
    (dict(substeps=1.5), r"`substeps` must be an integer >= 1"),
    (dict(substeps=True), r"`substeps` must be an integer >= 1"),
    (dict(u=np.full((2, 3, 2), np.nan)), r"`u` must be finite"),
])
def test_batch_bad_input(args, match):
    kw = dict(k=K0, mu=MU, normal_load=NL, u=np.zeros((2, 3, 2)), f0=None, substeps=1) | args
    with pytest.raises(FrictionInputError, match=match):
        simulate_batch(kw["k"], kw["mu"], kw["normal_load"], kw["u"], kw["f0"], substeps=kw["substeps"])


# ========================================================================= known bugs
@pytest.mark.parametrize("k", [K0, KANISO])
def test_stick_segment_after_slip_is_not_flagged_slipping(k):
    """Bug found in 1d2da6d (regression test): a pure-stick segment right after a slip is reported as slipping.

    Slip ends with ``|f| = mu n (1 + 2.2e-16)`` in about 1 case in 6 (round-off
    of the final projection); the next segment then takes the "slip limit
    dropped below the force" branch of the kernel (radial return / return
    mapping), records a slip of ~2e-17 m and sets ``slipping = True``, although
    it moves back inwards and sticks by eq. (2): the trial force
    ``f + k du`` is well inside the disk (checked here independently).
    This corrupts stick/slip bookkeeping (e.g. the stick-slip diagram of
    Section 3).  Minimal reproducer::

        e = [0.24865320690307718, 0.0259149126337614]        # |e| = 0.25
        r = Contact2D(10.0, 0.5, 2.0).simulate_path([[0, 0], e, [0.8 * e[0], 0.8 * e[1]]])
        r.slipping  # -> [False, True, True]; expected [False, True, False]
        r.slip[2]   # -> 2.2e-17; expected 0.0
    """
    K = kmat(k)
    c = Contact2D(k, MU, NL)
    rng = np.random.default_rng(0)
    bad = []
    for ang in rng.uniform(0.0, 2 * np.pi, 200):
        e = np.array([math.cos(ang), math.sin(ang)])
        u = np.array([[0.0, 0.0], 0.25 * e, 0.24 * e])
        res = c.simulate_path(u)
        assert res.slipping[1]
        trial = res.f[1] + K @ (u[2] - u[1])
        assert math.hypot(*trial) < F * (1 - 1e-3)   # the segment sticks (eq. 2)
        np.testing.assert_allclose(res.f[2], trial, rtol=0, atol=ROUND * F)
        if res.slipping[2] or res.slip[2] != 0.0:
            bad.append(ang)
    assert not bad, f"{len(bad)}/200 stick segments flagged slipping, e.g. angle {bad[0]!r}"


@pytest.mark.parametrize("k", [K0, KANISO])
def test_standing_still_after_slip_dissipates_nothing(k):
    """Bug found in 1d2da6d (regression test): a zero-length segment right after
    a slip "slips": the anisotropic kernel returns a *negative* slip (energy
    change < 0), the isotropic one a slip of ~2e-17 m flagged as slipping.

    Same root cause as the flagging bug above: ``|f| = mu n (1 + ulp)`` sends
    the zero-length segment into the load-drop branch (radial return, or a
    Newton solve for ``gamma`` that ends at ``-1e-32``).  Nothing moves, so the slip must be 0
    (and never negative: dissipation >= 0).  Reproducer::

        r = Contact2D([[20.0, 5.0], [5.0, 10.0]], 0.5, 2.0).simulate_path(
            [[0, 0], [0.24176096412878773, 0.06365246439470361],
                     [0.24176096412878773, 0.06365246439470361]])
        r.slip[2]   # -> -9.2e-32
    """
    c = Contact2D(k, MU, NL)
    rng = np.random.default_rng(0)
    bad = []
    for ang in rng.uniform(0.0, 2 * np.pi, 200):
        e = np.array([math.cos(ang), math.sin(ang)])
        res = c.simulate_path(np.array([[0.0, 0.0], 0.25 * e, 0.25 * e]))
        np.testing.assert_allclose(res.f[2], res.f[1], rtol=0, atol=ROUND * F)
        if res.slip[2] != 0.0 or res.slipping[2]:
            bad.append((ang, res.slip[2]))
    assert not bad, f"{len(bad)}/200 zero-length segments slipped, e.g. {bad[0]!r}"


@pytest.mark.parametrize("scale", [1e-170, 1e-160, 1e160])
@pytest.mark.parametrize("k", [K0, KANISO])
def test_extreme_slip_load_scale(scale, k):
    """Bug found in 1d2da6d (regression test): both kernels fail at extreme slip loads.

    By the paper's scaling (u_bar = k u / mu n) multiplying mu n and u by the
    same factor multiplies f by it.  The kernels square forces (``F * F``,
    ``fx * fx + fy * fy``), which underflows below ``mu n ~ 1e-154`` N and
    overflows above ``~1e154`` N.  Measured on this ellipse (unit case
    ``max|f| = mu n``): isotropic ``|f| = 1.09 mu n`` at 1e-160, ``f = 0`` at
    1e-170, never slips (``|f| = 6 mu n``) at 1e155; anisotropic
    ``|f| = 1.0002 mu n`` at 1e-160, ``12.5 mu n`` at 1e-170 and 1e155, ``nan``
    at 1e154 (and ``inf``/``nan`` below).  All inputs pass validation (fix:
    work with ``f / F`` inside the kernels, or reject such ``mu n``).
    Minimal reproducer::

        Contact2D([[2.0, 0.0], [0.0, 3.0]], 1.0, 1e-300).simulate(
            [[0, 0], [0.003, 0.003], [0.006, 0.002]])     # -> inf, nan

    Reference: the same path at unit scale; tolerance ``1e-12 mu n``.
    """
    u = ellipse(0.3, 0.2, 30, 1)
    f1 = Contact2D(k, MU, NL).simulate(u)
    f2 = Contact2D(k, MU, NL * scale).simulate(u * scale)
    np.testing.assert_allclose(f2 / scale, f1, rtol=0, atol=ROUND * F)


@pytest.mark.parametrize("call, expected", [
    (lambda: Contact2D(K0, MU, NL).simulate_path(U_OK, normal_load=[NL, -1.0]),
     "`normal_load` must be finite and >= 0, got -1.0"),
    (lambda: Contact2D(K0, MU, NL).simulate([[0.0, 0.0], [np.nan, 1.0]]),
     "`u` must be finite, got nan at index (1, 0)"),
    (lambda: simulate_batch(K0, [0.1, -0.2], NL, np.zeros((2, 3, 2))),
     "`mu` must be finite and >= 0, got -0.2"),
])
def test_error_messages_show_plain_values(call, expected):
    """Bug found in 1d2da6d (regression test, cosmetic with NumPy 2): messages print ``np.float64(-1.0)``.

    DEVELOPING.md: the message names parameter, rule and value as in
    "`mu` must be >= 0, got -0.1".  ``law.py`` (``normal_load``,
    ``_per_contact``) and ``check_path`` format NumPy scalars with ``!r``,
    which NumPy 2 renders as ``np.float64(-1.0)``.
    """
    with pytest.raises(FrictionInputError) as exc:
        call()
    assert str(exc.value) == expected


# ================================================================ both dimensions
# The invariants that Contact2D and Contact3D share, one test each parametrised by the
# dimension (DIMS: the contact class, its input's dimension, its path and stiffness strategies
# and its reference checks); the 3D contact's own ones follow, its separation physics is in
# tests/contact/test_law3d.py.  3D defaults: kt = K0, kn = 20 N/m, n0 = NL (mu n0 = F, opening
# at u_z = -n0/kn = -0.1 m); the 3D tolerances are relative to the largest slip limit on the
# path (``rmax``).
KT = K0            # [N/m]
KN = 20.0          # [N/m]
N0 = NL            # [N]
ZL = N0 / KN       # normal displacement that opens the contact [m]


@st.composite
def paths3(draw, min_n=1, max_n=25):
    """Random piecewise-linear 3D path: tangential steps ``~ELL``, normal ``~ZL`` (opens often)."""
    n = draw(st.integers(min_n, max_n))
    sc = draw(st.sampled_from([0.03, 0.3, 1.0, 3.0])) * ELL
    scz = draw(st.sampled_from([0.0, 0.03, 0.3, 1.0])) * ZL
    steps = draw(hnp.arrays(np.float64, (n, 3), elements=_finite(-1.0, 1.0)))
    u0 = draw(hnp.arrays(np.float64, (3,), elements=_finite(-1.0, 1.0))) * np.array([1.0, 1.0, ZL])
    return u0 + np.cumsum(steps * np.array([sc, sc, scz]), axis=0)


def stiffnesses3():
    return st.sampled_from([KT, KANISO])


def rmax(u, mu=MU, n0=N0, kn=KN):
    """Largest slip limit on a 3D path [N] (the force scale of the 3D tolerances)."""
    return max(mu * max(0.0, n0 + kn * float(np.max(u[:, 2]))), 1e-300)


@dataclass(frozen=True)
class Dim:
    """One contact dimension for the shared tests."""

    name: str
    cls: type                 # the contact class
    size: int                 # columns of its displacement input u
    defaults: dict            # constructor keywords of the default contact
    paths: Callable           # paths(min_n=1): strategy of displacement paths (N, size)
    stiffnesses: Callable     # strategy of stiffnesses
    substeps: Callable        # strategy of return-mapping substeps
    refinements: Callable     # strategy of the subdivision m

    def make(self, k=K0, substeps=1):
        return self.cls(**{**self.defaults, self.stiffness: k}, substeps=substeps)

    @property
    def stiffness(self):
        return "k" if self.size == 2 else "kt"


D2 = Dim("2d", Contact2D, 2, dict(k=K0, mu=MU, normal_load=NL), lambda min_n=1: paths(min_n=min_n),
         stiffnesses, lambda: st.integers(1, 3), lambda: st.integers(2, 20))
D3 = Dim("3d", Contact3D, 3, dict(kt=KT, kn=KN, mu=MU, n0=N0), lambda min_n=1: paths3(min_n=min_n),
         stiffnesses3, lambda: st.sampled_from([1, 3]), lambda: st.sampled_from([2, 3, 7]))
DIMS = pytest.mark.parametrize("dim", [D2, D3], ids=lambda d: d.name)


@DIMS
@settings(**HYP)
@given(data=st.data())
def test_force_within_slip_limit(dim, data):
    """``|f_t| <= mu n`` (Coulomb law, eqs. 2-3) to round-off, in ``simulate_path`` and ``simulate``.

    2D: ``1 + 1e-12`` of ``mu n``, and ``simulate`` (a leaner kernel path) equals ``simulate_path``
    to round-off.  3D: ``mu n (1 + 1e-12)`` plus ``ROUND`` of the largest limit, with
    ``n = max(0, n0 + kn u_z) >= 0``, ``f_t = 0`` and ``w = u_t`` while open, and the phase fields
    consistent.
    """
    k, u, substeps = data.draw(dim.stiffnesses()), data.draw(dim.paths()), data.draw(dim.substeps())
    res = dim.make(k, substeps).simulate_path(u)
    if dim is D2:
        assert np.all(np.hypot(*res.f.T) <= F * (1 + ROUND))
        f = dim.make(k, substeps).simulate(u)
        assert np.all(np.hypot(*f.T) <= F * (1 + ROUND))
        # simulate() may take a leaner kernel path than simulate_path(): round-off
        np.testing.assert_allclose(f, res.f, rtol=0, atol=ROUND * F)
        return
    n = res.f[:, 2]
    # the kernel fuses n0 + kn u_z into one multiply-add: equal to round-off
    np.testing.assert_allclose(n, np.maximum(0.0, N0 + KN * u[:, 2]), rtol=1e-15, atol=1e-15 * N0)
    assert np.all(n >= 0.0)
    ft = np.hypot(res.f[:, 0], res.f[:, 1])
    assert np.all(ft <= MU * n * (1 + 1e-12) + ROUND * rmax(u))
    op = res.phase == "open"
    np.testing.assert_array_equal(op, n == 0.0)
    np.testing.assert_array_equal(res.f[op, :2], 0.0)
    np.testing.assert_array_equal(res.w[op], u[op, :2])
    np.testing.assert_array_equal(res.in_contact, ~op)
    np.testing.assert_array_equal(res.slipping, res.phase == "slip")
    np.testing.assert_array_equal(np.array(PHASES)[res.phase_code], res.phase)


@DIMS
@settings(**HYP)
@given(data=st.data())
def test_energy_nonnegative_and_nondecreasing(dim, data):
    """Dissipation per segment ``>= 0``; cumulative energy nondecreasing; slipped lengths ``>= 0``.

    2D also: energy equals ``mu n * cumsum(slip)`` (relative round-off), and the slipped length is
    at least the chord ``|Delta w|`` of ``w = u - k^-1 f`` (the slip position moves along a curve
    of that length).  The 2D slip of a segment may be ``-1e-31`` m (round-off, see
    :func:`test_standing_still_after_slip_dissipates_nothing`), hence the ``-1e-15 mu n / k``
    allowance there.  3D: the energy starts at 0 exactly, slips are ``>= 0`` exactly and stick
    segments dissipate nothing negative.
    """
    k, u, substeps = data.draw(dim.stiffnesses()), data.draw(dim.paths()), data.draw(dim.substeps())
    res = dim.make(k, substeps).simulate_path(u)
    assert np.all(np.diff(res.energy) >= 0.0)
    if dim is D3:
        assert res.energy[0] == 0.0
        assert np.all(res.slip >= 0.0)
        stick = res.phase == "stick"
        assert np.all(np.diff(res.energy)[stick[1:]] >= 0.0)
        return
    assert np.all(res.slip >= -1e-15 * ELL)
    assert res.energy[0] >= 0.0
    np.testing.assert_allclose(res.energy, F * np.cumsum(res.slip), rtol=ROUND, atol=ROUND * F * ELL)
    chord = np.hypot(*np.diff(res.w, axis=0).T)
    scale = ELL + np.abs(u).max()
    assert np.all(res.slip[1:] >= chord - 1e-13 * scale)
    assert not np.any(res.slipping & (res.slip <= 0))


@DIMS
@settings(**HYP)
@given(data=st.data())
def test_subdivision_invariance(dim, data):
    """Splitting each straight segment into m pieces changes nothing (isotropic k).

    The exact update composes: ``tan(psi/2)`` is multiplied by ``exp(-sigma)`` and
    ``exp(-s1) exp(-s2) = exp(-(s1 + s2))`` (in 3D with the varying limit's power law, the same
    composition).  2D: tolerance ``ROUND mu n`` for the force and
    ``ROUND (mu n * length + mu n^2/k)`` for the energy.  3D: ``ROUND`` of the largest limit for
    the force, ``1e-10`` relative for the energy and the slipped lengths (summed per segment).

    A radial-return scheme ``f <- mu n t/|t|``, ``t = f + k du``, fails this:
    from ``f0 = (0, mu n)`` over ``du = (mu n / k, 0)`` it gives 45 deg in one
    step, 43.4 deg in two, while the exact angle is ``2 atan(e^-1) = 40.4 deg``
    (see :func:`test_radial_return_is_not_subdivision_invariant`).
    """
    u, m = data.draw(dim.paths(min_n=2)), data.draw(dim.refinements())
    c = dim.make()
    res = c.simulate_path(u)
    fine = c.simulate_path(subdivide(u, m))
    if dim is D2:
        np.testing.assert_allclose(fine.f[::m], res.f, rtol=0, atol=ROUND * F)
        length = np.hypot(*np.diff(u, axis=0).T).sum()
        np.testing.assert_allclose(fine.energy[::m], res.energy, rtol=0,
                                   atol=ROUND * (F * length + F * ELL))
        return
    scale = rmax(u)
    np.testing.assert_allclose(fine.f[::m], res.f, rtol=0, atol=ROUND * scale)
    np.testing.assert_allclose(fine.energy[::m], res.energy, rtol=1e-10, atol=ROUND * scale ** 2 / KT)
    slip_b = np.add.reduceat(fine.slip[1:], np.arange(0, len(fine.slip) - 1, m)) if len(u) > 1 else []
    np.testing.assert_allclose(slip_b, res.slip[1:], rtol=1e-10, atol=ROUND * ELL)


BAD_CONSTRUCTOR = [(D2, kw, match) for kw, match in [
    (dict(mu=-0.1), r"`mu` must be >= 0, got -0\.1"),
    (dict(mu=np.nan), r"`mu` must be finite, got nan"),
    (dict(mu=np.inf), r"`mu` must be finite, got inf"),
    (dict(mu=-np.inf), r"`mu` must be finite"),
    (dict(mu="x"), r"`mu` must be a real number"),
    (dict(mu=[0.1, 0.2]), r"`mu` must be a real number"),
    (dict(normal_load=-1.0), r"`normal_load` must be >= 0, got -1\.0"),
    (dict(normal_load=np.nan), r"`normal_load` must be finite"),
    (dict(normal_load=np.inf), r"`normal_load` must be finite"),
    (dict(k=[[20.0, 5.0], [4.0, 10.0]]), r"`k` must be symmetric"),
    (dict(k=[[1.0, 2.0], [2.0, 1.0]]), r"`k` must be symmetric positive definite"),
    (dict(k=[[-1.0, 0.0], [0.0, -1.0]]), r"`k` must be symmetric positive definite"),
    (dict(k=[[1.0, 1.0], [1.0, 1.0]]), r"`k` must be symmetric positive definite"),
    (dict(k=0.0), r"`k` must be > 0, got 0\.0"),
    (dict(k=-3.0), r"`k` must be > 0"),
    (dict(k=np.eye(3)), r"`k` must be a scalar or have shape \(2, 2\), got shape \(3, 3\)"),
    (dict(k=[1.0, 2.0]), r"`k` must be a scalar or have shape \(2, 2\)"),
    (dict(k=[[np.nan, 0.0], [0.0, 1.0]]), r"`k` must be finite"),
    (dict(k=[[1.0, 0.0], [0.0, np.inf]]), r"`k` must be finite"),
    (dict(k=np.nan), r"`k` must be finite"),
    (dict(k=np.inf), r"`k` must be finite"),
    (dict(substeps=0), r"`substeps` must be an integer >= 1, got 0"),
    (dict(substeps=-2), r"`substeps` must be an integer >= 1"),
    (dict(substeps=1.5), r"`substeps` must be an integer >= 1, got 1\.5"),
    (dict(substeps=2.0), r"`substeps` must be an integer >= 1"),
    (dict(substeps=True), r"`substeps` must be an integer >= 1, got True"),
    (dict(substeps="3"), r"`substeps` must be an integer >= 1"),
]] + [(D3, kw, match) for kw, match in [
    (dict(kt=-1.0), "`kt` must be > 0"),
    (dict(kt=[[1.0, 2.0], [2.0, 1.0]]), "`kt` must be symmetric positive definite"),
    (dict(kn=0.0), "`kn` must be > 0"),
    (dict(kn=float("nan")), "`kn` must be finite"),
    (dict(mu=-0.1), "`mu` must be >= 0, got -0.1"),
    (dict(n0=-1.0), "`n0` must be >= 0, got -1.0"),
    (dict(substeps=0), "`substeps` must be an integer >= 1, got 0"),
    (dict(substeps=1.5), "`substeps` must be an integer >= 1"),
]]


@pytest.mark.parametrize("dim, kwargs, match", BAD_CONSTRUCTOR,
                         ids=[f"{d.name}-{i}" for i, (d, _, _) in enumerate(BAD_CONSTRUCTOR)])
def test_bad_constructor_input(dim, kwargs, match):
    args = {**dim.defaults, "substeps": 1, **kwargs}
    with pytest.raises(FrictionInputError, match=match) as exc:
        dim.cls(**args)
    assert isinstance(exc.value, ValueError)


BAD_PATHS = [(D2, K0, "simulate", u, match) for u, match in [
    ([[0.0, 0.0], [np.nan, 1.0]], r"`u` must be finite, got .*nan.* at index \(1, 0\)"),
    ([[0.0, 0.0], [1.0, np.inf]], r"`u` must be finite, got .*inf.* at index \(1, 1\)"),
    ([[0.0, 0.0], [1.0, -np.inf]], r"`u` must be finite"),
    (np.zeros((4, 3)), r"`u` must have shape \(N, 2\) or \(M, N, 2\), got shape \(4, 3\)"),
    (np.zeros(4), r"`u` must have shape .* got shape \(4,\)"),
    (np.zeros((2, 2, 2, 2)), r"`u` must have shape"),
    (np.zeros(()), r"`u` must have shape"),
    (np.zeros((0, 2)), r"`u` must hold at least one sample, got shape \(0, 2\)"),
    (np.zeros((3, 0, 2)), r"`u` must hold at least one sample"),
    ([], r"`u` must have shape"),
]] + [(D3, k, method, u, match) for u, match in [
    (np.zeros((3, 4)), r"`u` must have shape \(N, 3\) or \(N, 2\), got shape \(3, 4\)"),
    (np.zeros(3), r"`u` must have shape \(N, 3\) or \(N, 2\), got shape \(3,\)"),
    (np.zeros((0, 3)), "`u` must hold at least one sample"),
    ([[0, 0, 0], [1, np.nan, 0]], r"`u` must be finite, got nan at index \(1, 1\)"),
    ([[0, 0, 0], [0, 0, 0], [1, 0, np.inf]], r"`u` must be finite, got inf at index \(2, 2\)"),
    ([[np.nan, 0, 0]], r"`u` must be finite, got nan at index \(0, 0\)"),
    ([[0, 0, -1.0], [0, np.nan, -1.0], [0, 0, -1.0]], r"`u` must be finite, got nan at index \(1, 1\)"),
    ([["a", 0, 0]], "`u` must be a rectangular array of real numbers"),
    (np.zeros((2, 3), dtype=complex), "`u` must be real"),
] for k in (KT, KANISO) for method in ("simulate", "simulate_path")]


@pytest.mark.parametrize("dim, k, method, u, match", BAD_PATHS,
                         ids=[f"{d.name}-{i}-{m}" for i, (d, _, m, _, _) in enumerate(BAD_PATHS)])
def test_bad_path(dim, k, method, u, match):
    with pytest.raises(FrictionInputError, match=match):
        getattr(dim.make(k), method)(u)


# ------------------------------------------------------------ the 3D contact's own invariants

@settings(**HYP)
@given(k=stiffnesses3(), u=paths3(), kn=st.sampled_from([KN, 1e12]), two=st.booleans())
def test_reduces_to_contact2d(k, u, kn, two):
    """``u_z = 0`` (or (N, 2) input): Contact2D with normal load n0, for any kn."""
    ut = np.ascontiguousarray(u[:, :2])
    u3 = ut if two else np.c_[ut, np.zeros(len(u))]
    res = Contact3D(k, kn, MU, N0).simulate_path(u3)
    ref = Contact2D(k, MU, N0).simulate_path(ut)
    np.testing.assert_allclose(res.f[:, :2], ref.f, rtol=0, atol=ROUND * MU * N0)
    np.testing.assert_array_equal(res.f[:, 2], N0)
    np.testing.assert_allclose(res.energy, ref.energy, rtol=1e-11, atol=ROUND * MU * N0 * ELL)
    np.testing.assert_allclose(res.w, ref.w, rtol=0, atol=ROUND * ELL)
    np.testing.assert_allclose(Contact3D(k, kn, MU, N0).simulate(u3)[:, :2], Contact2D(k, MU, N0).simulate(ut),
                               rtol=0, atol=ROUND * MU * N0)


@settings(**HYP)
@given(k=stiffnesses3(), u=paths3(), data=st.data())
def test_simulate_equals_simulate_path_and_state_carry(k, u, data):
    """The force-only loop equals the full one; chained calls equal one call."""
    c = Contact3D(k, KN, MU, N0)
    full = c.simulate_path(u)
    scale = ROUND * rmax(u)
    np.testing.assert_allclose(c.simulate(u), full.f, rtol=0, atol=scale)
    j = data.draw(st.integers(1, len(u)))
    a = c.simulate_path(u[:j])
    if j < len(u):
        b = c.simulate_path(u[j:], a.state)
        np.testing.assert_allclose(np.vstack([a.f, b.f]), full.f, rtol=0, atol=scale)
        np.testing.assert_allclose(np.r_[a.energy, b.energy], full.energy, rtol=1e-10,
                                   atol=scale * rmax(u) / KT)
        assert b.state.energy == b.energy[-1]
    np.testing.assert_array_equal(a.state.u, u[j - 1])


def segment_by_segment(u, k=KT, kn=KN, mu=MU, n0=N0, f0=(0.0, 0.0)):
    """The path through the general update ``segment3d_iso`` alone, one call per segment
    (no run loops, no continuing-slip shortcut): forces (N, 3), cumulative energy, phases."""
    fx, fy = f0
    ua, e = u[0], 0.0
    fs, es, ps = [], [], []
    for ub in u:
        Na, Nb = n0 + kn * ua[2], n0 + kn * ub[2]
        fx, fy, _, de, ph = k3.segment3d_iso(fx, fy, ub[0] - ua[0], ub[1] - ua[1], k, mu, Na, Nb, True)
        e += de
        fs.append((fx, fy, max(Nb, 0.0)))
        es.append(e)
        ps.append(ph)
        ua = ub
    return np.array(fs), np.array(es), np.array(ps, dtype=np.uint8)


@settings(**HYP)
@given(u=paths3(min_n=2, max_n=80), data=st.data())
def test_runs_equal_the_segment_update(u, data):
    """The kernel's loop takes stick, continuing-slip and open samples in runs (tight loops left
    at the first sample of another kind); every sample must be what the general update gives
    it.  Reference: ``segment_by_segment``.  Tolerance ``ROUND`` of the largest limit: the
    continuing-slip shortcut (one Moebius map) and ``segment3d_iso`` (the closed form through
    ``closed_iso``) differ by round-off per segment; energies to 1e-10 relative (a sum).  Floor:
    the normal load ``n0 + kn u_z`` is a difference of terms of size ``n0 + kn |u_z|``, resolved to
    a few eps of them whatever order or fused multiply-add a kernel uses (CI's Hypothesis run found
    ``u_z = -0.1`` on a constant path: load 1.7e-16 against 2.2e-16 N, one ulp of ``n0``), and the
    forces follow it (``(1 + mu)`` of it).  The energies' floor: each segment's work is a force
    (known to ``scale``) times a slip no longer than the segment's tangential step, so their error
    is at most ``scale`` times the tangential path length (CI's Hypothesis run found two samples at
    a load of one ulp: energies 3.5e-19 against 4.7e-19 J, forces 1e-16 N to their floor)."""
    c = Contact3D(KT, KN, MU, N0)
    f0 = np.array([0.0, 0.0])
    if MU * (N0 + KN * u[0, 2]) > 0.0:
        f0 = data.draw(st.sampled_from([0.0, 0.5, 1.0])) * MU * (N0 + KN * u[0, 2]) * np.array([0.6, -0.8])
    f_ref, e_ref, p_ref = segment_by_segment(u, f0=f0)
    floor = 4.0 * np.finfo(float).eps * (1.0 + MU) * (N0 + KN * float(np.max(np.abs(u[:, 2]))))
    scale = max(ROUND * rmax(u), floor)
    full = c.simulate_path(u, f0=f0)
    np.testing.assert_allclose(c.simulate(u, f0), f_ref, rtol=0, atol=scale)
    np.testing.assert_allclose(full.f, f_ref, rtol=0, atol=scale)
    path_t = float(np.sum(np.hypot(*np.diff(u[:, :2], axis=0).T)))
    np.testing.assert_allclose(full.energy, e_ref, rtol=1e-10, atol=scale * (rmax(u) / KT + path_t))
    # phases agree but where the segment ends on the limit to round-off (stick or slip)
    differ = full.phase_code != p_ref
    if differ.any():
        rel = np.abs(np.hypot(f_ref[:, 0], f_ref[:, 1]) - MU * f_ref[:, 2]) / rmax(u)
        assert np.all(rel[differ] <= 1e-12), (full.phase_code, p_ref)


@settings(**HYP)
@given(u=paths3(), angle=_finite(0.0, 2 * math.pi), shift=_finite(-1.0, 1.0))
# found by CI (2026-12-24): u_z at -0.1 makes n0 + kn u_z rounding noise (2e-16 N), the slip limit
# 1e-16 N, and the rotated force differed by 8e-11 of it (1.7e-27 N).  The example is that path as
# printed (9 digits; the exact floats were not recovered), u_z one ulp above -0.1 so it slips
@example(u=np.array([[3e-3, 0.0, np.nextafter(-0.1, 0.0)], [3e-3, 7.06027609e-09, np.nextafter(-0.1, 0.0)]]),
         angle=0.25, shift=0.0)
def test_rotation_and_translation(u, angle, shift):
    """Isotropic kt: rotating / translating the tangential plane rotates the force.

    Tolerance 1e-11 of the largest slip limit, with a floor: the normal force ``n0 + kn u_z``
    is known to ``eps (n0 + kn |u_z|)`` only (rounding), so a limit near that noise, and the
    tangential force on it, are defined to ``mu`` times it (4 eps of it here)."""
    Q = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    c = Contact3D(KT, KN, MU, N0)
    a = c.simulate_path(u)
    v = u.copy()
    v[:, :2] = u[:, :2] @ Q.T + shift
    b = c.simulate_path(v)
    noise = 4 * np.finfo(float).eps * MU * (N0 + KN * float(np.max(np.abs(u[:, 2]))))
    np.testing.assert_allclose(b.f[:, :2], a.f[:, :2] @ Q.T, rtol=0, atol=1e-11 * rmax(u) + noise)
    np.testing.assert_allclose(b.energy, a.energy, rtol=1e-9, atol=1e-11 * rmax(u) ** 2 / KT)


def test_energy_balance_by_fine_quadrature_3d():
    """Energy = int f.du - delta(|f|^2 / 2k) (trapezoid on a 200x subdivision, O(h^2))."""
    th = np.linspace(0.0, 3 * np.pi, 31)
    u = np.c_[0.3 * np.cos(th), 0.15 * np.sin(th), 0.12 * np.cos(th + 0.7)]
    c = Contact3D(KT, KN, MU, N0)
    e = c.simulate_path(u).energy[-1]
    fine = subdivide(u, 200)
    f = c.simulate(fine)[:, :2]
    work = np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(fine[:, :2], axis=0))
    stored = (f[-1] @ f[-1] - f[0] @ f[0]) / (2 * KT)
    assert e == pytest.approx(work - stored, rel=1e-4)
