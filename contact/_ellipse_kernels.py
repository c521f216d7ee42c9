"""Numba kernels of steady elliptical motion, dimensionless (Section 3; private).

``u_bar = (a cos th, b sin th)`` and ``f_bar`` on the unit circle during slip;
used by ``contact.ellipse`` (steady states, describing functions).  Kernels
take plain floats and write into ``out`` arrays.  Kept apart from
``contact._law_kernels`` so that editing them does not change the library
files shipped inside the contact FMU (nor its GUID).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_kernel, kernel


# ---------------------------------------------------------------------------
# Elliptical motion, dimensionless (Section 3): u_bar = (a cos th, b sin th),
# f_bar on the unit circle during slip.  The slip ODE (eq. 13) is integrated
# in Cartesian form df/dth = (f x v) f_perp (v = du/dth), which is eq. (13)
# for f = (cos phi, sin phi) and needs no trigonometric call of phi; the
# force is renormalised after every step.  Classical RK4 on a fixed step,
# with quadratures of the Fourier integrands (eq. 15) and of c/omega (eq. 14,
# the slip rate) carried as extra states.
# ---------------------------------------------------------------------------


@inline_kernel
def _ell_rhs(a, b, C, S, fx, fy):
    vx = -a * S
    vy = b * C
    cr = fx * vy - fy * vx  # d phi / d theta, eq. (13)
    c = fx * vx + fy * vy  # c / omega, eq. (14)
    return -fy * cr, fx * cr, fx * C, fx * S, fy * S, fy * C, c


@inline_kernel
def rk4_phases(th, h):
    """``(cos, sin)`` of ``th``, ``th + h/2``, ``th + h`` (the RK4 stages; the later two by rotation)."""
    C0 = math.cos(th)
    S0 = math.sin(th)
    ch = math.cos(0.5 * h)
    sh = math.sin(0.5 * h)
    C1 = C0 * ch - S0 * sh
    S1 = S0 * ch + C0 * sh
    C2 = C1 * ch - S1 * sh
    S2 = S1 * ch + C1 * sh
    return C0, S0, C1, S1, C2, S2


@inline_kernel
def rk4_quadratures(q, w, r1, r2, r3, r4):
    """Add the RK4 weights ``w (r1 + 2 (r2 + r3) + r4)`` of the 5 quadratures to ``q``."""
    q[0] += w * (r1[0] + 2.0 * (r2[0] + r3[0]) + r4[0])
    q[1] += w * (r1[1] + 2.0 * (r2[1] + r3[1]) + r4[1])
    q[2] += w * (r1[2] + 2.0 * (r2[2] + r3[2]) + r4[2])
    q[3] += w * (r1[3] + 2.0 * (r2[3] + r3[3]) + r4[3])
    q[4] += w * (r1[4] + 2.0 * (r2[4] + r3[4]) + r4[4])


@inline_kernel
def _ell_rk4(a, b, th, h, fx, fy, q):
    """One RK4 step of the slip ODE from ``th`` (q: 5 quadratures, in/out)."""
    C0, S0, C1, S1, C2, S2 = rk4_phases(th, h)
    k1x, k1y, a1, b1, c1, d1, e1 = _ell_rhs(a, b, C0, S0, fx, fy)
    k2x, k2y, a2, b2, c2, d2, e2 = _ell_rhs(a, b, C1, S1, fx + 0.5 * h * k1x, fy + 0.5 * h * k1y)
    k3x, k3y, a3, b3, c3, d3, e3 = _ell_rhs(a, b, C1, S1, fx + 0.5 * h * k2x, fy + 0.5 * h * k2y)
    k4x, k4y, a4, b4, c4, d4, e4 = _ell_rhs(a, b, C2, S2, fx + h * k3x, fy + h * k3y)
    w = h / 6.0
    nx = fx + w * (k1x + 2.0 * (k2x + k3x) + k4x)
    ny = fy + w * (k1y + 2.0 * (k2y + k3y) + k4y)
    r = 1.0 / math.sqrt(nx * nx + ny * ny)
    rk4_quadratures(q, w, (a1, b1, c1, d1, e1), (a2, b2, c2, d2, e2), (a3, b3, c3, d3, e3),
                    (a4, b4, c4, d4, e4))
    return nx * r, ny * r


@inline_kernel
def _ell_c(a, b, th, fx, fy):
    """c/omega (eq. 14) and its theta-derivative during slip at (th, f)."""
    C = math.cos(th)
    S = math.sin(th)
    vx = -a * S
    vy = b * C
    c = fx * vx + fy * vy
    # dc/dth = f'.v + f.v' with f' = v - c f and v' = -u_bar
    dc = vx * vx + vy * vy - c * c - (fx * a * C + fy * b * S)
    return c, dc


@kernel
def hermite_root(p0, m0, p1, m1, h, tend):
    """First root in (0, tend] of the cubic Hermite interpolant on [0, h].

    Requires p(0) > 0 >= p(tend) (bisection on the cubic).
    """
    lo = 0.0
    hi = tend / h
    for _ in range(60):
        t = 0.5 * (lo + hi)
        t2 = t * t
        t3 = t2 * t
        p = (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * h * m0 + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * h * m1
        if p > 0.0:
            lo = t
        else:
            hi = t
        if hi - lo < 1e-15:
            break
    return 0.5 * (lo + hi) * h


@kernel
def hermite_min(p0, m0, p1, m1, h):
    """Minimum on [0, h] of the cubic Hermite interpolant: (t, p(t))."""
    # p(t) = A t^3 + B t^2 + C t + D on t in [0, 1]
    A = 2 * p0 + h * m0 - 2 * p1 + h * m1
    B = -3 * p0 - 2 * h * m0 + 3 * p1 - h * m1
    Cc = h * m0
    best_t = 0.0
    best = p0
    if p1 < best:
        best = p1
        best_t = 1.0
    # p'(t) = 3A t^2 + 2B t + C
    qa = 3.0 * A
    qb = 2.0 * B
    if abs(qa) < 1e-300:
        cand1 = -Cc / qb if qb != 0.0 else -1.0
        cand2 = -1.0
    else:
        disc = qb * qb - 4.0 * qa * Cc
        if disc < 0.0:
            cand1 = -1.0
            cand2 = -1.0
        else:
            sq = math.sqrt(disc)
            cand1 = (-qb + sq) / (2.0 * qa)
            cand2 = (-qb - sq) / (2.0 * qa)
    for t in (cand1, cand2):
        if 0.0 < t < 1.0:
            p = ((A * t + B) * t + Cc) * t + p0
            if p < best:
                best = p
                best_t = t
    return best_t * h, best


@kernel
def ell_slip(a, b, th0, fx, fy, th_max, hmax, stop, out):
    """Integrate the slip phase from ``th0`` with force ``(fx, fy)``.

    Runs to ``th_max``, or, if ``stop``, to the slip-to-stick transition
    where c (eq. 14) falls to zero, located by Hermite interpolation and
    landed on by a partial step plus Newton corrections.

    out (10,): [theta_end, fx, fy, I_uc, I_us, I_vs, I_vc, I_c, c_min,
    event] with I_* the integrals of f_u cos, f_u sin, f_v sin, f_v cos and c
    over the slip, c_min the minimum of c (Hermite-refined) and event 1.0 if
    the slip-to-stick transition was found.
    """
    q = np.zeros(5)
    c, dc = _ell_c(a, b, th0, fx, fy)
    th, y, cmin, event = slip_loop(_cart_step, _cart_c, _cart_commit, (a, b), th0, (fx, fy), c, dc, th_max,
                                   hmax, stop, q)
    out[0] = th
    out[1] = y[0]
    out[2] = y[1]
    for j in range(5):
        out[3 + j] = q[j]
    out[8] = cmin
    out[9] = event


@inline_kernel
def _cart_step(p, th, h, y, q):
    """:func:`slip_loop`'s step of :func:`ell_slip`: RK4 of the force ``y = (fx, fy)``."""
    return _ell_rk4(p[0], p[1], th, h, y[0], y[1], q)


