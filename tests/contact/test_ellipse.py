"""Tests of contact.ellipse: steady states, stick-slip diagram, describing functions.

Reference values and their sources:
* circle (b = a): eqs. (19)-(23) of Yang & Menq (1998);
* one-dimensional motion (b = 0): eqs. (26)-(29);
* stuck (a <= 1): eq. (2), f_bar = u_bar;
* everything else: an independent computation -- the exact straight-segment
  integrator of ``contact.Contact2D`` run on a fine polygon of the ellipse,
  cycled to its steady state.  Its error is second order in the polygon's
  angular step h (chord error ~ a h^2 / 8): with 20000 sides
  h^2 = 1e-7, and the measured difference is below 5e-8 for a <= 10, so
  the tolerance is 1e-6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import contact
from contact import _ellipse_kernels
from contact import ellipse as E

TWOPI = 2.0 * math.pi


def polygon_df(a, b, n=20000, cycles=None):
    """DF and energy per cycle by cycling the exact polygon integrator."""
    c = contact.Contact2D(1.0, 1.0, 1.0)
    th = np.linspace(0.0, TWOPI, n + 1)
    u = np.column_stack([a * np.cos(th), b * np.sin(th)])
    if cycles is None:
        cycles = 40
    state = c.initial_state(u[0])
    prev = None
    for _ in range(cycles):
        r = c.simulate_path(u[1:], state)
        state = r.state
        if prev is not None and np.max(np.abs(r.f - prev)) < 1e-12:
            break
        prev = r.f
    f = np.vstack([r.f[-1:], r.f])  # samples at th[0..n]
    w = np.full(n + 1, TWOPI / n)
    w[0] = w[-1] = math.pi / n
    fs_u = np.sum(w * f[:, 0] * np.cos(th)) / math.pi
    fc_u = -np.sum(w * f[:, 0] * np.sin(th)) / math.pi
    fs_v = np.sum(w * f[:, 1] * np.sin(th)) / math.pi
    fc_v = np.sum(w * f[:, 1] * np.cos(th)) / math.pi
    energy = float(np.sum(r.slip))  # F = 1: energy = slipped length
    return np.array([fs_u, fc_u, fs_v, fc_v, energy]), th, f


# ------------------------------------------------------------ closed forms
@pytest.mark.parametrize("a", [1.0 + 1e-6, 1.001, 1.2, 2.0, 5.0, 37.0, 400.0])
def test_circle_general_path_matches_eqs_22_23(a):
    """General full-slip solver at b = a against eqs. (22)-(23)."""
    g = contact.describing_function(a, a, closed_forms=False)
    fs = 1.0 / a
    fc = math.sqrt(1.0 - fs * fs)
    assert g.regime == "slip"
    # RK4 step <= min(pi/1024, 0.25/a): the half-cycle map has an error
    # ~1e-11, amplified by 1/(1 - map') = 1/slip-length near a = 1: measured
    # 2.8e-9 at a = 1 + 1e-6, <= 5e-12 for a >= 1.001
    np.testing.assert_allclose([g.fs_u, g.fc_u, g.fs_v, g.fc_v], [fs, fc, fs, fc], rtol=0, atol=1e-8)
    assert g.energy == pytest.approx(TWOPI * a * fc, rel=1e-9, abs=1e-7)


@pytest.mark.parametrize("a", [1.0 + 1e-9, 1.0001, 1.3, 2.0, 4.0, 50.0, 999.0])
def test_1d_general_path_matches_eqs_28_29(a):
    """General stick-slip solver at b = 0 against eqs. (27)-(29)."""
    g = contact.describing_function(a, 0.0, closed_forms=False)
    th1 = math.acos(1.0 - 2.0 / a)
    fs = a / math.pi * (th1 - 0.5 * math.sin(2 * th1))
    fc = 4.0 / math.pi * (1.0 - 1.0 / a)
    assert g.regime == "stick-slip"
    np.testing.assert_allclose([g.fs_u, g.fc_u, g.fs_v, g.fc_v], [fs, fc, 0.0, 0.0], atol=1e-11)
    ss = contact.steady_state(a, 0.0)
    # transitions: theta_1 (eq. 27), pi (reversal), theta_1 + pi, 0
    np.testing.assert_allclose(np.sort(ss.transitions), np.sort(np.array([0.0, th1, math.pi, th1 + math.pi]) % TWOPI),
                               atol=1e-9)


@pytest.mark.parametrize("a,b", [(0.0, 0.0), (0.3, 0.1), (0.999, 0.999), (1.0, 0.5), (1.0, 1.0)])
def test_stuck_below_one(a, b):
    """a <= 1: stuck, f_bar = u_bar (eq. 2): fs_u = a, fs_v = b, no damping."""
    d = contact.describing_function(a, b)
    assert d.regime == "stuck"
    assert (d.fs_u, d.fc_u, d.fs_v, d.fc_v, d.energy) == (a, 0.0, b, 0.0, 0.0)
    ss = contact.steady_state(a, b, n_points=33)
    np.testing.assert_allclose(ss.f, np.column_stack([a * np.cos(ss.theta), b * np.sin(ss.theta)]), atol=1e-15)
    assert ss.sticking.all() and ss.transitions.size == 0


# ------------------------------------------------- independent computation
@pytest.mark.parametrize("a,b", [(1.5, 0.6), (2.0, 0.5), (2.0, 1.0), (3.0, 1.2), (4.0, 1.5), (10.0, 3.0), (1.2, 0.1)])
def test_df_against_polygon_simulation(a, b):
    exact = contact.describing_function(a, b)
    ref, _, _ = polygon_df(a, b)
    got = np.array([exact.fs_u, exact.fc_u, exact.fs_v, exact.fc_v, exact.energy])
    np.testing.assert_allclose(got[:4], ref[:4], atol=1e-6)
    # energy: sum of exact slip lengths of the polygon, same O(h^2) error
    assert got[4] == pytest.approx(ref[4], rel=1e-6)


@pytest.mark.parametrize("a,b", [(1.5, 0.6), (4.0, 1.5), (2.0, 0.3)])
def test_steady_state_trajectory_against_polygon(a, b):
    ss = contact.steady_state(a, b, n_points=201)
    _, th, f = polygon_df(a, b, n=20000)
    idx = np.round(ss.theta / TWOPI * 20000).astype(int)
    np.testing.assert_allclose(ss.f, f[idx], atol=2e-6)
    assert ss.success and abs(ss.residual) < 1e-11


# --------------------------------------------------------------- structure
@settings(deadline=None, max_examples=40)
@given(a=st.floats(1.0001, 60.0), lam=st.floats(0.0, 1.0))
def test_energy_identity_and_bounds(a, lam):
    """W = pi (a fc_u + b fc_v) (only the fundamental does work); W >= 0.

    ``energy`` is computed from the slip rate c (eq. 14) integrated over the
    slip phases, independently of the Fourier integrals.
    """
    b = lam * a
    d = contact.describing_function(a, b)
    assert d.energy >= 0.0
    assert d.energy == pytest.approx(math.pi * (a * d.fc_u + b * d.fc_v), rel=1e-8, abs=1e-10)
    # |f| <= 1: each Fourier coefficient of a unit-bounded signal is <= 4/pi
    for x in (d.fs_u, d.fc_u, d.fs_v, d.fc_v):
        assert -1e-12 <= x <= 4.0 / math.pi + 1e-12


@pytest.mark.parametrize("a", [1.01, 2.0, 10.0, 1000.0])
def test_nearly_one_dimensional_motion(a):
    """b/a -> 0: fs_v and fc_v are odd in b (linear), fs_u, fc_u tend to eqs 28-29.

    The stick start angle scales as (b/a)^2 there; the solver works with the
    force direction (scale b/a) so fs_v/b stays accurate down to 1e-10.
    """
    ref = contact.describing_function(a, 1e-6 * a)  # linear regime (b^2 terms < 1e-10)
    z = contact.describing_function(a, 0.0)
    for lam in (1e-8, 1e-10):
        d = contact.describing_function(a, lam * a)
        assert d.fs_v / (lam * a) == pytest.approx(ref.fs_v / (1e-6 * a), rel=1e-5)
        assert d.fc_v / (lam * a) == pytest.approx(ref.fc_v / (1e-6 * a), rel=1e-5, abs=1e-9)
        assert d.fs_u == pytest.approx(z.fs_u, abs=1e-9) and d.fc_u == pytest.approx(z.fc_u, abs=1e-9)


@settings(deadline=None, max_examples=25)
@given(a=st.floats(1.001, 20.0), lam=st.floats(0.0, 1.0))
def test_steady_state_properties(a, lam):
    b = lam * a
    ss = contact.steady_state(a, b, n_points=181)
    assert ss.success
    r = np.hypot(ss.f[:, 0], ss.f[:, 1])
    assert np.all(r <= 1.0 + 1e-12)
    assert np.allclose(r[~ss.sticking], 1.0, atol=1e-12)
    # half-period symmetry f(th + pi) = -f(th): samples 0..90 vs 90..180
    np.testing.assert_allclose(ss.f[:91], -ss.f[90:], atol=1e-9)
    # transitions alternate stick-to-slip / slip-to-stick, two of each
    kinds = ss.transition_kinds
    assert all(k1 != k2 for k1, k2 in zip(kinds, kinds[1:] + kinds[:1]))
    assert ss.regime == ("stick-slip" if ss.transitions.size else "slip")
    assert ss.transitions.size in (0, 4)
    # the energy per cycle equals the work of the sampled fundamental
    d = contact.describing_function(a, b)
    assert ss.energy == pytest.approx(d.energy, rel=1e-9, abs=1e-8)  # closed form vs general at b = a


def test_slow_transient_fixed_point_matches_long_cycling():
    """a = 1.001, b = 0.3: plain cycling needs thousands of cycles.

    The fixed point found by the accelerated solver equals the limit of
    20000 plain iterations of the same half-cycle map (= 10000 cycles).
    """
    a, b = 1.001, 0.3
    th2, out, it, res = E._stick_slip_orbit(a, b)
    assert abs(res) < 1e-12 and it < 60
    buf = np.empty(12)
    beta = 0.0  # direction of the force at the stick start
    h = E._hmax(a)
    for _ in range(20000):
        _ellipse_kernels.ell_half_cycle(a, b, beta, h, buf)
        beta = E._wrap_half(buf[0])
    _ellipse_kernels.ell_half_cycle(a, b, beta, h, buf)
    assert buf[11] == pytest.approx(th2, abs=1e-10)


# ------------------------------------------------------- stick-slip diagram
@pytest.mark.parametrize("a", [1.0001, 1.01, 1.5, 2.0, 4.0, 10.0, 100.0])
def test_full_slip_boundary_separates_regimes(a):
    bc = contact.full_slip_boundary(a)
    assert 0.0 < bc < min(a, math.sqrt(a)) + 1e-12
    below = contact.describing_function(a, bc * (1 - 1e-6), closed_forms=False).regime
    above = contact.describing_function(a, bc * (1 + 1e-6), closed_forms=False).regime
    assert (below, above) == ("stick-slip", "slip")


def test_full_slip_boundary_independent_bisection():
    """b_crit to 1e-6 against bisection on the stick-slip solver alone."""
    a = 3.0
    lo, hi = 0.0, math.sqrt(a)
    while hi - lo > 1e-8:
        mid = 0.5 * (lo + hi)
        if E._stick_slip_orbit(a, mid) is not None:
            lo = mid
        else:
            hi = mid
    assert contact.full_slip_boundary(a) == pytest.approx(0.5 * (lo + hi), abs=1e-6)


@pytest.mark.parametrize("a", [1.0 + 1e-7, 1.01, 1.7, 6.0, 300.0])
def test_regimes_of_figure_5(a):
    """Stuck iff a < 1; the circle slips for a > 1; 1D never fully slips."""
    assert contact.describing_function(a, a, closed_forms=False).regime == "slip"
    assert contact.describing_function(a, 0.0, closed_forms=False).regime == "stick-slip"
    assert contact.describing_function(a * 0.999999 if a < 1.0001 else 0.99, 0.5).regime == "stuck"


# -------------------------------------------------------------------- swap
def test_swap_b_greater_than_a():
    d = contact.describing_function(2.0, 0.7)
    s = contact.describing_function(0.7, 2.0)
    assert s.swapped and not d.swapped
    assert (s.fs_u, s.fc_u, s.fs_v, s.fc_v) == (d.fs_v, d.fc_v, d.fs_u, d.fc_u)
    # steady state in the caller's axes: u = (0.7 cos th, 2 sin th)
    ss = contact.steady_state(0.7, 2.0, n_points=101)
    _, th, f = polygon_df_general(0.7, 2.0)
    idx = np.round(ss.theta / TWOPI * 20000).astype(int)
    np.testing.assert_allclose(ss.f, f[idx], atol=2e-6)


def polygon_df_general(a, b, n=20000):
    c = contact.Contact2D(1.0, 1.0, 1.0)
    th = np.linspace(0.0, TWOPI, n + 1)
    u = np.column_stack([a * np.cos(th), b * np.sin(th)])
    state = c.initial_state(u[0])
    for _ in range(40):
        r = c.simulate_path(u[1:], state)
        state = r.state
    return None, th, np.vstack([r.f[-1:], r.f])


# --------------------------------------------------------------- bad input
@pytest.mark.parametrize("a,b,name", [(-1.0, 0.5, "a"), (2.0, -0.1, "b"), (math.nan, 1.0, "a"),
                                      (2.0, math.inf, "b"), ("x", 1.0, "a")])
def test_bad_input(a, b, name):
    with pytest.raises(contact.FrictionInputError, match=f"`{name}`"):
        contact.describing_function(a, b)
    with pytest.raises(ValueError, match=f"`{name}`"):
        contact.steady_state(a, b)


def test_bad_boundary_and_method():
    with pytest.raises(contact.FrictionInputError, match="`a` must be > 1"):
        contact.full_slip_boundary(0.5)
    with pytest.raises(contact.FrictionInputError, match="`method`"):
        contact.describing_function(2.0, 1.0, method="fast")
    with pytest.raises(contact.FrictionInputError, match="`n_points`"):
        contact.steady_state(2.0, 1.0, n_points=1)


def test_rigid_coulomb_limit_circle_and_line():
    """a -> inf: force along the velocity.  Circle: fc = 1; line: fc_u = 4/pi."""
    fcu, fcv = contact.rigid_coulomb_df(np.array([1.0, 0.0]))
    np.testing.assert_allclose(fcu, [1.0, 4.0 / math.pi], rtol=1e-12)
    np.testing.assert_allclose(fcv, [1.0, 0.0], atol=1e-12)
    # approached at large a with error O(1/a)
    d = contact.describing_function(1000.0, 300.0)
    fcu, fcv = contact.rigid_coulomb_df(0.3)
    assert abs(d.fc_u - fcu) < 5e-3 and abs(d.fc_v - fcv) < 5e-3


@pytest.mark.parametrize("a,b", [(100.0, 4.775905311538081), (1000.0, 15.073779313008096),
                                 (10.0, 1.540826051584225), (300.0, 8.260347248401207),
                                 (1.000001, 0.9999990010028758)])
def test_within_1e9_of_the_boundary(a, b):
    """Points found by the table generator within ~1e-9 of b_crit.

    The solver once returned spurious whole-cycle 'stick-slip' orbits there
    (fs_u ~ 2a) or failed; the reference is the table (an independent
    generator: bracketing full-slip solver, bisection for b_crit, 4e-6).
    The describing functions are continuous across the boundary.
    """
    d = contact.describing_function(a, b)
    ref = contact.df_table(a, b)
    np.testing.assert_allclose([d.fs_u, d.fc_u, d.fs_v, d.fc_v], ref, atol=2e-5)


def test_large_a_false_runs_the_exact_solver():
    """Beyond LARGE_A the default answer is the large-a asymptotics; ``large_a=False`` runs the exact
    fixed-point solvers (the reference of benchmarks/bench_limits.py).  The two agree to the
    asymptotics' documented 2e-5 and are not the same computation."""
    import math

    from contact import ellipse as E
    a = 1.5 * E.LARGE_A
    b = 0.3 * math.sqrt(a)
    asym = E.describing_function(a, b)
    exact = E.describing_function(a, b, closed_forms=False, large_a=False)
    d = [abs(getattr(asym, k) - getattr(exact, k)) for k in ("fs_u", "fc_u", "fs_v", "fc_v")]
    assert max(d) < 2e-5 and max(d) > 0.0
    assert exact.regime in ("stick-slip", "slip")
