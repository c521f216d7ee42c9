"""Tests of oscillator.balance.nlmode: nonlinear modes (EPMC backbones)."""

import dataclasses
import math

import numpy as np
import pytest
from _support.finite_differences import fd_jacobian
from hypothesis import given, settings
from hypothesis import strategies as st

from contact import FrictionInputError
from contact.closed_forms import closed_form_1d
from oscillator import multi_harmonic_balance, nonlinear_mode
from oscillator.balance.nlmode import EPMCProblem
from oscillator.model import ModalSystem
from oscillator.model.contacts import resolve_contacts
from oscillator.model.examples import example_path
from oscillator.timeint import time_integrate_contacts
from oscillator.timeint.contacts import contacts_initial_state


@pytest.fixture(scope="module")
def table1():
    return ModalSystem.from_file(example_path("table1.json"))


@pytest.fixture(scope="module")
def table1_3d():
    return ModalSystem.from_file(example_path("table1_3d.json"))


@pytest.fixture(scope="module")
def backbone0(table1):
    """Mode 0 of Table 1, H = 7, from deep stick to full slip (shared by the checks)."""
    return nonlinear_mode(table1, 0, [1e-3, 20.0], points=100, harmonics=7)


def _closed_form(a):
    """EPMC at H = 1 of mode 0 of Table 1 in closed form (eqs. 28-29 of Yang & Menq 1998).

    Mode 0 moves the contact along (1, 1): a straight line (b = 0) of amplitude
    ``|phi| a``, ``|phi|^2 = 2``; ``a_bar = k |phi| a / (mu n)``; the fundamental of the
    friction force is ``mu n (fs cos - fc sin)``, so ``k_eq = k fs / a_bar`` and
    ``c_eq omega = k fc / a_bar`` along the line, ``|phi|^2`` of them in the modal equation.
    """
    k, mu, n, m, w0, z0 = 20.0, 0.5, 2.0, 1.0, 2 * math.pi * 0.9, 0.02
    ab = k * math.sqrt(2.0) * np.asarray(a) / (mu * n)
    fs, fc = closed_form_1d(np.maximum(ab, 1.0))
    fs = np.where(ab <= 1.0, ab, fs)
    fc = np.where(ab <= 1.0, 0.0, fc)
    om = np.sqrt(w0 ** 2 + 2.0 * k * fs / ab / m)
    D = (2 * z0 * w0 + 2.0 * k * fc / ab / om / m) / (2 * om)
    return om, D


AMPS = [0.02, 0.08, 0.5, 5.0]  # a_bar = 0.57 (stuck), 2.3, 14, 141


# ------------------------------------------------------------ the residual
@pytest.mark.parametrize("case", ["table1 H=3", "3D H=2", "two contacts H=2"])
def test_jacobian_vs_finite_differences(table1, table1_3d, case):
    system = {"table1 H=3": table1, "3D H=2": table1_3d,
              "two contacts H=2": ModalSystem.from_file(example_path("two_contacts.json"))}[case]
    H = int(case[-1])
    prob = EPMCProblem(system, resolve_contacts(system, None), 0, H, 64)
    x = prob.linear_x(0.2)
    rng = np.random.default_rng(1)
    x[:-1] += 0.02 * rng.standard_normal(x.size - 1) * np.maximum(np.abs(x[:-1]), 0.1)
    R, J = prob(x)
    Jn = fd_jacobian(lambda z: prob(z)[0], x, 1e-7)
    # central differences: truncation O(h^2) plus rounding 1e-16 / h on entries of order 10
    assert np.max(np.abs(J - Jn)) <= 1e-6 * max(1.0, np.max(np.abs(J)))


def test_stuck_limit_is_the_stuck_linear_mode(table1, backbone0):
    # stuck: omega^2 = omega_0^2 + |phi|^2 k / m exactly, D = zeta_0 omega_0 / omega
    f_st = table1.natural_frequencies(stuck=True)[0]
    p = backbone0.points[0]
    assert p.contact_regimes == ["stuck"]
    assert p.freq_hz == pytest.approx(f_st, rel=1e-12)
    assert backbone0.linear_freq_hz == pytest.approx(f_st, rel=1e-12)
    assert p.damping_ratio == pytest.approx(0.02 * 0.9 / f_st, rel=1e-10)
    assert p.friction_energy_per_cycle == pytest.approx(0.0, abs=1e-12 * p.energy_per_cycle)


