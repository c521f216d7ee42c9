"""Numba kernels of the alternating frequency-time evaluation (AFT) of the contacts (private).

Public, validated wrappers live in :mod:`oscillator.balance.aft`.  Kernels
take plain floats and arrays and write into ``out`` arrays.

Conventions: the contact force ``f`` is the force on the ground,
``f = k (u - w)``; the structure feels ``-f``.  ``F`` is the slip limit
``mu n`` [N] of a segment; ``F <= 0`` is separation (zero force).

:func:`aft_eval` synthesises the relative displacement of every contact at
``S`` samples of one period, runs the contact law (the differentiated segment
updates of :mod:`contact._law_jac_kernels`) to its periodic steady state
(:func:`_steady`, cycling with :func:`_cycle` and Newton's method on the
period map), and returns the Fourier coefficients of the force and their
exact Jacobian with respect to the displacement coefficients
(:func:`_final_pass`; skipped without ``want_jac``).  One contact is
:func:`_aft_contact`; :func:`aft_eval_parallel` runs the same per-contact
loop over Numba's threads (``prange``), with bit for bit the same results.  The
convention for the steady state is documented in
``docs/mhb.md``.
"""

from __future__ import annotations

import math

import numpy as np

from contact._jit import kernel, parallel_kernel, prange
from contact._law_jac_kernels import FREE, STUCK, seg_sample


@kernel
def _cycle(kind, kp, substeps, ux, uy, Fs, Fm, Lam, sx, sy, D, T, want_d, Phi, Dn, J, Jt):
    """One period from the force ``s`` before sample 0 (= the force at sample S-1).

    Segment ``j`` runs from ``u[j-1]`` to ``u[j]`` (``u[-1] = u[S-1]``) with
    slip limit ``Fs[j]``.  ``Phi`` (2, 2) out: ``d s_end / d s``.  With
    ``want_d``, ``Dn`` (2, 2M) out is ``d s_end / d p`` for ``d s / d p = D``
    (``p`` the displacement coefficients, ``du_j / dp = T[j] - T[j-1]``).
    Returns ``(sx_end, sy_end, n_slip, n_sep)``.
    """
    S = ux.shape[0]
    M = T.shape[1]
    p00 = 1.0
    p01 = 0.0
    p10 = 0.0
    p11 = 1.0
    if want_d:
        for a in range(2):
            for q in range(2 * M):
                Dn[a, q] = D[a, q]
    nsl = 0
    nsep = 0
    fx = sx
    fy = sy
    for j in range(S):
        jm = j - 1 if j > 0 else S - 1
        fx, fy, code = seg_sample(kind, kp, substeps, fx, fy, ux[j] - ux[jm], uy[j] - uy[jm], Fs[j],
                                  Fm[j], Lam[j], J, Jt)
        if code == 1:
            nsl += 1
        elif code == 2:
            nsep += 1
        n00 = J[0, 0] * p00 + J[0, 1] * p10
        n01 = J[0, 0] * p01 + J[0, 1] * p11
        n10 = J[1, 0] * p00 + J[1, 1] * p10
        n11 = J[1, 0] * p01 + J[1, 1] * p11
        p00, p01, p10, p11 = n00, n01, n10, n11
        if want_d:
            for q in range(M):
                dt = T[j, q] - T[jm, q]
                dx0 = Dn[0, q]
                dy0 = Dn[1, q]
                dx1 = Dn[0, M + q]
                dy1 = Dn[1, M + q]
                Dn[0, q] = J[0, 0] * dx0 + J[0, 1] * dy0 + J[0, 2] * dt
                Dn[1, q] = J[1, 0] * dx0 + J[1, 1] * dy0 + J[1, 2] * dt
                Dn[0, M + q] = J[0, 0] * dx1 + J[0, 1] * dy1 + J[0, 3] * dt
                Dn[1, M + q] = J[1, 0] * dx1 + J[1, 1] * dy1 + J[1, 3] * dt
    Phi[0, 0] = p00
    Phi[0, 1] = p01
    Phi[1, 0] = p10
    Phi[1, 1] = p11
    return fx, fy, nsl, nsep


