"""The step bookkeeping shared by the 2D and 3D contact FMUs (private kernels).

The two FMU steps (``contact._law_step_kernels``, ``contact._law3d_step_kernels``) advance
the contact by one straight segment of the tangential input per communication step.  They
differ in what the normal direction means, and in nothing else of the bookkeeping:

* **2D** (``normal_load`` a parameter or an input): the slip limit ``F = mu n`` of a segment is
  the one of the load **at the segment's end** (the input of the step), constant over the
  segment: the 2D law, :func:`segment2d`;
* **3D** (``n = n0 + kn u_z``, the input ``u_z``): the normal load **interpolates linearly**
  from the committed ``n(u_z)`` to the one of the step's input along the segment (and may
  open), the 3D law (``contact._law3d_kernels``); at a constant load its overflow fallback is
  :func:`segment2d` again.

What both share lives here: the layout of ``aux`` (:data:`AUX_COMMON`, :func:`write_aux`), the
slip-limit rules (:func:`limit_code`), the 2D segment (:func:`segment2d`), the slip position
``w = u - k^-1 f`` (:func:`slip_position`), the overflow codes of the outputs
(:func:`outputs_code`), the check of a restored force (:func:`force_state_ok`), the rules'
messages (:func:`stiffness_errors`), the step outputs' slip position and state
(:func:`write_slip_state`), and the setup rules both contact FMUs apply
(:func:`setup_code`, for :func:`contact._law_step_kernels.contact_setup` and
:func:`contact._law3d_step_kernels.contact3d_setup`), among them the stiffness rules: finite entries,
positive definite (tested on the matrix scaled by its largest entry, since
``k_xx k_yy`` overflows beyond 1.3e154 N/m), isotropic to 1e-12 (relative)
made exactly ``k I`` (as ``contact.law.check_stiffness``), eigenvalues in
``[SCALE_MIN, SCALE_MAX]`` (the rules of ``contact.law.check_slip_limit``),
the eigen-decomposition (``stiffness_eig``, as the path kernels) and ``k^-1``
(by the scaled adjugate where the determinant over- or underflows).

The local codes of :func:`step_stiffness` (:func:`setup_code` checks ``kn``, ``mu`` and the load
between codes 1-5 and the eigenvalue range): 1-3 an entry not
finite (``xx, xy, yy``), 4 ``k_xx <= 0``, 5 not positive definite,
:data:`RANGE` eigenvalues out of range (the other values are then still
written, so the caller may report a later rule first).
"""

from __future__ import annotations

import math

from ._jit import inline_kernel, kernel
from ._law_kernels import segment_iso, segment_substeps
from ._law_safe_kernels import segment_aniso_safe
from ._store_kernels import put4
from ._stiffness_kernels import stiffness_eig

__all__ = ["step_stiffness", "setup_code", "write_aux", "limit_code", "segment2d", "slip_position", "write_slip_state",
           "outputs_code", "force_state_ok", "stiffness_errors", "SCALE_MIN", "SCALE_MAX", "RANGE", "AUX_COMMON"]

#: bounds of the dimensionless scale (``contact.law.SCALE_MIN``, ``SCALE_MAX``: the same rules)
SCALE_MIN = 1e-300
SCALE_MAX = 1e300
#: local code of :func:`step_stiffness`: the eigenvalues are outside ``[SCALE_MIN, SCALE_MAX]``
RANGE = 6

#: the layout of ``aux`` both steps share (:func:`write_aux`; the 3D step appends ``kn, n0``):
#: ``iso`` (1.0 isotropic), ``k`` (isotropic stiffness), ``kxx, kxy, kyy`` (the stiffness used),
#: ``c, s, k1, k2`` (eigen-decomposition), ``ixx, ixy, iyx, iyy`` (``k^-1``), ``mu``, ``substeps``
#: (1, the default of ``Contact2D`` and ``Contact3D``), ``flo, fhi`` (the range of slip limits
#: ``F > 0`` the stiffness takes: ``F`` and the eigenvalues of ``k`` over ``F`` in
#: ``[SCALE_MIN, SCALE_MAX]``)
A_ISO, A_K, A_KXX, A_KXY, A_KYY, A_C, A_S, A_K1, A_K2 = 0, 1, 2, 3, 4, 5, 6, 7, 8
A_IXX, A_IXY, A_IYX, A_IYY, A_MU, A_SUB, A_FLO, A_FHI = 9, 10, 11, 12, 13, 14, 15, 16
AUX_COMMON = 17


