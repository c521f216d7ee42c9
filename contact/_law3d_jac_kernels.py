"""The 3D contact's exact isotropic segment update with its Jacobian (private).

For the alternating frequency-time evaluation (``oscillator.balance``) of the
3D contact (``contact.law3d.Contact3D``, ``docs/contact3d.md``).  The value is
``contact._law3d_kernels.segment3d_iso`` itself (the kernel ``Contact3D``
runs); :func:`seg3d_iso_d` adds the 2x6 Jacobian of the end force with
respect to ``(f_x, f_y, du_x, du_y, N_a, N_b)``, the start force [N], the
tangential increment [m] and the unclipped normal loads ``N = n0 + kn u_z``
[N] at both ends of the segment.

Branches (``R = mu N``, ``v = k |du|``, ``s in [0, 1]``):

* stick: ``f_b = f_a + k du``.
* slip from ``s_*`` (``0``, or the smaller root of ``|f_a + k du s|^2 = R(s)^2``)
  to the end: ``f_b = R_b (cos beta_b, sin beta_b)`` with ``beta_b = alpha + phi_b``,
  ``tan(phi_b/2) = e^{-tau} tan(phi_*/2)``, ``tau = v int_{s_*}^1 ds / R(s)``
  (``alpha`` the direction of ``du``, ``phi_*`` the angle from ``du`` to
  ``f(s_*)``).  Hence
  ``d beta_b = (1 - P) d alpha + P d beta_* - sin(phi_b) d tau``,
  ``P = 2E / ((1 + cos phi_*) + E^2 (1 - cos phi_*))``, ``E = e^{-tau}``;
  ``d s_*`` by implicit differentiation of the quadratic;
  ``d tau = I dv - (v / R_*) d s_* - v mu (Delta I_0 - I_1) dN_a - v mu (I_1 + s_* I_0) dN_b``
  with ``I = int ds/R``, ``I_0 = int ds/R^2 = Delta/(R_* R_b)``,
  ``I_1 = int (s - s_*) ds / R^2 = (Delta / R_*)^2 K(x)``, ``Delta = 1 - s_*``,
  ``x = R_1 Delta / R_*``, ``K(x) = (ln(1 + x) - x/(1 + x)) / x^2``.
  For ``du = 0`` (pure normal motion) the ``du`` columns are the limit
  ``d beta_b = k (s_*/R_* + I) e_*perp . d du``.
* opening inside the segment or open throughout: ``f_b = 0``.
* closing at ``s_c = N_a / (N_a - N_b)``: stick from zero ``f_b = k du N_b/(N_b - N_a)``
  if ``v <= R_1``, else ``f_b = mu N_b du / |du|``.

Checked against central differences of ``segment3d_iso``
(``tests/contact/test_law3d_jac_kernels.py``).
"""

from __future__ import annotations

import math

from ._jit import inline_kernel, kernel
from ._law3d_kernels import OPEN, SLIP, STICK, log1p_over, segment3d_iso

__all__ = ["seg3d_iso_d", "k_integral"]


@inline_kernel
def k_integral(x):
    """``K(x) = (ln(1 + x) - x / (1 + x)) / x^2`` for ``x > -1`` (``1/2`` at 0; series for ``|x| < 1e-2``)."""
    if -1e-2 < x < 1e-2:
        return 0.5 - x * (2.0 / 3.0 - x * (0.75 - x * (0.8 - x * (5.0 / 6.0 - x * (
            6.0 / 7.0 - x * (0.875 - x * (8.0 / 9.0)))))))
    return (math.log1p(x) - x / (1.0 + x)) / (x * x)