@kernel
def _steady(kind, kp, substeps, ux, uy, Fs, Fm, Lam, T, U0x, U0y, tol, max_cycles, want_jac, D, info):
    """Periodic steady state of the contact for the periodic input ``u``.

    Start (the documented convention): the mean-free state, ``s0 = K (u[S-1] - u_mean)``
    (radially returned / return-mapped onto the disk by the first segment if
    outside).  Plain cycles follow; a cycle without any slip is periodic
    (stick is exact and linear), a cycle whose end state repeats its start to
    ``tol * max F`` is the periodic slip state.  From the third cycle on,
    while slipping, Newton's method on the fixed point ``s = P(s)`` with the
    chained Jacobian ``Phi = dP/ds`` accelerates the (geometric) convergence;
    a Newton step that does not halve the residual is replaced by the plain
    cycle.

    ``D`` (2, 2M) out: ``ds/dp`` of the returned start state along the plain
    transient (used when the final cycle sticks); only with ``want_jac``
    (otherwise not written; the force path is the same either way).  ``info`` (5,) out:
    ``[cycles, converged, slipping, residual, newton_steps]``.
    Returns ``(sx, sy)``: the force before sample 0 in the periodic state.
    """
    S = ux.shape[0]
    M = T.shape[1]
    kxx = kp[1]
    kxy = kp[2]
    kyy = kp[3]
    # mean-free start and its derivative
    dx = ux[S - 1] - U0x
    dy = uy[S - 1] - U0y
    sx = kxx * dx + kxy * dy
    sy = kxy * dx + kyy * dy
    if want_jac:
        for q in range(M):
            w = T[S - 1, q] - (1.0 if q == 0 else 0.0)
            D[0, q] = kxx * w
            D[1, q] = kxy * w
            D[0, M + q] = kxy * w
            D[1, M + q] = kyy * w
    Fmax = 0.0
    for j in range(S):
        if Fs[j] > Fmax:
            Fmax = Fs[j]
    Phi = np.empty((2, 2))
    Dn = np.empty((2, 2 * M))
    J = np.empty((2, 4))
    Jt = np.empty((2, 4))
    cyc = 0
    conv = 0.0
    slipping = 0.0
    res = math.inf
    nnewton = 0
    plain = want_jac  # D follows the plain transient (and is wanted)
    px = sx
    py = sy
    last_res = math.inf
    last_newton = False
    hold = 0  # cycles without Newton after a rejected Newton step
    while cyc < max_cycles:
        ex, ey, nsl, nsep = _cycle(kind, kp, substeps, ux, uy, Fs, Fm, Lam, sx, sy, D, T, plain, Phi, Dn, J, Jt)
        cyc += 1
        if nsl == 0 and nsep == 0:
            # stick throughout: s is periodic
            conv = 1.0
            slipping = 0.0
            res = 0.0
            break
        res = math.hypot(ex - sx, ey - sy) / Fmax
        if res <= tol:
            conv = 1.0
            slipping = 1.0
            sx = ex
            sy = ey
            if plain:
                for a in range(2):
                    for q in range(2 * M):
                        D[a, q] = Dn[a, q]
            break
        if last_newton and res > 0.5 * last_res:
            # the Newton step did not pay: continue from the plain iterate
            sx = px
            sy = py
            last_newton = False
            hold = 3
            continue
        last_newton = False
        if plain:
            for a in range(2):
                for q in range(2 * M):
                    D[a, q] = Dn[a, q]
        px = ex
        py = ey
        last_res = res
        if hold > 0:
            hold -= 1
        elif cyc >= 2:
            # Newton on s - P(s) = 0: (I - Phi) ds = P(s) - s
            a00 = 1.0 - Phi[0, 0]
            a01 = -Phi[0, 1]
            a10 = -Phi[1, 0]
            a11 = 1.0 - Phi[1, 1]
            det = a00 * a11 - a01 * a10
            rx = ex - sx
            ry = ey - sy
            if abs(det) > 1e-14:
                sx = sx + (a11 * rx - a01 * ry) / det
                sy = sy + (-a10 * rx + a00 * ry) / det
                nnewton += 1
                plain = False
                last_newton = True
                continue
        sx = ex
        sy = ey
    info[0] = cyc
    info[1] = conv
    info[2] = slipping
    info[3] = res
    info[4] = nnewton
    return sx, sy


