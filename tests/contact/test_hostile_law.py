"""Issue 13 (hardening), contact part: overflow and hostile input of the contact element.

Required: a right answer (scale-invariant kernels) or a FrictionInputError that
names the parameter; never a silent 0, NaN or inf; no input or object changed.

References and their sources:

* the paper's scaling (eqs. 1-14, ``u_bar = k u / (mu n)``, ``f_bar = f / (mu n)``):
  multiplying ``u`` and ``mu n`` by the same factor multiplies ``f`` by it, and
  the force path depends on ``k`` and ``mu n`` only through ``k / (mu n)``;
* one straight segment from rest whose dimensionless length exceeds ~40 slips
  with ``tan(psi/2)`` decayed by ``exp(-sigma) = 0``: the force ends at
  ``mu n e`` (``e`` the unit direction of the segment) and the slipped length is
  the segment length minus ``mu n / k`` (isotropic ``k``, eq. 9 integrated);
* the backward-Euler return map (anisotropic ``k``) of a trial force with
  ``gamma k_i -> inf`` gives ``f`` along ``du + K^-1 f`` (see ``segment_aniso``):
  for a segment from rest, along ``du``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import contact
from contact import Contact2D, ContactState, FrictionInputError, simulate_batch
from contact.law3d import Contact3D

KANI = np.array([[2.0, 1.0], [1.0, 2.0]])
ROUND = 1e-12


def _ok_forces(f, F):
    assert np.all(np.isfinite(f))
    assert np.all(np.hypot(f[..., 0], f[..., 1]) <= F * (1.0 + ROUND) + 1e-300)


# -------------------------------------------------------------------- reproducers
@pytest.mark.parametrize("d", [1e155, 1e160, 1e200, 1e300, 1.7e308])
def test_huge_isotropic_increment_is_integrated(d):
    """Issue: f[1] = (0, 0) beyond k|du|/(mu n) ~ 1.3e154, energy inf."""
    c = Contact2D(1.0, 0.5, 1.0)
    u = np.array([[0.0, 0.0], [d, 0.0]])
    np.testing.assert_array_equal(c.simulate(u)[1], [0.5, 0.0])
    r = c.simulate_path(u)
    np.testing.assert_array_equal(r.f[1], [0.5, 0.0])
    # slipped length = |du| - F/k (the stick part); energy = F * slip
    assert r.slip[1] == pytest.approx(d - 0.5, rel=1e-15)
    assert r.state.energy == pytest.approx(0.5 * d, rel=1e-15) and math.isfinite(r.state.energy)


@pytest.mark.parametrize("d", [1e10, 1e100, 1e160, 1e300])
def test_huge_anisotropic_increment_is_integrated(d):
    """Issue: NaN at 1e160.  The return map's limit: f along du, the same for every large du."""
    c = Contact2D(KANI, 0.5, 1.0)
    u = np.array([[0.0, 0.0], [d, 0.3 * d]])
    f = c.simulate(u)
    e = np.array([1.0, 0.3]) / math.hypot(1.0, 0.3)
    np.testing.assert_allclose(f[1], 0.5 * e, rtol=0, atol=1e-9)  # 1e10: gamma k ~ 1e10
    r = c.simulate_path(u)
    np.testing.assert_allclose(r.f, f, rtol=0, atol=1e-15)
    assert math.isfinite(r.state.energy) and r.state.energy == pytest.approx(0.5 * d * math.hypot(1, 0.3), rel=1e-9)
    b = simulate_batch(KANI, 0.5, 1.0, np.stack([u, u]))
    np.testing.assert_allclose(b[0], f, rtol=0, atol=1e-15)


@pytest.mark.parametrize("mu, n", [(1e200, 1e200), (1e300, 10.0), (1e-200, 1e-200)])
def test_slip_limit_out_of_range_names_mu_and_normal_load(mu, n):
    """Issue: mu * n = inf was accepted, and simulate then blamed `u` ("max |u| = 1.0")."""
    with pytest.raises(FrictionInputError, match=r"`mu` \* `normal_load`"):
        Contact2D(1.0, mu, n)
    with pytest.raises(FrictionInputError, match=r"`mu` \* `normal_load`"):
        simulate_batch(1.0, mu, n, np.zeros((1, 3, 2)))


