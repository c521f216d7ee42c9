"""Tests of oscillator.balance.multi: multi-harmonic balance with AFT of the exact contact law."""

import numpy as np
import pytest
from _support.finite_differences import assert_residual_jacobian

from contact import FrictionInputError
from oscillator.balance.aft import aft_forces
from oscillator.balance.describing import ExactProvider
from oscillator.balance.multi import MHBProblem, mhb_point, multi_harmonic_balance
from oscillator.balance.single import frequency_grid, harmonic_balance, hb_point
from oscillator.model import ModalContact, ModalSystem
from oscillator.timeint import time_integrate, time_integrate_contacts
from oscillator.model.examples import example_path

EXACT = ExactProvider()
KANI = [[20.0, 5.0], [5.0, 10.0]]


@pytest.fixture(scope="module")
def sys1():
    return ModalSystem.yang_menq()


def _contact(sys1, load, k=20.0, **kw):
    return ModalContact(sys1.mode_shape, k, 0.5, load, **kw)


def _second(sys1):
    """A second contact at other directions of the two modes (mode shapes, k, mu, n of its own)."""
    return ModalContact(np.array([[0.5, 0.2], [0.3, -0.6]]), 15.0, 0.4, 1.0, name="tip")


# --------------------------------------------------------- the MHB residual
@pytest.mark.parametrize("case", ["table1", "aniso", "two contacts", "separation"])
def test_residual_jacobian_vs_finite_differences(sys1, case):
    cts = {"table1": [_contact(sys1, 2.0)],
           "aniso": [_contact(sys1, 2.0, KANI, substeps=2)],
           "two contacts": [_contact(sys1, 2.0, KANI), _second(sys1)],
           "separation": [_contact(sys1, [1.0, 1.3])]}[case]
    p = mhb_point(sys1, cts, 1.1, harmonics=5, samples=128)
    assert p.success
    prob = MHBProblem(sys1, cts, 5, 128)
    assert_residual_jacobian(prob, (prob.x_of(p.harmonics, 1.1), prob.x_of(p.harmonics * 1.05, 1.12)))


# -------------------------------------------------- against the single-term path
@pytest.mark.parametrize("load,freq", [(0.5, 0.9), (1.0, 0.95), (2.0, 1.1), (5.0, 1.39), (10.0, 1.45),
                                       (20.0, 1.5)])
def test_h1_equals_describing_function_path(sys1, load, freq):
    """H = 1, isotropic k: the same fundamental as the single-term path with the exact
    describing functions.  AFT error O(S^-2): measured 4e-6 .. 3e-5 at S = 512, so 1e-4
    (the describing-function table's accuracy level)."""
    q = hb_point(sys1, load, freq, provider=EXACT)
    p = mhb_point(sys1, load, freq, harmonics=1, samples=512)
    assert p.success and q.success
    assert p.amp_x == pytest.approx(q.amp_x, rel=1e-4)
    assert abs(p.X - q.X) <= 1e-4 * abs(q.X) and abs(p.Y - q.Y) <= 1e-4 * abs(q.X)
    assert p.aspect_ratio == pytest.approx(q.aspect_ratio, abs=1e-4)
    assert p.regime == q.regime
    assert p.energy_per_cycle == pytest.approx(q.energy_per_cycle, rel=5e-4)


