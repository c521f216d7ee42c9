"""AFT and MHB of the 3D contact (exact law, n(t) and opening from the normal motion).

The analytic Jacobian of the 3D AFT is checked with the 2D one in test_aft.py
(``test_aft_jacobian_vs_finite_differences``, the ``3d`` cases)."""

import numpy as np
import pytest

from contact import FrictionInputError
from oscillator.balance.aft import aft_forces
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
