"""Numba kernels of Hill's method (private; :mod:`oscillator.balance.stability` is the wrapper).

The quadratic Hill problem ``(Delta_2 lambda^2 + Delta_1 lambda + Delta_0) p = 0`` of
:mod:`oscillator.balance.stability`, with ``Delta_2 = m`` diagonal, is linearised to the companion
matrix ``[[0, I], [X, Y]]``, ``X = -Delta_2^{-1} Delta_0``, ``Y = -Delta_2^{-1} Delta_1``.  The
kernels write it for a subset of the real harmonic coefficients (one parity block, or all) straight
from ``K = Phi dF/dU Phi^T`` and the modal parameters, without forming ``Delta_0``, ``Delta_1``.

Per mode ``r`` (``c = 2 zeta_r w_r``) on harmonic ``h`` (coefficients ``Re, Im``), with ``nabla``
the block ``[[0, -h w], [h w, 0]]``:

.. math::

    \\Delta_0 / m_r = \\nabla^2 + c \\nabla + w_r^2 = \\begin{bmatrix} w_r^2 - h^2 w^2 & -c h w \\\\
    c h w & w_r^2 - h^2 w^2 \\end{bmatrix}, \\qquad
    \\Delta_1 / m_r = 2 \\nabla + c = \\begin{bmatrix} c & -2 h w \\\\ 2 h w & c \\end{bmatrix}

(on ``h = 0``: ``w_r^2`` and ``c``), plus ``K / m_r`` in ``Delta_0 / m_r``.
"""

from __future__ import annotations

import numpy as np

from contact._jit import kernel


@kernel
def _mode_terms(i: int, j: int, M: int, omega: float, wr: np.ndarray, c: np.ndarray):
    """``(Delta_0 - K) / m_r`` and ``Delta_1 / m_r`` at coefficients ``i``, ``j`` (row ``r M + m``)."""
    r, a = divmod(i, M)
    t, b = divmod(j, M)
    if r != t:
        return 0.0, 0.0
    ha, hb = (a + 1) // 2, (b + 1) // 2
    if ha != hb:
        return 0.0, 0.0
    hw = ha * omega
    if a == b:
        return wr[r] * wr[r] - hw * hw, c[r]
    if a > b:                                   # (Im, Re): +
        return c[r] * hw, 2.0 * hw
    return -c[r] * hw, -2.0 * hw                # (Re, Im): -


@kernel
def hill_parity_coupling(K: np.ndarray, mass: np.ndarray, wr: np.ndarray, c: np.ndarray, omega: float,
                         H: int, out: np.ndarray) -> None:
    """``out[0] = max |X|`` over the coefficients, ``out[1]`` the same over the pairs of an even
    and an odd harmonic (``X = -(Delta_0) / m``; ``K`` (N M, N M))."""
    M = 2 * H + 1
    n = K.shape[0]
    top = 0.0
    cross = 0.0
    for i in range(n):
        hi = ((i % M) + 1) // 2
        mi = mass[i // M]
        for j in range(n):
            d0, _ = _mode_terms(i, j, M, omega, wr, c)
            x = abs(K[i, j] / mi + d0)
            if x > top:
                top = x
            if (hi - ((j % M) + 1) // 2) % 2 != 0 and x > cross:
                cross = x
    out[0] = top
    out[1] = cross


@kernel
def hill_companion(K: np.ndarray, mass: np.ndarray, wr: np.ndarray, c: np.ndarray, omega: float,
                   H: int, idx: np.ndarray, A: np.ndarray) -> None:
    """The companion matrix ``A`` (2m, 2m) = ``[[0, I], [X, Y]]`` of the coefficients ``idx`` (m,)
    of the real layout (row ``r M + m``); ``K`` (N M, N M) [N/m], ``mass`` [kg], ``wr`` [rad/s],
    ``c = 2 zeta w_r`` [1/s] (N,), ``omega`` [rad/s]."""
    M = 2 * H + 1
    m = idx.size
    for p in range(m):
        for s in range(m):
            A[p, s] = 0.0
            A[p, m + s] = 1.0 if p == s else 0.0
    for p in range(m):
        i = idx[p]
        mi = mass[i // M]
        for s in range(m):
            j = idx[s]
            d0, d1 = _mode_terms(i, j, M, omega, wr, c)
            A[m + p, s] = -(K[i, j] / mi + d0)
            A[m + p, m + s] = -d1


@kernel
def hill_strip(wre: np.ndarray, wim: np.ndarray, omega: float, edge_tol: float, out: np.ndarray) -> int:
    """The ``out.size`` Floquet exponents among the Hill eigenvalues ``wre + i wim``, written into
    ``out`` (complex) sorted by imaginary part; returns how many (fewer when there are fewer
    eigenvalues).  ``half = omega / 2``; the eigenvalues are taken by increasing ``|Im|``:

    * inside the strip (``|Im| < half (1 - edge_tol)``) each eigenvalue is one exponent;
    * on its edge (``|Im|`` within ``edge_tol half`` of ``half``) the two copies ``alpha +- i half``
      of one exponent are a conjugate pair: only the member with ``Im > 0`` counts, as
      ``alpha + i half`` (these after every eigenvalue inside, by increasing ``alpha``);
    * beyond the edge (when the strip and its edge hold too few: a mode above the ``H``-th
      harmonic) each eigenvalue is one exponent, moved into the strip by a multiple of
      ``i omega``.
    """
    n = wre.size
    count = out.size
    half = 0.5 * omega
    a = np.abs(wim)
    order = np.argsort(a, kind="mergesort")
    lo = half * (1.0 - edge_tol)
    hi = half * (1.0 + edge_tol)
    k = 0
    for j in order:
        if k == count or a[j] >= lo:
            break
        out[k] = wre[j] + 1j * wim[j]
        k += 1
    if k < count:
        edge = np.empty(n)
        m = 0
        for j in range(n):
            if a[j] >= lo and a[j] <= hi and wim[j] > 0:
                edge[m] = wre[j]
                m += 1
        edge = np.sort(edge[:m])
        for j in range(m):
            if k == count:
                break
            out[k] = edge[j] + 1j * half
            k += 1
    if k < count:
        for j in order:
            if k == count:
                break
            if a[j] > hi:
                out[k] = wre[j] + 1j * (wim[j] - omega * np.round(wim[j] / omega))
                k += 1
    sel = out[:k]
    idx = np.argsort(sel.imag, kind="mergesort")
    tmp = sel[idx]
    out[:k] = tmp
    return k
