"""Numba kernels of the alternating frequency-time evaluation (AFT) of the contacts (private).

Public, validated wrappers live in :mod:`oscillator.balance.aft`.  Kernels
take plain floats and arrays and write into ``out`` arrays.

Conventions: the contact force ``f`` is the force on the ground,
``f = k (u - w)``; the structure feels ``-f``.  ``F`` is the slip limit
``mu n`` [N] of a segment; ``F <= 0`` is separation (zero force).

:func:`aft_eval` synthesises the relative displacement of every contact at
``S`` samples of one period, runs the contact law (the differentiated segment
updates of :mod:`contact._law_jac_kernels`, or of
:mod:`contact._law3d_jac_kernels` for a 3D contact) to its periodic steady
state (:func:`_steady`, cycling with :func:`_cycle` and Newton's method on
the period map), and returns the Fourier coefficients of the force and their
exact Jacobian with respect to the displacement coefficients
(:func:`_final_pass`; skipped without ``want_jac``).  The convention for the
steady state is documented in ``docs/mhb.md``.

One AFT cycle for any contact dimension: :func:`_cycle`, :func:`_steady` and
:func:`_final_pass` are written once for the contact's scalars ``p = (kind,
substeps, k, mu, kn)`` and arrays ``a0 .. a3``: a 2D contact's ``(kind,
substeps, 0, 0, 0)`` with ``kpar[c], Fs[c], Fm[c], Lam[c]`` (the pieces below),
a 3D contact's ``(ISO3, 1, k, mu, kn)`` with its normal load ``N`` four times
(:mod:`oscillator.balance._aft3d_kernels`).  Only the segment update, the
chain of ``d f / d p`` through a segment, the mean-free start and the force
scale differ, by a branch on ``kind`` (predicted: one kind per contact).
Measured (numba 0.61) against the alternatives: a closure over the variant's
kernels misses Numba's on-disk cache in every new process, and a variant chosen
at compile time by ``numba.extending.overload`` made the per-sample loop of a
2D contact 20-25 % slower.  :func:`aft_eval` and :func:`aft_eval_parallel` take
the contacts' parameters ``par`` of either dimension (:func:`_variant`, per
contact) and run the one-contact kernel (:func:`_aft_contact`,
:func:`_aft3d_contact`) in one thread or over Numba's threads (``prange``), with
bit for bit the same results.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba.extending import overload

from contact._jit import inline_kernel, kernel, parallel_kernel, prange
from contact._law3d_jac_kernels import seg3d_iso_d
from contact._law_jac_kernels import FREE, STUCK, seg_sample

from ._aft3d_kernels import ISO3, chain3, normal3, slip_max3, start3


def _variant(two, three):
    """A function, callable from a kernel, that runs ``two(par, ...)`` for the parameters ``par`` of
    2D contacts (6 arrays) and ``three(par, ...)`` for those of 3D ones (4 arrays), chosen when the
    calling kernel is compiled.  ``two`` and ``three`` are kernels with the same arguments; their
    Python functions are compiled for the caller."""
    @functools.wraps(two.py_func)
    def call(*args):
        raise NotImplementedError("a kernel helper: call it from a kernel")

    @overload(call, jit_options={"error_model": "numpy"})
    @functools.wraps(two.py_func)
    def _compile(*args):
        return (two if len(args[0]) == 6 else three).py_func
    return call


# --------------------------------------------------------------------------
# the pieces of a 2D contact (its arrays: kp = kpar[c], Fs[c], Fm[c], Lam[c])
# --------------------------------------------------------------------------


@inline_kernel
def _chain2(j, jm, T, J, Dc):
    """``Dc`` (2, 2M) in/out: ``d f / d p`` through segment ``jm -> j`` with its Jacobian ``J`` (2, 4)."""
    M = T.shape[1]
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


@kernel
def _start2(kp, ux, uy, T, U0x, U0y, want_jac, D):
    """The mean-free start ``s0 = K (u[S-1] - u_mean)`` and, with ``want_jac``, ``D = ds0/dp`` (2, 2M)."""
    S = ux.shape[0]
    M = T.shape[1]
    kxx = kp[1]
    kxy = kp[2]
    kyy = kp[3]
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
    return sx, sy


@kernel
def _slip_max2(Fs):
    """``max_j Fs[j]``: the force scale of the periodicity residual [N]."""
    Fmax = 0.0
    for j in range(Fs.shape[0]):
        if Fs[j] > Fmax:
            Fmax = Fs[j]
    return Fmax


# --------------------------------------------------------------------------
# the AFT cycle of one contact, any dimension
# --------------------------------------------------------------------------


@kernel
def _cycle(p, a0, a1, a2, a3, ux, uy, T, W, sx, sy, chain, project, implicit, Dc, Phi, J, Jt, fhat, dF, G2,
           fout):
    """One period from the tangential force ``s`` before sample 0 (= the force at sample S-1).

    Segment ``j`` runs from ``u[j-1]`` to ``u[j]`` (``u[-1] = u[S-1]``): ``seg_sample`` for a 2D
    contact (slip limits ``Fs[j], Fm[j]``, re-contact fraction ``Lam[j]``; ``J`` (2, 4)),
    ``seg3d_iso_d`` for a 3D one (``N`` linear from ``N[j-1]`` to ``N[j]``; ``J`` (2, 6)).
    ``Phi`` (2, 2) out: ``d s_end / d s``.  ``chain``: ``Dc`` (2, dM) in/out, ``d f / d p``
    carried through the samples (``p`` the displacement coefficients, ``du_j / dp = T[j] - T[j-1]``).
    ``project``: add ``W[j, m] f_j`` to ``fhat[0:2]`` and store ``fout[:, 0:2]``; with ``chain``
    also ``W Dc`` to ``dF[0:2M]`` and, ``implicit``, ``W Phi_j`` to ``G2`` (2M, 2)
    (``Phi_j = d f_j / d s``).  Returns ``(sx_end, sy_end, n_slip, n_sep)``.
    """
    S = ux.shape[0]
    M = T.shape[1]
    Q = Dc.shape[1]
    three = p[0] == ISO3
    p00, p01, p10, p11 = 1.0, 0.0, 0.0, 1.0
    nsl = 0
    nsep = 0
    fx = sx
    fy = sy
    for j in range(S):
        jm = j - 1 if j > 0 else S - 1
        if three:
            fx, fy, code = seg3d_iso_d(fx, fy, ux[j] - ux[jm], uy[j] - uy[jm], p[2], p[3], a0[jm], a0[j], J)
        else:
            fx, fy, code = seg_sample(p[0], a0, p[1], fx, fy, ux[j] - ux[jm], uy[j] - uy[jm], a1[j], a2[j], a3[j],
                                      J, Jt)
        if code == 1:
            nsl += 1
        elif code == 2:
            nsep += 1
        n00 = J[0, 0] * p00 + J[0, 1] * p10
        n01 = J[0, 0] * p01 + J[0, 1] * p11
        n10 = J[1, 0] * p00 + J[1, 1] * p10
        n11 = J[1, 0] * p01 + J[1, 1] * p11
        p00, p01, p10, p11 = n00, n01, n10, n11
        if chain:
            if three:
                chain3(p[4], j, jm, T, J, Dc)
            else:
                _chain2(j, jm, T, J, Dc)
        if project:
            fout[j, 0] = fx
            fout[j, 1] = fy
            for m in range(M):
                w = W[j, m]
                fhat[0, m] += w * fx
                fhat[1, m] += w * fy
                if not chain:
                    continue
                for q in range(Q):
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
    return fx, fy, nsl, nsep


@kernel
def _steady(p, a0, a1, a2, a3, ux, uy, T, W, U0x, U0y, tol, max_cycles, want_jac, D, info):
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

    ``D`` (2, dM) out: ``ds/dp`` of the returned start state along the plain
    transient (used when the final cycle sticks); only with ``want_jac``
    (otherwise not written; the force path is the same either way).  ``info`` (5,) out:
    ``[cycles, converged, slipping, residual, newton_steps]``.
    Returns ``(sx, sy)``: the force before sample 0 in the periodic state.
    """
    M = T.shape[1]
    Q = D.shape[1]
    if p[0] == ISO3:
        sx, sy = start3(p[2], ux, uy, T, U0x, U0y, want_jac, D)
        Fmax = slip_max3(p[3], a0)
    else:
        sx, sy = _start2(a0, ux, uy, T, U0x, U0y, want_jac, D)
        Fmax = _slip_max2(a1)
    Phi = np.empty((2, 2))
    J = np.empty((2, 2 * (Q // M)))
    Jt = np.empty((2, 2 * (Q // M)))
    Dn = np.empty((2, Q))
    E = np.empty((1, 1))
    cyc = 0
    conv = 0.0
    slipping = 0.0
    res = math.inf
    nnewton = 0
    plain = want_jac  # D follows the plain transient (and is wanted)
    px, py = sx, sy
    last_res = math.inf
    last_newton = False
    hold = 0  # cycles without Newton after a rejected Newton step
    while cyc < max_cycles:
        if plain:
            Dn[:, :] = D
        ex, ey, nsl, nsep = _cycle(p, a0, a1, a2, a3, ux, uy, T, W, sx, sy, plain, False, False, Dn, Phi, J, Jt,
                                   E, E, E, E)
        cyc += 1
        if nsl == 0 and nsep == 0:
            # stick throughout: s is periodic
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
            # the Newton step did not pay: continue from the plain iterate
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
            # Newton on s - P(s) = 0: (I - Phi) ds = P(s) - s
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
def _final_pass(p, a0, a1, a2, a3, ux, uy, T, W, sx, sy, D, slipping, want_jac, fhat, dF, fout, Dc, G2, Phi, J,
                Jt):
    """The periodic cycle from ``s`` with the Fourier projection and its Jacobian (added to).

    ``fhat`` (d, M): ``fhat[a, m] += sum_j W[j, m] f_j[a]`` (``a = 0, 1``).
    ``dF`` (dM, dM) (only with ``want_jac``; otherwise not written):
    ``d fhat / d p`` (rows ``a*M + m``, columns ``b*M + m'`` for the
    coefficient ``m'`` of coordinate ``b``).

    ``slipping``: the start state is the fixed point of the period map,
    ``ds/dp = (I - Phi)^{-1} dP/dp`` (implicit function theorem), which is
    added to the explicit chain through the samples; otherwise ``ds/dp = D``.
    ``fout`` (S, d) out (columns 0, 1).  ``Dc, G2, Phi, J, Jt``: scratch.
    Returns ``(n_slip, n_sep, end-start mismatch)``.  The force path (``fhat``,
    ``fout``, the counts) does not depend on ``want_jac``.
    """
    M = T.shape[1]
    Q = Dc.shape[1]
    implicit = slipping and want_jac
    if want_jac:
        if implicit:
            Dc[:, :] = 0.0
            G2[:, :] = 0.0
        else:
            Dc[:, :] = D
    ex, ey, nsl, nsep = _cycle(p, a0, a1, a2, a3, ux, uy, T, W, sx, sy, want_jac, True, implicit, Dc, Phi, J, Jt,
                               fhat, dF, G2, fout)
    if implicit:
        a00 = 1.0 - Phi[0, 0]
        a01 = -Phi[0, 1]
        a10 = -Phi[1, 0]
        a11 = 1.0 - Phi[1, 1]
        det = a00 * a11 - a01 * a10
        if det != 0.0:
            for q in range(Q):
                X0 = (a11 * Dc[0, q] - a01 * Dc[1, q]) / det
                X1 = (-a10 * Dc[0, q] + a00 * Dc[1, q]) / det
                for i in range(2 * M):
                    dF[i, q] += G2[i, 0] * X0 + G2[i, 1] * X1
    return nsl, nsep, math.hypot(ex - sx, ey - sy)


@kernel
def _periodic(p, a0, a1, a2, a3, ux, uy, U0x, U0y, T, W, tol, max_cycles, want_jac, fhat, dF, fout, info, D, Dc,
              G2, Phi, J, Jt, inf5):
    """The periodic tangential force of one contact for the samples ``ux, uy`` (mean ``U0x, U0y``):
    :func:`_steady`, then :func:`_final_pass` adding to ``fhat`` (d, M) and ``dF`` (dM, dM), writing
    ``fout`` (S, d) (columns 0, 1) and ``info`` (8,) (see :func:`aft_eval`).  The rest: scratch."""
    sx, sy = _steady(p, a0, a1, a2, a3, ux, uy, T, W, U0x, U0y, tol, max_cycles, want_jac, D, inf5)
    nsl, nsep, mis = _final_pass(p, a0, a1, a2, a3, ux, uy, T, W, sx, sy, D, inf5[2] > 0.5, want_jac, fhat, dF,
                                 fout, Dc, G2, Phi, J, Jt)
    for i in range(5):
        info[i] = inf5[i]
    info[5] = nsl
    info[6] = nsep
    info[7] = mis


# --------------------------------------------------------------------------
# one contact, and the loops over the contacts
# --------------------------------------------------------------------------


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
def _synthesize(T, Ua, out):
    """``out[j] = sum_m T[j, m] Ua[m]``: the samples of one coordinate from its coefficients ``Ua`` (M,)."""
    for j in range(T.shape[0]):
        x = 0.0
        for m in range(T.shape[1]):
            x += T[j, m] * Ua[m]
        out[j] = x


@kernel
def _aft_contact(par, c, U, T, W, tol, max_cycles, want_jac, fhat, dF, fout, info, sc):
    """The AFT of 2D contact ``c`` (see :func:`aft_eval`): writes only row ``c`` of the outputs.

    ``sc``: the scratch of :func:`_scratch2`, fully written before it is read (so contacts
    sharing it cannot interact).
    """
    Fs, Fm, Lam, kind, kpar, substeps = par
    ux, uy, D, Dc, G2, Phi, J, Jt, inf5 = sc
    kd = kind[c]
    kp = kpar[c]
    for i in range(8):
        info[c, i] = 0.0
    if kd == FREE or kd == STUCK:
        _linear_contact(kd, kp, U[c], T, want_jac, fhat[c], dF[c], fout[c])
        info[c, 1] = 1.0
        return
    _synthesize(T, U[c, 0], ux)
    _synthesize(T, U[c, 1], uy)
    fhat[c, :, :] = 0.0
    if want_jac:
        dF[c, :, :] = 0.0
    _periodic((kd, substeps[c], 0.0, 0.0, 0.0), kp, Fs[c], Fm[c], Lam[c], ux, uy, U[c, 0, 0], U[c, 1, 0], T, W, tol, max_cycles,
              want_jac, fhat[c], dF[c], fout[c], info[c], D, Dc, G2, Phi, J, Jt, inf5)


@kernel
def _aft3d_contact(par, c, U, T, W, tol, max_cycles, want_jac, fhat, dF, fout, info, sc):
    """The AFT of 3D contact ``c`` (see :func:`aft_eval`): writes only row ``c`` of the outputs.

    ``sc``: the scratch of :func:`_scratch3`, fully written before it is read.
    """
    k, mu, kn, n0 = par
    ux, uy, uz, N, D, Dc, G2, Phi, J, Jt, inf5 = sc
    _synthesize(T, U[c, 0], ux)
    _synthesize(T, U[c, 1], uy)
    _synthesize(T, U[c, 2], uz)
    for j in range(N.shape[0]):
        N[j] = n0[c] + kn[c] * uz[j]
    fhat[c, :, :] = 0.0
    if want_jac:
        dF[c, :, :] = 0.0
    for i in range(8):
        info[c, i] = 0.0
    normal3(uz, T, W, kn[c], n0[c], want_jac, fhat[c], dF[c], fout[c])
    if mu[c] == 0.0:
        fout[c, :, 0:2] = 0.0
        info[c, 1] = 1.0
        return
    _periodic((ISO3, 1, k[c], mu[c], kn[c]), N, N, N, N, ux, uy, U[c, 0, 0], U[c, 1, 0], T, W, tol, max_cycles, want_jac,
              fhat[c], dF[c], fout[c], info[c], D, Dc, G2, Phi, J, Jt, inf5)


@kernel
def _scratch2(par, S, M):
    """The scratch of :func:`_aft_contact` for ``S`` samples and ``M`` coefficients."""
    return (np.empty(S), np.empty(S), np.empty((2, 2 * M)), np.empty((2, 2 * M)), np.empty((2 * M, 2)),
            np.empty((2, 2)), np.empty((2, 4)), np.empty((2, 4)), np.empty(5))


@kernel
def _scratch3(par, S, M):
    """The scratch of :func:`_aft3d_contact` for ``S`` samples and ``M`` coefficients."""
    return (np.empty(S), np.empty(S), np.empty(S), np.empty(S), np.empty((2, 3 * M)), np.empty((2, 3 * M)),
            np.empty((2 * M, 2)), np.empty((2, 2)), np.empty((2, 6)), np.empty((2, 6)), np.empty(5))


_contact = _variant(_aft_contact, _aft3d_contact)
_scratch = _variant(_scratch2, _scratch3)


@kernel
def aft_eval(U, T, W, par, tol, max_cycles, want_jac, fhat, dF, fout, info):
    """Alternating frequency-time evaluation of every contact (one thread; see :func:`aft_eval_parallel`).

    Parameters
    ----------
    U : (C, d, M)
        Real displacement coefficients of each contact and coordinate,
        ``[U_0, Re U_1, Im U_1, ..., Re U_H, Im U_H]`` with
        ``u(theta) = U_0 + sum_h Re(U_h e^{i h theta})`` [m]; ``d = 2``, or 3 for
        3D contacts (``u_x, u_y, u_z``).
    T : (S, M)
        Synthesis matrix ``[1, cos th, -sin th, cos 2th, ...]`` at
        ``th_j = 2 pi j / S``.
    W : (S, M)
        Projection weights (``T / S``, harmonics ``h >= 1`` doubled).
    par : tuple
        2D contacts: ``(Fs, Fm, Lam, kind, kpar, substeps)``: ``Fs`` (C, S) the slip
        limit on the segment ending at sample ``j`` [N] (``<= 0``: separated at
        sample ``j``), ``Fm`` (C, S) the slip limit at the segment's midpoint [N],
        ``Lam`` (C, S) the re-contact fraction of that segment (``< 0``: none, see
        ``seg_sample``), ``kind`` (C,) int (FREE, STUCK, ISO or ANISO), ``kpar``
        (C, 8) ``(k, kxx, kxy, kyy, c, s, k1, k2)``, ``substeps`` (C,) int
        return-mapping substeps per sample interval (ANISO).  3D contacts
        (isotropic ``k``): ``(k, mu, kn, n0)``, each (C,).
    tol, max_cycles
        Periodicity tolerance (relative to ``max F``) and cycle limit.
    want_jac : bool
        Compute ``dF``; without it ``dF`` is not written (it keeps its
        contents) and the Jacobian work is skipped; the other outputs are
        bit for bit the same.
    fhat : (C, d, M) out
        Force coefficients (same layout as ``U``; 3D: ``f_x, f_y, n - n0``) [N].
    dF : (C, dM, dM) out
        ``d fhat / d U`` per contact [N/m].
    fout : (C, S, d) out
        Force samples of the periodic cycle [N] (3D: ``f_x, f_y, n``).
    info : (C, 8) out
        ``[cycles, converged, slipping, residual, newton, n_slip, n_sep, mismatch]``
        (3D: ``n_sep`` counts the open segments).
    """
    sc = _scratch(par, T.shape[0], T.shape[1])
    for c in range(U.shape[0]):
        _contact(par, c, U, T, W, tol, max_cycles, want_jac, fhat, dF, fout, info, sc)


@parallel_kernel
def aft_eval_parallel(U, T, W, par, tol, max_cycles, want_jac, fhat, dF, fout, info):
    """:func:`aft_eval` with the contacts shared among Numba's threads (``prange``), same arguments.

    Every contact is computed by the same one-contact kernel as in :func:`aft_eval`, with its
    own scratch, and writes only its own rows of the outputs; nothing is summed across
    contacts, so the results are bit for bit those of :func:`aft_eval`.  Threads:
    ``numba.get_num_threads()`` of the calling thread.
    """
    S = T.shape[0]
    M = T.shape[1]
    for c in prange(U.shape[0]):
        sc = _scratch(par, S, M)
        _contact(par, c, U, T, W, tol, max_cycles, want_jac, fhat, dF, fout, info, sc)
