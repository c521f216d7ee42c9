"""Tabulated describing functions: C1 interpolation for harmonic balance.

The exact describing functions of :func:`contact.describing_function` (eq. 15
of Yang & Menq 1998, ~1e-10, but 0.3-5 ms per point) are precomputed on a
fixed grid by ``scripts/make_df_table.py`` and shipped as package data
(``contact/data/df_table.npz``, 2.4 MB).  :func:`df_table` evaluates a C1
piecewise-cubic interpolant of them and its exact partial derivatives (for
Newton Jacobians), vectorized, in a Numba kernel: about 2e7 points per second
for the values and 1e7 with the derivatives on one otherwise idle 2 GHz core
(about half that on a busy shared machine; ``benchmarks/bench_table.py``).

Regions (``a >= b >= 0``; ``b > a`` swaps the axes exactly as
:func:`contact.describing_function` does: the (u) and (v) function pairs and
``d/da``, ``d/db`` are exchanged)

``a <= 1``
    Fully stuck, exact closed form: ``fs_u = a, fs_v = b, fc_u = fc_v = 0``.
    The describing functions have a kink at ``a = 1`` (e.g. ``fc_u = (4/pi)
    (1 - 1/a)`` for ``b = 0``, eq. 29), which the interpolant keeps: it is
    continuous there, its derivatives are not.
``1 < a <= A = 1000``
    Bicubic Hermite interpolation in boundary-fitted coordinates ``(s, y)``:

    .. math::

        s = \\sqrt{a - 1},\\qquad
        y = \\begin{cases} b / b_c(a) & b \\le b_c(a)\\ \\text{(stick-slip)}\\\\
        1 + \\dfrac{b - b_c(a)}{a - b_c(a)} & b > b_c(a)\\ \\text{(full slip)}
        \\end{cases}

    ``b_c(a)`` is the full-slip boundary (Figure 5), tabulated as
    ``1 - b_c`` (cubic Hermite in ``s``: exact to ~1e-9 at the nodes, ~2e-7
    between them).  The ``s`` nodes are ``s0 sinh(i dx)``:
    dense near ``a = 1``, where the functions are analytic in ``s`` rather
    than in ``a`` (``fc = sqrt(1 - 1/a^2)`` on the circle, eq. 23), and
    geometric in ``a`` beyond.  ``y = 1`` is a grid line, so no cell
    straddles the full-slip boundary, across which the functions are only C1
    (their second derivative jumps); the ``y`` nodes are graded
    geometrically towards it on both sides (down to 1e-7 and 1e-6) for the
    boundary layers near ``(a, b) = (1, 1)``.  Node values are exact; node
    derivatives come from cubic splines of the node values along the grid
    lines (in ``b`` on each side of the boundary, the full-slip side clamped
    to the stick-slip side's slope there; in ``s``, with zero slope at
    ``s = 0`` on the stick-slip side).  The ``y``-slopes of the lines
    ``y <= 1`` are stored as ``df/db`` and multiplied by ``db/dy`` after the
    interpolation in ``s``, which makes the interpolant exactly C1 in
    ``(a, b)`` across ``y = 1``; on the diagonal ``y = 2`` the ``y``-slopes
    of the (u) and (v) functions get a common correction so that
    ``df_u/db + df_v/db = d f(a, a)/da``, which makes the swap rule exactly
    C1 across ``b = a``.
``a > A``
    Rigid-Coulomb limit (force along the velocity,
    :func:`contact.rigid_coulomb_df`) plus its large-``a`` correction,
    continued from the table at ``a = A`` along ``beta = b/sqrt(a)``:

    .. math::

        f(a, b) = f_{RC}(b/a) + \\rho\\,\\Delta_A(\\beta)
        + (\\rho^2 - \\rho)\\, Q(\\beta),\\qquad \\rho = \\sqrt{A/a},

    with ``Delta_A(beta) = f_table(A, beta sqrt(A)) - f_RC(beta/sqrt(A))``
    (so the values and ``d/db`` are continuous at ``a = A``) and ``Q`` a
    tabulated C1 function that matches ``d/da`` there (to ~1e-8 absolute,
    ~1e-5 of its size).  This
    is the two-term expansion ``f - f_RC = r Phi_1(beta) + r^2 Phi_2(beta)``,
    ``r = a^{-1/2}``, on the scale ``b ~ sqrt(a)`` of the stick phases (the
    stick-slip region is ``b < 0.4766 sqrt(a)`` there), which reduces to
    ``fs_u = 1/b``, ``fs_v = 1/a`` for ``b >> sqrt(a)``; for ``b > sqrt(a A)``
    (no table point with the same ``beta``) that outer form is used, joined
    C1.  ``f_RC`` is evaluated from complete elliptic integrals.  Measured
    error (``TABLE_INFO["far_errors"]``, exact solver at ``a = 2000 .. 1e5``):
    a few 1e-6, against up to 4e-2 for ``f_RC`` alone; the correction
    vanishes like ``a^{-1/2}``.  Across ``b = a`` this region is continuous
    (the (u), (v) values are symmetrized there) and its derivatives are
    continuous to ~1e-6 of their size.

Errors: measured by the generator against the exact solver on a validation
sample with a fixed seed and stored with the table (``TABLE_INFO["errors"]``);
max about 4e-6 on ``0 <= b <= a <= 1000`` (bound of the issue: 1e-4).

Module attributes (loaded lazily, on first use; PEP 562)
--------------------------------------------------------
TABLE : DFTable
    The shipped table.
TABLE_INFO : dict
    Its grid description, generation metadata and measured errors.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from ._validation import FrictionInputError

if TYPE_CHECKING:  # pragma: no cover
    from .ellipse import DescribingFunction

__all__ = [
    "DFTable",
    "df_table",
    "df_table_namedtuple",
    "full_slip_boundary_table",
    "load_table",
]

_TABLE_FILE = "data/df_table.npz"
_FORMAT_VERSION = 1
_RC_FLOOR = 1e-140  # smallest lam on a = A fed to the rigid-Coulomb limit (log-singular slope at 0;
# sqrt(A/a) * 1e-140 stays a normal float for every finite a)
_SYM_KAPPA = 0.8  # far field: the diagonal symmetrization acts on b/a > kappa

# layout of the per-node record (16 floats): F[4], F_s[4], E[4], E_s[4]
# (E = df/db on lines y <= 1, df/dy on lines y > 1; s = sqrt(a - 1); the
# functions in the order fs_u, fc_u, fs_v, fc_v)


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


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _table_loop(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, want, v, va, vb, far_todo):
    """Table interpolant at ``n`` points, rows of ``v``, ``va``, ``vb`` (n, 4).

    Handles the swap ``b > a``, the stuck closed form ``a <= 1`` and the
    table ``1 < a <= A``; points with ``max(a, b) > A`` are only flagged in
    ``far_todo`` (bool, n) and their count returned.  Everything is inline
    (no calls passing arrays: Numba would reference-count them per point).

    Cell lookup, O(1) without branches: the float bits of ``e = a - 1`` (for
    the ``s`` cell) and of the distance ``d`` to the boundary (for the ``y``
    cell) are monotone in the value; ``bits >> shift`` is a bucket holding at
    most one node (checked when the table is loaded), whose lower-bound cell
    is tabulated (``xlut``, ``lut``); one compare finishes.

    Along the diagonal line ``y = 2`` (``b = a``) the ``y``-slopes of the
    (u) and (v) functions are corrected by a common amount so that
    ``df_u/db + df_v/db = d f(a, a)/da`` holds exactly: with the swap rule
    for ``b > a`` the interpolant is then C1 across ``b = a`` too.
    """
    nx = int(par[2])
    A = par[3]
    jb = int(par[4])
    n1 = int(par[8])
    n2 = int(par[9])
    klo1 = int(par[10])
    klo2 = int(par[11])
    nl1 = int(par[12])
    nl2 = int(par[13])
    shift = int(par[14])
    kx = int(par[15])
    nlx = int(par[16])
    shx = int(par[17])
    fb = np.empty(1)
    ib = fb.view(np.int64)
    w = np.empty((8, 4))
    r = np.empty(4)
    ra = np.empty(4)
    rb = np.empty(4)
    nfar = 0
    for kk in range(a_in.shape[0]):
        a = a_in[kk]
        b = b_in[kk]
        sw = b > a
        if sw:
            a, b = b, a
        if a > A:
            far_todo[kk] = True
            nfar += 1
            continue
        far_todo[kk] = False
        if a <= 1.0:
            r[0] = a
            r[1] = 0.0
            r[2] = b
            r[3] = 0.0
            if want:
                for q in range(4):
                    ra[q] = 0.0
                    rb[q] = 0.0
                ra[0] = 1.0
                rb[2] = 1.0
        else:
            # ---------------------------------------------------------- s cell
            # (s = sqrt(a - 1) is the interpolation variable along the lines y = const;
            # the cell comes from the float bits of e = a - 1 = s^2, as in y)
            e = a - 1.0
            fb[0] = e
            m = min(max((ib[0] >> shx) - kx, 0), nlx - 1)
            i = xlut[m]
            i += xg[1, i + 1] <= e
            i = min(i, nx - 1)
            i1 = i + 1
            s = math.sqrt(e)
            dxs = xg[0, i1] - xg[0, i]
            idx = xg[2, i]
            t = min((s - xg[0, i]) * idx, 1.0)
            h00, h01, h10, h11, d00, d01, d10, d11 = _herm(t)
            # b_c(s) = 1 - q(s), q tabulated; a - b_c = e + q > 0 without cancellation
            qs = bcq[i, 0] * h00 + bcq[i1, 0] * h01 + dxs * (bcq[i, 1] * h10 + bcq[i1, 1] * h11)
            bc = 1.0 - qs
            S2 = e + qs
            # ---------------------------------------------------------- y cell
            if b <= bc:
                # stick-slip side, distance d = 1 - y = (b_c - b)/b_c
                ibc = 1.0 / bc
                dd = (bc - b) * ibc
                fb[0] = dd
                m = min(max((ib[0] >> shift) - klo1, 0), nl1 - 1)
                k = lut[0, m]
                k += dist[0, k + 1] <= dd
                k = min(k, n1 - 2)
                j = jb - k - 1
                hy = dist[0, k + 1] - dist[0, k]
                ih = dist[2, k]
                if dist[0, k + 1] > 0.5:  # far from the boundary: from y = b/b_c (exact at b = 0)
                    u = (b * ibc - (1.0 - dist[0, k + 1])) * ih
                else:
                    u = (dist[0, k + 1] - dd) * ih
                S = bc
                ylast = False
                c0 = S
                c1 = S
            else:
                # full-slip side, distance d = y - 1 = (b - b_c)/(a - b_c)
                ibc = 1.0 / S2
                dd = (b - bc) * ibc
                if dd > 1.0 or b == a:
                    dd = 1.0  # (exactly on the diagonal: (u) and (v) values equal)
                fb[0] = dd
                m = min(max((ib[0] >> shift) - klo2, 0), nl2 - 1)
                k = lut[1, m]
                k += dist[1, k + 1] <= dd
                k = min(k, n2 - 2)
                j = jb + k
                hy = dist[1, k + 1] - dist[1, k]
                ih = dist[3, k]
                if dist[1, k] > 0.5:  # near the diagonal: from 1 - d = (a - b)/(a - b_c)
                    u = ((1.0 - dist[1, k]) - (a - b) * ibc) * ih
                else:
                    u = (dd - dist[1, k]) * ih
                S = S2
                ylast = k + 2 == n2
                # lines y <= 1 store df/db: y-slope (db/dy) df/db, db/dy = S(x)
                c0 = S if k == 0 else 1.0
                c1 = 1.0
            j1 = j + 1
            g00, g01, g10, g11, e00, e01, e10, e11 = _herm(u)
            if want or ylast:
                dadx = 2.0 * s  # da/ds
                qsx = (bcq[i, 0] * d00 + bcq[i1, 0] * d01) * idx + bcq[i, 1] * d10 + bcq[i1, 1] * d11
                bcx = -qsx  # d b_c / ds
                S2x = dadx + qsx
                Sx = bcx if b <= bc else S2x
            else:
                dadx = 1.0
                bcx = 0.0
                S2x = 0.0
                Sx = 0.0
            if not ylast:
                # weights of the 16 node data of a cell (F, F_x, E, E_x at 4 corners),
                # the same for the 4 functions
                hg0 = hy * c0 * g10
                hg1 = hy * c1 * g11
                x2 = dxs * h10
                x3 = dxs * h11
                w00 = h00 * g00
                w01 = x2 * g00
                w02 = h00 * hg0
                w03 = x2 * hg0
                w10 = h01 * g00
                w11 = x3 * g00
                w12 = h01 * hg0
                w13 = x3 * hg0
                w20 = h00 * g01
                w21 = x2 * g01
                w22 = h00 * hg1
                w23 = x2 * hg1
                w30 = h01 * g01
                w31 = x3 * g01
                w32 = h01 * hg1
                w33 = x3 * hg1
                for q in range(4):
                    r[q] = (w00 * node[i, j, q] + w01 * node[i, j, 4 + q] + w02 * node[i, j, 8 + q]
                            + w03 * node[i, j, 12 + q] + w10 * node[i1, j, q] + w11 * node[i1, j, 4 + q]
                            + w12 * node[i1, j, 8 + q] + w13 * node[i1, j, 12 + q]
                            + w20 * node[i, j1, q] + w21 * node[i, j1, 4 + q] + w22 * node[i, j1, 8 + q]
                            + w23 * node[i, j1, 12 + q] + w30 * node[i1, j1, q] + w31 * node[i1, j1, 4 + q]
                            + w32 * node[i1, j1, 8 + q] + w33 * node[i1, j1, 12 + q])
                if want:
                    # d/dx at fixed y; G' = S' E + S E' on the df/db lines
                    sp0 = hy * g10 * Sx if j <= jb else 0.0
                    sp1 = hy * g11 * Sx if j1 <= jb else 0.0
                    y0 = d00 * idx
                    y1 = d01 * idx
                    a00 = y0 * g00
                    a01 = d10 * g00
                    a02 = y0 * hg0 + sp0 * h00
                    a03 = d10 * hg0 + sp0 * x2
                    a10 = y1 * g00
                    a11 = d11 * g00
                    a12 = y1 * hg0 + sp0 * h01
                    a13 = d11 * hg0 + sp0 * x3
                    a20 = y0 * g01
                    a21 = d10 * g01
                    a22 = y0 * hg1 + sp1 * h00
                    a23 = d10 * hg1 + sp1 * x2
                    a30 = y1 * g01
                    a31 = d11 * g01
                    a32 = y1 * hg1 + sp1 * h01
                    a33 = d11 * hg1 + sp1 * x3
                    # d/dy at fixed x
                    f0 = e00 * ih
                    f1 = e01 * ih
                    k0 = c0 * e10
                    k1 = c1 * e11
                    b00 = h00 * f0
                    b01 = x2 * f0
                    b02 = h00 * k0
                    b03 = x2 * k0
                    b10 = h01 * f0
                    b11 = x3 * f0
                    b12 = h01 * k0
                    b13 = x3 * k0
                    b20 = h00 * f1
                    b21 = x2 * f1
                    b22 = h00 * k1
                    b23 = x2 * k1
                    b30 = h01 * f1
                    b31 = x3 * f1
                    b32 = h01 * k1
                    b33 = x3 * k1
                    for q in range(4):
                        n0 = node[i, j, q]
                        n1x = node[i, j, 4 + q]
                        n2e = node[i, j, 8 + q]
                        n3 = node[i, j, 12 + q]
                        m0 = node[i1, j, q]
                        m1 = node[i1, j, 4 + q]
                        m2 = node[i1, j, 8 + q]
                        m3 = node[i1, j, 12 + q]
                        p0 = node[i, j1, q]
                        p1 = node[i, j1, 4 + q]
                        p2 = node[i, j1, 8 + q]
                        p3 = node[i, j1, 12 + q]
                        o0 = node[i1, j1, q]
                        o1 = node[i1, j1, 4 + q]
                        o2 = node[i1, j1, 8 + q]
                        o3 = node[i1, j1, 12 + q]
                        ra[q] = (a00 * n0 + a01 * n1x + a02 * n2e + a03 * n3 + a10 * m0 + a11 * m1 + a12 * m2
                                 + a13 * m3 + a20 * p0 + a21 * p1 + a22 * p2 + a23 * p3 + a30 * o0 + a31 * o1
                                 + a32 * o2 + a33 * o3)
                        rb[q] = (b00 * n0 + b01 * n1x + b02 * n2e + b03 * n3 + b10 * m0 + b11 * m1 + b12 * m2
                                 + b13 * m3 + b20 * p0 + b21 * p1 + b22 * p2 + b23 * p3 + b30 * o0 + b31 * o1
                                 + b32 * o2 + b33 * o3)
            else:
                # last cell row (touches the diagonal b = a): general path with the symmetry correction
                for q in range(4):
                    w[0, q] = (node[i, j, q] * h00 + node[i1, j, q] * h01
                               + dxs * (node[i, j, 4 + q] * h10 + node[i1, j, 4 + q] * h11))
                    w[1, q] = (node[i, j1, q] * h00 + node[i1, j1, q] * h01
                               + dxs * (node[i, j1, 4 + q] * h10 + node[i1, j1, 4 + q] * h11))
                    E0 = (node[i, j, 8 + q] * h00 + node[i1, j, 8 + q] * h01
                          + dxs * (node[i, j, 12 + q] * h10 + node[i1, j, 12 + q] * h11))
                    E1 = (node[i, j1, 8 + q] * h00 + node[i1, j1, 8 + q] * h01
                          + dxs * (node[i, j1, 12 + q] * h10 + node[i1, j1, 12 + q] * h11))
                    w[2, q] = c0 * E0
                    w[3, q] = E1  # the diagonal line stores df/dy
                    w[4, q] = ((node[i, j, q] * d00 + node[i1, j, q] * d01) / dxs
                               + node[i, j, 4 + q] * d10 + node[i1, j, 4 + q] * d11)
                    w[5, q] = ((node[i, j1, q] * d00 + node[i1, j1, q] * d01) / dxs
                               + node[i, j1, 4 + q] * d10 + node[i1, j1, 4 + q] * d11)
                    if want:
                        E0x = ((node[i, j, 8 + q] * d00 + node[i1, j, 8 + q] * d01) / dxs
                               + node[i, j, 12 + q] * d10 + node[i1, j, 12 + q] * d11)
                        E1x = ((node[i, j1, 8 + q] * d00 + node[i1, j1, 8 + q] * d01) / dxs
                               + node[i, j1, 12 + q] * d10 + node[i1, j1, 12 + q] * d11)
                        w[6, q] = Sx * E0 + S * E0x if j <= jb else E0x
                        w[7, q] = E1x
                # diagonal: G_u + G_v = S2 L'/a' (L_u = L_v there), split evenly
                a2 = 2.0  # d^2 a / ds^2
                for p in range(2):
                    Lx = w[5, p]
                    tgt = S2 * Lx / dadx
                    dg = 0.5 * (tgt - w[3, p] - w[3, p + 2])
                    w[3, p] += dg
                    w[3, p + 2] += dg
                    if want:
                        Lxx = ((node[i, j1, p] - node[i1, j1, p]) * (12.0 * t - 6.0) / dxs
                               + node[i, j1, 4 + p] * (6.0 * t - 4.0) + node[i1, j1, 4 + p] * (6.0 * t - 2.0)) / dxs
                        tgx = (S2x * Lx + S2 * Lxx - S2 * Lx * a2 / dadx) / dadx
                        dgx = 0.5 * (tgx - w[7, p] - w[7, p + 2])
                        w[7, p] += dgx
                        w[7, p + 2] += dgx
                for q in range(4):
                    r[q] = w[0, q] * g00 + w[1, q] * g01 + hy * (w[2, q] * g10 + w[3, q] * g11)
                if want:
                    for q in range(4):
                        ra[q] = w[4, q] * g00 + w[5, q] * g01 + hy * (w[6, q] * g10 + w[7, q] * g11)  # df/dx
                        rb[q] = (w[0, q] * e00 + w[1, q] * e01) / hy + w[2, q] * e10 + w[3, q] * e11  # df/dy
            if want:
                # chain rule (x, y) -> (a, b)
                xa = 1.0 / dadx
                bca = bcx * xa  # d b_c / da
                # ibc = 1/b_c (stick-slip side) or 1/(a - b_c) (full slip)
                if b <= bc:
                    ya = -(b * ibc) * bca * ibc
                else:
                    ya = -(bca + dd * (1.0 - bca)) * ibc
                yb = ibc
                for q in range(4):
                    fx = ra[q]
                    fy = rb[q]
                    ra[q] = fx * xa + fy * ya
                    rb[q] = fy * yb
        # ------------------------------------------------------------ output
        if sw:
            # given (u, v) = internal (v, u); d/da (given) = d/db (internal) and vice versa
            v[kk, 0] = r[2]
            v[kk, 1] = r[3]
            v[kk, 2] = r[0]
            v[kk, 3] = r[1]
            if want:
                va[kk, 0] = rb[2]
                va[kk, 1] = rb[3]
                va[kk, 2] = rb[0]
                va[kk, 3] = rb[1]
                vb[kk, 0] = ra[2]
                vb[kk, 1] = ra[3]
                vb[kk, 2] = ra[0]
                vb[kk, 3] = ra[1]
        else:
            for q in range(4):
                v[kk, q] = r[q]
            if want:
                for q in range(4):
                    va[kk, q] = ra[q]
                    vb[kk, q] = rb[q]
    return nfar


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
def _far(a, b, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, v, va, vb, tmp, sc, flag):
    """Large-``a`` continuation (``a > A``), see the module docstring.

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
    if lamA < _RC_FLOOR:
        lamA = _RC_FLOOR
    lam = rho * lamA
    bet = lamA * sA
    rc = tmp[0]
    rcA = tmp[1]
    qq = tmp[2]
    dA = tmp[3]
    _rc_eval(lam, rc)
    _qeval(bet, qb, qv, far, qq)
    if lamA <= 1.0:
        sc[0, 0] = A
        sc[1, 0] = lamA * A
        tv = sc[2:3]
        ta = sc[3:4]
        tb = sc[4:5]
        # (want passed as a non-literal True: no second compilation of _table_loop)
        _table_loop(sc[0, :1], sc[1, :1], node, bcq, xg, xlut, dist, lut, par, a > 0.0, tv, ta, tb, flag)
        _rc_eval(lamA, rcA)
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


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _far_sym(a, b, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, v, va, vb, tmp, sc, flag):
    """:func:`_far` made continuous across ``b = a`` (the swap rule).

    The far-field form is not exactly symmetric on the circle ``b = a``;
    for ``b/a > kappa`` the (u) and (v) values are shifted by
    ``+-delta(a) chi(b/a)``, ``delta = (f_v - f_u)(a, a)/2`` (about 1e-6),
    ``chi`` a C1 step from 0 at ``kappa`` to 1 at 1 with zero slope there.
    """
    _far(a, b, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, v, va, vb, tmp, sc, flag)
    lam = b / a
    if lam <= _SYM_KAPPA:
        return
    fd = tmp[7]
    fda = tmp[8]
    fdb = tmp[9]
    _far(a, a, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, a > 0.0, fd, fda, fdb, tmp, sc, flag)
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
def _bcrit(a, bcq, xg, xlut, par, fb, ib):
    """Interpolated full-slip boundary ``b_c(a)`` for ``a > 1``."""
    A = par[3]
    if a > A:
        rho = math.sqrt(A / a)
        return math.sqrt(a) * (par[5] + par[6] * rho + par[7] * rho * rho)
    e = a - 1.0
    fb[0] = e
    m = min(max((ib[0] >> int(par[17])) - int(par[15]), 0), int(par[16]) - 1)
    i = xlut[m]
    i += xg[1, i + 1] <= e
    i = min(i, int(par[2]) - 1)
    h = xg[0, i + 1] - xg[0, i]
    t = min((math.sqrt(e) - xg[0, i]) * xg[2, i], 1.0)
    h00, h01, h10, h11, d00, d01, d10, d11 = _herm(t)
    return 1.0 - (bcq[i, 0] * h00 + bcq[i + 1, 0] * h01 + h * (bcq[i, 1] * h10 + bcq[i + 1, 1] * h11))


