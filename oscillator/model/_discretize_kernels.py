"""Exact one-step maps of the modal equations as Numba kernels (private; no scipy, no allocation).

The kernels of :mod:`oscillator.model.discretize` (``oscillator/discretize.py``
before issue 10) in a form that also runs inside a ``numba.cfunc``: the
native ``ModalOscillator2DOF`` FMU (``fmu_src/native/``) links them with a C
FMI wrapper.  Every buffer is flat float64, passed by the caller (numpy
arrays, or ``CPointer(float64)`` in the cfunc), only indexed; nothing
allocates, raises or calls scipy.

Model (module docstring of ``oscillator.model.discretize``): with
``z = (q, q_dot)`` (``2N``), the excitation phasor ``e = (cos omega t,
sin omega t)`` and the force on the body ``f(t) = f_k + (t - t_k) s_k``,
Van Loan's block matrix

.. math::

    \\mathbf M = \\begin{pmatrix} A & B_Q & B_f & 0 \\\\ 0 & W & 0 & 0 \\\\
    0 & 0 & 0 & I \\\\ 0 & 0 & 0 & 0 \\end{pmatrix}, \\qquad
    \\exp(h \\mathbf M) = \\begin{pmatrix} \\Phi_h & \\Gamma_e & \\Gamma_0
    & \\Gamma_1 \\\\ & \\cdots & & \\end{pmatrix},

gives ``z_{k+1} = Phi_h z_k + Gamma_e e_k + Gamma_0 f_k + Gamma_1 s_k``, exact
for a piecewise-linear force.  :func:`expm` is the scaling-and-squaring
Pade approximant of Al-Mohy & Higham (2009), the algorithm of
``scipy.linalg.expm``: degree 3-13 and scaling chosen from
``||A^p||_1^(1/p)`` (with the ``ell`` correction), not from ``||A||_1``,
which overstates the Van Loan matrices of stiff systems and would square
needlessly often.

Layouts
-------
``par`` (``7 N + 1``): masses ``m_r`` [kg] (N), natural frequencies
``f_r`` [Hz] (N), damping ratios ``zeta_r`` (N), mode shapes at the
contact ``phi_rx, phi_ry`` (2 N, mode by mode), excitation amplitudes
``Q_r`` [N] (N), phases ``alpha_r`` [deg] (N), excitation frequency [Hz]
(for N = 2 the order of the oscillator FMU's parameters).

``big`` (``(2N + 4) x (2N + 6)``, row-major): the stacked maps
``[Phi_h, Gamma_e, Gamma_0, Gamma_1]`` (``2N`` rows) followed by their
output rows ``C [Phi_h, ...]`` (4 rows: ``x, y, v_x, v_y``), as
``ModalPropagator.advance`` uses them.

``work``: at least :func:`work_size` ``(N)`` values.
"""

from __future__ import annotations

import math

from contact._jit import kernel

__all__ = ["expm", "pade_structure", "modal_maps", "modal_advance", "modal_hold_step", "modal_motion",
           "work_size", "big_size"]

# Pade coefficients b_0..b_m (Higham 2005, Table 10.4 of Higham's "Functions of Matrices")
_B13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
        129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
        40840800.0, 960960.0, 16380.0, 182.0, 1.0)
_B9 = (17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0,
       110880.0, 3960.0, 90.0, 1.0)
_B7 = (17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0)
_B5 = (30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0)
_B3 = (120.0, 60.0, 12.0, 1.0)
# Al-Mohy & Higham (2009), Table 3.1 / scipy's pick_pade_structure: theta_m, the bound on
# d_p = ||A^p||^(1/p) below which degree m is accurate to unit round-off u = 2^-53
_THETA3 = 1.495585217958292e-2
_THETA5 = 2.539398330063230e-1
_THETA7 = 9.504178996162932e-1
_THETA9 = 2.097847961257068e0
_THETA13 = 4.25
# u / |c_(2m+1)| for m = 3, 5, 7, 9, 13 (c: the leading coefficient of the Pade error series),
# the scale of the ell(A, m) test of Al-Mohy & Higham (2009), eq. (3.13)
_ELL3 = 1.1191048088221578e-11
_ELL5 = 1.1167770708198077e-06
_ELL7 = 4.9826124310493469e-01
_ELL9 = 6.5662862500000000e+05
_ELL13 = 1.2573361865339437e+19
_TWO_M26 = 2.0 ** -26
_MAX_SQUARINGS = 1100            # bound for non-finite input (no endless loop in the FMU)

