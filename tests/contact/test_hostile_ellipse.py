"""Issue 13 (hardening), contact part: the elliptical-motion solvers near a = 1 and for large a.

Every test pins one reproducer of the issue or an invariant over hostile inputs
(Hypothesis, ``deadline=None``; a hang guard, never a speed assertion).

References and their sources:

* circle ``b = a``: eqs. (22)-(23), ``fc = sqrt(1 - 1/a^2)``;
* near ``a = b = 1``: the slip ODE in the rotating frame reduces to the Riccati
  equation ``psi' = (a-1) sin^2 th + (b-1) cos^2 th - psi^2/2`` for the lag
  ``psi`` of the force behind the phase, whose periodic solution is
  ``psi = sqrt(a + b - 2) (1 + O(sqrt(a + b - 2)))``; hence
  ``fc_u = fc_v = sqrt(a + b - 2)`` to that relative order (the circle closed
  form agrees: ``sqrt(1 - 1/a^2) = sqrt(2 (a - 1)) (1 + O(a - 1))``);
* large ``a``: the exact fixed-point solver (``contact.ellipse._solve``), whose
  cost grows like ``a`` but is affordable at ``a = 1.5e3 .. 1e4``;
* ``b_crit`` near ``a = 1``: ``1/a + (15/8) e^2`` (``e = a - 1``), fitted to the
  root finding at ``e = 3e-6 .. 1e-2`` (documented in ``full_slip_boundary``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import contact
from contact import ellipse as E

EPS = 2.0 ** -52


def _exact(a, b):
    """The exact solver's describing functions (no large-a switch, no closed forms)."""
    regime, data = E._solve(a, b)
    ok, msg = E._check_solution(regime, data)
    assert ok, msg
    return np.array(E._df_from(a, b, regime, data)[:4]), regime


def _check_df(d):
    """Damping and energy >= 0, finite values, the energy identity W = pi (a fc_u + b fc_v)."""
    vals = np.array([d.fs_u, d.fc_u, d.fs_v, d.fc_v, d.energy])
    assert np.all(np.isfinite(vals)), d
    assert d.fc_u >= 0.0 and d.fc_v >= 0.0 and d.energy >= 0.0, d
    w = math.pi * (d.a * d.fc_u + d.b * d.fc_v)
    assert d.energy == pytest.approx(w, rel=1e-8, abs=1e-14), d
    for x in (d.fs_u, d.fc_u, d.fs_v, d.fc_v):  # Fourier coefficients of a unit-bounded force
        assert -1e-12 <= x <= 4.0 / math.pi + 1e-12 or x == pytest.approx(max(d.a, d.b), rel=1e-15)


# ------------------------------------------------------------------ reproducers near a = 1
def test_df_one_and_one_plus_eps_has_positive_damping():
    """Issue: fc = -1.9e-7, energy -1.2e-6.  Riccati reference: fc = sqrt(a + b - 2) = sqrt(eps)."""
    d = contact.describing_function(1.0, 1.0 + EPS)
    assert d.regime == "slip" and d.swapped
    _check_df(d)
    assert d.fc_u == pytest.approx(math.sqrt(EPS), rel=1e-6)
    assert d.fc_v == pytest.approx(math.sqrt(EPS), rel=1e-6)


def test_df_just_above_one_does_not_raise():
    """Issue: RuntimeError "fixed-point residual".  Riccati reference, relative O(1e-6)."""
    a = 1.000000000001
    d = contact.describing_function(a, 1.0)
    assert d.regime == "slip"
    _check_df(d)
    assert d.fc_u == pytest.approx(math.sqrt(a - 1.0), rel=1e-5)