@njit(cache=True, error_model="numpy")
def _evaluate(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, v, va, vb):
    """Values (and derivatives if ``want``) at ``n`` points into rows of (n, 4) arrays.

    Any finite ``a, b >= 0``; ``b > a`` swaps the axes (and the (u), (v)
    function pairs; ``d/da`` and ``d/db`` are exchanged accordingly).
    """
    n = a_in.shape[0]
    todo = np.empty(n, dtype=np.bool_)
    nfar = _table_loop(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, want, v, va, vb, todo)
    if nfar == 0:
        return
    tmp = np.empty((10, 8))
    sc = np.empty((5, 4))
    flag = np.empty(1, dtype=np.bool_)
    r = np.empty(4)
    ra = np.zeros(4)
    rb = np.zeros(4)
    for k in range(n):
        if not todo[k]:
            continue
        a = a_in[k]
        b = b_in[k]
        sw = b > a
        if sw:
            a, b = b, a
        _far_sym(a, b, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, want, r, ra, rb, tmp, sc, flag)
        if sw:
            v[k, 0] = r[2]
            v[k, 1] = r[3]
            v[k, 2] = r[0]
            v[k, 3] = r[1]
            if want:
                va[k, 0] = rb[2]
                va[k, 1] = rb[3]
                va[k, 2] = rb[0]
                va[k, 3] = rb[1]
                vb[k, 0] = ra[2]
                vb[k, 1] = ra[3]
                vb[k, 2] = ra[0]
                vb[k, 3] = ra[1]
        else:
            for q in range(4):
                v[k, q] = r[q]
                if want:
                    va[k, q] = ra[q]
                    vb[k, q] = rb[q]


