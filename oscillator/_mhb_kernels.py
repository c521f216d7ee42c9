"""Numba kernels of the multi-harmonic balance (private).

Public, validated wrappers live in :mod:`oscillator.mhb`.  Kernels take plain
floats and arrays and write into ``out`` arrays.

Conventions: the contact force ``f`` is the force on the ground,
``f = k (u - w)``; the structure feels ``-f``.  ``F`` is the slip limit
``mu n`` [N] of a segment; ``F <= 0`` is separation (zero force).

Contents
--------
* Differentiated segment updates: :func:`seg_iso_d` (the exact isotropic
  update of ``contact._kernels.segment_iso``, same branches and formulas) and
  :func:`seg_aniso_d` (the backward-Euler return mapping of
  ``contact._kernels.segment_aniso``), each returning the new force and its
  2x4 Jacobian with respect to ``(f_x, f_y, du_x, du_y)``.
* The alternating frequency-time evaluation: :func:`aft_eval` synthesises the
  relative displacement of every contact at ``S`` samples of one period, runs
  the contact law to its periodic steady state (:func:`_steady`), and returns
  the Fourier coefficients of the force and their exact Jacobian with respect
  to the displacement coefficients (:func:`_final_pass`).
* The condensed residual and Jacobian of the harmonic balance
  (:func:`mhb_linear`, :func:`mhb_assemble`).
* A direct time integrator for several contacts with a general stiffness and
  a time-varying normal load (:func:`ti_run`), the arbiter of the tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contact._kernels import _return_map

# contact kinds (``kind`` arrays)
FREE = 0      # no contact force
STUCK = 1     # bonded: f = k u
ISO = 2       # friction, isotropic k (exact segment update)
ANISO = 3     # friction, general SPD k (backward-Euler return mapping)

_RTOL = 4e-14  # round-off tolerance of the slip circle (as contact._kernels)


# --------------------------------------------------------------------------
# differentiated segment updates
# --------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def seg_iso_d(fx, fy, dux, duy, k, F, J):
    """Exact isotropic segment update and its Jacobian.

    Same branches and closed form as ``contact._kernels.segment_iso`` (radial
    return if ``|f| > F``, stick if the trial force stays in the disk, else the
    crossing point and the Moebius form of ``tan(psi/2) = tan(psi_0/2) e^{-sigma}``).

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
        for i in range(2):
            for j in range(4):
                J[i, j] = 0.0
        return 0.0, 0.0, 2
    iF = 1.0 / F
    gx = fx * iF
    gy = fy * iF
    r00 = 1.0
    r01 = 0.0
    r11 = 1.0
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
            if c < 0.0:
                c = 0.0
            sD = math.sqrt(p * p + c)
            if p > 0.0:
                s = c / (p + sD)
            else:
                s = sD - p
            if s >= L:
                stick = True
            sigma = L - s
    if stick:
        J[0, 0] = r00
        J[0, 1] = r01
        J[1, 0] = r01
        J[1, 1] = r11
        J[0, 2] = k
        J[0, 3] = 0.0
        J[1, 2] = 0.0
        J[1, 3] = k
        return F * tx, F * ty, code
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
    return F * g1x, F * g1y, 1


