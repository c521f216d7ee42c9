"""Tests of oscillator.balance.aft: alternating frequency-time evaluation of the exact contact law."""

import numpy as np
import pytest
from _support.finite_differences import fd_jacobian

from contact.ellipse import describing_function
from contact.law import Contact2D, ContactState
from oscillator.balance.aft import aft_forces, pack_harmonics, unpack_harmonics
from oscillator.model import ModalContact

KANI = [[20.0, 5.0], [5.0, 10.0]]


# ------------------------------------------------------------------- AFT
@pytest.mark.parametrize("a,b", [(2.5, 1.2), (5.0, 0.3), (3.0, 2.9), (1.5, 0.0)])
def test_aft_fundamental_is_the_describing_function(a, b):
    """Ellipse u_bar = (a cos th, b sin th), k = mu n = 1: the fundamental of the
    periodic AFT force is eq. (16) with the exact describing functions.  The
    polygon through S samples and the rectangle rule carry an O(S^-2) error,
    ~1e-6 at S = 2048 (measured 2e-7 .. 1e-6)."""
    c = ModalContact(np.zeros((1, 2)), 1.0, 1.0, 1.0)
    U = np.array([[0, 0], [a, -1j * b]], dtype=complex)   # x = a cos, y = b sin
    F, f, info = aft_forces(c, U, samples=2048)
    df = describing_function(a, b)
    assert info["converged"] and info["slipping"]
    # f_u = fs_u cos - fc_u sin  ->  F_x = fs_u + i fc_u ;  f_v = fs_v sin + fc_v cos -> F_y = fc_v - i fs_v
    assert F[1, 0] == pytest.approx(df.fs_u + 1j * df.fc_u, abs=3e-6)
    assert F[1, 1] == pytest.approx(df.fc_v - 1j * df.fs_v, abs=3e-6)
    assert abs(F[0, 0]) < 1e-12 and abs(F[0, 1]) < 1e-12   # symmetric motion: no mean force
    assert np.max(np.hypot(f[:, 0], f[:, 1])) <= 1.0 + 1e-12


def test_aft_stuck_keeps_the_mean_free_state():
    """Small motion (|k (u - U_0)| < mu n throughout): f = k (u - U_0), no slip, one cycle."""
    c = ModalContact(np.zeros((1, 2)), KANI, 0.5, 10.0)
    U = np.array([[0.03, -0.02], [0.1 + 0.05j, -0.04j], [0.01, 0.02j]])
    F, f, info = aft_forces(c, U, samples=64)
    assert info["regime"] == "stuck" and info["cycles"] == 1
    np.testing.assert_allclose(F[0], 0.0, atol=1e-14)
    np.testing.assert_allclose(F[1:], U[1:] @ np.array(KANI).T, atol=1e-13)


@pytest.mark.parametrize("k", [20.0, KANI])
def test_aft_state_is_periodic(k):
    """One more cycle of the contact law from the returned state reproduces it."""
    c = ModalContact(np.zeros((1, 2)), k, 0.5, 2.0)
    U = np.array([[0.02, 0.01], [0.4 + 0.1j, 0.05 - 0.08j], [0.0, 0.0], [0.03j, 0.01]])
    S = 128
    F, f, info = aft_forces(c, U, samples=S)
    th = 2 * np.pi * np.arange(S) / S
    u = np.real(U[0][None, :] + sum(U[h][None, :] * np.exp(1j * h * th)[:, None] for h in range(1, 4)))
    law = Contact2D(k, 0.5, 2.0)
    st = ContactState(u[-1], f[-1], 0.0)
    again = law.simulate_path(u, st).f
    np.testing.assert_allclose(again, f, atol=1e-11)
    assert info["cycles"] <= 8


