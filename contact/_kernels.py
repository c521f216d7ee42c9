"""Numba kernels of the 2D stick-slip contact law (private).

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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always", error_model="numpy")
def _log1p_neg(x):
    """``log(1 + x)`` for ``-1 < x <= 0``; Taylor polynomial above -1e-2."""
    if x > -1e-2:
        return x * (1.0 - x * (0.5 - x * (1.0 / 3.0 - x * (0.25 - x * (0.2 - x * (
            1.0 / 6.0 - x * (1.0 / 7.0 - x * 0.125)))))))
    return math.log(1.0 + x)



@njit(cache=True, inline="always", error_model="numpy")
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
    vx = dux * kF  # dimensionless increment
    vy = duy * kF
    nfx, nfy, lin, q = _slip_iso(fx, fy, gx, gy, g2, dux, duy, vx, vy, k, F, Fk)
    return nfx, nfy, slip + lin, q


@njit(cache=True, inline="always", error_model="numpy")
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


@njit(cache=True, inline="always", error_model="numpy")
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


@njit(cache=True, inline="always", error_model="numpy")
def _slip_iso(fx, fy, gx, gy, g2, dux, duy, vx, vy, k, F, Fk):
    """Slip part of :func:`_seg_iso`: the trial force ``g + v`` is outside.

    ``g = f / F`` (``|g| <= 1``), ``v = k du / F``.  Returns
    ``(fx, fy, lin, q)`` as :func:`_seg_iso`.
    """
    L = math.sqrt(vx * vx + vy * vy)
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
        if c < 0.0:
            c = 0.0
        sD = math.sqrt(p * p + c)
        # dimensionless length s at which |g + s e| = 1 (positive root,
        # stable form)
        if p > 0.0:
            s = c / (p + sD)
        else:
            s = sD - p
        if s >= L:
            # the crossing lies beyond the segment: it sticks throughout (the
            # trial test can miss this by round-off when f starts on the
            # circle and the segment is tiny)
            return fx + k * dux, fy + k * duy, 0.0, 0.0
        sigma = L - s
    return _moebius(gx, gy, ex, ey, sD, sigma, F, Fk)


@njit(cache=True, inline="always", error_model="numpy")
def segment_iso(fx, fy, dux, duy, k, F):
    """Exact update of the force over one straight segment, isotropic ``k``.

    Parameters are the force ``(fx, fy)`` [N] at the start of the segment,
    the displacement increment ``(dux, duy)`` [m], the scalar stiffness ``k``
    [N/m] and the slip limit ``F`` [N].  Returns ``(fx, fy, slip)`` with
    ``slip`` the length slipped by the contact point [m] (energy ``F*slip``).
    See :func:`_seg_iso` for the closed form.
    """
    if F <= 0.0:
        return 0.0, 0.0, math.sqrt(dux * dux + duy * duy)
    Fk = F / k
    nfx, nfy, lin, q = _seg_iso(fx, fy, dux, duy, k, F, 1.0 / F, Fk)
    if q != 0.0:
        lin += Fk * _log1p_neg(q)
    return nfx, nfy, lin


@njit(cache=True, inline="always", error_model="numpy")
def _return_map(tx, ty, c, s, k1, k2, F):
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


@njit(cache=True, inline="always", error_model="numpy")
def segment_aniso(fx, fy, dux, duy, kxx, kxy, kyy, c, s, k1, k2, F):
    """Update over one straight segment for a general SPD stiffness.

    Stick is exact; a segment whose trial force leaves the slip disk is
    closed by one backward-Euler return mapping (closest-point projection in
    the energy norm of ``K^{-1}``), first order in the slip increment.  ``c, s, k1, k2`` are the eigen-decomposition of ``K``.
    Returns ``(fx, fy, slip)``.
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
        nx, ny, g = _return_map(gx, gy, c, s, k1, k2, 1.0)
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
    nx, ny, g = _return_map(tx, ty, c, s, k1, k2, 1.0)
    slip += g * F
    return F * nx, F * ny, slip


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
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
            vx = (nx - ux) * kF  # dimensionless increment
            vy = (ny - uy) * kF
            ux = nx
            uy = ny
            if on:
                # continuing slip needs no trial force: on the circle the
                # segment slips iff it points outward (g . v > 0) and the
                # trial leaves the disk beyond the stick test's tolerance
                pv = gx * vx + gy * vy
                L2 = vx * vx + vy * vy
                if pv > 0.0 and 2.0 * pv + L2 > 4e-14:
                    gx, gy, L, q = _moebius_on(gx, gy, vx, vy, pv, L2)
                    if energy:
                        lin += Fk * L
                        prod *= 1.0 + q
                        if prod < 1e-200:
                            logacc += math.log(prod)
                            prod = 1.0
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
                gx, gy, dl, q = _slip_iso(gx, gy, gx, gy, gx * gx + gy * gy, vx / kF, vy / kF,
                                          vx, vy, kF, 1.0, Fk)
                on = dl > 0.0
                if energy:
                    lin += dl
                    prod *= 1.0 + q
                    if prod < 1e-200:
                        logacc += math.log(prod)
                        prod = 1.0
            f_out[i, 0] = Fi * gx
            f_out[i, 1] = Fi * gy
        fx = Fi * gx
        fy = Fi * gy
        if energy:
            e += Fi * (lin + Fk * (logacc + math.log(prod)))
    return ux, uy, fx, fy, e


