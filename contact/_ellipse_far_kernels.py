"""Steady elliptical motion for large ``a``: slaved outer solution plus an inner window (private).

For ``a >> 1`` the slip ODE (eq. 13) is stiff: the force relaxes onto the
direction of the velocity ``v = (-a sin th, b cos th)`` within ``dth ~ 1/|v|``,
so the fixed-step solver of ``contact._ellipse_kernels`` (step ``0.25/a``)
costs ``O(a)``.  Write ``psi = alpha - phi`` for the lag of the force angle
``phi`` behind the velocity angle ``alpha``: eq. (13) becomes

.. math:: \\psi' = \\alpha'(\\theta) - |v(\\theta)| \\sin\\psi,

``alpha' = a b / |v|^2``.  Where ``|v|`` is large the force is *slaved*:
``sin psi = (alpha' - psi')/|v|``, solved by two fixed-point iterations from
``psi = 0`` (:func:`outer_force`; error about ``(alpha'/|v|^2)^3``).  Only near
the reversal ``th = 0`` (and ``pi``), in a window ``|th| < W`` with ``W`` of
order ``a^-1/2``, is the full problem solved -- slip by RK4 on a step
``0.25/|v(W)|`` (``contact._ellipse_kernels.ell_slip``, which uses only the
velocity), stick phases in closed form with displacement increments formed
without cancellation (``a (cos t - cos t0)`` would lose ``a * 1e-16``) --
starting from the slaved force at ``th = -W``, which carries no memory of
the previous cycle: no fixed-point iteration is needed.  The number of steps
is bounded independently of ``a`` (see :func:`far_window`).
"""

from __future__ import annotations

import math

import numpy as np

from ._ellipse_kernels import ell_slip
from ._jit import inline_kernel, kernel

#: ``W = sqrt(WINDOW_K / a)``: the slaved expansion's error at ``|th| = W`` is
#: about ``(1/(a W^2))^3`` relative (``~1e-10``).
WINDOW_K = 2000.0


@kernel
def far_window(a, b):
    """``(W, h)``: half-width of the inner window [rad] and its RK4 step [rad].

    ``W = min(sqrt(WINDOW_K / a), 1.2)``; ``W = 0`` (slaved everywhere) when
    ``b^2 > 1e4 a`` (then ``alpha'/|v| <= a/b^2 < 1e-4`` on the whole
    ellipse).  ``h = min(pi/1024, 0.25/|v(W)|)``.
    """
    if b * b > 1e4 * a:
        return 0.0, math.pi / 1024.0
    W = min(math.sqrt(WINDOW_K / a), 1.2)
    s = math.sin(W)
    c = math.cos(W)
    V = math.sqrt((a * s) ** 2 + (b * c) ** 2)
    return W, min(math.pi / 1024.0, 0.25 / V)


@inline_kernel
def outer_force(a, b, th):
    """The slaved force ``(fx, fy)`` at ``th`` (module docstring), ``|v(th)| > 0``.

    ``psi_0 = asin(alpha'/|v|)``, ``psi_1 = asin((alpha' - psi_0')/|v|)``.  In
    units of ``a`` (no square of ``a`` is formed): with ``lam = b/a`` and
    ``q = sin^2 + lam^2 cos^2``, ``|v| = a sqrt(q)``, ``alpha' = lam/q`` and
    ``(alpha'/|v|)' = -3 lam (1 - lam^2) sin cos / (q^2 |v|)``.
    """
    s = math.sin(th)
    c = math.cos(th)
    lam = b / a
    q = s * s + (lam * c) ** 2
    V = a * math.sqrt(q)
    al = math.atan2(lam * c, -s)
    a1 = lam / q
    s0 = a1 / V
    ds0 = -3.0 * a1 * (1.0 - lam) * (1.0 + lam) * (s * c / q) / V  # q^2 could underflow
    dpsi0 = ds0 / math.sqrt(max(1e-300, 1.0 - s0 * s0))
    s1 = min(1.0, max(-1.0, (a1 - dpsi0) / V))
    phi = al - math.asin(s1)
    return math.cos(phi), math.sin(phi)