@njit(cache=True, inline="always", error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def seg_aniso_d(fx, fy, dux, duy, kxx, kxy, kyy, c, s, k1, k2, F, J):
    """Backward-Euler segment update (``contact._kernels.segment_aniso``) and its Jacobian.

    ``K = [[kxx, kxy], [kxy, kyy]]`` with eigen-decomposition ``(c, s, k1, k2)``.
    The trial force ``f + K du`` is kept if it lies in the disk ``|f| <= F``,
    else mapped back by ``f1 + gamma K f1 = f_trial``, ``|f1| = F``; its
    derivative follows from the implicit function theorem (:func:`_rm_jac`).
    ``J`` (2, 4) out; returns ``(fx1, fy1, code)`` as :func:`seg_iso_d`.
    """
    if F <= 0.0:
        for i in range(2):
            for j in range(4):
                J[i, j] = 0.0
        return 0.0, 0.0, 2
    iF = 1.0 / F
    gx = fx * iF
    gy = fy * iF
    r00 = 1.0
    r01 = 0.0
    r10 = 0.0
    r11 = 1.0
    code = 0
    if gx * gx + gy * gy > 1.0 + _RTOL:
        nx, ny, g = _return_map(gx, gy, c, s, k1, k2, 1.0)
        r00, r01, r10, r11 = _rm_jac(nx, ny, g, c, s, k1, k2)
        gx = nx
        gy = ny
        code = 1
    kx = kxx * dux + kxy * duy
    ky = kxy * dux + kyy * duy
    tx = gx + kx * iF
    ty = gy + ky * iF
    if (dux == 0.0 and duy == 0.0) or tx * tx + ty * ty <= 1.0:
        J[0, 0] = r00
        J[0, 1] = r01
        J[1, 0] = r10
        J[1, 1] = r11
        J[0, 2] = kxx
        J[0, 3] = kxy
        J[1, 2] = kxy
        J[1, 3] = kyy
        return F * gx + kx, F * gy + ky, code
    nx, ny, g = _return_map(tx, ty, c, s, k1, k2, 1.0)
    d00, d01, d10, d11 = _rm_jac(nx, ny, g, c, s, k1, k2)
    J[0, 0] = d00 * r00 + d01 * r10
    J[0, 1] = d00 * r01 + d01 * r11
    J[1, 0] = d10 * r00 + d11 * r10
    J[1, 1] = d10 * r01 + d11 * r11
    J[0, 2] = d00 * kxx + d01 * kxy
    J[0, 3] = d00 * kxy + d01 * kyy
    J[1, 2] = d10 * kxx + d11 * kxy
    J[1, 3] = d10 * kxy + d11 * kyy
    return F * nx, F * ny, 1


@njit(cache=True, error_model="numpy")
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
    J[0, 0] = a00
    J[0, 1] = a01
    J[1, 0] = a10
    J[1, 1] = a11
    J[0, 2] = b00
    J[0, 3] = b01
    J[1, 2] = b10
    J[1, 3] = b11
    return fx, fy, code


@njit(cache=True, error_model="numpy")
def seg_value(kind, kp, substeps, fx, fy, dux, duy, F):
    """Value-only version of :func:`seg_d` (the contact library's kernels)."""
    J = np.empty((2, 4))
    Jt = np.empty((2, 4))
    fx, fy, code = seg_d(kind, kp, substeps, fx, fy, dux, duy, F, J, Jt)
    return fx, fy, code


@njit(cache=True, error_model="numpy")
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
        for i in range(2):
            for j in range(4):
                J[i, j] = 0.0
        return 0.0, 0.0, 2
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
# alternating frequency-time: periodic steady state of one contact
# --------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _cycle(kind, kp, substeps, ux, uy, Fs, Fm, Lam, sx, sy, D, T, want_d, Phi, Dn, J, Jt):
    """One period from the force ``s`` before sample 0 (= the force at sample S-1).

    Segment ``j`` runs from ``u[j-1]`` to ``u[j]`` (``u[-1] = u[S-1]``) with
    slip limit ``Fs[j]``.  ``Phi`` (2, 2) out: ``d s_end / d s``.  With
    ``want_d``, ``Dn`` (2, 2M) out is ``d s_end / d p`` for ``d s / d p = D``
    (``p`` the displacement coefficients, ``du_j / dp = T[j] - T[j-1]``).
    Returns ``(sx_end, sy_end, n_slip, n_sep)``.
    """
    S = ux.shape[0]
    M = T.shape[1]
    p00 = 1.0
    p01 = 0.0
    p10 = 0.0
    p11 = 1.0
    if want_d:
        for a in range(2):
            for q in range(2 * M):
                Dn[a, q] = D[a, q]
    nsl = 0
    nsep = 0
    fx = sx
    fy = sy
    for j in range(S):
        jm = j - 1 if j > 0 else S - 1
        fx, fy, code = seg_sample(kind, kp, substeps, fx, fy, ux[j] - ux[jm], uy[j] - uy[jm], Fs[j],
                                  Fm[j], Lam[j], J, Jt)
        if code == 1:
            nsl += 1
        elif code == 2:
            nsep += 1
        n00 = J[0, 0] * p00 + J[0, 1] * p10
        n01 = J[0, 0] * p01 + J[0, 1] * p11
        n10 = J[1, 0] * p00 + J[1, 1] * p10
        n11 = J[1, 0] * p01 + J[1, 1] * p11
        p00, p01, p10, p11 = n00, n01, n10, n11
        if want_d:
            for q in range(M):
                dt = T[j, q] - T[jm, q]
                dx0 = Dn[0, q]
                dy0 = Dn[1, q]
                dx1 = Dn[0, M + q]
                dy1 = Dn[1, M + q]
                Dn[0, q] = J[0, 0] * dx0 + J[0, 1] * dy0 + J[0, 2] * dt
                Dn[1, q] = J[1, 0] * dx0 + J[1, 1] * dy0 + J[1, 2] * dt
                Dn[0, M + q] = J[0, 0] * dx1 + J[0, 1] * dy1 + J[0, 3] * dt
                Dn[1, M + q] = J[1, 0] * dx1 + J[1, 1] * dy1 + J[1, 3] * dt
    Phi[0, 0] = p00
    Phi[0, 1] = p01
    Phi[1, 0] = p10
    Phi[1, 1] = p11
    return fx, fy, nsl, nsep


@njit(cache=True, error_model="numpy")
def _steady(kind, kp, substeps, ux, uy, Fs, Fm, Lam, T, U0x, U0y, tol, max_cycles, D, info):
    """Periodic steady state of the contact for the periodic input ``u``.

    Start (the documented convention): the mean-free state, ``s0 = K (u[S-1] - u_mean)``
    (radially returned / return-mapped onto the disk by the first segment if
    outside).  Plain cycles follow; a cycle without any slip is periodic
    (stick is exact and linear), a cycle whose end state repeats its start to
    ``tol * max F`` is the periodic slip state.  From the third cycle on,
    while slipping, Newton's method on the fixed point ``s = P(s)`` with the
    chained Jacobian ``Phi = dP/ds`` accelerates the (geometric) convergence;
    a Newton step that does not halve the residual is replaced by the plain
    cycle.

    ``D`` (2, 2M) out: ``ds/dp`` of the returned start state along the plain
    transient (used when the final cycle sticks).  ``info`` (5,) out:
    ``[cycles, converged, slipping, residual, newton_steps]``.
    Returns ``(sx, sy)``: the force before sample 0 in the periodic state.
    """
    S = ux.shape[0]
    M = T.shape[1]
    kxx = kp[1]
    kxy = kp[2]
    kyy = kp[3]
    # mean-free start and its derivative
    dx = ux[S - 1] - U0x
    dy = uy[S - 1] - U0y
    sx = kxx * dx + kxy * dy
    sy = kxy * dx + kyy * dy
    for q in range(2 * M):
        D[0, q] = 0.0
        D[1, q] = 0.0
    for q in range(M):
        w = T[S - 1, q] - (1.0 if q == 0 else 0.0)
        D[0, q] = kxx * w
        D[1, q] = kxy * w
        D[0, M + q] = kxy * w
        D[1, M + q] = kyy * w
    Fmax = 0.0
    for j in range(S):
        if Fs[j] > Fmax:
            Fmax = Fs[j]
    Phi = np.empty((2, 2))
    Dn = np.empty((2, 2 * M))
    J = np.empty((2, 4))
    Jt = np.empty((2, 4))
    cyc = 0
    conv = 0.0
    slipping = 0.0
    res = math.inf
    nnewton = 0
    plain = True  # D follows the plain transient
    px = sx
    py = sy
    last_res = math.inf
    last_newton = False
    hold = 0  # cycles without Newton after a rejected Newton step
    while cyc < max_cycles:
        ex, ey, nsl, nsep = _cycle(kind, kp, substeps, ux, uy, Fs, Fm, Lam, sx, sy, D, T, plain, Phi, Dn, J, Jt)
        cyc += 1
        if nsl == 0 and nsep == 0:
            # stick throughout: s is periodic
            conv = 1.0
            slipping = 0.0
            res = 0.0
            break
        res = math.hypot(ex - sx, ey - sy) / Fmax
        if res <= tol:
            conv = 1.0
            slipping = 1.0
            sx = ex
            sy = ey
            if plain:
                for a in range(2):
                    for q in range(2 * M):
                        D[a, q] = Dn[a, q]
            break
        if last_newton and res > 0.5 * last_res:
            # the Newton step did not pay: continue from the plain iterate
            sx = px
            sy = py
            last_newton = False
            hold = 3
            continue
        last_newton = False
        if plain:
            for a in range(2):
                for q in range(2 * M):
                    D[a, q] = Dn[a, q]
        px = ex
        py = ey
        last_res = res
        if hold > 0:
            hold -= 1
        elif cyc >= 2:
            # Newton on s - P(s) = 0: (I - Phi) ds = P(s) - s
            a00 = 1.0 - Phi[0, 0]
            a01 = -Phi[0, 1]
            a10 = -Phi[1, 0]
            a11 = 1.0 - Phi[1, 1]
            det = a00 * a11 - a01 * a10
            rx = ex - sx
            ry = ey - sy
            if abs(det) > 1e-14:
                sx = sx + (a11 * rx - a01 * ry) / det
                sy = sy + (-a10 * rx + a00 * ry) / det
                nnewton += 1
                plain = False
                last_newton = True
                continue
        sx = ex
        sy = ey
    info[0] = cyc
    info[1] = conv
    info[2] = slipping
    info[3] = res
    info[4] = nnewton
    return sx, sy


@njit(cache=True, error_model="numpy")
def _final_pass(kind, kp, substeps, ux, uy, Fs, Fm, Lam, T, W, sx, sy, D0, implicit, fhat, dF, fout, stats):
    """The periodic cycle from ``s`` with the Fourier projection and its Jacobian.

    ``fhat`` (2, M) out: ``fhat[a, m] = sum_j W[j, m] f_j[a]``.
    ``dF`` (2M, 2M) out: ``d fhat / d p`` (rows ``a*M + m``, columns
    ``b*M + m'`` for the coefficient ``m'`` of coordinate ``b``).

    ``implicit`` (the cycle slips): the start state is the fixed point of the
    period map, ``ds/dp = (I - Phi)^{-1} dP/dp`` (implicit function theorem),
    which is added to the explicit chain through the samples; otherwise
    ``ds/dp = D0``.  ``fout`` (S, 2) out; ``stats`` (3,) out:
    ``[n_slip, n_sep, end-start mismatch]``.
    """
    S = ux.shape[0]
    M = T.shape[1]
    M2 = 2 * M
    Dc = np.empty((2, M2))
    J = np.empty((2, 4))
    Jt = np.empty((2, 4))
    G2 = np.zeros((M2, 2))
    for a in range(2):
        for q in range(M2):
            Dc[a, q] = 0.0 if implicit else D0[a, q]
    for i in range(M2):
        for q in range(M2):
            dF[i, q] = 0.0
    for a in range(2):
        for m in range(M):
            fhat[a, m] = 0.0
    p00 = 1.0
    p01 = 0.0
    p10 = 0.0
    p11 = 1.0
    fx = sx
    fy = sy
    nsl = 0
    nsep = 0
    for j in range(S):
        jm = j - 1 if j > 0 else S - 1
        fx, fy, code = seg_sample(kind, kp, substeps, fx, fy, ux[j] - ux[jm], uy[j] - uy[jm], Fs[j],
                                  Fm[j], Lam[j], J, Jt)
        if code == 1:
            nsl += 1
        elif code == 2:
            nsep += 1
        fout[j, 0] = fx
        fout[j, 1] = fy
        for q in range(M):
            dt = T[j, q] - T[jm, q]
            dx0 = Dc[0, q]
            dy0 = Dc[1, q]
            dx1 = Dc[0, M + q]
            dy1 = Dc[1, M + q]
            Dc[0, q] = J[0, 0] * dx0 + J[0, 1] * dy0 + J[0, 2] * dt
            Dc[1, q] = J[1, 0] * dx0 + J[1, 1] * dy0 + J[1, 2] * dt
            Dc[0, M + q] = J[0, 0] * dx1 + J[0, 1] * dy1 + J[0, 3] * dt
            Dc[1, M + q] = J[1, 0] * dx1 + J[1, 1] * dy1 + J[1, 3] * dt
        n00 = J[0, 0] * p00 + J[0, 1] * p10
        n01 = J[0, 0] * p01 + J[0, 1] * p11
        n10 = J[1, 0] * p00 + J[1, 1] * p10
        n11 = J[1, 0] * p01 + J[1, 1] * p11
        p00, p01, p10, p11 = n00, n01, n10, n11
        for m in range(M):
            w = W[j, m]
            fhat[0, m] += w * fx
            fhat[1, m] += w * fy
            r0 = dF[m]
            r1 = dF[M + m]
            for q in range(M2):
                r0[q] += w * Dc[0, q]
                r1[q] += w * Dc[1, q]
            if implicit:
                G2[m, 0] += w * p00
                G2[m, 1] += w * p01
                G2[M + m, 0] += w * p10
                G2[M + m, 1] += w * p11
    stats[0] = nsl
    stats[1] = nsep
    stats[2] = math.hypot(fx - sx, fy - sy)
    if implicit:
        a00 = 1.0 - p00
        a01 = -p01
        a10 = -p10
        a11 = 1.0 - p11
        det = a00 * a11 - a01 * a10
        if det != 0.0:
            X = np.empty((2, M2))
            for q in range(M2):
                bx = Dc[0, q]
                by = Dc[1, q]
                X[0, q] = (a11 * bx - a01 * by) / det
                X[1, q] = (-a10 * bx + a00 * by) / det
            for i in range(M2):
                g0 = G2[i, 0]
                g1 = G2[i, 1]
                for q in range(M2):
                    dF[i, q] += g0 * X[0, q] + g1 * X[1, q]


@njit(cache=True, error_model="numpy")
def aft_eval(U, T, W, Fs, Fm, Lam, kind, kpar, substeps, tol, max_cycles, want_jac, fhat, dF, fout, info):
    """Alternating frequency-time evaluation of every contact.

    Parameters
    ----------
    U : (C, 2, M)
        Real displacement coefficients of each contact and coordinate,
        ``[U_0, Re U_1, Im U_1, ..., Re U_H, Im U_H]`` with
        ``u(theta) = U_0 + sum_h Re(U_h e^{i h theta})`` [m].
    T : (S, M)
        Synthesis matrix ``[1, cos th, -sin th, cos 2th, ...]`` at
        ``th_j = 2 pi j / S``.
    W : (S, M)
        Projection weights (``T / S``, harmonics ``h >= 1`` doubled).
    Fs : (C, S)
        Slip limit on the segment ending at sample ``j`` [N] (``<= 0``:
        separated at sample ``j``).
    Fm : (C, S)
        Slip limit at the segment's midpoint [N].
    Lam : (C, S)
        Re-contact fraction of that segment (``< 0``: none), see
        :func:`seg_sample`.
    kind : (C,) int
        FREE, STUCK, ISO or ANISO.
    kpar : (C, 8)
        ``(k, kxx, kxy, kyy, c, s, k1, k2)``.
    substeps : (C,) int
        Return-mapping substeps per sample interval (ANISO).
    tol, max_cycles
        Periodicity tolerance (relative to ``max F``) and cycle limit.
    want_jac : bool
    fhat : (C, 2, M) out
        Force coefficients (same layout as ``U``) [N].
    dF : (C, 2M, 2M) out
        ``d fhat / d U`` per contact [N/m].
    fout : (C, S, 2) out
        Force samples of the periodic cycle [N].
    info : (C, 8) out
        ``[cycles, converged, slipping, residual, newton, n_slip, n_sep, mismatch]``.
    """
    C = U.shape[0]
    S = T.shape[0]
    M = T.shape[1]
    ux = np.empty(S)
    uy = np.empty(S)
    D = np.empty((2, 2 * M))
    inf5 = np.empty(5)
    st = np.empty(3)
    for c in range(C):
        kd = kind[c]
        kp = kpar[c]
        for i in range(8):
            info[c, i] = 0.0
        if kd == FREE or kd == STUCK:
            kxx = kp[1] if kd == STUCK else 0.0
            kxy = kp[2] if kd == STUCK else 0.0
            kyy = kp[3] if kd == STUCK else 0.0
            for m in range(M):
                fhat[c, 0, m] = kxx * U[c, 0, m] + kxy * U[c, 1, m]
                fhat[c, 1, m] = kxy * U[c, 0, m] + kyy * U[c, 1, m]
            for i in range(2 * M):
                for q in range(2 * M):
                    dF[c, i, q] = 0.0
            for m in range(M):
                dF[c, m, m] = kxx
                dF[c, m, M + m] = kxy
                dF[c, M + m, m] = kxy
                dF[c, M + m, M + m] = kyy
            for j in range(S):
                x = 0.0
                y = 0.0
                for m in range(M):
                    x += T[j, m] * U[c, 0, m]
                    y += T[j, m] * U[c, 1, m]
                fout[c, j, 0] = kxx * x + kxy * y
                fout[c, j, 1] = kxy * x + kyy * y
            info[c, 1] = 1.0
            continue
        for j in range(S):
            x = 0.0
            y = 0.0
            for m in range(M):
                x += T[j, m] * U[c, 0, m]
                y += T[j, m] * U[c, 1, m]
            ux[j] = x
            uy[j] = y
        sub = substeps[c]
        Fc = Fs[c]
        Lc = Lam[c]
        Fmc = Fm[c]
        sx, sy = _steady(kd, kp, sub, ux, uy, Fc, Fmc, Lc, T, U[c, 0, 0], U[c, 1, 0], tol, max_cycles, D, inf5)
        implicit = inf5[2] > 0.5
        _final_pass(kd, kp, sub, ux, uy, Fc, Fmc, Lc, T, W, sx, sy, D, implicit, fhat[c], dF[c], fout[c], st)
        for i in range(5):
            info[c, i] = inf5[i]
        info[c, 5] = st[0]
        info[c, 6] = st[1]
        info[c, 7] = st[2]


# --------------------------------------------------------------------------
# condensed harmonic balance
# --------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def mhb_linear(omega, H, mass, wr, zeta, Phi, qre, qim, G, dG, ul, dul):
    """Condensed linear terms at ``omega`` [rad/s] for harmonics ``0..H``.

    ``D_h = m_r (w_r^2 - h^2 omega^2 + 2 i zeta_r w_r h omega)``;
    ``G_h = Phi^T diag(1/D_h) Phi`` (P x P, ``P = 2C`` contact coordinates,
    ``Phi`` (N, P)), ``ul_1 = Phi^T diag(1/D_1) Q`` (the excitation is on
    the fundamental only) and their ``omega`` derivatives.
    ``G, dG`` complex (H+1, P, P) out; ``ul, dul`` complex (P,) out.
    """
    N = mass.shape[0]
    P = Phi.shape[1]
    for h in range(H + 1):
        for i in range(P):
            for j in range(P):
                G[h, i, j] = 0.0
                dG[h, i, j] = 0.0
    for i in range(P):
        ul[i] = 0.0
        dul[i] = 0.0
    for r in range(N):
        for h in range(H + 1):
            den = mass[r] * complex(wr[r] * wr[r] - h * h * omega * omega, 2.0 * zeta[r] * wr[r] * h * omega)
            Hr = 1.0 / den
            dH = -Hr * Hr * mass[r] * complex(-2.0 * h * h * omega, 2.0 * zeta[r] * wr[r] * h)
            for i in range(P):
                pi = Phi[r, i]
                if pi == 0.0:
                    continue
                for j in range(P):
                    pj = Phi[r, j]
                    G[h, i, j] += pi * pj * Hr
                    dG[h, i, j] += pi * pj * dH
            if h == 1:
                Q = complex(qre[r], qim[r])
                for i in range(P):
                    ul[i] += Phi[r, i] * Hr * Q
                    dul[i] += Phi[r, i] * dH * Q
    return 0


@njit(cache=True, error_model="numpy")
def mhb_assemble(x, us, H, G, dG, ul, dul, fhat, dF, R, Jm):
    """Residual and Jacobian of the condensed multi-harmonic balance.

    Unknowns ``x`` (n + 1,), ``n = P (2H + 1)``, ``P = 2C``: ``x[p*M + m] =
    us[p] * U[p, m]`` (contact coordinate ``p = 2c + a``, coefficient ``m`` as
    in :func:`aft_eval`), ``x[n]`` the frequency (its column is ``d/d omega``).
    Harmonic ``h`` of the residual, ``U_h - ul_h + G_h F_h`` (complex; real
    for ``h = 0``), scaled by ``us`` like the unknowns.  ``fhat`` (P, M),
    ``dF`` (C, 2M, 2M) from :func:`aft_eval`.  ``R`` (n,), ``Jm`` (n, n+1) out.
    """
    P = us.shape[0]
    M = 2 * H + 1
    n = P * M
    for i in range(n):
        R[i] = 0.0
        for j in range(n + 1):
            Jm[i, j] = 0.0
    for p in range(P):
        sp = us[p]
        for h in range(H + 1):
            if h == 0:
                # real: U_0 + Re(G_0) F_0
                i0 = p * M
                acc = x[i0]
                dacc = 0.0
                for e in range(P):
                    g = G[0, p, e].real
                    acc += sp * g * fhat[e, 0]
                    dacc += sp * dG[0, p, e].real * fhat[e, 0]
                R[i0] = acc
                Jm[i0, n] = dacc
                Jm[i0, i0] += 1.0
                for e in range(P):
                    g = sp * G[0, p, e].real
                    if g == 0.0:
                        continue
                    c = e // 2
                    a = e % 2
                    rowF = dF[c, a * M + 0]
                    for b in range(2):
                        e2 = 2 * c + b
                        ise = 1.0 / us[e2]
                        for q in range(M):
                            Jm[i0, e2 * M + q] += g * rowF[b * M + q] * ise
                continue
            ir = p * M + 2 * h - 1
            ii = ir + 1
            re = x[ir]
            im = x[ii]
            if h == 1:
                re -= sp * ul[p].real
                im -= sp * ul[p].imag
                Jm[ir, n] -= sp * dul[p].real
                Jm[ii, n] -= sp * dul[p].imag
            for e in range(P):
                g = G[h, p, e]
                dg = dG[h, p, e]
                fr = fhat[e, 2 * h - 1]
                fi = fhat[e, 2 * h]
                re += sp * (g.real * fr - g.imag * fi)
                im += sp * (g.real * fi + g.imag * fr)
                Jm[ir, n] += sp * (dg.real * fr - dg.imag * fi)
                Jm[ii, n] += sp * (dg.real * fi + dg.imag * fr)
            R[ir] = re
            R[ii] = im
            Jm[ir, ir] += 1.0
            Jm[ii, ii] += 1.0
            for e in range(P):
                g = G[h, p, e]
                gr = sp * g.real
                gi = sp * g.imag
                if gr == 0.0 and gi == 0.0:
                    continue
                c = e // 2
                a = e % 2
                rowr = dF[c, a * M + 2 * h - 1]
                rowi = dF[c, a * M + 2 * h]
                for b in range(2):
                    e2 = 2 * c + b
                    ise = 1.0 / us[e2]
                    for q in range(M):
                        col = e2 * M + q
                        dr = rowr[b * M + q] * ise
                        di = rowi[b * M + q] * ise
                        Jm[ir, col] += gr * dr - gi * di
                        Jm[ii, col] += gr * di + gi * dr
    return 0


# --------------------------------------------------------------------------
# direct time integration: several contacts, general k, time-varying load
# --------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _nload(nl, omega, t):
    n = nl[0].real
    for hh in range(1, nl.shape[0]):
        z = nl[hh]
        n += z.real * math.cos(hh * omega * t) - z.imag * math.sin(hh * omega * t)
    return n


@njit(cache=True, error_model="numpy")
def _slip_limit(nl, mu, omega, t0, t1):
    """Slip limits and re-contact fraction of the interval ``[t0, t1]`` (see :func:`seg_sample`).

    Returns ``(F_end, F_mid, lam)``: ``mu n(t1)``, ``mu n`` at the midpoint of
    the contact part of the interval, and ``lam``.  Separated at ``t1``
    (``n(t1) <= 0``): ``(0, 0, -1)``.  Re-contact inside
    (``n(t0) <= 0 < n(t1)``): ``lam = n0 / (n0 - n1)`` (linear interpolation).
    """
    n1 = _nload(nl, omega, t1)
    if n1 <= 0.0:
        return 0.0, 0.0, -1.0
    n0 = _nload(nl, omega, t0)
    lam = -1.0
    tm = 0.5 * (t0 + t1)
    if n0 <= 0.0:
        lam = n0 / (n0 - n1)
        tm = t0 + (0.5 + 0.5 * lam) * (t1 - t0)
    nm = _nload(nl, omega, tm)
    if nm <= 0.0:
        nm = n1
    return mu * n1, mu * nm, lam


@njit(cache=True, error_model="numpy")
def slip_limits(nl, mu, S, Fs, Fm, Lam):
    """``Fs``, ``Fm``, ``Lam`` (S,) out for the AFT intervals ``[th_{j-1}, th_j]`` (``omega = 1``)."""
    d = 2.0 * math.pi / S
    for j in range(S):
        F, Fmid, lam = _slip_limit(nl, mu, 1.0, (j - 1) * d, j * d)
        Fs[j] = F
        Fm[j] = Fmid
        Lam[j] = lam


@njit(cache=True, error_model="numpy")
def ti_run(coef_a, coef_b, coef_c, Phi, qc, qs, omega, h, kind, kpar, substeps, mu,
           nload, nper, min_periods, max_periods, tol, state, traj_q, traj_f, stats, hist):
    """Central-difference integration with several contacts (the tests' arbiter).

    Modal recursion as ``oscillator._kernels.timeint_run`` (second order in
    ``h``)::

        q[n+1] = A_r q[n] - B_r q[n-1] + C_r (Re(Q_r e^{i w t_n}) - sum_c phi_cr . f_c[n])

    The force of contact ``c`` at node ``n`` is the contact update over the
    straight displacement segment ``u_c[n-1] -> u_c[n]`` (:func:`seg_d`:
    exact for isotropic ``k``, ``substeps`` backward-Euler return mappings
    otherwise) with the slip limit ``mu_c max(n_c(t_n), 0)`` at the segment's
    end, zero force when ``n_c(t_n) <= 0`` and the
    re-contact located inside the step (:func:`seg_sample`,
    :func:`_slip_limit`); ``n_c(t) = Re sum_h N_ch e^{i h w t}``.

    Parameters
    ----------
    Phi : (N, 2C)
        Mode shapes at the contact coordinates.
    qc, qs : (N,)
        ``Re Q``, ``Im Q`` (the excitation is ``Re(Q e^{i w t})``).
    kind, kpar, substeps : per contact, as :func:`aft_eval`.
    mu : (C,)
    nload : (C, Hn + 1) complex
        Normal-load harmonics ``N_ch`` [N] (``N_c0`` real, the mean).
    state : (2N + 4C,) in/out
        ``[q, q_prev, (fx, fy, ux_prev, uy_prev) per contact]``.
    traj_q : (nper, N) out; traj_f : (nper, C, 2) out (last period).
    stats : (4,) out: ``[periods, residual, converged, estimate]``.
    hist : (max_periods,) out.
    """
    N = coef_a.shape[0]
    C = kind.shape[0]
    Hn = nload.shape[1] - 1
    q = np.empty(N)
    qp = np.empty(N)
    qn = np.empty(N)
    s0 = np.empty(2 * N + 2 * C)
    fx = np.empty(C)
    fy = np.empty(C)
    uxp = np.empty(C)
    uyp = np.empty(C)
    Fsc = np.empty(C)
    J = np.empty((2, 4))
    Jt = np.empty((2, 4))
    for r in range(N):
        q[r] = state[r]
        qp[r] = state[N + r]
    for c in range(C):
        o = 2 * N + 4 * c
        fx[c] = state[o]
        fy[c] = state[o + 1]
        uxp[c] = state[o + 2]
        uyp[c] = state[o + 3]
        mx = 0.0
        for hh in range(Hn + 1):
            mx += abs(nload[c, hh])
        Fsc[c] = mu[c] * mx if mu[c] * mx > 0.0 else 1.0
    p = 0
    r_prev = -1.0
    res = math.inf
    est = math.inf
    conv = 0.0
    while p < max_periods:
        for r in range(N):
            s0[r] = q[r]
            s0[N + r] = qp[r]
        for c in range(C):
            s0[2 * N + 2 * c] = fx[c]
            s0[2 * N + 2 * c + 1] = fy[c]
        qmax = 0.0
        for j in range(nper):
            t = j * h
            for c in range(C):
                ux = 0.0
                uy = 0.0
                for r in range(N):
                    ux += Phi[r, 2 * c] * q[r]
                    uy += Phi[r, 2 * c + 1] * q[r]
                kd = kind[c]
                if kd == FREE:
                    fx[c] = 0.0
                    fy[c] = 0.0
                elif kd == STUCK:
                    kp = kpar[c]
                    fx[c] = kp[1] * ux + kp[2] * uy
                    fy[c] = kp[2] * ux + kp[3] * uy
                else:
                    F, Fmid, lam = _slip_limit(nload[c], mu[c], omega, t - h, t)
                    a, b, code = seg_sample(kd, kpar[c], substeps[c], fx[c], fy[c], ux - uxp[c],
                                            uy - uyp[c], F, Fmid, lam, J, Jt)
                    fx[c] = a
                    fy[c] = b
                uxp[c] = ux
                uyp[c] = uy
                traj_f[j, c, 0] = fx[c]
                traj_f[j, c, 1] = fy[c]
            cw = math.cos(omega * t)
            sw = math.sin(omega * t)
            for r in range(N):
                qr = q[r]
                traj_q[j, r] = qr
                g = qc[r] * cw - qs[r] * sw
                for c in range(C):
                    g -= Phi[r, 2 * c] * fx[c] + Phi[r, 2 * c + 1] * fy[c]
                qn[r] = coef_a[r] * qr - coef_b[r] * qp[r] + coef_c[r] * g
                a = abs(qr)
                if a > qmax:
                    qmax = a
            for r in range(N):
                qp[r] = q[r]
                q[r] = qn[r]
        p += 1
        qscale = qmax if qmax > 0.0 else 1.0
        d = 0.0
        for r in range(N):
            d1 = abs(q[r] - s0[r]) / qscale
            d2 = abs(qp[r] - s0[N + r]) / qscale
            if d1 > d:
                d = d1
            if d2 > d:
                d = d2
        for c in range(C):
            if kind[c] >= ISO:
                d1 = abs(fx[c] - s0[2 * N + 2 * c]) / Fsc[c]
                d2 = abs(fy[c] - s0[2 * N + 2 * c + 1]) / Fsc[c]
                if d1 > d:
                    d = d1
                if d2 > d:
                    d = d2
        res = d
        hist[p - 1] = d
        if r_prev > 0.0:
            rho = res / r_prev
            est = res * rho / (1.0 - rho) if rho < 1.0 else res
        else:
            est = math.inf if res > 0.0 else 0.0
        r_prev = res
        if p >= min_periods and res < tol and est < tol:
            conv = 1.0
            break
    for r in range(N):
        state[r] = q[r]
        state[N + r] = qp[r]
    for c in range(C):
        o = 2 * N + 4 * c
        state[o] = fx[c]
        state[o + 1] = fy[c]
        state[o + 2] = uxp[c]
        state[o + 3] = uyp[c]
    stats[0] = p
    stats[1] = res
    stats[2] = conv
    stats[3] = est
