"""Steady elliptical motion in the rotating frame: kernels precise near a = b = 1 (private).

The kernels of ``contact._ellipse_kernels`` integrate the slip ODE (eq. 13)
for the force ``f = (cos phi, sin phi)`` in Cartesian form.  Near
``a = b = 1`` (the corner of Figure 5) every quantity that decides the steady
state is small: the force lags the phase ``th`` by ``psi = phi - th ~
sqrt(a + b - 2)``, the slip rate ``c`` (eq. 14) and the stick-exit function
``|u_bar + d|^2 - 1`` are of the order of ``a - 1``.  Computed from O(1)
terms they cancel to an absolute 1e-16 and lose all relative precision at
``a - 1 ~ 1e-9`` (negative damping, a half-cycle map with spurious jumps).
Here they are written with ``a - 1``, ``b - 1``, ``2 sin^2(psi/2)`` and the
(small) stick offset ``d`` only, so that they keep their relative precision:

* slip, eq. (13) in the rotating frame,
  ``dpsi/dth = (a-1) sin th sin phi + (b-1) cos th cos phi - 2 sin^2(psi/2)``,
  ``c = sin psi - (a-1) sin th cos phi + (b-1) cos th sin phi``;
* stick exit, ``g(th) = |u_bar + d|^2 - 1 = (a^2-1) cos^2 th + (b^2-1) sin^2 th
  + 2 u_bar . d + |d|^2``.

Same step (RK4 on a fixed step), quadratures and event location as
``contact._ellipse_kernels`` (whose output layouts they keep); used by
``contact.ellipse`` for the full-slip orbit, the stick-slip half-cycle map
and the sampled steady state.
"""

from __future__ import annotations

import math

import numpy as np

from ._ellipse_kernels import ell_stick_integrals, hermite_min, hermite_root
from ._jit import inline_kernel, kernel


@inline_kernel
def _rel_state(am1, bm1, C, S, psi):
    """``(P, Q, 1 - cos psi, dpsi/dth, c)`` at phase ``(C, S)``, lag ``psi``.

    The force is ``(cos phi, sin phi) = (C - P, S - Q)``: ``P = C m + S sin psi``
    and ``Q = S m - C sin psi`` (``m = 1 - cos psi``) are its small parts.
    """
    sh = math.sin(0.5 * psi)
    ch = math.cos(0.5 * psi)
    m = 2.0 * sh * sh  # 1 - cos psi, without cancellation
    sp = 2.0 * sh * ch  # sin psi
    P = C * m + S * sp
    Q = S * m - C * sp
    cf = C - P  # cos phi, phi = th + psi
    sf = S - Q  # sin phi
    dpsi = am1 * S * sf + bm1 * C * cf - m
    c = sp - am1 * S * cf + bm1 * C * sf
    return P, Q, m, dpsi, c


@inline_kernel
def _rel_rhs(am1, bm1, C, S, psi):
    """Slip ODE and the small parts of the integrands (see :func:`rel_slip`).

    Returns ``(dpsi/dth, -C P, -S P, -S Q, -C Q, c)``: ``f_u cos th = C^2 - C P``,
    ``f_u sin th = S C - S P``, ``f_v sin th = S^2 - S Q``, ``f_v cos th = C S - C Q``.
    """
    P, Q, m, dpsi, c = _rel_state(am1, bm1, C, S, psi)
    return dpsi, -C * P, -S * P, -S * Q, -C * Q, c


@inline_kernel
def _rel_c(am1, bm1, C, S, psi):
    """``c`` (eq. 14) and ``dc/dth = f'.v - f.u_bar`` during slip, small terms only.

    ``dc/dth = 2 psi' + psi'^2 + 2 sin^2(psi/2) - (a-1) C cos phi - (b-1) S sin phi``.
    """
    P, Q, m, dpsi, c = _rel_state(am1, bm1, C, S, psi)
    dc = dpsi * (2.0 + dpsi) + m - am1 * C * (C - P) - bm1 * S * (S - Q)
    return c, dc


@inline_kernel
def _rel_rk4(am1, bm1, th, h, psi, q):
    """One RK4 step of length ``h`` from ``(th, psi)``; returns the increment of psi.

    ``q`` (5,): quadratures of the (small parts of the) integrands of
    :func:`_rel_rhs`, in/out.
    """
    C0 = math.cos(th)
    S0 = math.sin(th)
    ch = math.cos(0.5 * h)
    sh = math.sin(0.5 * h)
    C1 = C0 * ch - S0 * sh
    S1 = S0 * ch + C0 * sh
    C2 = C1 * ch - S1 * sh
    S2 = S1 * ch + C1 * sh
    k1, a1, b1, c1, d1, e1 = _rel_rhs(am1, bm1, C0, S0, psi)
    k2, a2, b2, c2, d2, e2 = _rel_rhs(am1, bm1, C1, S1, psi + 0.5 * h * k1)
    k3, a3, b3, c3, d3, e3 = _rel_rhs(am1, bm1, C1, S1, psi + 0.5 * h * k2)
    k4, a4, b4, c4, d4, e4 = _rel_rhs(am1, bm1, C2, S2, psi + h * k3)
    w = h / 6.0
    q[0] += w * (a1 + 2.0 * (a2 + a3) + a4)
    q[1] += w * (b1 + 2.0 * (b2 + b3) + b4)
    q[2] += w * (c1 + 2.0 * (c2 + c3) + c4)
    q[3] += w * (d1 + 2.0 * (d2 + d3) + d4)
    q[4] += w * (e1 + 2.0 * (e2 + e3) + e4)
    return w * (k1 + 2.0 * (k2 + k3) + k4)