def test_steady_state_near_one_has_positive_energy():
    """Issue: success with energy -7.8e-6.  Circle closed form: W = 2 pi a sqrt(1 - 1/a^2)."""
    a = 1.0 + EPS
    ss = contact.steady_state(a, a)
    assert ss.success and ss.regime == "slip"
    ref = 2.0 * math.pi * a * math.sqrt((a - 1.0) * (a + 1.0)) / a
    assert ss.energy == pytest.approx(ref, rel=1e-6)
    assert np.all(np.hypot(*ss.f.T) <= 1.0 + 1e-12)


@pytest.mark.parametrize("e", [1e-11, 1e-13, 1e-15, EPS])
def test_general_solver_matches_the_circle_near_one(e):
    """Issue: 22 % off at a = 1 + 1e-11 with closed_forms=False.  Eqs. (22)-(23)."""
    a = 1.0 + e
    g = contact.describing_function(a, a, closed_forms=False)
    fs, fc = 1.0 / a, math.sqrt((a - 1.0) * (a + 1.0)) / a
    assert g.regime == "slip"
    np.testing.assert_allclose([g.fc_u, g.fc_v], [fc, fc], rtol=1e-6)
    np.testing.assert_allclose([g.fs_u, g.fs_v], [fs, fs], rtol=0, atol=1e-15)


@settings(deadline=None, max_examples=150)
@given(le=st.floats(-16.0, -1.0), xi=st.floats(-6.0, 2.0), closed=st.booleans())
@pytest.mark.timeout(120)
def test_corner_near_a_b_1(le, xi, closed):
    """The corner of Figure 5, b = 1 + xi (a - 1): every regime, damping and energy >= 0."""
    a = 1.0 + 10.0 ** le
    b = max(0.0, 1.0 + xi * (a - 1.0))
    _check_df(contact.describing_function(a, b, closed_forms=closed))


@settings(deadline=None, max_examples=100)
@given(le=st.floats(-16.0, -1.0), lam=st.floats(0.0, 1.0), xi=st.floats(-6.0, 2.0))
def test_table_method_damping_is_nonnegative(le, lam, xi):
    """method="table" near a = 1: an undershoot of the interpolant (<= 1e-12) is returned as 0."""
    a = 1.0 + 10.0 ** le
    for b in (lam * a, max(0.0, 1.0 + xi * (a - 1.0))):
        d = contact.describing_function(a, b, method="table")
        assert d.fc_u >= 0.0 and d.fc_v >= 0.0 and d.energy >= 0.0, d


@settings(deadline=None, max_examples=100)
@given(le=st.floats(-16.0, -2.0), eta=st.floats(-20.0, 20.0))
@pytest.mark.timeout(120)
def test_inner_layer_at_the_full_slip_boundary_near_one(le, eta):
    """b = b_crit + eta (a - 1)^2, the inner layer where the stick phases vanish."""
    e = 10.0 ** le
    a = 1.0 + e
    b = 1.0 / a + 1.875 * e * e + eta * e * e
    d = contact.describing_function(a, b, closed_forms=False)
    _check_df(d)


@settings(deadline=None, max_examples=60)
@given(la=st.floats(0.0, 300.0), lam=st.floats(0.0, 1.0), swap=st.booleans())
@pytest.mark.timeout(300)
def test_every_finite_a_answers(la, lam, swap):
    """1 <= a <= 1e300, 0 <= b <= a: a finite answer with damping and energy >= 0."""
    a = 10.0 ** la
    b = lam * a
    d = contact.describing_function(*((b, a) if swap else (a, b)))
    _check_df(d)


@pytest.mark.parametrize("a, b", [(1e6, 0.5), (1e10, 0.5), (1e300, 0.5), (1e300, 1e300), (1e300, 0.0)])
def test_df_issue_values_for_large_a(a, b):
    """Issue: 5.6 s at 1e6, > 40 s at 1e10, an error at 1e300.  Rigid Coulomb for b << a: fc_u -> 4/pi."""
    d = contact.describing_function(a, b)
    _check_df(d)
    if b <= 1.0:
        assert d.fc_u == pytest.approx(4.0 / math.pi, rel=1e-3)


