"""Tests of the Numba kernels in :mod:`contact._law_kernels` against independent computations.

* ``segment_iso``: compared with a numerical integration (SciPy DOP853,
  rtol 1e-12) of the model itself -- stick ``df/ds = k e`` until
  ``|f| = F`` (crossing found by ``brentq``), then slip
  ``df/ds = k (e - (f.e) f / F^2)``, ``d(slip)/ds = f.e / F`` (eqs. 3, 8, 9).
* ``_return_map``: its defining equations ``(I + gamma K) f = t``, ``|f| = F``.
* ``path_*``: the documented array conventions.

Tolerances: the ODE reference is accurate to ~1e-11 relative (rtol 1e-12
over at most ~20 slip lengths), so the kernel is checked to 1e-9.
"""

from __future__ import annotations

import inspect
import math
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from contact import _law_kernels as kern

HYP = dict(deadline=None, max_examples=30)
E0 = np.empty(0)
E8 = np.empty(0, dtype=np.uint8)


def _fl(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)


# ------------------------------------------------------------------ scalar helpers
def test_log1p_helper():
    """``log(1 + x)`` helper against ``math.log1p`` on its documented domain.

    (The helper is ``_log1p`` for ``x >= 0`` or ``_log1p_neg`` for
    ``-1 < x <= 0`` depending on the kernel version.)  Taylor part: truncation
    ``x^8/9 < 2e-17`` relative; ``log`` part: ``eps / |x|`` relative.
    """
    xs = np.r_[np.logspace(-14, -0.05, 60), 9.99e-3, 1e-2, 1.001e-2]
    if hasattr(kern, "_log1p"):
        fn, sign = kern._log1p, 1.0
    elif hasattr(kern, "_log1p_neg"):
        fn, sign = kern._log1p_neg, -1.0
    else:  # pragma: no cover
        pytest.skip("no log1p helper")
    for x in sign * xs:
        ref = math.log1p(x)
        assert abs(fn(x) - ref) <= 3e-14 * abs(ref), x


# ---------------------------------------------------------------------- segment_iso
def _segment_reference(f0, du, k, F):
    """Independent integration of one straight segment (see module docstring)."""
    f0 = np.asarray(f0, float)
    L = math.hypot(*du)
    e = np.asarray(du, float) / L
    trial = f0 + k * L * e
    if math.hypot(*trial) <= F:
        return trial, 0.0
    g = lambda s: math.hypot(*(f0 + k * s * e)) - F  # noqa: E731
    # |f0 + k s e| increases for s beyond the closest approach s_lo: the
    # crossing is the root there (s_lo = 0 and no stick if f0 is on the circle
    # and the segment points outwards)
    s_lo = max(0.0, -float(f0 @ e) / k)
    s_c = s_lo if g(s_lo) >= 0.0 else brentq(g, s_lo, L, xtol=1e-15 * L, rtol=1e-15)
    fc = f0 + k * s_c * e
    fc = fc * (F / math.hypot(*fc))

    def rhs(s, y):
        f = y[:2]
        p = f @ e
        return np.r_[k * (e - p * f / F ** 2), p / F]

    sol = solve_ivp(rhs, (s_c, L), np.r_[fc, 0.0], method="DOP853", rtol=1e-12, atol=1e-14 * F)
    return sol.y[:2, -1], sol.y[2, -1]


@settings(**HYP)
@given(rf=_fl(0.0, 1.0), af=_fl(-math.pi, math.pi), ae=_fl(-math.pi, math.pi),
       sigma=st.one_of(_fl(1e-3, 20.0), st.sampled_from([0.5, 2.0])),
       k=st.sampled_from([1.0, 10.0, 3e4]), F=st.sampled_from([1.0, 0.02, 50.0]))