@inline_kernel
def _cart_c(p, th, y):
    """:func:`slip_loop`'s slip rate of :func:`ell_slip`."""
    return _ell_c(p[0], p[1], th, y[0], y[1])


@inline_kernel
def _cart_commit(y):
    return y


@inline_kernel
def slip_loop(step, cfun, commit, p, th0, y, c, dc, th_max, hmax, stop, q):
    """The slip-phase integration of :func:`ell_slip` and ``contact._ellipse_rel_kernels.rel_slip``.

    Fixed RK4 steps of at most ``hmax`` from ``th0`` to ``th_max`` or, if ``stop``, to the
    slip-to-stick transition where ``c`` (eq. 14) falls to zero: located by Hermite
    interpolation (also a dip below zero inside a step, grazing slip) and landed on by a
    partial step plus Newton corrections.  The two kernels differ only in their state ``y`` and
    functions (compile-time constants): ``step(p, th, h, y, q)`` the candidate after a step of
    ``h`` (``q`` (5,) quadratures, in/out), ``cfun(p, th, y1)`` ``(c, dc/dth)`` at a candidate,
    ``commit(y1)`` the state a candidate becomes.  ``c, dc`` at the start are given.  Returns
    ``(theta_end, y_end, c_min, event)`` (``event`` 1.0 if the transition was found).
    """
    span = th_max - th0
    n = int(math.ceil(span / hmax))
    if n < 1:
        n = 1
    h = span / n
    qs = np.zeros(5)
    th = th0
    cmin = c
    event = 0.0
    for i in range(n):
        for j in range(5):
            qs[j] = q[j]
        y1 = step(p, th, h, y, q)
        th1 = th0 + (i + 1) * h
        c1, dc1 = cfun(p, th1, y1)
        hit = False
        tend = h
        if stop and c > 0.0:
            if c1 <= 0.0:
                hit = True
            elif dc < 0.0 and dc1 > 0.0:
                # c may dip below zero inside the step (grazing slip)
                tm, pm = hermite_min(c, dc, c1, dc1, h)
                if pm <= 0.0:
                    hit = True
                    tend = tm
        if hit:
            tau = hermite_root(c, dc, c1, dc1, h, tend)
            for _ in range(3):
                for j in range(5):
                    q[j] = qs[j]
                ye = step(p, th, tau, y, q)
                ce, dce = cfun(p, th + tau, ye)
                if dce >= 0.0:
                    break
                corr = ce / dce
                tau -= corr
                if abs(corr) < 1e-15:
                    break
            for j in range(5):
                q[j] = qs[j]
            y = commit(step(p, th, tau, y, q))
            th = th + tau
            event = 1.0
            cmin = min(cmin, 0.0)
            break
        if c1 < cmin or (dc < 0.0 and dc1 > 0.0):
            tm, pm = hermite_min(c, dc, c1, dc1, h)
            if pm < cmin:
                cmin = pm
        th = th1
        y = commit(y1)
        c = c1
        dc = dc1
    return th, y, cmin, event


