"""Numba kernels of the condensed multi-harmonic balance (private): linear terms, residual, Jacobian.

Public, validated wrappers live in :mod:`oscillator.balance.multi`.  For
harmonics ``h = 0..H`` of the contact displacements ``U_h`` (``P = 2C``
contact coordinates) the residual is ``U_h - U_lin,h(omega) + G_h(omega) F_h(U)``
with ``G_h = Phi^T diag(1/D_h) Phi`` (``docs/mhb.md``); ``F_h`` and its Jacobian
come from the AFT (:mod:`oscillator.balance._aft_kernels`).
"""

from __future__ import annotations

from contact._jit import kernel


@kernel
def mhb_linear(omega, H, mass, wr, zeta, Phi, qre, qim, G, dG, ul, dul):
    """Condensed linear terms at ``omega`` [rad/s] for harmonics ``0..H``.

    ``D_h = m_r (w_r^2 - h^2 omega^2 + 2 i zeta_r w_r h omega)``;
    ``G_h = Phi^T diag(1/D_h) Phi`` (P x P, ``P = 2C`` contact coordinates,
    ``Phi`` (N, P)), ``ul_1 = Phi^T diag(1/D_1) Q`` (the excitation is on
    the fundamental only) and their ``omega`` derivatives.
    ``G, dG`` complex (H+1, P, P) out; ``ul, dul`` complex (P,) out.
    """
    N = mass.shape[0]
    P = Phi.shape[1]
    for h in range(H + 1):
        for i in range(P):
            for j in range(P):
                G[h, i, j] = 0.0
                dG[h, i, j] = 0.0
    for i in range(P):
        ul[i] = 0.0
        dul[i] = 0.0
    for r in range(N):
        for h in range(H + 1):
            den = mass[r] * complex(wr[r] * wr[r] - h * h * omega * omega, 2.0 * zeta[r] * wr[r] * h * omega)
            Hr = 1.0 / den
            dH = -Hr * Hr * mass[r] * complex(-2.0 * h * h * omega, 2.0 * zeta[r] * wr[r] * h)
            for i in range(P):
                pi = Phi[r, i]
                if pi == 0.0:
                    continue
                for j in range(P):
                    pj = Phi[r, j]
                    G[h, i, j] += pi * pj * Hr
                    dG[h, i, j] += pi * pj * dH
            if h == 1:
                Q = complex(qre[r], qim[r])
                for i in range(P):
                    ul[i] += Phi[r, i] * Hr * Q
                    dul[i] += Phi[r, i] * dH * Q
    return 0


