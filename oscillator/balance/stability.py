"""Stability of multi-harmonic balance points by Hill's method (``docs/mhb.md``, "Stability").

A periodic solution ``q*(t)`` of the modal equations

.. math::

    m_r (\\ddot q_r + 2 \\zeta_r \\omega_r \\dot q_r + \\omega_r^2 q_r)
    + \\boldsymbol\\phi_r^T \\mathbf f(\\boldsymbol\\Phi^T \\mathbf q) = \\mathrm{Re}(Q_r e^{i \\omega t})

is perturbed by ``e^{lambda t} p(t)``, ``p`` periodic with harmonics ``0..H`` (real layout
``[p_0, Re p_1, Im p_1, ...]`` per mode, as :mod:`oscillator.balance.aft`).  Linearised, with
``nabla`` the derivative of the harmonic basis (block ``[[0, -h w], [h w, 0]]`` on harmonic ``h``),

.. math::

    (\\Delta_2 \\lambda^2 + \\Delta_1 \\lambda + \\Delta_0) \\mathbf p = 0,\\quad
    \\Delta_2 = m,\\quad \\Delta_1 = m (2 \\nabla + 2 \\zeta \\omega_r),\\quad
    \\Delta_0 = m (\\nabla^2 + 2 \\zeta \\omega_r \\nabla + \\omega_r^2) + \\boldsymbol\\Phi
    \\frac{\\partial \\mathbf F}{\\partial \\mathbf U} \\boldsymbol\\Phi^T ,

``Delta_0`` the harmonic-balance Jacobian in modal space (the AFT's ``dF/dU``; the friction law
is rate-independent, so ``dF/dU`` is the whole contact part).  The quadratic eigenproblem of size
``N (2H + 1)`` is linearised to a standard one of size ``2 N (2H + 1)`` (``Delta_2`` is diagonal
and positive) and solved by LAPACK's ``dgeev`` (eigenvalues only).

Each Floquet exponent appears ``2H + 1`` times, shifted by ``i k w`` (the same Floquet multiplier
``exp(lambda T)``).  The physically meaningful ``2N`` are chosen by the **imaginary-part filter**:
the ``2N`` eigenvalues closest to the real axis, ``|Im lambda| <= w / 2``, one copy per exponent
(the copies far from the strip are the ones the truncation to ``H`` spoils).  On the strip's edge
(``|Im lambda| = w / 2`` to :data:`EDGE_TOL`: a negative real multiplier) the two copies
``alpha +- i w / 2`` of one exponent are a conjugate pair of the real matrix and count once; two
negative multipliers (a period doubling) thus give two exponents, not one pair twice.  Eigenvalues
only (no eigenvectors: the symmetric-eigenvector criterion would need them, at 1.3-1.6x the cost).
The point is stable when every kept exponent has a real part below ``STABLE_TOL * w``.

A point at which every contact is stuck or free is linear and time invariant: its exponents are
the ``2N`` eigenvalues of the linear system (:func:`linear_exponents`), which the Hill matrix
repeats on every harmonic.
"""

from __future__ import annotations

import functools
import math
from typing import Sequence

import numpy as np
from scipy.linalg import lapack

from contact.validation import FrictionInputError

from ._stability_kernels import hill_companion, hill_parity_coupling, hill_strip

__all__ = ["hill_matrices", "floquet_exponents", "linear_exponents", "is_stable", "loss_kind", "label_losses",
           "STABLE_TOL"]

#: a point is stable when ``max Re(lambda) < STABLE_TOL * omega`` (rounding of the eigenvalues)
STABLE_TOL = 1e-9


@functools.lru_cache(maxsize=32)
def _layout(N: int, H: int):
    """The coefficients' order with the even harmonics first (``q``) and their count (cached per
    ``(N, H)``; read only)."""
    M = 2 * H + 1
    par = np.zeros(M, dtype=bool)                          # the coefficients of odd harmonics
    for h in range(1, H + 1, 2):
        par[2 * h - 1:2 * h + 1] = True
    odd = np.tile(par, N)
    return np.concatenate([np.flatnonzero(~odd), np.flatnonzero(odd)]), N * M - int(odd.sum())


