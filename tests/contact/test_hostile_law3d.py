"""Issue 19, items 5.1-5.3: hostile input of the 3D contact ``contact.Contact3D`` and its step kernels.

Required: ``|f_t| <= mu n`` (to round-off, 1e-12 relative) with ``n >= 0`` finite for every accepted
input, in ``simulate``, ``simulate_path`` and the FMU step kernels (``contact._law3d_step_kernels``,
which both FMU builds run), or a ``FrictionInputError`` naming the parameter.

References and their sources:

* closing with fast tangential motion (``docs/contact3d.md``, "Opening and closing"; Yang & Menq
  1998 eqs. 1-3 with the limit ``mu n(s)``): from ``N_a < 0 < N_b`` the contact closes at
  ``s_c = N_a / (N_a - N_b)`` with ``f = 0`` and ``R(s) = R_1 (s - s_c)``; with ``kt |du| > R_1``
  it slips along ``du`` at once, so ``f_b = mu N_b du / |du|``, slip ``s_c |du| + (|du| - R_1/kt)
  (1 - s_c)``, energy ``mu N_b / 2`` times the slipped part.  Exact; the tolerance is round-off;
* at a constant load (``u`` of shape (N, 2)) the 3D contact is ``Contact2D(kt, mu, n0)``, an
  independent kernel (``contact._law_kernels``) scale-invariant to 1e308 (``test_hostile_law.py``);
* the range rules of ``Contact2D`` (``docs/limits.md``, "Size limits" of the contact library): tested
  with Contact2D's in ``test_hostile_law.py::test_out_of_range_parameters_name_the_parameter``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from contact import Contact2D, FrictionInputError
from contact import _law3d_step_kernels as sk
from contact.law3d import Contact3D

ROUND = 1e-12


#: absolute round-off of a slip limit below the normal floats (< 2.2e-308 N, e.g. mu = 4e-119 at a
#: load of 5e-201 N): subnormals are spaced 4.9e-324 apart, so 1e-12 relative is not representable
SUBNORMAL = 1e-321


#: the spacing of the subnormal floats [m]: a displacement (the path, the contact's anchor) is
#: represented to it at best, so a tangential force ``kt (u - w)`` only to ``kt`` times it
DISPLACEMENT_ULP = 5e-324


def _within_limit(f, mu, tol=ROUND, kt=0.0):
    """Every row of ``f`` (N, 3): finite, ``n >= 0`` and ``|f_t| <= mu n (1 + tol)``, plus
    SUBNORMAL and ``4 kt`` displacement ulps (``kt`` the largest tangential stiffness)."""
    assert np.all(np.isfinite(f)), f
    assert np.all(f[:, 2] >= 0.0), f
    ft = np.hypot(f[:, 0], f[:, 1])
    lim = mu * f[:, 2]
    floor = SUBNORMAL + 4.0 * kt * DISPLACEMENT_ULP
    assert np.all(ft <= lim * (1.0 + tol) + floor), (ft / np.where(lim > 0, lim, 1.0)).max()


# -------------------------------------------------------------------- 5.1 reproducers
@pytest.mark.parametrize("kt", [1e150, 1e160, 1e170, 1e250])
def test_closing_under_huge_stiffness_slips_on_the_limit(kt):
    """Issue: ``[2, 0, 1]`` (|f| = 4 mu n, reported as stick) at kt = 1e170, 5.6e-6 over at 1e160:
    ``|du| = 4e-170`` squared to 0 in the closing branch."""
    c = Contact3D(kt=kt, kn=1e10, mu=0.5, n0=1.0)
    u = np.array([[0.0, 0.0, -2e-10], [4.0 / kt, 0.0, 0.0]])   # N: -1 -> 1 N, s_c = 1/2
    f = c.simulate(u)
    np.testing.assert_allclose(f[-1], [0.5, 0.0, 1.0], rtol=ROUND, atol=0.0)
    r = c.simulate_path(u)
    np.testing.assert_allclose(r.f[-1], [0.5, 0.0, 1.0], rtol=ROUND, atol=0.0)
    assert list(r.phase) == ["open", "slip"]
    # kt |du| = 4 > R_1 = mu (N_b - N_a) = 1: slip 0.5 * 4/kt + (4/kt - 1/kt) * 0.5 = 3.5/kt
    assert r.slip[-1] == pytest.approx(3.5 / kt, rel=1e-14)
    assert r.state.energy == pytest.approx(0.5 * 0.5 * 1.5 / kt, rel=1e-14)


@pytest.mark.parametrize("mu, n0", [(1e-200, 1.0), (1.0, 1e-200), (1e-160, 1e150), (1.0, 1e250)])
def test_stick_test_at_extreme_slip_limits(mu, n0):
    """The fast stick tests square the limit: ``mu = 1e-200`` squared to 0 (and ``n = 1e250`` to
    inf) let a trial force 4 ``mu n`` pass as stick.  A straight segment from rest with
    ``kt |du| = 4 mu n`` at a constant load slips to ``mu n`` along ``du`` (eq. 9: from zero force
    the direction never turns), as ``Contact2D``."""
    F = mu * n0
    for kt in (F, 1e50 * F):   # kt / (mu n) = 1 and 1e50 1/m
        c = Contact3D(kt, 1.0, mu, n0)
        u = np.array([[0.0, 0.0, 0.0], [4.0 * F / kt, 0.0, 0.0], [4.0 * F / kt, 1.0 * F / kt, 0.0]])
        for f in (c.simulate(u), c.simulate_path(u).f):
            _within_limit(f, mu)
            np.testing.assert_allclose(f[1], [F, 0.0, n0], rtol=ROUND)
            ref = Contact2D(kt, mu, n0).simulate(u[:, :2])
            np.testing.assert_allclose(f[:, :2], ref, rtol=0, atol=1e-12 * F)


@pytest.mark.parametrize("kt", [1e170, 1e-170])
def test_step_kernel_closing_under_huge_stiffness(kt):
    """The FMU step kernels (both builds run them) gave the stick force 4 mu n at kt = 1e170 and
    then refused their own committed state (``contact3d_state_check`` code 18)."""
    aux, st0 = _step_setup([kt, 0.0, kt, 1e10, 0.5, 1.0], [0.0, 0.0, -2e-10])
    st1, out, code = _step(aux, st0, [4.0 / kt, 0.0, 0.0])
    assert code == 0
    np.testing.assert_allclose(out[:4], [-0.5, 0.0, -1.0, 1.0], rtol=ROUND)
    assert out[5] == 1.0   # slipping
    assert sk.contact3d_state_check(aux, st1) == 0


def test_energy_integral_against_du_is_bounded_in_time():
    """A slip interval with ``f`` exactly against ``du`` (``z = tan^2(phi/2) = inf``) ran
    Gauss-Legendre panels to ``92 / |beta|`` (1.8e12 panels for ``beta = -1e-10``: found hanging by
    the invariant below).  There ``z/(1+z) = 1`` and ``G(b) = int_0^T exp(b t) dt = expm1(b T)/b``."""
    from contact._law3d_kernels import _g_pair

    assert _g_pair(math.inf, -1e-10, math.inf, -math.inf, 0.0, 1.0, 0.0, 1.0) == pytest.approx((1e10, 2e10), rel=1e-15)
    E, Xh = math.exp(-3.0), math.exp(-3.0)
    ref = (math.expm1(-6.0) / -2.0, math.expm1(-3.0) / -1.0)
    assert _g_pair(math.inf, -2.0, 3.0, -6.0, E, 1.0 - E, Xh, 1.0 - Xh) == pytest.approx(ref, rel=1e-15)
    # continuous with the panels at a large finite z
    assert _g_pair(1e300, -2.0, 3.0, -6.0, E, 1.0 - E, Xh, 1.0 - Xh) == pytest.approx(ref, rel=1e-14)


# -------------------------------------------------------------------- 5.2 overflow of the energy
@pytest.mark.parametrize("kt, d", [(1e160, 1e-3), (1e299, 1.0), (1.0, 1e200)])
def test_simulate_path_huge_elastic_ranges(kt, d):
    """Issue: ``Contact3D(1e160, 1, 0.5, 1).simulate_path([[0, 0], [1e-3, 0]])`` raised "the force
    overflowed" (the energy's scale ``S^2 / kt``, S = 1e157, overflowed) where ``simulate`` and
    ``Contact2D`` answer ``[0.5, 0]``."""
    u = np.array([[0.0, 0.0], [d, 0.0]])
    r = Contact3D(kt, 1.0, 0.5, 1.0).simulate_path(u)
    ref = Contact2D(kt, 0.5, 1.0).simulate_path(u)
    np.testing.assert_allclose(r.f[:, :2], ref.f, rtol=0, atol=ROUND * 0.5)
    np.testing.assert_allclose(r.slip, ref.slip, rtol=1e-12)
    np.testing.assert_allclose(r.energy, ref.energy, rtol=1e-12)
    np.testing.assert_array_equal(Contact3D(kt, 1.0, 0.5, 1.0).simulate(u), r.f)


# -------------------------------------------------------------------- 5.3 range checks
def test_zero_slip_limit_is_accepted():
    """``mu n0 = 0`` because a factor is 0 (not an underflow) stays valid, as in Contact2D."""
    f = Contact3D(1.0, 1.0, 0.5, 0.0).simulate([[0.0, 0.0, 0.0], [1.0, 0.0, 1.0]])
    np.testing.assert_allclose(f[-1], [0.5, 0.0, 1.0], rtol=ROUND)
    assert np.all(Contact3D(1.0, 1.0, 0.0, 1.0).simulate([[0.0, 0.0], [1.0, 0.0]])[:, :2] == 0.0)


@pytest.mark.parametrize("mu", [0.5, 0.0])
@pytest.mark.parametrize("method", ["simulate", "simulate_path"])
def test_load_that_overflows_is_refused(mu, method):
    """A normal load ``n0 + kn u_z`` (or its slip limit) beyond the float range is an error naming
    ``u``, not an output ``n = inf`` (a last sample that closed onto it passed)."""
    c = Contact3D(1.0, 1e300, mu, 1.0)
    for u in ([[0.0, 0.0, 0.0], [0.0, 0.0, 1e10]], [[0.0, 0.0, -1.0], [1.0, 0.0, 1e10]]):
        with pytest.raises(FrictionInputError, match=r"`u` must give a (finite )?normal load"):
            getattr(c, method)(u)


# -------------------------------------------------------------------- invariant (Hypothesis)
def _params(draw):
    lkt = draw(st.floats(-290.0, 290.0))
    lmu = draw(st.floats(-250.0, 250.0))
    ln0 = draw(st.one_of(st.just(None), st.floats(-290.0, 290.0)))
    lkn = draw(st.floats(-290.0, 290.0))
    kt = 10.0 ** lkt
    mu = 10.0 ** lmu
    n0 = 0.0 if ln0 is None else 10.0 ** ln0
    kn = 10.0 ** lkn
    aniso = draw(st.booleans())
    ktm = kt * np.array([[1.0, 0.3], [0.3, 0.5]]) if aniso else kt
    # path scales: tangential around the elastic range mu n / kt, normal around n / kn
    nref = n0 if n0 > 0.0 else 10.0 ** draw(st.floats(-290.0, 290.0))
    ut = (mu * nref / kt) * 10.0 ** draw(st.floats(-20.0, 20.0))
    uz = (nref / kn) * 10.0 ** draw(st.floats(-3.0, 3.0))
    return ktm, kn, mu, n0, ut, uz


@st.composite
def _cases(draw):
    ktm, kn, mu, n0, ut, uz = _params(draw)
    m = draw(st.integers(2, 12))
    pts = draw(st.lists(st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)),
                        min_size=m, max_size=m))
    with np.errstate(all="ignore"):
        u = np.array(pts) * np.array([ut, ut, uz])
    return ktm, kn, mu, n0, u


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_cases())
# found by CI (2026-12-24): kt = 1e167 and a path of subnormal tangential displacements (5e-314,
# 1e-313 m): |f_t| exceeded mu n = 1e-146 N by 1.05e-11 of it, i.e. kt times a few subnormal
# spacings (the anchor w is quantised at 5e-324 m).  The example is the case as printed (the
# exact floats were not recovered; these give -9.2e-12)
@example((1e167, 1.0, 1.0, 0.0, np.array([[5e-314, 0.0, 0.0], [0.0, 1e-313, 1e-146]])))
def test_friction_limit_at_every_scale(case):
    """For parameters over many decades, every output has ``n >= 0`` and ``|f_t| <= mu n (1 + 1e-12)``
    (plus ``4 kt`` subnormal spacings: the displacements' own resolution), the energy is finite,
    >= 0 and non-decreasing, or the call raises FrictionInputError."""
    ktm, kn, mu, n0, u = case
    with np.errstate(all="ignore"):
        if not np.all(np.isfinite(u)):
            return
        try:
            c = Contact3D(ktm, kn, mu, n0)
        except FrictionInputError:
            return
        try:
            f = c.simulate(u)
            r = c.simulate_path(u)
        except FrictionInputError:
            return
    kt = float(np.max(np.abs(ktm)))
    _within_limit(f, mu, kt=kt)
    _within_limit(r.f, mu, kt=kt)
    assert np.all(np.isfinite(r.energy)) and r.energy[0] >= 0.0 and np.all(np.diff(r.energy) >= 0.0)
    assert np.all(np.isfinite(r.slip)) and np.all(r.slip >= 0.0)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_cases())
def test_step_kernel_friction_limit_at_every_scale(case):
    """The FMU step kernels on the same cases: every committed step has ``|f| <= mu n`` and a state
    that ``contact3d_state_check`` accepts, or the step is refused with an error code."""
    ktm, kn, mu, n0, u = case
    k = np.broadcast_to(ktm, (2, 2)) if np.ndim(ktm) == 2 else np.array([[ktm, 0.0], [0.0, ktm]])
    par = [k[0, 0], k[0, 1], k[1, 1], kn, mu, n0]
    aux = np.zeros(sk.AUX_LEN)
    if sk.contact3d_setup(np.array(par, dtype=float), aux):
        return
    out = np.zeros(sk.OUT_LEN)
    if sk.contact3d_initial(aux, np.array(u[0], dtype=float), 0.0, 0.0, out):
        return
    st0 = np.array([*u[0], *out[9:13]])
    for ui in u[1:]:
        st1, out, code = _step(aux, st0, ui)
        if code:
            assert np.all(np.isnan(out[:4]))
            continue
        n = out[3]
        assert math.isfinite(n) and n >= 0.0
        assert math.hypot(out[0], out[1]) <= mu * n * (1.0 + ROUND) + SUBNORMAL
        assert sk.contact3d_state_check(aux, st1) == 0
        st0 = st1


def _step_setup(par, u0):
    aux = np.zeros(sk.AUX_LEN)
    assert sk.contact3d_setup(np.array(par, dtype=float), aux) == 0
    out = np.zeros(sk.OUT_LEN)
    assert sk.contact3d_initial(aux, np.array(u0, dtype=float), 0.0, 0.0, out) == 0
    return aux, np.array([*u0, *out[9:13]])


def _step(aux, st0, u):
    """One communication step as the FMUs take it: outputs for ``u``, then the committed state."""
    out = np.zeros(sk.OUT_LEN)
    code = sk.contact3d_eval(aux, st0, np.array(u, dtype=float), out)
    return np.array([*u, *out[9:13]]), out, code