def work_size(n_modes: int) -> int:
    """Length of the ``work`` buffer of :func:`modal_maps` for ``n_modes`` modes."""
    m = 2 * n_modes + 6
    return 9 * m * m


def big_size(n_modes: int) -> int:
    """Length of the ``big`` buffer (``(2N + 4) (2N + 6)``)."""
    return (2 * n_modes + 4) * (2 * n_modes + 6)


@kernel
def _matmul(a, ao, b, bo, c, co, n):
    """``c = a b`` for ``n x n`` row-major blocks at offsets ``ao``, ``bo``, ``co``."""
    for i in range(n):
        for j in range(n):
            c[co + i * n + j] = 0.0
        for k in range(n):
            aik = a[ao + i * n + k]
            for j in range(n):
                c[co + i * n + j] += aik * b[bo + k * n + j]


@kernel
def _solve(w, qo, po, n):
    """Overwrite ``P`` with ``Q^-1 P`` (Gaussian elimination, partial pivoting; Q destroyed)."""
    for col in range(n):
        piv = col
        best = abs(w[qo + col * n + col])
        for r in range(col + 1, n):
            v = abs(w[qo + r * n + col])
            if v > best:
                best = v
                piv = r
        if piv != col:
            for j in range(n):
                t = w[qo + col * n + j]
                w[qo + col * n + j] = w[qo + piv * n + j]
                w[qo + piv * n + j] = t
                t = w[po + col * n + j]
                w[po + col * n + j] = w[po + piv * n + j]
                w[po + piv * n + j] = t
        d = w[qo + col * n + col]
        for r in range(col + 1, n):
            fct = w[qo + r * n + col] / d
            if fct != 0.0:
                for j in range(col, n):
                    w[qo + r * n + j] -= fct * w[qo + col * n + j]
                for j in range(n):
                    w[po + r * n + j] -= fct * w[po + col * n + j]
    for col in range(n - 1, -1, -1):
        d = w[qo + col * n + col]
        for j in range(n):
            w[po + col * n + j] /= d
        for r in range(col):
            fct = w[qo + r * n + col]
            if fct != 0.0:
                for j in range(n):
                    w[po + r * n + j] -= fct * w[po + col * n + j]


@kernel
def _norm1(w, ao, n):
    """1-norm (largest column sum of magnitudes) of the ``n x n`` block at ``w[ao]``."""
    norm = 0.0
    for j in range(n):
        s = 0.0
        for i in range(n):
            s += abs(w[ao + i * n + j])
        if s > norm:
            norm = s
    return norm


@kernel
def _spin_from_ones(w, wo, n, vo, k, scale):
    """``|| (scale |A|)^k ||_1`` exactly, by ``k`` products ``v <- scale v^T |A|`` from ``v = 1``.

    ``A`` at ``w[wo]``; ``v`` at ``w[vo:vo + n]``, ``w[vo + n:vo + 2n]``
    scratch.  For a non-negative matrix ``max(1^T B) = ||B||_1``, so this is
    the exact value of the estimate ``normest`` of Al-Mohy & Higham (2009).
    """
    to = vo + n
    for j in range(n):
        w[vo + j] = 1.0
    for _ in range(k):
        for j in range(n):
            acc = 0.0
            for i in range(n):
                acc += w[vo + i] * abs(w[wo + i * n + j])
            w[to + j] = acc * scale
        for j in range(n):
            w[vo + j] = w[to + j]
    big = 0.0
    for j in range(n):
        if w[vo + j] > big:
            big = w[vo + j]
    return big


