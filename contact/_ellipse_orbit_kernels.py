"""Fixed points of the half-cycle maps of steady elliptical motion (private kernels).

The iterations of ``contact.ellipse`` (Section 3): Newton's method for the
full-slip orbit and the accelerated plain iteration for the stick-slip orbit,
on top of the half-cycle kernels of ``contact._ellipse_kernels`` (Cartesian)
and ``contact._ellipse_rel_kernels`` (rotating frame).  ``contact.ellipse``
keeps the bracketing fallback (scipy), the regime logic and the results.
"""

from __future__ import annotations

import math

from ._ellipse_kernels import ell_half_cycle, ell_slip
from ._ellipse_rel_kernels import rel_half_cycle, rel_slip
from ._jit import inline_kernel, kernel

COARSE = 4.0  # root finding runs on a 4x coarser step, then is polished


@inline_kernel
def hmax(a):
    """RK4 step of the slip ODE; the error falls as h^4 (about 1e-10 here)."""
    return min(math.pi / 1024.0, 0.25 / max(a, 1e-300))


@inline_kernel
def wrap_half(x):
    """Reduce an angle modulo pi to (-pi/2, pi/2] (half-period symmetry)."""
    return x - math.pi * math.floor(x / math.pi + 0.5)


@kernel
def circle_guess(a, b):
    """Slip angle of the circle of rms radius ``r`` (eq. 19): ``acos(1/r) = atan(sqrt(r^2 - 1))``.

    ``r^2 - 1`` is formed from ``a - 1`` and ``b - 1`` (no cancellation near
    ``a = b = 1``); 0 if ``r <= 1``.
    """
    d = 0.5 * ((a - 1.0) * (a + 1.0) + (b - 1.0) * (b + 1.0))
    return math.atan(math.sqrt(d)) if d > 0.0 else 0.0


@kernel
def zone(a, b):
    """Half-width of the angle zone around 0 where the curvature radius <= 1 (-1: none).

    ``sin^2 = ((ab)^(2/3) - b^2) / (a^2 - b^2)``, the numerator as
    ``b^2 expm1((2/3) ln a - (4/3) ln b)`` where that is small (no
    cancellation near ``a = b = 1``).
    """
    if b == 0.0:
        return 0.0
    x = (2.0 / 3.0) * math.log1p(a - 1.0) - (4.0 / 3.0) * (math.log1p(b - 1.0) if b > 0.5 else math.log(b))
    num = b * b * math.expm1(x) if x < 1.0 else (a * b) ** (2.0 / 3.0) - b * b
    den = (a - b) * (a + b)
    if num <= 0.0 or den <= 0.0:
        return -1.0
    return math.asin(math.sqrt(min(1.0, num / den)))


@kernel
def corner(a, b):
    """Near ``a = b = 1``: the rotating-frame kernels (``contact._ellipse_rel_kernels``).

    There the force stays close to the phase direction and every deciding
    quantity is small; elsewhere, in particular for nearly one-dimensional
    motion (the force close to an axis during slip, where the rotating frame
    would cancel), the Cartesian kernels of ``contact._ellipse_kernels``
    (which are also 2-3x cheaper: no trigonometric call per RK4 stage).  For
    ``a - 1 < 1e-6`` the slip phases are so short that the force stays near
    the phase direction unless ``b`` is tiny.
    """
    return abs(a - 1.0) + abs(b - 1.0) < 0.5 or (a - 1.0 < 1e-6 and b >= 0.01)


@kernel
def half_cycle_residual(a, b, phi, h, out):
    """Residual of the full-slip half-cycle map from the slip angle ``phi``, step ``h``.

    The angle from ``-f(0)`` to ``f(pi)`` (``psi(pi) - psi(0)`` in the
    rotating frame, see :func:`corner`), also written to ``out[10]``;
    ``out`` (11,) gets the orbit record of ``rel_slip`` / ``ell_slip``.
    """
    if corner(a, b):
        rel_slip(a, b, 0.0, phi, math.pi, h, False, out)
    else:
        fx = math.cos(phi)
        fy = math.sin(phi)
        ell_slip(a, b, 0.0, fx, fy, math.pi, h, False, out)
        out[10] = math.atan2(-fx * out[2] + fy * out[1], -fx * out[1] - fy * out[2])
    return out[10]


@kernel
def full_slip_orbit(a, b, out):
    """Fixed point of the full-slip half-cycle map: returns ``(phi0, evaluations, residual)``.

    ``phi0`` is the slip angle at ``th = 0`` (the force ``(cos phi0, sin
    phi0)``) and the residual of the half-cycle map
    (:func:`half_cycle_residual`; relative precision near ``a = b = 1``);
    ``out`` (11,) holds the record of the orbit.  Newton's method
    with the exact derivative ``expm1(-int c dth)`` of the variational
    equation, from the circle guess, on the coarse step, then on the fine
    step; it stops when the Newton step falls below ``1e-13 |phi0|`` (the
    result is that close to the fixed point).
    """
    phi = circle_guess(a, b)
    it = 0
    res = math.inf
    hf = hmax(a)
    for stage in range(2):
        h = COARSE * hf if stage == 0 else hf
        rtol = 1e-9 if stage == 0 else 1e-13
        kmax = 60 if stage == 0 else 8
        for _ in range(kmax):
            res = half_cycle_residual(a, b, phi, h, out)
            it += 1
            d = math.expm1(-out[7])  # d(res)/d(phi0) = exp(-int c) - 1
            if not math.isfinite(res):
                break
            step = -res / d if d < 0.0 else res  # plain map iteration where c <= 0
            if abs(step) > 0.5:
                step = math.copysign(0.5, step)
            if abs(step) <= rtol * abs(phi) or res == 0.0:
                break
            phi = phi + step
    return phi, it, res


