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
def _expm1_neg(x):
    """``exp(-x) - 1`` for ``x >= 0``, to full relative accuracy.

    Taylor polynomial below 1e-2 (truncation < 1e-20 relative), ``exp``
    above (relative error < 1e-14).  Cheaper than ``math.expm1``.
    """
    if x < 1e-2:
        return -x * (1.0 - x * 0.5 * (1.0 - x * (1.0 / 3.0) * (1.0 - x * 0.25 * (
            1.0 - x * 0.2 * (1.0 - x * (1.0 / 6.0) * (1.0 - x * (1.0 / 7.0) * (1.0 - x * 0.125)))))))
    return math.exp(-x) - 1.0


@njit(cache=True, inline="always", error_model="numpy")
def _log1p(x):
    """``log(1 + x)`` for ``x >= 0``; Taylor polynomial below 1e-2."""
    if x < 1e-2:
        return x * (1.0 - x * (0.5 - x * (1.0 / 3.0 - x * (0.25 - x * (0.2 - x * (
            1.0 / 6.0 - x * (1.0 / 7.0 - x * 0.125)))))))
    return math.log(1.0 + x)



@njit(cache=True, inline="always", error_model="numpy")
def segment_iso(fx, fy, dux, duy, k, F):
    """Exact update of the force over one straight segment, isotropic ``k``.

    Parameters are the force ``(fx, fy)`` [N] at the start of the segment,
    the displacement increment ``(dux, duy)`` [m], the scalar stiffness ``k``
    [N/m] and the slip limit ``F`` [N].  Returns ``(fx, fy, slip)``.

    Along a straight segment of direction ``e`` the angle ``psi`` between
    ``f`` and ``e`` obeys ``d psi / d sigma = -sin psi`` during slip, with
    ``sigma = k s / F`` (``s`` the path length).  Hence
    ``tan(psi/2) = tan(psi_0/2) exp(-sigma)``, and the length slipped is
    ``(F/k) [sigma - ln((1 + t_0^2)/(1 + t^2))]`` with ``t = tan(psi/2)``.
    """
    if F <= 0.0:
        return 0.0, 0.0, math.sqrt(dux * dux + duy * duy)
    slip = 0.0
    f2 = fx * fx + fy * fy
    F2 = F * F
    if f2 > F2:
        # slip limit dropped below the current force: instantaneous slip
        # along f (radial return; exact for isotropic k).
        fn = math.sqrt(f2)
        slip = (fn - F) / k
        fx = fx * (F / fn)
        fy = fy * (F / fn)
        f2 = F2
    L2 = dux * dux + duy * duy
    if L2 == 0.0:
        return fx, fy, slip
    tx = fx + k * dux
    ty = fy + k * duy
    if tx * tx + ty * ty <= F2:
        return tx, ty, slip  # stick over the whole segment
    L = math.sqrt(L2)
    iL = 1.0 / L
    ex = dux * iL
    ey = duy * iL
    iF = 1.0 / F
    p = fx * ex + fy * ey
    c = F2 - f2
    if c <= 4.5e-16 * F2 and p > 0.0:
        # continuing slip: f is on the circle (to round-off) and the segment
        # points outward, so the crossing is at s = 0.  This branch keeps
        # sigma off the force's dependency chain (speed), same result.
        sD = p
        sigma = k * L * iF
    else:
        if c < 0.0:
            c = 0.0
        sD = math.sqrt(p * p + c)
        # path length s at which |f + k s e| = F (positive root, stable form)
        if p > 0.0:
            s = c / (k * (p + sD))
        else:
            s = (sD - p) / k
        if s > L:
            s = L
        sigma = k * (L - s) * iF
    # at the crossing: cos psi0 = sD / F and sin psi0 = (e x f0) / F, so
    # t0 = tan(psi0 / 2) = (e x f0) / (F + sD)
    t0 = (ex * fy - ey * fx) / (F + sD)
    em = _expm1_neg(sigma)  # exp(-sigma) - 1
    t1 = t0 * (1.0 + em)
    q = 1.0 + t1 * t1
    iq = F / q
    cf = (1.0 - t1 * t1) * iq
    sf = 2.0 * t1 * iq
    nfx = cf * ex - sf * ey
    nfy = cf * ey + sf * ex
    # slipped length (F/k) [sigma - ln((1 + t0^2)/(1 + t1^2))], written so
    # that it keeps its relative accuracy as sigma -> 0
    x = -t0 * t0 * em * (2.0 + em) * iq * iF
    slip += (F / k) * (sigma - _log1p(x))
    return nfx, nfy, slip


@njit(cache=True, inline="always", error_model="numpy")
def _return_map(tx, ty, c, s, k1, k2, F):
    """Backward-Euler return mapping ``f + gamma K f = t``, ``|f| = F``.

    ``K = Q diag(k1, k2) Q^T`` with ``Q = [[c, -s], [s, c]]``.  The scalar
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
        dh = -2.0 * (y1 * y1 * k1 * d1 + y2 * y2 * k2 * d2)
        if dh == 0.0:
            break
        step = h / dh
        g -= step
        if abs(step) <= 1e-16 * (abs(g) + 1e-300):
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
    slip = 0.0
    F2 = F * F
    f2 = fx * fx + fy * fy
    if f2 > F2:
        # load drop: slip with dw parallel to the new force, du = 0
        nfx, nfy, g = _return_map(fx, fy, c, s, k1, k2, F)
        slip += g * F
        fx = nfx
        fy = nfy
        f2 = F2
    if dux == 0.0 and duy == 0.0:
        return fx, fy, slip
    gx = kxx * dux + kxy * duy
    gy = kxy * dux + kyy * duy
    tx = fx + gx
    ty = fy + gy
    if tx * tx + ty * ty <= F2:
        return tx, ty, slip
    # the backward-Euler return map depends on the trial force only, so the
    # stick part of the segment needs no separate treatment.
    nfx, nfy, g = _return_map(tx, ty, c, s, k1, k2, F)
    slip += g * F
    return nfx, nfy, slip


@njit(cache=True, error_model="numpy")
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
    for i in range(n):
        if nF > 1:
            Fi = F[i]
        nx = u[i, 0]
        ny = u[i, 1]
        fx, fy, sl = segment_iso(fx, fy, nx - ux, ny - uy, k, Fi)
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
    states : (M, 5) in/out; f_out : (M, N, 2).
    Isotropic matrices use the exact kernel.
    """
    m = u.shape[0]
    for j in prange(m):
        empty = np.empty(0)
        empty8 = np.empty(0, dtype=np.uint8)
        kj = kmat[j]
        if kj[0, 1] == 0.0 and kj[1, 0] == 0.0 and kj[0, 0] == kj[1, 1]:
            path_iso(u[j], kj[0, 0], F[j], states[j], f_out[j], empty, empty, empty8)
        else:
            path_aniso(u[j], kj, F[j], substeps, states[j], f_out[j], empty, empty, empty8)