def test_segment_iso_matches_ode(rf, af, ae, sigma, k, F):
    """Exact segment update = numerical solution of eqs. (2), (3), (9).

    ``sigma = k L / F`` is the segment length in stick lengths.
    """
    f0 = rf * F * np.array([math.cos(af), math.sin(af)])
    L = sigma * F / k
    du = L * np.array([math.cos(ae), math.sin(ae)])
    fx, fy, slip = kern.segment_iso(f0[0], f0[1], du[0], du[1], k, F)
    fref, sref = _segment_reference(f0, du, k, F)
    np.testing.assert_allclose([fx, fy], fref, rtol=0, atol=1e-9 * F)
    np.testing.assert_allclose(slip, sref, rtol=0, atol=1e-9 * F / k)
    assert math.hypot(fx, fy) <= F * (1 + 1e-12)


@pytest.mark.parametrize("psi0_deg", [0.0, 30.0, 89.0, 90.0, -60.0])
@pytest.mark.parametrize("sigma", [1e-6, 0.1, 1.0, 5.0])
def test_segment_iso_closed_form_from_the_circle(psi0_deg, sigma):
    """From ``|f0| = F`` at angle ``psi0`` to the segment: ``tan(psi/2) = tan(psi0/2) e^-sigma``.

    Slip length ``(F/k) [sigma - ln((1 + t0^2) / (1 + t^2))]`` (integral of
    ``cos psi``), evaluated with mpmath at 40 digits.  Force: 1e-13 F.  Slip:
    1e-13 relative plus ``1e-10 L``: for a segment (nearly) tangent to the
    circle the crossing point is ill-conditioned (``|f0|^2 - F^2`` is known
    to ``~eps F^2``, which moves the crossing by ``~sqrt(eps) F/k``), and the
    slip of a tiny tangent segment is only ``~sigma^2/2`` stick lengths; an
    error ``<= 1e-10`` of the segment length is irrelevant for the energy
    ``F * slip``.
    """
    mpmath = pytest.importorskip("mpmath")
    k, F = 10.0, 1.0
    psi0 = math.radians(psi0_deg)
    e = np.array([math.cos(0.7), math.sin(0.7)])
    f0 = F * (math.cos(psi0) * e + math.sin(psi0) * np.array([-e[1], e[0]]))
    du = sigma * F / k * e
    fx, fy, slip = kern.segment_iso(f0[0], f0[1], du[0], du[1], k, F)
    with mpmath.workdps(40):
        t0 = mpmath.tan(mpmath.mpf(psi0) / 2)
        t1 = t0 * mpmath.exp(-mpmath.mpf(sigma))
        psi = float(2 * mpmath.atan(t1))
        slip_ref = float(F / k * (sigma - mpmath.log((1 + t0 * t0) / (1 + t1 * t1))))
    fe = F * (math.cos(psi) * e + math.sin(psi) * np.array([-e[1], e[0]]))
    np.testing.assert_allclose([fx, fy], fe, rtol=0, atol=1e-13 * F)
    np.testing.assert_allclose(slip, slip_ref, rtol=1e-13, atol=1e-10 * math.hypot(*du))


def test_segment_iso_special_cases():
    k, F = 10.0, 1.0
    # zero slip limit: no force, slip = path length
    assert kern.segment_iso(0.0, 0.0, 0.3, 0.4, k, 0.0) == (0.0, 0.0, 0.5)
    # zero-length segment: force unchanged, no slip
    assert kern.segment_iso(0.3, -0.2, 0.0, 0.0, k, F) == (0.3, -0.2, 0.0)
    # stick: exactly linear
    assert kern.segment_iso(0.3, -0.2, 0.01, 0.02, k, F) == (0.3 + k * 0.01, -0.2 + k * 0.02, 0.0)
    # limit dropped below the force (load drop): radial return, slip (|f| - F)/k
    fx, fy, slip = kern.segment_iso(0.6, 0.8, 0.0, 0.0, k, 0.5)
    np.testing.assert_allclose([fx, fy, slip], [0.3, 0.4, 0.05], rtol=1e-15)
    # 1D along the force: saturated, slip = L - (F - |f0|)/k
    fx, fy, slip = kern.segment_iso(0.5, 0.0, 0.2, 0.0, k, F)
    np.testing.assert_allclose([fx, fy], [F, 0.0], rtol=0, atol=1e-16 * F)
    np.testing.assert_allclose(slip, 0.2 - 0.05, rtol=1e-15)


