"""MHBPoint.open_fraction: the fraction of the cycle each 3D contact is open (issue 14).

References: the normal load synthesised independently from the point's own harmonics of u_z at
the AFT samples (n = max(0, n0 + kn u_z)); the time integration of the same model
(tests/oscillator/timeint/test_contacts_3d.py: about 51 % open at n0 = 0.5 N, 0.95 Hz).
"""

import math

import numpy as np

from oscillator.balance.multi import mhb_point, multi_harmonic_balance
from oscillator.model.contacts import ModalContact
from oscillator.model.system import ModalSystem
from oscillator.timeint.contacts import time_integrate_contacts
from oscillator.model.examples import example_path

SYS = ModalSystem.from_file(example_path("table1_3d.json"))
BASE = SYS.contacts[0]
S = 256


def _open_from_harmonics(Uh, column, kn, n0, samples):
    th = 2 * np.pi * np.arange(samples) / samples
    Z = Uh[:, column]
    uz = Z[0].real + sum((Z[h] * np.exp(1j * h * th)).real for h in range(1, Z.shape[0]))
    return float(np.mean(n0 + kn * uz <= 0.0))


def test_open_fraction_from_the_harmonics_and_against_time_integration():
    ct = BASE.with_preload(0.5)
    p = mhb_point(SYS, [ct], 0.95, harmonics=7, samples=S)
    assert p.success and p.contact_regimes == ["separating"]
    of = p.open_fraction[0]
    # the same samples of the same motion: equal up to a sample sitting on n = 0 by round-off
    assert abs(of - _open_from_harmonics(p.harmonics, 2, ct.kn, 0.5, S)) <= 1 / S
    ti = time_integrate_contacts(SYS, [ct], 0.95, steps_per_period=1024, initial=p)
    assert abs(of - float(np.mean(ti.f[:, 0, 2] <= 0.0))) < 0.01
    assert 0.49 < of < 0.53


def test_closed_contact_and_2d_contacts():
    """n0 = 4 N never opens (0.0); a 2D contact has None (NaN in open_fractions); the order
    follows the contacts; frf --json carries it."""
    c2 = ModalContact([[0.5, 0.2], [0.3, -0.6]], 15.0, 0.4, 1.0, name="tip")
    r = multi_harmonic_balance(SYS, [BASE.with_preload(4.0), c2], [1.0, 1.05], harmonics=5, samples=128,
                               refine_peaks=False)
    assert r.success
    assert all(p.open_fraction == [0.0, None] for p in r.points)
    np.testing.assert_array_equal(r.open_fractions(0), 0.0)
    assert all(math.isnan(v) for v in r.open_fractions(1))
    d = r.to_dict()
    assert d["open_fraction"] == [[0.0, None], [0.0, None]]
    r2 = multi_harmonic_balance(ModalSystem.yang_menq(), 2.0, [1.0], harmonics=3, samples=64)
    assert r2.points[0].open_fraction == [None] and r2.to_dict()["open_fraction"] == [[None]]
