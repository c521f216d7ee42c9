"""Hill stability of multi-harmonic balance points (``oscillator/balance/stability.py``, docs/mhb.md "Stability")."""

import dataclasses
import json

import numpy as np
import pytest

import oscillator as o
from contact import FrictionInputError
from oscillator.model.contacts import ModalContact
from oscillator.model.examples import example_path

#: one mode (1 Hz, 1 %) with a 3D contact that opens: softening, two folds near 1.233 and 1.247 Hz
#: (H = 7, S = 512; found by a sweep of the forcing: docs/mhb.md "Stability")
#: the packaged example with an unstable branch (docs/examples/unstable_branch.md): one mode, one 3D
#: contact that opens (kn = 40, n0 = 1); the same model as the inline one of docs/mhb.md "Stability"
SOFT = o.ModalSystem.from_file(example_path("opening_contact.json"))
SOFT_CONTACT = SOFT.contacts[0]


def test_example_is_the_documented_model():
    inline = ModalContact(np.array([[1.0, 0.0, 1.0]]), 20.0, 0.5, 0.0, "c", 1, 40.0, 1.0)
    assert (SOFT.n_modes, float(SOFT.freq_hz[0]), float(SOFT.damping_ratio[0])) == (1, 1.0, 0.01)
    np.testing.assert_array_equal(SOFT_CONTACT.mode_shape, inline.mode_shape)
    assert (SOFT_CONTACT.kn, SOFT_CONTACT.n0, SOFT_CONTACT.mu) == (40.0, 1.0, 0.5)
    np.testing.assert_array_equal(SOFT_CONTACT.k, inline.k)


@pytest.fixture(scope="module")
def soft_frf():
    return o.multi_harmonic_balance(SOFT, [SOFT_CONTACT], np.linspace(1.2, 1.3, 21), harmonics=7, samples=512,
                                    stability=True)


def test_linear_exponents_closed_form():
    """Free Table 1 (contact space) and a stuck one-mode contact (modal space): the Floquet exponents are
    the damped eigenvalues ``-zeta w +- i sqrt(w_s^2 - zeta^2 w^2)`` in closed form (``w_s^2 = w^2 +
    k phi^2 / m`` stuck); the tolerance is the rounding of a 28 x 28 eigenproblem."""
    s = o.ModalSystem.yang_menq()
    p = o.mhb_point(s, 0.0, 1.0, harmonics=3, stability=True)
    w, z = s.omega, s.damping_ratio
    ref = np.concatenate([-z * w + 1j * w * np.sqrt(1 - z ** 2), -z * w - 1j * w * np.sqrt(1 - z ** 2)])
    assert p.stable is True and p.regime == "free"
    # the representatives in |Im| <= w / 2 of the exponents, shifted by i k w (w = 2 pi 1 Hz)
    ref = ref - 2j * np.pi * np.round(ref.imag / (2 * np.pi))
    np.testing.assert_allclose(np.sort_complex(p.floquet_exponents), np.sort_complex(ref), rtol=0, atol=1e-9 * w.max())
    one = o.ModalSystem(mass=[2.0], freq_hz=[1.0], damping_ratio=[0.05], mode_shape=[[0.7, 0.2]],
                        force_amplitude=[1.0])
    q = o.mhb_point(one, "stuck", 1.3, harmonics=3, stability=True)
    w0, z0 = one.omega[0], 0.05
    ws2 = w0 ** 2 + 20.0 * (0.7 ** 2 + 0.2 ** 2) / 2.0
    lam = -z0 * w0 + 1j * np.sqrt(ws2 - (z0 * w0) ** 2)
    lam -= 2j * np.pi * 1.3 * np.round(lam.imag / (2 * np.pi * 1.3))
    np.testing.assert_allclose(np.sort_complex(q.floquet_exponents), np.sort_complex([lam, lam.conjugate()]),
                               rtol=0, atol=1e-9 * w0)
    np.testing.assert_allclose(np.abs(q.floquet_multipliers), np.exp(-z0 * w0 / 1.3), rtol=1e-12)
    # a friction contact that sticks over the cycle (the AFT's mean-free F_0 = 0): the same exponents
    big = o.mhb_point(one, 1e4, 1.3, harmonics=3, stability=True)
    assert big.regime == "stuck"
    np.testing.assert_allclose(big.floquet_exponents, q.floquet_exponents, rtol=0, atol=1e-9 * w0)


def test_default_costs_nothing_and_validates():
    s = o.ModalSystem.yang_menq()
    r = o.multi_harmonic_balance(s, 2.0, [1.0, 1.01], harmonics=3)
    assert all(p.stable is None and p.floquet_exponents is None for p in r.points)
    assert "stable" not in r.to_dict()
    with pytest.raises(FrictionInputError, match="`stability`"):
        o.mhb_point(s, 2.0, 1.0, harmonics=3, stability="yes")