@inline_kernel
def _crossing(gx, gy, g2, vx, vy, v, Ra, R1):
    """The stick-to-slip point ``s_*`` of ``closed_iso`` (0 when slipping from the start)."""
    p = gx * vx + gy * vy
    if g2 >= Ra * Ra * (1.0 - 1e-14) and p > Ra * R1:
        return 0.0
    sst = 0.0
    A = v * v - R1 * R1
    B = p - Ra * R1
    C = min(g2 - Ra * Ra, 0.0)
    wx = Ra * vx - R1 * gx
    wy = Ra * vy - R1 * gy
    q = vx * gy - vy * gx
    D2 = wx * wx + wy * wy - q * q
    if B > 0.0:
        sst = -C / (B + math.sqrt(max(D2, 0.0)))
    elif A > 0.0:
        sst = (math.sqrt(max(D2, 0.0)) - B) / A
    return min(max(sst, 0.0), 1.0)


@kernel
def _slip_jac(fx, fy, dux, duy, k, mu, Na, Nb, bx, by, J):
    """``J`` (2, 6) of a closed segment (``N_a, N_b > 0``) that slips at its end ``f_b = (bx, by)``."""
    Ra = mu * Na
    Rb = mu * Nb
    R1 = Rb - Ra
    vx = k * dux
    vy = k * duy
    lu = math.sqrt(dux * dux + duy * duy)
    v = k * lu
    gx = fx
    gy = fy
    g2 = gx * gx + gy * gy
    radial = g2 > Ra * Ra
    if radial:
        gn = math.sqrt(g2)
        gx *= Ra / gn
        gy *= Ra / gn
        g2 = Ra * Ra
    sst = _crossing(gx, gy, g2, vx, vy, v, Ra, R1)
    fsx = gx + vx * sst
    fsy = gy + vy * sst
    Rs = Ra + R1 * sst
    fsn = math.hypot(fsx, fsy)  # (no underflow of the square at a tiny R_*)
    # d beta_* and d s_* over (fx, fy, dux, duy, Na, Nb)
    db0 = db1 = db2 = db3 = db4 = db5 = 0.0
    ds0 = ds1 = ds2 = ds3 = ds4 = ds5 = 0.0
    if sst == 0.0:
        if g2 > 0.0:
            f2 = fx * fx + fy * fy
            db0 = -fy / f2
            db1 = fx / f2
    else:
        gs = 2.0 * (fsx * vx + fsy * vy) - 2.0 * Rs * R1
        if gs != 0.0:
            c = -2.0 / gs
            ds0 = c * fsx
            ds1 = c * fsy
            ds2 = c * k * sst * fsx
            ds3 = c * k * sst * fsy
            ds4 = -c * Rs * mu * (1.0 - sst)
            ds5 = -c * Rs * mu * sst
        # d f_* = d f + k s_* d du + k du d s_*;  d beta_* = (f_* perp . d f_*) / |f_*|^2
        ax = -(fsy / fsn) / fsn
        ay = (fsx / fsn) / fsn
        ks = k * sst
        w = ax * vx + ay * vy
        db0 = ax + w * ds0
        db1 = ay + w * ds1
        db2 = ax * ks + w * ds2
        db3 = ay * ks + w * ds3
        db4 = w * ds4
        db5 = w * ds5
    De = 1.0 - sst
    x = R1 * De / Rs
    Iint = (De / Rs) * log1p_over(x)
    I0 = De / (Rs * Rb)
    if abs(x) > 1.0:
        I1 = (math.log1p(x) - x / (1.0 + x)) / (R1 * R1)  # = (De/Rs)^2 K(x), no overflow
    else:
        I1 = (De / Rs) * (De / Rs) * k_integral(x)
    ebx = bx / Rb
    eby = by / Rb
    if fsn > 0.0:
        esx = fsx / fsn
        esy = fsy / fsn
    else:
        esx = dux / lu
        esy = duy / lu
    if lu > 0.0:
        dx = dux / lu
        dy = duy / lu
        tau = v * Iint
        E = math.exp(-tau)
        cphi = dx * esx + dy * esy
        P = 2.0 * E / ((1.0 + cphi) + E * E * (1.0 - cphi))
        # sin(phi_b) = P sin(phi_*) (not from f_b: round-off there times a large d tau)
        sphb = P * (dx * esy - dy * esx)
        # P = 0: tau = inf to round-off (R_* -> 0), f_b = R_b du/|du|, beta_b = alpha
        # d tau
        tn4 = -v * mu * (De * I0 - I1)
        tn5 = -v * mu * (I1 + sst * I0)
        tsv = -v / Rs
        t0 = tsv * ds0
        t1 = tsv * ds1
        t2 = k * dx * Iint + tsv * ds2
        t3 = k * dy * Iint + tsv * ds3
        t4 = tn4 + tsv * ds4
        t5 = tn5 + tsv * ds5
        oP = 1.0 - P
        al2 = -dy / lu
        al3 = dx / lu
        if P == 0.0:
            bb0 = bb1 = bb4 = bb5 = 0.0
            bb2 = al2
            bb3 = al3
        else:
            bb0 = P * db0 - sphb * t0
            bb1 = P * db1 - sphb * t1
            bb2 = oP * al2 + P * db2 - sphb * t2
            bb3 = oP * al3 + P * db3 - sphb * t3
            bb4 = P * db4 - sphb * t4
            bb5 = P * db5 - sphb * t5
    else:
        kI = k * Iint
        bb0 = db0
        bb1 = db1
        bb2 = db2 - kI * esy
        bb3 = db3 + kI * esx
        bb4 = db4
        bb5 = db5
    # d f_b = e_b mu dN_b + R_b e_b perp d beta_b
    px = -eby * Rb
    py = ebx * Rb
    bb = (bb0, bb1, bb2, bb3, bb4, bb5)
    for i in range(6):
        J[0, i] = px * bb[i]
        J[1, i] = py * bb[i]
    J[0, 5] += ebx * mu
    J[1, 5] += eby * mu