@pytest.mark.parametrize("eps", [0.0, 1e-17, 2e-16, 4e-16, 5e-16, 1e-15, 1e-13])
@pytest.mark.parametrize("ae", [0.2, 1.4, 1.5707963, 2.5])
def test_segment_iso_branch_continuity(eps, ae):
    """The shortcut for continuing slip (``|f|`` on the circle to round-off)
    and the general crossing formula agree: ``f0`` just inside the circle by
    ``eps`` relative moves the result by ``O(eps)`` only."""
    k, F = 10.0, 1.0
    f0 = (1 - eps) * np.array([math.cos(0.3), math.sin(0.3)])
    du = 0.05 * np.array([math.cos(0.3 + ae), math.sin(0.3 + ae)])
    a = np.array(kern.segment_iso(f0[0], f0[1], du[0], du[1], k, F))
    b = np.array(kern.segment_iso(math.cos(0.3), math.sin(0.3), du[0], du[1], k, F))
    np.testing.assert_allclose(a[:2], b[:2], rtol=0, atol=1e-14 + 10 * eps)
    np.testing.assert_allclose(a[2], b[2], rtol=0, atol=1e-15 + 10 * eps * F / k)


# --------------------------------------------------------------------- return map
def _eig(K):
    th = 0.5 * math.atan2(2.0 * K[0, 1], K[0, 0] - K[1, 1])
    c, s = math.cos(th), math.sin(th)
    k1 = c * c * K[0, 0] + 2 * c * s * K[0, 1] + s * s * K[1, 1]
    k2 = s * s * K[0, 0] - 2 * c * s * K[0, 1] + c * c * K[1, 1]
    return c, s, k1, k2


@st.composite
def return_map_cases(draw):
    k1 = draw(_fl(1.0, 50.0))
    k2 = draw(_fl(1.0, 50.0))
    th = draw(_fl(0.0, math.pi))
    a = draw(_fl(-math.pi, math.pi))
    over = 10 ** draw(_fl(-8.0, 1.0))   # |t| / F - 1
    return k1, k2, th, a, over


@settings(**HYP)
@given(case=return_map_cases())
def test_return_map_solves_its_equations(case):
    """``(I + gamma K) f = t``, ``|f| = F``, ``gamma >= 0`` (backward Euler of eq. 3)."""
    k1, k2, th, a, over = case
    c, s = math.cos(th), math.sin(th)
    F = 1.0
    t = (1 + over) * F * np.array([math.cos(a), math.sin(a)])
    fx, fy, g = kern.return_map(t[0], t[1], c, s, k1, k2, F)
    Q = np.array([[c, -s], [s, c]])
    K = Q @ np.diag([k1, k2]) @ Q.T
    f = np.array([fx, fy])
    assert g >= 0.0
    np.testing.assert_allclose(math.hypot(fx, fy), F, rtol=1e-15)
    np.testing.assert_allclose(f + g * (K @ f), t, rtol=0, atol=1e-13 * (1 + over))


@settings(**HYP)
@given(case=return_map_cases(), sub=st.integers(1, 4))
def test_segment_aniso_isotropic_limit_is_radial_return(case, sub):
    """For ``K = k I`` backward Euler is the radial return ``f = F t / |t|`` (closed form)."""
    k, _, _, a, over = case
    F = 1.0
    f0 = 0.5 * F * np.array([math.cos(a), math.sin(a)])
    du = (1.5 + over) * F / k * np.array([math.cos(2 * a), math.sin(2 * a)])
    fx, fy, slip = kern.segment_aniso(f0[0], f0[1], du[0], du[1], k, 0.0, k, 1.0, 0.0, k, k, F)
    t = f0 + k * du
    nt = math.hypot(*t)
    if nt <= F:
        assert (fx, fy, slip) == (t[0], t[1], 0.0)
    else:
        np.testing.assert_allclose([fx, fy], F * t / nt, rtol=0, atol=1e-15 * F)
        # gamma is fixed by h = |y|^2 - F^2, whose rounding (~eps F^2) is relative
        # eps |t| / (|t| - F) in the slip (t - F): 5e-13 at |t| = F + 2e-4, seen by Hypothesis
        np.testing.assert_allclose(slip, (nt - F) / k, rtol=1e-13 + 4e-16 * nt / (nt - F))