def test_axes_above_max_axis_are_errors():
    for a, b in ((1.7e308, 1.0), (2.0, 1e301)):
        name = "`a`" if a > E.MAX_AXIS else "`b`"
        for fn in (contact.describing_function, contact.steady_state):
            with pytest.raises(contact.FrictionInputError, match=name):
                fn(a, b)


# --------------------------------------------------------------- large-a accuracy (stated)
@pytest.mark.parametrize("a", [1500.0, 3000.0, 10000.0])
@pytest.mark.parametrize("beta", [0.0, 0.1, 0.3, 0.45, 0.4766, 0.5, 1.0, 3.0, 3.6, 10.0])
@pytest.mark.timeout(120)
def test_large_a_asymptotics_against_the_exact_solver(a, beta):
    """describing_function for a > LARGE_A: documented absolute error 2e-5 (measured 9e-6 at beta = 3)."""
    b = beta * math.sqrt(a)
    d = contact.describing_function(a, b)
    ref, _ = _exact(a, b)
    np.testing.assert_allclose([d.fs_u, d.fc_u, d.fs_v, d.fc_v], ref, rtol=0, atol=2e-5)


@pytest.mark.parametrize("a", [1500.0, 4000.0])
@pytest.mark.parametrize("beta", [0.0, 0.3, 0.45, 1.0, 10.0, 30.0])
@pytest.mark.timeout(120)
def test_large_a_steady_state_against_the_exact_solver(a, beta):
    """The slaved solution + inner window: force within 1e-8 of the exact orbit (measured 6e-10)."""
    b = beta * math.sqrt(a)
    ss = contact.steady_state(a, b, n_points=181)
    regime, data = E._solve(a, b)
    f, sticking, _ = E._orbit_samples(a, b, regime, data, ss.theta)
    np.testing.assert_allclose(ss.f, f, rtol=0, atol=1e-8)
    assert ss.regime == regime and ss.success
    assert np.sum(ss.sticking != sticking) <= 2  # a sample within round-off of a transition


@pytest.mark.parametrize("beta", [0.0, 0.3, 0.45, 1.0])
def test_large_a_steady_state_scales_like_the_inner_problem(beta):
    """For a -> inf the stick phases live on th ~ a^-1/2: sqrt(a) * transitions converge.

    Reference: 1D motion (eqs. 27): stick from the reversal to th_1 = arccos(1 - 2/a) ~ 2/sqrt(a).
    """
    tau = []
    for a in (1e10, 1e100, 1e300):
        ss = contact.steady_state(a, beta * math.sqrt(a), n_points=33)
        assert ss.success and np.all(np.isfinite(ss.f))
        assert np.all(np.hypot(*ss.f.T) <= 1.0 + 1e-12)
        np.testing.assert_allclose(ss.f[:16], -ss.f[16:32], atol=1e-12)  # f(th + pi) = -f(th)
        t = np.sort(ss.transitions[ss.transitions < 1.0]) * math.sqrt(a)
        tau.append(t)
    for t in tau[1:]:
        np.testing.assert_allclose(t, tau[0], rtol=1e-6, atol=1e-9)
    if beta == 0.0:
        np.testing.assert_allclose(tau[0], [0.0, 2.0], atol=1e-9)
    else:
        assert (tau[0].size == 2) == (beta < 0.4766)


# ------------------------------------------------------------------- full-slip boundary
@pytest.mark.parametrize("a", [1.0 + EPS, 1.0000000000001, 1.0 + 1e-12, 1.0 + 1e-8])
def test_full_slip_boundary_near_one(a):
    """Issue: scipy's bare "f(a) and f(b) must have different signs".  Reference 1/a + (15/8) e^2."""
    e = a - 1.0
    bc = contact.full_slip_boundary(a)
    assert bc == pytest.approx(1.0 / a + 1.875 * e * e, abs=2e-16)
    assert 0.0 < bc < a


