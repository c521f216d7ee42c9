"""The fmpy co-simulation driver (oscillator.cosim) and ``frictionfmu cosim``.

Reference values: the library's direct time integration
(``oscillator.time_integrate``, central differences with the exact contact,
1024 steps per period, amplitude error about 1e-5): at 400 steps per period
the co-simulation's x amplitude must agree within 0.5 % (measured: below
0.12 % across 0.8-1.7 Hz for n = 1, 5 and 15 N, see docs/fmu.md).  The
periodicity tolerance 1e-4 bounds the transient's contribution to about
1e-4 relative.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from _support import timeint_reference as ref
from _support.fmu import fmus  # noqa: F401 (session fixture)
from oscillator import ModalSystem, TimeIntResult, time_integrate
from oscillator.cli import main
from oscillator.cosim import CosimResult, FMUPair, cosimulate, initial_contact_force

SYSTEM = ModalSystem.yang_menq()
REFERENCE = ref.load_reference(Path(__file__).parent / "data" / "reference_d77521b.json")


@pytest.fixture(scope="module")
def pair(fmus):
    with FMUPair(fmus["contact"], fmus["oscillator"]) as p:
        yield p


@pytest.mark.parametrize("name", sorted(ref.cosim_cases()))
def test_regression_against_pre_refactor(pair, name):
    """Every coupling (Gauss-Seidel, Jacobi, iterative; fixed period counts and converged runs,
    from rest and from an HB point) gives what the pre-refactor master computed (commit
    d77521b, tests/_support/timeint_reference.py) with the same FMUs: the master does no
    arithmetic of its own on the trajectory except the post-processing, so to round-off
    (``ref.RTOL`` = 1e-10 relative); sweep and period counts exactly."""
    ref.assert_matches(ref.cosim_summary(ref.run_cosim(name, pair)), REFERENCE["cosim_" + name])


@pytest.mark.parametrize("freq", [0.8, 1.1, 1.3, 1.45, 1.7])
def test_agrees_with_library_time_integration(pair, freq):
    ti = time_integrate(SYSTEM, 5.0, freq)
    r = cosimulate(5.0, freq, fmus=pair, steps_per_period=400, tol=1e-4)
    assert r.success, r.message
    assert abs(r.amp_x / ti.amp_x - 1.0) < 5e-3
    assert abs(r.amp_y / ti.amp_y - 1.0) < 5e-3
    assert abs(r.energy_per_cycle - ti.energy_per_cycle) <= 1e-2 * max(ti.energy_per_cycle, 1e-3)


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


def test_start_force_is_that_of_time_integration():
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


def test_hb_start_converges_like_time_integration(pair):
    """From an HB point the contact starts with the HB force (f0_x, f0_y), as time_integrate does.

    n = 20 N, 1.5 Hz (stick-slip).  With the contact relaxed at the start
    (before f0) the slip position kept an offset that decayed by 0.1 % per
    period: not periodic after 600 periods (residual 3.6e-5).  Reference:
    ``time_integrate`` from the same point with the same step (400 per period)
    and tolerance, measured 58 periods (cosim: 57); at its default 1024 steps
    and tol 1e-9, 95.  The bound 3x leaves room for the two schemes'
    different transients (Gauss-Seidel coupling, first-order hold, the
    oscillator's exact propagator) while any slow mode (hundreds of periods)
    fails it.  Amplitude: within 0.5 % of the 1024-step time integration as in
    ``test_agrees_with_library_time_integration`` (measured 1.1e-4).
    """
    from oscillator import hb_point

    hb = hb_point(SYSTEM, 20.0, 1.5)
    ti_same = time_integrate(SYSTEM, 20.0, 1.5, initial=hb, steps_per_period=400, tol=1e-6)
    ti = time_integrate(SYSTEM, 20.0, 1.5, initial=hb)
    assert ti_same.success and ti.success
    r = cosimulate(20.0, 1.5, fmus=pair, initial=hb, steps_per_period=400, tol=1e-6, max_periods=600)
    assert r.success, r.message
    assert r.cycles < 3 * ti_same.cycles and r.cycles < 3 * ti.cycles, (r.cycles, ti_same.cycles, ti.cycles)
    assert abs(r.amp_x / ti.amp_x - 1.0) < 5e-3
    assert abs(r.amp_y / ti.amp_y - 1.0) < 5e-3


def test_bad_arguments(pair):
    from contact import FrictionInputError

    with pytest.raises(FrictionInputError, match="normal_load"):
        cosimulate("stuck", 1.3, fmus=pair)
    with pytest.raises(FrictionInputError, match="freq_hz"):
        cosimulate(5.0, 0.0, fmus=pair)
    with pytest.raises(FrictionInputError, match="coupling"):
        cosimulate(5.0, 1.3, fmus=pair, coupling="magic")
    with pytest.raises(FrictionInputError, match="not found"):
        cosimulate(5.0, 1.3, contact_fmu="/nonexistent/FrictionContact2D.fmu")


def _cli(monkeypatch, capsys, argv):
    rc = main(argv)
    return rc, capsys.readouterr()


def test_cli_json(fmus, monkeypatch, capsys):
    rc, cap = _cli(monkeypatch, capsys, ["cosim", "--normal-load", "5", "--freq", "1.3", "--json",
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


def test_cli_errors(fmus, monkeypatch, capsys, tmp_path):
    rc, cap = _cli(monkeypatch, capsys, ["cosim", "--normal-load", "-1", "--freq", "1.3", "--json",
                                         "--contact-fmu", str(fmus["contact"]),
                                         "--oscillator-fmu", str(fmus["oscillator"])])
    assert rc == 2 and "normal_load" in json.loads(cap.out)["error"]
    rc, cap = _cli(monkeypatch, capsys, ["cosim", "--normal-load", "5", "--freq", "1.3", "--json",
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
    from contact import FrictionInputError

    for bad in ("Native", "c", 3, object()):
        with pytest.raises(FrictionInputError, match=r"`fmus` must be one of 'pythonfmu', 'native' or an FMUPair"):
            cosimulate(5.0, 1.3, fmus=bad)