@njit(cache=True, error_model="numpy", fastmath={"contract"})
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
    ux = state[0]
    uy = state[1]
    fx = state[2]
    fy = state[3]
    e = state[4]
    nF = F.shape[0]
    want_slip = slip_out.shape[0] == n
    want_e = energy_out.shape[0] == n
    want_s = sliding_out.shape[0] == n
    Fi = F[0]
    if nF == 1 and not (want_slip or want_e or want_s):
        ux, uy, fx, fy, e = _iso_fast(u, k, Fi, ux, uy, fx, fy, e, f_out, True)
    else:
        for i in range(n):
            if nF > 1:
                Fi = F[i]
            nx = u[i, 0]
            ny = u[i, 1]
            fx, fy, sl = segment_iso(fx, fy, nx - ux, ny - uy, k, Fi)
            ux = nx
            uy = ny
            e += Fi * sl
            # written here, not by an inlined helper: one made path_aniso 5x slower
            f_out[i, 0] = fx
            f_out[i, 1] = fy
            if want_slip:
                slip_out[i] = sl
            if want_e:
                energy_out[i] = e
            if want_s:
                sliding_out[i] = 1 if sl > 0.0 else 0
    state[0] = ux
    state[1] = uy
    state[2] = fx
    state[3] = fy
    state[4] = e


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def path_iso_force(u, k, F, state, f_out):
    """Force along a sampled path, isotropic stiffness, constant slip limit: force only.

    The loop of :func:`path_iso` without the energy bookkeeping (for callers
    that return only the force: ``Contact2D.simulate``, ``simulate_batch``).
    ``state`` (5,) in/out as in :func:`path_iso`, except that ``state[4]``
    (the energy) is left unchanged; ``F`` has shape (1,).
    """
    ux, uy, fx, fy, e = _iso_fast(u, k, F[0], state[0], state[1], state[2], state[3], state[4], f_out,
                                  False)
    state[0] = ux
    state[1] = uy
    state[2] = fx
    state[3] = fy