@njit(cache=True, error_model="numpy")
def _eval_derivs(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, v, va, vb):
    """``_evaluate(..., want=True)``: the kernel entry used by ``oscillator`` (no validation).

    ``a_in``, ``b_in`` (n,) finite, >= 0; ``v``, ``va``, ``vb`` (n, 4) outputs;
    the table arrays are ``DFTable.arrays()``.
    """
    _evaluate(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, a_in.shape[0] >= 0, v, va, vb)


@njit(cache=True, error_model="numpy")
def _eval_values(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, v):
    """``_evaluate(..., want=False)`` (values only, no validation)."""
    _evaluate(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, qb, qv, far, a_in.shape[0] < 0, v, v, v)


@njit(cache=True, error_model="numpy")
def _eval_bcrit(a_in, bcq, xg, xlut, par, out):
    """``b_c(a)`` at ``n`` points (``-1`` where ``a <= 1``)."""
    fb = np.empty(1)
    ib = fb.view(np.int64)
    for k in range(a_in.shape[0]):
        a = a_in[k]
        out[k] = _bcrit(a, bcq, xg, xlut, par, fb, ib) if a > 1.0 else -1.0


# ====================================================================== table object
def _bucket_table(dist: np.ndarray, shift: int) -> tuple[int, np.ndarray]:
    """Lower-bound cell index per float-bits bucket (``bits >> shift``) of ``dist``.

    Returns ``(klo, lut)``, or ``(klo, None)`` if a bucket holds two nodes.
    """
    bits = dist[1:].view(np.int64) >> shift
    if np.any(np.diff(bits) == 0):
        return 0, None
    klo = int(bits[0]) - 1
    khi = int(dist[-1:].view(np.int64)[0] >> shift)
    keys = np.arange(klo, khi + 1, dtype=np.int64)
    lower = (keys << shift).view(np.float64)
    k = np.searchsorted(dist, lower, side="right") - 1
    return klo, np.clip(k, 0, dist.size - 2).astype(np.int64)


