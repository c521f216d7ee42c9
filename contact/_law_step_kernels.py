"""One communication step of the 2D contact, with the FMU's bookkeeping (private kernels).

The contact FMU (``fmu_src/frictioncontact2d.py``, pythonfmu) and the native
FMU (``fmu_src/native/``, the same kernels compiled with ``numba.cfunc`` and
linked with a C FMI wrapper) advance the contact by one straight input
segment per communication step.  The law itself is
``contact._law_kernels.segment_iso`` (isotropic ``k``, exact) and
``segment_aniso`` (anisotropic ``k``, backward-Euler return mapping); this
module adds what a step needs around it and nothing of the law:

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
  ``slipping = slip > 0``, slip position ``w = u - k^-1 f``).

Every kernel takes flat float64 buffers and only indexes them (``a[i]``), so
the same source compiles for numpy arrays (the library and tests) and for
``CPointer(float64)`` arguments (the native FMU's ``cfunc``); nothing in
them allocates or raises.  Layouts (indices are module constants):

``par`` (5): ``k_xx, k_xy, k_yy, mu, normal_load`` (the parameters;
``normal_load`` is the value at initialization).

``aux`` (:data:`AUX_LEN`): written by :func:`contact_setup`: ``iso`` (1.0
isotropic), ``k`` (isotropic stiffness), ``kxx, kxy, kyy`` (the stiffness
used), ``c, s, k1, k2`` (eigen-decomposition), ``ki00, ki01, ki10, ki11``
(``k^-1``), ``mu``, ``substeps`` (1, as ``Contact2D``'s default).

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
from ._law_kernels import segment_aniso, segment_iso
from ._stiffness_kernels import stiffness_eig

__all__ = ["contact_setup", "contact_initial", "contact_eval", "contact_state_ok", "AUX_LEN",
           "ST_LEN", "OUT_LEN", "SETUP_ERRORS", "INITIAL_ERRORS"]

# aux layout
A_ISO, A_K, A_KXX, A_KXY, A_KYY, A_C, A_S, A_K1, A_K2 = 0, 1, 2, 3, 4, 5, 6, 7, 8
A_KI00, A_KI01, A_KI10, A_KI11, A_MU, A_SUB = 9, 10, 11, 12, 13, 14
AUX_LEN = 15
ST_LEN = 7
OUT_LEN = 11

#: error codes of :func:`contact_setup`: (variable named, rule)
SETUP_ERRORS = {
    1: ("k_xx", "must be finite"),
    2: ("k_xy", "must be finite"),
    3: ("k_yy", "must be finite"),
    4: ("k_xx", "the stiffness [[k_xx, k_xy], [k_xy, k_yy]] must be positive definite "
                "(k_xx > 0 and k_xx*k_yy - k_xy^2 > 0)"),
    5: ("k_xy", "the stiffness [[k_xx, k_xy], [k_xy, k_yy]] must be positive definite "
                "(k_xx > 0 and k_xx*k_yy - k_xy^2 > 0)"),
    6: ("mu", "must be finite and >= 0"),
    7: ("normal_load", "must be finite and >= 0"),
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
    kxx = par[0]
    kxy = par[1]
    kyy = par[2]
    mu = par[3]
    n = par[4]
    if not math.isfinite(kxx):
        return 1
    if not math.isfinite(kxy):
        return 2
    if not math.isfinite(kyy):
        return 3
    if not kxx > 0.0:
        return 4
    if not kxx * kyy - kxy * kxy > 0.0:
        return 5
    if not (math.isfinite(mu) and mu >= 0.0):
        return 6
    if not (math.isfinite(n) and n >= 0.0):
        return 7
    # check_stiffness: a matrix isotropic to 1e-12 (relative) becomes exactly k I
    scale = max(max(abs(kxx), abs(kxy)), max(abs(kyy), 1e-300))
    if abs(kxy) <= 1e-12 * scale and abs(kxx - kyy) <= 1e-12 * scale:
        kk = 0.5 * (kxx + kyy)
        kxx = kk
        kyy = kk
        kxy = 0.0
    iso = kxy == 0.0 and kxx == kyy
    c, s, k1, k2 = stiffness_eig(kxx, kxy, kyy)   # as path_aniso
    det = kxx * kyy - kxy * kxy
    aux[A_ISO] = 1.0 if iso else 0.0
    aux[A_K] = kxx
    aux[A_KXX] = kxx
    aux[A_KXY] = kxy
    aux[A_KYY] = kyy
    aux[A_C] = c
    aux[A_S] = s
    aux[A_K1] = k1
    aux[A_K2] = k2
    aux[A_KI00] = kyy / det
    aux[A_KI01] = -kxy / det
    aux[A_KI10] = -kxy / det
    aux[A_KI11] = kxx / det
    aux[A_MU] = mu
    aux[A_SUB] = 1.0
    return 0


@kernel
def _segment(aux, fx, fy, dux, duy, F):
    """One sample of ``path_iso`` / ``path_aniso``: ``(fx, fy, slip)`` after ``du``."""
    if aux[A_ISO] != 0.0:
        return segment_iso(fx, fy, dux, duy, aux[A_K], F)
    sub = int(aux[A_SUB])
    inv = 1.0 / sub
    dx = dux * inv
    dy = duy * inv
    sl = 0.0
    for _ in range(sub):
        fx, fy, d = segment_aniso(fx, fy, dx, dy, aux[A_KXX], aux[A_KXY], aux[A_KYY], aux[A_C],
                                  aux[A_S], aux[A_K1], aux[A_K2], F)
        sl += d
    return fx, fy, sl


@kernel
def _write(aux, ux, uy, fx, fy, e, slipping, F, out):
    out[0] = -fx
    out[1] = -fy
    out[2] = slipping
    out[3] = e
    # slip position w = u - k^-1 f
    out[4] = ux - (aux[A_KI00] * fx + aux[A_KI01] * fy)
    out[5] = uy - (aux[A_KI10] * fx + aux[A_KI11] * fy)
    out[6] = fx
    out[7] = fy
    out[8] = e
    out[9] = slipping
    out[10] = F


@kernel
def contact_initial(aux, u, f0x, f0y, out):
    """State at the end of initialization: input ``u``, force on the body ``(f0x, f0y)``.

    The force on the ground ``-f0`` is returned onto the slip limit
    ``F = mu * u[2]`` by the kernel on a zero-length segment (that slip
    counts as dissipated energy).  Writes ``out`` (module docstring); returns
    0 or an :data:`INITIAL_ERRORS` code (``out`` then undefined).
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
        return 0
    fx, fy, sl = _segment(aux, -f0x, -f0y, 0.0, 0.0, F)
    e = F * sl
    if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(e)
            and math.hypot(fx, fy) <= F * (1.0 + 1e-9) + 1e-300):
        return 3
    _write(aux, ux, uy, fx, fy, e, 1.0 if sl > 0.0 else 0.0, F, out)
    return 0