def test_decay_damping_ratio(table1, backbone0):
    # stuck (a linear mode): E = m omega^2 a^2 / 2 (rounding and eps^2 = 1e-8 of the central
    # difference), D_E = D; in slip D_E > D (E grows slower than a^2 with the slider's
    # stored energy capped; measured +0.01 % at a = 20, +34 % at 0.09) and dE/d(ln a) from
    # the continuation's tangent is that of the energies of the points (central differences
    # of ln E on the grid, step 0.1 in ln a: measured within 1e-4 above a = 1)
    om = 2 * math.pi * backbone0.freq_hz
    E = np.array([p.mechanical_energy for p in backbone0.points])
    a, D, DE = backbone0.modal_amplitude, backbone0.damping_ratio, backbone0.decay_damping_ratio
    st = [p.contact_regimes == ["stuck"] for p in backbone0.points]
    assert np.allclose(E[st], 0.5 * om[st] ** 2 * a[st] ** 2, rtol=1e-9)
    assert np.allclose(DE[st], D[st], rtol=1e-6)
    assert np.all(DE[~np.array(st)] > D[~np.array(st)])
    la = np.log(a)
    fd = backbone0.energy_per_cycle / (2 * math.pi * E * np.gradient(np.log(E), la))  # ln E: ~linear
    big = a > 1.0
    assert np.max(np.abs(fd[big][1:-1] / DE[big][1:-1] - 1)) <= 5e-4
    # the tangent solved from the Jacobian (no continuation): the stuck linear mode is a solution
    prob = EPMCProblem(table1, resolve_contacts(table1, None), 0, 3, 64)
    x = prob.linear_x(1e-3)
    p = prob.point(x, 0.0, 0, True)
    assert p.decay_damping_ratio == pytest.approx(p.damping_ratio, rel=1e-6)
    assert p.mechanical_energy == pytest.approx(0.5 * (2 * math.pi * p.freq_hz * 1e-3) ** 2, rel=1e-9)


def test_points_at_the_requested_amplitudes(backbone0):
    a = backbone0.modal_amplitude
    assert backbone0.success and a.size == 100
    assert a[0] == 1e-3 and a[-1] == 20.0
    assert np.allclose(a, np.geomspace(1e-3, 20.0, 100), rtol=1e-14)
    for p in backbone0.points:
        assert p.success and p.residual <= 1e-10 * max(1.0, p.modal_amplitude * 30)
        q1 = p.modal_harmonics[1, 0]
        assert q1.real == pytest.approx(p.modal_amplitude, rel=1e-14) and q1.imag == 0.0
        assert p.harmonic_content[1] == pytest.approx(1.0)
    # energy: the injected energy = viscous + friction dissipation (the balance of xi)
    for p in backbone0.points[::9]:
        m = 1.0
        visc = math.pi * 2 * math.pi * p.freq_hz * 2 * 0.02 * (2 * math.pi * np.array([0.9, 1.1])) @ (
            np.sum(np.arange(8)[:, None] ** 2 * m * np.abs(p.modal_harmonics) ** 2, axis=0))
        assert p.energy_per_cycle == pytest.approx(visc + p.friction_energy_per_cycle, rel=1e-8)


def test_a_single_far_amplitude(table1):
    """One amplitude beyond the stick limit (about 0.035): the continuation stopped at the slip
    onset ("step size below ds_min") with steps too long from the stuck start; hidden grid values
    a factor 2 apart now carry it there.  The same point as with an amplitude grid (both converge
    to the Newton tolerance 1e-10: 1e-9 relative)."""
    one = nonlinear_mode(table1, 0, [0.07], contacts=2.0, harmonics=5)
    two = nonlinear_mode(table1, 0, [0.01, 0.07], contacts=2.0, harmonics=5)
    assert one.success and two.success and one.modal_amplitude.tolist() == [0.07]
    assert one.freq_hz[0] == pytest.approx(two.freq_hz[1], rel=1e-9)
    assert one.damping_ratio[0] == pytest.approx(two.damping_ratio[1], rel=1e-9)


