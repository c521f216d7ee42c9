"""``cosimulate3d(..., initial=mhb_point)``: the 3D co-simulation started on a multi-harmonic balance point.

References: the same co-simulation from rest (the periodic state does not depend on the start
where it is unique: measured equal to 2e-6 at n0 = 0.5 N, 1.1 Hz, contact open 43 % of the cycle,
after 17 periods from the MHB point against 50 from rest); the MHB point's own harmonic series for
the start (its derivative by central differences, error O(h^2) = 3e-5 relative at 400 steps per
period); the slip limit ``mu max(0, n0 + kn u_z)`` for the start force.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from _support.fmu import fmus  # noqa: F401 (session fixture)
from contact import FrictionInputError
from oscillator.balance.multi import mhb_point
from oscillator.cosim.master import cosimulate3d, initial_contact3d
from oscillator.model.system import load_modal_model
from oscillator.model.examples import example_path

pytest.importorskip("fmpy")

SYS = load_modal_model(example_path("table1_3d.json"))
CT = SYS.contacts[0].with_preload(0.5)


@pytest.fixture(scope="module")
def point():
    return mhb_point(SYS, [CT], 1.1, harmonics=7, samples=256)


def test_start_from_the_mhb_point_reaches_the_same_state_sooner(fmus, point):  # noqa: F811
    kw = dict(system=SYS, contact=[CT], contact_fmu=fmus["contact3d"], oscillator_fmu=fmus["oscillator3d"])
    a = cosimulate3d(1.1, initial=point, **kw)
    b = cosimulate3d(1.1, **kw)
    assert a.success and b.success and a.cycles < b.cycles / 2
    assert abs(a.amp_x / b.amp_x - 1.0) < 1e-5 and abs(a.amp_y / b.amp_y - 1.0) < 1e-5
    assert a.open_fraction == pytest.approx(b.open_fraction, abs=1 / 400) and 0.4 < a.open_fraction < 0.47


def test_initial_state_of_the_mhb_point(point):
    omega, h = 2 * math.pi * 1.1, 1 / (1.1 * 400)
    q0, qd0, f0 = initial_contact3d(SYS, CT, point, omega, h)
    qh = point.modal_harmonics
    hs = np.arange(qh.shape[0])[:, None]

    def q(t):
        return np.real(np.sum(qh * np.exp(1j * hs * omega * t), axis=0))

    assert np.allclose(q0, q(0.0), rtol=0, atol=1e-12)
    assert np.allclose(qd0, (q(h) - q(-h)) / (2 * h), rtol=1e-4, atol=1e-4 * np.abs(qd0).max())
    uz = float(q0 @ np.asarray(CT.mode_shape)[:, 2])
    assert math.hypot(*f0) <= CT.mu * max(0.0, CT.n0 + CT.kn * uz) * (1 + 1e-12)
    for rest in (None, "rest"):
        z = initial_contact3d(SYS, CT, rest, omega, h)
        assert all(np.array_equal(v, np.zeros_like(v)) for v in z)


def test_rejects_a_start_that_is_not_an_mhb_point():
    with pytest.raises(FrictionInputError, match="`initial` must be None, 'rest' or an MHB point"):
        cosimulate3d(1.1, system=SYS, contact=[CT], contact_fmu="x.fmu", oscillator_fmu="y.fmu",
                     initial=np.zeros(2))
