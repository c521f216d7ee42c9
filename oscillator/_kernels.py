"""Numba kernels of the oscillator package (private).

Public, validated wrappers live in :mod:`oscillator.timeint`,
:mod:`oscillator.ellipse`, :mod:`oscillator.describing` and
:mod:`oscillator.harmonic_balance`.  Kernels take plain floats and arrays and
write into ``out`` arrays.

Conventions: the contact force ``f`` is the force on the ground,
``f = k (u - w)``; the structure feels ``-f``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contact._kernels import segment_aniso, segment_iso

# --------------------------------------------------------------------------
# Direct time integration
# --------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def timeint_run(coef_a, coef_b, coef_c, cdamp_h, phx, phy, qc, qs, cw, sw,
                iso, k, kxx, kxy, kyy, ec, es, k1, k2, F,
                nper, min_periods, max_periods, tol,
                state, traj_q, traj_f, stats, hist):
    """Central-difference integration of the modal equations with the exact contact.

    Modal recursion (second order in the step ``h``), for each mode ``r``::

        q[n+1] = A_r q[n] - B_r q[n-1] + C_r g_r[n]
        g_r[n] = qc_r cos(w t_n) - qs_r sin(w t_n) - (phx_r fx[n] + phy_r fy[n])

    with ``A = (2 - w_r^2 h^2)/(1 + z_r w_r h)``, ``B = (1 - z_r w_r h)/(1 + z_r w_r h)``,
    ``C = h^2 / (m_r (1 + z_r w_r h))`` (``coef_a/b/c``).  The contact force at
    node ``n`` is the exact update of the contact over the straight
    displacement segment ``u[n-1] -> u[n]`` (``segment_iso``; ``segment_aniso``
    for an anisotropic ``k``).

    Parameters
    ----------
    coef_a, coef_b, coef_c, cdamp_h, phx, phy, qc, qs : (N,) float
        Recursion coefficients, ``c_r / h`` (modal damping over the step, for
        the energy balance), mode shapes, excitation ``Q cos(alpha)`` and
        ``Q sin(alpha)``.
    cw, sw : float
        ``cos(w h)``, ``sin(w h)``; the excitation phasor is rotated each step
        and reset to ``(1, 0)`` at each period start (``nper`` steps = 1 period).
    iso : bool; k : isotropic stiffness; kxx, kxy, kyy, ec, es, k1, k2 : the
        anisotropic stiffness and its eigen-decomposition; F : slip limit
        (``inf`` = stuck, ``0`` = no contact).
    nper, min_periods, max_periods : int
    tol : float
        Periodicity tolerance.  ``r_p`` is the Poincare residual of period
        ``p`` (largest change over one period of the nodal state, modal parts
        over the largest modal amplitude, force over ``F``) and
        ``rho = r_p / r_{p-1}``; stop when ``r_p < tol`` and the estimated
        remaining distance to the periodic state ``r_p rho / (1 - rho)`` is
        below ``tol`` too (``rho >= 1`` is round-off level: accepted).
    state : (2N + 4,) in/out
        ``[q (N), q_prev (N), fx, fy, ux_prev, uy_prev]``: ``q`` at a period
        start, ``q_prev`` one step earlier, and the contact force and
        displacement at that earlier node.
    traj_q : (nper, N) out
        Modal displacements at the nodes of the last period.
    traj_f : (nper, 3) out
        ``(fx, fy, cumulative slip)`` at the nodes of the last period.
    stats : (8,) out
        ``[periods, residual, rho, energy_friction, converged, work_in,
        energy_damping, estimate]`` (energies over the last period [J]).
    hist : (max_periods,) out
        Poincare residual of each period.
    """
    n = coef_a.shape[0]
    q = np.empty(n)
    qp = np.empty(n)
    qn = np.empty(n)
    s0 = np.empty(2 * n + 2)
    for r in range(n):
        q[r] = state[r]
        qp[r] = state[n + r]
    fx = state[2 * n]
    fy = state[2 * n + 1]
    uxp = state[2 * n + 2]
    uyp = state[2 * n + 3]
    r_prev = -1.0
    rho = math.nan
    res = math.inf
    est = math.inf
    conv = 0.0
    p = 0
    slip = 0.0
    w_in = 0.0
    e_damp = 0.0
    fscale = F if (F > 0.0 and F < math.inf) else 1.0
    while p < max_periods:
        for r in range(n):
            s0[r] = q[r]
            s0[n + r] = qp[r]
        s0[2 * n] = fx
        s0[2 * n + 1] = fy
        c = 1.0
        s = 0.0
        slip = 0.0
        w_in = 0.0
        e_damp = 0.0
        qmax = 0.0
        for j in range(nper):
            ux = 0.0
            uy = 0.0
            for r in range(n):
                ux += phx[r] * q[r]
                uy += phy[r] * q[r]
            if iso:
                fx, fy, sl = segment_iso(fx, fy, ux - uxp, uy - uyp, k, F)
            else:
                fx, fy, sl = segment_aniso(fx, fy, ux - uxp, uy - uyp, kxx, kxy, kyy,
                                           ec, es, k1, k2, F)
            slip += sl
            uxp = ux
            uyp = uy
            traj_f[j, 0] = fx
            traj_f[j, 1] = fy
            traj_f[j, 2] = slip
            for r in range(n):
                qr = q[r]
                traj_q[j, r] = qr
                ex = qc[r] * c - qs[r] * s
                qnew = coef_a[r] * qr - coef_b[r] * qp[r] + coef_c[r] * (
                    ex - (phx[r] * fx + phy[r] * fy))
                qn[r] = qnew
                # excitation work and damping energy with the central
                # difference velocity (q[n+1] - q[n-1]) / 2h
                dq = 0.5 * (qnew - qp[r])
                w_in += ex * dq
                e_damp += cdamp_h[r] * dq * dq
                a = abs(qr)
                if a > qmax:
                    qmax = a
            for r in range(n):
                qp[r] = q[r]
                q[r] = qn[r]
            cn = c * cw - s * sw
            s = s * cw + c * sw
            c = cn
        p += 1
        qscale = qmax if qmax > 0.0 else 1.0
        d = 0.0
        for r in range(n):
            d1 = abs(q[r] - s0[r]) / qscale
            d2 = abs(qp[r] - s0[n + r]) / qscale
            if d1 > d:
                d = d1
            if d2 > d:
                d = d2
        if F > 0.0 and F < math.inf:
            d1 = abs(fx - s0[2 * n]) / fscale
            d2 = abs(fy - s0[2 * n + 1]) / fscale
            if d1 > d:
                d = d1
            if d2 > d:
                d = d2
        res = d
        hist[p - 1] = d
        if r_prev > 0.0:
            rho = res / r_prev
            if rho < 1.0:
                est = res * rho / (1.0 - rho)
            else:
                est = res
        else:
            rho = math.nan
            est = math.inf if res > 0.0 else 0.0
        r_prev = res
        if p >= min_periods and res < tol and est < tol:
            conv = 1.0
            break
    for r in range(n):
        state[r] = q[r]
        state[n + r] = qp[r]
    state[2 * n] = fx
    state[2 * n + 1] = fy
    state[2 * n + 2] = uxp
    state[2 * n + 3] = uyp
    stats[0] = p
    stats[1] = res
    stats[2] = rho
    stats[3] = F * slip if slip > 0.0 else 0.0
    stats[4] = conv
    stats[5] = w_in
    stats[6] = e_damp
    stats[7] = est


@njit(cache=True, error_model="numpy")
def timeint_steps(coef_a, coef_b, coef_c, phx, phy, qc, qs, cw, sw, k, F, nsteps, state):
    """Bare stepping loop (isotropic contact, no bookkeeping) for benchmarks.

    Same recursion as :func:`timeint_run`; ``state`` as there.  Returns the
    accumulated slip length [m].
    """
    n = coef_a.shape[0]
    q = np.empty(n)
    qp = np.empty(n)
    qn = np.empty(n)
    for r in range(n):
        q[r] = state[r]
        qp[r] = state[n + r]
    fx = state[2 * n]
    fy = state[2 * n + 1]
    uxp = state[2 * n + 2]
    uyp = state[2 * n + 3]
    c = 1.0
    s = 0.0
    slip = 0.0
    for j in range(nsteps):
        ux = 0.0
        uy = 0.0
        for r in range(n):
            ux += phx[r] * q[r]
            uy += phy[r] * q[r]
        fx, fy, sl = segment_iso(fx, fy, ux - uxp, uy - uyp, k, F)
        slip += sl
        uxp = ux
        uyp = uy
        for r in range(n):
            g = qc[r] * c - qs[r] * s - (phx[r] * fx + phy[r] * fy)
            qn[r] = coef_a[r] * q[r] - coef_b[r] * qp[r] + coef_c[r] * g
        for r in range(n):
            qp[r] = q[r]
            q[r] = qn[r]
        cn = c * cw - s * sw
        s = s * cw + c * sw
        c = cn
    for r in range(n):
        state[r] = q[r]
        state[n + r] = qp[r]
    state[2 * n] = fx
    state[2 * n + 1] = fy
    state[2 * n + 2] = uxp
    state[2 * n + 3] = uyp
    return slip


# --------------------------------------------------------------------------
# Describing functions by brute-force path simulation (independent check)
# --------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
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


# --------------------------------------------------------------------------
# Single-term harmonic balance: residual and Jacobian
# --------------------------------------------------------------------------

_CIRC = 1e-10  # (a^2 - b^2) / (a^2 + b^2) below this: treated as a circle
_LINE = 1e-9   # b / a below this: treated as a straight line


@njit(cache=True, error_model="numpy")
def hb_axes(x):
    """Semi-axes ``(a, b)`` of the ellipse of ``u_bar = (x0 + i x2, x1 + i x3)``."""
    p0 = x[0]
    p1 = x[1]
    q0 = x[2]
    q1 = x[3]
    c11 = p0 * p0 + q0 * q0
    c22 = p1 * p1 + q1 * q1
    c12 = p0 * p1 + q0 * q1
    S = c11 + c22
    dn = c11 - c22
    D = math.sqrt(dn * dn + 4.0 * c12 * c12)
    a = math.sqrt(0.5 * (S + D))
    if a == 0.0:
        return 0.0, 0.0
    b = abs(p0 * q1 - q0 * p1) / a
    if b > a:
        b = a
    return a, b


@njit(cache=True, error_model="numpy")
def hb_linear(omega, mass, wr, zeta, phx, phy, qre, qim, kc, us, out):
    """Linear terms of the condensed harmonic balance at ``omega`` [rad/s].

    ``K = kc * sum_r phi_r phi_r^T H_r`` (2x2 complex) and
    ``u_lin = us * sum_r phi_r H_r Q_r`` (2 complex) with
    ``H_r = 1 / (m_r (w_r^2 - omega^2 + 2 i zeta_r w_r omega))``, and their
    derivatives in ``omega``.  ``out`` complex (12,):
    ``[K00, K01, K10, K11, dK00, dK01, dK10, dK11, ul0, ul1, dul0, dul1]``.
    """
    for i in range(12):
        out[i] = 0.0
    for r in range(mass.shape[0]):
        den = mass[r] * complex(wr[r] * wr[r] - omega * omega, 2.0 * zeta[r] * wr[r] * omega)
        H = 1.0 / den
        dH = -H * H * mass[r] * complex(-2.0 * omega, 2.0 * zeta[r] * wr[r])
        px = phx[r]
        py = phy[r]
        Q = complex(qre[r], qim[r])
        out[0] += kc * px * px * H
        out[1] += kc * px * py * H
        out[2] += kc * py * px * H
        out[3] += kc * py * py * H
        out[4] += kc * px * px * dH
        out[5] += kc * px * py * dH
        out[6] += kc * py * px * dH
        out[7] += kc * py * py * dH
        out[8] += us * px * H * Q
        out[9] += us * py * H * Q
        out[10] += us * px * dH * Q
        out[11] += us * py * dH * Q


@njit(cache=True, error_model="numpy")
def hb_force(x, vals, da, db, Fout, dF):
    """Friction fundamental ``F_bar = T(u_bar) u_bar`` and its 4x4 real Jacobian.

    ``u_bar = (x0 + i x2, x1 + i x3)``; with ``e1``/``e2`` the major/minor axis
    directions, ``E_i = e_i e_i^T``, ``c_u = fs_u + i fc_u``, ``c_v = fs_v + i fc_v``::

        F_bar = c_u (E1 u_bar) / a + c_v (E2 u_bar) / b

    which is eq. (16) rotated back from the principal axes: the phase
    ``exp(i phi)`` and the mirror ``diag(1, sense)`` of a clockwise ellipse
    cancel in this form.  ``E1 = (I + N/D) / 2`` with ``N`` quadratic in
    ``u_bar`` (see ``_eval``), so the Jacobian follows by the chain rule through
    ``a``, ``b`` and ``N / D`` with ``(vals, da, db)`` from the provider.

    ``Fout`` complex (2,); ``dF`` (4, 4) real: ``dF[:, j]`` is
    ``(Re dFx, Re dFy, Im dFx, Im dFy)`` for a unit change of ``x[j]``.
    Returns ``(a, b)``.
    """
    p0 = x[0]
    p1 = x[1]
    q0 = x[2]
    q1 = x[3]
    U0 = complex(p0, q0)
    U1 = complex(p1, q1)
    c11 = p0 * p0 + q0 * q0
    c22 = p1 * p1 + q1 * q1
    c12 = p0 * p1 + q0 * q1
    S = c11 + c22
    dn = c11 - c22
    D = math.sqrt(dn * dn + 4.0 * c12 * c12)
    a = math.sqrt(0.5 * (S + D))
    if a == 0.0:
        Fout[0] = 0.0
        Fout[1] = 0.0
        for i in range(4):
            for j in range(4):
                dF[i, j] = 1.0 if i == j else 0.0
        return 0.0, 0.0
    cross = p0 * q1 - q0 * p1
    b = abs(cross) / a
    if b > a:
        b = a
    sg = 1.0 if cross >= 0.0 else -1.0
    circ = D <= _CIRC * S
    line = b <= _LINE * a
    if circ:
        n1 = 1.0
        n2 = 0.0
    else:
        n1 = dn / D
        n2 = 2.0 * c12 / D
    E1_00 = 0.5 * (1.0 + n1)
    E1_01 = 0.5 * n2
    E1_11 = 0.5 * (1.0 - n1)
    E2_00 = 1.0 - E1_00
    E2_01 = -E1_01
    E2_11 = 1.0 - E1_11
    cu = complex(vals[0], vals[1])
    cv = complex(vals[2], vals[3])
    cua = complex(da[0], da[1])
    cub = complex(db[0], db[1])
    cva = complex(da[2], da[3])
    cvb = complex(db[2], db[3])
    gu = cu / a
    if line:
        gv = cvb
    else:
        gv = cv / b
    w10 = E1_00 * U0 + E1_01 * U1  # E1 u
    w11 = E1_01 * U0 + E1_11 * U1
    w20 = E2_00 * U0 + E2_01 * U1  # E2 u
    w21 = E2_01 * U0 + E2_11 * U1
    Fout[0] = gu * w10 + gv * w20
    Fout[1] = gu * w11 + gv * w21
    m10 = w10 / a
    m11 = w11 / a
    if line:
        m20 = 0.0 + 0.0j
        m21 = 0.0 + 0.0j
    else:
        m20 = w20 / b
        m21 = w21 / b
    gdiff = gu - gv
    for j in range(4):
        dp0 = 1.0 if j == 0 else 0.0
        dp1 = 1.0 if j == 1 else 0.0
        dq0 = 1.0 if j == 2 else 0.0
        dq1 = 1.0 if j == 3 else 0.0
        dU0 = complex(dp0, dq0)
        dU1 = complex(dp1, dq1)
        dc11 = 2.0 * (p0 * dp0 + q0 * dq0)
        dc22 = 2.0 * (p1 * dp1 + q1 * dq1)
        dc12 = dp0 * p1 + p0 * dp1 + dq0 * q1 + q0 * dq1
        dS = dc11 + dc22
        ddn = dc11 - dc22
        if circ:
            dD = 0.0
            dn1 = 0.0
            dn2 = 0.0
        else:
            dD = (dn * ddn + 4.0 * c12 * dc12) / D
            dn1 = ddn / D - dn * dD / (D * D)
            dn2 = 2.0 * dc12 / D - 2.0 * c12 * dD / (D * D)
        dA = (dS + dD) / (4.0 * a)
        dcross = dp0 * q1 + p0 * dq1 - dq0 * p1 - q0 * dp1
        dB = (sg * dcross - b * dA) / a
        Au = cua * dA + cub * dB - gu * dA
        # E1 du, E2 du and dE1 u (dE2 = -dE1)
        e1d0 = E1_00 * dU0 + E1_01 * dU1
        e1d1 = E1_01 * dU0 + E1_11 * dU1
        e2d0 = E2_00 * dU0 + E2_01 * dU1
        e2d1 = E2_01 * dU0 + E2_11 * dU1
        de0 = 0.5 * (dn1 * U0 + dn2 * U1)
        de1 = 0.5 * (dn2 * U0 - dn1 * U1)
        r0 = Au * m10 + gu * e1d0 + gv * e2d0 + gdiff * de0
        r1 = Au * m11 + gu * e1d1 + gv * e2d1 + gdiff * de1
        if not line:
            Av = cva * dA + cvb * dB - gv * dB
            r0 += Av * m20
            r1 += Av * m21
        dF[0, j] = r0.real
        dF[1, j] = r1.real
        dF[2, j] = r0.imag
        dF[3, j] = r1.imag
    return a, b


@njit(cache=True, error_model="numpy")
def hb_residual(x, lin, mode, vals, da, db, R, J, Fb):
    """Residual ``R = u_bar - u_lin + K F_bar`` (4 real) and Jacobian ``J`` (4, 5).

    ``x = (Re ux, Re uy, Im ux, Im uy, omega)``; ``lin`` from :func:`hb_linear`
    at ``omega``; ``mode`` 0: no contact (``F_bar = 0``), 1: stuck
    (``F_bar = u_bar``), 2: friction (``F_bar`` from :func:`hb_force`).
    Column 4 of ``J`` is the derivative in ``omega``.  ``Fb`` complex (2,)
    receives ``F_bar``.  Returns ``(a, b)``.
    """
    dF = np.empty((4, 4))
    U0 = complex(x[0], x[2])
    U1 = complex(x[1], x[3])
    if mode == 0:
        Fb[0] = 0.0
        Fb[1] = 0.0
        for i in range(4):
            for j in range(4):
                dF[i, j] = 0.0
        a, b = hb_axes(x)
    elif mode == 1:
        Fb[0] = U0
        Fb[1] = U1
        for i in range(4):
            for j in range(4):
                dF[i, j] = 1.0 if i == j else 0.0
        a, b = hb_axes(x)
    else:
        a, b = hb_force(x, vals, da, db, Fb, dF)
    K00 = lin[0]
    K01 = lin[1]
    K10 = lin[2]
    K11 = lin[3]
    r0 = U0 - lin[8] + K00 * Fb[0] + K01 * Fb[1]
    r1 = U1 - lin[9] + K10 * Fb[0] + K11 * Fb[1]
    R[0] = r0.real
    R[1] = r1.real
    R[2] = r0.imag
    R[3] = r1.imag
    for j in range(4):
        d0 = complex(dF[0, j], dF[2, j])
        d1 = complex(dF[1, j], dF[3, j])
        c0 = K00 * d0 + K01 * d1
        c1 = K10 * d0 + K11 * d1
        J[0, j] = c0.real + (1.0 if j == 0 else 0.0)
        J[1, j] = c1.real + (1.0 if j == 1 else 0.0)
        J[2, j] = c0.imag + (1.0 if j == 2 else 0.0)
        J[3, j] = c1.imag + (1.0 if j == 3 else 0.0)
    w0 = -lin[10] + lin[4] * Fb[0] + lin[5] * Fb[1]
    w1 = -lin[11] + lin[6] * Fb[0] + lin[7] * Fb[1]
    J[0, 4] = w0.real
    J[1, 4] = w1.real
    J[2, 4] = w0.imag
    J[3, 4] = w1.imag
    return a, b


@njit(cache=True, error_model="numpy")
def hb_force_batch(X, vals, Fout):
    """:func:`hb_force` (values only) for many points: ``X`` (P, >=4), ``vals`` (P, 4).

    ``Fout`` complex (P, 2).  On a straight line (``b / a < 1e-9``) the minor-axis
    term, of order ``b``, is dropped.
    """
    z4 = np.zeros(4)
    dF = np.empty((4, 4))
    Fb = np.empty(2, dtype=np.complex128)
    x = np.empty(4)
    for i in range(X.shape[0]):
        for j in range(4):
            x[j] = X[i, j]
        hb_force(x, vals[i], z4, z4, Fb, dF)
        Fout[i, 0] = Fb[0]
        Fout[i, 1] = Fb[1]


# --------------------------------------------------------------------------
# small dense linear algebra for Newton / continuation (no LAPACK overhead)
# --------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _gauss(A, b):
    """Solve ``A x = b`` in place (partial pivoting); returns False if singular."""
    n = b.shape[0]
    for k in range(n):
        p = k
        m = abs(A[k, k])
        for i in range(k + 1, n):
            v = abs(A[i, k])
            if v > m:
                m = v
                p = i
        if m == 0.0 or not math.isfinite(m):
            return False
        if p != k:
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
            t = b[k]
            b[k] = b[p]
            b[p] = t
        piv = A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] / piv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, n):
            s -= A[k, j] * b[j]
        b[k] = s / A[k, k]
    return True


@njit(cache=True, error_model="numpy")
def newton_step(J, R, c, cres, fix, dx):
    """Newton step for ``R(x) = 0`` plus one equation.

    ``J`` (n, n+1), ``R`` (n,).  ``fix``: keep ``x[n]`` (``dx[n] = 0``);
    otherwise the bordered system with the row ``c . dx = -cres``.  Writes
    ``dx`` (n+1,); returns False if singular.
    """
    n = R.shape[0]
    if fix:
        A = np.empty((n, n))
        b = np.empty(n)
        for i in range(n):
            for j in range(n):
                A[i, j] = J[i, j]
            b[i] = -R[i]
        ok = _gauss(A, b)
        for i in range(n):
            dx[i] = b[i]
        dx[n] = 0.0
        return ok
    A = np.empty((n + 1, n + 1))
    b = np.empty(n + 1)
    for i in range(n):
        for j in range(n + 1):
            A[i, j] = J[i, j]
        b[i] = -R[i]
    for j in range(n + 1):
        A[n, j] = c[j]
    b[n] = -cres
    ok = _gauss(A, b)
    for i in range(n + 1):
        dx[i] = b[i]
    return ok


@njit(cache=True, error_model="numpy")
def null_tangent(J, sigma, prev, t):
    """Unit null vector of ``J diag(sigma)`` with ``t . prev = 1`` before normalising.

    Returns False if the bordered matrix is singular.
    """
    n = J.shape[0]
    A = np.empty((n + 1, n + 1))
    b = np.zeros(n + 1)
    for i in range(n):
        for j in range(n + 1):
            A[i, j] = J[i, j] * sigma[j]
    for j in range(n + 1):
        A[n, j] = prev[j]
    b[n] = 1.0
    ok = _gauss(A, b)
    if not ok:
        return False
    s = 0.0
    for i in range(n + 1):
        s += b[i] * b[i]
    s = math.sqrt(s)
    if not (s > 0.0 and math.isfinite(s)):
        return False
    for i in range(n + 1):
        t[i] = b[i] / s
    return True
