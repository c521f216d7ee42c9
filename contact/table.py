"""Tabulated describing functions: C1 interpolation for harmonic balance.

The exact describing functions of :func:`contact.describing_function` (eq. 15
of Yang & Menq 1998, ~1e-10, but 0.3-5 ms per point) are precomputed on a
fixed grid by ``scripts/make_df_table.py`` and shipped as package data
(``contact/data/df_table.npz``).  This module evaluates a C1 piecewise-cubic
interpolant of them, vectorized, in a Numba kernel (about 10 million points
per second on one core, see ``benchmarks/bench_table.py``), together with its
exact partial derivatives (for Newton Jacobians).

Regions (``a >= b >= 0``; ``b > a`` swaps the axes exactly as
:func:`contact.describing_function` does)

``a <= 1``
    Fully stuck, exact closed form: ``fs_u = a, fs_v = b, fc_u = fc_v = 0``.
    The describing functions have a kink at ``a = 1`` (e.g. ``fc_u = (4/pi)
    (1 - 1/a)`` for ``b = 0``, eq. 29), which the interpolant keeps.
``1 < a <= 1000``
    Bicubic Hermite interpolation on a tensor grid in boundary-fitted
    coordinates ``(x, y)``:

    .. math::

        s = \\sqrt{a - 1} = s_0 \\sinh x,\\qquad
        y = \\begin{cases} b / b_c(a) & b \\le b_c(a)\\ \\text{(stick-slip)}\\\\
        1 + \\dfrac{b - b_c(a)}{a - b_c(a)} & b > b_c(a)\\ \\text{(full slip)}
        \\end{cases}

    with ``b_c(a)`` the full-slip boundary (Figure 5), itself interpolated as
    ``b_c = 1 - (a - 1) beta(x)``.  ``x`` is uniform: the grid is dense near
    ``a = 1`` (where the functions are analytic in ``s``, not in ``a``) and
    geometric in ``a`` for large ``a``.  ``y = 1`` is a grid line, so the
    interpolation never crosses the full-slip boundary, where the functions
    are only C1 (their second derivative jumps); the ``y`` nodes are graded
    geometrically towards it on both sides (down to 1e-7 of ``b_c``) to
    resolve the boundary layers near ``(a, b) = (1, 1)``.  The node values
    are exact; the node derivatives come from cubic splines of the node
    values along the grid lines (one-sided at the boundary, so that the
    derivative there is the stick-slip side's).  The ``y``-slopes of the
    lines ``y <= 1`` are stored as ``df/db`` and scaled by ``db/dy`` when
    interpolated along ``x``: the interpolant is then exactly C1 in ``(a, b)``
    across ``y = 1`` as well.
``a > 1000``
    Rigid-Coulomb limit (force along the velocity,
    :func:`contact.rigid_coulomb_df`) plus its large-``a`` correction,
    continued from the table at ``a = A = 1000`` along ``beta = b/sqrt(a)``:

    .. math::

        f(a, b) = f_{RC}(b/a) + \\rho\\,\\Delta_A(\\beta) + (\\rho^2 - \\rho)\\,
        Q(\\beta),\\qquad \\rho = \\sqrt{A/a},

    ``Delta_A(beta) = f_table(A, beta sqrt(A)) - f_RC(beta/sqrt(A))`` (so the
    value and the ``b``-derivative are continuous at ``a = A``) and ``Q`` a
    tabulated C1 function matching the ``a``-derivative at ``A``.  This is
    the two-term expansion ``f - f_RC = r Phi_1(beta) + r^2 Phi_2(beta)``,
    ``r = a^{-1/2}``, of the inner (stick-slip) scale ``b ~ sqrt(a)``, which
    reduces to ``fs_u = 1/b, fs_v = 1/a`` for ``b >> sqrt(a)``.  For
    ``b > sqrt(a A)`` (no table point on the same ``beta``) that outer form
    is used, joined C1.  Measured error: see :data:`TABLE_INFO`
    (``"far_errors"``): about 1e-5, against 4.5e-2 for ``f_RC`` alone.

Errors (measured by the generator on a validation sample against the exact
solver, stored in the table and shown by :data:`TABLE_INFO`): see
``TABLE_INFO["errors"]``; the bound is 1e-4 on ``0 <= b <= a <= 1000``.

Module attributes (loaded lazily, on first use)
-----------------------------------------------
TABLE : DFTable
    The loaded table.
TABLE_INFO : dict
    Grid description, generation metadata and measured errors.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit

from ._validation import FrictionInputError

__all__ = [
    "DFTable",
    "df_table",
    "df_table_namedtuple",
    "full_slip_boundary_table",
    "load_table",
]

_TABLE_FILE = "data/df_table.npz"
_FORMAT_VERSION = 1
_RC_FLOOR = 1e-280  # smallest lam fed to the rigid-Coulomb limit (its slope is log-singular at 0)
_SYM_KAPPA = 0.8  # far field: the diagonal symmetrization acts on b/a > kappa

# layout of the per-node record (16 floats): F[4], F_x[4], E[4], E_x[4]
# (E = df/db on lines y <= 1, df/dy on lines y > 1; functions in the order
# fs_u, fc_u, fs_v, fc_v)


# ====================================================================== kernels
@njit(cache=True, inline="always", error_model="numpy")
def _herm(t):
    """Cubic Hermite basis on [0, 1] and its derivatives."""
    t2 = t * t
    u = 1.0 - t
    h00 = (1.0 + 2.0 * t) * u * u
    h01 = t2 * (3.0 - 2.0 * t)
    h10 = t * u * u
    h11 = t2 * (t - 1.0)
    d00 = -6.0 * t * u
    d01 = 6.0 * t * u
    d10 = u * (1.0 - 3.0 * t)
    d11 = t * (3.0 * t - 2.0)
    return h00, h01, h10, h11, d00, d01, d10, d11


@njit(cache=True, error_model="numpy")
def _rc_eval(lam, out):
    """Rigid-Coulomb limit ``(fc_u, fc_v)`` and ``d/dlam`` for ``0 < lam <= 1``.

    With ``m = 1 - lam^2``, ``P = (K - E)/m``, ``Q = K - P`` (complete elliptic
    integrals of parameter ``m``): ``fc_u = (4/pi) Q``, ``fc_v = (4/pi) lam P``.
    Arithmetic-geometric mean for ``m >= 0.1``, power series below (no
    cancellation at ``lam -> 1``).  Writes ``out[0:4] = fc_u, fc_v, dfc_u,
    dfc_v``.
    """
    c4 = 4.0 / math.pi
    m = (1.0 - lam) * (1.0 + lam)
    if m < 0.1:
        # K = pi/2 sum c_n m^n, c_n = ((2n-1)!!/(2n)!!)^2;
        # P = pi/2 sum c_{n+1} (2n+2)/(2n+1) m^n, Q = pi/2 sum (c_n - p_n) m^n
        cn = 1.0
        P = 0.0
        Qv = 0.0
        dP = 0.0
        dQ = 0.0
        mp = 1.0  # m^n
        mpd = 0.0  # n m^(n-1)
        for n in range(40):
            cn1 = cn * ((2.0 * n + 1.0) / (2.0 * n + 2.0)) ** 2
            pn = cn1 * (2.0 * n + 2.0) / (2.0 * n + 1.0)
            qn = cn - pn
            P += pn * mp
            Qv += qn * mp
            dP += pn * mpd
            dQ += qn * mpd
            mpd = (n + 1.0) * mp
            mp *= m
            cn = cn1
            if mp < 1e-18 and mpd < 1e-18:
                break
        h = 0.5 * math.pi
        P *= h
        Qv *= h
        dP *= h
        dQ *= h
    else:
        a0 = 1.0
        g0 = lam
        s = 0.5 * m  # sum 2^(n-1) c_n^2 with c_0^2 = m
        p2 = 1.0
        for _ in range(60):
            a1 = 0.5 * (a0 + g0)
            g1 = math.sqrt(a0 * g0)
            c = 0.5 * (a0 - g0)
            s += p2 * c * c
            p2 *= 2.0
            a0 = a1
            g0 = g1
            if abs(c) < 1e-17 * a0:
                break
        K = 0.5 * math.pi / a0
        KmE = K * s
        E = K - KmE
        P = KmE / m
        Qv = K - P
        dQ = (P - 0.5 * K) / m
        out[0] = c4 * Qv
        out[1] = c4 * lam * P
        out[2] = c4 * dQ * (-2.0 * lam)
        # d(lam P)/dlam = P - 2 lam^2 dP/dm, dP/dm = (E/(2 lam^2) - P)/m
        out[3] = c4 * (P - (E - 2.0 * lam * lam * P) / m)
        return
    out[0] = c4 * Qv
    out[1] = c4 * lam * P
    out[2] = c4 * dQ * (-2.0 * lam)
    out[3] = c4 * (P - 2.0 * lam * lam * dP)


@njit(cache=True, inline="always", error_model="numpy")
def _find(yn, lo, hi, y):
    """Largest j in [lo, hi) with yn[j] <= y, or lo (binary search, yn increasing)."""
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if yn[mid] <= y:
            lo = mid
        else:
            hi = mid
    return lo



@njit(cache=True, inline="always", error_model="numpy")
def _bc_eval(a, beta, par):
    """``(b_c, db_c/dx, da/dx, x-cell i, t)`` of the interpolated boundary, ``1 < a <= A``."""
    s0 = par[0]
    dxs = par[1]
    nx = int(par[2])
    e = a - 1.0
    s = math.sqrt(e)
    z = s / s0
    x = math.asinh(z)
    xi = x / dxs
    i = int(xi)
    if i > nx - 1:
        i = nx - 1
    t = xi - i
    if t > 1.0:
        t = 1.0
    return e, s, z, i, t


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _core(a, b, node, beta, yn, par, want, v, va, vb, w):
    """Table interpolant at ``1 < a <= A``, ``0 <= b <= a``.

    Writes the values into ``v[0:4]`` and, if ``want``, ``df/da`` and
    ``df/db`` into ``va[0:4]``, ``vb[0:4]``; ``w`` is scratch, shape (8, 4).
    Returns ``b_c(a)``.  ``par = [s0, dx, nx, A, jb, c0, c1, c2]``.

    Along the diagonal line ``y = 2`` (``b = a``) the ``y``-slopes of the
    (u) and (v) functions are corrected by a common amount so that
    ``df_u/db + df_v/db = d f(a, a)/da`` holds exactly: with the swap rule
    for ``b > a`` the interpolant is then C1 across ``b = a`` too.
    """
    dxs = par[1]
    s0 = par[0]
    jb = int(par[4])
    ny = yn.shape[0]
    e, s, z, i, t = _bc_eval(a, beta, par)
    sq = math.sqrt(1.0 + z * z)
    dadx = 2.0 * s * s0 * sq  # da/dx
    h00, h01, h10, h11, d00, d01, d10, d11 = _herm(t)
    # b_c(x) = 1 - e beta(x), e = a - 1
    bt = beta[i, 0] * h00 + beta[i + 1, 0] * h01 + dxs * (beta[i, 1] * h10 + beta[i + 1, 1] * h11)
    btx = (beta[i, 0] * d00 + beta[i + 1, 0] * d01) / dxs + beta[i, 1] * d10 + beta[i + 1, 1] * d11
    bc = 1.0 - e * bt
    S2 = e * (1.0 + bt)  # a - b_c > 0
    S2x = dadx * (1.0 + bt) + e * btx
    if b <= bc:
        y = b / bc
        j = _find(yn, 0, jb, y)
        S = bc
        Sx = -dadx * bt - e * btx  # d b_c / dx
    else:
        y = 1.0 + (b - bc) / S2
        if y > 2.0:
            y = 2.0
        j = _find(yn, jb, ny - 1, y)
        S = S2
        Sx = S2x
    hy = yn[j + 1] - yn[j]
    u = (y - yn[j]) / hy
    g00, g01, g10, g11, e00, e01, e10, e11 = _herm(u)
    n00 = node[i, j]
    n10 = node[i + 1, j]
    n01 = node[i, j + 1]
    n11 = node[i + 1, j + 1]
    # w rows: L0, L1, G0, G1 and their x-derivatives
    for q in range(4):
        w[0, q] = n00[q] * h00 + n10[q] * h01 + dxs * (n00[4 + q] * h10 + n10[4 + q] * h11)
        w[1, q] = n01[q] * h00 + n11[q] * h01 + dxs * (n01[4 + q] * h10 + n11[4 + q] * h11)
        E0 = n00[8 + q] * h00 + n10[8 + q] * h01 + dxs * (n00[12 + q] * h10 + n10[12 + q] * h11)
        E1 = n01[8 + q] * h00 + n11[8 + q] * h01 + dxs * (n01[12 + q] * h10 + n11[12 + q] * h11)
        w[4, q] = (n00[q] * d00 + n10[q] * d01) / dxs + n00[4 + q] * d10 + n10[4 + q] * d11
        w[5, q] = (n01[q] * d00 + n11[q] * d01) / dxs + n01[4 + q] * d10 + n11[4 + q] * d11
        E0x = (n00[8 + q] * d00 + n10[8 + q] * d01) / dxs + n00[12 + q] * d10 + n10[12 + q] * d11
        E1x = (n01[8 + q] * d00 + n11[8 + q] * d01) / dxs + n01[12 + q] * d10 + n11[12 + q] * d11
        # lines y <= 1 store df/db: their y-slope is (db/dy) df/db, db/dy = S(x)
        if j <= jb:
            w[2, q] = S * E0
            w[6, q] = Sx * E0 + S * E0x
        else:
            w[2, q] = E0
            w[6, q] = E0x
        if j + 1 <= jb:
            w[3, q] = S * E1
            w[7, q] = Sx * E1 + S * E1x
        else:
            w[3, q] = E1
            w[7, q] = E1x
    if j + 1 == ny - 1:
        # diagonal: G_u + G_v = S2 L'/a' (L_u = L_v there), split evenly
        dxx = dxs * dxs
        c00 = 12.0 * t - 6.0
        c10 = 6.0 * t - 4.0
        c11 = 6.0 * t - 2.0
        a2 = 2.0 * (s0 * s0 + 2.0 * e)  # d^2 a / dx^2
        for p in range(2):
            Lx = w[5, p]
            Lxx = (n01[p] - n11[p]) * c00 / dxx + (n01[4 + p] * c10 + n11[4 + p] * c11) / dxs
            tgt = S2 * Lx / dadx
            tgx = (S2x * Lx + S2 * Lxx - S2 * Lx * a2 / dadx) / dadx
            dg = 0.5 * (tgt - w[3, p] - w[3, p + 2])
            dgx = 0.5 * (tgx - w[7, p] - w[7, p + 2])
            w[3, p] += dg
            w[3, p + 2] += dg
            w[7, p] += dgx
            w[7, p + 2] += dgx
    for q in range(4):
        v[q] = w[0, q] * g00 + w[1, q] * g01 + hy * (w[2, q] * g10 + w[3, q] * g11)
    if want:
        # chain rule (x, y) -> (a, b)
        xa = 1.0 / dadx
        bca = (-dadx * bt - e * btx) * xa  # d b_c / da
        if b <= bc:
            ya = -y * bca / bc
            yb = 1.0 / bc
        else:
            ya = -(bca + (y - 1.0) * (1.0 - bca)) / S2
            yb = 1.0 / S2
        for q in range(4):
            fx = w[4, q] * g00 + w[5, q] * g01 + hy * (w[6, q] * g10 + w[7, q] * g11)
            fy = (w[0, q] * e00 + w[1, q] * e01) / hy + w[2, q] * e10 + w[3, q] * e11
            va[q] = fx * xa + fy * ya
            vb[q] = fy * yb
    return bc


@njit(cache=True, inline="always", error_model="numpy")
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


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _qeval(bet, qb, qv, far, out):
    """``Q(beta)`` into ``out[0:4]`` and ``dQ/dbeta`` into ``out[4:8]``."""
    n = qb.shape[0]
    bs = qb[n - 1]
    if bet <= bs:
        j = _find(qb, 0, n - 1, bet)
        h = qb[j + 1] - qb[j]
        t = (bet - qb[j]) / h
        h00, h01, h10, h11, d00, d01, d10, d11 = _herm(t)
        for q in range(4):
            out[q] = qv[j, q] * h00 + qv[j + 1, q] * h01 + h * (qv[j, 4 + q] * h10 + qv[j + 1, 4 + q] * h11)
            out[4 + q] = (qv[j, q] * d00 + qv[j + 1, q] * d01) / h + qv[j, 4 + q] * d10 + qv[j + 1, 4 + q] * d11
    else:
        psi0, psi1, dpsi0, dpsi1 = _join(bet, bs)
        for q in range(4):
            out[q] = far[q] + far[4 + q] * psi0 + far[8 + q] * psi1
            out[4 + q] = far[4 + q] * dpsi0 + far[8 + q] * dpsi1


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _far(a, b, node, beta, yn, par, qb, qv, far, want, v, va, vb, tmp, w):
    """Large-``a`` continuation (``a > A``), see the module docstring.

    ``far[0:4]`` outer ``Q``; ``far[4:12]`` its C1 join coefficients;
    ``far[12:20]`` the join coefficients of ``Delta_A``.  ``tmp`` rows 0-6
    and ``w`` are scratch.
    """
    A = par[3]
    sA = math.sqrt(A)
    sa = math.sqrt(a)
    rho = sA / sa
    lamA = b * rho / A  # lam on a = A at the same beta = b / sqrt(a)
    if lamA < _RC_FLOOR:
        lamA = _RC_FLOOR
    lam = rho * lamA
    bet = lamA * sA
    rc = tmp[0]
    rcA = tmp[1]
    qq = tmp[2]
    dA = tmp[3]
    tv = tmp[4]
    ta = tmp[5]
    tb = tmp[6]
    _rc_eval(lam, rc)
    _qeval(bet, qb, qv, far, qq)
    if lamA <= 1.0:
        _core(A, lamA * A, node, beta, yn, par, True, tv, ta, tb, w)
        _rc_eval(lamA, rcA)
        for q in range(4):
            dA[q] = tv[q]
            dA[4 + q] = sA * tb[q]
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


@njit(cache=True, error_model="numpy")
def _bcrit(a, beta, par):
    """Interpolated full-slip boundary ``b_c(a)`` for ``a > 1``."""
    A = par[3]
    if a > A:
        rho = math.sqrt(A / a)
        return math.sqrt(a) * (par[5] + par[6] * rho + par[7] * rho * rho)
    dxs = par[1]
    e, s, z, i, t = _bc_eval(a, beta, par)
    h00, h01, h10, h11, d00, d01, d10, d11 = _herm(t)
    bt = beta[i, 0] * h00 + beta[i + 1, 0] * h01 + dxs * (beta[i, 1] * h10 + beta[i + 1, 1] * h11)
    return 1.0 - e * bt


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _far_sym(a, b, node, beta, yn, par, qb, qv, far, want, v, va, vb, tmp, w):
    """:func:`_far` made continuous across ``b = a`` (the swap rule).

    The far-field form is not exactly symmetric on the circle ``b = a``;
    for ``b/a > kappa`` the (u) and (v) values are shifted by
    ``+-delta(a) chi(b/a)``, ``delta = (f_v - f_u)(a, a)/2`` (about 1e-6),
    ``chi`` a C1 step from 0 at ``kappa`` to 1 at 1 with zero slope there.
    """
    _far(a, b, node, beta, yn, par, qb, qv, far, want, v, va, vb, tmp, w)
    lam = b / a
    if lam <= _SYM_KAPPA:
        return
    fd = tmp[7]
    fda = tmp[8]
    fdb = tmp[9]
    _far(a, a, node, beta, yn, par, qb, qv, far, True, fd, fda, fdb, tmp, w)
    tt = (lam - _SYM_KAPPA) / (1.0 - _SYM_KAPPA)
    chi = tt * tt * (3.0 - 2.0 * tt)
    dchi = 6.0 * tt * (1.0 - tt) / (1.0 - _SYM_KAPPA)  # d chi / d lam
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


@njit(cache=True, error_model="numpy")
def _eval_point(a, b, node, beta, yn, par, qb, qv, far, want, v, va, vb, tmp, w):
    """One point, any ``a, b >= 0`` (finite); handles the swap ``b > a``."""
    sw = b > a
    if sw:
        a, b = b, a
    if a <= 1.0:
        v[0] = a
        v[1] = 0.0
        v[2] = b
        v[3] = 0.0
        if want:
            for q in range(4):
                va[q] = 0.0
                vb[q] = 0.0
            va[0] = 1.0
            vb[2] = 1.0
    elif a <= par[3]:
        _core(a, b, node, beta, yn, par, want, v, va, vb, w)
    else:
        _far_sym(a, b, node, beta, yn, par, qb, qv, far, want, v, va, vb, tmp, w)
    if sw:
        # internal (u, v) = given (v, u): swap the function pairs ...
        for q in range(2):
            t0 = v[q]
            v[q] = v[q + 2]
            v[q + 2] = t0
        if want:
            # ... and d/da (given) = d/db (internal), d/db (given) = d/da (internal)
            for q in range(2):
                ta = va[q]
                tb = vb[q]
                va[q] = vb[q + 2]
                vb[q] = va[q + 2]
                va[q + 2] = tb
                vb[q + 2] = ta


@njit(cache=True, error_model="numpy")
def _eval_values(a_in, b_in, node, beta, yn, par, qb, qv, far, v):
    """Values at ``n`` points: ``v`` shape (n, 4)."""
    tmp = np.empty((10, 8))
    w = np.empty((8, 4))
    va = np.empty(4)
    vb = np.empty(4)
    for k in range(a_in.shape[0]):
        _eval_point(a_in[k], b_in[k], node, beta, yn, par, qb, qv, far, False, v[k], va, vb, tmp, w)


@njit(cache=True, error_model="numpy")
def _eval_derivs(a_in, b_in, node, beta, yn, par, qb, qv, far, v, va, vb):
    """Values and partial derivatives at ``n`` points, each (n, 4)."""
    tmp = np.empty((10, 8))
    w = np.empty((8, 4))
    for k in range(a_in.shape[0]):
        _eval_point(a_in[k], b_in[k], node, beta, yn, par, qb, qv, far, True, v[k], va[k], vb[k], tmp, w)


@njit(cache=True, error_model="numpy")
def _eval_bcrit(a_in, beta, par, out):
    """``b_c(a)`` at ``n`` points (``-1`` where ``a <= 1``)."""
    for k in range(a_in.shape[0]):
        a = a_in[k]
        out[k] = _bcrit(a, beta, par) if a > 1.0 else -1.0


# ====================================================================== table object
@dataclass(frozen=True)
class DFTable:
    """The describing-function table (arrays as stored in the ``.npz``).

    Attributes
    ----------
    node : ndarray, shape (NX + 1, NY, 16)
        Per node ``F[4], F_x[4], E[4], E_x[4]`` for ``(fs_u, fc_u, fs_v,
        fc_v)``: values, ``x``-derivatives along the line ``y = const``, and
        ``E = df/db`` (lines ``y <= 1``) or ``df/dy`` (lines ``y > 1``) with
        its ``x``-derivative.
    beta : ndarray, shape (NX + 1, 2)
        ``beta = (1 - b_c)/(a - 1)`` and ``d beta/dx`` at the ``x`` nodes.
    y : ndarray, shape (NY,)
        ``y`` nodes in ``[0, 2]``; ``y[jb] = 1`` is the full-slip boundary.
    par : ndarray, shape (8,)
        ``[s0, dx, nx, A, jb, c0, c1, c2]``; ``b_c = sqrt(a) (c0 + c1 rho +
        c2 rho^2)`` for ``a > A``, ``rho = sqrt(A/a)``.
    q_beta, q : ndarray, shapes (NQ,), (NQ, 8)
        Nodes ``beta`` and values/derivatives of the large-``a`` function
        ``Q(beta)``.
    far : ndarray, shape (20,)
        Outer-form coefficients of the large-``a`` continuation.
    info : dict
        Grid description, generation metadata and measured errors.
    """

    node: np.ndarray
    beta: np.ndarray
    y: np.ndarray
    par: np.ndarray
    q_beta: np.ndarray
    q: np.ndarray
    far: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def a_max(self) -> float:
        """Largest tabulated major semi-axis ``A`` [1]."""
        return float(self.par[3])

    @property
    def x(self) -> np.ndarray:
        """``x`` nodes, ``x_i = i dx``."""
        return self.par[1] * np.arange(self.node.shape[0])

    @property
    def a(self) -> np.ndarray:
        """Major semi-axis at the ``x`` nodes, ``1 + (s0 sinh x)^2``."""
        return 1.0 + (self.par[0] * np.sinh(self.x)) ** 2

    def arrays(self) -> tuple:
        return (self.node, self.beta, self.y, self.par, self.q_beta, self.q, self.far)

    @classmethod
    def from_npz(cls, source) -> "DFTable":
        with np.load(source, allow_pickle=False) as z:
            fmt = int(z["format_version"])
            if fmt != _FORMAT_VERSION:
                raise RuntimeError(f"describing-function table format {fmt}, expected {_FORMAT_VERSION}; "
                                   "regenerate it with scripts/make_df_table.py")
            info = json.loads(str(z["info_json"]))
            arr = {k: np.ascontiguousarray(z[k], dtype=np.float64)
                   for k in ("node", "beta", "y", "par", "q_beta", "q", "far")}
        return cls(info=info, **arr)


_TABLE: DFTable | None = None


def load_table(path=None) -> DFTable:
    """Load the table (the shipped one by default; cached)."""
    global _TABLE
    if path is not None:
        return DFTable.from_npz(path)
    if _TABLE is None:
        from importlib.resources import files

        res = files("contact").joinpath(_TABLE_FILE)
        with res.open("rb") as fh:
            _TABLE = DFTable.from_npz(fh)
    return _TABLE


def __getattr__(name: str) -> Any:
    # lazily loaded module attributes (PEP 562)
    if name == "TABLE":
        return load_table()
    if name == "TABLE_INFO":
        return load_table().info
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ====================================================================== public API
def _as_nonneg(name: str, value) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise FrictionInputError(f"`{name}` must be a real number or array, got {value!r}") from None
    bad = ~(np.isfinite(arr) & (arr >= 0.0))
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0]) if arr.ndim else ()
        x = float(arr[idx])
        rule = "finite" if not math.isfinite(x) else ">= 0"
        where = f" at index {idx}" if arr.ndim else ""
        raise FrictionInputError(f"`{name}` must be {rule}, got {x!r}{where}")
    return arr


def _prepare(a, b):
    aa = _as_nonneg("a", a)
    bb = _as_nonneg("b", b)
    try:
        A, B = np.broadcast_arrays(aa, bb)
    except ValueError:
        raise FrictionInputError(
            f"`a` and `b` must broadcast together, got shapes {aa.shape} and {bb.shape}") from None
    shape = A.shape
    return np.ascontiguousarray(A).reshape(-1), np.ascontiguousarray(B).reshape(-1), shape


def df_table(a, b, derivatives: bool = False, *, table: DFTable | None = None):
    """Tabulated describing functions (eq. 15), C1 interpolant, vectorized.

    Parameters
    ----------
    a, b : array_like
        Semi-axes of the dimensionless motion ``u_bar = k u / (mu n) =
        (a cos th, b sin th)`` [1], ``>= 0`` and finite, broadcast together.
        ``b > a`` swaps the axes as :func:`contact.describing_function` does:
        the (u) and (v) function pairs are exchanged.
    derivatives : bool
        Also return the partial derivatives of the interpolant.
    table : DFTable, optional
        Table to use (default: the shipped one, :data:`TABLE`).

    Returns
    -------
    values : ndarray, shape ``broadcast_shape + (4,)``
        ``(fs_u, fc_u, fs_v, fc_v)`` [1].
    d_da, d_db : ndarray, same shape (only with ``derivatives=True``)
        Exact partial derivatives ``d/da``, ``d/db`` of the returned values
        (continuous except across ``a = 1``, where the describing functions
        themselves have a kink; ``d/da`` grows like ``(a - 1)^{-1/2}`` just
        above ``a = 1`` where ``b`` is close to ``a``, as the exact functions
        do, e.g. ``fc = sqrt(1 - 1/a^2)`` on the circle).

    Notes
    -----
    Absolute error <= 1e-4 for ``0 <= b <= a <= 1000`` (measured values in
    :data:`TABLE_INFO`); exact for ``a <= 1``; rigid-Coulomb limit with its
    large-``a`` correction beyond ``a = 1000``.  See the module docstring.
    """
    A, B, shape = _prepare(a, b)
    tab = load_table() if table is None else table
    n = A.shape[0]
    v = np.empty((n, 4))
    if not derivatives:
        _eval_values(A, B, *tab.arrays(), v)
        return v.reshape(shape + (4,))
    va = np.empty((n, 4))
    vb = np.empty((n, 4))
    _eval_derivs(A, B, *tab.arrays(), v, va, vb)
    return v.reshape(shape + (4,)), va.reshape(shape + (4,)), vb.reshape(shape + (4,))


def full_slip_boundary_table(a, *, table: DFTable | None = None):
    """Interpolated full-slip boundary ``b_c(a)`` (Figure 5), vectorized.

    ``b_c`` is tabulated with the describing functions (error about 1e-9 for
    ``a <= 1000``; beyond, ``sqrt(a) (c0 + c1 rho + c2 rho^2)`` fitted to
    exact values up to ``a = 1e5``).  Returns ``nan`` where ``a <= 1``
    (stuck for every ``b <= a``).
    """
    aa = _as_nonneg("a", a)
    tab = load_table() if table is None else table
    flat = np.ascontiguousarray(aa).reshape(-1)
    out = np.empty(flat.shape[0])
    _eval_bcrit(flat, tab.beta, tab.par, out)
    out[out < 0.0] = np.nan
    res = out.reshape(aa.shape)
    return float(res) if res.ndim == 0 else res


def df_table_namedtuple(a, b, *, table: DFTable | None = None):
    """Tabulated describing functions as a :class:`contact.DescribingFunction`.

    Fields are arrays of the broadcast shape (floats, a ``str`` regime and a
    ``bool`` for scalar input): ``a, b`` as given, ``fs_u, fc_u, fs_v,
    fc_v`` [1], ``energy = pi (a fc_u + b fc_v)`` [(mu n)^2/k], ``regime``
    (``"stuck"`` for ``max(a, b) <= 1``, else ``"stick-slip"`` below the
    interpolated full-slip boundary, ``"slip"`` above) and ``swapped``
    (``b > a``).  Used by ``describing_function(a, b, method="table")``.
    """
    from .ellipse import DescribingFunction

    A, B, shape = _prepare(a, b)
    tab = load_table() if table is None else table
    v = np.empty((A.shape[0], 4))
    _eval_values(A, B, *tab.arrays(), v)
    major = np.maximum(A, B)
    minor = np.minimum(A, B)
    bc = np.empty(A.shape[0])
    _eval_bcrit(major, tab.beta, tab.par, bc)
    regime = np.where(major <= 1.0, "stuck", np.where(minor < bc, "stick-slip", "slip"))
    energy = math.pi * (A * v[:, 1] + B * v[:, 3])
    swapped = B > A
    if shape == ():
        return DescribingFunction(float(A[0]), float(B[0]), float(v[0, 0]), float(v[0, 1]),
                                  float(v[0, 2]), float(v[0, 3]), float(energy[0]), str(regime[0]),
                                  bool(swapped[0]))
    r = lambda x: x.reshape(shape)  # noqa: E731
    return DescribingFunction(r(A), r(B), r(v[:, 0]), r(v[:, 1]), r(v[:, 2]), r(v[:, 3]), r(energy),
                              r(regime), r(swapped))
