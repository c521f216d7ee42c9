"""Exact discretization of the modal equations (oscillator/model/discretize.py) and ModalOscillator2DOF.fmu.

Reference values: ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12) of the
modal equations of Section 5.1 with the same piecewise-linear force, and the
closed-form steady-state response ``ModalSystem.free_response`` (receptance).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from oscillator import ModalSystem
from oscillator.model.discretize import ModalPropagator, discretize, modal_state_space

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402
from _support.fmu import fmus, open_oscillator  # noqa: F401 (fmus: session fixture)

SYSTEM = ModalSystem.yang_menq()


def _rhs(system, omega, force):
    m, w, z = system.mass, system.omega, system.damping_ratio
    phi = system.mode_shape
    Q = system.modal_force
    n = system.n_modes

    def f(t, y):
        q, qd = y[:n], y[n:]
        ex = np.real(Q * np.exp(1j * omega * t))
        fb = force(t)
        qdd = (ex + phi @ fb) / m - 2 * z * w * qd - w * w * q
        return np.concatenate([qd, qdd])
    return f


@pytest.mark.parametrize("h", [1e-3, 0.05, 0.7])
def test_one_step_matches_ode_solution(h):
    """One exact step with a force ramp = solve_ivp of the ODE (relative 1e-9)."""
    f_hz = 1.3
    prop = ModalPropagator.from_system(SYSTEM, f_hz)
    z0 = np.array([0.01, -0.02, 0.3, 0.1])
    t0 = 0.37
    f0, s = np.array([0.4, -0.7]), np.array([2.0, 1.5])
    z1 = prop.step(z0, t0, h, f0, s)
    sol = solve_ivp(_rhs(SYSTEM, 2 * math.pi * f_hz, lambda t: f0 + (t - t0) * s), (t0, t0 + h), z0,
                    method="DOP853", rtol=1e-12, atol=1e-15)
    ref = sol.y[:, -1]
    assert np.max(np.abs(z1 - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_ramp_is_exact_for_any_step_split():
    """A linear force over [0, T]: one step, or 37 steps with the same ramp, agree to round-off."""
    prop = ModalPropagator.from_system(SYSTEM, 0.9)
    z0 = np.array([0.0, 0.0, 0.0, 0.0])
    f0, s = np.array([1.0, -2.0]), np.array([0.5, 0.25])
    T = 1.1
    one = prop.step(z0, 0.0, T, f0, s)
    z = z0.copy()
    n = 37
    h = T / n
    for i in range(n):
        z = prop.step(z, i * h, h, f0 + i * h * s, s)
    assert np.max(np.abs(z - one)) <= 1e-12 * np.max(np.abs(one))


def test_steady_state_is_the_receptance_response():
    """No contact force: after the transient, x(t) = Re(X e^{i w t}) with X = free_response."""
    f_hz = 1.05
    prop = ModalPropagator.from_system(SYSTEM, f_hz)
    h = 1.0 / (f_hz * 64)
    z = np.zeros(4)
    for k in range(64 * 400):          # zeta = 0.02: e^-(2 pi 0.02 0.9 400 / 1.05) ~ 1e-19
        z = prop.step(z, k * h, h, (0.0, 0.0))
    X = SYSTEM.free_response(f_hz)
    t = 64 * 400 * h
    xy = prop.contact_motion(z)
    ref = np.real(X * np.exp(2j * math.pi * f_hz * t))
    vref = np.real(2j * math.pi * f_hz * X * np.exp(2j * math.pi * f_hz * t))
    assert np.allclose(xy[:2], ref, rtol=0, atol=1e-11 * np.max(np.abs(X)))
    assert np.allclose(xy[2:], vref, rtol=0, atol=1e-10 * np.max(np.abs(X)))


def test_state_space_and_validation():
    A, BQ, Bf = modal_state_space([1.0], [1.0], [0.1], [[1.0, 0.5]], [2.0], [90.0])
    w = 2 * math.pi
    assert np.allclose(A, [[0, 1], [-w * w, -2 * 0.1 * w]])
    assert np.allclose(BQ, [[0, 0], [0, -2.0]], atol=1e-15)     # 2 cos(wt + 90 deg) = -2 sin(wt)
    assert np.allclose(Bf, [[0, 0], [1.0, 0.5]])
    from contact import FrictionInputError
    with pytest.raises(FrictionInputError, match="mass"):
        modal_state_space([0.0], [1.0], [0.1], [[1.0, 0.5]])
    with pytest.raises(FrictionInputError, match="`h`"):
        discretize(A, BQ, Bf, 1.0, 0.0)


@pytest.mark.parametrize("hold", [0, 1])
def test_fmu_equals_library_propagation(fmus, hold):
    """The FMU is ModalPropagator stepped with its hold rule (bit for bit)."""
    f_hz = 1.2
    s = open_oscillator(fmus["oscillator"], {"frequency": f_hz, "q0_1": 0.02, "qd0_2": -0.1,
                                             "input_hold": hold})
    f = s.fmu
    vin, vout = s.refs("f_x", "f_y"), s.refs("x", "y", "v_x", "v_y")
    prop = ModalPropagator.from_system(SYSTEM, f_hz)
    z = [0.02, 0.0, 0.0, -0.1]
    rng = np.random.default_rng(3)
    t = 0.0
    prev = None
    try:
        assert f.getReal(vout) == prop.contact_motion(z).tolist()
        for k in range(50):
            h = float(rng.uniform(0.001, 0.05))
            fk = rng.normal(size=2)
            f.setReal(vin, list(fk))
            f.doStep(t, h)
            slope = (0.0, 0.0) if (hold == 0 or prev is None) else tuple((fk - prev[0]) / prev[1])
            zs = prop.step(z, t, h, fk, slope)
            z, motion = prop.advance(z, t, h, fk, slope)
            assert np.max(np.abs(np.array(z) - zs)) <= 1e-13 * np.max(np.abs(zs))
            prev = (fk, h)
            t += h
            assert f.getReal(vout) == motion
    finally:
        s.close()


def test_fmu_first_order_hold_is_second_order():
    """Coupled to a linear spring (f = -k u) the FOH error falls as h^2, ZOH as h (self-convergence)."""
    k = 20.0
    prop = ModalPropagator.from_system(SYSTEM, 1.3)

    def run(n, hold):
        T = 4.0
        h = T / n
        z = np.zeros(4)
        prev = None
        for i in range(n):
            u = prop.contact_motion(z)[:2]
            fk = -k * u
            s = (fk - prev) / h if (hold and prev is not None) else np.zeros(2)
            prev = fk
            z = prop.step(z, i * h, h, fk, s)
        return prop.contact_motion(z)[0]

    ref = run(8192, True)
    e_foh = [abs(run(n, True) - ref) for n in (256, 512)]
    e_zoh = [abs(run(n, False) - ref) for n in (256, 512)]
    assert 3.0 < e_foh[0] / e_foh[1] < 5.0
    assert 1.5 < e_zoh[0] / e_zoh[1] < 3.0    # measured 3.86 (FOH) and 2.21 (ZOH)


@pytest.mark.parametrize("param, value", [("m_1", 0.0), ("f_2", -1.0), ("zeta_1", -0.01),
                                          ("Q_2", float("nan")), ("frequency", -1.0), ("input_hold", 2)])
def test_oscillator_invalid_parameter_fails_initialization(fmus, param, value):
    log = []
    s = open_oscillator(fmus["oscillator"], {param: value}, log=log, init=False)
    try:
        with pytest.raises(FMICallException):
            s.fmu.exitInitializationMode()
    finally:
        s.close()
    assert any(f"`{param}" in m for st, m in log if st >= 3), log


@pytest.mark.parametrize("bad", ["nan", "h0"])
def test_oscillator_bad_step_is_refused_and_state_kept(fmus, bad):
    log = []
    s = open_oscillator(fmus["oscillator"], log=log)
    f = s.fmu
    vin, vout = s.refs("f_x", "f_y"), s.refs("x", "y", "v_x", "v_y")
    try:
        for i in range(10):
            f.setReal(vin, [0.1 * i, 0.0])
            f.doStep(i * 0.01, 0.01)
        before = f.getReal(vout)
        state = f.getFMUstate()
        f.setReal(vin, [float("nan") if bad == "nan" else 1.0, 0.0])
        del log[:]
        with pytest.raises(FMICallException):
            f.doStep(0.1, 0.0 if bad == "h0" else 0.01)
        words = "communicationStepSize" if bad == "h0" else "input `f_x` must be finite"
        assert any("doStep rejected" in m and words in m for st, m in log if st >= 3), log
        assert f.getReal(vout) == before
        # same continuation as from the saved state
        f.setReal(vin, [1.0, 0.0])
        f.doStep(0.1, 0.01)
        a = f.getReal(vout)
        f.setFMUstate(state)
        f.freeFMUstate(state)
        f.setReal(vin, [1.0, 0.0])
        f.doStep(0.1, 0.01)
        assert f.getReal(vout) == a
    finally:
        s.close()
