"""Tests of oscillator.timeint.single: the direct time integrator (the arbiter)."""

import math

import numpy as np
import pytest

from contact import Contact2D, FrictionInputError
from contact._law_kernels import segment_iso
from oscillator import ContactSpec, ModalContact, ModalSystem, STUCK, time_integrate, time_integrate_contacts
from oscillator.timeint import timeint_coefficients

KANI = np.array([[20.0, 3.0], [3.0, 12.0]])


@pytest.fixture(scope="module")
def sys1():
    return ModalSystem.yang_menq()


# Central differences shift a natural frequency by (w h)^2 / 24 (relative); at
# resonance the amplitude moves by that over 2 zeta.  With 1024 steps per
# period (w h <= 2 pi / 1024 * 1.5) this is <= 1.5e-4: tolerance 2e-4.
@pytest.mark.parametrize("load,freq", [(0.0, 0.9), (0.0, 1.3), (STUCK, 1.35), (STUCK, 1.49), (STUCK, 1.0)])
def test_linear_limits_vs_closed_form(sys1, load, freq):
    r = time_integrate(sys1, load, freq)
    ref = sys1.free_response(freq) if load == 0.0 else sys1.stuck_response(freq)
    assert r.success, r.message
    assert r.amp_x == pytest.approx(abs(ref[0]), rel=2e-4)
    assert r.amp_y == pytest.approx(abs(ref[1]), rel=2e-4)
    # phase of the fundamental (same convention as the FRF: x = Re(X e^{iwt}))
    assert abs(np.angle(r.X / ref[0])) < 2e-3
    # linear: no friction dissipation; p2p/2 equals the fundamental
    assert r.energy_per_cycle == 0.0
    assert r.amp_x_p2p == pytest.approx(r.amp_x, rel=1e-4)


@pytest.mark.parametrize("load,freq", [(5.0, 1.3), (1.0, 0.95), (STUCK, 1.35)])
def test_second_order_convergence(sys1, load, freq):
    """Observed order of the amplitude error ~2 (reference: 8192 steps per period)."""
    ref = time_integrate(sys1, load, freq, steps_per_period=8192, tol=1e-11).amp_x
    err = [abs(time_integrate(sys1, load, freq, steps_per_period=n, tol=1e-11).amp_x - ref) / ref
           for n in (64, 128, 256)]
    order = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all(order > 1.6) and np.all(order < 2.6), (err, order)
    assert err[-1] < 5e-4


@pytest.mark.parametrize("load,freq", [(5.0, 1.3), (1.0, 0.95), (20.0, 1.5), (0.5, 1.1)])
def test_energy_balance(sys1, load, freq):
    """Periodic state: excitation work = modal damping + friction dissipation (O(h^2))."""
    r = time_integrate(sys1, load, freq)
    assert r.success
    assert r.energy_per_cycle > 0
    assert r.work_in == pytest.approx(r.energy_damping + r.energy_per_cycle, rel=1e-5)
    # friction dissipation = F * slip over the period
    assert r.energy_per_cycle == pytest.approx(0.5 * load * r.slip[-1], rel=1e-12)


def test_periodicity_and_continuation(sys1):
    r = time_integrate(sys1, 5.0, 1.3, tol=1e-10)
    assert r.success and r.periodicity_residual < 1e-10 and r.residual_estimate < 1e-10
    assert r.cycles == len(r.residual_history) and r.steps == r.cycles * 1024
    # continuing from the periodic state: periodic at once, same amplitude
    r2 = time_integrate(sys1, 5.0, 1.3, tol=1e-10, initial=r)
    assert r2.cycles <= 5
    assert r2.amp_x == pytest.approx(r.amp_x, rel=1e-8)
    # a too-small budget is reported, not hidden
    r3 = time_integrate(sys1, 5.0, 1.3, max_periods=4)
    assert not r3.success and "not periodic" in r3.message


def test_trajectory_and_force_consistency(sys1):
    r = time_integrate(sys1, 5.0, 1.3)
    n = len(r.t)
    assert r.q.shape == (n, 2) and r.f.shape == (n, 2)
    np.testing.assert_allclose(r.x, r.q @ sys1.mode_shape[:, 0])
    # the force stays in the slip disk; it slips (|f| = mu n) part of the time
    fn = np.hypot(r.f[:, 0], r.f[:, 1])
    assert fn.max() <= 2.5 * (1 + 1e-12)
    assert np.any(fn > 2.5 * (1 - 1e-9)) and np.any(fn < 2.5 * (1 - 1e-3))
    # the recorded force is the exact contact law along the recorded path
    # (independent re-run of the segment kernel)
    fx, fy = r.f[0]
    for j in range(1, n):
        du = np.array([r.x[j] - r.x[j - 1], r.y[j] - r.y[j - 1]])
        fx, fy, _ = segment_iso(fx, fy, du[0], du[1], 20.0, 2.5)
    np.testing.assert_allclose([fx, fy], r.f[-1], atol=1e-12)


