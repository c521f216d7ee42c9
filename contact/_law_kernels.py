"""Numba kernels of the 2D stick-slip contact law (private; shipped inside the contact FMU).

Conventions (see ``contact.law`` for the public, validated wrappers):

* ``f`` is the elastic force on the ground, ``f = k (u - w)`` [N], with the
  Coulomb limit ``|f| <= F`` where ``F = mu * normal_load`` [N].
* Between two samples the relative displacement ``u`` moves on a straight
  line.  For an isotropic stiffness the slip on that segment is integrated in
  closed form (exact); for an anisotropic stiffness the stick part and the
  stick-to-slip crossing are exact and the slip part uses an implicit
  (backward-Euler) return mapping of the flow rule ``dw = lambda f/|f|``.

Every kernel takes plain floats / arrays and writes into ``out`` arrays.
Segment helpers return tuples ``(fx, fy, slip)`` where ``slip = |Delta w|``
[m] is the length slipped by the contact point on the segment; the energy
dissipated on the segment is ``F * slip`` [J].

Public kernels (used by ``contact.law``, the oscillator kernels, the contact
FMU): :func:`segment_iso`, :func:`segment_aniso`, :func:`return_map`,
:func:`path_iso`, :func:`path_iso_force`, :func:`path_aniso`, :func:`path_batch`; the one
path loop :func:`path_loop` (:func:`run_path`) takes the segment kernel (``segment_iso``, or
:func:`segment_substeps` of ``segment_aniso`` / ``_law_safe_kernels.segment_aniso_safe``).
This module imports only ``contact._jit`` and ``contact._stiffness_kernels``, numpy and
numba.  The elliptical-motion kernels of Section 3 are in ``contact._ellipse_kernels``.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_kernel, kernel, parallel_kernel, prange
from ._stiffness_kernels import stiffness_eig


@inline_kernel
def _log1p_neg(x):
    """``log(1 + x)`` for ``-1 < x <= 0``; Taylor polynomial above -1e-2."""
    if x > -1e-2:
        return x * (1.0 - x * (0.5 - x * (1.0 / 3.0 - x * (0.25 - x * (0.2 - x * (
            1.0 / 6.0 - x * (1.0 / 7.0 - x * 0.125)))))))
    return math.log(1.0 + x)


@inline_kernel
def _seg_iso(fx, fy, dux, duy, k, F, iF, Fk):
    """Core of :func:`segment_iso`: returns ``(fx, fy, lin, q)``.

    The slipped length is ``lin + (F / k) * log1p(q)`` (``-1/2 <= q <= 0``);
    keeping the logarithm out lets path kernels that only need the total
    energy accumulate ``prod(1 + q)`` instead (one ``log`` per ~500 slip
    steps rather than one per step).  ``iF = 1/F`` and ``Fk = F/k`` are
    passed in so that path loops compute them once.

    Works in the paper's dimensionless variables (force / F, displacement
    * k / F), so that no square of a force can overflow or underflow.

    Along a straight segment of direction ``e`` the angle ``psi`` between
    ``f`` and ``e`` obeys ``d psi / d sigma = -sin psi`` during slip, with
    ``sigma = k s / F`` (``s`` the path length).  Hence
    ``tan(psi/2) = tan(psi_0/2) exp(-sigma)``, and the length slipped is
    ``(F/k) [sigma - ln((1 + t_0^2)/(1 + t^2))]`` with ``t = tan(psi/2)``.

    Requires ``F > 0`` (callers handle ``F <= 0``: no force).
    """
    slip = 0.0
    gx = fx * iF
    gy = fy * iF
    g2 = gx * gx + gy * gy
    if g2 > 1.0 + 4e-14:
        # slip limit dropped below the current force: instantaneous slip
        # along f (radial return; exact for isotropic k).  The tolerance
        # keeps round-off of |f| = F from taking (mispredicting) this branch.
        # (|f| > 1e150 F overflows g2: slip and energy become inf, which the
        # wrappers report; the FMU's initialization rejects it, error 3)
        gn = math.sqrt(g2)
        slip = Fk * (gn - 1.0)
        gx = gx / gn
        gy = gy / gn
        fx = F * gx
        fy = F * gy
        g2 = 1.0
    if dux == 0.0 and duy == 0.0:
        return fx, fy, slip, 0.0
    kF = k * iF
    # trial force; its dimensionless form decides stick (|t| <= 1 up to the
    # round-off of a force on the circle, so that zero-length segments stick)
    sfx = fx + k * dux
    sfy = fy + k * duy
    tx = sfx * iF
    ty = sfy * iF
    if tx * tx + ty * ty <= 1.0 + 4e-14:
        return sfx, sfy, slip, 0.0  # stick over the whole segment
    vx = dux * kF  # dimensionless increment (may overflow: see _slip_iso)
    vy = duy * kF
    nfx, nfy, lin, q = _slip_iso(fx, fy, gx, gy, g2, dux, duy, vx, vy, k, F, Fk)
    return nfx, nfy, slip + lin, q


@inline_kernel
def _moebius(gx, gy, ex, ey, sD, sigma, F, Fk):
    """Slip over dimensionless length ``sigma`` from the crossing point.

    ``g = f/F`` at the segment start, ``e`` the unit direction, ``sD`` the
    cosine of the angle between ``e`` and the force at the crossing.
    Returns ``(fx, fy, lin, q)`` as :func:`_seg_iso`.
    """
    # At the crossing x0 = cos psi0 = sD and y0 = sin psi0 = e x g.
    # tan(psi/2) = tan(psi0/2) E with E = exp(-sigma) is, for the unit
    # vector z = x + i y, the Moebius map z1 = ((1+E) z + 1-E)/((1-E) z + 1+E),
    # which on |z| = 1 reduces to
    #   z1 = (B + A x0 + 2 i E y0) / (A + B x0),  A = 1 + E^2, B = 1 - E^2:
    # one division on the force's dependency chain.
    # exp(-sigma) - 1 carries an absolute error ~1e-16, which is all that
    # matters below (the force and the slipped length are O(1) sums).
    em = math.exp(-sigma) - 1.0  # E - 1
    E = 1.0 + em
    B = -em * (2.0 + em)  # 1 - E^2
    A = 2.0 - B
    x0 = sD
    y0 = ex * gy - ey * gx
    r = F / (A + B * x0)
    cf = (B + A * x0) * r
    sf = 2.0 * E * y0 * r
    nfx = cf * ex - sf * ey
    nfy = cf * ey + sf * ex
    # slipped length (F/k) [sigma - ln((1 + t0^2)/(1 + t1^2))]
    #   = (F/k) [sigma + ln(1 - B (1 - x0) / 2)]
    # 1 - x0 has an absolute error ~1e-16, so q keeps an error ~1e-16 * B
    return nfx, nfy, Fk * sigma, -0.5 * B * (1.0 - x0)


@inline_kernel
def _moebius_on(gx, gy, vx, vy, pv, L2):
    """:func:`_moebius` for continuing slip, dimensionless (``F = 1``), one division.

    ``g`` is on the unit circle, ``v`` the dimensionless increment with
    ``|v|^2 = L2`` and ``pv = g . v > 0``: the crossing is at the segment
    start, ``sigma = L``, ``x0 = pv / L``, ``y0 = (v x g) / L``.  Over the
    common denominator ``L (A L + B pv)`` the map of :func:`_moebius` needs a
    single division (and ``1/L`` only for ``q``, dead code where the energy is
    not tracked).  Returns ``(gx, gy, L, q)``.
    """
    L = math.sqrt(L2)
    em = math.exp(-L) - 1.0  # E - 1
    E = 1.0 + em
    B = -em * (2.0 + em)  # 1 - E^2
    A = 2.0 - B
    c = B * L + A * pv                    # L (B + A x0)
    s2 = 2.0 * E * (vx * gy - vy * gx)    # 2 E L y0
    rD = 1.0 / ((B * L) * pv + A * L2)    # 1 / (L^2 (A + B x0)); one fma after pv
    nx = (c * vx - s2 * vy) * rD
    ny = (c * vy + s2 * vx) * rD
    return nx, ny, L, -0.5 * B * (1.0 - pv / L)


@inline_kernel
def crossing(p, c):
    """``(sD, s)``: the dimensionless length ``s`` from ``g`` along the unit direction ``e`` to
    the slip circle, ``|g + s e| = 1`` (the positive root, stable form), with ``p = g . e``,
    ``c = 1 - |g|^2`` (clipped at 0) and ``sD = sqrt(p^2 + c)``."""
    if c < 0.0:
        c = 0.0
    sD = math.sqrt(p * p + c)
    if p > 0.0:
        s = c / (p + sD)
    else:
        s = sD - p
    return sD, s


@inline_kernel
def _slip_iso(fx, fy, gx, gy, g2, dux, duy, vx, vy, k, F, Fk):
    """Slip part of :func:`_seg_iso`: the trial force ``g + v`` is outside.

    ``g = f / F`` (``|g| <= 1``), ``v = k du / F``.  Returns
    ``(fx, fy, lin, q)`` as :func:`_seg_iso`.

    Scale-invariant: for ``|v| > 1e150`` (where ``|v|^2`` would overflow, or
    ``v`` itself did) the direction comes from ``du`` and the segment is
    :func:`_slip_huge`, its exact limit.
    """
    L2 = vx * vx + vy * vy
    if not L2 < 1e300:  # also inf; NaN input stays NaN in the branch
        return _slip_huge(fx, fy, gx, gy, g2, dux, duy, F, Fk)
    L = math.sqrt(L2)
    iL = 1.0 / L
    ex = vx * iL
    ey = vy * iL
    p = gx * ex + gy * ey
    c = 1.0 - g2
    if c <= 1e-14 and p > 0.0:
        # continuing slip: f is on the circle (to 1e-14, i.e. round-off of the
        # previous slip update, which must not flip this branch) and the
        # segment points outward, so the crossing is at s = 0.  This branch
        # keeps sigma off the force's dependency chain (speed), same result.
        sD = p
        sigma = L
    else:
        sD, s = crossing(p, c)
        if s >= L:
            # the crossing lies beyond the segment: it sticks throughout (the
            # trial test can miss this by round-off when f starts on the
            # circle and the segment is tiny)
            return fx + k * dux, fy + k * duy, 0.0, 0.0
        sigma = L - s
    return _moebius(gx, gy, ex, ey, sD, sigma, F, Fk)


@kernel
def _slip_huge(fx, fy, gx, gy, g2, dux, duy, F, Fk):
    """:func:`_slip_iso` for a dimensionless length ``|k du / F| > 1e150``.

    Beyond the crossing at dimensionless length ``s`` the slip runs over
    ``sigma = L - s > 1e150``, so ``exp(-sigma) = 0`` in :func:`_moebius`:
    the force ends at ``F e`` (``e = du / |du|``) exactly, the slipped
    length is ``|du| - (F/k) s`` and ``q = -(1 - x0)/2``.  Norms by
    ``hypot`` (no square overflows); a NaN input gives NaN.
    """
    dn = math.hypot(dux, duy)
    ex = dux / dn
    ey = duy / dn
    p = gx * ex + gy * ey
    sD, s = crossing(p, 1.0 - g2)
    return F * ex, F * ey, dn - Fk * s, -0.5 * (1.0 - sD)


@inline_kernel
def segment_iso(fx, fy, dux, duy, k, F):
    """Exact update of the force over one straight segment, isotropic ``k``.

    Parameters are the force ``(fx, fy)`` [N] at the start of the segment,
    the displacement increment ``(dux, duy)`` [m], the scalar stiffness ``k``
    [N/m] and the slip limit ``F`` [N].  Returns ``(fx, fy, slip)`` with
    ``slip`` the length slipped by the contact point [m] (energy ``F*slip``).
    See :func:`_seg_iso` for the closed form.
    """
    if F <= 0.0:
        d2 = dux * dux + duy * duy
        return 0.0, 0.0, math.sqrt(d2) if d2 < 1e300 else math.hypot(dux, duy)
    Fk = F / k
    nfx, nfy, lin, q = _seg_iso(fx, fy, dux, duy, k, F, 1.0 / F, Fk)
    if q != 0.0:
        lin += Fk * _log1p_neg(q)
    return nfx, nfy, lin


@inline_kernel
def return_map(tx, ty, c, s, k1, k2, F):
    """Backward-Euler return mapping ``f + gamma K f = t``, ``|f| = F``.

    ``K = Q diag(k1, k2) Q^T`` with ``Q = [[c, -s], [s, c]]``.  Called with
    dimensionless forces (``F = 1``): ``gamma`` [m/N] is unchanged by that
    scaling, the slipped length is ``gamma * F``.  The scalar
    equation ``sum_i t_i^2 / (1 + gamma k_i)^2 = F^2`` is convex and
    decreasing in ``gamma``; Newton from a lower bound converges
    monotonically.  Returns ``(fx, fy, gamma)``.
    """
    a1 = c * tx + s * ty
    a2 = -s * tx + c * ty
    tn = math.sqrt(tx * tx + ty * ty)
    kmax = k1 if k1 > k2 else k2
    g = (tn / F - 1.0) / kmax  # lower bound of the root
    for _ in range(60):
        d1 = 1.0 / (1.0 + g * k1)
        d2 = 1.0 / (1.0 + g * k2)
        y1 = a1 * d1
        y2 = a2 * d2
        h = y1 * y1 + y2 * y2 - F * F
        # iterates approach the root from below (h > 0); h <= 0 means the
        # root is reached to round-off, which is also all that the step
        # test can resolve (h carries an absolute rounding ~eps F^2)
        if h <= 0.0:
            break
        dh = -2.0 * (y1 * y1 * k1 * d1 + y2 * y2 * k2 * d2)
        if dh == 0.0:
            break
        step = h / dh
        g -= step
        if -step <= 4e-16 * g:
            break
    d1 = 1.0 / (1.0 + g * k1)
    d2 = 1.0 / (1.0 + g * k2)
    y1 = a1 * d1
    y2 = a2 * d2
    # project exactly onto the circle (removes the last round-off)
    r = F / math.sqrt(y1 * y1 + y2 * y2)
    y1 *= r
    y2 *= r
    return c * y1 - s * y2, s * y1 + c * y2, g


@inline_kernel
def segment_aniso(fx, fy, dux, duy, kxx, kxy, kyy, c, s, k1, k2, F):
    """Update over one straight segment for a general SPD stiffness.

    Stick is exact; a segment whose trial force leaves the slip disk is
    closed by one backward-Euler return mapping (closest-point projection in
    the energy norm of ``K^{-1}``), first order in the slip increment.  ``c, s, k1, k2`` are the eigen-decomposition of ``K``.
    Returns ``(fx, fy, slip)``.  A trial force beyond ``1e154 F`` (whose
    square overflows) gives NaN here, at no cost to the common path: see
    ``contact._law_safe_kernels.segment_aniso_safe``.
    """
    if F <= 0.0:
        return 0.0, 0.0, math.sqrt(dux * dux + duy * duy)
    # dimensionless forces (f / F): no square of a force can over/underflow
    iF = 1.0 / F
    slip = 0.0
    gx = fx * iF
    gy = fy * iF
    if gx * gx + gy * gy > 1.0 + 4e-14:
        # load drop: slip with dw parallel to the new force, du = 0
        nx, ny, g = return_map(gx, gy, c, s, k1, k2, 1.0)
        slip += g * F
        fx = F * nx
        fy = F * ny
        gx = nx
        gy = ny
    if dux == 0.0 and duy == 0.0:
        return fx, fy, slip
    kx = kxx * dux + kxy * duy
    ky = kxy * dux + kyy * duy
    tx = gx + kx * iF
    ty = gy + ky * iF
    if tx * tx + ty * ty <= 1.0:
        return fx + kx, fy + ky, slip
    # the backward-Euler return map depends on the trial force only, so the
    # stick part of the segment needs no separate treatment.
    nx, ny, g = return_map(tx, ty, c, s, k1, k2, 1.0)
    slip += g * F
    return F * nx, F * ny, slip


@inline_kernel(fastmath=True)
def _log_product(prod, logacc, q):
    """``prod (1 + q)``, the running product of the slip steps' logarithmic terms, flushed into
    the sum of logarithms ``logacc`` before it can underflow (``prod >= 2^-n``): ``(prod, logacc)``."""
    prod *= 1.0 + q
    if prod < 1e-200:
        logacc += math.log(prod)
        prod = 1.0
    return prod, logacc


@inline_kernel(fastmath=True)
def _iso_fast(u, k, Fi, ux, uy, fx, fy, e, f_out, energy):
    """Force-only loop of :func:`path_iso` (constant slip limit ``Fi``).

    Returns the final ``(ux, uy, fx, fy, e)``.  ``energy`` (a constant at
    each inlined call site, so the compiler drops the dead branch): track the
    dissipated energy ``e``; without it ``e`` is returned unchanged.
    """
    n = u.shape[0]
    # force only: accumulate the energy's logarithmic part as a product
    # (exact to round-off, see _seg_iso), which halves the cost of a
    # slip step.  prod(1 + q) >= 2^-n, flushed before it can underflow.
    lin = 0.0
    logacc = 0.0
    prod = 1.0
    if Fi <= 0.0:
        fx = 0.0
        fy = 0.0
        f_out[:, :] = 0.0
        if n > 0:
            ux = u[n - 1, 0]
            uy = u[n - 1, 1]
    else:
        iF = 1.0 / Fi
        Fk = Fi / k
        kF = k * iF
        # one radial return if the state's force is above the limit; after
        # that |f| <= F (1 + 2e-14) holds at every sample, which the stick
        # test below tolerates, so zero-length segments stick.
        fx, fy, dl, q = _seg_iso(fx, fy, 0.0, 0.0, k, Fi, iF, Fk)
        lin += dl
        # the loop carries the dimensionless force g = f / F (one multiply
        # less on the dependency chain); f = F g is written out
        gx = fx * iF
        gy = fy * iF
        on = gx * gx + gy * gy >= 1.0 - 1e-14  # force on the slip circle
        for i in range(n):
            nx = u[i, 0]
            ny = u[i, 1]
            dx = nx - ux
            dy = ny - uy
            vx = dx * kF  # dimensionless increment
            vy = dy * kF
            ux = nx
            uy = ny
            if on:
                # continuing slip needs no trial force: on the circle the
                # segment slips iff it points outward (g . v > 0) and the
                # trial leaves the disk beyond the stick test's tolerance.
                # |v|^2 >= 1e300 (or inf) goes to _slip_iso's exact limit.
                pv = gx * vx + gy * vy
                L2 = vx * vx + vy * vy
                if pv > 0.0 and 4e-14 < 2.0 * pv + L2 < 1e300:
                    gx, gy, L, q = _moebius_on(gx, gy, vx, vy, pv, L2)
                    if energy:
                        lin += Fk * L
                        prod, logacc = _log_product(prod, logacc, q)
                    f_out[i, 0] = Fi * gx
                    f_out[i, 1] = Fi * gy
                    continue
            tx = gx + vx
            ty = gy + vy
            if tx * tx + ty * ty <= 1.0 + 4e-14:
                gx = tx
                gy = ty
                on = False
            else:
                # dimensionless call: F = 1, k -> k/F (so g + (k/F) du = g + v)
                gx, gy, dl, q = _slip_iso(gx, gy, gx, gy, gx * gx + gy * gy, dx, dy,
                                          vx, vy, kF, 1.0, Fk)
                on = dl > 0.0
                if energy:
                    lin += dl
                    prod, logacc = _log_product(prod, logacc, q)
            f_out[i, 0] = Fi * gx
            f_out[i, 1] = Fi * gy
        fx = Fi * gx
        fy = Fi * gy
        if energy:
            e += Fi * (lin + Fk * (logacc + math.log(prod)))
    return ux, uy, fx, fy, e


@kernel(fastmath=True)
def path_iso(u, k, F, state, f_out, slip_out, energy_out, sliding_out):
    """Force along a sampled path, isotropic stiffness (exact).

    u : (N, 2) displacement samples [m]; the path runs on straight lines
        from ``(state[0], state[1])`` through ``u[0], u[1], ...``.
    k : scalar stiffness [N/m].
    F : (M,) slip limit [N]; ``M == 1`` (constant) or ``M == N`` (value on
        the segment that ends at sample i).
    state : (5,) in/out ``[u_x, u_y, f_x, f_y, energy]``: last committed
        displacement, force and cumulative dissipated energy [J].
    f_out : (N, 2) force on the ground after each sample [N].
    slip_out : (N,) or (0,) slip length of each segment [m].
    energy_out : (N,) or (0,) cumulative dissipated energy [J].
    sliding_out : (N,) or (0,) uint8, 1 where the segment ended slipping.

    A non-finite sample of ``u`` makes the force NaN from there to the end
    of the path (every branch propagates it), so the force-only caller can
    validate ``u`` by looking at the final state instead of a separate pass.
    """
    n = u.shape[0]
    if F.shape[0] == 1 and not (slip_out.shape[0] == n or energy_out.shape[0] == n or sliding_out.shape[0] == n):
        ux, uy, fx, fy, e = _iso_fast(u, k, F[0], state[0], state[1], state[2], state[3], state[4], f_out, True)
        _put_state(state, ux, uy, fx, fy, e)
    else:
        run_path(segment_iso, k, u, F, state, f_out, slip_out, energy_out, sliding_out)


@inline_kernel
def _put_state(state, ux, uy, fx, fy, e):
    """Write the 2D path state (5,) ``[u_x, u_y, f_x, f_y, energy]`` (straight-line: inlined)."""
    state[0] = ux
    state[1] = uy
    state[2] = fx
    state[3] = fy
    state[4] = e


@kernel(fastmath=True)
def path_iso_force(u, k, F, state, f_out):
    """Force along a sampled path, isotropic stiffness, constant slip limit: force only.

    The loop of :func:`path_iso` without the energy bookkeeping (for callers that return only
    the force: ``Contact2D.simulate``, ``simulate_batch``).  ``state`` (5,) in/out as in
    :func:`path_iso`, but ``state[4]`` (the energy) is left unchanged; ``F`` has shape (1,).
    """
    ux, uy, fx, fy, e = _iso_fast(u, k, F[0], state[0], state[1], state[2], state[3], state[4], f_out,
                                  False)
    _put_state(state, ux, uy, fx, fy, e)  # e: state[4] unchanged (no energy tracked)


@inline_kernel
def segment_substeps(segment, fx, fy, dux, duy, p, F):
    """``p[7]`` equal substeps ``segment(fx, fy, du / p[7], k..., F)`` of the anisotropic kernels.

    ``p = (kxx, kxy, kyy, c, s, k1, k2, substeps, 1/substeps)`` (:func:`aniso_params`): the
    segment kernel (``segment_aniso`` or ``_law_safe_kernels.segment_aniso_safe``) over
    ``du / substeps``, ``substeps`` times; returns ``(fx, fy, slip)``, the slips summed.
    """
    kxx, kxy, kyy, c, s, k1, k2, substeps, inv = p
    dx = dux * inv
    dy = duy * inv
    sl = 0.0
    for _ in range(substeps):
        fx, fy, d = segment(fx, fy, dx, dy, kxx, kxy, kyy, c, s, k1, k2, F)
        sl += d
    return fx, fy, sl


@inline_kernel
def _aniso_substeps(fx, fy, dux, duy, p, F):
    """:func:`segment_substeps` of :func:`segment_aniso` (the segment of :func:`path_aniso`)."""
    return segment_substeps(segment_aniso, fx, fy, dux, duy, p, F)


@inline_kernel
def aniso_params(kmat, substeps):
    """The parameter tuple of :func:`segment_substeps` for the stiffness ``kmat`` (2, 2)."""
    kxx = kmat[0, 0]
    kxy = kmat[0, 1]
    kyy = kmat[1, 1]
    c, s, k1, k2 = stiffness_eig(kxx, kxy, kyy)
    return kxx, kxy, kyy, c, s, k1, k2, substeps, 1.0 / substeps


@inline_kernel
def path_loop(segment, p, u, F, ux, uy, fx, fy, e, f_out, slip_out, energy_out, sliding_out):
    """The one loop of the 2D path kernels: ``segment(fx, fy, dux, duy, p, F_i)`` per sample.

    ``segment`` is a kernel (a compile-time constant: each path kernel compiles its own loop)
    returning ``(fx, fy, slip)``; ``p`` its stiffness parameters (``k`` of :func:`segment_iso`,
    the tuple of :func:`aniso_params` for :func:`segment_substeps`).  Arguments and outputs as
    :func:`path_iso` (``F`` constant or per sample); returns the final ``(ux, uy, fx, fy, e)``.
    """
    n = u.shape[0]
    nF = F.shape[0]
    want_slip = slip_out.shape[0] == n
    want_e = energy_out.shape[0] == n
    want_s = sliding_out.shape[0] == n
    Fi = F[0]
    for i in range(n):
        if nF > 1:
            Fi = F[i]
        nx = u[i, 0]
        ny = u[i, 1]
        fx, fy, sl = segment(fx, fy, nx - ux, ny - uy, p, Fi)
        ux = nx
        uy = ny
        e += Fi * sl
        f_out[i, 0] = fx
        f_out[i, 1] = fy
        store_sample(i, sl, e, 1 if sl > 0.0 else 0, slip_out, energy_out, sliding_out, want_slip, want_e, want_s)
    return ux, uy, fx, fy, e


@inline_kernel
def store_sample(i, sl, e, ph, slip_out, energy_out, phase_out, want_slip, want_e, want_p):
    """Sample ``i``'s outputs of the 2D and 3D path loops but the force, where wanted: slip [m],
    cumulative energy [J], phase (2D: 1 sliding).  The arrays' last use is after the branches
    (the lengths returned, unused): Numba's pruning then removes the reference-count pair of each
    array argument; a last use inside a branch leaves two atomic operations per array and sample
    in the loop (measured 4-20x slower in the stick loops: docs/DEVELOPING.md)."""
    if want_slip:
        slip_out[i] = sl
    if want_e:
        energy_out[i] = e
    if want_p:
        phase_out[i] = ph
    return slip_out.shape[0] + energy_out.shape[0] + phase_out.shape[0]


@inline_kernel
def run_path(segment, p, u, F, state, f_out, slip_out, energy_out, sliding_out):
    """:func:`path_loop` from and back into ``state`` (5,) ``[u_x, u_y, f_x, f_y, energy]``."""
    ux, uy, fx, fy, e = path_loop(segment, p, u, F, state[0], state[1], state[2], state[3], state[4], f_out,
                                  slip_out, energy_out, sliding_out)
    _put_state(state, ux, uy, fx, fy, e)


@kernel
def path_aniso(u, kmat, F, substeps, state, f_out, slip_out, energy_out, sliding_out):
    """Force along a sampled path, general SPD stiffness ``kmat`` (2, 2).

    Same arguments as :func:`path_iso`; each segment is split into
    ``substeps`` equal parts (the return-mapping error is first order in the
    slip increment, so it falls as ``1/substeps``).
    """
    run_path(_aniso_substeps, aniso_params(kmat, substeps), u, F, state, f_out, slip_out, energy_out,
             sliding_out)


@parallel_kernel
def path_batch(u, kmat, F, substeps, states, f_out):
    """Many paths / contacts at once.

    u : (M, N, 2); kmat : (M, 2, 2); F : (M, NF) with NF in {1, N};
    states : (M, 5) in/out (the energy ``states[:, 4]`` is tracked only with a
    varying slip limit, ``NF == N``); f_out : (M, N, 2).
    Isotropic matrices use the exact kernel.
    """
    m = u.shape[0]
    for j in prange(m):
        empty = np.empty(0)
        empty8 = np.empty(0, dtype=np.uint8)
        kj = kmat[j]
        if kj[0, 1] == 0.0 and kj[1, 0] == 0.0 and kj[0, 0] == kj[1, 1]:
            if F.shape[1] == 1:
                path_iso_force(u[j], kj[0, 0], F[j], states[j], f_out[j])
            else:
                path_iso(u[j], kj[0, 0], F[j], states[j], f_out[j], empty, empty, empty8)
        else:
            path_aniso(u[j], kj, F[j], substeps, states[j], f_out[j], empty, empty, empty8)