# ------------------------------------------- H = 1 against the closed form
def test_h1_describing_functions_match_closed_form(table1):
    # the describing-function path with the exact functions: only Newton's tolerance remains
    r = nonlinear_mode(table1, 0, AMPS, harmonics=1, method="df", provider="exact")
    assert r.success
    om, D = _closed_form(r.modal_amplitude)
    assert np.max(np.abs(2 * math.pi * r.freq_hz / om - 1)) <= 1e-8
    assert np.max(np.abs(r.damping_ratio / D - 1)) <= 1e-8
    assert [p.contact_regimes[0] for p in r.points] == ["stuck"] + ["stick-slip"] * 3


def test_h1_aft_matches_closed_form_to_the_sampling_error(table1):
    # AFT: the sampled path is a polygon, an O(S^-2) error of the force coefficients;
    # measured max relative errors (frequency, damping ratio) over 0.02..20:
    # S = 64: 3.8e-5, 4.3e-4; S = 256: 3.9e-6, 4.0e-5; S = 1024: 2.6e-7, 3.0e-6
    r = nonlinear_mode(table1, 0, AMPS, harmonics=1, samples=256)
    om, D = _closed_form(r.modal_amplitude)
    assert np.max(np.abs(2 * math.pi * r.freq_hz / om - 1)) <= 1e-5
    assert np.max(np.abs(r.damping_ratio / D - 1)) <= 1e-4
    assert np.max(np.abs(2 * math.pi * r.freq_hz / om - 1)) > 1e-9  # it is the AFT's, not exact


# ----------------------------------------- backbone vs forced response peaks
@pytest.mark.parametrize("force", [0.3, 1.0, 3.0, 10.0])
def test_forced_peaks_lie_on_the_backbone(table1, backbone0, force):
    # mode 0 alone forced: its contact motion is along (1, 1), mode 1 (along (1, -1)) is not
    # coupled, so the peak of |X| is the peak of |q_0|
    s = dataclasses.replace(table1, force_amplitude=np.array([force, 0.0]))
    r = multi_harmonic_balance(s, None, np.linspace(0.8, 1.6, 81), harmonics=5)
    pk = max(r.peaks, key=lambda p: p.amp_x)
    a = pk.amp_x
    la = np.log(backbone0.modal_amplitude)
    fb = np.interp(math.log(a), la, backbone0.freq_hz)
    Db = np.interp(math.log(a), la, backbone0.damping_ratio)
    E = math.exp(np.interp(math.log(a), la, np.log(backbone0.energy_per_cycle)))
    # the 0.5 %; measured 0.17 %, 0.22 %, 0.09 %, 0.04 %
    assert abs(pk.freq_hz / fb - 1) <= 5e-3
    # energy balance at resonance: the excitation's work pi F a is the dissipation E(a);
    # the peak of |X| is off the phase resonance by a relative O(D) (measured 0.53 D at F = 0.3)
    assert abs(E / (math.pi * a * force) - 1) <= Db


@pytest.mark.parametrize("force", [1.0, 3.0, 10.0])
def test_forced_peaks_lie_on_the_backbone_3d(table1_3d, force):
    # table1_3d mode 1 forced: the normal components couple mode 0 in, so the amplitude is
    # q_1's fundamental at the grid point of its largest value (grid 0.0005 Hz, 0.04 %)
    bb = nonlinear_mode(table1_3d, 1, [1e-2, 10.0], points=40, harmonics=5)
    s = dataclasses.replace(table1_3d, force_amplitude=np.array([0.0, force]))
    r = multi_harmonic_balance(s, None, np.linspace(1.1, 1.25, 301), harmonics=5, refine_peaks=False)
    qa = np.array([abs(p.modal_harmonics[1, 1]) for p in r.points])
    i = int(np.argmax(qa))
    a, f = qa[i], r.points[i].freq_hz
    la = np.log(bb.modal_amplitude)
    fb = np.interp(math.log(a), la, bb.freq_hz)
    Db = np.interp(math.log(a), la, bb.damping_ratio)
    E = math.exp(np.interp(math.log(a), la, np.log(bb.energy_per_cycle)))
    # measured: 0.09 %, 0.04 %, 0.07 % (F = 0.3, D = 10 %, where the peak sits on the steep
    # stick-slip transition, is 7 % off: not light damping); energy 4.1 %, 0.9 %, 0.4 %
    assert abs(f / fb - 1) <= 5e-3
    assert abs(E / (math.pi * a * force) - 1) <= Db


