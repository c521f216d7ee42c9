"""AFT and MHB of the 3D contact (exact law, n(t) and opening from the normal motion)."""

import numpy as np
import pytest

from contact import FrictionInputError
from oscillator.balance.aft import aft_forces, pack_harmonics
from oscillator.balance.multi import mhb_point
from oscillator.model.contacts import ModalContact
from oscillator.model.system import ModalSystem

C3 = ModalContact([[1.0, 1.0, 0.4], [1.0, -1.0, -0.3]], 20.0, 0.5, kn=40.0, n0=1.0)
H = 5


def _uh():
    Uh = np.zeros((H + 1, 3), complex)
    Uh[0] = [0.01, -0.02, 0.0]
    Uh[1] = [0.2, 0.1j, 0.05]
    Uh[2] = [0.01, 0.02, 0.01j]
    return Uh


def _fvec(x, c, S):
    U = x.reshape(3, 2 * H + 1)
    Uc = np.zeros((H + 1, 3), complex)
    Uc[0] = U[:, 0]
    for h in range(1, H + 1):
        Uc[h] = U[:, 2 * h - 1] + 1j * U[:, 2 * h]
    F = aft_forces(c, Uc, samples=S)[0]
    return pack_harmonics(F[None], H)[0].ravel()


@pytest.mark.parametrize("n0, regime", [(1.0, "separating"), (8.0, "stick-slip")])
def test_aft3d_jacobian_matches_finite_differences(n0, regime):
    """Analytic dF/dU against central differences of the AFT (h = 1e-7 m): the chained
    segment Jacobians (contact._law3d_jac_kernels), the implicit function theorem of the
    periodic state and the normal load's clipping; tolerance 1e-6 of max |dF|."""
    c = C3.with_preload(n0)
    F, f, info, dF = aft_forces(c, _uh(), samples=128, jacobian=True)
    assert info["converged"] and info["regime"] == regime
    x0 = pack_harmonics(_uh()[None], H)[0].ravel()
    Jfd = np.empty_like(dF)
    for q in range(x0.size):
        xp, xm = x0.copy(), x0.copy()
        xp[q] += 1e-7
        xm[q] -= 1e-7
        Jfd[:, q] = (_fvec(xp, c, 128) - _fvec(xm, c, 128)) / 2e-7
    assert np.max(np.abs(Jfd - dF)) < 1e-6 * np.max(np.abs(dF))


def test_aft3d_forces_bounded_and_normal_load():
    """|f_t| <= mu n at every sample, n = max(0, n0 + kn u_z), and F_z,0 is the mean of n."""
    F, f, info = aft_forces(C3, _uh(), samples=256)
    th = 2 * np.pi * np.arange(256) / 256
    Z = _uh()[:, 2]
    uz = Z[0].real + sum((Z[h] * np.exp(1j * h * th)).real for h in range(1, H + 1))
    np.testing.assert_allclose(f[:, 2], np.maximum(0.0, 1.0 + 40.0 * uz), rtol=1e-13, atol=1e-13)
    assert np.all(np.hypot(f[:, 0], f[:, 1]) <= 0.5 * f[:, 2] * (1 + 1e-12) + 1e-15)
    assert abs(F[0, 2].real - f[:, 2].mean()) < 1e-13
    assert 0.0 < info["open_fraction"] < 1.0


@pytest.mark.parametrize("contact, shape", [
    (ModalContact([[1.0, 1.0], [1.0, -1.0]], 20.0, 0.5, 2.0), (3, 2)),
    (C3, (3, 3)),
])
def test_aft_forces_rejects_nan(contact, shape):
    """Issue 13: non-finite harmonics raise, naming the argument (they returned NaN)."""
    U = np.zeros(shape, complex)
    U[1, 0] = np.nan
    with pytest.raises(FrictionInputError, match=r"`u_harmonics` must be finite"):
        aft_forces(contact, U)
    U[1, 0] = complex(0.0, np.inf)
    with pytest.raises(FrictionInputError, match=r"`u_harmonics` must be finite"):
        aft_forces(contact, U)


def test_3d_with_zero_normal_motion_is_the_2d_contact():
    """Mode shapes with z = 0: n = n0 at all times, the 3D MHB equals the 2D MHB at
    normal_load = n0 (same law, exact on segments) to the Newton tolerance."""
    s = ModalSystem.yang_menq()
    c3 = ModalContact([[1.0, 1.0], [1.0, -1.0]], 20.0, 0.5, kn=40.0, n0=2.0)
    c2 = ModalContact([[1.0, 1.0], [1.0, -1.0]], 20.0, 0.5, 2.0)
    for f in (1.0, 1.2):
        p3 = mhb_point(s, [c3], f, harmonics=5, samples=256)
        p2 = mhb_point(s, [c2], f, harmonics=5, samples=256)
        assert p3.success and p2.success
        np.testing.assert_allclose(p3.harmonics[:, :2], p2.harmonics, atol=1e-9 * abs(p2.X))
        np.testing.assert_allclose(p3.force_harmonics[0, 2].real, 2.0, atol=1e-12)


def test_anisotropic_3d_mhb_is_refused():
    c = ModalContact([[1.0, 1.0, 0.4], [1.0, -1.0, -0.3]], [[20.0, 5.0], [5.0, 10.0]], 0.5, kn=40.0, n0=1.0)
    with pytest.raises(FrictionInputError, match=r"`contacts\[0\]\.k` must be isotropic"):
        mhb_point(ModalSystem.yang_menq(), [c], 1.0)
