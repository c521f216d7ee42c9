"""Time integration with 3D contacts, and the MHB (H >= 7) against it (issue 14: 0.5 % on |X_1|).

The reference is the direct integration (central differences, the exact 3D
law on every step's straight segment, run to periodic by the Poincare
criterion of oscillator.timeint.periodicity); the MHB is an independent
solution of the same model (harmonic truncation, AFT sampling).  Operating
points of the benchmark model the example table1_3d.json below, at and away
from the resonances, with the contact open 0 % to about 50 % of the cycle.
"""

import numpy as np
import pytest

from oscillator.balance.multi import mhb_point
from oscillator.model.contacts import ModalContact
from oscillator.model.system import ModalSystem
from oscillator.timeint.contacts import time_integrate_contacts
from oscillator.model.examples import example_path

SYS = ModalSystem.from_file(example_path("table1_3d.json"))
BASE = SYS.contacts[0]

# (n0 [N], f [Hz], open fraction (TI) [1] expected roughly)
POINTS = [(0.5, 0.95, 0.51), (0.5, 1.2, 0.34), (1.0, 1.05, 0.42), (1.0, 1.2, 0.0), (2.0, 1.05, 0.0)]


@pytest.mark.parametrize("n0, f, open_ref", POINTS)
def test_mhb_agrees_with_time_integration(n0, f, open_ref):
    ct = BASE.with_preload(n0)
    p = mhb_point(SYS, [ct], f, harmonics=9, samples=512)
    r = time_integrate_contacts(SYS, [ct], f, steps_per_period=2048, initial=p)
    assert p.success and r.success
    opened = float(np.mean(r.f[:, 0, 2] <= 0.0))
    assert abs(opened - open_ref) < 0.02
    assert abs(p.amp_x / r.amp_x - 1.0) < 5e-3
    # the normal load of the TI is max(0, n0 + kn u_z) of its own motion
    np.testing.assert_allclose(r.f[:, 0, 2], np.maximum(0.0, n0 + ct.kn * r.u[:, 2]), rtol=1e-12, atol=1e-12)


def test_time_integration_from_rest_reaches_the_same_state():
    """The periodic state with opening does not depend on the start (rest vs the MHB point)."""
    ct = BASE.with_preload(0.5)
    p = mhb_point(SYS, [ct], 1.2, harmonics=9, samples=512)
    r0 = time_integrate_contacts(SYS, [ct], 1.2, steps_per_period=2048)
    r1 = time_integrate_contacts(SYS, [ct], 1.2, steps_per_period=2048, initial=p)
    assert r0.success and r1.success
    assert abs(r0.amp_x / r1.amp_x - 1.0) < 1e-6


def test_mixed_2d_and_3d_contacts_and_anisotropic_3d():
    """A 2D contact beside a 3D one (3 coordinates per contact), and an anisotropic 3D contact
    (return mapping, TI only): periodic, finite, the 2D contact's normal column zero."""
    c2 = ModalContact([[0.5, 0.2], [0.3, -0.6]], 15.0, 0.4, 1.0, name="tip")
    ca = ModalContact(BASE.mode_shape, [[20.0, 5.0], [5.0, 10.0]], 0.5, kn=40.0, n0=1.0, substeps=4)
    p = mhb_point(SYS, [BASE, c2], 1.1, harmonics=7, samples=256)
    r = time_integrate_contacts(SYS, [BASE, c2], 1.1, steps_per_period=2048, initial=p)
    assert p.success and r.success and abs(p.amp_x / r.amp_x - 1.0) < 5e-3
    assert r.u.shape[1] == 6 and np.all(r.u[:, 5] == 0.0) and np.all(r.f[:, 1, 2] == 0.0)
    ra = time_integrate_contacts(SYS, [ca], 1.1, steps_per_period=2048)
    assert ra.success and np.isfinite(ra.amp_x)


def test_2d_state_layout_unchanged():
    """A model without 3D contacts keeps the state (2N + 4C,) and forces (M, C, 2)."""
    c2 = ModalContact([[1.0, 1.0], [1.0, -1.0]], 20.0, 0.5, 2.0)
    r = time_integrate_contacts(ModalSystem.yang_menq(), [c2], 1.1, steps_per_period=512)
    assert r.state.shape == (8,) and r.f.shape == (512, 1, 2)
