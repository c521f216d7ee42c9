"""Contact segment updates with their Jacobians, and the contact-kind dispatch (private).

Numba kernels shared by the alternating frequency-time evaluation
(:mod:`oscillator.balance`) and the multi-contact time integration
(:mod:`oscillator.timeint`).  They take plain floats and arrays and write into
``out`` arrays.

Conventions: the contact force ``f`` is the force on the ground,
``f = k (u - w)`` (paper eq. 1); ``F`` is the slip limit ``mu n`` [N] of a
segment; ``F <= 0`` is separation (zero force).

Contents
--------
* :func:`seg_iso_d`: the exact isotropic segment update of
  ``contact._law_kernels.segment_iso`` (same branches and formulas,
  eqs. 2-3 integrated along a straight segment), with its 2x4 Jacobian with
  respect to ``(f_x, f_y, du_x, du_y)``.
* :func:`seg_aniso_d`: the backward-Euler return mapping of
  ``contact._law_kernels.segment_aniso`` and its Jacobian (implicit function
  theorem on the return map, :func:`_rm_jac`).
* :func:`seg_d`, :func:`seg_value`, :func:`seg_sample`: dispatch on the
  contact kind (``FREE``, ``STUCK``, ``ISO``, ``ANISO``), substeps, and a
  time-varying slip limit with separation and re-contact.
* :func:`normal_load_at`, :func:`interval_slip_limit`, :func:`slip_limits`:
  the slip limit ``mu n(t)`` of a normal load with harmonics over a sample
  interval (end and midpoint values, re-contact fraction) for
  :func:`seg_sample`.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_kernel, kernel
from ._law_kernels import crossing, return_map

# contact kinds (``kind`` arrays)
FREE = 0      # no contact force
STUCK = 1     # bonded: f = k u
ISO = 2       # friction, isotropic k (exact segment update)
ANISO = 3     # friction, general SPD k (backward-Euler return mapping)

_RTOL = 4e-14  # round-off tolerance of the slip circle (as contact._law_kernels)


# --------------------------------------------------------------------------
# differentiated segment updates
# --------------------------------------------------------------------------


@inline_kernel
def _put_jac(J, a00, a01, a10, a11, b00, b01, b10, b11):
    """``J = [A | B]`` (2, 4): ``A = d f1 / d f0``, ``B = d f1 / d du``.  Straight-line (an
    array-taking inlined helper: docs/DEVELOPING.md, "Inlined kernel helpers")."""
    J[0, 0] = a00
    J[0, 1] = a01
    J[1, 0] = a10
    J[1, 1] = a11
    J[0, 2] = b00
    J[0, 3] = b01
    J[1, 2] = b10
    J[1, 3] = b11


@inline_kernel
def _set_jac(J, r00, r01, r10, r11, kxx, kxy, kyy):
    """``J = [R | K]`` (``K`` symmetric): a segment that sticks after the return ``R`` of the start
    force (``d f1 / d f0 = R``, ``d f1 / d du = K``), all 0 for a separated one."""
    _put_jac(J, r00, r01, r10, r11, kxx, kxy, kxy, kyy)


@inline_kernel
def _separated(J):
    """A separated segment (``F <= 0``): ``J = 0`` and ``(0, 0, 2)`` (zero force, code 2)."""
    _set_jac(J, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return 0.0, 0.0, 2


@inline_kernel
def _unit_force(fx, fy, F):
    """The start of a segment with ``F > 0``: ``(1/F, g_x, g_y, r00, r01, r10, r11)``, the force in
    units of the slip limit, ``g = f / F``, and the return ``R = I`` (none yet)."""
    iF = 1.0 / F
    return iF, fx * iF, fy * iF, 1.0, 0.0, 0.0, 1.0


@kernel
def seg_iso_d(fx, fy, dux, duy, k, F, J):
    """Exact isotropic segment update and its Jacobian.

    Same branches and closed form as ``contact._law_kernels.segment_iso`` (radial
    return if ``|f| > F``, stick if the trial force stays in the disk, else the
    crossing point and the Moebius form of ``tan(psi/2) = tan(psi_0/2) e^{-sigma}``,
    :func:`_moebius_d`).

    Parameters
    ----------
    fx, fy : float
        Force on the ground at the segment start [N].
    dux, duy : float
        Displacement increment [m].
    k : float
        Isotropic stiffness [N/m].
    F : float
        Slip limit on the segment [N]; ``<= 0``: separated, zero force.
    J : (2, 4) out
        ``d(fx1, fy1) / d(fx, fy, dux, duy)``.

    Returns
    -------
    (fx1, fy1, code)
        ``code`` 0: stick, 1: slip (or radial return), 2: separated.
    """
    if F <= 0.0:
        return _separated(J)
    iF, gx, gy, r00, r01, _, r11 = _unit_force(fx, fy, F)
    code = 0
    g2 = gx * gx + gy * gy
    if g2 > 1.0 + _RTOL:
        gn = math.sqrt(g2)
        hx = gx / gn
        hy = gy / gn
        r00 = (1.0 - hx * hx) / gn
        r01 = -hx * hy / gn
        r11 = (1.0 - hy * hy) / gn
        gx = hx
        gy = hy
        g2 = 1.0
        code = 1
    kF = k * iF
    vx = dux * kF
    vy = duy * kF
    tx = gx + vx
    ty = gy + vy
    stick = (vx == 0.0 and vy == 0.0) or (tx * tx + ty * ty <= 1.0 + _RTOL)
    if not stick:
        L = math.sqrt(vx * vx + vy * vy)
        ex = vx / L
        ey = vy / L
        p = gx * ex + gy * ey
        c = 1.0 - g2
        if c <= 1e-14 and p > 0.0:
            sD = p
            s = 0.0
            sigma = L
        else:
            sD, s = crossing(p, c)
            if s >= L:
                stick = True
            sigma = L - s
    if stick:
        _set_jac(J, r00, r01, r01, r11, k, 0.0, k)
        return F * tx, F * ty, code
    g1x, g1y = _moebius_d(gx, gy, ex, ey, L, p, sD, sigma, r00, r01, r11, k, J)
    return F * g1x, F * g1y, 1


@inline_kernel
def _moebius_d(gx, gy, ex, ey, L, p, sD, sigma, r00, r01, r11, k, J):
    """The slipping part of :func:`seg_iso_d` in normalised forces ``g = f / F``.

    From the crossing point, the force direction turns towards the motion
    direction ``e = v / L`` (``v = k du / F``) by the Moebius map of
    ``tan(psi/2) = tan(psi_0/2) e^{-sigma}`` over the slip length ``sigma``
    (``p = g . e``, ``sD = sqrt(p^2 + 1 - |g|^2)``).  Writes ``J`` (2, 4), the
    Jacobian with respect to ``(f_x, f_y, du_x, du_y)`` through the radial
    return ``R = (r00, r01; r01, r11)``; returns the end force ``g1``.
    Inlined (as a plain call it made ``seg_iso_d`` 5% slower, measured).
    """
    em = math.exp(-sigma) - 1.0
    E = 1.0 + em
    B = -em * (2.0 + em)
    A = 2.0 - B
    x0 = sD
    y0 = ex * gy - ey * gx
    den = A + B * x0
    cf = (B + A * x0) / den
    sf = 2.0 * E * y0 / den
    g1x = cf * ex - sf * ey
    g1y = cf * ey + sf * ex
    sDs = sD if sD > 1e-300 else 1e-300
    # derivatives for unit changes of (gx, gy, vx, vy)
    dg = np.empty((2, 4))
    for j in range(4):
        dgx = 1.0 if j == 0 else 0.0
        dgy = 1.0 if j == 1 else 0.0
        dvx = 1.0 if j == 2 else 0.0
        dvy = 1.0 if j == 3 else 0.0
        dL = ex * dvx + ey * dvy
        dex = ((1.0 - ex * ex) * dvx - ex * ey * dvy) / L
        dey = (-ex * ey * dvx + (1.0 - ey * ey) * dvy) / L
        dp = ex * dgx + ey * dgy + gx * dex + gy * dey
        dc = -2.0 * (gx * dgx + gy * dgy)
        dsD = (p * dp + 0.5 * dc) / sDs
        ds = dsD - dp
        dsig = dL - ds
        dy0 = ex * dgy - ey * dgx + dex * gy - dey * gx
        dE = -E * dsig
        dA = 2.0 * E * dE
        dB = -dA
        dden = dA + dB * x0 + B * dsD
        dnum = dB + dA * x0 + A * dsD
        dcf = (dnum - cf * dden) / den
        dsf = (2.0 * (dE * y0 + E * dy0) - sf * dden) / den
        dg[0, j] = dcf * ex + cf * dex - dsf * ey - sf * dey
        dg[1, j] = dcf * ey + cf * dey + dsf * ex + sf * dex
    # chain: d f1 / d f0 = (d g1 / d g) R ; d f1 / d du = k d g1 / d v
    for i in range(2):
        a0 = dg[i, 0]
        a1 = dg[i, 1]
        J[i, 0] = a0 * r00 + a1 * r01
        J[i, 1] = a0 * r01 + a1 * r11
        J[i, 2] = k * dg[i, 2]
        J[i, 3] = k * dg[i, 3]
    return g1x, g1y


@inline_kernel
def _rm_jac(yx, yy, gam, c, s, k1, k2):
    """Jacobian ``dy/dt`` of the return map ``y + gam K y = t``, ``|y| = 1``.

    ``M = (I + gam K)^{-1}``; ``dy = (M - (M K y)(M y)^T / (y . M K y)) dt``.
    Returns ``(D00, D01, D10, D11)``.
    """
    d1 = 1.0 / (1.0 + gam * k1)
    d2 = 1.0 / (1.0 + gam * k2)
    m00 = c * c * d1 + s * s * d2
    m01 = c * s * (d1 - d2)
    m11 = s * s * d1 + c * c * d2
    e1 = k1 * d1
    e2 = k2 * d2
    n00 = c * c * e1 + s * s * e2
    n01 = c * s * (e1 - e2)
    n11 = s * s * e1 + c * c * e2
    ax = n00 * yx + n01 * yy
    ay = n01 * yx + n11 * yy
    bx = m00 * yx + m01 * yy
    by = m01 * yx + m11 * yy
    den = yx * ax + yy * ay
    if den <= 0.0:
        return m00, m01, m01, m11
    return (m00 - ax * bx / den, m01 - ax * by / den,
            m01 - ay * bx / den, m11 - ay * by / den)


@kernel
def seg_aniso_d(fx, fy, dux, duy, kxx, kxy, kyy, c, s, k1, k2, F, J):
    """Backward-Euler segment update (``contact._law_kernels.segment_aniso``) and its Jacobian.

    ``K = [[kxx, kxy], [kxy, kyy]]`` with eigen-decomposition ``(c, s, k1, k2)``.
    The trial force ``f + K du`` is kept if it lies in the disk ``|f| <= F``,
    else mapped back by ``f1 + gamma K f1 = f_trial``, ``|f1| = F``; its
    derivative follows from the implicit function theorem (:func:`_rm_jac`).
    ``J`` (2, 4) out; returns ``(fx1, fy1, code)`` as :func:`seg_iso_d`.
    """
    if F <= 0.0:
        return _separated(J)
    iF, gx, gy, r00, r01, r10, r11 = _unit_force(fx, fy, F)
    code = 0
    if gx * gx + gy * gy > 1.0 + _RTOL:
        nx, ny, g = return_map(gx, gy, c, s, k1, k2, 1.0)
        r00, r01, r10, r11 = _rm_jac(nx, ny, g, c, s, k1, k2)
        gx = nx
        gy = ny
        code = 1
    kx = kxx * dux + kxy * duy
    ky = kxy * dux + kyy * duy
    tx = gx + kx * iF
    ty = gy + ky * iF
    if (dux == 0.0 and duy == 0.0) or tx * tx + ty * ty <= 1.0:
        _set_jac(J, r00, r01, r10, r11, kxx, kxy, kyy)
        return F * gx + kx, F * gy + ky, code
    nx, ny, g = return_map(tx, ty, c, s, k1, k2, 1.0)
    d00, d01, d10, d11 = _rm_jac(nx, ny, g, c, s, k1, k2)
    _put_jac(J, d00 * r00 + d01 * r10, d00 * r01 + d01 * r11, d10 * r00 + d11 * r10, d10 * r01 + d11 * r11,
             d00 * kxx + d01 * kxy, d00 * kxy + d01 * kyy, d10 * kxx + d11 * kxy, d10 * kxy + d11 * kyy)
    return F * nx, F * ny, 1


@kernel
def seg_d(kind, kp, substeps, fx, fy, dux, duy, F, J, Jt):
    """One sample interval: :func:`seg_iso_d` (``kind`` ISO) or ``substeps`` x
    :func:`seg_aniso_d` (``kind`` ANISO), Jacobian chained over the substeps.

    ``kp`` = ``(k, kxx, kxy, kyy, c, s, k1, k2)``; ``J`` (2, 4) out, ``Jt``
    (2, 4) scratch.  Returns ``(fx1, fy1, code)`` (``code`` the largest of the
    substeps').
    """
    if kind == ISO or substeps <= 1:
        if kind == ISO:
            return seg_iso_d(fx, fy, dux, duy, kp[0], F, J)
        return seg_aniso_d(fx, fy, dux, duy, kp[1], kp[2], kp[3], kp[4], kp[5], kp[6], kp[7], F, J)
    inv = 1.0 / substeps
    hx = dux * inv
    hy = duy * inv
    # accumulated d f / d f0 (a) and d f / d du (b)
    a00 = 1.0
    a01 = 0.0
    a10 = 0.0
    a11 = 1.0
    b00 = 0.0
    b01 = 0.0
    b10 = 0.0
    b11 = 0.0
    code = 0
    for _ in range(substeps):
        fx, fy, cd = seg_aniso_d(fx, fy, hx, hy, kp[1], kp[2], kp[3], kp[4], kp[5], kp[6], kp[7], F, Jt)
        if cd > code:
            code = cd
        n00 = Jt[0, 0] * a00 + Jt[0, 1] * a10
        n01 = Jt[0, 0] * a01 + Jt[0, 1] * a11
        n10 = Jt[1, 0] * a00 + Jt[1, 1] * a10
        n11 = Jt[1, 0] * a01 + Jt[1, 1] * a11
        m00 = Jt[0, 0] * b00 + Jt[0, 1] * b10 + Jt[0, 2] * inv
        m01 = Jt[0, 0] * b01 + Jt[0, 1] * b11 + Jt[0, 3] * inv
        m10 = Jt[1, 0] * b00 + Jt[1, 1] * b10 + Jt[1, 2] * inv
        m11 = Jt[1, 0] * b01 + Jt[1, 1] * b11 + Jt[1, 3] * inv
        a00, a01, a10, a11 = n00, n01, n10, n11
        b00, b01, b10, b11 = m00, m01, m10, m11
    _put_jac(J, a00, a01, a10, a11, b00, b01, b10, b11)
    return fx, fy, code


@kernel
def seg_value(kind, kp, substeps, fx, fy, dux, duy, F):
    """Value-only version of :func:`seg_d` (the contact library's kernels)."""
    J = np.empty((2, 4))
    Jt = np.empty((2, 4))
    fx, fy, code = seg_d(kind, kp, substeps, fx, fy, dux, duy, F, J, Jt)
    return fx, fy, code


@kernel
def seg_sample(kind, kp, substeps, fx, fy, dux, duy, F, Fm, lam, J, Jt):
    """One sample interval with a varying slip limit and contact/separation events.

    A decreasing limit (``Fm > F``): the segment runs with the slip limit
    ``Fm`` of its midpoint (the rate of the force direction during slip is
    ``k / F``), then the force is brought to the end value ``F``: a slipping
    contact is scaled to ``|f| = F``, a sticking one radially returned if
    ``|f| > F`` (the drop of the limit, exact for isotropic ``k``).  An
    increasing limit: the end value ``F`` throughout (the contact library's
    convention; the force cannot grow faster than the motion loads it).  ``F <= 0``: separated at the
    interval's end (zero force).  ``lam >= 0``: contact is re-established at
    the fraction ``lam`` of the interval (the normal load crosses zero
    upwards there): the contact restarts from ``f = 0`` at
    ``u[j-1] + lam du`` and runs over the rest of the interval.  Returns
    ``(fx1, fy1, code)``, code 2 for separated and re-contact intervals.
    """
    if F <= 0.0:
        return _separated(J)
    if Fm <= F:
        Fm = F  # increasing limit: the end value throughout (the library's convention)
    if lam < 0.0:
        fx, fy, code = seg_d(kind, kp, substeps, fx, fy, dux, duy, Fm, J, Jt)
    else:
        r = 1.0 - lam
        fx, fy, code = seg_d(kind, kp, substeps, 0.0, 0.0, r * dux, r * duy, Fm, J, Jt)
        for i in range(2):
            J[i, 0] = 0.0
            J[i, 1] = 0.0
            J[i, 2] *= r
            J[i, 3] *= r
    if F != Fm:
        nf = math.sqrt(fx * fx + fy * fy)
        if code == 1 and nf > 0.0:
            q = F / Fm
            fx *= q
            fy *= q
            for i in range(2):
                for j in range(4):
                    J[i, j] *= q
        elif nf > F:
            hx = fx / nf
            hy = fy / nf
            r00 = F * (1.0 - hx * hx) / nf
            r01 = -F * hx * hy / nf
            r11 = F * (1.0 - hy * hy) / nf
            for j in range(4):
                a = J[0, j]
                b = J[1, j]
                J[0, j] = r00 * a + r01 * b
                J[1, j] = r01 * a + r11 * b
            fx = F * hx
            fy = F * hy
            if code == 0:
                code = 1
    if lam >= 0.0:
        code = 2
    return fx, fy, code


# --------------------------------------------------------------------------
# slip limits of a time-varying normal load
# --------------------------------------------------------------------------


@kernel
def normal_load_at(nl, omega, t):
    """``n(t) = Re sum_h nl[h] e^{i h omega t}`` [N] (``nl[0]`` the mean, real)."""
    n = nl[0].real
    for hh in range(1, nl.shape[0]):
        z = nl[hh]
        n += z.real * math.cos(hh * omega * t) - z.imag * math.sin(hh * omega * t)
    return n


@kernel
def interval_slip_limit(nl, mu, omega, t0, t1):
    """Slip limits and re-contact fraction of the interval ``[t0, t1]`` (see :func:`seg_sample`).

    Returns ``(F_end, F_mid, lam)``: ``mu n(t1)``, ``mu n`` at the midpoint of
    the contact part of the interval, and ``lam``.  Separated at ``t1``
    (``n(t1) <= 0``): ``(0, 0, -1)``.  Re-contact inside
    (``n(t0) <= 0 < n(t1)``): ``lam = n0 / (n0 - n1)`` (linear interpolation).
    """
    n1 = normal_load_at(nl, omega, t1)
    if n1 <= 0.0:
        return 0.0, 0.0, -1.0
    n0 = normal_load_at(nl, omega, t0)
    lam = -1.0
    tm = 0.5 * (t0 + t1)
    if n0 <= 0.0:
        lam = n0 / (n0 - n1)
        tm = t0 + (0.5 + 0.5 * lam) * (t1 - t0)
    nm = normal_load_at(nl, omega, tm)
    if nm <= 0.0:
        nm = n1
    return mu * n1, mu * nm, lam


@kernel
def slip_limits(nl, mu, S, Fs, Fm, Lam):
    """``Fs``, ``Fm``, ``Lam`` (S,) out for the AFT intervals ``[th_{j-1}, th_j]`` (``omega = 1``)."""
    d = 2.0 * math.pi / S
    for j in range(S):
        F, Fmid, lam = interval_slip_limit(nl, mu, 1.0, (j - 1) * d, j * d)
        Fs[j] = F
        Fm[j] = Fmid
        Lam[j] = lam