def test_segment_aniso_special_cases():
    K = np.array([[20.0, 5.0], [5.0, 10.0]])
    c, s, k1, k2 = _eig(K)
    args = (K[0, 0], K[0, 1], K[1, 1], c, s, k1, k2)
    assert kern.segment_aniso(0.0, 0.0, 0.3, 0.4, *args, 0.0) == (0.0, 0.0, 0.5)
    assert kern.segment_aniso(0.3, -0.2, 0.0, 0.0, *args, 1.0) == (0.3, -0.2, 0.0)
    fx, fy, slip = kern.segment_aniso(0.1, 0.2, 0.01, -0.02, *args, 1.0)
    np.testing.assert_allclose([fx, fy], np.array([0.1, 0.2]) + K @ [0.01, -0.02], rtol=0, atol=1e-16)
    assert slip == 0.0


def _newton_iterations(tx, ty, c, s, k1, k2, F):
    """Count Newton iterations of ``_return_map`` by tracing its pure-Python body."""
    fn = kern.return_map.py_func
    src, first = inspect.getsourcelines(fn)
    line = first + next(i for i, ln in enumerate(src) if "step = h / dh" in ln)
    code = fn.__code__
    count = 0

    def tracer(frame, event, arg):
        nonlocal count
        if frame.f_code is code:
            if event == "line" and frame.f_lineno == line:
                count += 1
            return tracer
        return None

    old = sys.gettrace()
    sys.settrace(tracer)
    try:
        fn(tx, ty, c, s, k1, k2, F)
    finally:
        sys.settrace(old)
    return count


def test_return_map_newton_iteration_count():
    """Bug found in 1d2da6d (regression test, performance): Newton's method in ``_return_map`` often
    runs its full 60 iterations.

    Newton from the documented lower bound on a convex decreasing function
    converges monotonically and quadratically: 4-6 iterations reach round-off
    (median 5-6 measured here).  The stop test ``|step| <= 1e-16 |gamma|`` is
    below the attainable accuracy (``gamma`` is fixed by
    ``h = |y|^2 - F^2``, whose absolute rounding is ``~eps F^2``, i.e. relative
    ``eps / (|t|/F - 1)``), so in ~40 % of slip steps it never triggers: the
    anisotropic kernel costs ~20x the isotropic one per slip step (see
    ``benchmarks/bench_contact.py``).  The result itself is converged.
    Reproducer: ``_newton_iterations(1.05, 0.0, c, s, k1, k2, 1.0)`` for
    ``K = [[20, 5], [5, 10]]`` as below returns 60.
    """
    rng = np.random.default_rng(3)
    counts = []
    for _ in range(100):
        k1, k2 = rng.uniform(1.0, 50.0, 2)
        th = rng.uniform(0, math.pi)
        a = rng.uniform(0, 2 * math.pi)
        over = 10 ** rng.uniform(-8, 1)
        counts.append(_newton_iterations((1 + over) * math.cos(a), (1 + over) * math.sin(a),
                                         math.cos(th), math.sin(th), k1, k2, 1.0))
    counts = np.array(counts)
    assert counts.min() >= 1
    assert counts.max() <= 12, f"{(counts == 60).sum()}/100 cases ran 60 Newton iterations"


