"""Numba kernels of the describing-function table inside the grid (private; see ``contact.table``).

:func:`table_loop` evaluates the C1 interpolant of ``contact.table`` (grid,
regions and formulas: its module docstring) at many points with ``a <= A``
(the stuck closed form for ``a <= 1``, the bicubic Hermite cells above) and
flags the points beyond ``A`` for the far field of ``contact._table_kernels``.

Performance rule for the helpers inlined into the loop (``inline_kernel``):
a helper that takes an array is straight-line code (no loop, no branch);
loops and branches stay in :func:`table_loop`, and scalar work goes to
helpers that take and return scalars or tuples.  Numba binds every array
argument of an inlined helper to a new variable with a reference-count
increment; in a single basic block its reference-count pruning removes the
pair, but a helper with a loop, called inside a branch, leaves an atomic
increment/decrement per array and point in the hot loop (measured: up to
3x slower).  The rare diagonal cells call :func:`_diagonal`, which is not
inlined.  Run ``benchmarks/bench_table.py`` after any change here.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_kernel, kernel

__all__ = ["herm", "int_params", "s_cell", "boundary_q", "store_row", "table_loop"]


# ====================================================================== helpers
@inline_kernel
def herm(t):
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


@inline_kernel
def int_params(par):
    """Integer grid constants from ``par``: ``(nx, jb, n1, n2, klo1, klo2, nl1, nl2, shift, kx, nlx, shx)``."""
    return (int(par[2]), int(par[4]), int(par[8]), int(par[9]), int(par[10]), int(par[11]),
            int(par[12]), int(par[13]), int(par[14]), int(par[15]), int(par[16]), int(par[17]))


@inline_kernel
def s_cell(e, xg, xlut, ip, fb, ib):
    """``s`` cell of ``e = a - 1 > 0``: ``(i, s, dxs, idx, t)``.

    ``s = sqrt(e)`` is the interpolation variable along the lines ``y =
    const``; the cell comes from the float bits of ``e`` (bucket lookup, one
    compare): cell ``[s_i, s_{i+1}]`` of width ``dxs``, ``idx = 1/dxs``,
    local coordinate ``t`` in [0, 1].
    """
    fb[0] = e
    m = min(max((ib[0] >> ip[11]) - ip[9], 0), ip[10] - 1)
    i = xlut[m]
    i += xg[1, i + 1] <= e
    i = min(i, ip[0] - 1)
    s = math.sqrt(e)
    dxs = xg[0, i + 1] - xg[0, i]
    idx = xg[2, i]
    t = min((s - xg[0, i]) * idx, 1.0)
    return i, s, dxs, idx, t


@inline_kernel
def boundary_q(bcq, i, dxs, hx):
    """``q = 1 - b_c`` interpolated in the ``s`` cell ``i`` (``hx = herm(t)``)."""
    return bcq[i, 0] * hx[0] + bcq[i + 1, 0] * hx[1] + dxs * (bcq[i, 1] * hx[2] + bcq[i + 1, 1] * hx[3])


@inline_kernel
def _y_cell_stick(b, bc, dist, lut, ip, fb, ib):
    """``y`` cell on the stick-slip side ``b <= b_c``: ``(j, k, hy, ih, u, dd, ibc)``.

    Distance ``dd = 1 - y = (b_c - b)/b_c`` to the boundary, cell ``k`` of
    the distances, node line ``j``, cell height ``hy`` (``ih = 1/hy``),
    local coordinate ``u``; ``ibc = 1/b_c``.
    """
    ibc = 1.0 / bc
    dd = (bc - b) * ibc
    fb[0] = dd
    m = min(max((ib[0] >> ip[8]) - ip[4], 0), ip[6] - 1)
    k = lut[0, m]
    k += dist[0, k + 1] <= dd
    k = min(k, ip[2] - 2)
    j = ip[1] - k - 1
    d0 = dist[0, k]
    d1 = dist[0, k + 1]
    ih = dist[2, k]
    hy = d1 - d0
    if d1 > 0.5:  # far from the boundary: from y = b/b_c (exact at b = 0)
        u = (b * ibc - (1.0 - d1)) * ih
    else:
        u = (d1 - dd) * ih
    return j, k, hy, ih, u, dd, ibc


@inline_kernel
def _y_cell_slip(a, b, bc, S2, dist, lut, ip, fb, ib):
    """``y`` cell on the full-slip side ``b > b_c``: ``(j, k, hy, ih, u, dd, ibc)``.

    As :func:`_y_cell_stick` with ``dd = y - 1 = (b - b_c)/(a - b_c)``,
    ``S2 = a - b_c`` and ``ibc = 1/S2``.
    """
    ibc = 1.0 / S2
    dd = (b - bc) * ibc
    if dd > 1.0 or b == a:
        dd = 1.0  # (exactly on the diagonal: (u) and (v) values equal)
    fb[0] = dd
    m = min(max((ib[0] >> ip[8]) - ip[5], 0), ip[7] - 1)
    k = lut[1, m]
    k += dist[1, k + 1] <= dd
    k = min(k, ip[3] - 2)
    j = ip[1] + k
    d0 = dist[1, k]
    d1 = dist[1, k + 1]
    ih = dist[3, k]
    hy = d1 - d0
    if d0 > 0.5:  # near the diagonal: from 1 - d = (a - b)/(a - b_c)
        u = ((1.0 - d0) - (a - b) * ibc) * ih
    else:
        u = (dd - d0) * ih
    return j, k, hy, ih, u, dd, ibc


# ============================================================ interior cells
@inline_kernel
def _outer16(X0, X1, X2, X3, Y0, Y1, Y2, Y3):
    """Weights of the 16 node data of a cell: ``F, F_x, E, E_x`` at the corners.

    ``X0, X1`` (node ``i``: value, ``s``-slope) and ``X2, X3`` (node
    ``i+1``) times ``Y0, Y1`` (line ``j``: ``F``, ``E``) and ``Y2, Y3``
    (line ``j+1``), in the order of :func:`_cell_dot`.
    """
    return (X0 * Y0, X1 * Y0, X0 * Y1, X1 * Y1, X2 * Y0, X3 * Y0, X2 * Y1, X3 * Y1,
            X0 * Y2, X1 * Y2, X0 * Y3, X1 * Y3, X2 * Y2, X3 * Y2, X2 * Y3, X3 * Y3)


@inline_kernel
def _dx_weights(hx, hg, idx, dxs, hy, c0, c1, sp0, sp1):
    """Weights of ``d/dx`` at fixed ``y`` (``sp0``, ``sp1``: the ``S' E`` terms of the df/db lines)."""
    h00, h01, h10, h11, d00, d01, d10, d11 = hx
    g00, g01, g10, g11 = hg[0], hg[1], hg[2], hg[3]
    hg0 = hy * c0 * g10
    hg1 = hy * c1 * g11
    x2 = dxs * h10
    x3 = dxs * h11
    y0 = d00 * idx
    y1 = d01 * idx
    return (y0 * g00, d10 * g00, y0 * hg0 + sp0 * h00, d10 * hg0 + sp0 * x2,
            y1 * g00, d11 * g00, y1 * hg0 + sp0 * h01, d11 * hg0 + sp0 * x3,
            y0 * g01, d10 * g01, y0 * hg1 + sp1 * h00, d10 * hg1 + sp1 * x2,
            y1 * g01, d11 * g01, y1 * hg1 + sp1 * h01, d11 * hg1 + sp1 * x3)


@inline_kernel
def _corner(node, i, j, q):
    """The 4 node data ``F, F_s, E, E_s`` of function ``q`` at node ``(i, j)``."""
    return node[i, j, q], node[i, j, 4 + q], node[i, j, 8 + q], node[i, j, 12 + q]


@inline_kernel
def _cell_data(node, i, j, q):
    """The 16 node data of function ``q`` in cell ``(i, j)``, in the order of :func:`_outer16`."""
    return (_corner(node, i, j, q) + _corner(node, i + 1, j, q) + _corner(node, i, j + 1, q)
            + _corner(node, i + 1, j + 1, q))


@inline_kernel
def _dot16(w, d):
    """``sum w_m d_m`` over 16 weights and node data (in this order of summation)."""
    return (w[0] * d[0] + w[1] * d[1] + w[2] * d[2] + w[3] * d[3] + w[4] * d[4] + w[5] * d[5]
            + w[6] * d[6] + w[7] * d[7] + w[8] * d[8] + w[9] * d[9] + w[10] * d[10] + w[11] * d[11]
            + w[12] * d[12] + w[13] * d[13] + w[14] * d[14] + w[15] * d[15])


@inline_kernel
def _cell_dot(node, i, j, q, w):
    """``sum w_m node_m`` over the 16 node data of function ``q`` in cell ``(i, j)``."""
    return _dot16(w, _cell_data(node, i, j, q))


@inline_kernel
def _cell_dot2(node, i, j, q, wa, wb):
    """:func:`_cell_dot` with two weight sets (the node data loaded once): ``d/dx``, ``d/dy``."""
    d = _cell_data(node, i, j, q)
    return _dot16(wa, d), _dot16(wb, d)


# ============================================================ diagonal cells
@inline_kernel
def _diagonal_lines(node, i, j, jb, hx, dxs, c0, S, Sx, want, w):
    """Interpolate the two node lines of a cell touching ``b = a`` in ``s`` (rows of ``w``).

    ``w`` rows: 0-1 values on lines ``j``, ``j+1``; 2-3 their ``y``-slopes
    (the diagonal line stores ``df/dy``); 4-5 ``d/ds`` of the values; 6-7
    ``d/ds`` of the slopes (only if ``want``).
    """
    h00, h01, h10, h11, d00, d01, d10, d11 = hx
    i1 = i + 1
    j1 = j + 1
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


@kernel(fastmath=True)
def _diagonal(node, i, j, jb, hx, hg, t, dxs, hy, c0, S, Sx, S2, S2x, dadx, want, w, r, ra, rb):
    """Last cell row (touches the diagonal ``b = a``): general path with the symmetry correction.

    Not inlined: only the points of the last cell row pay for the call.

    On the diagonal ``G_u + G_v = S2 L'/a'`` (``L_u = L_v`` there), the
    correction split evenly between the (u) and (v) ``y``-slopes.
    """
    g00, g01, g10, g11, e00, e01, e10, e11 = hg
    _diagonal_lines(node, i, j, jb, hx, dxs, c0, S, Sx, want, w)
    i1 = i + 1
    j1 = j + 1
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


# ================================================================ per point
@inline_kernel
def _chain_coefficients(b, bc, dd, ibc, dadx, bcx):
    """``(dx/da, dy/da, dy/db)``; ``ibc = 1/b_c`` (stick-slip side) or ``1/(a - b_c)`` (full slip)."""
    xa = 1.0 / dadx
    bca = bcx * xa  # d b_c / da
    if b <= bc:
        ya = -(b * ibc) * bca * ibc
    else:
        ya = -(bca + dd * (1.0 - bca)) * ibc
    return xa, ya, ibc


@inline_kernel
def _stuck(a, b, r):
    """Stuck closed form ``a <= 1``: values ``(a, 0, b, 0)`` into ``r``."""
    r[0] = a
    r[1] = 0.0
    r[2] = b
    r[3] = 0.0


@inline_kernel
def _stuck_derivs(ra, rb):
    """Stuck closed form: ``d/da = (1, 0, 0, 0)``, ``d/db = (0, 0, 1, 0)``."""
    ra[0] = 1.0
    ra[1] = 0.0
    ra[2] = 0.0
    ra[3] = 0.0
    rb[0] = 0.0
    rb[1] = 0.0
    rb[2] = 1.0
    rb[3] = 0.0


@inline_kernel
def store_row(kk, res, m, sw, v):
    """Row ``kk`` of ``v`` from row ``m`` of ``res`` (internal axes); ``sw``: swapped axes.

    With ``sw`` the given ``(u, v)`` functions are the internal ``(v, u)``:
    the pairs are exchanged by the column offset ``o = 2 sw`` (no branch).
    """
    o = 2 * sw
    v[kk, 0] = res[m, o]
    v[kk, 1] = res[m, o + 1]
    v[kk, 2] = res[m, 2 - o]
    v[kk, 3] = res[m, 3 - o]


# ================================================================ the loop
@kernel(fastmath=True)
def table_loop(a_in, b_in, node, bcq, xg, xlut, dist, lut, par, want, v, va, vb, far_todo):
    """Table interpolant at ``n`` points, rows of ``v``, ``va``, ``vb`` (n, 4).

    Handles the swap ``b > a``, the stuck closed form ``a <= 1`` and the
    table ``1 < a <= A``; points with ``max(a, b) > A`` are only flagged in
    ``far_todo`` (bool, n) and their count returned.  Cell lookup, O(1)
    without branches: the float bits of ``e = a - 1`` (``s`` cell) and of
    the distance to the boundary (``y`` cell) are monotone in the value;
    ``bits >> shift`` is a bucket holding at most one node (checked when the
    table is loaded), whose lower-bound cell is tabulated (``xlut``,
    ``lut``); one compare finishes.  Along the diagonal line ``y = 2``
    (``b = a``) the ``y``-slopes of the (u) and (v) functions get a common
    correction so that ``df_u/db + df_v/db = d f(a, a)/da``: with the swap
    rule the interpolant is C1 across ``b = a`` too.
    """
    A = par[3]
    ip = int_params(par)
    jb = ip[1]
    fb = np.empty(1)
    ib = fb.view(np.int64)
    w = np.empty((8, 4))
    res = np.empty((3, 4))  # rows: values, d/da, d/db (internal axes)
    r = res[0]
    ra = res[1]
    rb = res[2]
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
            _stuck(a, b, r)
            if want:
                _stuck_derivs(ra, rb)
        else:
            e = a - 1.0
            i, s, dxs, idx, t = s_cell(e, xg, xlut, ip, fb, ib)
            hx = herm(t)
            # b_c(s) = 1 - q(s), q tabulated; a - b_c = e + q > 0 without cancellation
            qs = boundary_q(bcq, i, dxs, hx)
            bc = 1.0 - qs
            S2 = e + qs
            if b <= bc:
                j, k, hy, ih, u, dd, ibc = _y_cell_stick(b, bc, dist, lut, ip, fb, ib)
                S = bc
                ylast = False
                c0 = S
                c1 = S
            else:
                j, k, hy, ih, u, dd, ibc = _y_cell_slip(a, b, bc, S2, dist, lut, ip, fb, ib)
                S = S2
                ylast = k + 2 == ip[3]
                # lines y <= 1 store df/db: y-slope (db/dy) df/db, db/dy = S(x)
                c0 = S if k == 0 else 1.0
                c1 = 1.0
            hg = herm(u)
            if want or ylast:
                dadx = 2.0 * s  # da/ds
                qsx = (bcq[i, 0] * hx[4] + bcq[i + 1, 0] * hx[5]) * idx + bcq[i, 1] * hx[6] + bcq[i + 1, 1] * hx[7]
                bcx = -qsx  # d b_c / ds
                S2x = dadx + qsx
                Sx = bcx if b <= bc else S2x
            else:
                dadx = 1.0
                bcx = 0.0
                S2x = 0.0
                Sx = 0.0
            if not ylast:
                x2 = dxs * hx[2]
                x3 = dxs * hx[3]
                wv = _outer16(hx[0], x2, hx[1], x3, hg[0], hy * c0 * hg[2], hg[1], hy * c1 * hg[3])
                for q in range(4):
                    r[q] = _cell_dot(node, i, j, q, wv)
                if want:
                    # d/dx at fixed y; G' = S' E + S E' on the df/db lines
                    sp0 = hy * hg[2] * Sx if j <= jb else 0.0
                    sp1 = hy * hg[3] * Sx if j + 1 <= jb else 0.0
                    wa = _dx_weights(hx, hg, idx, dxs, hy, c0, c1, sp0, sp1)
                    # d/dy at fixed x
                    wb = _outer16(hx[0], x2, hx[1], x3, hg[4] * ih, c0 * hg[6], hg[5] * ih, c1 * hg[7])
                    for q in range(4):
                        ra[q], rb[q] = _cell_dot2(node, i, j, q, wa, wb)
            else:
                # last cell row (touches the diagonal b = a)
                _diagonal(node, i, j, jb, hx, hg, t, dxs, hy, c0, S, Sx, S2, S2x, dadx, want, w, r, ra, rb)
            if want:
                # chain rule (x, y) -> (a, b)
                xa, ya, yb = _chain_coefficients(b, bc, dd, ibc, dadx, bcx)
                for q in range(4):
                    fx = ra[q]
                    fy = rb[q]
                    ra[q] = fx * xa + fy * ya
                    rb[q] = fy * yb
        # given (u, v) = internal (v, u) if swapped; d/da (given) = d/db (internal) and vice versa
        store_row(kk, res, 0, sw, v)
        if want:
            store_row(kk, res, 1 + sw, sw, va)
            store_row(kk, res, 2 - sw, sw, vb)
    return nfar