@kernel
def mhb_assemble(x, us, H, G, dG, ul, dul, fhat, dF, R, Jm):
    """Residual and Jacobian of the condensed multi-harmonic balance.

    Unknowns ``x`` (n + 1,), ``n = P (2H + 1)``, ``P = dC``: ``x[p*M + m] =
    us[p] * U[p, m]`` (contact coordinate ``p = 2c + a``, coefficient ``m`` as
    in :func:`aft_eval`), ``x[n]`` the frequency (its column is ``d/d omega``).
    Harmonic ``h`` of the residual, ``U_h - ul_h + G_h F_h`` (complex; real
    for ``h = 0``), scaled by ``us`` like the unknowns.  ``fhat`` (P, M),
    ``dF`` (C, dM, dM) from :func:`aft_eval` (``d = 2`` coordinates per contact,
    or 3 with 3D contacts, ``P = dC``).  ``R`` (n,), ``Jm`` (n, n+1) out.
    """
    P = us.shape[0]
    M = 2 * H + 1
    n = P * M
    d = dF.shape[1] // M
    for i in range(n):
        R[i] = 0.0
        for j in range(n + 1):
            Jm[i, j] = 0.0
    for p in range(P):
        sp = us[p]
        for h in range(H + 1):
            if h == 0:
                # real: U_0 + Re(G_0) F_0
                i0 = p * M
                acc = x[i0]
                dacc = 0.0
                for e in range(P):
                    g = G[0, p, e].real
                    acc += sp * g * fhat[e, 0]
                    dacc += sp * dG[0, p, e].real * fhat[e, 0]
                R[i0] = acc
                Jm[i0, n] = dacc
                Jm[i0, i0] += 1.0
                for e in range(P):
                    g = sp * G[0, p, e].real
                    if g == 0.0:
                        continue
                    c = e // d
                    a = e % d
                    rowF = dF[c, a * M + 0]
                    for b in range(d):
                        e2 = d * c + b
                        ise = 1.0 / us[e2]
                        for q in range(M):
                            Jm[i0, e2 * M + q] += g * rowF[b * M + q] * ise
                continue
            ir = p * M + 2 * h - 1
            ii = ir + 1
            re = x[ir]
            im = x[ii]
            if h == 1:
                re -= sp * ul[p].real
                im -= sp * ul[p].imag
                Jm[ir, n] -= sp * dul[p].real
                Jm[ii, n] -= sp * dul[p].imag
            for e in range(P):
                g = G[h, p, e]
                dg = dG[h, p, e]
                fr = fhat[e, 2 * h - 1]
                fi = fhat[e, 2 * h]
                re += sp * (g.real * fr - g.imag * fi)
                im += sp * (g.real * fi + g.imag * fr)
                Jm[ir, n] += sp * (dg.real * fr - dg.imag * fi)
                Jm[ii, n] += sp * (dg.real * fi + dg.imag * fr)
            R[ir] = re
            R[ii] = im
            Jm[ir, ir] += 1.0
            Jm[ii, ii] += 1.0
            for e in range(P):
                g = G[h, p, e]
                gr = sp * g.real
                gi = sp * g.imag
                if gr == 0.0 and gi == 0.0:
                    continue
                c = e // d
                a = e % d
                rowr = dF[c, a * M + 2 * h - 1]
                rowi = dF[c, a * M + 2 * h]
                for b in range(d):
                    e2 = d * c + b
                    ise = 1.0 / us[e2]
                    for q in range(M):
                        col = e2 * M + q
                        dr = rowr[b * M + q] * ise
                        di = rowi[b * M + q] * ise
                        Jm[ir, col] += gr * dr - gi * di
                        Jm[ii, col] += gr * di + gi * dr
    return 0


# --------------------------------------------------------------------------
# modal space: unknowns the modal harmonics q (N, M), for models with fewer
# modes than contact coordinates (docs/mhb.md, "Speed at scale")
# --------------------------------------------------------------------------


@kernel
def mhb_modal_linear(omega, H, mass, wr, zeta, lam, dlam):
    """Modal receptances ``lam[r, h] = 1 / D_h,r`` and ``dlam = d lam / d omega``.

    ``D_h,r = m_r (w_r^2 - h^2 omega^2 + 2 i zeta_r w_r h omega)``, complex
    (N, H + 1) out (the condensed ``G_h = Phi^T diag(lam[:, h]) Phi`` of
    :func:`mhb_linear`, unassembled).
    """
    N = mass.shape[0]
    for r in range(N):
        for h in range(H + 1):
            den = mass[r] * complex(wr[r] * wr[r] - h * h * omega * omega, 2.0 * zeta[r] * wr[r] * h * omega)
            Hr = 1.0 / den
            lam[r, h] = Hr
            dlam[r, h] = -Hr * Hr * mass[r] * complex(-2.0 * h * h * omega, 2.0 * zeta[r] * wr[r] * h)
    return 0