@kernel
def ell_stick_exit(a, b, ths, fx, fy):
    """End of a stick phase that starts tangentially at the slip-to-stick angle.

    In stick f(th) = u_bar(th) + d with d = f_s - u_bar(ths).  The
    stick-to-slip transition solves |u_bar(th) + d| = 1 (Section 2.2.1);
    with z = exp(i th) this is the quartic
    ``A z^4 + B z^3 + C z^2 + conj(B) z + A = 0``.  The start is a double
    root (f_s on the circle, f_s . v = 0), deflated exactly; the exit is the
    first remaining root after ``ths``, polished by Newton's method on the
    real equation.  Returns the exit angle in (ths, ths + 2 pi).
    """
    dx = fx - a * math.cos(ths)
    dy = fy - b * math.sin(ths)
    A = 0.25 * (a * a - b * b)
    C0 = 0.5 * (a * a + b * b) + dx * dx + dy * dy - 1.0
    best = stick_exit_roots(_stick_g, a, b, 0.0, 0.0, dx, dy, A, complex(a * dx, -b * dy), C0, ths)
    # Validity: the force must stay in the disk during the stick phase.  Near
    # the full-slip boundary the exit is a near-double root at dl ~ 0+ that
    # round-off can move to 2 pi - 0, which would select the re-entry root:
    # then g > 0 at the middle of the candidate stick phase, and the stick
    # phase has (to round-off) zero length.
    g, _ = _stick_g(a, b, 0.0, 0.0, dx, dy, ths + 0.5 * best)
    if best > 1e-6 and g > 1e-12:
        best = 0.0
    return ths + best


@inline_kernel
def _stick_g(a, b, am1, bm1, dx, dy, th):
    """``g = |u_bar + d|^2 - 1`` and ``dg/dth`` in a stick phase (``am1``, ``bm1`` unused: the
    signature of ``stick_exit_roots``' function)."""
    ux = a * math.cos(th) + dx
    uy = b * math.sin(th) + dy
    g = ux * ux + uy * uy - 1.0
    dg = 2.0 * (-ux * a * math.sin(th) + uy * b * math.cos(th))
    return g, dg


