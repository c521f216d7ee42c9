"""One communication step of the 2D contact, with the FMU's bookkeeping (private kernels).

The contact FMU (``fmu_src/frictioncontact2d.py``, pythonfmu) and the native
FMU (``fmu_src/native/``, the same kernels compiled with ``numba.cfunc`` and
linked with a C FMI wrapper) advance the contact by one straight input
segment per communication step.  The law itself is
``contact._law_kernels.segment_iso`` (isotropic ``k``, exact) and
``segment_aniso`` (anisotropic ``k``, backward-Euler return mapping), at the
slip limit of the load at the segment's end (the 2D meaning of a step; the
3D step interpolates the load: ``contact._step_stiffness_kernels``, which
holds the bookkeeping both steps share); this module adds what a step needs
around it and nothing of the law:

* :func:`contact_setup`: the validated stiffness as ``Contact2D`` and
  ``check_stiffness`` make it (symmetric, isotropic to 1e-12 made exactly
  ``k I``), its eigen-decomposition (as ``path_aniso`` computes it) and
  ``k^-1``, with an error code naming the first invalid parameter;
* :func:`contact_initial`: the state committed at the end of
  initialization, ``f = -(f0_x, f0_y)`` returned onto the slip limit by the
  kernel (the first sample of ``Contact2D.simulate_path`` from that state);
* :func:`contact_eval`: the outputs for the current input (direct
  feedthrough, nothing committed) and the state a commit would take: one
  sample of ``path_iso``/``path_aniso`` (energy ``e + F * slip``,
  ``slipping = slip > 0``, slip position ``w = u - k^-1 f``), or an error
  code when the step cannot be represented (slip limit out of range, energy
  or slip position overflowing);
* :func:`contact_state_check`: whether a committed state read from FMU
  state bytes is physically consistent with the parameters.

Overflow safety (issue 13): the parameters must satisfy the rules of
``contact.law.check_slip_limit`` (``mu * normal_load`` 0 or in
``[1e-300, 1e300]`` N, the eigenvalues of ``k`` in ``[1e-300, 1e300]`` N/m and
over the slip limit in ``[1e-300, 1e300]`` 1/m), so that the dimensionless
kernels work on normal floats; the positive-definiteness test and ``k^-1``
use the stiffness scaled by its largest entry (``k_xx k_yy`` overflows
beyond 1.3e154 N/m); the anisotropic segment is
``contact._law_safe_kernels.segment_aniso_safe`` (the exact limit of a
segment whose trial force overflows, where ``segment_aniso`` gives NaN).
What still cannot be represented is an error code, never a NaN, inf or 0
committed: a dissipated energy beyond 1.8e308 J, an increment of ``u`` that
overflows, a load drop by more than 1e150 (isotropic).

Every kernel takes flat float64 buffers and only indexes them (``a[i]``), so
the same source compiles for numpy arrays (the library and tests) and for
``CPointer(float64)`` arguments (the native FMU's ``cfunc``); nothing in
them allocates or raises.  Layouts (indices are module constants):

``par`` (5): ``k_xx, k_xy, k_yy, mu, normal_load`` (the parameters;
``normal_load`` is the value at initialization).

``aux`` (:data:`AUX_LEN`): written by :func:`contact_setup`: the layout both
steps share (``contact._step_stiffness_kernels.AUX_COMMON``: stiffness, its
eigen-decomposition and inverse, ``mu``, substeps, the range of slip limits).

``st`` (:data:`ST_LEN`): committed state ``u_x, u_y, f_x, f_y, energy,
slipping, F`` (``f`` the force on the ground [N], ``F`` the slip limit of
the committed segment [N]).

``u`` (3): current inputs ``u_x, u_y, normal_load`` (the load is the
parameter value unless the FMU has it as an input).

``out`` (:data:`OUT_LEN`): outputs ``f_x, f_y`` (force on the moving body,
``-f``), ``slipping`` (0/1), ``dissipated_energy``, ``w_x, w_y``, then the
state a commit takes: ``f_x, f_y, energy, slipping, F`` (force on the
ground).
"""

from __future__ import annotations

import math

from ._jit import kernel
from ._law_safe_kernels import scaled_norm
from ._step_stiffness_kernels import (A_FHI, A_FLO, A_ISO, A_IXX, A_IXY, A_IYX, A_IYY, A_K, A_MU, AUX_COMMON,
                                      SCALE_MAX, SCALE_MIN, force_state_ok, limit_code, outputs_code,
                                      segment2d, setup_code, stiffness_errors, write_slip_state)