# ----------------------------------------------- backbone vs free decay (TI)
def _half_ranges(t, y):
    """(time of each maximum, half the range to the next minimum) by parabolic interpolation:
    the range removes the offset a slipped (then stuck) contact leaves and the mean of a 3D one."""
    dt = t[1] - t[0]

    def ext(z):
        j = np.flatnonzero((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:])) + 1
        y0, y1, y2 = z[j - 1], z[j], z[j + 1]
        d = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
        return t[j] + d * dt, y1 - 0.25 * (y0 - y2) * d

    tx, vx = ext(y)
    tn, vn = ext(-y)
    out = [(tk, 0.5 * (v + vn[np.flatnonzero(tn > tk)[0]])) for tk, v in zip(tx, vx) if np.any(tn > tk)]
    return np.array(out)


def _slow_flow_cycle(la, om, D, l0):
    """One cycle of the backbone's slow flow from ``ln a = l0``: ``d(ln a)/dt = -omega D``,
    ``d(phase)/dt = omega sqrt(1 - D^2)`` (both exact for a linear mode), the backbone
    interpolated linearly in ``ln a``; returns (period [s], decrement of ``ln a``)."""
    lv = np.linspace(l0, l0 - 3.0, 30001)
    w, Dl = np.interp(lv, la, om), np.interp(lv, la, D)
    step = lv[0] - lv[1]

    def cum(g):
        return np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * step)])

    tt, ph = cum(1.0 / (w * Dl)), cum(np.sqrt(1.0 - Dl ** 2) / Dl)
    return float(np.interp(2 * math.pi, ph, tt)), float(l0 - np.interp(2 * math.pi, ph, lv))


def _free_decay_errors(system, mode, a0, cycles):
    """Free decay (``time_integrate_contacts``, no forcing) from the H = 7 backbone point at
    ``a0``, the second window of ``cycles`` cycles (2048 steps per cycle): per cycle (maximum
    to maximum of ``q_K``) the relative errors of the period and of the decrement of ``ln a``
    against the backbone's slow flow with ``decay_damping_ratio`` and with ``damping_ratio``,
    ``a`` from the half range of ``q_K`` through the backbone's half range."""
    bb = nonlinear_mode(system, mode, [1e-3, a0], points=120, harmonics=7)
    assert bb.success
    pt = bb.points[-1]
    E = np.exp(1j * np.outer(np.arange(8), np.linspace(0, 2 * np.pi, 4096, endpoint=False)))
    half = np.array([np.ptp(np.real(p.modal_harmonics[:, mode] @ E)) / 2 for p in bb.points])
    la, om = np.log(bb.modal_amplitude), 2 * math.pi * bb.freq_hz
    free = dataclasses.replace(system, force_amplitude=np.zeros(system.n_modes))
    f0, nper = pt.freq_hz / cycles, 2048 * cycles
    # the backbone point at its own frequency (``initial=pt`` would place q(-h) at f0)
    init = contacts_initial_state(free, resolve_contacts(free, None), pt, 2 * math.pi * pt.freq_hz,
                                  1.0 / (f0 * nper))
    r = time_integrate_contacts(free, None, f0, steps_per_period=nper, min_periods=2, max_periods=2,
                                tol=1e-300, initial=init)
    R = _half_ranges(r.t, r.q[:, mode])
    lk = np.interp(np.log(R[:, 1]), np.log(half), la)
    assert R.shape[0] >= 2 and lk[0] < la[-1]  # inside the backbone's range
    out = []
    for k in range(R.shape[0] - 1):
        T, dl = R[k + 1, 0] - R[k, 0], lk[k] - lk[k + 1]
        row = [math.exp(lk[k]), dl]
        for D in (bb.decay_damping_ratio, bb.damping_ratio):
            Tp, dp = _slow_flow_cycle(la, om, D, lk[k])
            row += [T / Tp - 1, dl / dp - 1]
        out.append(row)
    return np.array(out)  # a, decrement, (period, decrement) errors with D_E, then with D