@inline_kernel
def stick_exit_roots(stick_g, a, b, am1, bm1, dx, dy, A, B, C0, ths):
    """The first root after ``ths`` of ``A z^4 + B z^3 + C0 z^2 + conj(B) z + A = 0`` (``z = exp(i th)``,
    ``A`` real, ``B`` complex), ``z = exp(i ths)`` a double root: the angle [rad] past ``ths``.

    The double root is deflated exactly, the remaining quadratic solved by the stable formula,
    each root polished by Newton's method on the real equation ``stick_g(a, b, am1, bm1, dx, dy,
    th) = (g, dg/dth)`` (at most 4 steps, none above 0.1 rad): ``ell_stick_exit`` (Cartesian
    ``g``) and ``contact._ellipse_rel_kernels.rel_stick_exit`` (``g`` from small terms) differ
    only in ``stick_g`` and the coefficients' form.  10 when no root was found.
    """
    z2 = complex(math.cos(ths), math.sin(ths))
    # synthetic division by (z - z2) twice (the remainders, which involve the
    # coefficient conj(B), vanish at the double root and are not needed)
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
        # stable quadratic formula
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
        # Newton on g(th)
        for _ in range(4):
            g, dg = stick_g(a, b, am1, bm1, dx, dy, th)
            if dg == 0.0:
                break
            st = g / dg
            if abs(st) > 0.1:
                break
            th -= st
        dl = (th - ths) % twopi
        if dl < best:
            best = dl
    return best


@kernel
def ell_stick_integrals(a, b, ths, the, dx, dy, out):
    """Fourier integrals of the stick force f = u_bar + d over [ths, the].

    out (4,): integrals of f_u cos, f_u sin, f_v sin, f_v cos (closed form).
    """
    D = the - ths
    s2 = math.sin(2 * the) - math.sin(2 * ths)
    icc = 0.5 * D + 0.25 * s2
    iss = 0.5 * D - 0.25 * s2
    isc = 0.5 * (math.sin(the) ** 2 - math.sin(ths) ** 2)
    ic = math.sin(the) - math.sin(ths)
    i_s = math.cos(ths) - math.cos(the)
    out[0] = a * icc + dx * ic
    out[1] = a * isc + dx * i_s
    out[2] = b * iss + dy * i_s
    out[3] = b * isc + dy * ic


@inline_kernel
def half_cycle_out(out, the, st, sl):
    """``out[1:9]`` of a half-cycle map (:func:`ell_half_cycle`, ``contact._ellipse_rel_kernels.
    rel_half_cycle``): the stick exit ``the``, the slip's end and the stick (``st``) plus slip
    (``sl``, the ``ell_slip`` layout) integrals, the slip-rate integral and the event flag."""
    out[1] = the
    out[2] = sl[0]
    out[3] = st[0] + sl[3]
    out[4] = st[1] + sl[4]
    out[5] = st[2] + sl[5]
    out[6] = st[3] + sl[6]
    out[7] = sl[7]
    out[8] = sl[9]


@kernel
def ell_half_cycle(a, b, beta, hmax, out):
    """Stick-slip half-cycle map from a stick start.

    A stick phase starts (slip-to-stick, c = 0) with f the outward unit
    normal of the ellipse at th2, the only force with |f| = 1 and c = 0
    whose stick is consistent.  The start is parametrised by the direction
    ``beta`` of that normal, ``f = (cos beta, sin beta)``, with
    ``tan th2 = (b/a) tan beta``: for nearly 1D motion th2 ~ (b/a)^2 while
    beta ~ b/a, so beta keeps the precision that th2 would lose.  Finds the
    stick-to-slip exit, then slips until c = 0.

    out (12,): [beta' (direction of f at the next stick start, ~beta + pi),
    th_exit, th2', I_uc, I_us, I_vs, I_vc, I_c, event, f_exit_x, f_exit_y,
    th2] over the half cycle [th2, th2'].
    """
    fx = math.cos(beta)
    fy = math.sin(beta)
    th2 = math.atan2(b * fy, a * fx)
    C = math.cos(th2)
    S = math.sin(th2)
    the = ell_stick_exit(a, b, th2, fx, fy)
    dx = fx - a * C
    dy = fy - b * S
    st = np.empty(4)
    ell_stick_integrals(a, b, th2, the, dx, dy, st)
    ex = a * math.cos(the) + dx
    ey = b * math.sin(the) + dy
    r = 1.0 / math.sqrt(ex * ex + ey * ey)
    ex *= r
    ey *= r
    sl = np.empty(10)
    ell_slip(a, b, the, ex, ey, the + 8.0 * math.pi, hmax, True, sl)
    out[0] = math.atan2(sl[2], sl[1])
    half_cycle_out(out, the, st, sl)
    out[9] = ex
    out[10] = ey
    out[11] = th2

