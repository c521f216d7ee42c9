"""The kernels the native FMUs are compiled from, called from Python (numpy arrays).

* ``contact._law_step_kernels``: one step with the FMU's bookkeeping, equal
  bit for bit to the pythonfmu slave's calls (``segment_iso``; one sample of
  ``path_aniso``) and to round-off to one sample of ``path_iso`` (compiled
  with FMA contraction), and the parameter checks of the slave;
* ``oscillator.model._discretize_kernels``: the Pade expm against
  ``scipy.linalg.expm`` and the modal maps against the library's
  ``discretize`` / ``ModalPropagator``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm

from contact import Contact2D
from contact import _law_kernels as LK
from contact import _law_step_kernels as SK
from oscillator.model import _discretize_kernels as DK

try:
    from oscillator.model.discretize import ModalPropagator, discretize, modal_state_space
except ImportError:  # pragma: no cover - before issue 10's move
    from oscillator.model.discretize import ModalPropagator, discretize, modal_state_space

TABLE1 = np.array([1.0, 1.0, 0.9, 1.1, 0.02, 0.02, 1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 0.0, 0.0, 1.3])


def _setup(kxx, kxy, kyy, mu=0.5, n=5.0):
    aux = np.zeros(SK.AUX_LEN)
    code = SK.contact_setup(np.array([kxx, kxy, kyy, mu, n]), aux)
    return code, aux


@pytest.mark.parametrize("k", [(20.0, 0.0, 20.0), (20.0, 5.0, 10.0), (3.0, -1.0, 7.0)])
def test_contact_eval_is_one_sample_of_the_path_kernels(k):
    rng = np.random.default_rng(3)
    code, aux = _setup(*k)
    assert code == 0 and aux[SK.A_ISO] == (1.0 if k[1] == 0.0 and k[0] == k[2] else 0.0)
    kmat = np.array([[k[0], k[1]], [k[1], k[2]]])
    for _ in range(300):
        F = rng.uniform(0.0, 3.0)
        f = rng.standard_normal(2)
        f *= min(1.0, F / max(np.hypot(*f), 1e-300)) * rng.uniform(0.5, 1.0)
        st = np.array([*rng.standard_normal(2), *f, rng.uniform(0, 2), 0.0, F])
        u = np.array([*(st[:2] + 0.2 * rng.standard_normal(2)), F / 0.5])
        out = np.zeros(SK.OUT_LEN)
        SK.contact_eval(aux, st, u, out)
        ref = st[:5].copy()
        fo, slip, en, sl = np.zeros((1, 2)), np.zeros(1), np.zeros(1), np.zeros(1, np.uint8)
        if aux[SK.A_ISO]:
            # the pythonfmu slave's scalar call: bit for bit; path_iso (FMA contraction): to round-off
            fx, fy, d = LK.segment_iso(st[2], st[3], u[0] - st[0], u[1] - st[1], k[0], F)
            assert out[6:9].tolist() == [fx, fy, st[4] + F * d] and out[9] == (1.0 if d > 0 else 0.0)
            LK.path_iso(u[None, :2].copy(), k[0], np.array([F]), ref, fo, slip, en, sl)
            assert np.allclose(out[6:9], ref[2:5], rtol=1e-14, atol=1e-15)
        else:
            LK.path_aniso(u[None, :2].copy(), kmat, np.array([F]), 1, ref, fo, slip, en, sl)
            assert out[6:9].tolist() == ref[2:5].tolist()                 # f (ground), energy: bit for bit
        assert out[9] == float(sl[0]) and out[10] == F
        assert out[:2].tolist() == (-out[6:8]).tolist() and out[3] == out[8]
        w = Contact2D(kmat, 0.5, F / 0.5).slip_position(u[:2], ref[2:4])
        assert np.allclose(out[4:6], w, rtol=1e-14, atol=1e-15)


def test_contact_eval_shortcut_for_an_unmoved_input():
    code, aux = _setup(20.0, 0.0, 20.0)
    st = np.array([0.1, 0.2, 1.0, -0.5, 0.3, 1.0, 2.5])
    out = np.zeros(SK.OUT_LEN)
    SK.contact_eval(aux, st, np.array([0.1, 0.2, 5.0]), out)
    assert out[6:].tolist() == [1.0, -0.5, 0.3, 1.0, 2.5] and out[2] == 1.0


@pytest.mark.parametrize("par, code", [((math.nan, 0, 20), 1), ((20, math.inf, 20), 2), ((20, 0, math.nan), 3),
                                       ((0.0, 0, 20), 4), ((20, 30, 20), 5), ((20, 0, 20, -0.1), 6),
                                       ((20, 0, 20, 0.5, -1), 7), ((20, 0, 20, 0.5, math.inf), 7),
                                       # the slip-limit rules of contact.law.check_slip_limit (issue 13)
                                       ((1e301, 0, 1e301), 8), ((1e-301, 0, 1e-301), 8),
                                       ((20, 0, 20, 1e300, 1e300), 9), ((20, 0, 20, 0.5, 1e-300), 9),
                                       ((20, 0, 20, 1e-200, 1e-200), 9), ((1e-10, 0, 1e-10, 0.5, 1e295), 10),
                                       ((1e300, 0, 1e300, 1e-10, 1e-10), 10)])
def test_contact_setup_error_codes(par, code):
    full = list(par) + [0.5, 5.0][len(par) - 3:]
    assert SK.contact_setup(np.array(full, float), np.zeros(SK.AUX_LEN)) == code
    assert code in SK.SETUP_ERRORS


def test_contact_setup_makes_nearly_isotropic_k_isotropic():
    code, aux = _setup(20.0, 1e-14, 20.0 + 1e-12)
    c = Contact2D([[20.0, 1e-14], [1e-14, 20.0 + 1e-12]], 0.5, 5.0)
    assert code == 0 and aux[SK.A_ISO] == 1.0 and c.isotropic and aux[SK.A_K] == c.k[0, 0]
    assert np.allclose(aux[SK.A_KI00:SK.A_KI11 + 1].reshape(2, 2), c._kinv, rtol=1e-15)


def test_contact_initial_returns_the_force_onto_the_limit():
    code, aux = _setup(20.0, 0.0, 20.0)
    out = np.zeros(SK.OUT_LEN)
    assert SK.contact_initial(aux, np.array([0.1, 0.0, 5.0]), 4.0, 3.0, out) == 0
    assert np.allclose(out[:2], [2.0, 1.5], rtol=1e-15) and out[2] == 1.0 and out[3] == pytest.approx(2.5 * 0.125)
    assert SK.contact_initial(aux, np.array([0.1, 0.0, 5.0]), math.nan, 0.0, out) == 1
    assert SK.contact_initial(aux, np.array([0.1, 0.0, 5.0]), 1e308, 1e308, out) == 3
    assert SK.contact_state_check(aux, np.array([0, 0, 2.5, 0, 0, 0, 2.5]), 5.0, 1.0) == 0
    assert SK.contact_state_check(aux, np.array([0, 0, 2.6, 0, 0, 0, 2.5]), 5.0, 1.0) == 15


@pytest.mark.parametrize("n", [1, 2, 4, 10])
@pytest.mark.parametrize("scale", [1e-3, 0.1, 1.0, 4.0, 30.0])
def test_expm_equals_scipy(n, scale):
    rng = np.random.default_rng(n)
    for _ in range(5):
        a = rng.standard_normal((n, n)) * scale / math.sqrt(n)
        w = np.zeros(9 * n * n)
        w[:n * n] = a.ravel()
        off = DK.expm(w, 0, n)
        e = w[off:off + n * n].reshape(n, n)
        ref = scipy_expm(a)
        assert np.abs(e - ref).max() <= 2e-13 * max(np.abs(ref).max(), 1.0) * max(1.0, scale)


@pytest.mark.parametrize("h", [1e-4, 1.0 / 520.0, 0.01, 0.3, 2.0, 7.0])
def test_modal_maps_equal_the_library(h):
    big = np.zeros(DK.big_size(2))
    DK.modal_maps(2, TABLE1, h, big, np.zeros(DK.work_size(2)))
    A, BQ, Bf = modal_state_space([1, 1], [0.9, 1.1], [0.02, 0.02], [[1, 1], [1, -1]], [1, 1], [0, 0])
    d = discretize(A, BQ, Bf, 1.3, h)
    stacked = np.hstack([d.Phi, d.Gamma_e, d.Gamma_0, d.Gamma_1])
    got = big.reshape(8, 10)
    assert np.abs(got[:4] - stacked).max() <= 1e-13 * np.abs(stacked).max()


def test_modal_hold_step_equals_the_propagator():
    rng = np.random.default_rng(5)
    p = ModalPropagator([1, 1], [0.9, 1.1], [0.02, 0.02], [[1, 1], [1, -1]], [1, 1], [0, 0], excitation_hz=1.3)
    z = np.array([0.1, -0.2, 0.3, 0.0])
    prev = np.array([0.2, -0.1, 0.004, 1.0])
    big = np.zeros(DK.big_size(2))
    work = np.zeros(DK.work_size(2))
    for hold in (1, 0):
        for _ in range(20):
            h = rng.uniform(1e-3, 0.05)
            t = rng.uniform(0, 10)
            f = rng.standard_normal(2)
            DK.modal_maps(2, TABLE1, h, big, work)
            out = np.zeros(8)
            DK.modal_hold_step(2, TABLE1, big, z, t, f[0], f[1], prev, hold, out)
            s = (f - prev[:2]) / prev[2] if hold else np.zeros(2)
            zr, motion = p.advance(z, t, h, f, s)
            assert np.allclose(out[:4], zr, rtol=1e-13, atol=1e-15)
            assert np.allclose(out[4:], motion, rtol=1e-13, atol=1e-15)
    m = np.zeros(4)
    DK.modal_motion(2, TABLE1, z, m)
    assert np.allclose(m, p.contact_motion(z), rtol=1e-15, atol=0)