@pytest.mark.parametrize("model, mode, a0, cycles", [
    ("table1.json", 0, 15.0, 3), ("table1.json", 0, 5.0, 3), ("table1.json", 0, 2.5, 3),
    ("table1.json", 0, 1.6, 3), ("table1.json", 1, 5.0, 4),
    ("table1_3d.json", 1, 5.0, 4), ("table1_3d.json", 1, 2.0, 3), ("table1_3d.json", 0, 5.0, 3)])
def test_free_decay_from_the_backbone_matches_it(model, mode, a0, cycles):
    """The issue's check (1 %, H = 7), per cycle of the free decay against the backbone's slow
    flow with its decay damping ratio ``D_E`` (the energy balance; ``docs/nlmode.md``).

    The extraction itself: on a stuck (linear) decay it agrees to < 1e-5 (measured; the starts
    below 0.5 on Table 1 mode 0 reach stick in the first window).  Measured errors of period /
    decrement: Table 1 mode 0 from 15, 5, 2.5 (D_E = 2.3 - 5.6 %): 0.005 - 0.03 % / 0.01 -
    0.14 %; from 1.6 (the cycle 0.38 -> 0.19, D_E = 11 %, the amplitude halves): 0.65 % /
    0.70 %; mode 1 from 5: 0.01 % / 0.03 - 0.04 %; table1_3d mode 1 from 5 and 2: 0.05 -
    0.08 % / 0.01 - 0.05 %, mode 0 from 5: 0.08 % / 0.14 %.  Beyond a decrement of about 0.7
    per cycle (the amplitude more than halves) or across the stick limit the slow flow of a
    periodic backbone no longer describes one cycle: Table 1 mode 0, the cycles 0.17 -> 0.05
    (D = 19 %) 5 % / 4 % and 0.071 -> 0.034 (into stick) 4 % / 11 % off (docs/nlmode.md).
    """
    e = _free_decay_errors(ModalSystem.from_file(example_path(model)), mode, a0, cycles)
    assert np.all(e[:, 1] <= 0.7)  # inside the stated bound
    assert np.max(np.abs(e[:, 2:4])) <= 0.01
    if model == "table1_3d.json" or a0 <= 2.5:
        # EPMC's D = xi / (2 omega) is not the decay's there: D_E / D = 4 <T> / (dE/d ln a),
        # 1 for a linear mode; on the 3D orbit 2 <T> / E = 1.02 (the contact's), in the
        # stick-slip transition E(a) is far from a^2; measured 2.5 - 3.5 % (3D), 1.9 % and
        # 9 % (Table 1 from 2.5 and 1.6)
        assert np.min(np.abs(e[:, 5])) > 0.015


@settings(deadline=None, max_examples=8)
@given(st.integers(-6, 6), st.floats(0.1, 10.0))
def test_coulomb_homogeneity(table1, p2, c):
    # a linear structure with Coulomb contacts is homogeneous: mu n and the amplitude scaled
    # together leave frequency and damping ratio unchanged (exactly for c a power of two: the
    # scales are powers of two; to the Newton tolerance otherwise)
    c = c * 2.0 ** p2
    amps = np.array([0.01, 0.1, 1.0])
    ref = nonlinear_mode(table1, 0, amps, harmonics=3, samples=64)
    cts = [ct.with_normal_load(2.0 * c) for ct in table1.contacts]
    r = nonlinear_mode(table1, 0, amps * c, contacts=cts, harmonics=3, samples=64)
    assert r.success and ref.success
    assert r.freq_hz == pytest.approx(ref.freq_hz, rel=1e-9)
    assert r.damping_ratio == pytest.approx(ref.damping_ratio, rel=1e-8)
    assert r.energy_per_cycle == pytest.approx(ref.energy_per_cycle * c ** 2, rel=1e-8)


