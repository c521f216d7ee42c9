"""Path loops of the 3D contact (private): the kernels behind ``Contact3D.simulate(_path)``.

The segment formulas are in :mod:`contact._law3d_kernels` (derivation: ``docs/contact3d.md``);
here they are run along a sampled path.

* :func:`path3d_iso` / :func:`path3d_iso_force` (isotropic, exact): the samples are taken in
  runs of one kind, each a tight loop that leaves at the first sample of another kind; that
  sample goes through the general update (:func:`_general`: :func:`segment3d_iso`, or open at
  both ends), which also sets the kind of the next run:

  - continuing slip (``on``, ``f = R_a e`` on the limit): with ``V = k du / R_a`` and
    ``x = R_b/R_a - 1`` the segment slips from its start iff ``e . V > x``
    (``lambda(0) > 0``) and the trial force fails the stick test (:func:`_slips_on`); ``e``
    then moves by the Moebius map over ``tau = |V| log1p(x)/x`` (:func:`_slip_on_step`).
    ``1/R_a``, ``tau`` and the exponential depend on ``u`` only, off the force's dependency
    chain;
  - stick (closed, not on the limit): ``f + k du`` inside the limit at the sample end sticks
    throughout (``|f(s)| - R(s)`` is convex in ``s``); the test is
    ``|f + k du|^2 <= N_b^2 mu^2 (1 + 4e-14)``;
  - open at both ends (force only; with the energy tracked, open samples take the general
    update, which also gives the slip-point travel).

  The indices are unsigned, so the runs index without negative-index wraparound code.  The
  continuing-slip run, latency bound on ``e``, prefetches its input and output 64 rows ahead
  (``contact._jit.prefetch_row``).
  Finiteness of ``u`` without a separate pass: the kernels return a sum of the inputs of the
  general and open samples and the stick samples' load; a non-finite sample reaches it (a NaN
  load fails the stick test) or leaves a non-finite force, so sum and final state are finite
  iff ``u`` is (but for overflow).
* :func:`path3d_aniso`: the backward-Euler return mapping (``segment3d_aniso``) per substep.

Phase codes: ``STICK``, ``SLIP``, ``OPEN`` of :mod:`contact._law3d_kernels`.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_kernel, kernel, prefetch_row
from ._law3d_kernels import (OPEN, R_BAND_HI, R_BAND_LO, SLIP, STICK, log1p_over, segment3d_aniso,
                             segment3d_iso, slip_integrals)
from ._law_kernels import store_sample
from ._law_safe_kernels import safe_norm
from ._stiffness_kernels import stiffness_eig

_E = np.empty(0)
_E8 = np.empty(0, dtype=np.uint8)
#: rows ahead that the continuing-slip run prefetches (16, 64 and 256 measured the same)
PREFETCH_ROWS = np.uint64(64)


@kernel
def path3d_aniso(u, kmat, mu, n0, kn, substeps, state, f_out, slip_out, energy_out, phase_out):
    """Force along a sampled path, SPD stiffness ``kmat`` (2, 2), ``mu > 0``.

    Arguments as :func:`path3d_iso`, plus ``substeps``: each segment, normal
    motion included, is split into that many return-mapping steps.  Returns
    the sum of all samples of ``u`` (finite if ``u`` is, but for overflow).
    """
    kxx, kxy, kyy = kmat[0, 0], kmat[0, 1], kmat[1, 1]
    c, s, k1, k2 = stiffness_eig(kxx, kxy, kyy)  # as path_aniso
    det = kxx * kyy - kxy * kxy
    ixx, ixy, iyy = kyy / det, -kxy / det, kxx / det
    n = u.shape[0]
    three = u.shape[1] == 3
    want_slip = slip_out.shape[0] > 0
    want_e = energy_out.shape[0] > 0
    want_p = phase_out.shape[0] > 0
    ux, uy, uz, fx, fy, e = state[0], state[1], state[2], state[3], state[4], state[5]
    Na = n0 + kn * uz
    inv = 1.0 / substeps
    acc = 0.0
    for i in range(n):
        nx = u[i, 0]
        ny = u[i, 1]
        nz = u[i, 2] if three else 0.0
        acc += nx + ny + nz
        Nb = n0 + kn * nz
        dux = (nx - ux) * inv
        duy = (ny - uy) * inv
        sl = 0.0
        ph = STICK
        N0 = Na
        for j in range(substeps):
            N1 = Nb if j == substeps - 1 else Na + (Nb - Na) * ((j + 1) * inv)
            fx, fy, d, de, ph = segment3d_aniso(fx, fy, dux, duy, kxx, kxy, kyy, c, s, k1, k2,
                                                ixx, ixy, iyy, mu, N0, N1)
            sl += d
            e += de
            N0 = N1
        ux, uy, uz, Na = nx, ny, nz, Nb
        f_out[i, 0] = fx
        f_out[i, 1] = fy
        f_out[i, 2] = Nb if Nb > 0.0 else 0.0
        store_sample(i, sl, e, ph, slip_out, energy_out, phase_out, want_slip, want_e, want_p)
    state[0], state[1], state[2], state[3], state[4], state[5] = ux, uy, uz, fx, fy, e
    return acc


@inline_kernel
def _on_slip(ex, ey, Vx, Vy, pv, L2, x, em):
    """New unit ``e`` after continuing slip (``V = k du / R_a``, ``pv = e.V``, ``L2 = |V|^2``,
    ``em = exp(-tau) - 1``): the Moebius map over one denominator, as ``_moebius_on``."""
    L = math.sqrt(L2)
    E = 1.0 + em
    B = -em * (2.0 + em)  # 1 - E^2
    A = 2.0 - B
    c = B * L + A * pv
    s2 = 2.0 * E * (Vx * ey - Vy * ex)
    rD = 1.0 / ((B * L) * pv + A * L2)
    return (c * Vx - s2 * Vy) * rD, (c * Vy + s2 * Vx) * rD


@inline_kernel
def _slips_on(pv, L2, x):
    """``f = R_a e`` slips at once: ``lambda(0) > 0`` and the trial fails the stick test."""
    xp = 1.0 + x
    return pv > x and 2.0 * pv + L2 > x * (2.0 + x) + xp * xp * 4e-14 and 1e-280 < L2 < 1e200


@inline_kernel
def _slip_on_step(ex, ey, Vx, Vy, pv, L2, x, Ra, k, want):
    """One continuing-slip sample: ``(ex, ey, slip, energy)``, the new unit ``e`` and (with
    ``want``) the slip-point travel [m] and friction work [J] (:func:`slip_integrals`)."""
    lo = log1p_over(x)
    L = math.sqrt(L2)
    em = math.expm1(-L * lo) if want else math.exp(-L * lo) - 1.0
    sl = 0.0
    de = 0.0
    if want:
        sl, de = slip_integrals(pv / L, (Vx * ey - Vy * ex) / L, L, x, 1.0, 1.0 + x, 1.0, L * lo,
                                2.0 * x * lo, em)
        sl *= Ra / k
        de *= Ra * Ra / k
    ex, ey = _on_slip(ex, ey, Vx, Vy, pv, L2, x, em)
    return ex, ey, sl, de


@inline_kernel
def load_band(mu):
    """``(nlo, nhi)``: the normal loads [N] the runs take, those whose squares and slip limits
    ``mu N`` (in ``[R_BAND_LO, R_BAND_HI]``) are normal floats, so that the stick test
    ``|f + k du|^2 <= N_b^2 mu^2 (1 + 4e-14)`` is exact to round-off; an empty band for ``mu``
    outside ``[1e-150, 1e150]``.  Every other sample takes the general update."""
    if not (1e-150 <= mu <= 1e150):
        return math.inf, -math.inf
    return max(1e-150, R_BAND_LO / mu), min(1e150, R_BAND_HI / mu)


@inline_kernel
def _general(fx, fy, dux, duy, k, mu, Na, Nb, want, ex, ey, acc, nlo, nhi):
    """One sample through :func:`segment3d_iso`, or open at both ends (a NaN in ``u_z`` lands
    there too): ``(fx, fy, slip, energy, phase, on, ex, ey, acc)``, ``acc`` plus the sample's
    inputs (see the module docstring); ``on`` only for a load in the band ``(nlo, nhi)``."""
    if not (Nb > 0.0 or Na > 0.0):
        sl = safe_norm(dux, duy) if want else 0.0
        return 0.0, 0.0, sl, 0.0, OPEN, False, ex, ey, acc + ((dux + duy) + Nb)
    acc += (dux + duy) + (Nb + fx + fy)
    fx, fy, sl, de, ph = segment3d_iso(fx, fy, dux, duy, k, mu, Na, Nb, want)
    if ph == SLIP and nlo < Nb < nhi:
        Rb = mu * Nb
        return fx, fy, sl, de, ph, True, fx / Rb, fy / Rb, acc
    return fx, fy, sl, de, ph, False, ex, ey, acc


@inline_kernel
def _on_limit(fx, fy, Na, Ra, nlo, nhi):
    """``(on, ex, ey)``: the force ``f`` is on the slip limit ``R_a = mu N_a`` (closed, ``N_a`` in
    the band ``(nlo, nhi)``), and its direction."""
    f2 = fx * fx + fy * fy
    if nlo < Na < nhi and f2 > 0.0 and f2 >= Ra * Ra * (1.0 - 1e-14):
        fn = math.sqrt(f2)
        return True, fx / fn, fy / fn
    return False, 0.0, 0.0


@inline_kernel(fastmath=True)
def _iso_loop(u, k, mu, n0, kn, state, f_out, slip_out, energy_out, phase_out, full):
    """The loop of :func:`path3d_iso` (``full``, a constant at each call site: the energy and the
    per-sample outputs) and :func:`path3d_iso_force`: runs of one kind (module docstring)."""
    n = np.uint64(u.shape[0])
    one = np.uint64(1)
    three = u.shape[1] == 3
    want_slip = full and slip_out.shape[0] > 0
    want_e = full and energy_out.shape[0] > 0
    want_p = full and phase_out.shape[0] > 0
    want = want_slip or want_e
    ux, uy, uz, fx, fy, e = state[0], state[1], state[2], state[3], state[4], state[5]
    Na = n0 + kn * uz
    Ra = mu * Na
    nlo, nhi = load_band(mu)
    on, ex, ey = _on_limit(fx, fy, Na, Ra, nlo, nhi)
    m2 = (mu * mu) * (1.0 + 4e-14)
    acc = 0.0
    i = np.uint64(0)
    while i < n:
        if on:  # continuing slip (Na > 0 while on)
            while i < n:
                nx = u[i, 0]
                ny = u[i, 1]
                nz = u[i, 2] if three else 0.0
                Nb = n0 + kn * nz
                if not (Nb > nlo and Nb < nhi):  # an opening, or a load outside the band
                    break
                Rb = mu * Nb
                iRa = 1.0 / Ra
                x = Rb * iRa - 1.0
                Vx = (k * iRa) * (nx - ux)
                Vy = (k * iRa) * (ny - uy)
                pv = ex * Vx + ey * Vy
                L2 = Vx * Vx + Vy * Vy
                if not _slips_on(pv, L2, x):
                    break
                # latency bound on e: prefetch (the hardware prefetchers fall behind out of cache)
                prefetch_row(u, i + PREFETCH_ROWS)
                prefetch_row(f_out, i + PREFETCH_ROWS)
                ex, ey, sl, de = _slip_on_step(ex, ey, Vx, Vy, pv, L2, x, Ra, k, want)
                if want:
                    e += de
                fx = Rb * ex
                fy = Rb * ey
                ux, uy, uz, Na, Ra = nx, ny, nz, Nb, Rb
                f_out[i, 0] = fx
                f_out[i, 1] = fy
                f_out[i, 2] = Nb
                store_sample(i, sl, e, SLIP, slip_out, energy_out, phase_out, want_slip, want_e, want_p)
                i += one
        elif Na > 0.0:  # stick: Na > 0 holds in the run, each sample has Nb > 0
            while i < n:
                nx = u[i, 0]
                ny = u[i, 1]
                nz = u[i, 2] if three else 0.0
                Nb = n0 + kn * nz
                tx = fx + k * (nx - ux)
                ty = fy + k * (ny - uy)
                if not (Nb > nlo and Nb < nhi and tx * tx + ty * ty <= (Nb * Nb) * m2):
                    break  # (a non-finite load too: the general update adds it to acc)
                acc += Nb
                fx, fy, ux, uy, uz, Na = tx, ty, nx, ny, nz, Nb
                f_out[i, 0] = fx
                f_out[i, 1] = fy
                f_out[i, 2] = Nb
                store_sample(i, 0.0, e, STICK, slip_out, energy_out, phase_out, want_slip, want_e, want_p)
                i += one
        elif not want:  # open at both ends, force only (a NaN in u_z lands here too: in acc)
            fx, fy = 0.0, 0.0
            while i < n:
                nx = u[i, 0]
                ny = u[i, 1]
                nz = u[i, 2] if three else 0.0
                Nb = n0 + kn * nz
                if Nb > 0.0:
                    break
                acc += (nx + ny) + Nb
                ux, uy, uz, Na = nx, ny, nz, Nb
                f_out[i, 0] = 0.0
                f_out[i, 1] = 0.0
                f_out[i, 2] = 0.0
                if want_p:
                    phase_out[i] = OPEN
                i += one
        if i == n:
            break
        # one sample of another kind: a transition, or open with the energy tracked
        nx = u[i, 0]
        ny = u[i, 1]
        nz = u[i, 2] if three else 0.0
        Nb = n0 + kn * nz
        fx, fy, sl, de, ph, on, ex, ey, acc = _general(fx, fy, nx - ux, ny - uy, k, mu, Na, Nb, want,
                                                       ex, ey, acc, nlo, nhi)
        e += de
        ux, uy, uz, Na, Ra = nx, ny, nz, Nb, mu * Nb
        f_out[i, 0] = fx
        f_out[i, 1] = fy
        f_out[i, 2] = Nb if Nb > 0.0 else 0.0
        store_sample(i, sl, e, ph, slip_out, energy_out, phase_out, want_slip, want_e, want_p)
        i += one
    state[0], state[1], state[2], state[3], state[4] = ux, uy, uz, fx, fy
    if full:
        state[5] = e
    return acc


@kernel(fastmath=True)
def path3d_iso(u, k, mu, n0, kn, state, f_out, slip_out, energy_out, phase_out):
    """Force along a sampled path, isotropic stiffness (exact), ``mu > 0``.

    u : (N, 3) or (N, 2) displacement samples [m] (``u_z = 0`` for (N, 2));
        straight lines from ``state[0:3]`` through ``u[0], u[1], ...``.
    k, mu, n0, kn : stiffness [N/m], friction coefficient, preload [N],
        normal stiffness [N/m].
    state : (6,) in/out ``[u_x, u_y, u_z, f_x, f_y, energy]``.
    f_out : (N, 3) ``(f_x, f_y, n)`` on the ground after each sample [N].
    slip_out, energy_out : (N,) or (0,): slip-point travel [m], cumulative energy [J].
    phase_out : (N,) or (0,) uint8 phase codes.

    Returns a number that, with the final state, is finite iff ``u`` is
    (but for overflow); see :func:`_iso_loop`.
    """
    return _iso_loop(u, k, mu, n0, kn, state, f_out, slip_out, energy_out, phase_out, True)


@kernel(fastmath=True)
def path3d_iso_force(u, k, mu, n0, kn, state, f_out):
    """Force only: :func:`path3d_iso` without energy (``state[5]`` is left unchanged)."""
    return _iso_loop(u, k, mu, n0, kn, state, f_out, _E, _E, _E8, False)