#: Constructor arguments out of the kernels' ranges, of both contacts: ``Contact2D(k, mu, n)`` and
#: ``Contact3D(kt, kn, mu, n0)`` (its range rules are those of Contact2D, docs/limits.md).
OUT_OF_RANGE = [(Contact2D, args, "`k`") for args in [
    (1e300, 1e-10, 1.0), (1e-300, 1e10, 1.0), (1e-310, 1.0, 1.0), ([[1e305, 0.0], [0.0, 1.0]], 1.0, 1.0),
]] + [(Contact3D, args, match) for args, match in [
    ((5e-324, 1.0, 0.5, 1.0), r"`kt` must have eigenvalues in \[1e-300, 1e\+300\]"),
    ((1e301, 1.0, 0.5, 1.0), r"`kt` must have eigenvalues"),
    ((1.0, 1e300, 0.5, 1e308), r"`mu` \* `n0` must be finite and 0 or in \[1e-300, 1e\+300\] N, got 5e\+307"),
    ((1.0, 1.0, 5e-324, 1.0), r"`mu` \* `n0` must be finite and 0 or in \[1e-300, 1e\+300\] N, got 5e-324"),
    ((1.0, 1.0, 1e-200, 1e-200), r"`mu` \* `n0` must be 0 .* got an underflow to 0"),
    ((1e200, 1.0, 1e-150, 1e-50), r"`kt` / \(mu \* n0\) must be in \[1e-300, 1e\+300\] 1/m"),
    ((1.0, 5e-324, 0.5, 1.0), r"`kn` must be in \[1e-300, 1e\+300\] N/m, got 5e-324"),
    ((1.0, 1e301, 0.5, 1.0), r"`kn` must be in"),
]]


@pytest.mark.parametrize("cls, args, match", OUT_OF_RANGE,
                         ids=[f"{c.__name__}-{i}" for i, (c, _, _) in enumerate(OUT_OF_RANGE)])
def test_out_of_range_parameters_name_the_parameter(cls, args, match):
    """k/(mu n) must be a normal float (the kernels work in u_bar = k u / (mu n)); the 3D contact
    has the same rules for kt and mu n0, and kn in [1e-300, 1e300].  Issue (3D): ``Contact3D(5e-324,
    1, .5, 1).simulate_path`` gave ``w = [nan, nan]``, ``Contact3D(1, 1e300, .5, 1e308)`` a normal
    load of inf, ``mu = 5e-324`` "u too large"."""
    with pytest.raises(FrictionInputError, match=match):
        cls(*args)


def test_mu_n_zero_is_still_valid():
    c = Contact2D(1.0, 0.0, 1.0)
    assert np.all(c.simulate([[0, 0], [1e308, -1e308]]) == 0.0)


# ------------------------------------------------------------------- invariants
@st.composite
def dimensionless_path(draw, nmax=12):
    n = draw(st.integers(2, nmax))
    steps = draw(st.lists(st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)), min_size=n, max_size=n))
    return np.cumsum(np.array(steps, dtype=float), axis=0)


@settings(deadline=None, max_examples=150)
@given(v=dimensionless_path(), lk=st.floats(-250.0, 250.0), lF=st.floats(-250.0, 250.0),
       aniso=st.booleans())
@pytest.mark.timeout(120)
def test_scale_invariance_over_the_whole_float_range(v, lk, lF, aniso):
    """f(k, F, u) / F = f(k/F', F/F' ...) : the force path depends on k u / F only.

    The reference is the unit case ``F = 1`` on the dimensionless path ``v``;
    the scaled case has ``F = 10^lF``, stiffness ``k_unit * 10^lk`` and
    ``u = v F / k``.  Its dimensionless size (up to ~40) is the same, the
    magnitudes span 1e-500 .. 1e500 (clipped to the valid range).
    """
    K1 = KANI if aniso else np.eye(2)
    F = 10.0 ** lF
    kscale = 10.0 ** lk
    if not (1e-290 < kscale / F < 1e290):
        return  # outside the documented range: tested to raise above
    u = v * (F / kscale)
    if not np.all(np.isfinite(u)) or np.abs(u).max() > 1e300 or np.abs(u[u != 0]).min(initial=1.0) < 1e-290:
        return
    ref = Contact2D(K1, 1.0, 1.0).simulate(v)
    got = Contact2D(K1 * kscale, 1.0, F).simulate(u)
    np.testing.assert_allclose(got / F, ref, rtol=0, atol=1e-9)


