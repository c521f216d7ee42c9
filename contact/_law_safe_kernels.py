"""Overflow-safe variants of the anisotropic contact kernels (private; the contact FMU's step uses
:func:`segment_aniso_safe`, ``contact._law_step_kernels``).

``contact._law_kernels.segment_aniso`` squares the dimensionless trial force;
beyond ``|k du| ~ 1e154 mu n`` that square overflows and the segment returns
NaN.  A branch for it inside ``segment_aniso`` cost 6-20 % of
``path_aniso``'s *stick* path (measured interleaved, ``benchmarks/bench_contact.py``
cases; the code layout of the loop changes even though the branch is never
taken), so the hot kernels stay as they are and the wrappers of
``contact.law`` re-run a path whose final state is not finite (with finite
input) through :func:`path_aniso_safe`, which takes the map's exact limit
(:func:`return_map_huge`).  The isotropic kernels handle the limit in line
(their branch costs nothing measurable).
"""

from __future__ import annotations

import math

from ._jit import inline_kernel, kernel
from ._law_kernels import aniso_params, run_path, segment_aniso, segment_substeps


@inline_kernel
def scaled_norm(x, y):
    """``hypot(x, y)`` without a library call (scaled by the larger component); 0 for 0."""
    m = max(abs(x), abs(y))
    if m == 0.0:
        return 0.0
    p = x / m
    q = y / m
    return m * math.sqrt(p * p + q * q)


@inline_kernel
def safe_norm(x, y):
    """``|(x, y)|`` to round-off at any scale: ``sqrt(x^2 + y^2)`` where that square is a normal
    float (one comparison more), else scaled by the larger component.

    A square that under- or overflows gives a wrong length: ``|du| = 4e-170`` squares to 0, and a
    subnormal square keeps only a few digits (the cause of a force 4 ``mu n`` reported as stick by
    the 3D contact's closing branch, issue 19).
    """
    d2 = x * x + y * y
    if 1e-290 < d2 < 1e290:
        return math.sqrt(d2)
    return scaled_norm(x, y)


@inline_kernel
def return_map_huge(fx, fy, dux, duy, c, s, k1, k2, F):
    """:func:`contact._law_kernels.return_map` for a trial force ``t = f + K du`` with ``|t| > 1e154 F`` (its exact limit).

    Then ``gamma k_i > 1e154`` in ``(I + gamma K) f_new = t``: to relative
    1e-154 ``f_new`` is along ``K^-1 t = du + K^-1 f`` (metres: no overflow)
    and, from ``gamma f_new = K^-1 (t - f_new)``, the slipped length is
    ``|du + K^-1 (f - f_new)|``.  In the eigenbasis ``Q = [[c, -s], [s, c]]``
    of ``K``; returns ``n = f_new / F`` and the slipped length [m].
    """
    f1 = c * fx + s * fy  # Q^T f
    f2 = -s * fx + c * fy
    d1 = c * dux + s * duy  # Q^T du
    d2 = -s * dux + c * duy
    z1 = d1 + f1 / k1  # Q^T K^-1 t
    z2 = d2 + f2 / k2
    zn = scaled_norm(z1, z2)
    y1 = z1 / zn  # Q^T n
    y2 = z2 / zn
    slip = scaled_norm(d1 + (f1 - F * y1) / k1, d2 + (f2 - F * y2) / k2)
    return c * y1 - s * y2, s * y1 + c * y2, slip


@inline_kernel
def segment_aniso_safe(fx, fy, dux, duy, kxx, kxy, kyy, c, s, k1, k2, F):
    """:func:`contact._law_kernels.segment_aniso` that takes the exact limit of huge segments.

    Equal to it wherever it is finite; where its trial force overflowed (NaN
    or inf) the result of :func:`return_map_huge` from the segment's start
    force (a load drop within the same segment is within 1e-150 of it).
    """
    nfx, nfy, sl = segment_aniso(fx, fy, dux, duy, kxx, kxy, kyy, c, s, k1, k2, F)
    if sl < math.inf and nfx == nfx and nfy == nfy:
        return nfx, nfy, sl
    if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(dux) and math.isfinite(duy)):
        return nfx, nfy, sl  # non-finite input stays non-finite
    nx, ny, g = return_map_huge(fx, fy, dux, duy, c, s, k1, k2, F)
    return F * nx, F * ny, g


@inline_kernel
def _safe_substeps(fx, fy, dux, duy, p, F):
    """``contact._law_kernels.segment_substeps`` of :func:`segment_aniso_safe`."""
    return segment_substeps(segment_aniso_safe, fx, fy, dux, duy, p, F)


@kernel
def path_aniso_safe(u, kmat, F, substeps, state, f_out, slip_out, energy_out, sliding_out):
    """``contact._law_kernels.path_aniso`` with :func:`segment_aniso_safe` (same arguments, the same
    loop: ``contact._law_kernels.run_path``)."""
    run_path(_safe_substeps, aniso_params(kmat, substeps), u, F, state, f_out, slip_out, energy_out,
             sliding_out)
