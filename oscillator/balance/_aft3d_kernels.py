"""Numba kernels of the AFT of the 3D contact (isotropic ``kt``, exact law), private.

Public, validated wrapper: :class:`oscillator.balance.aft.AFT` (contacts with
``kn``, ``n0``).  The relative displacement ``(u_x, u_y, u_z)`` of a contact is
synthesised at ``S`` samples of one period, the unclipped normal load
``N_j = n0 + kn u_z(theta_j)`` follows (``n = max(N, 0)``, open at ``n = 0``),
and the exact segment update of ``contact._law3d_kernels.segment3d_iso``
(with its Jacobian, ``contact._law3d_jac_kernels.seg3d_iso_d``; ``N`` linear
along each segment) runs to the periodic steady state as the 2D AFT of
:mod:`oscillator.balance._aft_kernels` does (mean-free start, plain cycles,
Newton on the 2D fixed point of the period map, the implicit function theorem
for the Jacobian).  A cycle through an opening forgets its start (``f = 0``
while open), so it is periodic after the second cycle.

Force coefficients per contact, ``(3, M)``: ``f_x, f_y`` and ``n - n0`` (the
structure is in equilibrium under the preload at ``u = 0``: a static force
balances ``n0``); Jacobian ``(3M, 3M)`` with respect to the coefficients of
``(u_x, u_y, u_z)``.
"""

from __future__ import annotations

import math

import numpy as np

from contact._jit import kernel, parallel_kernel, prange
from contact._law3d_jac_kernels import seg3d_iso_d
from contact._law3d_kernels import OPEN, SLIP


@kernel
def _cycle3(ux, uy, N, T, W, k, mu, kn, sx, sy, chain, project, implicit, Dc, Phi, J, fhat, dF, G2, fout):
    """One period from the tangential force ``s`` before sample 0.

    ``Phi`` (2, 2) out: ``d s_end / d s``.  ``chain``: ``Dc`` (2, 3M) in/out,
    ``d f / d p`` carried through the samples (``p`` the displacement
    coefficients).  ``project``: add ``W[j, m] f_j`` to ``fhat[0:2]`` and store
    ``fout[:, 0:2]``; with ``chain`` also ``W Dc`` to ``dF[0:2M]`` and ``W Phi_j``
    to ``G2`` (``implicit``).
    Returns ``(sx_end, sy_end, n_slip, n_open)``.
    """
    S = ux.shape[0]
    M = T.shape[1]
    p00, p01, p10, p11 = 1.0, 0.0, 0.0, 1.0
    nsl = 0
    nop = 0
    fx = sx
    fy = sy
    for j in range(S):
        jm = j - 1 if j > 0 else S - 1
        fx, fy, ph = seg3d_iso_d(fx, fy, ux[j] - ux[jm], uy[j] - uy[jm], k, mu, N[jm], N[j], J)
        if ph == SLIP:
            nsl += 1
        elif ph == OPEN:
            nop += 1
        n00 = J[0, 0] * p00 + J[0, 1] * p10
        n01 = J[0, 0] * p01 + J[0, 1] * p11
        n10 = J[1, 0] * p00 + J[1, 1] * p10
        n11 = J[1, 0] * p01 + J[1, 1] * p11
        p00, p01, p10, p11 = n00, n01, n10, n11
        if chain:
            for q in range(M):
                dt = T[j, q] - T[jm, q]
                za = kn * T[jm, q]
                zb = kn * T[j, q]
                for b in range(3):
                    c = b * M + q
                    d0 = Dc[0, c]
                    d1 = Dc[1, c]
                    e0 = J[0, 0] * d0 + J[0, 1] * d1
                    e1 = J[1, 0] * d0 + J[1, 1] * d1
                    if b < 2:
                        e0 += J[0, 2 + b] * dt
                        e1 += J[1, 2 + b] * dt
                    else:
                        e0 += J[0, 4] * za + J[0, 5] * zb
                        e1 += J[1, 4] * za + J[1, 5] * zb
                    Dc[0, c] = e0
                    Dc[1, c] = e1
        if project:
            fout[j, 0] = fx
            fout[j, 1] = fy
            for m in range(M):
                w = W[j, m]
                fhat[0, m] += w * fx
                fhat[1, m] += w * fy
                if not chain:
                    continue
                for q in range(3 * M):
                    dF[m, q] += w * Dc[0, q]
                    dF[M + m, q] += w * Dc[1, q]
                if implicit:
                    G2[m, 0] += w * p00
                    G2[m, 1] += w * p01
                    G2[M + m, 0] += w * p10
                    G2[M + m, 1] += w * p11
    Phi[0, 0] = p00
    Phi[0, 1] = p01
    Phi[1, 0] = p10
    Phi[1, 1] = p11
    return fx, fy, nsl, nop