def test_no_contact_matches_zero_friction(sys1):
    # mu = 0 contact == n = 0 (no force at all)
    c = Contact2D(20.0, 0.0, 5.0)
    r1 = time_integrate(sys1, c, 1.1)
    r0 = time_integrate(sys1, 0.0, 1.1)
    assert r1.amp_x == pytest.approx(r0.amp_x, rel=1e-12)


def test_anisotropic_stuck_contact(sys1):
    """Stick is exact for any k: TI of the stuck limit with an anisotropic k vs closed form."""
    k = np.array([[20.0, 3.0], [3.0, 12.0]])
    spec = ContactSpec(k, 0.5, math.inf)
    r = time_integrate(sys1, spec, 1.3)
    ref = sys1.stuck_response(1.3, k=k)
    assert r.amp_x == pytest.approx(abs(ref[0]), rel=2e-4)
    # and an anisotropic sliding contact runs (return mapping, first order in slip)
    r2 = time_integrate(sys1, ContactSpec(k, 0.5, 5.0), 1.3)
    assert r2.success and r2.energy_per_cycle > 0


def test_start_from_modal_amplitudes(sys1):
    q = sys1.stuck_modal_response(1.35)
    r = time_integrate(sys1, STUCK, 1.35, initial=q)
    r0 = time_integrate(sys1, STUCK, 1.35)
    # started O(h^2) away from the discrete periodic state: fewer periods than from rest
    assert r.success and r.cycles < 0.7 * r0.cycles
    assert r.amp_x == pytest.approx(r0.amp_x, rel=1e-8)


def test_coefficients():
    s = ModalSystem.yang_menq()
    A, B, C, ch, h = timeint_coefficients(s, 1.0, 100)
    assert h == pytest.approx(0.01)
    w = 2 * np.pi * 0.9
    assert A[0] == pytest.approx((2 - (w * h) ** 2) / (1 + 0.02 * w * h))


@pytest.mark.parametrize("kwargs,match", [
    (dict(freq_hz=0.0), "`freq_hz` must be > 0"),
    (dict(freq_hz=float("nan")), "`freq_hz` must be finite"),
    (dict(steps_per_period=4), "`steps_per_period` must be an integer >= 8"),
    (dict(steps_per_period=10.5), "`steps_per_period` must be an integer"),
    (dict(freq_hz=0.01, steps_per_period=16), "`steps_per_period` must be >="),
    (dict(tol=-1.0), "`tol` must be > 0"),
    (dict(max_periods=1), "`max_periods` must be an integer"),
    (dict(contact=-2.0), "`normal_load` must be >= 0"),
    (dict(initial=np.zeros(3)), "`initial` must be"),
])
def test_bad_input(sys1, kwargs, match):
    args = dict(contact=5.0, freq_hz=1.3)
    args.update(kwargs)
    contact = args.pop("contact")
    freq = args.pop("freq_hz")
    with pytest.raises(FrictionInputError, match=match):
        time_integrate(sys1, contact, freq, **args)


def test_bad_system():
    with pytest.raises(FrictionInputError, match="ModalSystem"):
        time_integrate("not a system", 5.0, 1.0)


def discrete_stuck_response(system, Phi, K, freq, nper):
    """Contact displacement amplitudes ``Phi^T Z`` of the exact periodic solution of the
    central-difference recursion with linear (stuck) contacts: ``q[n] = Re(Z e^{i w t_n})`` in
    ``q[n+1] = A q[n] - B q[n-1] + C (Re(Q e^{i w t_n}) - Phi K Phi^T q[n])`` gives
    ``(diag((z - A + B / z) / C) + Phi K Phi^T) Z = Q`` with ``z = e^{i w h}``."""
    A, B, C, _, h = timeint_coefficients(system, freq, nper)
    z = np.exp(2j * np.pi * freq * h)
    Z = np.linalg.solve(np.diag((z - A + B / z) / C) + Phi @ K @ Phi.T, system.modal_force)
    return Phi.T @ Z


def _two_stuck_contacts(s):
    """Two stuck contacts (anisotropic k at the system's contact, a second one at its own directions)."""
    c2 = ModalContact(np.array([[0.5, 0.2], [0.3, -0.6]]), 15.0, 0.4, "stuck", name="tip")
    return [ModalContact(s.mode_shape, KANI, 0.5, "stuck", substeps=4), c2]


