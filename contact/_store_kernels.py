"""Straight-line store helpers shared by kernels of several modules (inlined).

:func:`put4` writes four scalars into consecutive slots of a flat array: the blocks of the contact
FMUs' ``aux`` (:func:`contact._step_stiffness_kernels.write_aux`) and a contact's slots
``(fx, fy, ux_prev, uy_prev)`` in a time-integration state (``oscillator/timeint/_kernels.py``).
Being inlined at Numba-IR level, it compiles to the four stores; callers in other modules keep a
stale copy in Numba's cache after an edit here (``docs/DEVELOPING.md``, "Numba cache").
"""

from __future__ import annotations

from ._jit import inline_kernel

__all__ = ["put4"]


@inline_kernel
def put4(out, j, a, b, c, d):
    """``out[j:j + 4] = (a, b, c, d)``, four scalar stores (no slice, no allocation)."""
    out[j] = a
    out[j + 1] = b
    out[j + 2] = c
    out[j + 3] = d