@kernel
def contact_eval(aux, st, u, out):
    """Outputs for the input ``u`` after the committed state ``st`` (nothing committed).

    The input moves on a straight line from ``st``'s ``u`` to ``u``; the slip
    limit of the segment is ``mu * u[2]``.  An input equal to the committed one
    (same ``u`` and slip limit) gives the committed outputs.  Writes ``out``.
    """
    ux = u[0]
    uy = u[1]
    F = aux[A_MU] * u[2]
    if ux == st[0] and uy == st[1] and F == st[6]:
        _write(aux, ux, uy, st[2], st[3], st[4], st[5], F, out)
        return 0
    fx, fy, sl = _segment(aux, st[2], st[3], ux - st[0], uy - st[1], F)
    e = st[4] + F * sl
    _write(aux, ux, uy, fx, fy, e, 1.0 if sl > 0.0 else 0.0, F, out)
    return 0


@kernel
def contact_state_ok(st):
    """1 if the committed state ``st`` is physically consistent, else 0.

    The slip limit and the energy are ``>= 0`` and the force lies in the slip
    disk (to 1e-9 relative): what a restored FMU state must satisfy.
    """
    F = st[6]
    if not (F >= 0.0 and st[4] >= 0.0):
        return 0
    if math.hypot(st[2], st[3]) > F * (1.0 + 1e-9) + 1e-300:
        return 0
    return 1
