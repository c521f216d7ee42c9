"""Tests of contact._law3d_jac_kernels: the 3D segment update's Jacobian against finite differences.

Reference: central differences of ``contact._law3d_kernels.segment3d_iso`` (the
kernel ``Contact3D`` runs, an independent evaluation of the value).  Where the
left and right differences disagree (a branch change inside the step) the
point is skipped; elsewhere the analytic Jacobian must match the central
difference to ``1e-6`` of the largest entry (truncation ``O(h^2)`` with
``h = 1e-7`` relative plus round-off ``1e-16 / 1e-7``).
"""

import math

import numpy as np
from hypothesis import given, settings, strategies as st

from contact._law3d_jac_kernels import k_integral, seg3d_iso_d
from contact._law3d_kernels import OPEN, SLIP, STICK, segment3d_iso

K = 2.0
MU = 0.5


def _val(z):
    fx, fy, _, _, ph = segment3d_iso(z[0], z[1], z[2], z[3], K, MU, z[4], z[5], False)
    return np.array([fx, fy]), ph


def _jac(z):
    J = np.empty((2, 6))
    fx, fy, ph = seg3d_iso_d(z[0], z[1], z[2], z[3], K, MU, z[4], z[5], J)
    return np.array([fx, fy]), J, ph


def _fd(z, h):
    f0, ph0 = _val(z)
    c = np.empty((2, 6))
    ok = True
    for j in range(6):
        zp = z.copy()
        zm = z.copy()
        zp[j] += h
        zm[j] -= h
        (fp, php), (fm, phm) = _val(zp), _val(zm)
        # no branch change inside the step (and no NaN of segment3d_iso, see below)
        ok = ok and php == ph0 and phm == ph0 and bool(np.all(np.isfinite(fp)) and np.all(np.isfinite(fm)))
        c[:, j] = (fp - fm) / (2 * h)
        lft, rgt = (f0 - fm) / h, (fp - f0) / h
        # a kink (e.g. |f_a| exactly on the limit) makes the one-sided quotients differ by
        # about twice the error the assertion allows (1e-6 scale); on smooth branches they
        # differ by h |f''| ~ 1e-7 |f''|, so this flags kinks and no smooth point of moderate
        # curvature (Hypothesis found s = (1, 0, 1, 2, 1, 0.125): f_a on the limit)
        if np.max(np.abs(lft - rgt)) > 1e-6 * (1.0 + np.max(np.abs(c[:, j]))):
            ok = False
    return c, ok


# loads open (<= 0) or well closed: the finite-difference step (1e-7) must stay small against
# the slip limit, else it jumps between the inside and the radial return of a tiny disk
_N = st.one_of(st.floats(-1.0, 0.0), st.floats(0.05, 3.0))

seg = st.tuples(
    st.floats(0.0, 1.0),               # |f_a| / (mu N_a) (1: on the limit)
    st.floats(0.0, 2 * math.pi),       # direction of f_a
    st.one_of(st.just(0.0), st.floats(1e-3, 1.5)),   # |du|
    st.floats(0.0, 2 * math.pi),       # direction of du
    _N,                                # N_a
    _N,                                # N_b
)


def _z(s):
    r, a, d, b, Na, Nb = s
    R = MU * max(Na, 0.0)
    return np.array([R * r * math.cos(a), R * r * math.sin(a), d * math.cos(b), d * math.sin(b), Na, Nb])


@settings(deadline=None, max_examples=600)
@given(seg)
def test_jacobian_matches_central_differences(s):
    """Every branch (stick, slip from the limit or from inside, falling load, opening,
    closing to stick or slip) where no branch change lies within the step."""
    z = _z(s)
    f, J, ph = _jac(z)
    f_ref, ph_ref = _val(z)
    assert np.array_equal(f, f_ref, equal_nan=True) and ph == ph_ref   # the library's kernel
    if not np.all(np.isfinite(f_ref)):
        # segment3d_iso itself returns NaN for some N_b -> 0+ (e.g. N_a = 0.125,
        # N_b = 4.7e-18): reported to the element's owner, not this kernel's
        return
    c, ok = _fd(z, 1e-7)
    if not ok:
        return
    scale = 1.0 + np.max(np.abs(c))
    assert np.max(np.abs(J - c)) <= 1e-6 * scale, (z, J, c)


def _check(z):
    f, J, ph = _jac(np.asarray(z, float))
    c, ok = _fd(np.asarray(z, float), 1e-7)
    assert ok
    np.testing.assert_allclose(J, c, atol=1e-6 * (1 + np.max(np.abs(c))))
    return ph


def test_branches_covered():
    """One case per branch: stick, slip from the start (on the limit), stick-to-slip inside,
    falling load without tangential motion, closing to stick and to slip, opening."""
    assert _check([0.1, 0.0, 0.01, 0.02, 1.0, 1.1]) == STICK
    assert _check([0.5, 0.0, 0.3, 0.4, 1.0, 1.2]) == SLIP
    assert _check([0.2, 0.1, 0.6, -0.2, 1.0, 0.9]) == SLIP
    assert _check([0.4, 0.3, 0.0, 0.0, 1.0, 0.5]) == SLIP
    assert _check([0.4, 0.3, 1e-3, 0.0, 1.0, 0.5]) == SLIP
    assert _check([0.0, 0.0, 0.05, 0.02, -0.5, 1.0]) == STICK
    assert _check([0.0, 0.0, 0.8, 0.3, -0.5, 1.0]) == SLIP
    assert _check([0.4, 0.3, 0.2, 0.1, 1.0, -0.2]) == OPEN


def test_k_integral_series_and_formula():
    """K(x) = int_0^1 t/(1+xt)^2 dt: series and closed form agree at the switch, and quadrature."""
    for x in (-0.5, -1e-2 + 1e-12, -1e-3, 0.0, 1e-3, 1e-2 - 1e-12, 0.7, 5.0):
        t = np.linspace(0.0, 1.0, 200001)
        ref = np.trapezoid(t / (1 + x * t) ** 2, t)
        assert abs(k_integral(x) - ref) < 1e-9


def test_start_exactly_on_the_limit_is_a_kink_not_a_failure():
    """Regression: with f_a on the slip limit the segment update is not differentiable in f_a
    (one-sided derivatives differ); the central-difference check must recognise the kink."""
    z = _z((1.0, 0.0, 1.0, 2.0, 1.0, 0.125))
    _, ok = _fd(z, 1e-7)
    assert not ok