@settings(deadline=None, max_examples=150)
@given(le=st.lists(st.floats(-300.0, 307.5), min_size=2, max_size=8), sign=st.lists(st.booleans(), min_size=16, max_size=16),
       lF=st.floats(-100.0, 100.0), aniso=st.booleans(), path=st.booleans())
@pytest.mark.timeout(120)
def test_huge_increments_answer_or_raise(le, sign, lF, aniso, path):
    """Samples up to 1.8e308 apart: a finite answer with |f| <= mu n, or an error naming the input."""
    n = len(le)
    u = np.empty((n, 2))
    for i, x in enumerate(le):
        u[i, 0] = (-1) ** sign[2 * i] * 10.0 ** x
        u[i, 1] = (-1) ** sign[2 * i + 1] * 10.0 ** (x * 0.5)
    F = 10.0 ** lF
    c = Contact2D(KANI if aniso else 1.0, 1.0, F)
    u0 = u.copy()
    try:
        if path:
            r = c.simulate_path(u)
            f = r.f
            assert np.all(np.isfinite(r.energy)) and np.all(r.energy >= 0.0) and np.all(np.isfinite(r.w))
            assert np.all(np.diff(r.energy) >= 0.0)
        else:
            f = c.simulate(u)
    except FrictionInputError as exc:
        msg = str(exc)
        assert "`u`" in msg or "energy" in msg, msg
    else:
        _ok_forces(f, F)
    np.testing.assert_array_equal(u, u0)  # no state changed


# -------------------------------------------------------------------- small ones
BAD_STATES = [
    (ContactState(np.zeros(2), np.array([np.nan, 0.0]), 0.0), "`state.f`"),
    (ContactState(np.zeros(1), np.zeros(2), 0.0), "`state.u`"),
    (ContactState(np.array([0.0, np.inf]), np.zeros(2), 0.0), "`state.u`"),
    (ContactState(np.zeros(2), np.zeros(3), 0.0), "`state.f`"),
    (ContactState(np.zeros(2), np.zeros(2), math.nan), "`state.energy`"),
    (ContactState(np.zeros(2), np.zeros(2), -1.0), "`state.energy`"),
    (ContactState(np.zeros(2), np.array([1j, 0.0]), 0.0), "`state.f`"),
    (ContactState("ab", np.zeros(2), 0.0), "`state.u`"),
]


@pytest.mark.parametrize("state, name", BAD_STATES)
@pytest.mark.parametrize("k", [1.0, KANI])
def test_simulate_path_validates_state(state, name, k):
    """Issue: a NaN force gave NaN outputs, u of shape (1,) raised IndexError."""
    c = Contact2D(k, 0.5, 1.0)
    before = (c.k.copy(), c.mu, c.normal_load)
    with pytest.raises(FrictionInputError, match=name.replace(".", r"\.")):
        c.simulate_path([[0.0, 0.0], [1.0, 0.0]], state)
    assert np.array_equal(c.k, before[0]) and (c.mu, c.normal_load) == before[1:]


def test_valid_state_is_not_modified():
    c = Contact2D(1.0, 0.5, 1.0)
    st0 = ContactState(np.array([0.0, 0.0]), np.array([0.1, 0.0]), 0.25)
    copy = (st0.u.copy(), st0.f.copy(), st0.energy)
    r = c.simulate_path([[1.0, 0.0], [2.0, 0.5]], st0)
    assert np.array_equal(st0.u, copy[0]) and np.array_equal(st0.f, copy[1]) and st0.energy == copy[2]
    assert r.state.energy > 0.25


