"""The Pade ``expm`` of ``oscillator.model._discretize_kernels`` on Van Loan matrices.

The kernel (also compiled into the native oscillator FMU) implements the
scaling and squaring of Al-Mohy & Higham (2009), the algorithm of
``scipy.linalg.expm``.  Errors are measured as ``discretize`` uses the
exponential: the first ``2N`` rows of each block ``Phi_h, Gamma_e, Gamma_0,
Gamma_1``, relative to that block's largest entry.

Tolerances:

* against scipy, ``1e-13`` (worst on the grid 4.4e-14, 2026-12): the two
  pick the same degree and scaling (:func:`test_degree_and_scaling_are_scipys`)
  and differ only in the order of the floating-point sums, amplified by the
  ``s`` squarings.  The grid leaves out the steps where scipy itself is
  1e-12 off (50 Hz excitation at ``h >= 0.1 s``, three modes at ``h = 1 s``:
  there mpmath, below, is the judge);
* against a 40-digit mpmath reference, the kernel is as accurate as scipy:
  at most ``max(1e-13, 1.5 x scipy's error)``.  Where the exponential is ill
  conditioned (``s = 7`` squarings of a matrix with ``||h M||_1 = 2e4``;
  phasor rotations of hundreds of radians) scipy's error is itself 1e-12 to
  6e-12, a bound no implementation in double precision beats by much.
  Before the fix (scaling from ``||h M||_1``, Higham 2005) the kernel was
  8.0e-10 off on the 500 Hz case and 1.3e-8 on the three modes at ``h = 1 s``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm

from oscillator import ModalSystem
from oscillator.model import _discretize_kernels as DK
from oscillator.model.discretize import discretize, modal_state_space, van_loan_matrix

_T1 = ModalSystem.yang_menq()
CASES = {
    "table1": (_T1.mass, _T1.freq_hz, _T1.damping_ratio, _T1.mode_shape, _T1.force_amplitude,
               _T1.force_phase_deg),
    # second mode at 500 Hz with modal mass 1e-3 kg: ||h M||_1 overstates ||(h M)^k||^(1/k)
    "stiff": ([1.0, 1e-3], [1.0, 500.0], [0.02, 0.3], [[1, 0.3], [0.2, 1]], [1, 1], [0, 30]),
    "light": ([1.0, 2.0], [1.0, 1.3], [1e-6, 0.0], [[1, 0.3], [0.2, 1]], [1, 0.5], [0, 90]),
    "3modes": ([1.0, 0.5, 2], [1.0, 7.0, 40.0], [0.01, 0.05, 0.001], [[1, 0.3], [0.2, 1], [0.5, 0.5]],
               [1, 0, 1], [0, 0, 45]),
    # 0.1 Hz .. 5 kHz, masses 1e-3 .. 1e3, damping 0 .. 0.5
    "wide": ([1e3, 1.0, 1e-3, 0.1], [0.1, 3.0, 500.0, 5000.0], [0.0, 0.02, 0.5, 0.1],
             [[1, 0.3], [0.2, 1], [0.5, -0.5], [1, 1]], [1, 1, 0.5, 0], [0, 30, 90, 0]),
}


def _van_loan(name: str, excitation_hz: float, h: float):
    """``(h M, 2N)``: the Van Loan matrix of ``discretize`` for the case ``name``."""
    A, BQ, Bf = modal_state_space(*CASES[name])
    return van_loan_matrix(A, BQ, Bf, excitation_hz) * h, A.shape[0]


def _kernel_expm(M):
    n = M.shape[0]
    w = np.zeros(9 * n * n)          # the work size modal_maps passes (work_size)
    w[:n * n] = M.ravel()
    off = DK.expm(w, 0, n)
    return w[off:off + n * n].reshape(n, n).copy()


def _block_error(E, R, n2):
    """Largest error of the used rows of each block relative to the block's largest entry."""
    worst = 0.0
    for a, b in ((0, n2), (n2, n2 + 2), (n2 + 2, n2 + 4), (n2 + 4, n2 + 6)):
        scale = np.abs(R[:n2, a:b]).max()
        if scale > 0.0:
            worst = max(worst, np.abs(E[:n2, a:b] - R[:n2, a:b]).max() / scale)
    return worst


def _mp_expm(M):
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(40):
        E = mpmath.expm(mpmath.matrix(M.tolist()))
        return np.array([[float(E[i, j]) for j in range(M.shape[1])] for i in range(M.shape[0])])