from ._step_stiffness_kernels import RANGE as STIFFNESS_RANGE

__all__ = ["contact_setup", "contact_initial", "contact_eval", "contact_state_check", "AUX_LEN",
           "ST_LEN", "OUT_LEN", "SETUP_ERRORS", "INITIAL_ERRORS", "SCALE_MIN", "SCALE_MAX", "A_ISO", "A_K",
           "A_KI00", "A_KI01", "A_KI10", "A_KI11", "A_MU", "A_FLO", "A_FHI"]

# aux layout: the shared one (``k^-1 = [[ki00, ki01], [ki10, ki11]]``, symmetric)
A_KI00, A_KI01, A_KI10, A_KI11 = A_IXX, A_IXY, A_IYX, A_IYY
AUX_LEN = AUX_COMMON
ST_LEN = 7
OUT_LEN = 11

#: relative tolerance of a restored slip limit against ``mu * normal_load``
LIMIT_RTOL = 1e-12

#: error codes, one numbering for :func:`contact_setup` (1-10), :func:`contact_eval` (9-12: a
#: time-varying load breaks the slip-limit rules of 9, 10 too) and :func:`contact_state_check`
#: (13-15): (variable named, rule)
_RULES = stiffness_errors("k", "normal_load")
SETUP_ERRORS = {
    **{c: _RULES[c] for c in range(1, 6)},    # the stiffness entries (step_stiffness)
    6: ("mu", "must be finite and >= 0"),
    7: ("normal_load", "must be finite and >= 0"),
    8: _RULES[STIFFNESS_RANGE],
    9: _RULES["limit"],
    10: _RULES["ratio"],
    11: ("dissipated_energy", "would overflow (> 1.8e308 J): mu*normal_load times the length slipped, or the "
                              "slip of a load drop by more than 1e150, is too large"),
    12: ("u_x", "the increment of (u_x, u_y) from the committed input, or the slip position u - k^-1 f, "
                "overflows the float range"),
    13: ("dissipated_energy", "must be finite and >= 0 in a committed state"),
    14: ("normal_load", "the committed slip limit must equal mu*normal_load of the parameters (to 1e-12 "
                        "relative) and obey the rules of codes 9 and 10"),
    15: ("f_x", "the committed force must lie in the slip disk |f| <= slip limit (to 1e-9 relative)"),
}
#: error codes of :func:`contact_initial`
INITIAL_ERRORS = {
    1: ("f0_x", "must be finite"),
    2: ("f0_y", "must be finite"),
    3: ("f0_x", "the initial force is too large to be returned onto the slip limit mu*normal_load"),
}


@kernel
def contact_setup(par, aux):
    """Validate the parameters ``par`` and write the derived data ``aux``.

    Mirrors ``fmu_src/frictioncontact2d._contact_from`` and
    ``Contact2D(k, mu, normal_load)``: the first failing rule gives the code
    (:data:`SETUP_ERRORS`, 0: valid).  ``aux`` is written only when valid.
    """
    # the rules of both contact FMUs (contact._step_stiffness_kernels), numbered without kn's 6 and 10
    code = setup_code(aux, par, par[3], par[4], 1.0)
    return code - (1 if code > 5 else 0) - (1 if code > 9 else 0)


@kernel
def _write(aux, ux, uy, fx, fy, e, slipping, F, out):
    out[0] = -fx
    out[1] = -fy
    out[2] = slipping
    out[3] = e
    write_slip_state(aux, out, 4, ux, uy, fx, fy, e)
    out[9] = slipping
    out[10] = F


@kernel
def _checked(out):
    """The code of the outputs (12 force or slip position, 11 energy, 0 finite); on an error the
    outputs become NaN (``slipping`` 0), as for a non-finite input (called after :func:`_write`)."""
    code = outputs_code(out[0], out[1], out[3], out[4], out[5], 12, 11)
    if code:
        for i in range(6):
            out[i] = math.nan
        out[2] = 0.0
    return code