@inline_kernel
def step_stiffness(kxx, kxy, kyy):
    """The stiffness ``[[kxx, kxy], [kxy, kyy]]`` [N/m] as the step kernels use it.

    Returns ``(code, kxx, kxy, kyy, c, s, k1, k2, i00, i01, i11, flo, fhi)``:
    the local code (module docstring; 0 valid), the stiffness used (isotropic
    to 1e-12 made exactly ``k I``), its eigen-decomposition, ``k^-1 =
    [[i00, i01], [i01, i11]]`` [m/N] and the range ``[flo, fhi]`` [N] of slip
    limits ``F`` with the eigenvalues over ``F`` in ``[SCALE_MIN, SCALE_MAX]``.
    For a code in 1-5 the other values are 0.
    """
    z = 0.0
    if not math.isfinite(kxx):
        return 1, z, z, z, z, z, z, z, z, z, z, z, z
    if not math.isfinite(kxy):
        return 2, z, z, z, z, z, z, z, z, z, z, z, z
    if not math.isfinite(kyy):
        return 3, z, z, z, z, z, z, z, z, z, z, z, z
    if not kxx > 0.0:
        return 4, z, z, z, z, z, z, z, z, z, z, z, z
    # positive definite: the determinant of k scaled by its largest entry
    sc = max(max(abs(kxx), abs(kxy)), abs(kyy))
    a = kxx / sc
    b = kxy / sc
    d = kyy / sc
    detn = a * d - b * b
    if not detn > 0.0:
        return 5, z, z, z, z, z, z, z, z, z, z, z, z
    # check_stiffness: a matrix isotropic to 1e-12 (relative) becomes exactly k I
    scale = max(sc, 1e-300)
    if abs(kxy) <= 1e-12 * scale and abs(kxx - kyy) <= 1e-12 * scale:
        kk = 0.5 * (kxx + kyy)
        kxx = kk
        kyy = kk
        kxy = 0.0
    a = kxx / sc
    b = kxy / sc
    d = kyy / sc
    detn = a * d - b * b
    c, s, k1, k2 = stiffness_eig(kxx, kxy, kyy)   # as path_aniso / path3d_aniso
    # eigenvalues for the range rules: the small one from the scaled determinant (accurate)
    kmax = max(k1, k2)
    kmin = sc * (detn / (kmax / sc))
    code = 0 if (kmin >= SCALE_MIN and kmax <= SCALE_MAX) else RANGE
    # kmax / F <= SCALE_MAX and kmin / F >= SCALE_MIN, as bounds on F (no division per step)
    flo = kmax / SCALE_MAX
    fhi = kmin / SCALE_MIN
    det = kxx * kyy - kxy * kxy
    if det > 1e-290 and det < 1e290:
        i00 = kyy / det
        i01 = -kxy / det
        i11 = kxx / det
    else:       # k_xx k_yy over/underflows: k^-1 = adj(k / sc) / det(k / sc) / sc
        i00 = d / detn / sc
        i01 = -b / detn / sc
        i11 = a / detn / sc
    return code, kxx, kxy, kyy, c, s, k1, k2, i00, i01, i11, flo, fhi


def stiffness_errors(k: str, load: str) -> dict:
    """The errors of the stiffness and slip-limit rules, ``{local code: (variable named, rule)}``.

    ``k`` is the name of the stiffness (``k``, ``kt``), ``load`` the normal load the slip limit
    is formed with (``normal_load``, ``n0``).  Keys: 1-5 and :data:`RANGE` of
    :func:`step_stiffness` (the entry ``{k}_xx``, ``{k}_xy`` or ``{k}_yy`` named), ``"limit"``
    and ``"ratio"`` (codes 1, 2 of :func:`limit_code`, ``load`` named).
    """
    xx, xy, yy = f"{k}_xx", f"{k}_xy", f"{k}_yy"
    mat = f"[[{xx}, {xy}], [{xy}, {yy}]]"
    pd = f"the stiffness {mat} must be positive definite ({xx} > 0 and {xx}*{yy} - {xy}^2 > 0)"
    return {1: (xx, "must be finite"), 2: (xy, "must be finite"), 3: (yy, "must be finite"), 4: (xx, pd),
            5: (xy, pd), RANGE: (xx, f"the stiffness {mat} must have eigenvalues in [1e-300, 1e300] N/m"),
            "limit": (load, f"the slip limit mu*{load} must be finite and 0 (mu or {load} 0) or in "
                            "[1e-300, 1e300] N"),
            "ratio": (load, f"the stiffness over the slip limit, {k}/(mu*{load}), must have eigenvalues in "
                            "[1e-300, 1e300] 1/m")}


@kernel
def write_aux(aux, stiff, mu):
    """Write the shared part of ``aux`` (:data:`AUX_COMMON` entries) from the tuple ``stiff`` of a
    valid :func:`step_stiffness` and the friction coefficient ``mu``: ``iso``, then four blocks of
    four (:data:`AUX_COMMON`'s order)."""
    _, kxx, kxy, kyy, c, s, k1, k2, i00, i01, i11, flo, fhi = stiff
    aux[A_ISO] = 1.0 if (kxy == 0.0 and kxx == kyy) else 0.0
    put4(aux, A_K, kxx, kxx, kxy, kyy)       # k (the isotropic value), k_xx, k_xy, k_yy
    put4(aux, A_C, c, s, k1, k2)             # the eigen-decomposition
    put4(aux, A_IXX, i00, i01, i01, i11)     # k^-1
    put4(aux, A_MU, mu, 1.0, flo, fhi)       # mu, substeps, the range of slip limits


