"""Tests of oscillator.model.system: Table 1, the exact linear limits, validation."""

import math

import numpy as np
import pytest

from contact import Contact2D, FrictionInputError
from oscillator.model import STUCK, ContactSpec, ModalSystem, resolve_contact


@pytest.fixture(scope="module")
def sys1():
    return ModalSystem.yang_menq()


def physical_matrices(s: ModalSystem, stuck: bool):
    """Independent physical-coordinate model of Table 1 (u = (x, y) = Phi q).

    The modal matrix Phi (columns = mode shapes) is invertible for Table 1, so
    M_p = Phi^-T M Phi^-1 etc.; the contact adds k to K_p when stuck.
    """
    P = s.mode_shape.T  # (2, N): u = P q
    Pi = np.linalg.inv(P)
    M = np.diag(s.mass)
    C = np.diag(2 * s.damping_ratio * s.omega * s.mass)
    K = np.diag(s.mass * s.omega ** 2)
    Mp, Cp, Kp = (Pi.T @ A @ Pi for A in (M, C, K))
    if stuck:
        Kp = Kp + s.contact_stiffness
    Fp = Pi.T @ s.modal_force
    return Mp, Cp, Kp, Fp


def test_table1_values(sys1):
    # Table 1 of the paper, transcribed
    assert sys1.n_modes == 2
    np.testing.assert_array_equal(sys1.mass, [1.0, 1.0])
    np.testing.assert_array_equal(sys1.freq_hz, [0.9, 1.1])
    np.testing.assert_array_equal(sys1.damping_ratio, [0.02, 0.02])
    np.testing.assert_array_equal(sys1.mode_shape, [[1, 1], [1, -1]])
    np.testing.assert_array_equal(sys1.modal_force, [1.0, 1.0])
    # Section 5.1: mu = 0.5, k = diag(20, 20)
    assert sys1.mu == 0.5
    np.testing.assert_array_equal(sys1.contact_stiffness, np.diag([20.0, 20.0]))


@pytest.mark.parametrize("stuck", [False, True])
def test_linear_limits_match_physical_closed_form(sys1, stuck):
    """Condensed modal FRF == direct solve of the physical 2x2 complex system (round-off)."""
    f = np.linspace(0.5, 2.0, 301)
    Mp, Cp, Kp, Fp = physical_matrices(sys1, stuck)
    ref = np.array([np.linalg.solve(Kp - (2 * np.pi * x) ** 2 * Mp + 2j * np.pi * x * Cp, Fp)
                    for x in f])
    got = sys1.stuck_response(f) if stuck else sys1.free_response(f)
    np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-14)


def test_stuck_natural_frequencies(sys1):
    # Phi^T k Phi = 2 k I for Table 1: f_r' = sqrt(w_r^2 + 2k/m) / 2 pi (closed form)
    ref = np.sqrt((2 * np.pi * np.array([0.9, 1.1])) ** 2 + 40.0) / (2 * np.pi)
    np.testing.assert_allclose(sys1.natural_frequencies(stuck=True), ref, rtol=1e-13)
    # paper, Section 5.2: shifted to 1.35 and 1.49 Hz (printed to 0.01 Hz)
    np.testing.assert_allclose(sys1.natural_frequencies(stuck=True), [1.35, 1.49], atol=0.005)
    np.testing.assert_allclose(sys1.natural_frequencies(), [0.9, 1.1])


@pytest.mark.parametrize("stuck,peaks", [(False, (0.90, 1.10)), (True, (1.35, 1.49))])
def test_x_response_peaks(sys1, stuck, peaks):
    """x-response peaks of the linear limits at the paper's frequencies (+-0.005 Hz, printed digits)."""
    f = np.arange(0.7, 1.8, 1e-5)
    ax = np.abs((sys1.stuck_response(f) if stuck else sys1.free_response(f))[:, 0])
    i = np.flatnonzero((ax[1:-1] > ax[:-2]) & (ax[1:-1] > ax[2:])) + 1
    np.testing.assert_allclose(f[i], peaks, atol=0.005)


