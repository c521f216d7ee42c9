"""Input validation shared by the public wrappers (never inside Numba).

This module is public: :class:`FrictionInputError` and the ``check_*`` validators are the one
place where the project's input rules live, and code built on frictionfmu may use them to
validate its own inputs with the same messages ("`mu` must be >= 0, got -0.1").
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "FrictionInputError",
    "as_float_array",
    "check_nonneg_array",
    "check_scalar",
    "check_vec2",
    "check_int",
    "count_text",
    "gigabytes_text",
    "memory_limit_error",
    "check_stiffness",
    "check_path",
    "check_slip_limit",
    "SCALE_MIN",
    "SCALE_MAX",
]


class FrictionInputError(ValueError):
    """Invalid user input; the message names the parameter, rule and value."""


def _fmt(value: Any) -> str:
    try:
        arr = np.asarray(value)
        if arr.ndim == 0:
            return repr(arr.item())
        return np.array2string(arr, threshold=8, precision=6)
    except Exception:  # pragma: no cover - formatting must never fail
        return repr(value)


def _as_float_array(name: str, value: Any) -> np.ndarray:
    """``np.asarray(value, float)`` that raises FrictionInputError, not TypeError."""
    if isinstance(value, np.ndarray) and value.dtype == float:
        return value
    try:
        complex_ = np.iscomplexobj(value)
    except Exception:  # pragma: no cover - odd objects: left to np.asarray below
        complex_ = False
    if complex_:
        raise FrictionInputError(f"`{name}` must be a real number (not complex), got {_fmt(value)}")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise FrictionInputError(
            f"`{name}` must be a real number or a rectangular array of real numbers, got {value!r:.80}") from None


def check_scalar(name: str, value: Any, *, minimum: float | None = 0.0,
                 strict: bool = False, maximum: float | None = None) -> float:
    """Return ``value`` as a finite float, or raise :class:`FrictionInputError`."""
    if np.iscomplexobj(value):  # numpy complex scalars would silently lose the imaginary part
        raise FrictionInputError(f"`{name}` must be a real number (not complex), got {_fmt(value)}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise FrictionInputError(f"`{name}` must be a real number, got {_fmt(value)}") from None
    if not math.isfinite(x):
        raise FrictionInputError(f"`{name}` must be finite, got {x!r}")
    if minimum is not None:
        if strict and not x > minimum:
            raise FrictionInputError(f"`{name}` must be > {minimum:g}, got {x!r}")
        if not strict and not x >= minimum:
            raise FrictionInputError(f"`{name}` must be >= {minimum:g}, got {x!r}")
    if maximum is not None and not x <= maximum:
        raise FrictionInputError(f"`{name}` must be <= {maximum:g}, got {x!r}")
    return x


def check_int(name: str, v: Any, minimum: int) -> int:
    """Return ``v`` as an ``int`` if it is an integer ``>= minimum``, else raise.

    ``bool`` is rejected (``True`` is not a count) and so are floats, even
    integral ones (``3.0``): counts are given as integers.

    Raises
    ------
    FrictionInputError
        "`name` must be an integer >= minimum, got v".
    """
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < minimum:
        raise FrictionInputError(f"`{name}` must be an integer >= {minimum}, got {v!r}")
    return int(v)


def count_text(v: int) -> str:
    """``v`` for an error message: ``repr`` below 10^30, else "an integer of about N digits"
    (a 400-digit count has no float, and ``str`` refuses ints of more than 4300 digits)."""
    v = int(v)
    if abs(v) < 10 ** 30:
        return repr(v)
    return f"an integer of about {int(abs(v).bit_length() * 0.30103) + 1} digits"


def gigabytes_text(nbytes: int) -> str:
    """A memory size [bytes] as "2.4e+05 GB" for an error message, also beyond the floats."""
    nbytes = int(nbytes)
    if nbytes < 10 ** 300:
        return f"{nbytes / 1e9:.3g} GB"
    return f"about 10^{int(nbytes.bit_length() * 0.30103) - 9} GB"


def memory_limit_error(name: str, value: int, most: int, limit: int, why: str, need: int) -> FrictionInputError:
    """The error of a size ``value`` of ``name`` whose run would need ``need`` bytes, more than
    ``limit`` [bytes] (``most``: the largest allowed value; ``why``: what grows with it), for the
    memory checks of the time integration and the balance methods:
    "`name` must be <= most (memory limit 1 GiB: why), got value, which would need 120 GB"."""
    return FrictionInputError(f"`{name}` must be <= {most} (memory limit {limit / 2 ** 30:g} GiB: {why}), got "
                              f"{count_text(value)}, which would need {gigabytes_text(need)}")


def check_stiffness(k: Any, name: str = "k") -> np.ndarray:
    """Return the stiffness as a (2, 2) float array; scalar means isotropic.

    Raises if it is not finite, not symmetric or not positive definite.  A
    matrix isotropic to 1e-12 (relative) is returned as exactly ``k I``.
    """
    arr = _as_float_array(name, k)
    if arr.ndim == 0:
        x = check_scalar(name, arr, minimum=0.0, strict=True)
        return np.array([[x, 0.0], [0.0, x]])
    if arr.shape != (2, 2):
        raise FrictionInputError(f"`{name}` must be a scalar or have shape (2, 2), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise FrictionInputError(f"`{name}` must be finite, got {_fmt(arr)}")
    scale = max(np.abs(arr).max(), 1e-300)
    if abs(arr[0, 1] - arr[1, 0]) > 1e-12 * scale:
        raise FrictionInputError(f"`{name}` must be symmetric, got {_fmt(arr)}")
    off = 0.5 * arr[0, 1] + 0.5 * arr[1, 0]      # halves first: no overflow near the float maximum
    sym = np.array([[arr[0, 0], off], [off, arr[1, 1]]])
    n = sym / scale  # the determinant of k itself under/overflows for |k| < 1e-154 or > 1e154
    det = n[0, 0] * n[1, 1] - n[0, 1] ** 2
    if not (sym[0, 0] > 0.0 and det > 0.0):
        raise FrictionInputError(f"`{name}` must be symmetric positive definite, got {_fmt(arr)}")
    # isotropic to round-off (e.g. a rotated k I): use the exact isotropic
    # kernel rather than the first-order return mapping
    if abs(sym[0, 1]) <= 1e-12 * scale and abs(sym[0, 0] - sym[1, 1]) <= 1e-12 * scale:
        kk = 0.5 * sym[0, 0] + 0.5 * sym[1, 1]
        sym = np.array([[kk, 0.0], [0.0, kk]])
    return sym


def as_float_array(name: str, value: Any) -> np.ndarray:
    """``np.asarray(value, float)``, raising :class:`FrictionInputError` for complex or non-numeric input."""
    return _as_float_array(name, value)


def check_nonneg_array(name: str, value: Any) -> np.ndarray:
    """Return ``value`` as a float array (any shape) of finite entries ``>= 0``, or raise.

    The message names the first offending entry and its index.
    """
    if value is None:
        raise FrictionInputError(f"`{name}` must be a real number or array, got None")
    arr = _as_float_array(name, value)
    bad = ~(np.isfinite(arr) & (arr >= 0.0))
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0]) if arr.ndim else ()
        x = float(arr[idx])
        rule = "finite" if not math.isfinite(x) else ">= 0"
        where = f" at index {idx}" if arr.ndim else ""
        raise FrictionInputError(f"`{name}` must be {rule}, got {x!r}{where}")
    return arr


def check_vec2(name: str, v: Any) -> np.ndarray:
    """Return ``v`` as a finite float array of shape (2,) (a copy), or raise."""
    arr = _as_float_array(name, v)
    if arr.shape != (2,):
        raise FrictionInputError(f"`{name}` must have shape (2,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise FrictionInputError(f"`{name}` must be finite, got {arr.tolist()!r}")
    return arr.copy()


def check_path(name: str, u: Any, *, allow_batch: bool = True, finite: bool = True) -> np.ndarray:
    """Return a displacement path as a C-contiguous float array.

    Accepts shape (N, 2), or (M, N, 2) when ``allow_batch``; N >= 1.
    """
    arr = np.ascontiguousarray(_as_float_array(name, u))
    ok = (arr.ndim == 2 and arr.shape[1] == 2) or (allow_batch and arr.ndim == 3 and arr.shape[2] == 2)
    if not ok:
        want = "(N, 2) or (M, N, 2)" if allow_batch else "(N, 2)"
        raise FrictionInputError(f"`{name}` must have shape {want}, got shape {arr.shape}")
    if arr.shape[-2] < 1:
        raise FrictionInputError(f"`{name}` must hold at least one sample, got shape {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise_nonfinite(name, arr)
    return arr


#: Bounds of the dimensionless scale: ``mu * normal_load`` is 0 or in
#: ``[1e-300, 1e300]`` and every eigenvalue of ``k`` over it is in
#: ``[1e-300, 1e300]``, so that ``k u / (mu n)``, its inverse and ``1/(mu n)``
#: are normal floats (the kernels work in these units).
SCALE_MIN, SCALE_MAX = 1e-300, 1e300


def check_slip_limit(k: np.ndarray, F, what: str = "`mu` * `normal_load`", mu=1.0, load=1.0,
                     kname: str = "k") -> None:
    """Raise :class:`FrictionInputError` unless every slip limit ``F`` fits the stiffness ``k``.

    ``F`` (scalar or array) must be finite and ``0`` (``mu`` or ``load`` 0)
    or in ``[SCALE_MIN, SCALE_MAX]``, and so must the eigenvalues of ``k`` (2, 2) and the
    eigenvalues divided by each ``F > 0`` (see :data:`SCALE_MIN`).  ``what`` names the slip
    limit and ``kname`` the stiffness in the messages.  (``Contact2D``, ``simulate_batch`` and
    ``Contact3D``; the FMU step kernels check the same rules.)
    """
    Fa = np.asarray(F, dtype=float).reshape(-1)
    # a product of positive factors that underflowed to 0 is not a zero slip limit
    under = (Fa == 0.0) & (np.asarray(mu, dtype=float).reshape(-1) > 0.0) & (np.asarray(load, dtype=float).reshape(-1) > 0.0)
    if under.any():
        raise FrictionInputError(f"{what} must be 0 (mu or the load 0) or >= {SCALE_MIN:g} N, got an underflow to 0")
    ev = np.linalg.eigvalsh(k)
    if not (ev.min() >= SCALE_MIN and ev.max() <= SCALE_MAX):
        raise FrictionInputError(f"`{kname}` must have eigenvalues in [{SCALE_MIN:g}, {SCALE_MAX:g}] N/m, got {ev.tolist()!r}")
    pos = Fa[Fa > 0.0]
    bad = ~np.isfinite(Fa) | ((Fa > 0.0) & ((Fa < SCALE_MIN) | (Fa > SCALE_MAX)))
    if bad.any():
        x = float(Fa[bad][0])
        raise FrictionInputError(f"{what} must be finite and 0 or in [{SCALE_MIN:g}, {SCALE_MAX:g}] N, got {x!r}")
    if pos.size:
        lo, hi = float(pos.min()), float(pos.max())
        r1, r2 = float(ev.min()) / hi, float(ev.max()) / lo
        if not (r1 >= SCALE_MIN and r2 <= SCALE_MAX):
            raise FrictionInputError(
                f"`{kname}` / ({what.replace('`', '')}) must be in [{SCALE_MIN:g}, {SCALE_MAX:g}] 1/m (the dimensionless "
                f"displacement k u / (mu n) is formed from it), got eigenvalues of {kname} {ev.tolist()!r} and "
                f"slip limits in [{lo!r}, {hi!r}]")


def raise_nonfinite(name: str, arr: np.ndarray) -> None:
    """Raise the error for the first non-finite entry of ``arr``."""
    bad = np.argwhere(~np.isfinite(arr))[0]
    raise FrictionInputError(
        f"`{name}` must be finite, got {float(arr[tuple(bad)])!r} at index {tuple(int(i) for i in bad)}")