@kernel
def setup_code(aux, par, mu, n, kn):
    """The setup rules of both contact FMUs, in their order; ``aux`` written when all hold.

    The stiffness ``par[0:3]`` (:func:`step_stiffness`: codes 1-5), the normal stiffness ``kn``
    finite and > 0 (6), ``mu`` (7) and the normal load ``n`` (8) finite and >= 0, the eigenvalues
    of the stiffness in range (9), ``kn`` in ``[SCALE_MIN, SCALE_MAX]`` (10), the slip limit
    ``mu n`` and the stiffness over it (11, 12: :func:`limit_code`).  Returns 0 or the first
    failing code: the 3D FMU's numbering; the 2D FMU has no ``kn`` (it passes 1: never 6 or 10).
    """
    stiff = step_stiffness(par[0], par[1], par[2])
    code = stiff[0]
    if code and code != RANGE:
        return code
    if not (math.isfinite(kn) and kn > 0.0):
        return 6
    if not (math.isfinite(mu) and mu >= 0.0):
        return 7
    if not (math.isfinite(n) and n >= 0.0):
        return 8
    if code:
        return 9
    if not (kn >= SCALE_MIN and kn <= SCALE_MAX):
        return 10
    code = limit_code(mu, n, stiff[11], stiff[12])
    if code:
        return 10 + code
    write_aux(aux, stiff, mu)
    return 0


@kernel
def limit_code(mu, n, flo, fhi):
    """0, 1 (the slip limit ``mu n`` out of range) or 2 (the stiffness over it out of range).

    The rules of ``contact.law.check_slip_limit``: ``F = mu n`` finite; 0 only when ``mu`` or
    ``n`` is 0 (not an underflow); otherwise ``F`` in ``[SCALE_MIN, SCALE_MAX]`` and in
    ``[flo, fhi]`` (``aux``: the stiffness over ``F`` in ``[SCALE_MIN, SCALE_MAX]``).
    """
    F = mu * n
    if not math.isfinite(F):
        return 1
    if F == 0.0:
        return 1 if (mu > 0.0 and n > 0.0) else 0
    if not (F >= SCALE_MIN and F <= SCALE_MAX):
        return 1
    if not (F >= flo and F <= fhi):
        return 2
    return 0


@kernel
def segment2d(aux, fx, fy, dux, duy, F):
    """The 2D law over one segment at the constant slip limit ``F`` (overflow-safe), as one sample
    of ``path_iso`` / ``path_aniso``: ``(fx, fy, slip)`` after ``du``.

    Isotropic: ``segment_iso`` (exact, its exact limit for huge segments); anisotropic:
    ``aux[A_SUB]`` substeps of ``segment_aniso_safe`` (``contact._law_kernels.segment_substeps``).
    """
    if aux[A_ISO] != 0.0:
        return segment_iso(fx, fy, dux, duy, aux[A_K], F)
    sub = int(aux[A_SUB])
    p = (aux[A_KXX], aux[A_KXY], aux[A_KYY], aux[A_C], aux[A_S], aux[A_K1], aux[A_K2], sub, 1.0 / sub)
    return segment_substeps(segment_aniso_safe, fx, fy, dux, duy, p, F)


@inline_kernel
def slip_position(aux, ux, uy, fx, fy):
    """The slip position ``w = u - k^-1 f`` [m] of the input ``u`` and the force ``f`` on the ground."""
    return ux - (aux[A_IXX] * fx + aux[A_IXY] * fy), uy - (aux[A_IYX] * fx + aux[A_IYY] * fy)


@inline_kernel
def write_slip_state(aux, out, j, ux, uy, fx, fy, e):
    """``out[j:j + 5]`` of both steps' outputs: the slip position ``w_x, w_y`` [m]
    (:func:`slip_position`), then the start of the state a commit takes, ``f_x, f_y`` [N] (the force
    on the ground) and the energy ``e`` [J].  The one place the two layouts meet: ``j`` is 4 in the 2D
    step (after ``-f_x, -f_y, slipping, energy``; ``slipping, F`` follow), 7 in the 3D step (after
    ``-f_x, -f_y, -n, n, in_contact, slipping, energy``; the phase follows)."""
    wx, wy = slip_position(aux, ux, uy, fx, fy)
    out[j] = wx
    out[j + 1] = wy
    out[j + 2] = fx
    out[j + 3] = fy
    out[j + 4] = e


@inline_kernel
def outputs_code(fx, fy, e, wx, wy, force_code, energy_code):
    """0 if the outputs (force, energy, slip position) are finite, else ``force_code`` (the force
    or the slip position overflows) or ``energy_code`` (the dissipated energy does)."""
    if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(wx) and math.isfinite(wy)):
        return force_code
    if not math.isfinite(e):
        return energy_code
    return 0


@kernel
def force_state_ok(aux, ux, uy, fx, fy, fn, R):
    """A restored force ``f`` (norm ``fn``, the caller's) is finite, in the slip disk of radius ``R``
    (to 1e-9 relative) and gives a finite slip position at the input ``u``."""
    if not (math.isfinite(fx) and math.isfinite(fy)) or fn > R * (1.0 + 1e-9):
        return False
    wx, wy = slip_position(aux, ux, uy, fx, fy)
    return math.isfinite(wx) and math.isfinite(wy)