@inline_kernel
def _half_cycle_map(a, b, beta, h, corner, out):
    """``T(beta) - beta`` (NaN: never stuck again within four cycles, i.e. full slip)."""
    if corner:
        rel_half_cycle(a, b, beta, h, out)
    else:
        ell_half_cycle(a, b, beta, h, out)
    if out[8] == 0.0:
        return math.nan
    return wrap_half(out[0]) - beta


@kernel
def stick_slip_orbit(a, b, corner, out):
    """Fixed point of the stick-slip half-cycle map: ``(found, evaluations, residual)``.

    The map ``T: beta -> (direction of f at the next stick start) - pi``, with
    ``beta`` the direction of the force at a stick start (``ell_half_cycle``,
    or ``rel_half_cycle`` if ``corner``), is what cycling does, so plain
    iteration converges to the physical (attracting) steady state from
    anywhere; it is accelerated by secant steps once two iterates lie on a
    smooth branch (near a = 1 plain iteration would take thousands of
    cycles).  ``T`` may jump where a slip phase grazes c = 0; a secant step
    that does not reduce the residual falls back to plain iteration.  At the
    noise floor of the map (~1e-11 near b_crit for large a) the iterates
    cycle: the iteration stops once the best is acceptable.  Runs on a coarse
    step, then on the fine step.  ``out`` (13,) gets the half cycle of the
    result; ``found`` is False if the iteration runs into full slip or does
    not converge.
    """
    count = 0
    hf = hmax(a)
    zmax = zone(a, b)
    if zmax < 0.0:
        return False, count, math.nan
    beta = 0.0
    if zmax > 0.0:
        bmax = math.atan2(a * math.sin(zmax), b * math.cos(zmax))
        for stage in range(2):
            h = COARSE * hf if stage == 0 else hf
            tol = 1e-12 if stage == 0 else 1e-14
            have_prev = False
            pb = 0.0
            pg = 0.0
            bb = 0.0
            bg = math.inf
            stale = 0
            for _ in range(300):
                g = _half_cycle_map(a, b, beta, h, corner, out)
                count += 1
                if math.isnan(g):
                    return False, count, math.nan
                if abs(g) < abs(bg):
                    bb = beta
                    bg = g
                    stale = 0
                else:
                    stale += 1
                if abs(g) <= tol or (stale >= 12 and abs(bg) < 1e-10):
                    break
                nxt = wrap_half(beta + g)  # plain iteration (physical cycling)
                if have_prev and abs(g) < 0.05 and abs(pg) < 0.05 and g != pg:
                    sec = beta - g * (beta - pb) / (g - pg)
                    if abs(g) < abs(pg) and abs(sec) <= bmax:
                        nxt = sec
                    elif abs(g) >= abs(pg):
                        nxt = wrap_half(bb + bg)
                have_prev = True
                pb = beta
                pg = g
                if abs(nxt - beta) < 1e-17:
                    break
                beta = nxt
            beta = bb
    res = _half_cycle_map(a, b, beta, hf, corner, out)
    count += 1
    if math.isnan(res) or not abs(res) < 1e-9:
        return False, count, res  # no stick-slip fixed point: the iteration drifts to full slip
    # a genuine half-period orbit sticks again after about half a cycle; near
    # the full-slip boundary a slip phase can graze past the next stick zone
    # and the wrapped map then has spurious fixed points spanning whole cycles
    if round((out[2] - out[11]) / math.pi) != 1:
        return False, count, res
    return True, count, res


@kernel
def full_slip_orbit_robust(a, b, out):
    """:func:`full_slip_orbit`, with a bracketing fallback where Newton fails.

    Near a = 1 and just above b_crit the half-cycle map is so weakly
    contracting that Newton's method from the circle guess can fail; then the
    stable fixed point (residual decreasing through zero) is bracketed on a
    scan of the slip angle over ``[-pi/2, pi/2]`` (360 cells) and found by
    bisection to the last bit.  Returns ``(phi0, evaluations, residual)``.
    """
    phi, it, res = full_slip_orbit(a, b, out)
    if abs(res) < 1e-10:
        return phi, it, res
    hf = hmax(a)
    lo = -0.5 * math.pi
    rlo = half_cycle_residual(a, b, lo, hf, out)
    it += 1
    for k in range(1, 361):
        hi = -0.5 * math.pi + k * (math.pi / 360.0)
        rhi = half_cycle_residual(a, b, hi, hf, out)
        it += 1
        if rlo > 0.0 >= rhi and rlo - rhi < 1.0:
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if mid <= lo or mid >= hi:
                    break
                rm = half_cycle_residual(a, b, mid, hf, out)
                it += 1
                if rm > 0.0:
                    lo = mid
                else:
                    hi = mid
            r = half_cycle_residual(a, b, hi, hf, out)
            return hi, it + 1, r
        lo = hi
        rlo = rhi
    phi, it2, res = full_slip_orbit(a, b, out)
    return phi, it + it2, res
