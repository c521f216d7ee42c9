"""Describing-function providers for the harmonic balance.

A provider evaluates the dimensionless describing functions of the contact
(eq. 15-16 of the paper) and their derivatives,

.. math::

    \\bar f^u \\approx \\bar f_s^u(a, b)\\cos\\theta - \\bar f_c^u(a, b)\\sin\\theta,\\qquad
    \\bar f^v \\approx \\bar f_s^v(a, b)\\sin\\theta + \\bar f_c^v(a, b)\\cos\\theta,

for ``u_bar = (a cos th, b sin th)``, ``a >= b >= 0``.  Calling a provider with
arrays ``a, b`` of shape S returns ``(values, d_da, d_db)``, each of shape
S + (4,) in the order ``(fs_u, fc_u, fs_v, fc_v)``.  ``a <= 1`` is handled here
exactly (stuck: ``(a, 0, b, 0)``) for every provider.

Providers
---------
:class:`TableProvider`
    ``contact.df_table`` (vectorized, C1, with derivatives) -- the fast path.
:class:`ExactProvider`
    ``contact.describing_function(method="exact")`` with central finite
    differences for the derivatives (about 2.5 ms a point).
:class:`PathProvider`
    Independent brute force: the contact driven along an inscribed polygon of
    the ellipse with the exact segment update until periodic (error
    ``O(m^-2)``, ~1e-7 at the default ``m = 4096``); derivatives by central
    differences.  Used to cross-check the others.

:func:`default_provider` picks the table when its data loads and the exact
functions otherwise.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from contact._table_kernels import eval_derivs
from contact.validation import FrictionInputError
from contact.ellipse import describing_function, full_slip_boundary
from contact.table import df_table, full_slip_boundary_table, load_table

from ._describing_kernels import df_by_path

__all__ = [
    "DFProvider",
    "TableProvider",
    "ExactProvider",
    "PathProvider",
    "FunctionProvider",
    "default_provider",
    "regime_of",
    "REGIMES",
]

#: Regime codes returned by :meth:`DFProvider.regime_codes`.
REGIMES = ("stuck", "stick-slip", "slip")

_STUCK_D_DA = np.array([1.0, 0.0, 0.0, 0.0])
_STUCK_D_DB = np.array([0.0, 0.0, 1.0, 0.0])

_BCRIT_CACHE: dict = {}


def _bcrit_interp():
    """Cached interpolant of the full-slip boundary ``b_crit(a)`` (Figure 5).

    ``b_crit / sqrt(a)`` is smooth in ``log a``; it is tabulated on 49 points
    in ``1 < a <= 1000`` with :func:`contact.full_slip_boundary` on first use
    (~0.3 s) and interpolated linearly (used only to label regimes).  Beyond
    ``a = 1000`` the asymptote ``b_crit ~ 0.4767 sqrt(a)`` is used.
    """
    if "x" not in _BCRIT_CACHE:
        la = np.linspace(math.log(1.0 + 1e-3), math.log(1000.0), 49)
        r = np.array([full_slip_boundary(math.exp(x)) / math.sqrt(math.exp(x)) for x in la])
        _BCRIT_CACHE["x"] = np.concatenate([[0.0], la])
        _BCRIT_CACHE["y"] = np.concatenate([[1.0], r])
    return _BCRIT_CACHE["x"], _BCRIT_CACHE["y"]


def regime_of(a, b) -> np.ndarray:
    """Regime codes (0 stuck, 1 stick-slip, 2 slip) from the stick-slip diagram.

    Stuck for ``a <= 1``; full slip for ``b > b_crit(a)`` (Figure 5), from a
    cached interpolant of :func:`contact.full_slip_boundary`.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a, b = np.maximum(a, b), np.minimum(a, b)
    out = np.zeros(np.broadcast(a, b).shape, dtype=np.int8)
    slip = a > 1.0
    if np.any(slip):
        x, y = _bcrit_interp()
        la = np.log(np.where(slip, a, 1.0))
        r = np.interp(la, x, y, right=y[-1])
        bc = r * np.sqrt(np.where(slip, a, 1.0))
        out = np.where(slip, np.where(b > bc, 2, 1), 0).astype(np.int8)
    return out