Z2 = np.zeros((1, 2))
#: The 3D contact of the Jacobian cases and its motion (H = 5): normal motion opens it at n0 = 1.
C3 = ModalContact([[1.0, 1.0, 0.4], [1.0, -1.0, -0.3]], 20.0, 0.5, kn=40.0, n0=1.0)
U3 = np.zeros((6, 3), complex)
U3[0], U3[1], U3[2] = [0.01, -0.02, 0.0], [0.2, 0.1j, 0.05], [0.01, 0.02, 0.01j]
#: name -> (contact, harmonics U_h, finite-difference step [m], rtol, regime asserted or None).
JAC_CASES = {
    "iso stick-slip": (ModalContact(Z2, 20.0, 0.5, 2.0),
                       [[0, 0], [0.2 + 0.05j, 0.03 - 0.1j], [0, 0], [0.01j, -0.005]], 1e-6, 1e-7, None),
    "iso slip": (ModalContact(Z2, 20.0, 0.5, 1.0), [[0, 0], [0.5, 0.3j], [0, 0], [0.02, 0.01j]], 1e-6, 1e-7, None),
    "iso asymmetric": (ModalContact(Z2, 20.0, 0.5, 2.0),
                       [[0.02, -0.01], [0.2 + 0.05j, 0.03 - 0.1j], [0.03, 0.02j], [0.01j, 0]], 1e-6, 1e-7, None),
    "aniso": (ModalContact(Z2, KANI, 0.5, 2.0),
              [[0, 0], [0.2 + 0.05j, 0.03 - 0.1j], [0, 0], [0.01j, -0.005]], 1e-6, 1e-7, None),
    "separation": (ModalContact(Z2, 20.0, 0.5, [1.0, 0.8 + 0.9j, 0.2j]),
                   [[0, 0], [0.2 + 0.05j, 0.03 - 0.1j], [0.01, 0], [0.01j, 0]], 1e-6, 1e-7, "separating"),
    "3d separating": (C3, U3, 1e-7, 0.0, "separating"),
    "3d stick-slip": (C3.with_preload(8.0), U3, 1e-7, 0.0, "stick-slip"),
}


@pytest.mark.parametrize("name", list(JAC_CASES))
def test_aft_jacobian_vs_finite_differences(name):
    """dF/dU through the samples and the periodic steady state (implicit function theorem)
    against central differences of the whole AFT, 2D and 3D contacts (3D: the chained segment
    Jacobians of contact._law3d_jac_kernels and the normal load's clipping).  2D: h = 1e-6,
    agreement ~1e-8 relative (a finite-difference stencil crossing a sample's stick/slip switch
    adds O(h) errors), tolerance 1e-6 of max |dF| plus 1e-7 relative; 3D: h = 1e-7 m,
    tolerance 1e-6 of max |dF|."""
    contact, Ul, h, rtol, regime = JAC_CASES[name]
    U = np.array(Ul, dtype=complex)
    H, d = U.shape[0] - 1, U.shape[1]
    F, _, info, dF = aft_forces(contact, U, samples=128, jacobian=True)
    assert info["converged"]
    if regime is not None:
        assert info["regime"] == regime

    def pack(Uc):
        return pack_harmonics(Uc[None], H)[0].ravel()

    def unpack(x):
        return unpack_harmonics(x.reshape(d, 2 * H + 1), H)

    fd = fd_jacobian(lambda x: pack(aft_forces(contact, unpack(x), samples=128)[0]), pack(U), h)
    np.testing.assert_allclose(dF, fd, rtol=rtol, atol=1e-6 * np.abs(dF).max())


def test_pack_unpack_round_trip():
    """The real layout [U_0, Re U_1, Im U_1, ...] per coordinate and back (Im U_0 dropped)."""
    rng = np.random.default_rng(3)
    Uh = rng.normal(size=(2, 4, 2)) + 1j * rng.normal(size=(2, 4, 2))
    Uh[:, 0] = Uh[:, 0].real
    U = pack_harmonics(Uh, 3)
    assert U.shape == (2, 2, 7)
    back = unpack_harmonics(U, 3)       # (H + 1, C, 2)
    np.testing.assert_array_equal(np.moveaxis(back, 0, 1), Uh)
