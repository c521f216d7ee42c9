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
Pade approximant of Higham (2005) (degrees 3-13 chosen from the 1-norm,
the algorithm of MATLAB's ``expm``): accurate to round-off like
``scipy.linalg.expm``, which the library used before.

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

__all__ = ["expm", "modal_maps", "modal_advance", "modal_hold_step", "modal_motion", "work_size",
           "big_size"]

# Pade coefficients b_0..b_m (Higham 2005, Table 10.4 of Higham's "Functions of Matrices")
_B13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
        129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
        40840800.0, 960960.0, 16380.0, 182.0, 1.0)
_B9 = (17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0,
       110880.0, 3960.0, 90.0, 1.0)
_B7 = (17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0)
_B5 = (30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0)
_B3 = (120.0, 60.0, 12.0, 1.0)
# largest 1-norm for which degree 3, 5, 7, 9, 13 is accurate to unit round-off
_THETA3 = 1.495585217958292e-2
_THETA5 = 2.539398330063230e-1
_THETA7 = 9.504178996162932e-1
_THETA9 = 2.097847961257068e0
_THETA13 = 5.371920351148152e0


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
def _pade_low(w, wo, n, b, deg):
    """Pade degree ``deg`` in {3, 5, 7, 9} of the ``A`` at block 0: U at block 5, V at block 6.

    Blocks of ``n^2`` values from ``w[wo]``: 0 A, ``p`` = 1..4 ``A^(2p)``, 7 scratch.
    """
    nn = n * n
    _matmul(w, wo, w, wo, w, wo + nn, n)
    npow = (deg - 1) // 2            # powers A^2 .. A^(deg-1)
    for p in range(2, npow + 1):
        _matmul(w, wo + (p - 1) * nn, w, wo + nn, w, wo + p * nn, n)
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
    """Pade degree 13 of the (scaled) ``A`` at block 0: U at block 5, V at block 6."""
    nn = n * n
    b = _B13
    o1 = wo + nn
    o2 = wo + 2 * nn
    o3 = wo + 3 * nn
    o4 = wo + 4 * nn
    o7 = wo + 7 * nn
    o8 = wo + 8 * nn
    _matmul(w, wo, w, wo, w, o1, n)        # A2
    _matmul(w, o1, w, o1, w, o2, n)        # A4
    _matmul(w, o1, w, o2, w, o3, n)        # A6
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
    and squaring with a diagonal Pade approximant (Higham 2005): the degree
    ``m`` in {3, 5, 7, 9, 13} from the 1-norm of ``A``, for ``m = 13`` the
    scaling ``2^-s`` that brings the norm below ``theta_13``.
    """
    nn = n * n
    norm = 0.0
    for j in range(n):
        s = 0.0
        for i in range(n):
            s += abs(w[wo + i * n + j])
        if s > norm:
            norm = s
    sq = 0
    scale = 1.0
    if norm > _THETA9:
        while norm * scale > _THETA13:
            scale *= 0.5
            sq += 1
        for idx in range(nn):
            w[wo + idx] *= scale
    if norm <= _THETA3:
        _pade_low(w, wo, n, _B3, 3)
    elif norm <= _THETA5:
        _pade_low(w, wo, n, _B5, 5)
    elif norm <= _THETA7:
        _pade_low(w, wo, n, _B7, 7)
    elif norm <= _THETA9:
        _pade_low(w, wo, n, _B9, 9)
    else:
        _pade13(w, wo, n)
    # (V - U) X = V + U: P at block 7, Q at block 8
    for idx in range(nn):
        u = w[wo + 5 * nn + idx]
        v = w[wo + 6 * nn + idx]
        w[wo + 7 * nn + idx] = v + u
        w[wo + 8 * nn + idx] = v - u
    _solve(w, wo + 8 * nn, wo + 7 * nn, n)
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