@kernel
def contact_initial(aux, u, f0x, f0y, out):
    """State at the end of initialization: input ``u``, force on the body ``(f0x, f0y)``.

    The force on the ground ``-f0`` is returned onto the slip limit
    ``F = mu * u[2]`` by the kernel on a zero-length segment (that slip
    counts as dissipated energy).  Writes ``out`` (module docstring); returns
    0 or an :data:`INITIAL_ERRORS` code (``out`` then undefined), or 12
    (:data:`SETUP_ERRORS`) if the slip position overflows.
    """
    if not math.isfinite(f0x):
        return 1
    if not math.isfinite(f0y):
        return 2
    ux = u[0]
    uy = u[1]
    F = aux[A_MU] * u[2]
    if f0x == 0.0 and f0y == 0.0:
        _write(aux, ux, uy, 0.0, 0.0, 0.0, 0.0, F, out)
        return _checked(out)
    fx, fy, sl = segment2d(aux, -f0x, -f0y, 0.0, 0.0, F)
    e = F * sl
    if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(e)
            and math.hypot(fx, fy) <= F * (1.0 + 1e-9) + 1e-300):
        return 3
    _write(aux, ux, uy, fx, fy, e, 1.0 if sl > 0.0 else 0.0, F, out)
    return _checked(out)


@kernel
def contact_eval(aux, st, u, out):
    """Outputs for the input ``u`` after the committed state ``st`` (nothing committed).

    The input moves on a straight line from ``st``'s ``u`` to ``u``; the slip
    limit of the segment is ``mu * u[2]``.  An input equal to the committed one
    (same ``u`` and slip limit) gives the committed outputs.  Writes ``out``;
    returns 0, or a :data:`SETUP_ERRORS` code (the outputs are then NaN and
    ``out`` holds no state to commit): 9, 10 for a load ``u[2]`` that breaks
    the slip-limit rules, 11 for a dissipated energy that overflows, 12 for a
    force or slip position that does (an increment of ``u`` beyond the float
    range).
    """
    ux = u[0]
    uy = u[1]
    F = aux[A_MU] * u[2]
    if ux == st[0] and uy == st[1] and F == st[6]:
        _write(aux, ux, uy, st[2], st[3], st[4], st[5], F, out)
        return _checked(out)
    if F != st[6]:          # a new slip limit (load input): within the kernels' range?
        code = limit_code(aux[A_MU], u[2], aux[A_FLO], aux[A_FHI])
        if code:
            _write(aux, ux, uy, math.nan, math.nan, math.nan, 0.0, F, out)
            _checked(out)
            return 8 + code
    fx, fy, sl = segment2d(aux, st[2], st[3], ux - st[0], uy - st[1], F)
    e = st[4] + F * sl
    _write(aux, ux, uy, fx, fy, e, 1.0 if sl > 0.0 else 0.0, F, out)
    if outputs_code(fx, fy, e, out[4], out[5], 12, 11) == 0:
        return 0
    return _checked(out)


@kernel
def contact_state_check(aux, st, n, fixed_load):
    """0 if the committed state ``st`` is consistent with the contact ``aux``, else a code.

    ``n`` is the normal load of the state (the parameter, or with
    ``fixed_load`` 0 the current input of a load-input FMU).  Codes
    (:data:`SETUP_ERRORS`): 13 the energy is negative or not finite; 14 the
    slip limit ``F`` breaks the rules of ``contact_setup`` (9, 10) or, for a
    fixed load, differs from ``mu n`` by more than :data:`LIMIT_RTOL`
    (relative; a load input may have changed since the commit, so only
    ``F = 0`` for ``mu = 0`` is required); 15 the force lies outside the
    slip disk (to 1e-9 relative) or the slip position ``w = u - k^-1 f`` (an
    output) is not finite.  ``aux`` must come from a successful
    :func:`contact_setup`.
    """
    F = st[6]
    e = st[4]
    if not (math.isfinite(e) and e >= 0.0):
        return 13
    if not (math.isfinite(F) and F >= 0.0):
        return 14
    mu = aux[A_MU]
    if fixed_load != 0.0:
        ref = mu * n
        if not abs(F - ref) <= LIMIT_RTOL * ref:
            return 14
    elif mu == 0.0 and F != 0.0:
        return 14
    if F > 0.0 and not (F >= SCALE_MIN and F <= SCALE_MAX and F >= aux[A_FLO] and F <= aux[A_FHI]):
        return 14
    # |f| <= F (1 + 1e-9), by a scaled norm (no square overflows)
    if not force_state_ok(aux, st[0], st[1], st[2], st[3], scaled_norm(st[2], st[3]), F):
        return 15
    return 0