@kernel
def _final_pass(kind, kp, substeps, ux, uy, Fs, Fm, Lam, T, W, sx, sy, D0, implicit, want_jac, fhat, dF, fout,
                stats):
    """The periodic cycle from ``s`` with the Fourier projection and its Jacobian.

    ``fhat`` (2, M) out: ``fhat[a, m] = sum_j W[j, m] f_j[a]``.
    ``dF`` (2M, 2M) out (only with ``want_jac``; otherwise not written):
    ``d fhat / d p`` (rows ``a*M + m``, columns ``b*M + m'`` for the
    coefficient ``m'`` of coordinate ``b``).

    ``implicit`` (the cycle slips): the start state is the fixed point of the
    period map, ``ds/dp = (I - Phi)^{-1} dP/dp`` (implicit function theorem),
    which is added to the explicit chain through the samples; otherwise
    ``ds/dp = D0``.  ``fout`` (S, 2) out; ``stats`` (3,) out:
    ``[n_slip, n_sep, end-start mismatch]``.  The force path (``fhat``,
    ``fout``, ``stats``) does not depend on ``want_jac``.
    """
    S = ux.shape[0]
    M = T.shape[1]
    M2 = 2 * M
    Dc = np.empty((2, M2))
    J = np.empty((2, 4))
    Jt = np.empty((2, 4))
    G2 = np.zeros((M2, 2))
    if want_jac:
        for a in range(2):
            for q in range(M2):
                Dc[a, q] = 0.0 if implicit else D0[a, q]
        for i in range(M2):
            for q in range(M2):
                dF[i, q] = 0.0
    for a in range(2):
        for m in range(M):
            fhat[a, m] = 0.0
    p00 = 1.0
    p01 = 0.0
    p10 = 0.0
    p11 = 1.0
    fx = sx
    fy = sy
    nsl = 0
    nsep = 0
    for j in range(S):
        jm = j - 1 if j > 0 else S - 1
        fx, fy, code = seg_sample(kind, kp, substeps, fx, fy, ux[j] - ux[jm], uy[j] - uy[jm], Fs[j],
                                  Fm[j], Lam[j], J, Jt)
        if code == 1:
            nsl += 1
        elif code == 2:
            nsep += 1
        fout[j, 0] = fx
        fout[j, 1] = fy
        for m in range(M):
            w = W[j, m]
            fhat[0, m] += w * fx
            fhat[1, m] += w * fy
        if not want_jac:
            continue
        for q in range(M):
            dt = T[j, q] - T[jm, q]
            dx0 = Dc[0, q]
            dy0 = Dc[1, q]
            dx1 = Dc[0, M + q]
            dy1 = Dc[1, M + q]
            Dc[0, q] = J[0, 0] * dx0 + J[0, 1] * dy0 + J[0, 2] * dt
            Dc[1, q] = J[1, 0] * dx0 + J[1, 1] * dy0 + J[1, 2] * dt
            Dc[0, M + q] = J[0, 0] * dx1 + J[0, 1] * dy1 + J[0, 3] * dt
            Dc[1, M + q] = J[1, 0] * dx1 + J[1, 1] * dy1 + J[1, 3] * dt
        n00 = J[0, 0] * p00 + J[0, 1] * p10
        n01 = J[0, 0] * p01 + J[0, 1] * p11
        n10 = J[1, 0] * p00 + J[1, 1] * p10
        n11 = J[1, 0] * p01 + J[1, 1] * p11
        p00, p01, p10, p11 = n00, n01, n10, n11
        for m in range(M):
            w = W[j, m]
            r0 = dF[m]
            r1 = dF[M + m]
            for q in range(M2):
                r0[q] += w * Dc[0, q]
                r1[q] += w * Dc[1, q]
            if implicit:
                G2[m, 0] += w * p00
                G2[m, 1] += w * p01
                G2[M + m, 0] += w * p10
                G2[M + m, 1] += w * p11
    stats[0] = nsl
    stats[1] = nsep
    stats[2] = math.hypot(fx - sx, fy - sy)
    if implicit and want_jac:
        a00 = 1.0 - p00
        a01 = -p01
        a10 = -p10
        a11 = 1.0 - p11
        det = a00 * a11 - a01 * a10
        if det != 0.0:
            X = np.empty((2, M2))
            for q in range(M2):
                bx = Dc[0, q]
                by = Dc[1, q]
                X[0, q] = (a11 * bx - a01 * by) / det
                X[1, q] = (-a10 * bx + a00 * by) / det
            for i in range(M2):
                g0 = G2[i, 0]
                g1 = G2[i, 1]
                for q in range(M2):
                    dF[i, q] += g0 * X[0, q] + g1 * X[1, q]