@kernel
def pade_structure(w, wo, n):
    """Degree ``m`` and squarings ``s`` of Al-Mohy & Higham (2009), Algorithm 5.1 (scipy's choice).

    With ``A`` at block 0 of ``w[wo:]`` (blocks of ``n^2``) writes
    ``A^2, A^4, A^6`` into blocks 1-3 (and ``A^8`` into block 4 when
    ``m = 9``); block 7 holds the vectors of the ``ell`` tests.  The
    decisions use ``d_p = ||A^p||_1^(1/p)``, which for the non-normal Van Loan
    matrices is far below ``||A||_1`` (e.g. 30 against 2e4), not the 1-norm:
    the 1-norm overstates the scaling and every needless squaring doubles the
    round-off.  Returns ``(m, s)``; the caller scales by ``2^-s``.
    """
    nn = n * n
    vo = wo + 7 * nn
    _matmul(w, wo, w, wo, w, wo + nn, n)                  # A^2
    _matmul(w, wo + nn, w, wo + nn, w, wo + 2 * nn, n)    # A^4
    _matmul(w, wo + 2 * nn, w, wo + nn, w, wo + 3 * nn, n)  # A^6
    norm = _spin_from_ones(w, wo, n, vo, 1, 1.0)                # ||A||_1
    d4 = _norm1(w, wo + 2 * nn, n) ** 0.25
    d6 = _norm1(w, wo + 3 * nn, n) ** (1.0 / 6.0)
    eta1 = max(d4, d6)
    if eta1 < _THETA3 and _spin_from_ones(w, wo, n, vo, 7, 1.0) <= norm * _ELL3:
        return 3, 0
    if eta1 < _THETA5 and _spin_from_ones(w, wo, n, vo, 11, 1.0) <= norm * _ELL5:
        return 5, 0
    _matmul(w, wo + 2 * nn, w, wo + 2 * nn, w, wo + 4 * nn, n)   # A^8
    d8 = _norm1(w, wo + 4 * nn, n) ** 0.125
    eta3 = max(d6, d8)
    if eta3 < _THETA7 and _spin_from_ones(w, wo, n, vo, 15, 1.0) <= norm * _ELL7:
        return 7, 0
    if eta3 < _THETA9 and _spin_from_ones(w, wo, n, vo, 19, 1.0) <= norm * _ELL9:
        return 9, 0
    _matmul(w, wo + 3 * nn, w, wo + 2 * nn, w, wo + 4 * nn, n)   # A^10 (A^8 no longer needed)
    d10 = _norm1(w, wo + 4 * nn, n) ** 0.1
    eta5 = min(eta3, max(d8, d10))
    s = 0
    scale = 1.0
    while eta5 * scale > _THETA13 and s < _MAX_SQUARINGS:
        scale *= 0.5
        s += 1
    # ell(2^-s A, 13): || |2^-s A|^27 ||_1 / ||2^-s A||_1 against u / |c_27|, in steps of 2^26
    ratio = _spin_from_ones(w, wo, n, vo, 27, scale) / (norm * scale) / _ELL13
    while ratio > 1.0 and s < _MAX_SQUARINGS:
        ratio *= _TWO_M26
        s += 1
    return 13, s


@kernel
def _pade_low(w, wo, n, b, deg):
    """Pade degree ``deg`` in {3, 5, 7, 9} of the ``A`` at block 0: U at block 5, V at block 6.

    Blocks of ``n^2`` values from ``w[wo]``: 0 A, ``p`` = 1..4 ``A^(2p)`` (up
    to ``A^(deg-1)``, from :func:`pade_structure`), 7 scratch.
    """
    nn = n * n
    npow = (deg - 1) // 2            # powers A^2 .. A^(deg-1)
    for idx in range(nn):
        u = 0.0
        v = 0.0
        for p in range(npow, 0, -1):
            u += b[2 * p + 1] * w[wo + p * nn + idx]
            v += b[2 * p] * w[wo + p * nn + idx]
        if idx % (n + 1) == 0:
            u += b[1]
            v += b[0]
        w[wo + 7 * nn + idx] = u
        w[wo + 6 * nn + idx] = v
    _matmul(w, wo, w, wo + 7 * nn, w, wo + 5 * nn, n)