@inline_kernel
def _du(a, b, t0, t):
    """``u_bar(t) - u_bar(t0)`` without cancellation (``a (cos t - cos t0)`` as a product of sines)."""
    sd = math.sin(0.5 * (t - t0))
    sm = 0.5 * (t + t0)
    return -2.0 * a * sd * math.sin(sm), 2.0 * b * sd * math.cos(sm)


@inline_kernel
def _stick_g(a, b, te, fx, fy, t):
    """``|f_e + du|^2 - 1 = 2 f_e . du + |du|^2`` at ``t`` in a stick from ``te`` (``|f_e| = 1``)."""
    dx, dy = _du(a, b, te, t)
    return 2.0 * (fx * dx + fy * dy) + dx * dx + dy * dy


@kernel
def far_stick_exit(a, b, te, fx, fy, h):
    """End of the stick phase that starts at ``te`` with the unit force ``(fx, fy)``.

    First ``t > te`` where ``g = |f_e + u_bar(t) - u_bar(te)|^2 - 1`` returns
    to 0 (:func:`_stick_g`, no cancellation however large ``a``): marched on
    the step ``h``, then bisected to the last bit.  ``te`` itself if ``g > 0``
    at once (a stick phase of zero length).
    """
    lo = te
    hi = te
    for k in range(1, 1000000):
        t = te + k * h
        if _stick_g(a, b, te, fx, fy, t) > 0.0:
            hi = t
            break
        lo = t
    if hi == te:
        return te
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if _stick_g(a, b, te, fx, fy, mid) > 0.0:
            hi = mid
        else:
            lo = mid
    return lo


@kernel
def far_sample(a, b, tq, f, stick, trans):
    """Steady force at the sorted phases ``tq`` in ``[-W, pi - W)`` (one half cycle).

    ``f`` (n, 2) and ``stick`` (n,) bool are written; ``trans`` (2,) gets the
    stick-to-slip and slip-to-stick angles of the half cycle (NaN without a
    stick phase).  Returns the number of RK4 steps taken.
    """
    W, h = far_window(a, b)
    trans[0] = math.nan
    trans[1] = math.nan
    buf = np.empty(10)
    steps = 0
    if W > 0.0:
        cur = -W
        fx, fy = outer_force(a, b, cur)
    else:
        cur = 0.0
        fx, fy = 0.0, 0.0
    sticking = False
    t_exit = -1e300  # end of the current stick phase
    te = 0.0  # its start, with the force (ex, ey)
    ex = 0.0
    ey = 0.0
    n = tq.shape[0]
    for i in range(n + 1):  # the last pass runs the window to its end (transitions)
        t = tq[i] if i < n else W
        if i < n and t >= W:  # slaved region (the window is passed in order first)
            gx, gy = outer_force(a, b, t)
            f[i, 0] = gx
            f[i, 1] = gy
            stick[i] = False
            continue
        while True:
            if sticking:
                if t <= t_exit:
                    break
                # stick-to-slip at t_exit: the force leaves the disk tangentially
                dx, dy = _du(a, b, te, t_exit)
                fx = ex + dx
                fy = ey + dy
                r = 1.0 / math.sqrt(fx * fx + fy * fy)
                fx *= r
                fy *= r
                cur = t_exit
                sticking = False
            if cur >= t:
                break
            ell_slip(a, b, cur, fx, fy, t, h, True, buf)
            steps += int(math.ceil((buf[0] - cur) / h))
            cur = buf[0]
            fx = buf[1]
            fy = buf[2]
            if buf[9] == 1.0:  # slip-to-stick at cur: f = f_e + u_bar - u_bar(te) from here
                trans[1] = cur
                te = cur
                ex = fx
                ey = fy
                t_exit = far_stick_exit(a, b, te, ex, ey, h)
                trans[0] = t_exit
                sticking = True
        if i == n:
            break
        if sticking:
            dx, dy = _du(a, b, te, t)
            f[i, 0] = ex + dx
            f[i, 1] = ey + dy
            stick[i] = True
        else:
            f[i, 0] = fx
            f[i, 1] = fy
            stick[i] = False
    return steps