@kernel
def mhb_modal_residual(x, s, H, lam, dlam, qre, qim, PF, R, Jf):
    """Residual of the multi-harmonic balance in modal space and its ``omega`` column.

    Unknowns ``x[r*M + m] = s[r] q[r, m]`` (mode ``r``, real coefficient
    ``m`` as in :func:`aft_eval`); ``PF = Phi F`` (N, M) the modal contact
    forces.  Harmonic ``h`` of mode ``r``: ``s_r (q_h - lam_1 Q delta_h1 +
    lam_h (Phi F)_h)`` (complex; real for ``h = 0``), the modal form of
    :func:`mhb_assemble`'s condensed residual (``Phi^T`` of it).  ``R`` (n,),
    ``Jf`` (n,) its ``omega`` derivative at fixed ``x``, out.
    """
    N = s.shape[0]
    M = 2 * H + 1
    for r in range(N):
        sr = s[r]
        i0 = r * M
        R[i0] = x[i0] + sr * lam[r, 0].real * PF[r, 0]
        Jf[i0] = sr * dlam[r, 0].real * PF[r, 0]
        for h in range(1, H + 1):
            ir = i0 + 2 * h - 1
            g = lam[r, h]
            dg = dlam[r, h]
            fr = PF[r, 2 * h - 1]
            fi = PF[r, 2 * h]
            re = x[ir] + sr * (g.real * fr - g.imag * fi)
            im = x[ir + 1] + sr * (g.real * fi + g.imag * fr)
            dre = sr * (dg.real * fr - dg.imag * fi)
            dim = sr * (dg.real * fi + dg.imag * fr)
            if h == 1:
                q = complex(qre[r], qim[r])
                re -= sr * (g * q).real
                im -= sr * (g * q).imag
                dre -= sr * (dg * q).real
                dim -= sr * (dg * q).imag
            R[ir] = re
            R[ir + 1] = im
            Jf[ir] = dre
            Jf[ir + 1] = dim
    return 0


@kernel
def mhb_modal_project(PhiT, dF, c0, c1, V):
    """One side of the modal contact stiffness: ``V = dF_c (Phi_c (x) I_M)^T`` for contacts ``c0..c1-1``.

    ``V[(c - c0) d + a, m, q, t] = sum_b dF[c, a M + m, b M + q] PhiT[d c + b, t]``,
    ``(d (c1 - c0), M, M, N)`` out, so that ``Phi[:, d c0:d c1] @ V`` (one matrix
    product, ``V`` as ``(d (c1 - c0), M M N)``) is these contacts' share of
    ``Phi dF Phi^T`` in the layout ``[r, m, q, t]`` (row ``(r, m)``, column
    ``(t, q)``).  ``PhiT`` (P, N) the mode shapes transposed, ``dF`` (C, dM, dM)
    from :func:`aft_eval`.  The innermost loop runs over the modes (contiguous).
    """
    N = PhiT.shape[1]
    M = V.shape[1]
    d = dF.shape[1] // M
    for c in range(c0, c1):
        for a in range(d):
            row = (c - c0) * d + a
            for m in range(M):
                for q in range(M):
                    for t in range(N):
                        V[row, m, q, t] = 0.0
                    for b in range(d):
                        coef = dF[c, a * M + m, b * M + q]
                        if coef == 0.0:
                            continue
                        for t in range(N):
                            V[row, m, q, t] += coef * PhiT[d * c + b, t]
    return 0


@kernel
def mhb_modal_jacobian(K, s, H, lam, J):
    """Jacobian of :func:`mhb_modal_residual` in the scaled unknowns (but its last column).

    ``K[r*M + m, q, t] = (Phi dF Phi^T)[(r, m), (t, q)]`` (from
    :func:`mhb_modal_project`); ``J[r M + m, t M + q] = delta + s_r / s_t
    (lam_h K)`` with ``lam_h`` applied to the (Re, Im) row pair of harmonic
    ``h`` of mode ``r``.  ``J`` (n, n + 1) out, its column ``n`` untouched.
    """
    N = s.shape[0]
    M = 2 * H + 1
    for r in range(N):
        sr = s[r]
        i0 = r * M
        g0 = lam[r, 0].real
        for t in range(N):
            st = sr / s[t]
            for q in range(M):
                J[i0, t * M + q] = st * g0 * K[i0, q, t]
        for h in range(1, H + 1):
            ir = i0 + 2 * h - 1
            gr = lam[r, h].real
            gi = lam[r, h].imag
            for t in range(N):
                st = sr / s[t]
                for q in range(M):
                    kr = K[ir, q, t]
                    ki = K[ir + 1, q, t]
                    J[ir, t * M + q] = st * (gr * kr - gi * ki)
                    J[ir + 1, t * M + q] = st * (gr * ki + gi * kr)
        for m in range(M):
            J[i0 + m, i0 + m] += 1.0
    return 0