@kernel
def _linear_contact(kd, kp, Uc, T, want_jac, fhat, dF, fout):
    """A free (``f = 0``) or stuck (bonded, ``f = K u``) contact, ``Uc`` (2, M): linear and exact."""
    S = T.shape[0]
    M = T.shape[1]
    kxx = kp[1] if kd == STUCK else 0.0
    kxy = kp[2] if kd == STUCK else 0.0
    kyy = kp[3] if kd == STUCK else 0.0
    for m in range(M):
        fhat[0, m] = kxx * Uc[0, m] + kxy * Uc[1, m]
        fhat[1, m] = kxy * Uc[0, m] + kyy * Uc[1, m]
    if want_jac:
        for i in range(2 * M):
            for q in range(2 * M):
                dF[i, q] = 0.0
        for m in range(M):
            dF[m, m] = kxx
            dF[m, M + m] = kxy
            dF[M + m, m] = kxy
            dF[M + m, M + m] = kyy
    for j in range(S):
        x = 0.0
        y = 0.0
        for m in range(M):
            x += T[j, m] * Uc[0, m]
            y += T[j, m] * Uc[1, m]
        fout[j, 0] = kxx * x + kxy * y
        fout[j, 1] = kxy * x + kyy * y


@kernel
def _aft_contact(c, U, T, W, Fs, Fm, Lam, kind, kpar, substeps, tol, max_cycles, want_jac, fhat, dF, fout, info,
                 ux, uy, D, inf5, st):
    """The AFT of contact ``c`` (see :func:`aft_eval`): writes only row ``c`` of the outputs.

    ``ux, uy`` (S,), ``D`` (2, 2M), ``inf5`` (5,), ``st`` (3,): scratch, fully
    written before they are read (so contacts sharing them cannot interact).
    """
    S = T.shape[0]
    M = T.shape[1]
    kd = kind[c]
    kp = kpar[c]
    for i in range(8):
        info[c, i] = 0.0
    if kd == FREE or kd == STUCK:
        _linear_contact(kd, kp, U[c], T, want_jac, fhat[c], dF[c], fout[c])
        info[c, 1] = 1.0
        return
    for j in range(S):
        x = 0.0
        y = 0.0
        for m in range(M):
            x += T[j, m] * U[c, 0, m]
            y += T[j, m] * U[c, 1, m]
        ux[j] = x
        uy[j] = y
    sub = substeps[c]
    Fc = Fs[c]
    Lc = Lam[c]
    Fmc = Fm[c]
    sx, sy = _steady(kd, kp, sub, ux, uy, Fc, Fmc, Lc, T, U[c, 0, 0], U[c, 1, 0], tol, max_cycles, want_jac, D,
                     inf5)
    implicit = inf5[2] > 0.5
    _final_pass(kd, kp, sub, ux, uy, Fc, Fmc, Lc, T, W, sx, sy, D, implicit, want_jac, fhat[c], dF[c], fout[c],
                st)
    for i in range(5):
        info[c, i] = inf5[i]
    info[c, 5] = st[0]
    info[c, 6] = st[1]
    info[c, 7] = st[2]