@dataclass(frozen=True)
class DFTable:
    """The describing-function table (arrays as stored in the ``.npz``).

    Attributes
    ----------
    node : ndarray, shape (NX + 1, NY, 16)
        Per node ``F[4], F_s[4], E[4], E_s[4]`` for ``(fs_u, fc_u, fs_v,
        fc_v)``: values, ``s``-derivatives along the line ``y = const``
        (``s = sqrt(a - 1)``), and ``E = df/db`` (lines ``y <= 1``) or
        ``df/dy`` (lines ``y > 1``) with its ``s``-derivative.  Node ``j`` is
        at ``y = 1 - dist_stick[jb - j]`` (``j <= jb``) or ``y = 1 +
        dist_slip[j - jb]``.
    s : ndarray, shape (NX + 1,)
        ``s = sqrt(a - 1)`` at the nodes: ``s_i = s0 sinh(i dx)``.
    one_minus_bc : ndarray, shape (NX + 1, 2)
        ``q = 1 - b_c`` and ``dq/ds`` at the nodes (``b_c`` the full-slip
        boundary; ``a - b_c = s^2 + q`` has no cancellation near ``a = 1``).
    dist_stick, dist_slip : ndarray
        Distances of the ``y`` nodes to the boundary ``y = 1`` on each side,
        increasing from 0 to 1.
    par : ndarray, shape (8,)
        ``[s0, dx, nx, A, jb, c0, c1, c2]``; ``b_c = sqrt(a) (c0 + c1 rho +
        c2 rho^2)`` for ``a > A``, ``rho = sqrt(A/a)``.  (The kernels get it
        extended by the cell-lookup constants, see :meth:`arrays`.)
    q_beta, q : ndarray, shapes (NQ,), (NQ, 8)
        Nodes ``beta = b/sqrt(A)`` on ``a = A`` and values/derivatives of the
        large-``a`` function ``Q(beta)``.
    far : ndarray, shape (20,)
        Outer-form coefficients of the large-``a`` continuation.
    info : dict
        Grid description, generation metadata and measured errors.
    """

    node: np.ndarray
    s: np.ndarray
    one_minus_bc: np.ndarray
    dist_stick: np.ndarray
    dist_slip: np.ndarray
    par: np.ndarray
    q_beta: np.ndarray
    q: np.ndarray
    far: np.ndarray
    info: dict = field(default_factory=dict)
    _kernel_args: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self):
        d1 = np.ascontiguousarray(self.dist_stick, dtype=np.float64)
        d2 = np.ascontiguousarray(self.dist_slip, dtype=np.float64)
        n = max(d1.size, d2.size)
        dist = np.full((4, n), np.inf)  # distances and inverse spacings per side
        dist[0, : d1.size] = d1
        dist[1, : d2.size] = d2
        dist[2, : d1.size - 1] = 1.0 / np.diff(d1)
        dist[3, : d2.size - 1] = 1.0 / np.diff(d2)
        for shift in range(48, 20, -1):  # coarsest buckets holding at most one node
            k1, l1 = _bucket_table(d1, shift)
            k2, l2 = _bucket_table(d2, shift)
            if l1 is not None and l2 is not None:
                break
        else:  # pragma: no cover - node spacing below the float resolution
            raise RuntimeError("describing-function table: y nodes too close for the bucket lookup")
        s = np.ascontiguousarray(self.s, dtype=np.float64)
        xg = np.empty((3, s.size))  # s, e = s^2 = a - 1, 1/(s[i+1] - s[i])
        xg[0] = s
        xg[1] = s * s
        xg[2, :-1] = 1.0 / np.diff(s)
        xg[2, -1] = np.inf
        for shx in range(52, 20, -1):
            kx, lx = _bucket_table(xg[1], shx)
            if lx is not None:
                break
        else:  # pragma: no cover
            raise RuntimeError("describing-function table: x nodes too close for the bucket lookup")
        lut = np.zeros((2, max(l1.size, l2.size)), dtype=np.int64)
        lut[0, : l1.size] = l1
        lut[1, : l2.size] = l2
        p = np.asarray(self.par, dtype=np.float64)
        par = np.concatenate([p[:8], [d1.size, d2.size, k1, k2, l1.size, l2.size, shift, kx, lx.size, shx]])
        args = (np.ascontiguousarray(self.node, dtype=np.float64),
                np.ascontiguousarray(self.one_minus_bc, dtype=np.float64), xg, lx, dist, lut, par,
                np.ascontiguousarray(self.q_beta, dtype=np.float64),
                np.ascontiguousarray(self.q, dtype=np.float64),
                np.ascontiguousarray(self.far, dtype=np.float64))
        object.__setattr__(self, "_kernel_args", args)

    def arrays(self) -> tuple:
        """The arrays the kernels take after ``(a, b)``: ``_eval_derivs(a, b, *arrays(), v, va, vb)``."""
        return self._kernel_args

    @property
    def a_max(self) -> float:
        """Largest tabulated major semi-axis ``A`` [1]."""
        return float(self.par[3])

    @property
    def jb(self) -> int:
        """Index of the boundary line ``y = 1`` among the ``y`` nodes."""
        return int(self.par[4])

    @property
    def a(self) -> np.ndarray:
        """Major semi-axis at the nodes, ``1 + s^2``."""
        return 1.0 + self.s ** 2

    @property
    def y(self) -> np.ndarray:
        """``y`` nodes in ``[0, 2]`` (``y[jb] = 1``)."""
        return np.concatenate([1.0 - self.dist_stick[::-1], 1.0 + self.dist_slip[1:]])

    def node_b(self, i: int) -> np.ndarray:
        """Minor semi-axis ``b`` of the nodes on the line ``a = a[i]``."""
        a = self.a[i]
        bc = float(full_slip_boundary_table(a, table=self)) if a > 1.0 else 1.0
        return np.concatenate([bc * (1.0 - self.dist_stick[::-1]), bc + self.dist_slip[1:] * (a - bc)])

    @classmethod
    def from_npz(cls, source) -> "DFTable":
        with np.load(source, allow_pickle=False) as z:
            fmt = int(z["format_version"])
            if fmt != _FORMAT_VERSION:
                raise RuntimeError(f"describing-function table format {fmt}, expected {_FORMAT_VERSION}; "
                                   "regenerate it with scripts/make_df_table.py")
            info = json.loads(str(z["info_json"]))
            arr = {k: np.ascontiguousarray(z[k], dtype=np.float64)
                   for k in ("node", "s", "one_minus_bc", "dist_stick", "dist_slip", "par", "q_beta", "q", "far")}
        return cls(info=info, **arr)


