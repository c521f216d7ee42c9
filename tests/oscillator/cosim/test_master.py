"""The fmpy co-simulation driver (oscillator.cosim.cosimulate) with the 2D and the 3D FMU pair.

References (each test names its own):

* closed forms of the linear response: with ``n = 0`` (free) the contact carries no force and
  the steady state is the modal FRF ``q_hat = Q e^{i alpha} / (K - omega^2 M + i omega C)``,
  which the oscillator FMU's exact propagator reproduces to round-off; with a load the force
  never reaches (stuck) the contact is the spring ``k`` and
  ``q_hat = (K - omega^2 M + i omega C + Phi k Phi^T)^-1 Q e^{i alpha}``, reached up to the
  coupling's splitting error (Gauss-Seidel and the iterated trapezoid second order in ``h``,
  Jacobi first order).  These replace the pin of the pre-refactor output (commit d77521b):
  every coupling, fixed period counts and converged runs, from rest and from a balance point,
  each now against physics;
* the library's time integration, an independent integrator of the same model
  (``oscillator.time_integrate``: central differences with the exact contact, 1024 steps per
  period, amplitude error about 1e-5; 3D: ``oscillator.time_integrate_contacts``): at 400
  steps per period the 2D co-simulation's amplitudes agree within 0.5 % (measured: below
  0.12 % across 0.8-1.7 Hz for n = 1, 5 and 15 N, see docs/fmu.md); the 3D one (the example
  ``table1_3d.json``) within 1e-3 (measured 2e-5 in amp_x, 1e-4 in amp_y at 1 Hz; both are
  converged in the step there: co-simulation 400 -> 1600 steps per period changes amp_x by
  2e-5, time integration 1024 -> 4096 by 2e-5).  At 1 Hz with n0 = 1 N the contact is open
  about 46 % of the cycle.  The periodicity tolerance 1e-4 bounds the transient's contribution
  to about 1e-4 relative.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from _support.fmu import fmus  # noqa: F401 (session fixture)
from contact import FrictionInputError
from oscillator import ModalSystem, TimeIntResult, time_integrate, time_integrate_contacts
from oscillator.balance.multi import mhb_point
from oscillator.cli import main
from oscillator.cosim import CosimResult, FMUPair, cosimulate, initial_contact_force
from oscillator.cosim.master import cosimulate3d, initial_contact3d
from oscillator.model.examples import example_path
from oscillator.model.system import load_modal_model

pytest.importorskip("fmpy")

SYSTEM = ModalSystem.yang_menq()
SYS3 = load_modal_model(example_path("table1_3d.json"))
CT05 = SYS3.contacts[0].with_preload(0.5)
COUPLINGS = {"gauss-seidel": {}, "jacobi": {"coupling": "jacobi"}, "iterative": {"iterate": True}}


@pytest.fixture(scope="module")
def pair(fmus):  # noqa: F811
    with FMUPair(fmus["contact"], fmus["oscillator"]) as p:
        yield p


@pytest.fixture(scope="module")
def pair3d(fmus):  # noqa: F811
    with FMUPair(fmus["contact3d"], fmus["oscillator3d"], three_d=True) as p:
        yield p


@pytest.fixture(scope="module")
def point3d():
    return mhb_point(SYS3, [CT05], 1.1, harmonics=7, samples=256)


def _pairs(request, dim):
    return request.getfixturevalue("pair" if dim == 2 else "pair3d")


# ------------------------------------------------------------------ closed forms (the linear limits)
def linear_response(freq_hz: float, stuck: bool):
    """``(q_hat, u_hat)`` of Table 1 free (no contact) or stuck (the contact spring ``k``) [m]."""
    w = 2.0 * math.pi * freq_hz
    m, wr, z = SYSTEM.mass, SYSTEM.omega, SYSTEM.damping_ratio
    a = np.diag(m * wr ** 2 - w ** 2 * m + 2j * w * z * wr * m).astype(complex)
    phi = np.asarray(SYSTEM.mode_shape, dtype=float)
    if stuck:
        a = a + phi @ SYSTEM.contact_stiffness @ phi.T
    q = np.linalg.solve(a, SYSTEM.modal_force)
    return q, phi.T @ q


def _counts_of_the_scheme(r, coupling, nper):
    assert r.steps == r.cycles * nper
    if coupling == "iterative":
        assert r.coupling == "gauss-seidel-iterative" and r.iterations >= r.steps
    else:
        assert r.iterations == r.steps and r.max_iterations_used == 1


@pytest.mark.parametrize("coupling", sorted(COUPLINGS))
@pytest.mark.parametrize("freq", [0.9, 1.3])
def test_free_contact_gives_the_modal_frf(pair, coupling, freq):
    """``n = 0``: started on the closed-form orbit (its modal amplitudes as ``initial``), every
    coupling stays on it to round-off (measured 1.4e-14 relative at 200 steps per period; bound
    1e-12): the force is zero, so the oscillator FMU's exact propagator alone runs.  No friction
    work, excitation work = modal damping (measured 4e-14), periodic after ``min_periods``."""
    q, u = linear_response(freq, stuck=False)
    r = cosimulate(0.0, freq, fmus=pair, initial=q, steps_per_period=200, tol=1e-9, **COUPLINGS[coupling])
    assert r.success and r.cycles == 3, r.message
    assert abs(r.X - u[0]) <= 1e-12 * abs(u[0]) and abs(r.Y - u[1]) <= 1e-12 * abs(u[1])
    assert r.energy_per_cycle == 0.0 and np.all(r.slip == 0.0) and np.all(r.f == 0.0)
    assert r.work_in == pytest.approx(r.energy_damping, rel=1e-12)
    _counts_of_the_scheme(r, coupling, 200)


# coupling -> (periods, bound on the relative error of X and Y at 400 steps per period, the range of
# the error ratio 200 -> 400 steps per period: 4 for a second-order scheme, 2 for a first-order one).
# Measured at 0.9 Hz (x, y): Gauss-Seidel 9.1e-5, 1.8e-4 (ratio 4.0, 4.0); iterated 3.6e-5, 7.9e-5
# (4.0, 4.0); Jacobi 1.4e-2, 3.3e-2 (2.0, 2.6).
STUCK = {"gauss-seidel": (20, 3e-4, (3.0, 5.0)), "iterative": (10, 2e-4, (3.0, 5.0)),
         "jacobi": (10, 5e-2, (1.5, 3.0))}


@pytest.mark.parametrize("coupling", sorted(COUPLINGS))
def test_stuck_contact_gives_the_spring_frf_to_the_order_of_the_coupling(pair, coupling):
    """``n = 1e4`` N (the slip limit 5e3 N, 1e4 times the largest spring force): the contact is the
    spring ``k``; started on the closed-form orbit, a fixed number of periods at 200 and 400 steps
    per period (0.9 Hz) stays within the coupling's splitting error of it (``STUCK``), with the
    error falling as the scheme's order, no slip (no friction work), and for the second-order
    schemes the energy balance of a periodic linear state (measured 5.5e-4 at 200 steps; the
    first-order Jacobi's one-step lag is off by 46 % at 400 and is not checked)."""
    periods, bound, (lo, hi) = STUCK[coupling]
    q, u = linear_response(0.9, stuck=True)
    err = []
    for nper in (200, 400):
        r = cosimulate(1e4, 0.9, fmus=pair, initial=q, steps_per_period=nper, min_periods=periods,
                       max_periods=periods, **COUPLINGS[coupling])
        err.append(np.array([abs(r.X - u[0]) / abs(u[0]), abs(r.Y - u[1]) / abs(u[1])]))
        assert r.cycles == periods and r.energy_per_cycle == 0.0 and np.all(r.slip == 0.0)
        if coupling != "jacobi":
            assert r.work_in == pytest.approx(r.energy_damping, rel=2e-3)
        _counts_of_the_scheme(r, coupling, nper)
    assert np.all(err[1] < bound), err
    assert np.all((lo < err[0] / err[1]) & (err[0] / err[1] < hi)), err


@pytest.mark.parametrize("coupling", sorted(COUPLINGS))
def test_fixed_period_runs_stop_at_their_count(pair, coupling):
    """``min_periods = max_periods``: exactly that many periods (stick-slip at n = 5 N, 1.3 Hz, from
    rest: not yet periodic after 8), the step and sweep counts of the scheme, and the transient
    the library's time integration computes for the same 8 periods from rest (its 1024 steps per
    period against 200 here: the co-simulation's step error; measured on (amp_x, amp_y):
    Gauss-Seidel 4.9e-4, 1.1e-3, iterated 2.7e-4, 4.8e-4, bound 3e-3; the first-order Jacobi
    6.2e-4, 7.7e-2, bound 0.2)."""
    r = cosimulate(5.0, 1.3, fmus=pair, steps_per_period=200, min_periods=8, max_periods=8,
                   **COUPLINGS[coupling])
    ti = time_integrate(SYSTEM, 5.0, 1.3, min_periods=8, max_periods=8)
    assert (r.cycles, r.steps, r.success) == (8, 1600, False) and len(r.residual_history) == 8
    if coupling == "iterative":
        assert r.iterations > r.steps and r.max_iterations_used >= 2      # rollbacks happened
    else:
        assert r.iterations == r.steps and r.max_iterations_used == 1
    tol = 0.2 if coupling == "jacobi" else 3e-3
    assert abs(r.amp_x / ti.amp_x - 1.0) < tol and abs(r.amp_y / ti.amp_y - 1.0) < tol


# ------------------------------------------------------------------ against time integration (2D and 3D)
@pytest.mark.parametrize("dim, freq", [(2, 0.8), (2, 1.1), (2, 1.3), (2, 1.45), (2, 1.7), (3, 1.0)])
def test_agrees_with_library_time_integration(request, dim, freq):
    """2D (n = 5 N) and 3D (table1_3d.json, n0 = 1 N, the contact opening): Gauss-Seidel at 400
    steps per period against the library's time integration (module docstring).  The first-order
    Jacobi scheme is 4.7 % off in amp_y in 3D at 400 steps per period (measured) and is checked
    against libcosim in tests/fmu/test_ssp3d.py."""
    if dim == 2:
        r = cosimulate(5.0, freq, fmus=_pairs(request, 2), steps_per_period=400, tol=1e-4)
        ti = time_integrate(SYSTEM, 5.0, freq)
        rel, erel = 5e-3, 1e-2
        assert r.z is None and r.n0 is None and r.open_fraction is None and "amp_z" not in r.to_dict()
    else:
        r = cosimulate3d(freq, system=SYS3, fmus=_pairs(request, 3), steps_per_period=400, tol=1e-7,
                         max_periods=400)
        ti = time_integrate_contacts(SYS3, None, freq, steps_per_period=1024, tol=1e-9)
        rel, erel = 1e-3, None
        assert 0.3 < r.open_fraction < 0.6 and r.coupling == "gauss-seidel"
        # the friction limit: |f_t| <= mu n at every node (mu = 0.5)
        assert (abs(r.f[:, :2]).max(axis=0) <= 0.5 * r.f[:, 2].max() * (1 + 1e-12)).all()
        assert r.f.shape == (400, 3) and r.z.shape == r.x.shape == (400,) and r.n0 == 1.0
        assert r.to_dict()["contact"] == "3d" and r.amp_z == abs(r.Z)
        # the periodic state's energy balance, also in 3D (the normal spring does no work over a
        # period): excitation = modal damping + friction, measured 5.3e-5, O(h^2)
        assert r.work_in == pytest.approx(r.energy_damping + r.energy_per_cycle, rel=1e-3)
    assert r.success and ti.success, r.message
    assert abs(r.amp_x / ti.amp_x - 1.0) < rel
    assert abs(r.amp_y / ti.amp_y - 1.0) < rel
    if erel is not None:
        assert abs(r.energy_per_cycle - ti.energy_per_cycle) <= erel * max(ti.energy_per_cycle, 1e-3)


def test_result_mirrors_time_integration_fields(pair):
    r = cosimulate(1.0, 1.3, fmus=pair, steps_per_period=200, tol=1e-4)
    assert isinstance(r, CosimResult) and isinstance(r, TimeIntResult)
    ti = time_integrate(SYSTEM, 1.0, 1.3, steps_per_period=200, tol=1e-4)
    assert set(ti.to_dict()) <= set(r.to_dict())
    assert r.x.shape == ti.x.shape and r.f.shape == ti.f.shape and r.q.shape == ti.q.shape
    assert r.steps == r.cycles * 200 and r.step_size == pytest.approx(1 / (1.3 * 200))
    # energy balance of the periodic state: excitation work = damping + friction (O(h^2))
    assert r.work_in == pytest.approx(r.energy_damping + r.energy_per_cycle, rel=2e-3)
    # q recovered from (x, y) reproduces the contact motion
    assert np.allclose(r.q @ SYSTEM.mode_shape[:, 0], r.x, rtol=0, atol=1e-12)


def test_iterative_coupling_with_rollback(pair):
    ti = time_integrate(SYSTEM, 5.0, 1.3)
    r = cosimulate(5.0, 1.3, fmus=pair, steps_per_period=400, tol=1e-4, iterate=True)
    assert r.success and r.coupling == "gauss-seidel-iterative"
    assert r.max_iterations_used >= 2 and r.iterations > r.steps    # rollbacks happened
    assert abs(r.amp_x / ti.amp_x - 1.0) < 5e-3


def test_jacobi_is_first_order(pair):
    """Jacobi (libcosim's scheme) sees the force one step late: O(h), error halves with h."""
    ti = time_integrate(SYSTEM, 5.0, 1.3)
    e = []
    for n in (200, 400):
        r = cosimulate(5.0, 1.3, fmus=pair, steps_per_period=n, tol=1e-4, coupling="jacobi")
        e.append(r.amp_x / ti.amp_x - 1.0)
    assert 1.5 < e[0] / e[1] < 3.0         # first order: 2 (measured 2.35, transients included)
    assert abs(e[1]) < 1e-2


# ------------------------------------------------------------------ the start on a balance point (2D and 3D)
def _check_start_2d():
    """The contact's start force from an HB point / complex amplitudes (cosim's f0_x, f0_y).

    Reference: an independent restatement of ``time_integrate``'s start
    (``oscillator.timeint.initial_state``: state at ``t = -h``, force clipped to the
    slip disk) followed by the exact contact response to ``u(-h) -> u(0)``
    (``Contact2D.simulate``, the force-only kernel: 1e-13).
    """
    from contact import Contact2D
    from oscillator import hb_point
    from oscillator.model import resolve_contact

    n, fr, nper = 20.0, 1.5, 400
    w, h = 2 * np.pi * fr, 1.0 / (fr * nper)
    spec = resolve_contact(SYSTEM, n)
    F = spec.slip_limit
    c = Contact2D(SYSTEM.contact_stiffness, SYSTEM.mu, n)
    phi = SYSTEM.mode_shape
    hb = hb_point(SYSTEM, n, fr)
    for qh, fh in ((hb.modal_amplitudes, hb.contact_force), (1e-3 * hb.modal_amplitudes, None),
                   (10.0 * hb.modal_amplitudes, None)):
        um = phi.T @ (qh * np.exp(-1j * w * h)).real
        u0 = phi.T @ qh.real
        fm = SYSTEM.contact_stiffness @ um if fh is None else (fh * np.exp(-1j * w * h)).real
        fm = fm * min(1.0, F / np.hypot(*fm))
        ref = c.simulate(np.array([um, u0]), f0=fm)[1]
        init = qh if fh is None else hb
        got = initial_contact_force(SYSTEM, spec, init, w, h)
        assert np.allclose(got, ref, rtol=1e-13, atol=1e-13 * F)
    # small amplitudes, no force: stuck around w = 0, i.e. k u(0); large: clipped, in the disk
    assert np.allclose(initial_contact_force(SYSTEM, spec, 1e-3 * hb.modal_amplitudes, w, h),
                       SYSTEM.contact_stiffness @ (phi.T @ (1e-3 * hb.modal_amplitudes).real),
                       rtol=1e-12, atol=0)
    big = 10.0 * hb.modal_amplitudes
    assert np.hypot(*(SYSTEM.contact_stiffness @ (phi.T @ (big * np.exp(-1j * w * h)).real))) > 2 * F
    assert np.hypot(*initial_contact_force(SYSTEM, spec, big, w, h)) <= F * (1 + 1e-14)
    assert np.array_equal(initial_contact_force(SYSTEM, spec, None, w, h), [0.0, 0.0])


def _check_start_3d(point):
    """The 3D start from an MHB point: its own harmonic series at ``t = 0`` (the derivative by
    central differences, error O(h^2) = 3e-5 relative at 400 steps per period) and a start force
    inside the slip limit ``mu max(0, n0 + kn u_z)``; zeros at rest."""
    omega, h = 2 * math.pi * 1.1, 1 / (1.1 * 400)
    q0, qd0, f0 = initial_contact3d(SYS3, CT05, point, omega, h)
    qh = point.modal_harmonics
    hs = np.arange(qh.shape[0])[:, None]

    def q(t):
        return np.real(np.sum(qh * np.exp(1j * hs * omega * t), axis=0))

    assert np.allclose(q0, q(0.0), rtol=0, atol=1e-12)
    assert np.allclose(qd0, (q(h) - q(-h)) / (2 * h), rtol=1e-4, atol=1e-4 * np.abs(qd0).max())
    uz = float(q0 @ np.asarray(CT05.mode_shape)[:, 2])
    assert math.hypot(*f0) <= CT05.mu * max(0.0, CT05.n0 + CT05.kn * uz) * (1 + 1e-12)
    for rest in (None, "rest"):
        z = initial_contact3d(SYS3, CT05, rest, omega, h)
        assert all(np.array_equal(v, np.zeros_like(v)) for v in z)


@pytest.mark.parametrize("dim", [2, 3])
def test_start_state_is_that_of_time_integration(request, dim):
    if dim == 2:
        _check_start_2d()
    else:
        _check_start_3d(request.getfixturevalue("point3d"))


@pytest.mark.parametrize("dim", [2, 3])
def test_balance_start_converges_sooner(request, dim):
    """2D: from an HB point the contact starts with the HB force (f0_x, f0_y), as time_integrate
    does.  n = 20 N, 1.5 Hz (stick-slip).  With the contact relaxed at the start (before f0) the
    slip position kept an offset that decayed by 0.1 % per period: not periodic after 600 periods
    (residual 3.6e-5).  Reference: ``time_integrate`` from the same point with the same step (400
    per period) and tolerance, measured 58 periods (cosim: 57); at its default 1024 steps and tol
    1e-9, 95.  The bound 3x leaves room for the two schemes' different transients (Gauss-Seidel
    coupling, first-order hold, the oscillator's exact propagator) while any slow mode (hundreds
    of periods) fails it.  Amplitude: within 0.5 % of the 1024-step time integration as in
    ``test_agrees_with_library_time_integration`` (measured 1.1e-4).

    3D: the same co-simulation from rest is the reference (the periodic state does not depend on
    the start where it is unique: measured equal to 2e-6 at n0 = 0.5 N, 1.1 Hz, contact open 43 %
    of the cycle, after 17 periods from the MHB point against 50 from rest).
    """
    if dim == 2:
        from oscillator import hb_point

        hb = hb_point(SYSTEM, 20.0, 1.5)
        ti_same = time_integrate(SYSTEM, 20.0, 1.5, initial=hb, steps_per_period=400, tol=1e-6)
        ti = time_integrate(SYSTEM, 20.0, 1.5, initial=hb)
        assert ti_same.success and ti.success
        r = cosimulate(20.0, 1.5, fmus=_pairs(request, 2), initial=hb, steps_per_period=400, tol=1e-6,
                       max_periods=600)
        assert r.success, r.message
        assert r.cycles < 3 * ti_same.cycles and r.cycles < 3 * ti.cycles, (r.cycles, ti_same.cycles, ti.cycles)
        assert abs(r.amp_x / ti.amp_x - 1.0) < 5e-3
        assert abs(r.amp_y / ti.amp_y - 1.0) < 5e-3
    else:
        kw = dict(system=SYS3, contact=[CT05], fmus=_pairs(request, 3))
        a = cosimulate3d(1.1, initial=request.getfixturevalue("point3d"), **kw)
        b = cosimulate3d(1.1, **kw)
        assert a.success and b.success and a.cycles < b.cycles / 2
        assert abs(a.amp_x / b.amp_x - 1.0) < 1e-5 and abs(a.amp_y / b.amp_y - 1.0) < 1e-5
        assert a.open_fraction == pytest.approx(b.open_fraction, abs=1 / 400) and 0.4 < a.open_fraction < 0.47


# ------------------------------------------------------------------ refused input (2D and 3D)
@pytest.mark.parametrize("call, match", [
    (lambda p: cosimulate("stuck", 1.3, fmus=p), "normal_load"),
    (lambda p: cosimulate(5.0, 0.0, fmus=p), "freq_hz"),
    (lambda p: cosimulate(5.0, 1.3, fmus=p, coupling="magic"), "coupling"),
    (lambda p: cosimulate(5.0, 1.3, contact_fmu="/nonexistent/FrictionContact2D.fmu"), "not found"),
    (lambda p: cosimulate3d(1.0, system=ModalSystem.yang_menq(), contact=5.0, fmus=p), "one 3D contact"),
    (lambda p: cosimulate3d(1.1, system=SYS3, contact=[CT05], contact_fmu="x.fmu", oscillator_fmu="y.fmu",
                            initial=np.zeros(2)), "`initial` must be None, 'rest' or an MHB point"),
    (lambda p: cosimulate3d(1.1, system=SYS3, fmus=p), "`fmus` is the 2D pair, but the contact is 3D"),
], ids=["stuck", "freq", "coupling", "not-found", "3d-of-2d-system", "3d-initial", "3d-with-2d-pair"])
def test_bad_arguments(pair, call, match):
    with pytest.raises(FrictionInputError, match=match):
        call(pair)


def _cli(capsys, argv):
    rc = main(argv)
    return rc, capsys.readouterr()


def test_cli_json(fmus, capsys):  # noqa: F811
    rc, cap = _cli(capsys, ["cosim", "--normal-load", "5", "--freq", "1.3", "--json",
                            "--tol", "1e-4", "--contact-fmu", str(fmus["contact"]),
                            "--oscillator-fmu", str(fmus["oscillator"])])
    assert rc == 0, cap.err
    lines = cap.out.strip().splitlines()
    assert len(lines) == 1
    d = json.loads(lines[0])
    for key in ("amp_x", "amp_y", "aspect_ratio", "steps", "step_size", "success", "cycles"):
        assert key in d
    assert d["step_size"] == pytest.approx(1 / (1.3 * 400))
    assert d["amp_x"] == pytest.approx(time_integrate(SYSTEM, 5.0, 1.3).amp_x, rel=5e-3)


def test_cli_errors(fmus, capsys, tmp_path):  # noqa: F811
    rc, cap = _cli(capsys, ["cosim", "--normal-load", "-1", "--freq", "1.3", "--json",
                            "--contact-fmu", str(fmus["contact"]),
                            "--oscillator-fmu", str(fmus["oscillator"])])
    assert rc == 2 and "normal_load" in json.loads(cap.out)["error"]
    rc, cap = _cli(capsys, ["cosim", "--normal-load", "5", "--freq", "1.3", "--json",
                            "--contact-fmu", str(tmp_path / "missing.fmu"),
                            "--oscillator-fmu", str(fmus["oscillator"])])
    assert rc == 2 and "frictionfmu build-fmu" in json.loads(cap.out)["error"]


# ------------------------------------------------------------------ the native FMUs
from _support.native import native_dist, native_fmus  # noqa: E402, F401 (session fixtures)


@pytest.mark.parametrize("coupling", ["jacobi", "gauss-seidel"])
def test_native_equals_pythonfmu(native_dist, monkeypatch, coupling):  # noqa: F811
    """``fmus="native"`` (dist/native/) gives the results of ``fmus="pythonfmu"`` (dist/): the same
    kernels run in both builds, so every recorded value agrees to round-off (1e-9 relative to the
    largest magnitude of each output over the period; measured about 1e-13), the period and step
    counts exactly."""
    monkeypatch.setenv("FRICTIONFMU_DIST", str(native_dist))
    kw = dict(coupling=coupling, tol=1e-6, max_periods=400)
    nat = cosimulate(5.0, 1.3, fmus="native", **kw)
    py = cosimulate(5.0, 1.3, fmus="pythonfmu", **kw)
    assert (nat.fmu_build, py.fmu_build) == ("native", "pythonfmu")
    assert nat.to_dict()["fmu_build"] == "native" and py.to_dict()["fmu_build"] == "pythonfmu"
    assert nat.success and py.success
    assert (nat.cycles, nat.steps) == (py.cycles, py.steps)
    dn, dp = nat.to_dict(), py.to_dict()
    for name in ("amp_x", "amp_y", "a", "b", "energy_per_cycle", "work_in", "energy_damping"):
        assert abs(dn[name] - dp[name]) <= 1e-9 * abs(dp[name]), name
    for name in ("phase_x_deg", "phase_y_deg"):          # [deg]: relative to a full turn
        assert abs(dn[name] - dp[name]) <= 1e-9 * 360.0, name
    for name in ("x", "y", "f", "slip", "q", "state"):
        a, b = np.asarray(getattr(nat, name)), np.asarray(getattr(py, name))
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), name


def test_fmus_argument_errors():
    for bad in ("Native", "c", 3, object()):
        with pytest.raises(FrictionInputError, match=r"`fmus` must be one of 'pythonfmu', 'native' or an FMUPair"):
            cosimulate(5.0, 1.3, fmus=bad)