# ----------------------------------------------------------- 3D and input
def test_3d_backbone_opens(table1_3d):
    r = nonlinear_mode(table1_3d, 1, [1e-3, 10.0], points=6, harmonics=5)
    assert r.success
    assert r.points[0].contact_regimes == ["stuck"] and r.points[0].open_fraction == [0.0]
    assert r.points[-1].contact_regimes == ["separating"] and r.points[-1].open_fraction[0] > 0.3
    # the normal components couple the modes: the modal damping is no longer proportional and
    # the damped linear mode's frequency is off the undamped one by O(zeta^2) (measured 7e-6)
    assert r.points[0].freq_hz == pytest.approx(r.linear_freq_hz, rel=1e-4)
    assert r.points[-1].force_harmonics[0, 2].real > 0  # the mean normal force n, not n - n0


def test_mixing_contacts_the_backbone_ends_at_its_free_mode():
    # two_contacts.json: the anisotropic root contact mixes the two modes about 45 degrees when
    # stuck; the stuck mode with the larger q_0 component is the upper one, whose backbone ends
    # at the free mode 1 (q_0 -> 0: the q_0 amplitude folded back and the branch left the band).
    # The stuck mode continued from the free one (oscillator.balance.nlmode.stuck_mode) ends
    # at its free mode: 0.9 and 1.1 Hz at a = 100 (measured 0.9000, 1.1000; D -> zeta_0)
    system = ModalSystem.from_file(example_path("two_contacts.json"))
    r = [nonlinear_mode(system, K, [1e-3, 100.0], points=4, harmonics=3, samples=64) for K in (0, 1)]
    assert all(x.success for x in r)
    assert r[0].linear_freq_hz < r[1].linear_freq_hz
    assert r[0].points[-1].freq_hz == pytest.approx(0.9, rel=2e-3)
    assert r[1].points[-1].freq_hz == pytest.approx(1.1, rel=2e-3)
    assert r[0].points[-1].damping_ratio == pytest.approx(0.02, rel=0.05)


def test_time_varying_normal_load_is_refused():
    system = ModalSystem.from_file(example_path("varying_load.json"))
    with pytest.raises(FrictionInputError, match=r"`contacts\[0\]\.normal_load` must be constant"):
        nonlinear_mode(system, 0, [0.01, 1.0])


def test_failure_keeps_the_points_reached(table1):
    r = nonlinear_mode(table1, 0, [1e-3, 10.0], points=5, tol=1e-17)  # below the residual's rounding
    assert not r.success and "ds_min" in r.message
    assert 1 <= len(r.points) < 5 and r.points[0].modal_amplitude == 1e-3


@pytest.mark.parametrize("kw, match", [
    (dict(mode=2), "`mode` must be < the number of modes 2"),
    (dict(mode=-1), "mode"),
    (dict(amplitudes=[1.0, 0.5]), "`amplitudes` must be increasing"),
    (dict(amplitudes=[0.0, 1.0]), "`amplitudes` must be finite modal amplitudes > 0"),
    (dict(amplitudes=[0.1, np.nan]), "`amplitudes` must be finite"),
    (dict(method="x"), "`method` must be one of"),
    (dict(method="df", harmonics=3), "`harmonics` must be 1 with method 'df'"),
    (dict(points=5, amplitudes=[0.1, 0.2, 0.3]), "`points` needs two `amplitudes`"),
    (dict(harmonics=0), "harmonics"),
])
def test_invalid_input(table1, kw, match):
    args = dict(mode=0, amplitudes=[0.01, 1.0])
    args.update(kw)
    with pytest.raises(FrictionInputError, match=match):
        nonlinear_mode(table1, args.pop("mode"), args.pop("amplitudes"), **args)