def test_stability_changes_at_the_folds(soft_frf):
    """The branch turns twice; stability is lost and regained at the turning points (within one
    continuation step), labelled ``"fold"`` (a real multiplier crossing +1)."""
    r = soft_frf
    assert r.success and len(r.folds_hz) == 2
    f = r.freq_hz
    turns = [i for i in range(1, f.size - 1) if (f[i] - f[i - 1]) * (f[i + 1] - f[i]) < 0]
    stable = [p.stable for p in r.points]
    changes = [i for i in range(1, len(stable)) if stable[i] != stable[i - 1]]
    assert len(turns) == 2 and len(changes) == 2
    for t, c in zip(turns, changes):
        assert c - 1 <= t <= c
        assert r.points[c].stability_loss == "fold"
    assert stable[0] and stable[-1] and not stable[changes[0]]
    d = r.to_dict(grid_only=False)
    assert d["stable"] == stable and [c["kind"] for c in d["stability_changes"]] == ["fold", "fold"]
    assert list(r.stable) == stable


def test_time_integration_leaves_unstable_and_returns_to_stable(soft_frf):
    """At 1.24 Hz the three solutions: from each, perturbed by 1e-4 of its harmonics, 120 periods of
    time integration.  The unstable one leaves (amplitude off by > 1 %); the stable ones stay within the
    MHB-TI discretisation difference (2e-4 observed at 512 steps per period: bound 1e-3) and the
    perturbation decays (TI from the unperturbed point agrees to 1e-6; decay e^{-6} of 1e-4)."""
    pts = soft_frf.at(1.24)
    assert [p.stable for p in sorted(pts, key=lambda p: p.amp_x)] == [True, False, True]
    for p in pts:
        kick = dataclasses.replace(p, modal_harmonics=p.modal_harmonics * (1 + 1e-4))
        ti = o.time_integrate_contacts(SOFT, [SOFT_CONTACT], 1.24, steps_per_period=512, min_periods=120,
                                       max_periods=120, initial=kick)
        change = abs(ti.amp_x / p.amp_x - 1)
        if p.stable:
            ref = o.time_integrate_contacts(SOFT, [SOFT_CONTACT], 1.24, steps_per_period=512, min_periods=120,
                                            max_periods=120, initial=p)
            assert change < 1e-3
            assert abs(ti.amp_x / ref.amp_x - 1) < 1e-6
        else:
            assert change > 0.01


def test_cli_stability_json_and_dashed_plot(soft_frf, tmp_path, capsys):
    from oscillator.cli import main
    from oscillator.report.figures import plot_figure8
    model = tmp_path / "soft.json"
    model.write_text(json.dumps({
        "freq_hz": [1.0], "damping_ratio": [0.01], "force_amplitude": [1.0],
        "contacts": [{"mode_shape": [[1.0, 0.0, 1.0]], "k": 20.0, "mu": 0.5, "kn": 40.0, "n0": 1.0}]}))
    argv = ["frf", "--model", str(model), "--fmin", "1.2", "--fmax", "1.3", "--step", "0.005", "--samples", "512"]
    assert main(argv + ["--stability", "--json"]) == 0
    c = json.loads(capsys.readouterr().out)["curves"][0]
    assert len(c["stable"]) == len(c["freq_hz"]) and False in c["stable"]
    assert [x["kind"] for x in c["stability_changes"]] == ["fold", "fold"]
    assert main(argv + ["--json"]) == 0
    assert "stable" not in json.loads(capsys.readouterr().out)["curves"][0]
    assert main(["frf", "--normal-load", "2", "--stability", "--json"]) == 2
    assert "`--stability` needs the multi-harmonic balance" in capsys.readouterr().err
    ax = plot_figure8([soft_frf], zoom=None).axes[0]
    assert any(ln.get_linestyle() == "--" and np.isfinite(ln.get_xdata()).sum() > 2 for ln in ax.lines)


def test_parity_blocks_give_the_full_spectrum(monkeypatch):
    """Table 1 (half-wave symmetric: no even harmonics) takes the even/odd block path; forcing the
    full companion matrix gives the same exponents (rounding of the eigensolver)."""
    from oscillator.balance import stability
    s = o.ModalSystem.yang_menq()
    p = o.mhb_point(s, 2.0, 1.05, harmonics=5, stability=True)
    monkeypatch.setattr(stability, "PARITY_TOL", -1.0)   # never split
    q = o.mhb_point(s, 2.0, 1.05, harmonics=5, stability=True)
    np.testing.assert_allclose(p.floquet_exponents, q.floquet_exponents, rtol=0, atol=1e-10 * 2 * np.pi)