@kernel
def _pade13(w, wo, n):
    """Pade degree 13 of the (scaled) ``A`` at block 0, its powers 2, 4, 6 at blocks 1-3.

    U at block 5, V at block 6; blocks 4, 7 and 8 scratch.
    """
    nn = n * n
    b = _B13
    o1 = wo + nn
    o2 = wo + 2 * nn
    o3 = wo + 3 * nn
    o4 = wo + 4 * nn
    o7 = wo + 7 * nn
    o8 = wo + 8 * nn
    for idx in range(nn):
        a2 = w[o1 + idx]
        a4 = w[o2 + idx]
        a6 = w[o3 + idx]
        w[o4 + idx] = b[13] * a6 + b[11] * a4 + b[9] * a2        # inner of U
        w[o7 + idx] = b[12] * a6 + b[10] * a4 + b[8] * a2        # inner of V
    _matmul(w, o3, w, o4, w, o8, n)        # A6 (inner U)
    for idx in range(nn):
        u = w[o8 + idx] + b[7] * w[o3 + idx] + b[5] * w[o2 + idx] + b[3] * w[o1 + idx]
        if idx % (n + 1) == 0:
            u += b[1]
        w[o4 + idx] = u
    _matmul(w, wo, w, o4, w, wo + 5 * nn, n)   # U = A (...)
    _matmul(w, o3, w, o7, w, o8, n)            # A6 (inner V)
    for idx in range(nn):
        v = w[o8 + idx] + b[6] * w[o3 + idx] + b[4] * w[o2 + idx] + b[2] * w[o1 + idx]
        if idx % (n + 1) == 0:
            v += b[0]
        w[wo + 6 * nn + idx] = v


@kernel
def expm(w, wo, n):
    """``exp(A)`` of the ``n x n`` row-major ``A`` at ``w[wo:]``; returns the offset of the result.

    ``w[wo:wo + 9 n^2]`` is the work space (``A`` is overwritten).  Scaling
    and squaring with a diagonal Pade approximant, the algorithm of
    Al-Mohy & Higham (2009) that ``scipy.linalg.expm`` implements: degree
    ``m`` in {3, 5, 7, 9, 13} and scaling ``2^-s`` from the estimates
    ``||A^p||_1^(1/p)`` (:func:`pade_structure`), exact 1-norms (``n`` is small).
    """
    nn = n * n
    m, sq = pade_structure(w, wo, n)
    if sq > 0:
        s1 = 0.5 ** sq                 # powers of two: the scaled powers are exact
        s2 = s1 * s1
        s4 = s2 * s2
        s6 = s4 * s2
        for idx in range(nn):
            w[wo + idx] *= s1
            w[wo + nn + idx] *= s2
            w[wo + 2 * nn + idx] *= s4
            w[wo + 3 * nn + idx] *= s6
    if m == 3:
        _pade_low(w, wo, n, _B3, 3)
    elif m == 5:
        _pade_low(w, wo, n, _B5, 5)
    elif m == 7:
        _pade_low(w, wo, n, _B7, 7)
    elif m == 9:
        _pade_low(w, wo, n, _B9, 9)
    else:
        _pade13(w, wo, n)
    # r_m = (V - U)^-1 (V + U) = I + 2 (V - U)^-1 U (as scipy: the identity is added exactly,
    # only the small correction carries the round-off of the solve): U at block 7, V - U at 8
    for idx in range(nn):
        u = w[wo + 5 * nn + idx]
        w[wo + 7 * nn + idx] = u
        w[wo + 8 * nn + idx] = w[wo + 6 * nn + idx] - u
    _solve(w, wo + 8 * nn, wo + 7 * nn, n)
    for idx in range(nn):
        w[wo + 7 * nn + idx] *= 2.0
        if idx % (n + 1) == 0:
            w[wo + 7 * nn + idx] += 1.0
    src = wo + 7 * nn
    for _ in range(sq):
        dst = wo + 6 * nn if src == wo + 7 * nn else wo + 7 * nn
        _matmul(w, src, w, src, w, dst, n)
        src = dst
    return src