_TABLE: DFTable | None = None
_DUMMY = np.empty((1, 4))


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
        if value is None:
            raise TypeError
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


def _run(A: np.ndarray, B: np.ndarray, tab: DFTable, want: bool):
    n = A.shape[0]
    v = np.empty((n, 4))
    va = np.empty((n, 4)) if want else _DUMMY
    vb = np.empty((n, 4)) if want else _DUMMY
    _evaluate(A, B, *tab._kernel_args, want, v, va, vb)
    return v, va, vb


def df_table(a, b, derivatives: bool = False, *, table: DFTable | None = None
             ) -> np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]:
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
        Exact partial derivatives ``d/da``, ``d/db`` of the returned values.
        They are continuous except across ``a = 1``, where the describing
        functions themselves have a kink, and they grow like
        ``(a - 1)^{-1/2}`` just above ``a = 1`` where ``b`` is close to ``a``,
        as the exact functions do (e.g. ``fc = sqrt(1 - 1/a^2)`` on the
        circle).

    Notes
    -----
    Absolute error <= 1e-4 for ``0 <= b <= a <= 1000`` (measured: a few
    1e-6, see :data:`TABLE_INFO`); exact for ``a <= 1``; rigid-Coulomb limit
    with its large-``a`` correction beyond ``a = 1000``.  See the module
    docstring.

    Examples
    --------
    >>> from contact.table import df_table
    >>> df_table(2.0, [0.0, 0.5, 2.0]).shape
    (3, 4)
    """
    A, B, shape = _prepare(a, b)
    tab = load_table() if table is None else table
    v, va, vb = _run(A, B, tab, bool(derivatives))
    if not derivatives:
        return v.reshape(shape + (4,))
    return v.reshape(shape + (4,)), va.reshape(shape + (4,)), vb.reshape(shape + (4,))


def full_slip_boundary_table(a, *, table: DFTable | None = None) -> float | np.ndarray:
    """Interpolated full-slip boundary ``b_c(a)`` (Figure 5), vectorized.

    ``b_c`` is tabulated with the describing functions (error about 1e-9 at
    the nodes and below 3e-7 between them for ``a <= 1000``; beyond,
    ``sqrt(a) (c0 + c1 rho + c2 rho^2)`` through exact values at ``a = 1000,
    1e4, 1e5``, within 1e-6 relative).  Returns ``nan`` where ``a <= 1``
    (stuck for every ``b <= a``).
    """
    aa = _as_nonneg("a", a)
    tab = load_table() if table is None else table
    flat = np.ascontiguousarray(aa).reshape(-1)
    out = np.empty(flat.shape[0])
    _eval_bcrit(flat, *tab._kernel_args[1:4], tab._kernel_args[6], out)
    out[out < 0.0] = np.nan
    res = out.reshape(aa.shape)
    return float(res) if res.ndim == 0 else res


def df_table_namedtuple(a, b, *, table: DFTable | None = None) -> "DescribingFunction":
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
    v = _run(A, B, tab, False)[0]
    major = np.maximum(A, B)
    minor = np.minimum(A, B)
    bc = np.empty(A.shape[0])
    _eval_bcrit(major, *tab._kernel_args[1:4], tab._kernel_args[6], bc)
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