def _modal(mass, omega_r, zeta):
    """``mass``, ``w_r`` and ``c = 2 zeta_r w_r`` as contiguous float arrays (the kernels' inputs)."""
    mass = np.ascontiguousarray(mass, dtype=float)
    wr = np.ascontiguousarray(omega_r, dtype=float)
    return mass, wr, 2.0 * np.ascontiguousarray(zeta, dtype=float) * wr


def hill_matrices(mass, omega_r, zeta, omega: float, H: int, K: np.ndarray):
    """``Delta_2, Delta_1, Delta_0`` of the quadratic Hill problem, each (N M, N M): from the
    companion matrix that :func:`floquet_exponents` solves (``_stability_kernels.hill_companion``,
    the one place of the formulas), ``Delta_2 = m``, ``Delta_1 = -m Y``, ``Delta_0 = -m X``.

    Parameters
    ----------
    mass, omega_r, zeta : ndarray, shape (N,)
        Modal masses [kg], natural angular frequencies [rad/s], damping ratios.
    omega : float
        Excitation angular frequency [rad/s].
    H : int
        Highest harmonic.
    K : ndarray, shape (N M, N M)
        ``Phi dF/dU Phi^T`` [N/m], row ``r M + m``, column ``t M + q``.
    """
    mass, wr, c = _modal(mass, omega_r, zeta)
    n = mass.size * (2 * H + 1)
    A = np.empty((2 * n, 2 * n), order="F")
    hill_companion(np.ascontiguousarray(K, dtype=float), mass, wr, c, float(omega), H, np.arange(n), A)
    m = mass.repeat(2 * H + 1)[:, None]
    return np.diag(m[:, 0]), -m * A[n:, n:], -m * A[n:, :n]


def floquet_exponents(mass, omega_r, zeta, omega: float, H: int, K: np.ndarray) -> np.ndarray:
    """The ``2N`` Floquet exponents [1/s] in the strip ``|Im lambda| <= omega / 2`` (the filter of
    the module docstring), sorted by imaginary part (parameters as :func:`hill_matrices`).

    The companion matrix ``[[0, I], [X, Y]]``, ``X = -Delta_2^-1 Delta_0``, ``Y = -Delta_2^-1
    Delta_1``, is assembled directly (``_stability_kernels.hill_companion``) and its eigenvalues
    computed by LAPACK's ``dgeev`` without eigenvectors.

    When ``K`` does not couple even and odd harmonics (below :data:`PARITY_TOL`: a half-wave
    symmetric response, as Table 1's), neither do ``X`` and ``Y`` (``nabla`` keeps each harmonic),
    and the even and the odd harmonics' blocks are solved apart: the same spectrum, at half the
    cost."""
    mass, wr, c = _modal(mass, omega_r, zeta)
    N = mass.size
    n = N * (2 * H + 1)
    K = np.ascontiguousarray(K, dtype=float)
    q, ne = _layout(N, H)
    if ne < n:
        top = np.empty(2)
        hill_parity_coupling(K, mass, wr, c, float(omega), H, top)
        if top[0] > 0 and top[1] <= PARITY_TOL * top[0]:
            re0, im0 = _eigenvalues(K, mass, wr, c, omega, H, q[:ne])
            re1, im1 = _eigenvalues(K, mass, wr, c, omega, H, q[ne:])
            return _strip(np.concatenate([re0, re1]), np.concatenate([im0, im1]), omega, 2 * N)
    return _strip(*_eigenvalues(K, mass, wr, c, omega, H, q), omega, 2 * N)


def _eigenvalues(K, mass, wr, c, omega: float, H: int, idx: np.ndarray) -> tuple:
    """The eigenvalues (real and imaginary parts) of the companion matrix of the coefficients ``idx``."""
    m = idx.size
    A = np.empty((2 * m, 2 * m), order="F")
    hill_companion(K, mass, wr, c, float(omega), H, idx, A)
    return _dgeev(A, "Hill")


def _dgeev(A: np.ndarray, what: str) -> tuple:
    """The eigenvalues (real and imaginary parts) of ``A`` (Fortran order, overwritten) by LAPACK's
    ``dgeev`` without eigenvectors."""
    wre, wim, _, _, info = lapack.dgeev(A, compute_vl=0, compute_vr=0, overwrite_a=1)
    if info != 0:
        raise FrictionInputError(f"the {what} eigenproblem did not converge (LAPACK dgeev info {info})")
    return wre, wim