@kernel
def modal_maps(nm, par, h, big, work):
    """Write the stacked exact maps for the step ``h`` [s] into ``big`` (module docstring).

    ``work``: :func:`work_size` values, the work space of :func:`expm` (the
    Van Loan matrix ``h M``, ``m = 2N + 6``, is built in its first ``m^2``).
    """
    n2 = 2 * nm
    m = n2 + 6
    mm = m * m
    om = 2.0 * math.pi * par[7 * nm]
    for idx in range(mm):
        work[idx] = 0.0
    for r in range(nm):
        mass = par[r]
        w = 2.0 * math.pi * par[nm + r]
        zeta = par[2 * nm + r]
        a = par[6 * nm + r] * (math.pi / 180.0)
        q = par[5 * nm + r]
        row = (nm + r) * m
        work[r * m + nm + r] = h                      # dq/dt = q_dot
        work[row + r] = -(w * w) * h                  # -Omega^2
        work[row + nm + r] = -(2.0 * zeta * w) * h    # -2 Z Omega
        work[row + n2] = q * math.cos(a) / mass * h   # B_Q
        work[row + n2 + 1] = -q * math.sin(a) / mass * h
        work[row + n2 + 2] = par[3 * nm + 2 * r] / mass * h      # B_f
        work[row + n2 + 3] = par[3 * nm + 2 * r + 1] / mass * h
    work[n2 * m + n2 + 1] = -om * h                   # W = [[0, -om], [om, 0]]
    work[(n2 + 1) * m + n2] = om * h
    work[(n2 + 2) * m + n2 + 4] = h                   # df/dt = s
    work[(n2 + 3) * m + n2 + 5] = h
    e = expm(work, 0, m)
    for i in range(n2):
        for j in range(m):
            big[i * m + j] = work[e + i * m + j]
    for k in range(4):
        vel = k // 2                 # rows x, y on q; v_x, v_y on q_dot
        d = k % 2
        for j in range(m):
            acc = 0.0
            for r in range(nm):
                acc += par[3 * nm + 2 * r + d] * work[e + (vel * nm + r) * m + j]
            big[(n2 + k) * m + j] = acc
    return 0


@kernel
def modal_advance(nm, big, z, t, omega, fx, fy, sx, sy, out):
    """``out = big (z, cos(omega t), sin(omega t), f, s)``: new ``z`` (2N) then ``x, y, v_x, v_y``."""
    n2 = 2 * nm
    m = n2 + 6
    wt = omega * t
    c = math.cos(wt)
    s = math.sin(wt)
    for i in range(n2 + 4):
        o = i * m
        acc = 0.0
        for j in range(n2):
            acc += big[o + j] * z[j]
        acc += big[o + n2] * c
        acc += big[o + n2 + 1] * s
        acc += big[o + n2 + 2] * fx
        acc += big[o + n2 + 3] * fy
        acc += big[o + n2 + 4] * sx
        acc += big[o + n2 + 5] * sy
        out[i] = acc
    return 0


@kernel
def modal_motion(nm, par, z, out):
    """Contact point motion ``(x, y, v_x, v_y)`` of the state ``z`` (``C z``)."""
    for k in range(4):
        vel = k // 2
        d = k % 2
        acc = 0.0
        for r in range(nm):
            acc += par[3 * nm + 2 * r + d] * z[vel * nm + r]
        out[k] = acc
    return 0


@kernel
def modal_hold_step(nm, par, big, z, t, fx, fy, prev, hold, out):
    """One step of the oscillator FMU: :func:`modal_advance` with its input hold.

    ``prev`` = ``(f_x, f_y, h, has_previous)`` of the last committed step;
    with ``hold == 1`` and a previous step the force ramps through ``f`` with
    the slope of the last two inputs (first-order hold), else it is held
    (zero-order hold).  ``omega = 2 pi par[7 N]``; ``out`` as
    :func:`modal_advance`.
    """
    sx = 0.0
    sy = 0.0
    if prev[3] != 0.0 and hold == 1:
        ph = prev[2]
        sx = (fx - prev[0]) / ph
        sy = (fy - prev[1]) / ph
    omega = 2.0 * math.pi * par[7 * nm]
    return modal_advance(nm, big, z, t, omega, fx, fy, sx, sy, out)
