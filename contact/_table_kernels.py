"""Numba kernels of the describing-function table (private; see ``contact.table``).

The kernels evaluate the C1 interpolant of ``contact.table`` (grid, regions
and formulas: its module docstring) at many points.  They take the table as
the arrays of :class:`TableArrays` (built by ``contact.table.DFTable``), in
that order, after the points ``(a, b)``:

* :func:`evaluate` ``(a, b, *arrays, want, v, va, vb)``: values into rows of
  ``v`` (n, 4) and, if ``want``, ``d/da``, ``d/db`` into ``va``, ``vb``;
* :func:`eval_derivs` ``(a, b, *arrays, v, va, vb)`` and :func:`eval_values`
  ``(a, b, *arrays, v)``: the same with ``want`` fixed (one compilation each;
  entry points for callers' own kernels, no validation);
* :func:`eval_bcrit` ``(a, arrays.bcq, arrays.xg, arrays.xlut, arrays.par, out)``:
  the interpolated full-slip boundary.

Inputs must be finite and ``>= 0`` (``contact.table`` validates).  The
points inside the grid are evaluated by ``contact._table_cell_kernels.table_loop``;
this module adds the large-``a`` continuation (``a > A``: rigid-Coulomb limit
of ``contact.closed_forms`` plus its correction) and the entry points.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ._jit import inline_kernel, kernel
from ._table_cell_kernels import boundary_q, herm, int_params, s_cell, store_row, table_loop
from .closed_forms import rigid_coulomb_kernel

__all__ = ["TableArrays", "RC_FLOOR", "SYM_KAPPA", "evaluate", "eval_derivs", "eval_values",
           "eval_bcrit", "table_loop"]

RC_FLOOR = 1e-140  # smallest lam on a = A fed to the rigid-Coulomb limit (log-singular slope at 0;
# sqrt(A/a) * 1e-140 stays a normal float for every finite a)
SYM_KAPPA = 0.8  # far field: the diagonal symmetrization acts on b/a > kappa


class TableArrays(NamedTuple):
    """The table as the kernels take it (``*arrays`` after ``(a, b)``), see ``DFTable``.

    Attributes
    ----------
    node : ndarray, shape (NX + 1, NY, 16)
        Node records ``F[4], F_s[4], E[4], E_s[4]``.
    bcq : ndarray, shape (NX + 1, 2)
        ``q = 1 - b_c`` and ``dq/ds`` at the ``s`` nodes.
    xg : ndarray, shape (3, NX + 1)
        ``s``, ``e = s^2 = a - 1`` and ``1/(s[i+1] - s[i])`` at the nodes.
    xlut : ndarray of int64
        Lower-bound ``s`` cell per float-bits bucket of ``e``.
    dist : ndarray, shape (4, NY1)
        ``y`` distances to the boundary on the stick-slip and full-slip
        sides and their inverse spacings.
    lut : ndarray of int64, shape (2, NL)
        Lower-bound ``y`` cell per float-bits bucket of the distance.
    par : ndarray, shape (18,)
        ``DFTable.par`` extended by the cell-lookup constants
        ``[n1, n2, klo1, klo2, nl1, nl2, shift, kx, nlx, shx]``.
    qb, qv : ndarray, shapes (NQ,), (NQ, 8)
        Nodes and values/derivatives of the large-``a`` function ``Q(beta)``.
    far : ndarray, shape (20,)
        Outer-form coefficients of the large-``a`` continuation.
    """

    node: np.ndarray
    bcq: np.ndarray
    xg: np.ndarray
    xlut: np.ndarray
    dist: np.ndarray
    lut: np.ndarray
    par: np.ndarray
    qb: np.ndarray
    qv: np.ndarray
    far: np.ndarray


# ====================================================================== helpers
@inline_kernel
def _find(yn, lo, hi, y):
    """Largest j in [lo, hi) with yn[j] <= y, or lo (binary search, yn increasing)."""
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if yn[mid] <= y:
            lo = mid
        else:
            hi = mid
    return lo


@inline_kernel
def _join(beta, bs):
    """C1 join functions at ``beta = bs`` for ``beta >= bs``: psi0 (1, 0), psi1 (0, 1)."""
    tt = (beta - bs) / bs
    w = 1.0 / (1.0 + tt)
    w2 = w * w
    psi0 = (1.0 + 2.0 * tt) * w2
    psi1 = bs * tt * w2
    dpsi0 = -2.0 * tt * w2 * w / bs
    dpsi1 = (1.0 - tt) * w2 * w
    return psi0, psi1, dpsi0, dpsi1


# ================================================================ far field
@kernel(fastmath=True)
def _qeval(bet, qb, qv, far, out):
    """``Q(beta)`` into ``out[0:4]`` and ``dQ/dbeta`` into ``out[4:8]``."""
    n = qb.shape[0]
    bs = qb[n - 1]
    if bet <= bs:
        j = _find(qb, 0, n - 1, bet)
        h = qb[j + 1] - qb[j]
        t = (bet - qb[j]) / h
        h00, h01, h10, h11, d00, d01, d10, d11 = herm(t)
        for q in range(4):
            out[q] = qv[j, q] * h00 + qv[j + 1, q] * h01 + h * (qv[j, 4 + q] * h10 + qv[j + 1, 4 + q] * h11)
            out[4 + q] = (qv[j, q] * d00 + qv[j + 1, q] * d01) / h + qv[j, 4 + q] * d10 + qv[j + 1, 4 + q] * d11
    else:
        psi0, psi1, dpsi0, dpsi1 = _join(bet, bs)
        for q in range(4):
            out[q] = far[q] + far[4 + q] * psi0 + far[8 + q] * psi1
            out[4 + q] = far[4 + q] * dpsi0 + far[8 + q] * dpsi1


@kernel(fastmath=True)
def _far(a, b, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, v, va, vb, tmp, sc, flag):
    """Large-``a`` continuation (``a > A``), see the ``contact.table`` docstring.

    ``far[0:4]`` outer ``Q``; ``far[4:12]`` its C1 join coefficients;
    ``far[12:20]`` the join coefficients of ``Delta_A``.  Scratch: ``tmp``
    rows 0-3, ``sc`` (5, 4) (rows: a, b, values, d/da, d/db of the table
    evaluation on ``a = A``), ``flag`` (1,) bool.
    """
    A = par[3]
    sA = math.sqrt(A)
    sa = math.sqrt(a)
    rho = sA / sa
    lamA = b * rho / A  # lam on a = A at the same beta = b / sqrt(a)
    if lamA < RC_FLOOR:
        lamA = RC_FLOOR
    lam = rho * lamA
    bet = lamA * sA
    rc = tmp[0]
    rcA = tmp[1]
    qq = tmp[2]
    dA = tmp[3]
    rigid_coulomb_kernel(lam, rc)
    _qeval(bet, qb, qv, far, qq)
    if lamA <= 1.0:
        sc[0, 0] = A
        sc[1, 0] = lamA * A
        tv = sc[2:3]
        ta = sc[3:4]
        tb = sc[4:5]
        # (want passed as a non-literal True: no second compilation of table_loop)
        table_loop(sc[0, :1], sc[1, :1], node, bcq, xg, xlut, dist, lut, par, a > 0.0, tv, ta, tb, flag)
        rigid_coulomb_kernel(lamA, rcA)
        for q in range(4):
            dA[q] = tv[0, q]
            dA[4 + q] = sA * tb[0, q]
        dA[1] -= rcA[0]
        dA[3] -= rcA[1]
        dA[5] -= rcA[2] / sA
        dA[7] -= rcA[3] / sA
    else:
        # outer form Delta_A = (r_A / beta, 0, 1/A, 0), joined C1 at beta = sqrt(A)
        psi0, psi1, dpsi0, dpsi1 = _join(bet, sA)
        for q in range(4):
            dA[q] = far[12 + q] * psi0 + far[16 + q] * psi1
            dA[4 + q] = far[12 + q] * dpsi0 + far[16 + q] * dpsi1
        dA[0] += 1.0 / (sA * bet)
        dA[4] -= 1.0 / (sA * bet * bet)
        dA[2] += 1.0 / A
    rr = rho * rho - rho
    for q in range(4):
        v[q] = rho * dA[q] + rr * qq[q]
    v[1] += rc[0]
    v[3] += rc[1]
    if want:
        for q in range(4):
            frho = dA[q] + (2.0 * rho - 1.0) * qq[q]
            fbet = rho * dA[4 + q] + rr * qq[4 + q]
            va[q] = -(frho * rho + fbet * bet) / (2.0 * a)
            vb[q] = fbet / sa
        va[1] -= rc[2] * lam / a
        va[3] -= rc[3] * lam / a
        vb[1] += rc[2] / a
        vb[3] += rc[3] / a


@kernel(fastmath=True)
def _far_sym(a, b, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, v, va, vb, tmp, sc, flag):
    """:func:`_far` made continuous across ``b = a`` (the swap rule).

    The far-field form is not exactly symmetric on the circle ``b = a``;
    for ``b/a > kappa`` the (u) and (v) values are shifted by
    ``+-delta(a) chi(b/a)``, ``delta = (f_v - f_u)(a, a)/2`` (about 1e-6),
    ``chi`` a C1 step from 0 at ``kappa`` to 1 at 1 with zero slope there.
    """
    _far(a, b, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, v, va, vb, tmp, sc, flag)
    lam = b / a
    if lam <= SYM_KAPPA:
        return
    fd = tmp[7]
    fda = tmp[8]
    fdb = tmp[9]
    _far(a, a, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, a > 0.0, fd, fda, fdb, tmp, sc, flag)
    tt = (lam - SYM_KAPPA) / (1.0 - SYM_KAPPA)
    chi = tt * tt * (3.0 - 2.0 * tt)
    dchi = 6.0 * tt * (1.0 - tt) / (1.0 - SYM_KAPPA)  # d chi / d lam
    for p in range(2):
        dl = 0.5 * (fd[p + 2] - fd[p])
        dla = 0.5 * ((fda[p + 2] + fdb[p + 2]) - (fda[p] + fdb[p]))
        v[p] += dl * chi
        v[p + 2] -= dl * chi
        if want:
            ga = dla * chi - dl * dchi * lam / a
            gb = dl * dchi / a
            va[p] += ga
            va[p + 2] -= ga
            vb[p] += gb
            vb[p + 2] -= gb


# ============================================================== entry points
@kernel
def _bcrit(a, bcq, xg, xlut, par, fb, ib):
    """Interpolated full-slip boundary ``b_c(a)`` for ``a > 1``."""
    A = par[3]
    if a > A:
        rho = math.sqrt(A / a)
        return math.sqrt(a) * (par[5] + par[6] * rho + par[7] * rho * rho)
    i, s, dxs, idx, t = s_cell(a - 1.0, xg, xlut, int_params(par), fb, ib)
    return 1.0 - boundary_q(bcq, i, dxs, herm(t))


@kernel
def evaluate(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, v, va, vb):
    """Values (and derivatives if ``want``) at ``n`` points into rows of (n, 4) arrays.

    Any finite ``a, b >= 0``; ``b > a`` swaps the axes (and the (u), (v)
    function pairs; ``d/da`` and ``d/db`` are exchanged accordingly).
    """
    n = a_in.shape[0]
    todo = np.empty(n, dtype=np.bool_)
    nfar = table_loop(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, want, v, va, vb, todo)
    if nfar == 0:
        return
    tmp = np.empty((10, 8))
    sc = np.empty((5, 4))
    flag = np.empty(1, dtype=np.bool_)
    res = np.zeros((3, 4))  # rows: values, d/da, d/db (internal axes)
    r = res[0]
    ra = res[1]
    rb = res[2]
    for k in range(n):
        if not todo[k]:
            continue
        a = a_in[k]
        b = b_in[k]
        sw = b > a
        if sw:
            a, b = b, a
        _far_sym(a, b, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, r, ra, rb, tmp, sc, flag)
        store_row(k, res, 0, sw, v)
        if want:
            store_row(k, res, 1 + sw, sw, va)
            store_row(k, res, 2 - sw, sw, vb)


@kernel
def eval_derivs(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, v, va, vb):
    """``evaluate(..., want=True)``: the kernel entry for other kernels' callers (no validation).

    ``a_in``, ``b_in`` (n,) finite, >= 0; ``v``, ``va``, ``vb`` (n, 4) outputs;
    the table arrays are ``DFTable.kernel_arrays``.
    """
    evaluate(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, a_in.shape[0] >= 0, v, va, vb)


@kernel
def eval_values(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, v):
    """``evaluate(..., want=False)`` (values only, no validation)."""
    evaluate(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, a_in.shape[0] < 0, v, v, v)


@kernel
def eval_bcrit(a_in, bcq, xg, xlut, par, out):
    """``b_c(a)`` at ``n`` points (``-1`` where ``a <= 1``)."""
    fb = np.empty(1)
    ib = fb.view(np.int64)
    for k in range(a_in.shape[0]):
        a = a_in[k]
        out[k] = _bcrit(a, bcq, xg, xlut, par, fb, ib) if a > 1.0 else -1.0