@pytest.mark.parametrize("case,freq,nper", [("stuck", 1.35, 128), ("aniso stuck", 1.3, 512),
                                            ("two stuck contacts", 1.1, 512)])
def test_stuck_is_the_discrete_closed_form(sys1, case, freq, nper):
    """Stuck contacts make the scheme linear: its periodic state is the closed form of the
    recursion (:func:`discrete_stuck_response`, exact, not O(h^2) from the continuous
    response, which is 7e-3 away at 128 steps).  Run until periodic to 1e-12: the fundamental
    of the last period (and every node of it) agrees to 1e-8 relative (measured 5e-13 .. 2e-11;
    the residual criterion leaves about tol / (1 - rho)), the force is ``k u`` at every node
    to 1e-12 of its size (measured <= 1e-14: the stick update accumulates ``k du``).  One contact
    (``time_integrate``, isotropic and anisotropic ``k``) and two contacts
    (``time_integrate_contacts``)."""
    if case == "two stuck contacts":
        cts = _two_stuck_contacts(sys1)
        r = time_integrate_contacts(sys1, cts, freq, steps_per_period=nper, tol=1e-12)
        Phi = np.column_stack([c.mode_shape for c in cts])
        K = np.zeros((4, 4))
        K[:2, :2], K[2:, 2:] = KANI, cts[1].k
        u, f = r.u, r.f.reshape(nper, 4)
    else:
        k = KANI if case == "aniso stuck" else sys1.contact_stiffness
        r = time_integrate(sys1, STUCK if case == "stuck" else ContactSpec(KANI, 0.5, math.inf), freq,
                           steps_per_period=nper, tol=1e-12)
        Phi, K = sys1.mode_shape, k
        u, f = np.column_stack([r.x, r.y]), r.f
    assert r.success
    U = discrete_stuck_response(sys1, Phi, K, freq, nper)
    assert r.X == pytest.approx(U[0], rel=1e-8)
    assert r.Y == pytest.approx(U[1], rel=1e-8)
    w = 2 * np.pi * freq
    np.testing.assert_allclose(u, np.real(U[None, :] * np.exp(1j * w * r.t)[:, None]), rtol=0,
                               atol=1e-8 * np.abs(U).max())
    np.testing.assert_allclose(f, u @ K, rtol=0, atol=1e-12 * np.abs(f).max())


@pytest.mark.parametrize("contact,freq,nper", [(0.5, 1.1, 256), (ContactSpec(KANI, 0.5, 5.0), 1.3, 512)])
def test_fixed_periods_continue_exactly(sys1, contact, freq, nper):
    """The state is complete: 15 periods, then 15 more from its state, are the 30 periods of one
    run bit for bit (the state, the last period's trajectory, force, slip and energies), in
    gross slip and with an anisotropic k (return mapping)."""
    kw = dict(steps_per_period=nper, min_periods=15, max_periods=15)
    a = time_integrate(sys1, contact, freq, **kw)
    b = time_integrate(sys1, contact, freq, initial=a, **kw)
    c = time_integrate(sys1, contact, freq, steps_per_period=nper, min_periods=30, max_periods=30)
    for name in ("state", "q", "x", "y", "f"):
        np.testing.assert_array_equal(getattr(b, name), getattr(c, name), err_msg=name)
    assert (b.energy_per_cycle, b.work_in, b.energy_damping) == (c.energy_per_cycle, c.work_in, c.energy_damping)
    assert b.slip[-1] == c.slip[-1] and b.X == c.X


def test_start_from_harmonic_balance(sys1):
    """From the single-term harmonic balance point the integration reaches the periodic motion
    it reaches from rest, in fewer periods: the fundamentals agree to 1e-6 (measured 3e-9 at the
    periodicity tolerance 1e-9).  (The whole state is not compared: a stuck contact keeps the
    offset of its force from the start, measured 7e-7 of the state's size.)"""
    from oscillator import hb_point

    kw = dict(steps_per_period=400, tol=1e-9)
    r_hb = time_integrate(sys1, 20.0, 1.5, initial=hb_point(sys1, 20.0, 1.5), **kw)
    r0 = time_integrate(sys1, 20.0, 1.5, **kw)
    assert r_hb.success and r0.success and r_hb.cycles < r0.cycles
    assert r_hb.X == pytest.approx(r0.X, rel=1e-6)
    assert r_hb.Y == pytest.approx(r0.Y, rel=1e-6)