@njit(cache=True, error_model="numpy")
def path_aniso(u, kmat, F, substeps, state, f_out, slip_out, energy_out, sliding_out):
    """Force along a sampled path, general SPD stiffness ``kmat`` (2, 2).

    Same arguments as :func:`path_iso`; each segment is split into
    ``substeps`` equal parts (the return-mapping error is first order in the
    slip increment, so it falls as ``1/substeps``).
    """
    kxx = kmat[0, 0]
    kxy = kmat[0, 1]
    kyy = kmat[1, 1]
    # eigen-decomposition of the symmetric 2x2 matrix
    th = 0.5 * math.atan2(2.0 * kxy, kxx - kyy)
    c = math.cos(th)
    s = math.sin(th)
    k1 = c * c * kxx + 2.0 * c * s * kxy + s * s * kyy
    k2 = s * s * kxx - 2.0 * c * s * kxy + c * c * kyy
    n = u.shape[0]
    ux = state[0]
    uy = state[1]
    fx = state[2]
    fy = state[3]
    e = state[4]
    nF = F.shape[0]
    want_slip = slip_out.shape[0] == n
    want_e = energy_out.shape[0] == n
    want_s = sliding_out.shape[0] == n
    Fi = F[0]
    inv = 1.0 / substeps
    for i in range(n):
        if nF > 1:
            Fi = F[i]
        nx = u[i, 0]
        ny = u[i, 1]
        dux = (nx - ux) * inv
        duy = (ny - uy) * inv
        sl = 0.0
        for _ in range(substeps):
            fx, fy, d = segment_aniso(fx, fy, dux, duy, kxx, kxy, kyy, c, s, k1, k2, Fi)
            sl += d
        ux = nx
        uy = ny
        e += Fi * sl
        f_out[i, 0] = fx
        f_out[i, 1] = fy
        if want_slip:
            slip_out[i] = sl
        if want_e:
            energy_out[i] = e
        if want_s:
            sliding_out[i] = 1 if sl > 0.0 else 0
    state[0] = ux
    state[1] = uy
    state[2] = fx
    state[3] = fy
    state[4] = e


@njit(cache=True, parallel=True, error_model="numpy")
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


# ---------------------------------------------------------------------------
# Elliptical motion, dimensionless (Section 3): u_bar = (a cos th, b sin th),
# f_bar on the unit circle during slip.  The slip ODE (eq. 13) is integrated
# in Cartesian form df/dth = (f x v) f_perp (v = du/dth), which is eq. (13)
# for f = (cos phi, sin phi) and needs no trigonometric call of phi; the
# force is renormalised after every step.  Classical RK4 on a fixed step,
# with quadratures of the Fourier integrands (eq. 15) and of c/omega (eq. 14,
# the slip rate) carried as extra states.
# ---------------------------------------------------------------------------


@njit(cache=True, inline="always", error_model="numpy")
def _ell_rhs(a, b, C, S, fx, fy):
    vx = -a * S
    vy = b * C
    cr = fx * vy - fy * vx  # d phi / d theta, eq. (13)
    c = fx * vx + fy * vy  # c / omega, eq. (14)
    return -fy * cr, fx * cr, fx * C, fx * S, fy * S, fy * C, c


@njit(cache=True, inline="always", error_model="numpy")
def _ell_rk4(a, b, th, h, fx, fy, q):
    """One RK4 step of the slip ODE from ``th`` (q: 5 quadratures, in/out)."""
    C0 = math.cos(th)
    S0 = math.sin(th)
    ch = math.cos(0.5 * h)
    sh = math.sin(0.5 * h)
    C1 = C0 * ch - S0 * sh
    S1 = S0 * ch + C0 * sh
    C2 = C1 * ch - S1 * sh
    S2 = S1 * ch + C1 * sh
    k1x, k1y, a1, b1, c1, d1, e1 = _ell_rhs(a, b, C0, S0, fx, fy)
    k2x, k2y, a2, b2, c2, d2, e2 = _ell_rhs(a, b, C1, S1, fx + 0.5 * h * k1x, fy + 0.5 * h * k1y)
    k3x, k3y, a3, b3, c3, d3, e3 = _ell_rhs(a, b, C1, S1, fx + 0.5 * h * k2x, fy + 0.5 * h * k2y)
    k4x, k4y, a4, b4, c4, d4, e4 = _ell_rhs(a, b, C2, S2, fx + h * k3x, fy + h * k3y)
    w = h / 6.0
    nx = fx + w * (k1x + 2.0 * (k2x + k3x) + k4x)
    ny = fy + w * (k1y + 2.0 * (k2y + k3y) + k4y)
    r = 1.0 / math.sqrt(nx * nx + ny * ny)
    q[0] += w * (a1 + 2.0 * (a2 + a3) + a4)
    q[1] += w * (b1 + 2.0 * (b2 + b3) + b4)
    q[2] += w * (c1 + 2.0 * (c2 + c3) + c4)
    q[3] += w * (d1 + 2.0 * (d2 + d3) + d4)
    q[4] += w * (e1 + 2.0 * (e2 + e3) + e4)
    return nx * r, ny * r


