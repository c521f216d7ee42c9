"""Numba kernels of the single-term harmonic balance (private): residual and Jacobian.

Public, validated wrappers live in :mod:`oscillator.balance.single`.  Kernels
take plain floats and arrays and write into ``out`` arrays.

The condensed balance (paper Section 5.2) in the dimensionless
unknowns ``u_bar = k z / (mu n)``, ``x = (Re u_x, Re u_y, Im u_x, Im u_y,
omega)``:

.. math::

    \\mathbf R = \\bar{\\mathbf u} - \\bar{\\mathbf u}_{lin}
    + k \\mathbf G\\, \\bar{\\mathbf F}(\\bar{\\mathbf u}) = 0 .

The friction fundamental (:func:`hb_force`) is eq. (16) in the principal axes
of the ellipse of ``u_bar``, rotated back: with ``e1``/``e2`` the major/minor
axis directions, ``E_i = e_i e_i^T``, ``c_u = fs_u + i fc_u`` and
``c_v = fs_v + i fc_v``::

    F_bar = c_u (E1 u_bar) / a + c_v (E2 u_bar) / b

The phase ``exp(i phi)`` and the mirror ``diag(1, sense)`` of a clockwise
ellipse cancel in this form.  ``E1 = (I + N/D) / 2`` with ``N`` quadratic in
``u_bar``, so the Jacobian follows by the chain rule through ``a``, ``b`` and
``N / D`` with the describing functions and their derivatives ``(vals, da,
db)`` from a provider (:mod:`oscillator.balance.describing`).
"""

from __future__ import annotations

import math

import numpy as np

from contact._jit import inline_kernel, kernel

_CIRC = 1e-10  # (a^2 - b^2) / (a^2 + b^2) below this: treated as a circle
_LINE = 1e-9   # b / a below this: treated as a straight line


@inline_kernel
def _ellipse(x):
    """``(c12, S, dn, D, a, b, cross)`` of ``u_bar = (x0 + i x2, x1 + i x3)``: ``S = |u_bar|^2``,
    ``dn = |u_x|^2 - |u_y|^2``, ``c12 = Re(u_x conj(u_y))``, ``D = sqrt(dn^2 + 4 c12^2)``, the
    semi-axes ``a = sqrt((S + D) / 2)``, ``b = min(|cross| / a, a)`` (``(0, 0)`` at ``a = 0``)
    and ``cross = x0 x3 - x2 x1``."""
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
    cross = p0 * q1 - q0 * p1
    if a == 0.0:
        return c12, S, dn, D, 0.0, 0.0, cross
    b = abs(cross) / a
    if b > a:
        b = a
    return c12, S, dn, D, a, b, cross


@kernel
def hb_axes(x):
    """Semi-axes ``(a, b)`` of the ellipse of ``u_bar = (x0 + i x2, x1 + i x3)``."""
    _, _, _, _, a, b, _ = _ellipse(x)
    return a, b


@inline_kernel
def _add_outer(out, o, kc, px, py, z):
    """``out[o:o + 4] += kc (px px, px py, py px, py py) z``: one mode's term of ``K`` (or ``dK``)."""
    out[o] += kc * px * px * z
    out[o + 1] += kc * px * py * z
    out[o + 2] += kc * py * px * z
    out[o + 3] += kc * py * py * z


@kernel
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
        _add_outer(out, 0, kc, px, py, H)
        _add_outer(out, 4, kc, px, py, dH)
        out[8] += us * px * H * Q
        out[9] += us * py * H * Q
        out[10] += us * px * dH * Q
        out[11] += us * py * dH * Q


@kernel
def hb_force(x, vals, da, db, Fout, dF):
    """Friction fundamental ``F_bar = c_u (E1 u_bar)/a + c_v (E2 u_bar)/b`` and its 4x4 Jacobian.

    ``u_bar = (x0 + i x2, x1 + i x3)``; eq. (16) rotated back from the
    principal axes (module docstring), ``(vals, da, db)`` from the provider.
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
    c12, S, dn, D, a, b, cross = _ellipse(x)
    if a == 0.0:
        Fout[0] = 0.0
        Fout[1] = 0.0
        for i in range(4):
            for j in range(4):
                dF[i, j] = 1.0 if i == j else 0.0
        return 0.0, 0.0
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


@kernel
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


@kernel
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