def test_same_exponents_in_both_spaces(soft_frf):
    """The unstable middle solution at 1.24 Hz (modal space, ``auto``: N = 1 < 3) solved again in
    contact space from it: the same exponents (both map to the modal Hill problem; the solutions
    agree to the Newton tolerance, the exponents to 1e-7 1/s of rounding through the AFT)."""
    mid = sorted(soft_frf.at(1.24), key=lambda p: p.amp_x)[1]
    assert mid.stable is False
    q = o.mhb_point(SOFT, [SOFT_CONTACT], 1.24, initial=mid, space="contact", harmonics=7, samples=512,
                    stability=True)
    assert abs(q.amp_x / mid.amp_x - 1) < 1e-9 and q.stable is False
    np.testing.assert_allclose(q.floquet_exponents, mid.floquet_exponents, rtol=0, atol=1e-7)


def test_hb_stability_of_a_single_term_curve():
    """``hb_stability`` (the report's Figure 8): every point of a Table 1 single-term FRF re-solved
    by AFT (H = 1) is the same solution (to 1e-3) and stable (friction on Table 1: no folds).  On a
    curve of another force law (a softening describing function with folds) the AFT solutions are
    not those points: they are reported as not determined, not as stable."""
    from oscillator.balance.describing import FunctionProvider
    from oscillator.balance.multi import hb_stability
    from oscillator.balance.single import frequency_grid, harmonic_balance

    s = o.ModalSystem.yang_menq()
    r = harmonic_balance(s, 2.0, frequency_grid(0.9, 1.5, 0.02))
    st, known = hb_stability(s, r)
    assert st.shape == known.shape == (len(r.points),) and st.all() and known.all()

    def soft(a, b):
        g = 1.0 + 0.1 * (a - 1.0)
        c = 0.002 * (a - 1.0)
        return (g, c, b / a * g, b / a * c)

    folds = harmonic_balance(s, 2.0, frequency_grid(0.8, 1.7, 0.05), provider=FunctionProvider(soft))
    assert folds.folds_hz
    st, known = hb_stability(s, folds)
    assert not known.all() and st[~known].all()


def test_linear_points_take_the_linear_eigenproblem():
    """A point with every contact stuck (a bonded and a friction contact that sticks) is linear and time
    invariant: its exponents (``linear_exponents``, the 4 x 4 eigenproblem) are those of the Hill matrix
    of the same stiffness, ``K = kron(Phi k Phi^T, I_M)`` (block diagonal in the harmonics), picked by the
    strip filter; the tolerance is the rounding of a 44 x 44 eigenproblem."""
    from oscillator.balance import stability
    two = o.ModalSystem(mass=[2.0, 1.0], freq_hz=[1.0, 2.7], damping_ratio=[0.05, 0.02],
                        mode_shape=[[0.7, 0.2], [0.3, -0.5]], force_amplitude=[1.0, 0.5])
    H, f = 5, 1.3
    Kc = 20.0 * two.mode_shape @ two.mode_shape.T          # k = 20 N/m isotropic (the contact's default)
    hill = stability.floquet_exponents(two.mass, two.omega, two.damping_ratio, 2 * np.pi * f, H,
                                       np.kron(Kc, np.eye(2 * H + 1)))
    for load in ("stuck", 1e4):
        p = o.mhb_point(two, load, f, harmonics=H, stability=True)
        assert p.contact_regimes == ["stuck"] and p.stable is True
        np.testing.assert_allclose(np.sort_complex(p.floquet_exponents), np.sort_complex(hill), rtol=0,
                                   atol=1e-9 * two.omega.max())


def _mathieu_monodromy(w0, zeta, eps, omega):
    """Monodromy of ``q'' + 2 zeta w0 q' + (w0^2 + eps cos(omega t)) q = 0`` over ``T = 2 pi / omega`` by
    scipy's DOP853 (rtol 1e-12): an independent reference."""
    from scipy.integrate import solve_ivp
    T = 2 * np.pi / omega

    def rhs(t, y):
        return [y[1], -2 * zeta * w0 * y[1] - (w0 ** 2 + eps * np.cos(omega * t)) * y[0]]
    cols = [solve_ivp(rhs, (0, T), e, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1] for e in ([1, 0], [0, 1])]
    return np.array(cols).T


