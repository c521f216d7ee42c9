"""The eigen-decomposition of a symmetric 2x2 contact stiffness (private kernel; the one place).

Used by the anisotropic path kernel (:mod:`contact._law_kernels` ``path_aniso``), the FMU step
(:mod:`contact._law_step_kernels`), the 3D contact (:mod:`contact._law3d_kernels`) and, from
Python, :func:`oscillator.model.contacts.stiffness_eig`.  Scalars in, a tuple out, no branch:
safe to inline into the kernels (docs/DEVELOPING.md, "Inlined kernel helpers") and to compile
inside the native FMU's ``cfunc`` (only ``atan2``, ``cos``, ``sin``).
"""

from __future__ import annotations

import math

from ._jit import inline_kernel


@inline_kernel
def stiffness_eig(kxx, kxy, kyy):
    """``(c, s, k1, k2)`` of ``K = [[kxx, kxy], [kxy, kyy]]`` [N/m].

    .. math::

        K = k_1 e_1 e_1^T + k_2 e_2 e_2^T, \\quad e_1 = (c, s), \\; e_2 = (-s, c), \\quad
        \\theta = \\tfrac12 \\operatorname{atan2}(2 k_{xy}, k_{xx} - k_{yy})

    ``k1`` is the eigenvalue along ``(c, s)``, ``k2`` along ``(-s, c)`` (the form the
    return-mapping kernels take).
    """
    th = 0.5 * math.atan2(2.0 * kxy, kxx - kyy)
    c = math.cos(th)
    s = math.sin(th)
    k1 = c * c * kxx + 2.0 * c * s * kxy + s * s * kyy
    k2 = s * s * kxx - 2.0 * c * s * kxy + c * c * kyy
    return c, s, k1, k2