@kernel
def rel_slip(a, b, th0, psi0, th_max, hmax, stop, out):
    """Slip phase from ``th0`` with the force at ``phi = th0 + psi0``, rotating frame.

    As ``contact._ellipse_kernels.ell_slip``: runs to ``th_max`` or, if
    ``stop``, to the slip-to-stick transition (c = 0, Hermite interpolation,
    then Newton on a partial step).  The increment of ``psi`` is accumulated
    apart from ``psi0``, so ``psi_end - psi0`` keeps its relative precision;
    the Fourier integrands are split into the rigidly rotating part (``f =
    (cos th, sin th)``, integrated in closed form) and small parts of order
    ``psi`` (quadrature), so that their quadrature error is relative to
    ``psi`` too (RK4's, Simpson-like, is ~1e-13 of an O(1) integrand).

    out (11,): [theta_end, fx, fy, I_uc, I_us, I_vs, I_vc, I_c, c_min, event,
    psi_end - psi0].
    """
    am1 = a - 1.0
    bm1 = b - 1.0
    span = th_max - th0
    n = int(math.ceil(span / hmax))
    if n < 1:
        n = 1
    h = span / n
    q = np.zeros(5)
    qs = np.zeros(5)
    dps = 0.0
    th = th0
    c, dc = _rel_c(am1, bm1, math.cos(th), math.sin(th), psi0)
    cmin = c
    event = 0.0
    for i in range(n):
        for j in range(5):
            qs[j] = q[j]
        inc = _rel_rk4(am1, bm1, th, h, psi0 + dps, q)
        th1 = th0 + (i + 1) * h
        c1, dc1 = _rel_c(am1, bm1, math.cos(th1), math.sin(th1), psi0 + dps + inc)
        hit = False
        tend = h
        if stop and c > 0.0:
            if c1 <= 0.0:
                hit = True
            elif dc < 0.0 and dc1 > 0.0:
                tm, pm = hermite_min(c, dc, c1, dc1, h)  # c may dip below zero inside the step
                if pm <= 0.0:
                    hit = True
                    tend = tm
        if hit:
            tau = hermite_root(c, dc, c1, dc1, h, tend)
            for _ in range(3):
                for j in range(5):
                    q[j] = qs[j]
                inc = _rel_rk4(am1, bm1, th, tau, psi0 + dps, q)
                ce, dce = _rel_c(am1, bm1, math.cos(th + tau), math.sin(th + tau), psi0 + dps + inc)
                if dce >= 0.0:
                    break
                corr = ce / dce
                tau -= corr
                if abs(corr) < 1e-15:
                    break
            for j in range(5):
                q[j] = qs[j]
            inc = _rel_rk4(am1, bm1, th, tau, psi0 + dps, q)
            th = th + tau
            dps += inc
            event = 1.0
            cmin = min(cmin, 0.0)
            break
        if c1 < cmin or (dc < 0.0 and dc1 > 0.0):
            tm, pm = hermite_min(c, dc, c1, dc1, h)
            if pm < cmin:
                cmin = pm
        th = th1
        dps += inc
        c = c1
        dc = dc1
    phi = th + (psi0 + dps)
    # closed-form integrals of C^2, S C, S^2 over [th0, th]
    D = th - th0
    s2 = 0.25 * (math.sin(2.0 * th) - math.sin(2.0 * th0))
    isc = 0.5 * (math.sin(th) ** 2 - math.sin(th0) ** 2)
    out[0] = th
    out[1] = math.cos(phi)
    out[2] = math.sin(phi)
    out[3] = (0.5 * D + s2) + q[0]
    out[4] = isc + q[1]
    out[5] = (0.5 * D - s2) + q[2]
    out[6] = isc + q[3]
    out[7] = q[4]
    out[8] = cmin
    out[9] = event
    out[10] = dps


@inline_kernel
def _stick_g(a, b, am1, bm1, dx, dy, th):
    """``g = |u_bar + d|^2 - 1`` and ``dg/dth`` in a stick phase, small terms only."""
    C = math.cos(th)
    S = math.sin(th)
    g = (am1 * (a + 1.0) * C * C + bm1 * (b + 1.0) * S * S
         + 2.0 * (a * C * dx + b * S * dy) + dx * dx + dy * dy)
    dg = 2.0 * ((b - a) * (b + a) * S * C - a * S * dx + b * C * dy)
    return g, dg