@pytest.mark.parametrize("eps, H, rtol", [(0.6, 12, 1e-8), (1.2, 12, 1e-8), (1.2, 2, 1e-4)])
def test_period_doubling_edge_of_the_strip(eps, H, rtol):
    """A damped Mathieu equation in its first instability tongue (``omega = 2 w0``): two negative real
    Floquet multipliers, so both exponents lie on the strip's edge ``Im = omega / 2``, each as a conjugate
    pair of the Hill matrix.  Each pair counts once (the old rule, the two eigenvalues nearest the real
    axis, can take one pair twice).  Against the multipliers of the monodromy matrix by time integration
    (``exp(lambda T)``; H = 12 resolves them to 1e-9; at H = 2 the truncation moves the pairs 1.4e-5 of
    ``omega / 2`` off the edge, outward, and the multipliers by 4e-5 relative)."""
    from oscillator.balance import stability
    w0, zeta = 1.0, 0.01
    omega = 2.0 * w0
    M = 2 * H + 1
    S = 4 * M
    th = 2 * np.pi * np.arange(S) / S
    B = np.zeros((S, M))                                    # the real harmonic basis at the samples
    B[:, 0] = 1.0
    for h in range(1, H + 1):
        B[:, 2 * h - 1], B[:, 2 * h] = np.cos(h * th), -np.sin(h * th)
    K = np.linalg.pinv(B) @ (eps * np.cos(th)[:, None] * B)   # multiplication by eps cos(omega t)
    lam = stability.floquet_exponents([1.0], [w0], [zeta], omega, H, K)
    mu_ref = np.linalg.eigvals(_mathieu_monodromy(w0, zeta, eps, omega))
    assert np.all(np.abs(mu_ref.imag) < 1e-9) and np.all(mu_ref.real < 0)        # the case: both on the edge
    assert abs(abs(mu_ref[0]) - abs(mu_ref[1])) > 0.1                            # and distinct
    np.testing.assert_allclose(np.sort(np.exp(lam * 2 * np.pi / omega).real), np.sort(mu_ref.real), rtol=rtol)
    assert stability.is_stable(lam, omega) == bool(np.all(np.abs(mu_ref) < 1))
    assert stability.loss_kind(lam, omega) == "period-doubling"


def test_branch_exponents_from_the_newton_evaluation():
    """Along a branch the exponents come from the AFT Jacobian of the Newton evaluation that found each
    point (``trace_branch``'s ``on_point``); a single point solved again from it computes them afresh.
    The same exponents, to the Newton tolerance's effect on the Jacobian (1e-9 w)."""
    s = o.ModalSystem.yang_menq()
    r = o.multi_harmonic_balance(s, 2.0, [1.2, 1.21, 1.22], harmonics=5, stability=True)
    for p in r.points:
        q = o.mhb_point(s, 2.0, p.freq_hz, harmonics=5, initial=p, stability=True)
        np.testing.assert_allclose(q.floquet_exponents, p.floquet_exponents, rtol=0,
                                   atol=1e-9 * 2 * np.pi * p.freq_hz)


def test_a_mode_above_the_harmonics_is_moved_into_the_strip():
    """A linear mode at 3.3 rad/s seen at omega = 2 rad/s with H = 1: no copy of its exponents lies in the
    strip (the copies are at +-3.3 +- k 2, k <= 1); the nearest ones are moved by ``i omega`` into it.  The
    Hill matrix of ``K = 0`` then gives the linear system's exponents (``linear_exponents``, closed form
    ``-zeta w0 +- i w0 sqrt(1 - zeta^2)`` moved into the strip), to rounding."""
    from oscillator.balance import stability
    w0, zeta, omega, H = 3.3, 0.02, 2.0, 1
    lam = stability.floquet_exponents([1.0], [w0], [zeta], omega, H, np.zeros((2 * H + 1, 2 * H + 1)))
    ref = stability.linear_exponents([1.0], [w0], [zeta], omega, np.zeros((1, 1)))
    wd = w0 * np.sqrt(1 - zeta ** 2)
    np.testing.assert_allclose(np.sort_complex(ref), np.sort_complex(-zeta * w0 + 1j * np.array([wd - 4, 4 - wd])),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(ref), rtol=0, atol=1e-12)


def test_hill_matrices_closed_form():
    """``hill_matrices`` of one mode with ``K = 0``, H = 1 (``c = 2 zeta w_r``): ``Delta_2 = m``,
    ``Delta_1 = m (2 nabla + c)``, ``Delta_0 = m (nabla^2 + c nabla + w_r^2)`` with ``nabla =
    [[0, -w], [w, 0]]`` on harmonic 1 (module docstring); exact in floating point up to one rounding."""
    from oscillator.balance import stability
    m, wr, z, w = 2.0, 3.0, 0.05, 1.3
    c = 2 * z * wr
    D2, D1, D0 = stability.hill_matrices([m], [wr], [z], w, 1, np.zeros((3, 3)))
    np.testing.assert_array_equal(D2, m * np.eye(3))
    np.testing.assert_allclose(D1, m * np.array([[c, 0, 0], [0, c, -2 * w], [0, 2 * w, c]]), rtol=1e-15, atol=0)
    np.testing.assert_allclose(D0, m * np.array([[wr ** 2, 0, 0], [0, wr ** 2 - w ** 2, -c * w],
                                                 [0, c * w, wr ** 2 - w ** 2]]), rtol=1e-15, atol=1e-15)