def test_full_slip_boundary_expansion_joins_the_root_finding():
    """At e = 1e-5 the expansion and Brent's method (tol 1e-14) agree to 1e-13."""
    a = 1.0 + 1.0001e-5
    bc = contact.full_slip_boundary(a, tol=1e-14)
    e = a - 1.0
    assert bc == pytest.approx(1.0 / a + e * e * (1.875 - 7.3 * e), abs=1e-13)
    # the regimes on either side (the stick-slip solver alone, no table)
    assert E._stick_slip_orbit(a, bc - 1e-9) is not None
    assert E._full_slip_cmin(a, bc + 1e-9) > 0.0


@pytest.mark.parametrize("a", [1e300, 1.7e308, 1e6])
def test_full_slip_boundary_for_huge_a(a):
    """Issue: an error at 1e300, > 40 s at 1e6.  b_crit / sqrt(a) -> 0.47657."""
    bc = contact.full_slip_boundary(a)
    assert math.isfinite(bc) and bc / math.sqrt(a) == pytest.approx(0.47657, rel=2e-4)


@pytest.mark.parametrize("a", [2000.0, 5000.0])
@pytest.mark.timeout(120)
def test_full_slip_boundary_asymptotics_against_the_root_finding(a):
    """For a > LARGE_A the tabulated large-a form: relative error below 1e-6 (stated)."""
    from scipy.optimize import brentq
    bc = contact.full_slip_boundary(a)
    ref = brentq(lambda b: E._full_slip_cmin(a, b), bc * (1 - 1e-5), bc * (1 + 1e-5), xtol=1e-12)
    assert bc == pytest.approx(ref, rel=1e-6)


@pytest.mark.parametrize("tol", [math.nan, 0.0, -1.0, math.inf, "x", np.complex128(1e-3)])
def test_full_slip_boundary_bad_tol(tol):
    """Issue: tol=nan ran 8.5 s, then raised RuntimeError."""
    with pytest.raises(contact.FrictionInputError, match="`tol`"):
        contact.full_slip_boundary(2.0, tol=tol)


# ------------------------------------------------------------------------ small ones
@pytest.mark.parametrize("value", [np.complex128(2.0 + 1.0j), np.complex64(2.0), 2.0 + 0.5j])
def test_complex_semi_axes_are_errors(value):
    """Issue: complex numpy scalars silently lost their imaginary part."""
    for fn, args, name in [(contact.describing_function, (value, 1.0), "`a`"),
                           (contact.describing_function, (2.0, value), "`b`"),
                           (contact.steady_state, (value, 1.0), "`a`"),
                           (contact.full_slip_boundary, (value,), "`a`"),
                           (contact.df_table, (value, 1.0), "`a`"),
                           (contact.df_table, (2.0, [1.0, value]), "`b`")]:
        with pytest.raises(contact.FrictionInputError, match=name):
            fn(*args)


@settings(deadline=None, max_examples=80)
@given(lam=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.none(),
                     st.lists(st.floats(-1e3, -1e-300), min_size=1, max_size=3)))
def test_rigid_coulomb_rejects_what_is_not_an_aspect_ratio(lam):
    """Issue: rigid_coulomb_df(nan) and (None) returned NaN, (-1) fc_v = -1."""
    if isinstance(lam, float) and math.isfinite(lam) and lam >= 0.0:
        fcu, fcv = contact.rigid_coulomb_df(lam)
        assert fcu >= 0.0 and fcv >= 0.0
        return
    with pytest.raises(contact.FrictionInputError, match="`lam`"):
        contact.rigid_coulomb_df(lam)


def test_inputs_are_not_modified():
    a = np.array([2.0, 1e4])
    b = np.array([0.5, 10.0])
    a0, b0 = a.copy(), b.copy()
    contact.describing_function(a, b, method="table")
    contact.df_table(a, b, derivatives=True)
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(b, b0)