@kernel
def seg3d_iso_d(fx, fy, dux, duy, k, mu, Na, Nb, J):
    """Exact isotropic 3D segment update and its Jacobian, ``mu > 0``.

    Arguments as ``contact._law3d_kernels.segment3d_iso``; ``J`` (2, 6) out:
    ``d (f_x, f_y)_b / d (f_x, f_y, du_x, du_y, N_a, N_b)``.
    Returns ``(f_x, f_y, phase)`` (``STICK``, ``SLIP``, ``OPEN``).
    """
    bx, by, _, _, ph = segment3d_iso(fx, fy, dux, duy, k, mu, Na, Nb, False)
    for a in range(2):
        for b in range(6):
            J[a, b] = 0.0
    if Na > 0.0 and Nb > 0.0:
        if ph == SLIP:
            # forces over S (as closed_iso): no square of a force underflows or overflows
            S = max(mu * Na, k * (abs(dux) + abs(duy)), mu * abs(Nb - Na), abs(fx) + abs(fy))
            iS = 1.0 / S
            _slip_jac(fx * iS, fy * iS, dux, duy, k * iS, mu * iS, Na, Nb, bx * iS, by * iS, J)
            for a in range(2):
                for b in range(2, 6):
                    J[a, b] *= S
        else:
            J[0, 0] = 1.0
            J[1, 1] = 1.0
            J[0, 2] = k
            J[1, 3] = k
        return bx, by, ph
    if Na > 0.0 or not Nb > 0.0:
        return bx, by, OPEN
    dN = Nb - Na
    if ph == STICK:
        rem = Nb / dN
        J[0, 2] = k * rem
        J[1, 3] = k * rem
        ra = rem / dN         # d rem / d Na
        rb = -(Na / dN) / dN  # d rem / d Nb
        J[0, 4] = k * dux * ra
        J[1, 4] = k * duy * ra
        J[0, 5] = k * dux * rb
        J[1, 5] = k * duy * rb
        return bx, by, ph
    lu = math.sqrt(dux * dux + duy * duy)
    dx = dux / lu
    dy = duy / lu
    c = mu * Nb / lu
    J[0, 2] = c * (1.0 - dx * dx)
    J[0, 3] = -c * dx * dy
    J[1, 2] = -c * dx * dy
    J[1, 3] = c * (1.0 - dy * dy)
    J[0, 5] = mu * dx
    J[1, 5] = mu * dy
    return bx, by, ph
