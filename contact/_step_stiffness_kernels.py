"""The validated 2x2 stiffness of an FMU step (private kernel; shared by the 2D and 3D steps).

One place for the stiffness rules both contact FMUs apply at setup
(:func:`contact._law_step_kernels.contact_setup`,
:func:`contact._law3d_step_kernels.contact3d_setup`): finite entries,
positive definite (tested on the matrix scaled by its largest entry, since
``k_xx k_yy`` overflows beyond 1.3e154 N/m), isotropic to 1e-12 (relative)
made exactly ``k I`` (as ``contact.law.check_stiffness``), eigenvalues in
``[SCALE_MIN, SCALE_MAX]`` (the rules of ``contact.law.check_slip_limit``),
the eigen-decomposition (``stiffness_eig``, as the path kernels) and ``k^-1``
(by the scaled adjugate where the determinant over- or underflows).

The caller maps the local codes to its own numbering and order (the 2D FMU
checks ``mu`` and the load before the eigenvalue range): 1-3 an entry not
finite (``xx, xy, yy``), 4 ``k_xx <= 0``, 5 not positive definite,
:data:`RANGE` eigenvalues out of range (the other values are then still
written, so the caller may report a later rule first).
"""

from __future__ import annotations

import math

from ._jit import inline_kernel
from ._stiffness_kernels import stiffness_eig

__all__ = ["step_stiffness", "SCALE_MIN", "SCALE_MAX", "RANGE"]

#: bounds of the dimensionless scale (``contact.law.SCALE_MIN``, ``SCALE_MAX``: the same rules)
SCALE_MIN = 1e-300
SCALE_MAX = 1e300
#: local code of :func:`step_stiffness`: the eigenvalues are outside ``[SCALE_MIN, SCALE_MAX]``
RANGE = 6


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