def test_contact_receptance_and_dynamic_stiffness(sys1):
    f = 1.234
    G = sys1.contact_receptance(f)
    H = sys1.receptance(f)
    P = sys1.mode_shape
    np.testing.assert_allclose(G, P.T @ np.diag(H) @ P, rtol=1e-14)
    D = sys1.dynamic_stiffness(f, stuck=True)
    np.testing.assert_allclose(np.linalg.solve(D, sys1.modal_force), sys1.stuck_modal_response(f),
                               rtol=1e-13)
    # stuck limit == free response with the contact force k u fed back (condensation)
    z = sys1.stuck_response(f)
    np.testing.assert_allclose(z, sys1.free_response(f) - G @ (sys1.contact_stiffness @ z), rtol=1e-12)


def test_contact_resolution(sys1):
    c = sys1.contact(5)
    assert isinstance(c, ContactSpec) and c.normal_load == 5.0 and c.slip_limit == 2.5
    assert c.isotropic and not c.stuck and not c.free
    st = sys1.contact(STUCK)
    assert st.stuck and math.isinf(st.slip_limit) and st.label == "stuck"
    assert sys1.contact(0).free
    assert resolve_contact(sys1, "2.5").normal_load == 2.5
    c2 = resolve_contact(sys1, Contact2D(10.0, 0.3, 4.0))
    assert c2.slip_limit == pytest.approx(1.2) and c2.k[0, 0] == 10.0


@pytest.mark.parametrize("kwargs,match", [
    (dict(mass=[1, -1]), "`mass` must be > 0"),
    (dict(mass=[1, 0]), "`mass` must be > 0"),
    (dict(freq_hz=[0.9, 0.0]), "`freq_hz` must be > 0"),
    (dict(damping_ratio=[0.02, -0.01]), "`damping_ratio` must be >= 0"),
    (dict(damping_ratio=[0.02]), "one entry per mode"),
    (dict(mode_shape=[[1, 1]]), "`mode_shape` must have shape"),
    (dict(mode_shape=[[1, 1, 0], [1, -1, 0]]), "`mode_shape` must have shape"),
    (dict(mode_shape=[[1, np.nan], [1, -1]]), "`mode_shape` must be finite"),
    (dict(force_amplitude=[1, np.inf]), "`force_amplitude` must be finite"),
    (dict(force_amplitude=[1, -1]), "`force_amplitude` must be >= 0"),
    (dict(force_phase_deg=[0, 0, 0]), "one entry per mode"),
    (dict(contact_stiffness=[[20, 1], [0, 20]]), "symmetric"),
    (dict(contact_stiffness=-1.0), "contact_stiffness"),
    (dict(mu=-0.1), "`mu` must be >= 0"),
    (dict(mass=[]), "at least one mode"),
])
def test_bad_input(kwargs, match):
    base = dict(mass=[1.0, 1.0], freq_hz=[0.9, 1.1], damping_ratio=[0.02, 0.02],
                mode_shape=[[1, 1], [1, -1]], force_amplitude=[1.0, 1.0])
    base.update(kwargs)
    with pytest.raises(FrictionInputError, match=match):
        ModalSystem(**base)


@pytest.mark.parametrize("load,match", [(-1.0, "`normal_load` must be >= 0"),
                                        ("loose", "'stuck'"), (None, "Contact2D"),
                                        (True, "'stuck'"), (float("nan"), "finite")])
def test_bad_normal_load(sys1, load, match):
    with pytest.raises(FrictionInputError, match=match):
        sys1.contact(load)


def test_single_mode_system():
    s = ModalSystem(mass=[2.0], freq_hz=[1.0], damping_ratio=[0.05], mode_shape=[1.0, 0.5],
                    force_amplitude=[3.0], force_phase_deg=[30.0])
    assert s.n_modes == 1 and s.mode_shape.shape == (1, 2)
    f = 0.8
    w, wr = 2 * np.pi * f, 2 * np.pi
    H = 1 / (2.0 * (wr ** 2 - w ** 2 + 2j * 0.05 * wr * w))
    np.testing.assert_allclose(s.free_response(f), np.array([1.0, 0.5]) * H * 3 * np.exp(1j * np.pi / 6))
    # frozen arrays
    with pytest.raises(ValueError):
        s.mass[0] = 3.0