SCIPY_GRID = ([("table1", f, h) for f in (0.0, 1.3) for h in (1e-5, 1e-3, 1 / 520, 0.05, 0.3, 1.0)]
              + [("stiff", f, h) for f in (0.0, 1.3, 50.0) for h in (1e-5, 1e-3, 1 / 480, 0.05, 1.0)]
              + [("light", 1.3, h) for h in (1e-5, 1e-3, 1 / 480, 0.05, 0.3)]
              + [("3modes", 1.3, h) for h in (1e-5, 1e-3, 1 / 480, 0.05, 0.1)]
              + [("wide", 1.3, h) for h in (1e-5, 1e-4, 1e-3, 0.05)])


@pytest.mark.parametrize("name, excitation_hz, h", SCIPY_GRID)
def test_expm_matches_scipy(name, excitation_hz, h):
    M, n2 = _van_loan(name, excitation_hz, h)
    assert _block_error(_kernel_expm(M), scipy_expm(M), n2) <= 1e-13


@pytest.mark.parametrize("name, excitation_hz, h", [
    ("stiff", 1.2, 1 / 480), ("stiff", 1.2, 1.0), ("3modes", 1.2, 1.0), ("3modes", 1.2, 0.05),
    ("table1", 50.0, 1.0), ("wide", 1.3, 1 / 480), ("wide", 50.0, 1.0)])
def test_expm_as_accurate_as_scipy_against_mpmath(name, excitation_hz, h):
    M, n2 = _van_loan(name, excitation_hz, h)
    ref = _mp_expm(M)
    err_kernel = _block_error(_kernel_expm(M), ref, n2)
    err_scipy = _block_error(scipy_expm(M), ref, n2)
    assert err_kernel <= max(1e-13, 1.5 * err_scipy), (err_kernel, err_scipy)


def test_stiff_case_to_round_off_against_mpmath():
    """The case that exposed the 1-norm scaling: 8.0e-10 off before, 1.7e-14 now (scipy 1.5e-14)."""
    M, n2 = _van_loan("stiff", 1.2, 1 / 480)
    assert _block_error(_kernel_expm(M), _mp_expm(M), n2) <= 1e-13


def test_degree_and_scaling_are_scipys():
    """``pade_structure`` picks the (m, s) of scipy's ``pick_pade_structure`` (same algorithm)."""
    pick = pytest.importorskip("scipy.linalg._matfuncs_expm").pick_pade_structure
    for name in CASES:
        for excitation_hz in (0.0, 1.3, 50.0):
            for h in (1e-6, 1e-4, 1 / 480, 0.05, 0.3, 1.0, 5.0):
                M, _ = _van_loan(name, excitation_hz, h)
                n = M.shape[0]
                am = np.zeros((5, n, n))
                am[0] = M
                w = np.zeros(DK.work_size((n - 6) // 2))
                w[:n * n] = M.ravel()
                assert tuple(DK.pade_structure(w, 0, n)) == tuple(pick(am)), (name, excitation_hz, h)


def test_expm_of_zero_and_of_a_scalar_rotation():
    assert np.array_equal(_kernel_expm(np.zeros((3, 3))), np.eye(3))
    th = 2.0
    E = _kernel_expm(np.array([[0.0, -th], [th, 0.0]]))
    assert np.allclose(E, [[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]], rtol=0, atol=4e-16)


@pytest.mark.parametrize("name, h", [("stiff", 1 / 480), ("stiff", 1e-3), ("3modes", 0.01), ("wide", 1e-4)])
def test_modal_maps_equal_discretize_on_stiff_systems(name, h):
    mass, freq, zeta, phi, q, alpha = CASES[name]
    nm = len(mass)
    phi = np.asarray(phi, dtype=float)
    par = np.concatenate([mass, freq, zeta, phi.ravel(), q, alpha, [1.3]]).astype(float)
    big = np.zeros(DK.big_size(nm))
    DK.modal_maps(nm, par, h, big, np.zeros(DK.work_size(nm)))
    d = discretize(*modal_state_space(*CASES[name]), 1.3, h)
    m = 2 * nm + 6
    got = big.reshape(2 * nm + 4, m)[:2 * nm]
    for a, b, ref in ((0, 2 * nm, d.Phi), (2 * nm, 2 * nm + 2, d.Gamma_e), (2 * nm + 2, 2 * nm + 4, d.Gamma_0),
                      (2 * nm + 4, m, d.Gamma_1)):
        assert np.abs(got[:, a:b] - ref).max() <= 1e-13 * np.abs(ref).max()