@kernel
def _scratch(S, M):
    """The scratch arrays of :func:`_aft_contact` for ``S`` samples and ``M`` coefficients."""
    return np.empty(S), np.empty(S), np.empty((2, 2 * M)), np.empty(5), np.empty(3)


@kernel
def aft_eval(U, T, W, Fs, Fm, Lam, kind, kpar, substeps, tol, max_cycles, want_jac, fhat, dF, fout, info):
    """Alternating frequency-time evaluation of every contact (one thread; see :func:`aft_eval_parallel`).

    Parameters
    ----------
    U : (C, 2, M)
        Real displacement coefficients of each contact and coordinate,
        ``[U_0, Re U_1, Im U_1, ..., Re U_H, Im U_H]`` with
        ``u(theta) = U_0 + sum_h Re(U_h e^{i h theta})`` [m].
    T : (S, M)
        Synthesis matrix ``[1, cos th, -sin th, cos 2th, ...]`` at
        ``th_j = 2 pi j / S``.
    W : (S, M)
        Projection weights (``T / S``, harmonics ``h >= 1`` doubled).
    Fs : (C, S)
        Slip limit on the segment ending at sample ``j`` [N] (``<= 0``:
        separated at sample ``j``).
    Fm : (C, S)
        Slip limit at the segment's midpoint [N].
    Lam : (C, S)
        Re-contact fraction of that segment (``< 0``: none), see
        :func:`seg_sample`.
    kind : (C,) int
        FREE, STUCK, ISO or ANISO.
    kpar : (C, 8)
        ``(k, kxx, kxy, kyy, c, s, k1, k2)``.
    substeps : (C,) int
        Return-mapping substeps per sample interval (ANISO).
    tol, max_cycles
        Periodicity tolerance (relative to ``max F``) and cycle limit.
    want_jac : bool
        Compute ``dF``; without it ``dF`` is not written (it keeps its
        contents) and the Jacobian work is skipped; the other outputs are
        bit for bit the same.
    fhat : (C, 2, M) out
        Force coefficients (same layout as ``U``) [N].
    dF : (C, 2M, 2M) out
        ``d fhat / d U`` per contact [N/m].
    fout : (C, S, 2) out
        Force samples of the periodic cycle [N].
    info : (C, 8) out
        ``[cycles, converged, slipping, residual, newton, n_slip, n_sep, mismatch]``.
    """
    S = T.shape[0]
    M = T.shape[1]
    ux, uy, D, inf5, st = _scratch(S, M)
    for c in range(U.shape[0]):
        _aft_contact(c, U, T, W, Fs, Fm, Lam, kind, kpar, substeps, tol, max_cycles, want_jac, fhat, dF, fout,
                     info, ux, uy, D, inf5, st)


@parallel_kernel
def aft_eval_parallel(U, T, W, Fs, Fm, Lam, kind, kpar, substeps, tol, max_cycles, want_jac, fhat, dF, fout,
                      info):
    """:func:`aft_eval` with the contacts shared among Numba's threads (``prange``), same arguments.

    Every contact is computed by the same :func:`_aft_contact` as in
    :func:`aft_eval`, with its own scratch, and writes only its own rows of
    the outputs; nothing is summed across contacts, so the results are bit
    for bit those of :func:`aft_eval`.  Threads: ``numba.get_num_threads()``
    of the calling thread.
    """
    S = T.shape[0]
    M = T.shape[1]
    for c in prange(U.shape[0]):
        ux, uy, D, inf5, st = _scratch(S, M)
        _aft_contact(c, U, T, W, Fs, Fm, Lam, kind, kpar, substeps, tol, max_cycles, want_jac, fhat, dF, fout,
                     info, ux, uy, D, inf5, st)
