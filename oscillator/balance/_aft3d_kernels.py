"""The 3D contact's pieces of the AFT (isotropic ``kt``, exact law), private.

The AFT cycle itself (periodic steady state, projection, Jacobian) is the one
of :mod:`oscillator.balance._aft_kernels`, for any contact dimension; this
module holds what is particular to the 3D contact (``kn``, ``n0``).  The
relative displacement ``(u_x, u_y, u_z)`` of a contact is synthesised at ``S``
samples of one period, the unclipped normal load ``N_j = n0 + kn u_z(theta_j)``
follows (``n = max(N, 0)``, open at ``n = 0``), and the exact segment update of
``contact._law3d_kernels.segment3d_iso`` (with its Jacobian,
``contact._law3d_jac_kernels.seg3d_iso_d``; ``N`` linear along each segment)
runs to the periodic steady state.  A cycle through an opening forgets its
start (``f = 0`` while open), so it is periodic after the second cycle.

Force coefficients per contact, ``(3, M)``: ``f_x, f_y`` and ``n - n0`` (the
structure is in equilibrium under the preload at ``u = 0``: a static force
balances ``n0``); Jacobian ``(3M, 3M)`` with respect to the coefficients of
``(u_x, u_y, u_z)``.  A 3D contact's parameters in the AFT cycle are
``p = (ISO3, 1, k, mu, kn)`` and ``a0 = a1 = a2 = a3 = N`` (S,), the unclipped normal load at the
samples.
"""

from __future__ import annotations

from contact._jit import inline_kernel, kernel

__all__ = ["ISO3", "chain3", "normal3", "slip_max3", "start3"]

#: The kind of a 3D contact (``kn``, ``n0``; isotropic ``k``, exact law) among the 2D kinds
#: ``FREE, STUCK, ISO, ANISO`` of ``contact._law_jac_kernels`` (``oscillator.balance.aft.AFT.kind``).
ISO3 = 4


@kernel
def start3(k, ux, uy, T, U0x, U0y, want_jac, D):
    """The mean-free start ``s0 = k (u[S-1] - u_mean)`` and, with ``want_jac``, ``D = ds0/dp`` (2, 3M)."""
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
    return sx, sy


@kernel
def slip_max3(mu, N):
    """``max_j mu N_j``: the force scale of the periodicity residual [N]."""
    Fmax = 0.0
    for j in range(N.shape[0]):
        Fmax = max(Fmax, mu * N[j])
    return Fmax


@inline_kernel
def chain3(kn, j, jm, T, J, Dc):
    """``Dc`` (2, 3M) in/out: ``d f / d p`` through segment ``jm -> j`` with its Jacobian ``J`` (2, 6)
    (``du_x, du_y`` from the synthesis, ``N_a, N_b`` from ``u_z``)."""
    M = T.shape[1]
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


@kernel
def normal3(uz, T, W, kn, n0, want_jac, fhat, dF, fout):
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
