"""Tests of oscillator.timeint.contacts: the many-contact time integrator (the MHB arbiter).

Its physics is checked against multi-harmonic balance and against the single-contact integrator
in tests/oscillator/balance/test_multi.py, with 3D contacts in test_contacts_3d.py, the stuck
limit against the closed form of the discrete recursion in test_single.py; here: the state is
complete, the contact law holds at every node, and the periodic state does not depend on the
start.
"""

import numpy as np
import pytest

from oscillator import ModalContact, ModalSystem, mhb_point, time_integrate_contacts

KANI = np.array([[20.0, 5.0], [5.0, 10.0]])


@pytest.fixture(scope="module")
def sys1():
    return ModalSystem.yang_menq()


def _cases(s):
    """name -> (contacts, freq_hz): two contacts (anisotropic k with 4 substeps, and a second one
    at its own directions), and a time-varying normal load n(t) = 1 + 1.3 cos(w t) (separating)."""
    c_ani = ModalContact(s.mode_shape, KANI, 0.5, 2.0, substeps=4)
    c2 = ModalContact(np.array([[0.5, 0.2], [0.3, -0.6]]), 15.0, 0.4, 1.0, name="tip")
    return {"two contacts": ([c_ani, c2], 1.1),
            "varying load": ([ModalContact(s.mode_shape, 20.0, 0.5, [1.0, 1.3])], 1.1)}


@pytest.mark.parametrize("name", ["two contacts", "varying load"])
def test_fixed_periods_continue_exactly(sys1, name):
    """The state is complete: 10 periods, then 10 more from its state, are the 20 periods of one
    run bit for bit (state, harmonics, trajectory and forces of the last period)."""
    cts, f = _cases(sys1)[name]
    kw = dict(steps_per_period=512, min_periods=10, max_periods=10)
    a = time_integrate_contacts(sys1, cts, f, **kw)
    b = time_integrate_contacts(sys1, cts, f, initial=a, **kw)
    c = time_integrate_contacts(sys1, cts, f, steps_per_period=512, min_periods=20, max_periods=20)
    for attr in ("state", "harmonics", "force_harmonics", "q", "u", "f"):
        np.testing.assert_array_equal(getattr(b, attr), getattr(c, attr), err_msg=attr)
    # the Poincare residual of each period of this call (periodicity_fields, as time_integrate)
    assert len(b.residual_history) == b.cycles == 10 and b.residual_history[-1] == b.periodicity_residual


@pytest.mark.parametrize("name", ["two contacts", "varying load"])
def test_contact_law_at_every_node(sys1, name):
    """At every node of the periodic state each force is inside its slip disk, |f_c| <= mu_c
    max(n_c(t), 0) (to 1e-12 relative), zero where the contact is separated (n <= 0); the first
    contact is on the disk's boundary somewhere it is not separated (it slips)."""
    cts, f = _cases(sys1)[name]
    r = time_integrate_contacts(sys1, cts, f, steps_per_period=1024)
    assert r.success
    slips = []
    for c, ct in enumerate(cts):
        lim = ct.slip_limit(2 * np.pi * f * r.t)
        fn = np.hypot(r.f[:, c, 0], r.f[:, c, 1])
        assert np.all(fn <= lim * (1 + 1e-12))
        assert np.all(fn[lim <= 0.0] == 0.0)
        slips.append(np.any((np.abs(fn - lim) <= 1e-9 * lim.max()) & (lim > 0.0)))
    assert slips[0]                      # (the tip contact of "two contacts" sticks throughout)
    if name == "varying load":
        assert np.mean(lim <= 0.0) > 0.1     # separated part of the period


def test_start_from_mhb_reaches_the_state_from_rest(sys1):
    """From the multi-harmonic balance point (H = 5, S = 128) the integration reaches the periodic
    state it reaches from rest (anisotropic k, 4 substeps), in fewer periods: to 1e-6 of its size
    (measured 1.5e-9 at the periodicity tolerance 1e-9; the contact slips, so the state does
    not depend on the start)."""
    ct = _cases(sys1)["two contacts"][0][0]
    p = mhb_point(sys1, ct, 1.3, harmonics=5, samples=128)
    r_p = time_integrate_contacts(sys1, ct, 1.3, steps_per_period=512, initial=p)
    r0 = time_integrate_contacts(sys1, ct, 1.3, steps_per_period=512)
    assert p.success and r_p.success and r0.success and r_p.cycles < r0.cycles
    assert r_p.X == pytest.approx(r0.X, rel=1e-6)
    np.testing.assert_allclose(r_p.state, r0.state, rtol=0, atol=1e-6 * np.abs(r0.state).max())
