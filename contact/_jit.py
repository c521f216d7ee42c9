"""The one place the Numba JIT is configured (private; shared by every kernel module).

Every kernel in the project is compiled with ``cache=True`` (on-disk cache)
and ``error_model="numpy"`` (division by zero gives inf/nan instead of
raising, and no zero checks in the hot loops).  The decorators below add the
three options in use on top of that; they produce exactly the options the
kernels were compiled with before (so code generation and speed are
unchanged):

=====================================  ==============================================================
decorator                              ``numba.njit`` options
=====================================  ==============================================================
``@kernel``                            ``cache=True, error_model="numpy"``
``@kernel(fastmath=True)``             ... ``+ fastmath={"contract"}`` (fused multiply-add only)
``@inline_kernel``                     ... ``+ inline="always"`` (inlined at Numba-IR level)
``@inline_kernel(fastmath=True)``      ... ``+ inline="always", fastmath={"contract"}``
``@parallel_kernel``                   ... ``+ parallel=True`` (loops over ``prange`` in threads)
=====================================  ==============================================================

``fastmath=True`` means only the ``"contract"`` flag (FMA contraction), never
the full fast-math set: results stay IEEE apart from the rounding of fused
multiply-adds.

One intrinsic (code generation the decorators cannot express):

``prefetch_row(a, i)``: a software prefetch (``llvm.prefetch``, read, high
locality) of row ``i`` of a C-contiguous 2D array ``a``, ``i`` an unsigned
index.  A hint: it never faults, also past the end of ``a``, and it changes no
result.  Used where a loop is latency bound on a dependency chain, so that too
few of its iterations are in flight for the hardware prefetchers to hide the
memory latency (the continuing-slip run of ``contact._law3d_path_kernels``:
20.3 -> 16.6 ns per sample on 1e7 samples, ``benchmarks/bench_contact3d.py``).

Notes
-----
* ``inline="always"`` inlines the helper into every caller at Numba-IR level.
  That is free for straight-line helpers; a helper whose last use of an
  array argument is inside a branch or a loop leaves a reference-count
  increment/decrement per call in a hot loop (measured 3-20x slower; the
  rule and how to check it: ``docs/DEVELOPING.md``, "Inlined kernel
  helpers").  Run the module's benchmark (``benchmarks/bench_ab.py``
  against the previous commit) after changing which helpers are inlined.
* Numba's cache checks only the source file of the cached function, not of
  the kernels it inlines from other modules.  After editing a kernel module
  that others call, clear the caches:
  ``find . -name '*.nbi' -o -name '*.nbc' | xargs rm -f``.

Examples
--------
>>> from contact._jit import kernel, inline_kernel
>>> @inline_kernel
... def _sq(x):
...     return x * x
>>> @kernel(fastmath=True)
... def norm2(x, y):
...     return _sq(x) + _sq(y)
"""

from __future__ import annotations

from typing import Callable

from llvmlite import ir
from numba import njit, prange, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["BASE_OPTIONS", "FASTMATH", "kernel", "inline_kernel", "parallel_kernel", "options", "prange",
           "prefetch_row"]

#: Options every kernel is compiled with.
BASE_OPTIONS: dict = {"cache": True, "error_model": "numpy"}

#: The fast-math flags used with ``fastmath=True``: FMA contraction only.
FASTMATH: frozenset = frozenset({"contract"})


def options(*, fastmath: bool = False, inline: bool = False, parallel: bool = False) -> dict:
    """Return the ``numba.njit`` keyword arguments of one decorator variant."""
    opts = dict(BASE_OPTIONS)
    if inline:
        opts["inline"] = "always"
    if parallel:
        opts["parallel"] = True
    if fastmath:
        opts["fastmath"] = set(FASTMATH)
    return opts


def _decorator(fn: Callable | None, **variant) -> Callable:
    jit = njit(**options(**variant))
    return jit if fn is None else jit(fn)


def kernel(fn: Callable | None = None, *, fastmath: bool = False) -> Callable:
    """Compile ``fn`` as a cached kernel: ``@kernel`` or ``@kernel(fastmath=True)``."""
    return _decorator(fn, fastmath=fastmath)


def inline_kernel(fn: Callable | None = None, *, fastmath: bool = False) -> Callable:
    """A kernel inlined into its callers: ``@inline_kernel`` or ``@inline_kernel(fastmath=True)``."""
    return _decorator(fn, fastmath=fastmath, inline=True)


def parallel_kernel(fn: Callable | None = None) -> Callable:
    """A kernel whose ``prange`` loops run in parallel threads: ``@parallel_kernel``."""
    return _decorator(fn, parallel=True)


@intrinsic
def prefetch_row(typingctx, arr, i):
    """Prefetch row ``i`` (unsigned) of the C-contiguous 2D array ``arr`` (see the module docstring)."""
    if not (isinstance(arr, types.Array) and arr.ndim == 2 and isinstance(i, types.Integer)
            and not i.signed):
        return None
    sig = types.void(arr, i)

    def codegen(context, builder, signature, args):
        a, idx = args
        ary = context.make_array(signature.args[0])(context, builder, a)
        row_stride = cgutils.unpack_tuple(builder, ary.strides, 2)[0]
        i64 = ir.IntType(64)
        idx = builder.zext(idx, i64) if idx.type.width < 64 else idx
        addr = builder.add(builder.ptrtoint(ary.data, i64), builder.mul(idx, row_stride))
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        # p0i8: the name of typed-pointer LLVM (numba 0.58); newer LLVM upgrades it to p0
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
                                            "llvm.prefetch.p0i8")
        builder.call(fn, [builder.inttoptr(addr, i8p), ir.Constant(i32, 0), ir.Constant(i32, 3),
                          ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return sig, codegen