@pytest.mark.parametrize("load", [0.0, "stuck"])
def test_linear_limits_exact(sys1, load):
    f = frequency_grid(0.85, 1.6, 0.05)
    r = multi_harmonic_balance(sys1, load, f, harmonics=3, samples=64)
    assert r.success
    g = r.on_grid
    ref = sys1.free_response(r.freq_hz[g]) if load == 0.0 else sys1.stuck_response(r.freq_hz[g])
    np.testing.assert_allclose(r.X[g], ref[:, 0], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(r.Y[g], ref[:, 1], rtol=1e-10, atol=1e-14)
    assert all(np.all(np.abs(p.harmonics[[0, 2, 3]]) < 1e-14) for p in r.points)


# ------------------------------------------------------ against time integration
def test_contacts_integrator_equals_timeint(sys1):
    """One isotropic contact, constant load: the same scheme as oscillator.time_integrate."""
    for load, f in [(2.0, 1.04), (5.0, 1.3)]:
        a = time_integrate(sys1, load, f)
        b = time_integrate_contacts(sys1, load, f)
        assert b.success and b.cycles == a.cycles
        assert b.X == pytest.approx(a.X, rel=1e-10)
        assert b.Y == pytest.approx(a.Y, rel=1e-10)


@pytest.mark.parametrize("freq", [1.03, 1.04, 1.05])
def test_closes_the_single_term_gap_at_low_load(sys1, freq):
    """n = 2 near 1.04 Hz: nearly 1D motion with a strong third harmonic in the force.
    Single-term HB is off by 3-4.5% (docs/table2.md); H = 5..9 agree with the time
    integration (4096 steps per period, amplitude error ~1e-5) to < 0.05% (measured
    1e-4 .. 3.5e-4 at S = 256, the AFT's O(S^-2) level)."""
    ti = time_integrate(sys1, 2.0, freq, steps_per_period=4096)
    st = hb_point(sys1, 2.0, freq, provider=EXACT)
    e1 = abs(st.amp_x / ti.amp_x - 1)
    assert e1 > 0.02
    for H in (5, 7, 9):
        p = mhb_point(sys1, 2.0, freq, harmonics=H, samples=256)
        assert p.success
        e = abs(p.amp_x / ti.amp_x - 1)
        assert e < 5e-4, (H, e)
        assert e < e1 / 50
    # the third harmonic of the force is large here (15% of the fundamental or more)
    assert abs(p.force_harmonics[3, 0]) > 0.1 * abs(p.force_harmonics[1, 0])


@pytest.mark.parametrize("load,freq,rtol", [(2.0, 1.04, 1e-3), (2.0, 1.1, 1e-3), (5.0, 1.3, 1e-3),
                                            (1.0, 0.92, 3e-3)])
def test_anisotropic_k_vs_time_integration(sys1, load, freq, rtol):
    """k = [[20, 5], [5, 10]], 4 return-mapping substeps per sample, H = 7, S = 256,
    against the time integration with the same law (2048 steps, 4 substeps).  The
    backward-Euler return mapping is first order in the slip increment (force error
    ~C |k du| / substeps), so MHB (1024 return mappings a period) and TI (8192) differ
    by that: measured 1e-5 .. 5e-4 in stick-slip, 1.5e-3 in the gross slip at n = 1
    (where TI itself moves by 1.5e-3 from 1024 to 4096 steps without substeps).  The
    fundamental-only H = 1 is off by 0.5-1.7%."""
    c = _contact(sys1, load, KANI, substeps=4)
    p = mhb_point(sys1, c, freq, harmonics=7, samples=256)
    ti = time_integrate_contacts(sys1, c, freq, steps_per_period=2048, initial=p)
    assert p.success and ti.success
    assert p.amp_x == pytest.approx(ti.amp_x, rel=rtol)
    assert p.amp_y == pytest.approx(ti.amp_y, rel=2 * rtol)
    p1 = mhb_point(sys1, c, freq, harmonics=1, samples=256, initial=p)
    assert abs(p1.amp_x / ti.amp_x - 1) > 2 * abs(p.amp_x / ti.amp_x - 1)


@pytest.mark.parametrize("freq", [1.0, 1.1, 1.27, 1.4])
def test_two_contacts_vs_time_integration(sys1, freq):
    """Two contacts (anisotropic k at the first, a second one at its own directions),
    H = 7, S = 256 against the time integration (2048 steps).  Tolerance 1e-3."""
    cts = [_contact(sys1, 2.0, KANI, substeps=4), _second(sys1)]
    p = mhb_point(sys1, cts, freq, harmonics=7, samples=256)
    ti = time_integrate_contacts(sys1, cts, freq, steps_per_period=2048)
    assert p.success and ti.success
    assert p.harmonics.shape == (8, 4)
    for j in range(4):   # x, y of both contacts (fundamentals)
        assert abs(p.harmonics[1, j] - ti.harmonics[1, j]) <= 1e-3 * abs(ti.harmonics[1, 0])
    assert abs(p.harmonics[3, 0] - ti.harmonics[3, 0]) <= 1e-3 * abs(ti.harmonics[1, 0])


@pytest.mark.parametrize("freq", [0.95, 1.1, 1.3])
def test_time_varying_normal_load_with_separation(sys1, freq):
    """n(t) = 1 + 1.3 cos(omega t): separated for 22% of each period (n <= 0, zero force).
    MHB H = 9, S = 512 vs the time integration (2048 steps) to 2e-3: the slip limit is
    exact at the samples and a drop is a radial return, but a rising limit is taken at
    the interval's end (first order, O(h dn/dt)): measured deviations 1e-4 .. 1.6e-3 at
    S = 256, falling like 1/S (and the TI's like h) (docs/mhb.md)."""
    c = _contact(sys1, [1.0, 1.3])
    p = mhb_point(sys1, c, freq, harmonics=9, samples=512)
    assert p.success and p.regime == "separating"
    ti = time_integrate_contacts(sys1, c, freq, steps_per_period=2048)
    assert ti.success
    assert p.amp_x == pytest.approx(ti.amp_x, rel=2e-3)
    assert abs(p.harmonics[2, 0] - ti.harmonics[2, 0]) <= 2e-3 * ti.amp_x   # even harmonics now
    assert abs(p.harmonics[0, 0] - ti.harmonics[0, 0]) <= 2e-3 * ti.amp_x
    # zero force while separated (TI trajectory and AFT samples)
    th = 2 * np.pi * np.arange(ti.t.size) / ti.t.size
    sep = 1.0 + 1.3 * np.cos(th) <= 0
    assert np.all(ti.f[sep] == 0.0) and np.any(ti.f[~sep] != 0.0)
    F, f, info = aft_forces(c, p.harmonics[:, :2], samples=512)
    th = 2 * np.pi * np.arange(512) / 512
    assert np.all(f[1.0 + 1.3 * np.cos(th) <= 0] == 0.0)
    assert np.all(np.hypot(f[:, 0], f[:, 1]) <= 0.5 * np.maximum(1.0 + 1.3 * np.cos(th), 0) * (1 + 1e-12))
    assert p.energy_per_cycle > 0


# ---------------------------------------------------------------- continuation
def test_sweep_with_continuation_and_result_fields(sys1):
    f = frequency_grid(0.95, 1.25, 0.005)
    r = multi_harmonic_balance(sys1, 2.0, f, harmonics=5, samples=128)
    assert r.success and r.on_grid.sum() >= f.size
    assert r.harmonics == 5 and r.samples == 128
    # the peak: time integration puts it at 1.0988 Hz, 0.1190 m (docs/table2.md,
    # single-term HB: 1.0959 Hz, 0.1202 m)
    assert len(r.peaks) == 1 and r.peaks[0].refined
    assert r.peaks[0].freq_hz == pytest.approx(1.0988, abs=1.5e-3)
    assert r.peaks[0].amp_x == pytest.approx(0.1190, rel=2e-3)
    d = r.to_dict()
    st = harmonic_balance(sys1, 2.0, f[:3], provider=EXACT).to_dict()
    assert set(st) <= set(d) and d["harmonics"] == 5
    assert len(d["harmonic_amp_x"]) == len(d["freq_hz"]) and len(d["harmonic_amp_x"][0]) == 6
    pt = r.at(1.1)[0]
    # modal harmonics reproduce the contact harmonics
    np.testing.assert_allclose(pt.modal_harmonics @ sys1.mode_shape, pt.harmonics, atol=1e-12)
    assert pt.amp_x_p2p >= pt.amp_x * 0.9


def test_model_from_file_sweep(sys1, tmp_path):
    """ModalSystem.from_file + contacts=None: the file's two contacts."""
    s = ModalSystem.from_file(example_path("two_contacts.json"))
    f = frequency_grid(1.2, 1.3, 0.01)
    r = multi_harmonic_balance(s, None, f, harmonics=3, samples=64)
    assert r.success and len(r.contacts) == 2 and r.normal_load == [2.0, 1.0]


# ------------------------------------------------------------------- bad input
def test_bad_input(sys1):
    f = frequency_grid(1.0, 1.1, 0.01)
    with pytest.raises(FrictionInputError, match="`harmonics`"):
        multi_harmonic_balance(sys1, 2.0, f, harmonics=0)
    with pytest.raises(FrictionInputError, match="`samples`"):
        multi_harmonic_balance(sys1, 2.0, f, harmonics=5, samples=16)
    with pytest.raises(FrictionInputError, match="increasing"):
        multi_harmonic_balance(sys1, 2.0, f[::-1])
    with pytest.raises(FrictionInputError, match="`contacts` must be given"):
        multi_harmonic_balance(sys1, None, f)
    bad = ModalContact(np.ones((3, 2)), 20.0, 0.5, 1.0)
    with pytest.raises(FrictionInputError, match=r"`contacts\[0\].mode_shape` must have one row per mode"):
        multi_harmonic_balance(sys1, [bad], f)
    with pytest.raises(FrictionInputError, match=r"`contacts\[1\]` must be a ModalContact"):
        multi_harmonic_balance(sys1, [_contact(sys1, 1.0), 2.0], f)
    with pytest.raises(FrictionInputError, match="ModalSystem"):
        multi_harmonic_balance(None, 2.0, f)
    with pytest.raises(FrictionInputError, match="normal_load` must be >= 0"):
        multi_harmonic_balance(sys1, -1.0, f)
    with pytest.raises(FrictionInputError, match="steps_per_period"):
        time_integrate_contacts(sys1, 2.0, 1.0, steps_per_period=8)


#: amp_x on the grid 1.0, 1.05, ..., 1.6 Hz and the two peaks (Hz, m) of the three-contact
#: sweep of ``test_three_contact_sweep_unchanged_by_lapack``, computed at commit 7621ff7 with the
#: hand-written Gaussian elimination that LAPACK replaced (issue 20); 56 points, no fold.
THREE_CONTACT_AMP = [0.043250902656527285, 0.04757834358794131, 0.05846867450060651, 0.09638714051066023,
                     0.09722960248901026, 0.09005219265406707, 0.08093894980261651, 0.0728635002074662,
                     0.07032585025368032, 0.07164768103485294, 0.07217956779189083, 0.07152323407768937,
                     0.06914322379476569]
THREE_CONTACT_PEAKS = [(1.1774479978840344, 0.09875837543368148), (1.497203497342453, 0.07218284296397881)]


@pytest.mark.parametrize("space", ["contact", "modal"])
def test_three_contact_sweep_unchanged_by_lapack(sys1, space):
    """The LAPACK Newton and tangent solves trace the same branch as the former elimination:
    same points, amplitudes and peaks to 1e-9 relative (both converge to the Newton tolerance
    1e-10 on the dimensionless residual; they agreed to 1e-15 when pinned).  The modal-space
    formulation (2 modes < 6 contact coordinates: the default here) reaches the same grid
    amplitudes and peaks to 1e-9; its continuation steps between grid points differ."""
    cs = [_contact(sys1, 2.0), _second(sys1),
          ModalContact(np.array([[-0.3, 0.4], [0.6, 0.1]]), 10.0, 0.3, 0.5, name="root")]
    r = multi_harmonic_balance(sys1, cs, frequency_grid(1.0, 1.6, 0.05), harmonics=3, samples=64,
                               space=space)
    assert r.success and not r.folds_hz
    assert len(r.points) == 56 or space == "modal"
    np.testing.assert_allclose([p.amp_x for p in r.points if p.on_grid], THREE_CONTACT_AMP, rtol=1e-9)
    np.testing.assert_allclose([(p.freq_hz, p.amp_x) for p in r.peaks], THREE_CONTACT_PEAKS, rtol=1e-9)