@njit(cache=True, inline="always", error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _hermite_root(p0, m0, p1, m1, h, tend):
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


@njit(cache=True, error_model="numpy")
def _hermite_min(p0, m0, p1, m1, h):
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


@njit(cache=True, error_model="numpy")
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
    span = th_max - th0
    n = int(math.ceil(span / hmax))
    if n < 1:
        n = 1
    h = span / n
    q = np.zeros(5)
    qs = np.zeros(5)
    th = th0
    c, dc = _ell_c(a, b, th, fx, fy)
    cmin = c
    event = 0.0
    for i in range(n):
        for j in range(5):
            qs[j] = q[j]
        nfx, nfy = _ell_rk4(a, b, th, h, fx, fy, q)
        th1 = th0 + (i + 1) * h
        c1, dc1 = _ell_c(a, b, th1, nfx, nfy)
        hit = False
        tend = h
        if stop and c > 0.0:
            if c1 <= 0.0:
                hit = True
            elif dc < 0.0 and dc1 > 0.0:
                # c may dip below zero inside the step (grazing slip)
                tm, pm = _hermite_min(c, dc, c1, dc1, h)
                if pm <= 0.0:
                    hit = True
                    tend = tm
        if hit:
            tau = _hermite_root(c, dc, c1, dc1, h, tend)
            for _ in range(3):
                for j in range(5):
                    q[j] = qs[j]
                gx, gy = _ell_rk4(a, b, th, tau, fx, fy, q)
                ce, dce = _ell_c(a, b, th + tau, gx, gy)
                if dce >= 0.0:
                    break
                corr = ce / dce
                tau -= corr
                if abs(corr) < 1e-15:
                    break
            for j in range(5):
                q[j] = qs[j]
            gx, gy = _ell_rk4(a, b, th, tau, fx, fy, q)
            th = th + tau
            fx = gx
            fy = gy
            event = 1.0
            cmin = min(cmin, 0.0)
            break
        if c1 < cmin or (dc < 0.0 and dc1 > 0.0):
            tm, pm = _hermite_min(c, dc, c1, dc1, h)
            if pm < cmin:
                cmin = pm
        th = th1
        fx = nfx
        fy = nfy
        c = c1
        dc = dc1
    out[0] = th
    out[1] = fx
    out[2] = fy
    for j in range(5):
        out[3 + j] = q[j]
    out[8] = cmin
    out[9] = event


@njit(cache=True, error_model="numpy")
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
    Br = a * dx
    Bi = -b * dy
    C0 = 0.5 * (a * a + b * b) + dx * dx + dy * dy - 1.0
    z2 = complex(math.cos(ths), math.sin(ths))
    B = complex(Br, Bi)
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
        # Newton on g(th) = |u_bar + d|^2 - 1
        for _ in range(4):
            ux = a * math.cos(th) + dx
            uy = b * math.sin(th) + dy
            g = ux * ux + uy * uy - 1.0
            dg = 2.0 * (-ux * a * math.sin(th) + uy * b * math.cos(th))
            if dg == 0.0:
                break
            st = g / dg
            if abs(st) > 0.1:
                break
            th -= st
        dl = (th - ths) % twopi
        if dl < best:
            best = dl
    # Validity: the force must stay in the disk during the stick phase.  Near
    # the full-slip boundary the exit is a near-double root at dl ~ 0+ that
    # round-off can move to 2 pi - 0, which would select the re-entry root:
    # then g > 0 at the middle of the candidate stick phase, and the stick
    # phase has (to round-off) zero length.
    tm = ths + 0.5 * best
    ux = a * math.cos(tm) + dx
    uy = b * math.sin(tm) + dy
    if best > 1e-6 and ux * ux + uy * uy - 1.0 > 1e-12:
        best = 0.0
    return ths + best


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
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
    out[1] = the
    out[2] = sl[0]
    out[3] = st[0] + sl[3]
    out[4] = st[1] + sl[4]
    out[5] = st[2] + sl[5]
    out[6] = st[3] + sl[6]
    out[7] = sl[7]
    out[8] = sl[9]
    out[9] = ex
    out[10] = ey
    out[11] = th2

