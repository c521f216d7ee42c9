"""Describing functions by brute-force path simulation (private Numba kernel).

The independent check of :class:`oscillator.balance.describing.PathProvider`:
the exact contact law (``contact._law_kernels.segment_iso``) driven along a
polygon inscribed in the ellipse until periodic.
"""

from __future__ import annotations

import math

from contact._jit import kernel
from contact._law_kernels import segment_iso


@kernel
def df_by_path(a, b, m, max_cycles, tol, out):
    """Describing functions of the contact for ``u_bar = (a cos th, b sin th)``.

    Dimensionless contact (``k = 1``, ``mu n = 1``) driven along the inscribed
    ``m``-gon of the ellipse with the exact segment update, cycled from the
    centred state ``f = clip(u_bar(0))`` until the force at ``th = 0`` repeats
    to ``tol``; the last cycle gives the Fourier coefficients of eq. (15) by
    the trapezoidal rule.  Error ``O(m^-2)`` (polygon and quadrature).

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
    su = 0.0
    cu = 0.0
    sv = 0.0
    cv = 0.0
    en = 0.0
    nsl = 0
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
        if abs(fx - fx0) + abs(fy - fy0) < tol:
            break
    sc = 2.0 / m
    out[0] = su * sc
    out[1] = cu * sc
    out[2] = sv * sc
    out[3] = cv * sc
    out[4] = en
    out[5] = nsl / m
    out[6] = cyc
