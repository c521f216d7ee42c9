"""Describing functions by brute-force path simulation (private Numba kernel).

The independent check of :class:`oscillator.balance.describing.PathProvider`:
the exact contact law (``contact._law_kernels.segment_iso``) driven along a
polygon inscribed in the ellipse until periodic.
"""

from __future__ import annotations

import math

from contact._jit import inline_kernel, kernel
from contact._law_kernels import segment_iso


@inline_kernel
def _creep_jump(xa, ya, x0, y0, x1, y1, x2, y2, since):
    """Extrapolated fixed point of the end states ``xa .. x2`` of four cycles: ``(fx, fy, since)``.

    The cycle map is linear near its fixed point, ``d_{k+1} = J d_k`` for the
    steps ``d``: ``J`` from three steps (2 x 2, a spiral as well as a creep
    along a line), ``x* = x2 + (I - J)^-1 J d3``; along a line (singular
    steps) Aitken's ratio.  Taken only for a contraction, clipped to ``|f| <= 1``.
    """
    d1x = x0 - xa
    d1y = y0 - ya
    d2x = x1 - x0
    d2y = y1 - y0
    d3x = x2 - x1
    d3y = y2 - y1
    det = d1x * d2y - d2x * d1y
    n1 = d1x * d1x + d1y * d1y
    n2 = d2x * d2x + d2y * d2y
    if not (n1 > 0.0 and n2 > 0.0):
        return x2, y2, since
    if abs(det) > 1e-6 * math.sqrt(n1 * n2):
        # J = [d2 d3] [d1 d2]^-1
        i11 = d2y / det
        i12 = -d2x / det
        i21 = -d1y / det
        i22 = d1x / det
        j11 = d2x * i11 + d3x * i21
        j12 = d2x * i12 + d3x * i22
        j21 = d2y * i11 + d3y * i21
        j22 = d2y * i12 + d3y * i22
        tr = j11 + j22
        dj = j11 * j22 - j12 * j21
        if not (abs(dj) < 1.0 and abs(tr) < 1.0 + dj):  # both eigenvalues inside the unit circle
            return x2, y2, since
        a11 = 1.0 - j11
        a22 = 1.0 - j22
        da = a11 * a22 - j12 * j21
        rx = j11 * d3x + j12 * d3y
        ry = j21 * d3x + j22 * d3y
        jx = x2 + (a22 * rx + j12 * ry) / da
        jy = y2 + (j21 * rx + a11 * ry) / da
    else:
        r = (d3x * d2x + d3y * d2y) / n2
        if not (0.0 < r < 1.0):
            return x2, y2, since
        g = r / (1.0 - r)
        jx = x2 + g * d3x
        jy = y2 + g * d3y
    nrm = math.sqrt(jx * jx + jy * jy)
    if nrm > 1.0:
        jx /= nrm
        jy /= nrm
    return jx, jy, 0


@kernel
def df_by_path(a, b, m, max_cycles, tol, out):
    """Describing functions of the contact for ``u_bar = (a cos th, b sin th)``.

    Dimensionless contact (``k = 1``, ``mu n = 1``) driven along the inscribed
    ``m``-gon of the ellipse with the exact segment update, cycled from the
    centred state ``f = clip(u_bar(0))`` until the force at ``th = 0`` repeats
    to ``tol``; the last cycle gives the Fourier coefficients of eq. (15) by
    the trapezoidal rule.  Error ``O(m^-2)`` (polygon and quadrature).

    Just above ``a = 1`` the contact slips a little per cycle and the state
    at ``th = 0`` creeps to its periodic value geometrically with a ratio
    near 1 (5000 cycles, 0.3-0.7 s, were not enough at ``a = 1.0003``).
    Every fourth cycle the creep is extrapolated to the fixed point of the
    linearised cycle map (:func:`_creep_jump`); the result is still the cycle that repeats to ``tol``, so
    the jump changes the cycles needed, not the answer.

    ``out`` (7,): ``fs_u, fc_u, fs_v, fc_v, energy, slip_fraction, cycles``.
    """
    fx = a
    if fx > 1.0:
        fx = 1.0
    fy = 0.0
    ux = a
    uy = 0.0
    dth = 2.0 * math.pi / m
    cyc = 0
    for i in range(6):
        out[i] = 0.0
    pxa = 0.0  # end states of the three cycles before the last (for the extrapolation)
    pya = 0.0
    px0 = 0.0
    py0 = 0.0
    px1 = 0.0
    py1 = 0.0
    since = 0
    while cyc < max_cycles:
        fx0 = fx
        fy0 = fy
        su = 0.0
        cu = 0.0
        sv = 0.0
        cv = 0.0
        en = 0.0
        nsl = 0
        for j in range(1, m + 1):
            th = j * dth
            c = math.cos(th)
            s = math.sin(th)
            nx = a * c
            ny = b * s
            fx, fy, sl = segment_iso(fx, fy, nx - ux, ny - uy, 1.0, 1.0)
            ux = nx
            uy = ny
            en += sl
            if sl > 0.0:
                nsl += 1
            su += fx * c
            cu -= fx * s
            sv += fy * s
            cv += fy * c
        cyc += 1
        sc = 2.0 / m
        out[0] = su * sc
        out[1] = cu * sc
        out[2] = sv * sc
        out[3] = cv * sc
        out[4] = en
        out[5] = nsl / m
        if abs(fx - fx0) + abs(fy - fy0) < tol:
            break
        pxa, pya, px0, py0, px1, py1 = px0, py0, px1, py1, fx0, fy0
        since += 1
        if since >= 4:
            fx, fy, since = _creep_jump(pxa, pya, px0, py0, px1, py1, fx, fy, since)
    out[6] = cyc