@pytest.mark.parametrize("value", [np.complex128(0.5 + 1.0j), np.complex64(0.5), 0.5 + 0j])
def test_complex_scalars_are_errors(value):
    """Issue: complex numpy scalars for mu, normal_load silently lost the imaginary part."""
    with pytest.raises(FrictionInputError, match="`mu`"):
        Contact2D(1.0, value, 1.0)
    with pytest.raises(FrictionInputError, match="`normal_load`"):
        Contact2D(1.0, 0.5, value)
    with pytest.raises(FrictionInputError, match="`mu`"):
        simulate_batch(1.0, [0.5, value], 1.0, np.zeros((2, 3, 2)))


@pytest.mark.parametrize("f0", [[0.1j, 0.0], np.array([0.1 + 0.0j, 0.0]), ["a", "b"]])
def test_complex_f0_is_an_error(f0):
    """Issue: complex f0 arrays raised TypeError instead of FrictionInputError."""
    c = Contact2D(1.0, 0.5, 1.0)
    for call in (lambda: c.simulate([[0, 0], [1, 0]], f0=f0), lambda: c.simulate_path([[0, 0], [1, 0]], f0=f0),
                 lambda: c.initial_state((0, 0), f0), lambda: simulate_batch(1.0, 0.5, 1.0, np.zeros((1, 2, 2)), f0)):
        with pytest.raises(FrictionInputError, match="`f0`"):
            call()


@pytest.mark.parametrize("nl", [[1j, 1.0], np.array([1.0 + 0j, 1.0]), [1e310, 1.0], [np.nan, 1.0], ["x", 1.0]])
def test_bad_normal_load_arrays_are_errors(nl):
    with pytest.raises(FrictionInputError, match="`normal_load"):
        Contact2D(1.0, 0.5, 1.0).simulate_path([[0, 0], [1, 0]], normal_load=nl)


def test_normal_load_out_of_range_for_the_stiffness():
    """mu * normal_load[i] must fit k like the constant load (the kernels' dimensionless range)."""
    with pytest.raises(FrictionInputError, match=r"normal_load\[i\]"):
        Contact2D(1e-10, 1.0, 1.0).simulate_path([[0, 0], [1, 0]], normal_load=[1.0, 1e295])


@pytest.mark.parametrize("k", [[[1j, 0], [0, 1]], np.array([1.0 + 0j]), [[1, 0], [0, "x"]]])
def test_complex_or_odd_stiffness_in_batch(k):
    with pytest.raises(FrictionInputError, match="`k"):
        simulate_batch(k, 0.5, 1.0, np.zeros((1, 2, 2)))


def test_batch_checks_its_output():
    """simulate_batch never returned non-finite forces silently: u overflow is reported."""
    u = np.array([[[0.0, 0.0], [1.7e308, 0.0], [-1.7e308, 0.0]]])
    with pytest.raises(FrictionInputError, match="`u`"):
        simulate_batch(1.0, 0.5, 1.0, u)
    with pytest.raises(FrictionInputError, match="`u`"):
        Contact2D(KANI, 0.5, 1.0).simulate(u[0])


def test_energy_overflow_is_reported():
    """mu n |du| above the float range: the energy cannot be represented, the force can."""
    c = Contact2D(1.0, 1.0, 1e200)
    u = np.array([[0.0, 0.0], [1e250, 0.0]])
    np.testing.assert_array_equal(c.simulate(u)[1], [1e200, 0.0])  # force-only: fine
    with pytest.raises(FrictionInputError, match="energy"):
        c.simulate_path(u)


def test_failed_calls_change_nothing():
    c = Contact2D(KANI, 0.5, 1.0)
    before = (c.k.copy(), c.mu, c.normal_load, c.substeps)
    u = np.array([[0.0, 0.0], [np.nan, 1.0]])
    u0 = u.copy()
    for call in (lambda: c.simulate(u), lambda: c.simulate_path(u), lambda: c.simulate(u, f0=[1.0, 0.0])):
        with pytest.raises(FrictionInputError):
            call()
    np.testing.assert_array_equal(u, u0)
    assert np.array_equal(c.k, before[0]) and (c.mu, c.normal_load, c.substeps) == before[1:]


def test_public_api_unchanged():
    assert "FrictionInputError" in contact.__all__ and issubclass(FrictionInputError, ValueError)