@kernel
def _steady3(ux, uy, N, T, W, k, mu, kn, U0x, U0y, tol, max_cycles, want_jac, D, info):
    """Periodic tangential state (the convention of ``_aft_kernels._steady``).

    ``D`` (2, 3M) out: ``ds/dp`` along the plain transient from the mean-free
    start (only with ``want_jac``; the force path is the same either way).
    ``info`` (5,) out: ``[cycles, converged, slipping, residual, newton]``.
    Returns ``(sx, sy)``.
    """
    S = ux.shape[0]
    M = T.shape[1]
    sx = k * (ux[S - 1] - U0x)
    sy = k * (uy[S - 1] - U0y)
    if want_jac:
        for a in range(2):
            for q in range(3 * M):
                D[a, q] = 0.0
        for q in range(M):
            w = k * (T[S - 1, q] - (1.0 if q == 0 else 0.0))
            D[0, q] = w
            D[1, M + q] = w
    Fmax = 0.0
    for j in range(S):
        Fmax = max(Fmax, mu * N[j])
    Phi = np.empty((2, 2))
    J = np.empty((2, 6))
    Dn = np.empty((2, 3 * M))
    E1 = np.empty((1, 1))
    E2 = np.empty((1, 1))
    E3 = np.empty((1, 2))
    cyc = 0
    conv = 0.0
    slipping = 0.0
    res = math.inf
    nnewton = 0
    plain = want_jac
    px, py = sx, sy
    last_res = math.inf
    last_newton = False
    hold = 0
    while cyc < max_cycles:
        if plain:
            Dn[:, :] = D
        ex, ey, nsl, nop = _cycle3(ux, uy, N, T, W, k, mu, kn, sx, sy, plain, False, False, Dn, Phi, J,
                                   E1, E2, E3, E3)
        cyc += 1
        if nsl == 0 and nop == 0:
            conv = 1.0
            res = 0.0
            break
        res = math.hypot(ex - sx, ey - sy) / Fmax
        if res <= tol:
            conv = 1.0
            slipping = 1.0
            sx, sy = ex, ey
            if plain:
                D[:, :] = Dn
            break
        if last_newton and res > 0.5 * last_res:
            sx, sy = px, py
            last_newton = False
            hold = 3
            continue
        last_newton = False
        if plain:
            D[:, :] = Dn
        px, py = ex, ey
        last_res = res
        if hold > 0:
            hold -= 1
        elif cyc >= 2:
            a00 = 1.0 - Phi[0, 0]
            a01 = -Phi[0, 1]
            a10 = -Phi[1, 0]
            a11 = 1.0 - Phi[1, 1]
            det = a00 * a11 - a01 * a10
            if abs(det) > 1e-14:
                rx = ex - sx
                ry = ey - sy
                sx = sx + (a11 * rx - a01 * ry) / det
                sy = sy + (-a10 * rx + a00 * ry) / det
                nnewton += 1
                plain = False
                last_newton = True
                continue
        sx, sy = ex, ey
    info[0] = cyc
    info[1] = conv
    info[2] = slipping
    info[3] = res
    info[4] = nnewton
    return sx, sy


@kernel
def _normal3(uz, T, W, kn, n0, want_jac, fhat, dF, fout):
    """``n_j = max(n0 + kn u_z, 0)``: ``fhat[2] = W^T n - n0 e_0``, ``fout[:, 2] = n`` and, with
    ``want_jac``, ``dF[2M:, 2M:]`` (added to)."""
    S = uz.shape[0]
    M = T.shape[1]
    for j in range(S):
        Nj = n0 + kn * uz[j]
        n = Nj if Nj > 0.0 else 0.0
        fout[j, 2] = n
        for m in range(M):
            w = W[j, m]
            fhat[2, m] += w * n
            if want_jac and Nj > 0.0:
                wk = w * kn
                for q in range(M):
                    dF[2 * M + m, 2 * M + q] += wk * T[j, q]
    fhat[2, 0] -= n0