#: half-width (relative to ``omega / 2``) of the band at the strip's edge where an exponent's two
#: copies ``alpha +- i omega / 2`` are one conjugate pair (a negative real Floquet multiplier); the
#: truncation to ``H`` harmonics moves them off the edge (1e-6 at H = 2 in a Mathieu tongue)
EDGE_TOL = 1e-3


def _strip(wre: np.ndarray, wim: np.ndarray, omega: float, count: int) -> np.ndarray:
    """The ``count`` exponents among the eigenvalues ``wre + i wim``: those closest to the real axis
    with ``|Im| <= omega / 2``, one per exponent, sorted by imaginary part
    (``_stability_kernels.hill_strip``: an exponent on the strip's edge is a conjugate pair and
    counts once)."""
    out = np.empty(count, dtype=complex)
    k = hill_strip(wre, wim, float(omega), EDGE_TOL, out)
    return out[:k]


def linear_exponents(mass, omega_r, zeta, omega: float, K: np.ndarray) -> np.ndarray:
    """The ``2N`` Floquet exponents [1/s] of a time-invariant linearisation (every contact stuck
    over the cycle, or free), sorted by imaginary part.

    The perturbation equations are then those of the linear system ``m (q'' + 2 zeta w_r q' +
    w_r^2 q) + K q = 0``: its ``2N`` eigenvalues (LAPACK ``dgeev`` of the ``2N`` companion
    matrix), each moved into the strip ``|Im lambda| <= omega / 2`` by a multiple of ``i omega``.
    The Hill matrix of such a point is block diagonal in the harmonics, with exactly these
    eigenvalues shifted by ``i h omega``, so this is its spectrum without the copies.

    Parameters
    ----------
    mass, omega_r, zeta : ndarray, shape (N,)
        As :func:`hill_matrices`.
    omega : float
        Excitation angular frequency [rad/s].
    K : ndarray, shape (N, N)
        ``Phi k Phi^T`` [N/m], the contacts' (stuck or free) stiffness in modal coordinates.
    """
    mass = np.asarray(mass, dtype=float)
    wr = np.asarray(omega_r, dtype=float)
    N = mass.size
    A = np.zeros((2 * N, 2 * N), order="F")
    A[:N, N:] = np.eye(N)
    A[N:, :N] = -np.asarray(K, dtype=float) / mass[:, None]
    A[N:, :N][np.diag_indices(N)] -= wr * wr
    A[N:, N:][np.diag_indices(N)] = -2.0 * np.asarray(zeta, dtype=float) * wr
    wre, wim = _dgeev(A, "linear")
    lam = wre + 1j * (wim - omega * np.round(wim / omega))
    return lam[np.argsort(lam.imag, kind="stable")]


#: couplings between even and odd harmonics below this fraction of ``max |X|`` are rounding
#: (a half-wave symmetric response, ``u(t + T/2) = -u(t)``)
PARITY_TOL = 1e-12


def is_stable(exponents: np.ndarray, omega: float) -> bool:
    """True when every exponent has ``Re(lambda) < STABLE_TOL * omega``."""
    return bool(np.max(exponents.real) < STABLE_TOL * omega) if exponents.size else True


def loss_kind(exponents: np.ndarray, omega: float) -> str:
    """How the exponent with the largest real part leaves the left half-plane: its Floquet
    multiplier ``mu = exp(lambda T)`` real and positive (``"fold"``), real and negative
    (``"period-doubling"``), or complex (``"neimark-sacker"``)."""
    lam = exponents[int(np.argmax(exponents.real))]
    mu = np.exp(lam * 2.0 * math.pi / omega)
    if abs(mu.imag) <= 1e-3 * abs(mu):
        return "fold" if mu.real > 0 else "period-doubling"
    return "neimark-sacker"


def label_losses(points: Sequence) -> None:
    """Set ``stability_loss`` where ``stable`` changes along the branch (``points`` in branch
    order, with ``stable`` and ``floquet_exponents`` set): on the first point of the new state,
    with the kind (:func:`loss_kind`) of the unstable one of the two points."""
    prev = None
    for p in points:
        if p.stable is not None and prev is not None and prev.stable is not None and p.stable != prev.stable:
            q = p if p.stable is False else prev
            p.stability_loss = loss_kind(q.floquet_exponents, 2.0 * math.pi * q.freq_hz)
        prev = p
