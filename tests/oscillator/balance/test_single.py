"""Tests of oscillator.balance.single (single-term HB with continuation)."""

import math

import numpy as np
import pytest

from contact import FrictionInputError
from contact.ellipse import describing_function
from oscillator.balance._hb_kernels import hb_axes, hb_force
from oscillator.balance.describing import ExactProvider, PathProvider
from oscillator.balance.single import HBProblem, frequency_grid, harmonic_balance, hb_point
from oscillator.model import STUCK, ContactSpec, ModalSystem, decompose_ellipse
from oscillator.timeint import time_integrate

EXACT = ExactProvider()


@pytest.fixture(scope="module")
def sys1():
    return ModalSystem.yang_menq()


# ------------------------------------------------------------ linear limits
@pytest.mark.parametrize("load", [0.0, STUCK])
def test_linear_limits_exact(sys1, load):
    f = frequency_grid()
    r = harmonic_balance(sys1, load, f)
    assert r.success and r.on_grid.sum() == f.size
    g = r.on_grid
    ref = sys1.free_response(r.freq_hz[g]) if load == 0.0 else sys1.stuck_response(r.freq_hz[g])
    # closed-form complex FRF, to round-off
    np.testing.assert_allclose(r.X[g], ref[:, 0], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(r.Y[g], ref[:, 1], rtol=1e-10, atol=1e-14)
    assert set(r.regime) == ({"free"} if load == 0.0 else {"stuck"})


@pytest.mark.parametrize("load,table2", [
    # Table 2 of the paper, first and last rows: aspect ratio (resonance Hz)
    (0.0, [(0.08, 0.90), (0.12, 1.10)]),
    (STUCK, [(0.12, 1.35), (0.16, 1.49)]),
])
def test_linear_peaks_and_table2_rows(sys1, load, table2):
    r = harmonic_balance(sys1, load, frequency_grid())
    assert len(r.peaks) == 2 and all(p.refined for p in r.peaks)
    # refined peak == maximum of the closed form (dense scan, golden-section-free check)
    for pk in r.peaks:
        ff = np.linspace(pk.freq_hz - 2e-3, pk.freq_hz + 2e-3, 40001)
        ax = np.abs((sys1.free_response(ff) if load == 0.0 else sys1.stuck_response(ff))[:, 0])
        assert pk.freq_hz == pytest.approx(ff[np.argmax(ax)], abs=2e-7)
        assert pk.amp_x == pytest.approx(ax.max(), rel=1e-10)
    # the paper prints 2 decimals: frequencies +-0.005 Hz.  Its aspect ratios are
    # read at those rounded frequencies, where b/a changes by up to 0.002 per
    # 0.001 Hz (stuck, 1.35 Hz: 0.115 at the true peak 1.3481 Hz, 0.118 at
    # 1.35 Hz): +-0.01
    for pk, (lam, fr) in zip(r.peaks, table2):
        assert pk.freq_hz == pytest.approx(fr, abs=0.005)
        assert pk.aspect_ratio == pytest.approx(lam, abs=0.01)


# ----------------------------------------------------- the friction force
def _force_direct(ub, df):
    """eq. (16) in the principal axes, rotated back (independent of the T-form)."""
    e = decompose_ellipse(ub)
    Ft = np.exp(1j * e.phase) * np.array([df.fs_u + 1j * df.fc_u, df.fc_v - 1j * df.fs_v])
    Ft[1] *= e.sense
    c, s = math.cos(e.angle), math.sin(e.angle)
    return np.array([c * Ft[0] - s * Ft[1], s * Ft[0] + c * Ft[1]]), e


@pytest.mark.parametrize("ub", [
    np.array([2.0 - 0.3j, 0.4 + 1.1j]),     # clockwise, stick-slip
    np.array([2.0 - 0.3j, -0.4 - 1.1j]),    # counter-clockwise mirror
    np.array([3.0 + 0.0j, 0.0 - 2.5j]),     # CCW, full slip (b > b_crit)
    np.array([0.5 + 0.2j, 0.1 - 0.3j]),     # stuck
    np.array([1.5 + 1.5j, 1.5 + 1.5j]),     # straight line at 45 deg
])
def test_force_matches_principal_axis_formula(ub):
    x = np.array([ub[0].real, ub[1].real, ub[0].imag, ub[1].imag])
    a, b = hb_axes(x)
    v, da, db = EXACT.scalar(a, b)
    F = np.zeros(2, complex)
    dF = np.zeros((4, 4))
    hb_force(x, v, da, db, F, dF)
    e = decompose_ellipse(ub)
    df = describing_function(float(e.a), float(e.b))
    Fd, _ = _force_direct(ub, df)
    np.testing.assert_allclose(F, Fd, atol=1e-12)
    # dissipated energy from the fundamental = the describing function's (W = pi (a fc_u + b fc_v))
    assert math.pi * np.imag(np.vdot(ub, F)) == pytest.approx(df.energy, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("load,freq", [(5.0, 1.3), (1.0, 0.95), (2.0, 1.1), (10.0, 1.45)])
def test_jacobian_vs_finite_differences(sys1, load, freq):
    prob = HBProblem(sys1, sys1.contact(load), EXACT)
    pt = hb_point(sys1, load, freq, provider=EXACT)
    us = 20.0 / (0.5 * load)
    base = np.array([pt.X.real, pt.Y.real, pt.X.imag, pt.Y.imag]) * us
    rng = np.random.default_rng(3)
    for x4 in (base, base * (1 + 0.1 * rng.normal(size=4)), base[[0, 1, 2, 3]] * [1, -1, 1, -1]):
        x = np.append(x4, freq)
        R, J = prob(x)
        fd = np.empty((4, 5))
        for j in range(5):
            h = 1e-5 * max(1.0, abs(x[j]))
            xp = x.copy()
            xm = x.copy()
            xp[j] += h
            xm[j] -= h
            fd[:, j] = (prob(xp)[0] - prob(xm)[0]) / (2 * h)
        # FD of a function whose DF derivatives are themselves FD (1e-5): agreement ~1e-5
        np.testing.assert_allclose(J, fd, atol=5e-5 * max(1.0, np.abs(J).max()))


def test_providers_agree(sys1):
    """Exact (with FD derivatives) vs brute-force path simulation: same solutions."""
    path = PathProvider(m=2048)
    for load, f in [(5.0, 1.39), (1.0, 0.92), (2.0, 1.1)]:
        p1 = hb_point(sys1, load, f, provider=EXACT)
        p2 = hb_point(sys1, load, f, provider=path)
        # path DF error ~4e-7 absolute (m = 2048): amplitudes agree to ~1e-6
        assert p2.amp_x == pytest.approx(p1.amp_x, rel=1e-5)
        assert p2.aspect_ratio == pytest.approx(p1.aspect_ratio, rel=1e-4, abs=1e-6)


def test_table_provider_agrees_with_exact(sys1):
    for load, f in [(5.0, 1.39), (1.0, 0.92), (2.0, 1.1), (20.0, 1.5), (0.5, 0.9)]:
        p1 = hb_point(sys1, load, f, provider=EXACT)
        p2 = hb_point(sys1, load, f, provider="table")
        # table abs error <= 1e-4 on the DF; amplified by the resonance: 1e-3 relative
        assert p2.amp_x == pytest.approx(p1.amp_x, rel=1e-3)


# ------------------------------------------------------- against the arbiter
# (normal load, frequency): off resonance, near the peaks of each curve and in
# between.  Tolerance 2% (the criterion) on the fundamental of x.
HB_TI_POINTS = [
    (0.5, 0.85), (0.5, 0.9), (0.5, 1.1), (0.5, 1.5),
    (1.0, 0.92), (1.0, 1.0), (1.0, 1.12), (1.0, 1.4),
    (2.0, 0.9), (2.0, 1.1), (2.0, 1.26), (2.0, 1.6),
    (5.0, 1.26), (5.0, 1.39), (5.0, 1.46), (5.0, 1.6),
    (10.0, 1.31), (10.0, 1.4), (10.0, 1.52),
    (15.0, 1.32), (15.0, 1.51), (20.0, 1.33), (20.0, 1.5),
]


@pytest.mark.parametrize("load,freq", HB_TI_POINTS)
def test_hb_matches_time_integration(sys1, load, freq):
    hb = hb_point(sys1, load, freq, provider=EXACT)
    ti = time_integrate(sys1, load, freq)
    assert ti.success and hb.success
    assert hb.amp_x == pytest.approx(ti.amp_x, rel=0.02)
    # the friction dissipation of the fundamental is close to the TI's
    assert hb.energy_per_cycle == pytest.approx(ti.energy_per_cycle, rel=0.05)


def test_known_single_harmonic_error_on_slip_onset_flank(sys1):
    """n = 2, 1.04 Hz: the steep flank where slip sets in; single-term HB is off by ~4.5%.

    Documented in docs/table2.md (HB vs TI).  The time integration is converged
    (1024 vs 4096 steps per period agree to 3e-5) and the HB solution is
    confirmed with the independent path provider: this is the truncation to
    one harmonic (the force has a 15% third harmonic there), not a bug.
    """
    hb = hb_point(sys1, 2.0, 1.04, provider=EXACT)
    ti = time_integrate(sys1, 2.0, 1.04)
    dev = hb.amp_x / ti.amp_x - 1
    assert 0.02 < dev < 0.06


# ------------------------------------------------------------- bad input
def test_bad_input(sys1):
    f = frequency_grid(1.0, 1.1, 0.01)
    with pytest.raises(FrictionInputError, match="isotropic"):
        harmonic_balance(sys1, ContactSpec(np.array([[20.0, 1.0], [1.0, 10.0]]), 0.5, 5.0), f)
    with pytest.raises(FrictionInputError, match="increasing"):
        harmonic_balance(sys1, 5.0, f[::-1])
    with pytest.raises(FrictionInputError, match="`freqs_hz`"):
        harmonic_balance(sys1, 5.0, [])
    with pytest.raises(FrictionInputError, match="`freqs_hz`"):
        harmonic_balance(sys1, 5.0, [1.0, np.nan])
    with pytest.raises(FrictionInputError, match="`provider`"):
        harmonic_balance(sys1, 5.0, f, provider="magic")
    with pytest.raises(FrictionInputError, match="ModalSystem"):
        harmonic_balance(None, 5.0, f)
    with pytest.raises(FrictionInputError, match="`normal_load`"):
        harmonic_balance(sys1, -1.0, f)
    with pytest.raises(FrictionInputError, match="`fmax` must be > fmin"):
        frequency_grid(1.0, 0.5, 0.01)


def test_result_containers(sys1):
    r = harmonic_balance(sys1, 5.0, frequency_grid(1.2, 1.5, 0.01), provider=EXACT)
    assert r.success
    d = r.to_dict()
    assert d["normal_load"] == 5.0 and len(d["freq_hz"]) == 31
    assert {"freq_hz", "amp_x", "aspect_ratio"} <= set(d["peaks"][0])
    pts = r.at(1.3)
    assert len(pts) == 1 and pts[0].on_grid
    p = pts[0]
    # modal amplitudes reproduce the contact displacement
    np.testing.assert_allclose(sys1.mode_shape.T @ p.modal_amplitudes, [p.X, p.Y], rtol=1e-10)
    assert p.regime in ("stuck", "stick-slip", "slip")
    assert p.a_bar == pytest.approx(p.a * 20 / 2.5)