@kernel
def _aft3d_contact(c, U, T, W, k, mu, kn, n0, tol, max_cycles, want_jac, fhat, dF, fout, info,
                   ux, uy, uz, N, D, Dc, G2, Phi, J, inf5):
    """The AFT of 3D contact ``c`` (see :func:`aft3d_eval`): writes only row ``c`` of the outputs.

    The remaining arguments are scratch, fully written before they are read
    (so contacts sharing them cannot interact).
    """
    S = T.shape[0]
    M = T.shape[1]
    for j in range(S):
        x = 0.0
        y = 0.0
        z = 0.0
        for m in range(M):
            x += T[j, m] * U[c, 0, m]
            y += T[j, m] * U[c, 1, m]
            z += T[j, m] * U[c, 2, m]
        ux[j] = x
        uy[j] = y
        uz[j] = z
        N[j] = n0[c] + kn[c] * z
    fhat[c, :, :] = 0.0
    if want_jac:
        dF[c, :, :] = 0.0
        G2[:, :] = 0.0
    for i in range(8):
        info[c, i] = 0.0
    _normal3(uz, T, W, kn[c], n0[c], want_jac, fhat[c], dF[c], fout[c])
    if mu[c] == 0.0:
        fout[c, :, 0:2] = 0.0
        info[c, 1] = 1.0
        return
    sx, sy = _steady3(ux, uy, N, T, W, k[c], mu[c], kn[c], U[c, 0, 0], U[c, 1, 0], tol, max_cycles, want_jac,
                      D, inf5)
    implicit = inf5[2] > 0.5 and want_jac
    if want_jac:
        if implicit:
            Dc[:, :] = 0.0
        else:
            Dc[:, :] = D
    ex, ey, nsl, nop = _cycle3(ux, uy, N, T, W, k[c], mu[c], kn[c], sx, sy, want_jac, True, implicit, Dc,
                               Phi, J, fhat[c], dF[c], G2, fout[c])
    if implicit:
        a00 = 1.0 - Phi[0, 0]
        a01 = -Phi[0, 1]
        a10 = -Phi[1, 0]
        a11 = 1.0 - Phi[1, 1]
        det = a00 * a11 - a01 * a10
        if det != 0.0:
            for q in range(3 * M):
                X0 = (a11 * Dc[0, q] - a01 * Dc[1, q]) / det
                X1 = (-a10 * Dc[0, q] + a00 * Dc[1, q]) / det
                for i in range(2 * M):
                    dF[c, i, q] += G2[i, 0] * X0 + G2[i, 1] * X1
    for i in range(5):
        info[c, i] = inf5[i]
    info[c, 5] = nsl
    info[c, 6] = nop
    info[c, 7] = math.hypot(ex - sx, ey - sy)


@kernel
def _scratch3(S, M):
    """The scratch arrays of :func:`_aft3d_contact` for ``S`` samples and ``M`` coefficients."""
    return (np.empty(S), np.empty(S), np.empty(S), np.empty(S), np.empty((2, 3 * M)), np.empty((2, 3 * M)),
            np.empty((2 * M, 2)), np.empty((2, 2)), np.empty((2, 6)), np.empty(5))


@kernel
def aft3d_eval(U, T, W, k, mu, kn, n0, tol, max_cycles, want_jac, fhat, dF, fout, info):
    """AFT of 3D contacts (isotropic ``k``), one thread (see :func:`aft3d_eval_parallel`).

    ``U`` (C, 3, M) coefficients of ``(u_x, u_y, u_z)`` [m] (layout of
    ``_aft_kernels.aft_eval``); ``k, mu, kn, n0`` (C,).  Out: ``fhat`` (C, 3, M)
    (``f_x, f_y, n - n0``) [N], ``dF`` (C, 3M, 3M) [N/m] (only with
    ``want_jac``; otherwise not written and the Jacobian work skipped, the other
    outputs bit for bit the same), ``fout`` (C, S, 3) (``f_x, f_y, n``),
    ``info`` (C, 8) as ``aft_eval`` (``n_sep``: open segments).
    """
    S = T.shape[0]
    M = T.shape[1]
    ux, uy, uz, N, D, Dc, G2, Phi, J, inf5 = _scratch3(S, M)
    for c in range(U.shape[0]):
        _aft3d_contact(c, U, T, W, k, mu, kn, n0, tol, max_cycles, want_jac, fhat, dF, fout, info,
                       ux, uy, uz, N, D, Dc, G2, Phi, J, inf5)


@parallel_kernel
def aft3d_eval_parallel(U, T, W, k, mu, kn, n0, tol, max_cycles, want_jac, fhat, dF, fout, info):
    """:func:`aft3d_eval` with the contacts shared among Numba's threads (``prange``), same arguments
    and bit for bit the same results (each contact its own scratch and output rows, no sums
    across contacts)."""
    S = T.shape[0]
    M = T.shape[1]
    for c in prange(U.shape[0]):
        ux, uy, uz, N, D, Dc, G2, Phi, J, inf5 = _scratch3(S, M)
        _aft3d_contact(c, U, T, W, k, mu, kn, n0, tol, max_cycles, want_jac, fhat, dF, fout, info,
                       ux, uy, uz, N, D, Dc, G2, Phi, J, inf5)