# ---------------------------------------------------------------------- path kernels
def test_path_iso_state_and_optional_outputs():
    """``state`` in/out ``[ux, uy, fx, fy, energy]``; empty outputs are skipped."""
    rng = np.random.default_rng(0)
    u = np.cumsum(rng.normal(scale=0.05, size=(50, 2)), axis=0)
    F = np.array([1.0])
    st_full = np.array([0.0, 0.0, 0.1, 0.0, 2.5])
    f = np.empty_like(u)
    slip = np.empty(50)
    en = np.empty(50)
    sl = np.empty(50, dtype=np.uint8)
    kern.path_iso(u, 10.0, F, st_full, f, slip, en, sl)
    st_min = np.array([0.0, 0.0, 0.1, 0.0, 2.5])
    f2 = np.empty_like(u)
    kern.path_iso(u, 10.0, F, st_min, f2, E0, E0, E8)
    # without per-sample outputs the kernel may take a leaner code path:
    # equal to round-off
    np.testing.assert_allclose(f, f2, rtol=0, atol=1e-14)
    np.testing.assert_allclose(st_full[:4], st_min[:4], rtol=0, atol=1e-14)
    np.testing.assert_allclose(st_full[4], st_min[4], rtol=1e-14)
    np.testing.assert_array_equal(st_full[:2], u[-1])
    np.testing.assert_array_equal(st_full[2:4], f[-1])
    assert st_full[4] == en[-1]
    np.testing.assert_allclose(en, 2.5 + np.cumsum(1.0 * slip), rtol=1e-14)
    np.testing.assert_array_equal(sl, (slip > 0).astype(np.uint8))
    # first segment starts at the state's u (0, 0), not at u[0]
    np.testing.assert_array_equal(f[0], kern.segment_iso(0.1, 0.0, u[0, 0], u[0, 1], 10.0, 1.0)[:2])


def test_path_iso_force_is_path_iso_without_energy():
    """``path_iso_force`` runs the same force arithmetic as ``path_iso``
    (bitwise equal force and state) and leaves the energy slot alone."""
    rng = np.random.default_rng(3)
    u = np.cumsum(rng.normal(scale=0.08, size=(400, 2)), axis=0)
    for F in (np.array([1.0]), np.array([0.0])):
        st1 = np.array([0.0, 0.0, 0.3, -0.2, 2.5])
        st2 = st1.copy()
        f1 = np.empty_like(u)
        f2 = np.empty_like(u)
        kern.path_iso(u, 10.0, F, st1, f1, E0, E0, E8)
        kern.path_iso_force(u, 10.0, F, st2, f2)
        np.testing.assert_array_equal(f1, f2)
        np.testing.assert_array_equal(st1[:4], st2[:4])
        assert st2[4] == 2.5


def test_path_aniso_substeps_equal_repeated_segments():
    """``substeps = m`` is m calls of ``segment_aniso`` on ``du / m`` (definition)."""
    K = np.array([[20.0, 5.0], [5.0, 10.0]])
    c, s, k1, k2 = _eig(K)
    u = np.array([[0.0, 0.0], [0.2, 0.1], [0.1, 0.3]])
    state = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    f = np.empty_like(u)
    slip = np.empty(3)
    kern.path_aniso(u, K, np.array([1.0]), 3, state, f, slip, E0, E8)
    fx, fy, tot = 0.0, 0.0, 0.0
    for i in (1, 2):
        du = (u[i] - u[i - 1]) / 3
        tot = 0.0
        for _ in range(3):
            fx, fy, d = kern.segment_aniso(fx, fy, du[0], du[1], K[0, 0], K[0, 1], K[1, 1], c, s, k1, k2, 1.0)
            tot += d
        np.testing.assert_allclose(f[i], [fx, fy], rtol=0, atol=1e-15)
        np.testing.assert_allclose(slip[i], tot, rtol=1e-14)


def test_path_batch_dispatch():
    """``path_batch`` uses the exact kernel for isotropic matrices and the
    return mapping otherwise, with per-path slip limits: bitwise equal."""
    rng = np.random.default_rng(1)
    m, n = 3, 80
    u = np.cumsum(rng.normal(scale=0.05, size=(m, n, 2)), axis=1)
    K = np.array([10.0 * np.eye(2), [[20.0, 5.0], [5.0, 10.0]], 4.0 * np.eye(2)])
    F = np.array([[1.0], [0.7], [0.3]])
    states = np.zeros((m, 5))
    states[:, :2] = u[:, 0]
    fb = np.empty_like(u)
    kern.path_batch(u, K, F, 2, states.copy(), fb)
    for j in range(m):
        st = states[j].copy()
        f = np.empty((n, 2))
        if j == 1:
            kern.path_aniso(u[j], K[j], F[j], 2, st, f, E0, E0, E8)
        else:
            kern.path_iso(u[j], K[j, 0, 0], F[j], st, f, E0, E0, E8)
        np.testing.assert_array_equal(fb[j], f)