class DFProvider:
    """Base class: stuck region exact, slip region by :meth:`_eval`.

    Subclasses implement ``_eval(a, b) -> (values, d_da, d_db)`` for 1D arrays
    with ``a > 1`` and ``0 <= b <= a``.
    """

    name = "base"

    def __call__(self, a, b, derivatives: bool = True):
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        shape = np.broadcast(a, b).shape
        af = np.broadcast_to(a, shape).ravel()
        bf = np.broadcast_to(b, shape).ravel()
        if np.any(~np.isfinite(af)) or np.any(~np.isfinite(bf)) or np.any(af < 0) or np.any(bf < 0):
            raise FrictionInputError(f"`a`, `b` must be finite and >= 0, got a={a!r}, b={b!r}")
        vals = np.zeros((af.size, 4))
        da = np.zeros((af.size, 4))
        db = np.zeros((af.size, 4))
        st = af <= 1.0
        if np.any(st):
            vals[st, 0] = af[st]
            vals[st, 2] = bf[st]
            da[st] = _STUCK_D_DA
            db[st] = _STUCK_D_DB
        sl = ~st
        if np.any(sl):
            if derivatives:
                v, d1, d2 = self._eval(af[sl], bf[sl])
                da[sl] = d1
                db[sl] = d2
            else:
                v = self._values(af[sl], bf[sl])
            vals[sl] = v
        if not derivatives:
            return vals.reshape(shape + (4,))
        return (vals.reshape(shape + (4,)), da.reshape(shape + (4,)), db.reshape(shape + (4,)))

    def scalar(self, a: float, b: float):
        """Fast path for one point: ``(values, d_da, d_db)``, each shape (4,).

        ``a >= b >= 0`` is assumed (no validation: for the solvers' inner loops).
        """
        if a <= 1.0:
            return np.array([a, 0.0, b, 0.0]), _STUCK_D_DA.copy(), _STUCK_D_DB.copy()
        v, d1, d2 = self._eval(np.array([a]), np.array([b]))
        return np.asarray(v)[0], np.asarray(d1)[0], np.asarray(d2)[0]

    def values(self, a, b) -> np.ndarray:
        """Values only, shape S + (4,)."""
        return self(a, b, derivatives=False)

    def _values(self, a, b):
        """Values only for ``a > 1`` (override when cheaper than :meth:`_eval`)."""
        return self._eval(a, b)[0]

    def regime_codes(self, a, b) -> np.ndarray:
        """Regime codes (0 stuck, 1 stick-slip, 2 slip), shape S."""
        return regime_of(a, b)

    def _eval(self, a, b):  # pragma: no cover - abstract
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class TableProvider(DFProvider):
    """``contact.df_table(a, b, derivatives=True)`` (fast, vectorized, C1).

    Single points (the Newton loops) go straight to the table's compiled
    kernel (``contact._table_kernels.eval_derivs``) with preallocated
    buffers, which skips the per-call validation of ``df_table``.  Regimes use
    the table's full-slip boundary.
    """

    name = "table"

    def __init__(self) -> None:
        self._fn = df_table
        self._bcrit = full_slip_boundary_table
        self._kern = eval_derivs
        self._arrays = load_table().kernel_arrays
        self._A = np.empty(1)
        self._B = np.empty(1)
        self._v = np.empty((1, 4))
        self._va = np.empty((1, 4))
        self._vb = np.empty((1, 4))

    def scalar(self, a: float, b: float):
        if a <= 1.0:
            return DFProvider.scalar(self, a, b)
        self._A[0] = a
        self._B[0] = b
        self._kern(self._A, self._B, *self._arrays, self._v, self._va, self._vb)
        return self._v[0].copy(), self._va[0].copy(), self._vb[0].copy()

    def _eval(self, a, b):
        v, d1, d2 = self._fn(a, b, derivatives=True)
        return np.asarray(v, float), np.asarray(d1, float), np.asarray(d2, float)

    def _values(self, a, b):
        return np.asarray(self._fn(a, b, derivatives=False), float)

    def regime_codes(self, a, b) -> np.ndarray:
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        a, b = np.maximum(a, b), np.minimum(a, b)
        bc = np.asarray(self._bcrit(np.maximum(a, 1.0 + 1e-300)), dtype=float)
        out = np.where(a <= 1.0, 0, np.where(b < bc, 1, 2))
        return out.astype(np.int8)


def _fd(fun: Callable, a: np.ndarray, b: np.ndarray, rel: float, absolute: float):
    """Values and central-difference derivatives of a scalar DF ``fun(a, b) -> (4,)``.

    ``b`` is extended across ``b = 0`` by the mirror symmetry (``fs_u, fc_u``
    even, ``fs_v, fc_v`` odd in ``b``) and across ``b = a`` by the axis swap that
    ``contact.describing_function`` applies to ``b > a``; ``a`` steps stay in
    ``a >= 0``.
    """
    odd = np.array([1.0, 1.0, -1.0, -1.0])
    n = a.size
    vals = np.empty((n, 4))
    da = np.empty((n, 4))
    db = np.empty((n, 4))

    def ev(x, y):
        if y < 0.0:
            return odd * fun(x, -y)
        return fun(x, y)

    for i in range(n):
        x = float(a[i])
        y = float(b[i])
        h = max(rel * max(x, 1.0), absolute)
        f0 = ev(x, y)
        vals[i] = f0
        if x - h < 1.0 < x or (x - h < y <= x):
            # one-sided (second order) on the slip side of the stuck/slip
            # boundary a = 1, where the derivatives jump; and inside b <= a
            da[i] = (-3.0 * f0 + 4.0 * ev(x + h, y) - ev(x + 2.0 * h, y)) / (2.0 * h)
        else:
            da[i] = (ev(x + h, y) - ev(x - h, y)) / (2.0 * h)
        db[i] = (ev(x, y + h) - ev(x, y - h)) / (2.0 * h)
    return vals, da, db