@kernel
def rel_stick_exit(a, b, ths, dx, dy):
    """End of a stick phase that starts tangentially at ``ths`` (f = u_bar + d, d = (dx, dy)).

    ``contact._ellipse_kernels.ell_stick_exit`` with the quartic's
    coefficients and the Newton polish on :func:`_stick_g` formed from small
    terms.  Returns the exit angle in ``(ths, ths + 2 pi)``.
    """
    am1 = a - 1.0
    bm1 = b - 1.0
    A = 0.25 * (a - b) * (a + b)
    C0 = 0.5 * (am1 * (a + 1.0) + bm1 * (b + 1.0)) + dx * dx + dy * dy
    z2 = complex(math.cos(ths), math.sin(ths))
    B = complex(a * dx, -b * dy)
    # deflate the double root z2 of A z^4 + B z^3 + C0 z^2 + conj(B) z + A twice
    q3 = complex(A, 0.0)
    q2 = B + z2 * q3
    q1 = C0 + z2 * q2
    r2 = q3
    r1 = q2 + z2 * r2
    r0 = q1 + z2 * r1
    best = 10.0
    if abs(r2) < 1e-300:
        roots = np.empty(1, dtype=np.complex128)
        roots[0] = -r0 / r1
    else:
        disc = r1 * r1 - 4.0 * r2 * r0
        sq = disc ** 0.5
        if (r1.real * sq.real + r1.imag * sq.imag) >= 0.0:
            den = -0.5 * (r1 + sq)
        else:
            den = -0.5 * (r1 - sq)
        roots = np.empty(2, dtype=np.complex128)
        roots[0] = den / r2
        roots[1] = r0 / den if abs(den) > 0.0 else den / r2
    twopi = 2.0 * math.pi
    for k in range(roots.shape[0]):
        z = roots[k]
        th = math.atan2(z.imag, z.real)
        for _ in range(4):
            g, dg = _stick_g(a, b, am1, bm1, dx, dy, th)
            if dg == 0.0:
                break
            st = g / dg
            if abs(st) > 0.1:
                break
            th -= st
        dl = (th - ths) % twopi
        if dl < best:
            best = dl
    # validity (see ell_stick_exit): the force must stay in the disk during
    # the stick phase; g is compared with its own scale near a = b = 1
    scale = min(1.0, abs(am1) * (a + 1.0) + abs(bm1) * (b + 1.0))
    g, dg = _stick_g(a, b, am1, bm1, dx, dy, ths + 0.5 * best)
    if best > 1e-6 and g > 1e-12 * scale:
        best = 0.0
    return ths + best


@kernel
def rel_half_cycle(a, b, beta, hmax, out):
    """Stick-slip half-cycle map from a stick start, rotating frame (see ``ell_half_cycle``).

    The stick starts at ``th2`` with ``f = (cos beta, sin beta)``, the
    outward unit normal there (``tan th2 = (b/a) tan beta``); the offset
    ``d = f - u_bar(th2)`` is formed from ``beta - th2`` and ``a - 1``,
    ``b - 1``, the exit force's lag ``psi`` from its components in the
    rotating frame.  out (13,) as ``ell_half_cycle``, with ``out[0] = th2' +
    psi(th2')`` the direction of the force at the next stick start (not
    reduced to ``(-pi, pi]``) and ``out[12]`` the lag ``psi`` of the force
    at the stick exit (``out[9:11]`` its Cartesian components).
    """
    am1 = a - 1.0
    bm1 = b - 1.0
    fx = math.cos(beta)
    fy = math.sin(beta)
    th2 = math.atan2(b * fy, a * fx)
    dl = math.atan2((a - b) * fy * fx, a * fx * fx + b * fy * fy)  # beta - th2
    sm = math.sin(0.5 * dl)
    C = math.cos(th2)
    S = math.sin(th2)
    dx = -2.0 * math.sin(th2 + 0.5 * dl) * sm - am1 * C  # cos beta - a cos th2
    dy = 2.0 * math.cos(th2 + 0.5 * dl) * sm - bm1 * S  # sin beta - b sin th2
    the = rel_stick_exit(a, b, th2, dx, dy)
    st = np.empty(4)
    ell_stick_integrals(a, b, th2, the, dx, dy, st)
    Ce = math.cos(the)
    Se = math.sin(the)
    X = 1.0 + am1 * Ce * Ce + bm1 * Se * Se + dx * Ce + dy * Se  # (u_bar + d) rotated by -the
    Y = (bm1 - am1) * Se * Ce - dx * Se + dy * Ce
    psi_e = math.atan2(Y, X)
    sl = np.empty(11)
    rel_slip(a, b, the, psi_e, the + 8.0 * math.pi, hmax, True, sl)
    out[0] = sl[0] + (psi_e + sl[10])
    out[1] = the
    out[2] = sl[0]
    out[3] = st[0] + sl[3]
    out[4] = st[1] + sl[4]
    out[5] = st[2] + sl[5]
    out[6] = st[3] + sl[6]
    out[7] = sl[7]
    out[8] = sl[9]
    out[9] = math.cos(the + psi_e)
    out[10] = math.sin(the + psi_e)
    out[11] = th2
    out[12] = psi_e
