"""Tests of :mod:`contact._jit`: the decorators give exactly the ``numba.njit`` options used before.

Reference: the five decorator spellings that the kernels used before issue 10
(``@njit(cache=True, error_model="numpy", ...)``); equality of the
dispatchers' target options and of their caching is exact, so the generated
code cannot differ.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from numba import njit

from contact import _jit

ROOT = Path(__file__).resolve().parents[2]


def _f(x):
    return x


OLD = {
    "plain": dict(cache=True, error_model="numpy"),
    "fast": dict(cache=True, error_model="numpy", fastmath={"contract"}),
    "inline": dict(cache=True, inline="always", error_model="numpy"),
    "inline_fast": dict(cache=True, inline="always", error_model="numpy", fastmath={"contract"}),
    "parallel": dict(cache=True, parallel=True, error_model="numpy"),
}
NEW = {
    "plain": lambda f: _jit.kernel(f),
    "fast": lambda f: _jit.kernel(fastmath=True)(f),
    "inline": lambda f: _jit.inline_kernel(f),
    "inline_fast": lambda f: _jit.inline_kernel(fastmath=True)(f),
    "parallel": lambda f: _jit.parallel_kernel(f),
}


@pytest.mark.parametrize("variant", sorted(OLD))
def test_same_numba_options_as_before(variant):
    old = njit(**OLD[variant])(_f)
    new = NEW[variant](_f)
    assert new.targetoptions == old.targetoptions
    assert type(new._cache) is type(old._cache)  # on-disk caching enabled in both
    assert _jit.options(fastmath="fast" in variant, inline="inline" in variant,
                        parallel=variant == "parallel") == OLD[variant]


def test_fastmath_is_contract_only():
    assert _jit.options(fastmath=True)["fastmath"] == {"contract"}
    # a fresh set each time: no decorator can mutate another's flags
    assert _jit.options(fastmath=True)["fastmath"] is not _jit.options(fastmath=True)["fastmath"]


def test_no_njit_outside_jit_in_contact():
    """Every kernel decorator under contact/ comes from contact/_jit.py."""
    bad = []
    for p in sorted((ROOT / "contact").glob("*.py")):
        if p.name == "_jit.py":
            continue
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module == "numba":
                names = {a.name for a in node.names}
                if names & {"njit", "jit"}:
                    bad.append(f"{p.name}:{node.lineno}")
    assert not bad


def test_prefetch_row_is_a_hint():
    """``prefetch_row`` changes no result, also past the end of the array (a prefetch never faults),
    appears as a prefetch in the generated code, and takes only unsigned row indices."""
    import numba
    import numpy as np

    @_jit.kernel
    def total(a, ahead):
        s = 0.0
        n = np.uint64(a.shape[0])
        i = np.uint64(0)
        while i < n:
            _jit.prefetch_row(a, i + ahead)
            s += a[i, 0] + a[i, 1]
            i += np.uint64(1)
        return s

    a = np.arange(30.0).reshape(10, 3)
    for ahead in (0, 1, 64, 2**40):
        assert total(a, np.uint64(ahead)) == float(a[:, :2].sum())
    plain = numba.njit(total.py_func)  # not cached: its code can be inspected
    plain(a, np.uint64(1))
    assert "prefetch" in plain.inspect_asm((numba.typeof(a), numba.uint64))

    @_jit.kernel
    def signed(a, i):
        _jit.prefetch_row(a, i)

    with pytest.raises(numba.core.errors.TypingError):
        signed(a, 3)