class ExactProvider(DFProvider):
    """``contact.describing_function`` (exact) with finite-difference derivatives.

    Parameters
    ----------
    rel_step : float, optional
        Central-difference step relative to ``max(a, 1)`` (default 1e-5: the
        functions are accurate to ~1e-10, so the derivative error is ~1e-5).
    """

    name = "exact"

    def __init__(self, rel_step: float = 1e-5) -> None:
        self.rel_step = float(rel_step)

    @staticmethod
    def _one(a: float, b: float) -> np.ndarray:
        d = describing_function(a, b, method="exact")
        return np.array([d.fs_u, d.fc_u, d.fs_v, d.fc_v])

    def _eval(self, a, b):
        return _fd(self._one, a, b, self.rel_step, 1e-9)

    def _values(self, a, b):
        return np.array([self._one(float(x), float(y)) for x, y in zip(a, b)]).reshape(-1, 4)


class PathProvider(DFProvider):
    """Brute-force describing functions from the exact contact on a polygon path.

    Parameters
    ----------
    m : int, optional
        Polygon vertices per cycle (default 4096; error ~0.4 / m^2 absolute).
    rel_step : float, optional
        Central-difference step relative to ``max(a, 1)`` (default 1e-4).
    max_cycles : int, optional
        Cycles allowed to settle (default 5000).
    """

    name = "path"

    def __init__(self, m: int = 4096, rel_step: float = 1e-4, max_cycles: int = 5000) -> None:
        self.m = int(m)
        self.rel_step = float(rel_step)
        self.max_cycles = int(max_cycles)
        self._out = np.zeros(7)

    def one(self, a: float, b: float) -> np.ndarray:
        """``(fs_u, fc_u, fs_v, fc_v, energy, slip_fraction, cycles)`` at one point."""
        if b > a:  # axis swap as in contact.describing_function
            v = self.one(b, a)
            return np.array([v[2], v[3], v[0], v[1], v[4], v[5], v[6]])
        df_by_path(float(a), float(b), self.m, self.max_cycles, 1e-14, self._out)
        return self._out.copy()

    def _eval(self, a, b):
        return _fd(lambda x, y: self.one(x, y)[:4], a, b, self.rel_step, 1e-7)

    def _values(self, a, b):
        return np.array([self.one(float(x), float(y))[:4] for x, y in zip(a, b)]).reshape(-1, 4)


class FunctionProvider(DFProvider):
    """Wrap a user function ``fun(a, b) -> (fs_u, fc_u, fs_v, fc_v)`` (scalars).

    Derivatives by central differences with step ``rel_step * max(a, 1)``.
    """

    name = "function"

    def __init__(self, fun: Callable, rel_step: float = 1e-6) -> None:
        if not callable(fun):
            raise FrictionInputError(f"`fun` must be callable, got {fun!r}")
        self._fun = fun
        self.rel_step = float(rel_step)

    def _eval(self, a, b):
        return _fd(lambda x, y: np.asarray(self._fun(x, y), dtype=float).reshape(4), a, b,
                   self.rel_step, 1e-9)


def default_provider(kind: str | DFProvider | None = None) -> DFProvider:
    """A provider by name: ``"table"``, ``"exact"``, ``"path"`` or ``None`` (best available).

    ``None`` gives the table when its data loads, else the exact functions.  A :class:`DFProvider` instance is returned unchanged.
    """
    if isinstance(kind, DFProvider):
        return kind
    if kind is None or kind == "auto":
        try:
            prov = TableProvider()
            prov.values(np.array([2.0]), np.array([1.0]))  # the table's data must load
            return prov
        except Exception:  # pragma: no cover - table data missing or unreadable
            return ExactProvider()
    if kind == "table":
        return TableProvider()
    if kind == "exact":
        return ExactProvider()
    if kind == "path":
        return PathProvider()
    raise FrictionInputError(
        f"`provider` must be 'table', 'exact', 'path', 'auto' or a DFProvider, got {kind!r}")
