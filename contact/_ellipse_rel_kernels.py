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

from ._ellipse_kernels import (ell_stick_integrals, half_cycle_out, rk4_phases, rk4_quadratures, slip_loop,
                               stick_exit_roots)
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
    C0, S0, C1, S1, C2, S2 = rk4_phases(th, h)
    k1, a1, b1, c1, d1, e1 = _rel_rhs(am1, bm1, C0, S0, psi)
    k2, a2, b2, c2, d2, e2 = _rel_rhs(am1, bm1, C1, S1, psi + 0.5 * h * k1)
    k3, a3, b3, c3, d3, e3 = _rel_rhs(am1, bm1, C1, S1, psi + 0.5 * h * k2)
    k4, a4, b4, c4, d4, e4 = _rel_rhs(am1, bm1, C2, S2, psi + h * k3)
    w = h / 6.0
    rk4_quadratures(q, w, (a1, b1, c1, d1, e1), (a2, b2, c2, d2, e2), (a3, b3, c3, d3, e3),
                    (a4, b4, c4, d4, e4))
    return w * (k1 + 2.0 * (k2 + k3) + k4)


@inline_kernel
def _lag_step(p, th, h, dps, q):
    """``slip_loop``'s step of :func:`rel_slip`: ``(dps, inc)``, the lag's increment ``inc`` over
    ``h`` from ``psi0 + dps`` (``p = (a - 1, b - 1, psi0)``), kept apart from ``dps``."""
    return dps, _rel_rk4(p[0], p[1], th, h, p[2] + dps, q)


@inline_kernel
def _lag_c(p, th, y1):
    """``slip_loop``'s slip rate of :func:`rel_slip` at the lag ``psi0 + dps + inc``."""
    return _rel_c(p[0], p[1], math.cos(th), math.sin(th), p[2] + y1[0] + y1[1])


@inline_kernel
def _lag_commit(y1):
    return y1[0] + y1[1]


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
    q = np.zeros(5)
    c, dc = _rel_c(am1, bm1, math.cos(th0), math.sin(th0), psi0)
    th, dps, cmin, event = slip_loop(_lag_step, _lag_c, _lag_commit, (am1, bm1, psi0), th0, 0.0, c, dc,
                                     th_max, hmax, stop, q)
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
    terms (the one root finder: ``contact._ellipse_kernels.stick_exit_roots``).
    Returns the exit angle in ``(ths, ths + 2 pi)``.
    """
    am1 = a - 1.0
    bm1 = b - 1.0
    A = 0.25 * (a - b) * (a + b)
    C0 = 0.5 * (am1 * (a + 1.0) + bm1 * (b + 1.0)) + dx * dx + dy * dy
    best = stick_exit_roots(_stick_g, a, b, am1, bm1, dx, dy, A, complex(a * dx, -b * dy), C0, ths)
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
    half_cycle_out(out, the, st, sl)
    out[9] = math.cos(the + psi_e)
    out[10] = math.sin(the + psi_e)
    out[11] = th2
    out[12] = psi_e
