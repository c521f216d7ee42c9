"""Tabulated describing functions: C1 interpolation for harmonic balance.

The exact describing functions of :func:`contact.describing_function` (eq. 15
of Yang & Menq 1998, ~1e-10, but 0.3-5 ms per point) are precomputed on a
fixed grid by ``scripts/make_df_table.py`` and shipped as package data
(``contact/data/df_table.npz``, 2.4 MB).  :func:`df_table` evaluates a C1
piecewise-cubic interpolant of them and its exact partial derivatives (for
Newton Jacobians), vectorized, in a Numba kernel: about 2e7 points per second
for the values and 1e7 with the derivatives on one otherwise idle 2 GHz core
(about half that on a busy shared machine; ``benchmarks/bench_table.py``).

Regions (``a >= b >= 0``; ``b > a`` swaps the axes exactly as
:func:`contact.describing_function` does: the (u) and (v) function pairs and
``d/da``, ``d/db`` are exchanged)

``a <= 1``
    Fully stuck, exact closed form: ``fs_u = a, fs_v = b, fc_u = fc_v = 0``.
    The describing functions have a kink at ``a = 1`` (e.g. ``fc_u = (4/pi)
    (1 - 1/a)`` for ``b = 0``, eq. 29), which the interpolant keeps: it is
    continuous there, its derivatives are not.
``1 < a <= A = 1000``
    Bicubic Hermite interpolation in boundary-fitted coordinates ``(s, y)``:

    .. math::

        s = \\sqrt{a - 1},\\qquad
        y = \\begin{cases} b / b_c(a) & b \\le b_c(a)\\ \\text{(stick-slip)}\\\\
        1 + \\dfrac{b - b_c(a)}{a - b_c(a)} & b > b_c(a)\\ \\text{(full slip)}
        \\end{cases}

    ``b_c(a)`` is the full-slip boundary (Figure 5), tabulated as
    ``1 - b_c`` (cubic Hermite in ``s``: exact to ~1e-9 at the nodes, ~2e-7
    between them).  The ``s`` nodes are ``s0 sinh(i dx)``:
    dense near ``a = 1``, where the functions are analytic in ``s`` rather
    than in ``a`` (``fc = sqrt(1 - 1/a^2)`` on the circle, eq. 23), and
    geometric in ``a`` beyond.  ``y = 1`` is a grid line, so no cell
    straddles the full-slip boundary, across which the functions are only C1
    (their second derivative jumps); the ``y`` nodes are graded
    geometrically towards it on both sides (down to 1e-7 and 1e-6) for the
    boundary layers near ``(a, b) = (1, 1)``.  Node values are exact; node
    derivatives come from cubic splines of the node values along the grid
    lines (in ``b`` on each side of the boundary, the full-slip side clamped
    to the stick-slip side's slope there; in ``s``, with zero slope at
    ``s = 0`` on the stick-slip side).  The ``y``-slopes of the lines
    ``y <= 1`` are stored as ``df/db`` and multiplied by ``db/dy`` after the
    interpolation in ``s``, which makes the interpolant exactly C1 in
    ``(a, b)`` across ``y = 1``; on the diagonal ``y = 2`` the ``y``-slopes
    of the (u) and (v) functions get a common correction so that
    ``df_u/db + df_v/db = d f(a, a)/da``, which makes the swap rule exactly
    C1 across ``b = a``.
``a > A``
    Rigid-Coulomb limit (force along the velocity,
    :func:`contact.rigid_coulomb_df`) plus its large-``a`` correction,
    continued from the table at ``a = A`` along ``beta = b/sqrt(a)``:

    .. math::

        f(a, b) = f_{RC}(b/a) + \\rho\\,\\Delta_A(\\beta)
        + (\\rho^2 - \\rho)\\, Q(\\beta),\\qquad \\rho = \\sqrt{A/a},

    with ``Delta_A(beta) = f_table(A, beta sqrt(A)) - f_RC(beta/sqrt(A))``
    (so the values and ``d/db`` are continuous at ``a = A``) and ``Q`` a
    tabulated C1 function that matches ``d/da`` there (to ~1e-8 absolute,
    ~1e-5 of its size).  This
    is the two-term expansion ``f - f_RC = r Phi_1(beta) + r^2 Phi_2(beta)``,
    ``r = a^{-1/2}``, on the scale ``b ~ sqrt(a)`` of the stick phases (the
    stick-slip region is ``b < 0.4766 sqrt(a)`` there), which reduces to
    ``fs_u = 1/b``, ``fs_v = 1/a`` for ``b >> sqrt(a)``; for ``b > sqrt(a A)``
    (no table point with the same ``beta``) that outer form is used, joined
    C1.  ``f_RC`` is evaluated from complete elliptic integrals.  Measured
    error (``TABLE_INFO["far_errors"]``, exact solver at ``a = 2000 .. 1e5``):
    a few 1e-6, against up to 4e-2 for ``f_RC`` alone; the correction
    vanishes like ``a^{-1/2}``.  Across ``b = a`` this region is continuous
    (the (u), (v) values are symmetrized there) and its derivatives are
    continuous to ~1e-6 of their size.

Errors: measured by the generator against the exact solver on a validation
sample with a fixed seed and stored with the table (``TABLE_INFO["errors"]``);
max about 4e-6 on ``0 <= b <= a <= 1000`` (bound of the issue: 1e-4).

Module attributes (loaded lazily, on first use; PEP 562)
--------------------------------------------------------
TABLE : DFTable
    The shipped table.
TABLE_INFO : dict
    Its grid description, generation metadata and measured errors.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _table_kernels as _tk
from ._table_kernels import TableArrays
from .validation import FrictionInputError, check_nonneg_array

__all__ = [
    "DFTable",
    "TableArrays",
    "df_table",
    "df_table_fields",
    "full_slip_boundary_table",
    "load_table",
]

_TABLE_FILE = "data/df_table.npz"
FORMAT_VERSION = 1  # of the .npz written by scripts/make_df_table.py

# layout of the per-node record (16 floats): F[4], F_s[4], E[4], E_s[4]
# (E = df/db on lines y <= 1, df/dy on lines y > 1; s = sqrt(a - 1); the
# functions in the order fs_u, fc_u, fs_v, fc_v)


# ====================================================================== table object
def _bucket_table(dist: np.ndarray, shift: int) -> tuple[int, np.ndarray]:
    """Lower-bound cell index per float-bits bucket (``bits >> shift``) of ``dist``.

    Returns ``(klo, lut)``, or ``(klo, None)`` if a bucket holds two nodes.
    """
    bits = dist[1:].view(np.int64) >> shift
    if np.any(np.diff(bits) == 0):
        return 0, None
    klo = int(bits[0]) - 1
    khi = int(dist[-1:].view(np.int64)[0] >> shift)
    keys = np.arange(klo, khi + 1, dtype=np.int64)
    lower = (keys << shift).view(np.float64)
    k = np.searchsorted(dist, lower, side="right") - 1
    return klo, np.clip(k, 0, dist.size - 2).astype(np.int64)


@dataclass(frozen=True)
class DFTable:
    """The describing-function table (arrays as stored in the ``.npz``).

    Attributes
    ----------
    node : ndarray, shape (NX + 1, NY, 16)
        Per node ``F[4], F_s[4], E[4], E_s[4]`` for ``(fs_u, fc_u, fs_v,
        fc_v)``: values, ``s``-derivatives along the line ``y = const``
        (``s = sqrt(a - 1)``), and ``E = df/db`` (lines ``y <= 1``) or
        ``df/dy`` (lines ``y > 1``) with its ``s``-derivative.  Node ``j`` is
        at ``y = 1 - dist_stick[jb - j]`` (``j <= jb``) or ``y = 1 +
        dist_slip[j - jb]``.
    s : ndarray, shape (NX + 1,)
        ``s = sqrt(a - 1)`` at the nodes: ``s_i = s0 sinh(i dx)``.
    one_minus_bc : ndarray, shape (NX + 1, 2)
        ``q = 1 - b_c`` and ``dq/ds`` at the nodes (``b_c`` the full-slip
        boundary; ``a - b_c = s^2 + q`` has no cancellation near ``a = 1``).
    dist_stick, dist_slip : ndarray
        Distances of the ``y`` nodes to the boundary ``y = 1`` on each side,
        increasing from 0 to 1.
    par : ndarray, shape (8,)
        ``[s0, dx, nx, A, jb, c0, c1, c2]``; ``b_c = sqrt(a) (c0 + c1 rho +
        c2 rho^2)`` for ``a > A``, ``rho = sqrt(A/a)``.  (The kernels get it
        extended by the cell-lookup constants, see :meth:`arrays`.)
    q_beta, q : ndarray, shapes (NQ,), (NQ, 8)
        Nodes ``beta = b/sqrt(A)`` on ``a = A`` and values/derivatives of the
        large-``a`` function ``Q(beta)``.
    far : ndarray, shape (20,)
        Outer-form coefficients of the large-``a`` continuation.
    info : dict
        Grid description, generation metadata and measured errors.
    kernel_arrays : TableArrays
        The arrays the kernels of ``contact._table_kernels`` take after
        ``(a, b)``, as named fields (``node, bcq, xg, xlut, dist, lut, par,
        qb, qv, far``); derived, not stored.
    """

    node: np.ndarray
    s: np.ndarray
    one_minus_bc: np.ndarray
    dist_stick: np.ndarray
    dist_slip: np.ndarray
    par: np.ndarray
    q_beta: np.ndarray
    q: np.ndarray
    far: np.ndarray
    info: dict = field(default_factory=dict)
    kernel_arrays: TableArrays = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        d1 = np.ascontiguousarray(self.dist_stick, dtype=np.float64)
        d2 = np.ascontiguousarray(self.dist_slip, dtype=np.float64)
        n = max(d1.size, d2.size)
        dist = np.full((4, n), np.inf)  # distances and inverse spacings per side
        dist[0, : d1.size] = d1
        dist[1, : d2.size] = d2
        dist[2, : d1.size - 1] = 1.0 / np.diff(d1)
        dist[3, : d2.size - 1] = 1.0 / np.diff(d2)
        for shift in range(48, 20, -1):  # coarsest buckets holding at most one node
            k1, l1 = _bucket_table(d1, shift)
            k2, l2 = _bucket_table(d2, shift)
            if l1 is not None and l2 is not None:
                break
        else:  # pragma: no cover - node spacing below the float resolution
            raise RuntimeError("describing-function table: y nodes too close for the bucket lookup")
        s = np.ascontiguousarray(self.s, dtype=np.float64)
        xg = np.empty((3, s.size))  # s, e = s^2 = a - 1, 1/(s[i+1] - s[i])
        xg[0] = s
        xg[1] = s * s
        xg[2, :-1] = 1.0 / np.diff(s)
        xg[2, -1] = np.inf
        for shx in range(52, 20, -1):
            kx, lx = _bucket_table(xg[1], shx)
            if lx is not None:
                break
        else:  # pragma: no cover
            raise RuntimeError("describing-function table: x nodes too close for the bucket lookup")
        lut = np.zeros((2, max(l1.size, l2.size)), dtype=np.int64)
        lut[0, : l1.size] = l1
        lut[1, : l2.size] = l2
        p = np.asarray(self.par, dtype=np.float64)
        par = np.concatenate([p[:8], [d1.size, d2.size, k1, k2, l1.size, l2.size, shift, kx, lx.size, shx]])
        args = TableArrays(node=np.ascontiguousarray(self.node, dtype=np.float64),
                           bcq=np.ascontiguousarray(self.one_minus_bc, dtype=np.float64),
                           xg=xg, xlut=lx, dist=dist, lut=lut, par=par,
                           qb=np.ascontiguousarray(self.q_beta, dtype=np.float64),
                           qv=np.ascontiguousarray(self.q, dtype=np.float64),
                           far=np.ascontiguousarray(self.far, dtype=np.float64))
        object.__setattr__(self, "kernel_arrays", args)

    def arrays(self) -> TableArrays:
        """The arrays the kernels take after ``(a, b)``: ``eval_derivs(a, b, *arrays(), v, va, vb)``.

        Same as :attr:`kernel_arrays` (a :class:`TableArrays` NamedTuple; the
        kernels are in ``contact._table_kernels``).
        """
        return self.kernel_arrays

    @property
    def a_max(self) -> float:
        """Largest tabulated major semi-axis ``A`` [1]."""
        return float(self.par[3])

    @property
    def jb(self) -> int:
        """Index of the boundary line ``y = 1`` among the ``y`` nodes."""
        return int(self.par[4])

    @property
    def a(self) -> np.ndarray:
        """Major semi-axis at the nodes, ``1 + s^2``."""
        return 1.0 + self.s ** 2

    @property
    def y(self) -> np.ndarray:
        """``y`` nodes in ``[0, 2]`` (``y[jb] = 1``)."""
        return np.concatenate([1.0 - self.dist_stick[::-1], 1.0 + self.dist_slip[1:]])

    def node_b(self, i: int) -> np.ndarray:
        """Minor semi-axis ``b`` of the nodes on the line ``a = a[i]``."""
        a = self.a[i]
        bc = float(full_slip_boundary_table(a, table=self)) if a > 1.0 else 1.0
        return np.concatenate([bc * (1.0 - self.dist_stick[::-1]), bc + self.dist_slip[1:] * (a - bc)])

    @classmethod
    def from_npz(cls, source) -> "DFTable":
        with np.load(source, allow_pickle=False) as z:
            fmt = int(z["format_version"])
            if fmt != FORMAT_VERSION:
                raise RuntimeError(f"describing-function table format {fmt}, expected {FORMAT_VERSION}; "
                                   "regenerate it with scripts/make_df_table.py")
            info = json.loads(str(z["info_json"]))
            arr = {k: np.ascontiguousarray(z[k], dtype=np.float64)
                   for k in ("node", "s", "one_minus_bc", "dist_stick", "dist_slip", "par", "q_beta", "q", "far")}
        return cls(info=info, **arr)


_TABLE: DFTable | None = None
_DUMMY = np.empty((1, 4))


def load_table(path=None) -> DFTable:
    """Load the table (the shipped one by default; cached)."""
    global _TABLE
    if path is not None:
        return DFTable.from_npz(path)
    if _TABLE is None:
        from importlib.resources import files  # stdlib, needed only on first use

        res = files("contact").joinpath(_TABLE_FILE)
        with res.open("rb") as fh:
            _TABLE = DFTable.from_npz(fh)
    return _TABLE


def __getattr__(name: str) -> Any:
    # lazily loaded module attributes (PEP 562)
    if name == "TABLE":
        return load_table()
    if name == "TABLE_INFO":
        return load_table().info
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ====================================================================== public API
def _prepare(a, b):
    aa = check_nonneg_array("a", a)
    bb = check_nonneg_array("b", b)
    try:
        A, B = np.broadcast_arrays(aa, bb)
    except ValueError:
        raise FrictionInputError(
            f"`a` and `b` must broadcast together, got shapes {aa.shape} and {bb.shape}") from None
    shape = A.shape
    return np.ascontiguousarray(A).reshape(-1), np.ascontiguousarray(B).reshape(-1), shape


def _run(A: np.ndarray, B: np.ndarray, tab: DFTable, want: bool):
    n = A.shape[0]
    v = np.empty((n, 4))
    va = np.empty((n, 4)) if want else _DUMMY
    vb = np.empty((n, 4)) if want else _DUMMY
    _tk.evaluate(A, B, *tab.kernel_arrays, want, v, va, vb)
    return v, va, vb


def df_table(a, b, derivatives: bool = False, *, table: DFTable | None = None
             ) -> np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tabulated describing functions (eq. 15), C1 interpolant, vectorized.

    Parameters
    ----------
    a, b : array_like
        Semi-axes of the dimensionless motion ``u_bar = k u / (mu n) =
        (a cos th, b sin th)`` [1], ``>= 0`` and finite, broadcast together.
        ``b > a`` swaps the axes as :func:`contact.describing_function` does:
        the (u) and (v) function pairs are exchanged.
    derivatives : bool
        Also return the partial derivatives of the interpolant.
    table : DFTable, optional
        Table to use (default: the shipped one, :data:`TABLE`).

    Returns
    -------
    values : ndarray, shape ``broadcast_shape + (4,)``
        ``(fs_u, fc_u, fs_v, fc_v)`` [1].
    d_da, d_db : ndarray, same shape (only with ``derivatives=True``)
        Exact partial derivatives ``d/da``, ``d/db`` of the returned values.
        They are continuous except across ``a = 1``, where the describing
        functions themselves have a kink, and they grow like
        ``(a - 1)^{-1/2}`` just above ``a = 1`` where ``b`` is close to ``a``,
        as the exact functions do (e.g. ``fc = sqrt(1 - 1/a^2)`` on the
        circle).

    Notes
    -----
    Absolute error <= 1e-4 for ``0 <= b <= a <= 1000`` (measured: a few
    1e-6, see :data:`TABLE_INFO`); exact for ``a <= 1``; rigid-Coulomb limit
    with its large-``a`` correction beyond ``a = 1000``.  See the module
    docstring.

    Examples
    --------
    >>> from contact.table import df_table
    >>> df_table(2.0, [0.0, 0.5, 2.0]).shape
    (3, 4)
    """
    A, B, shape = _prepare(a, b)
    tab = load_table() if table is None else table
    v, va, vb = _run(A, B, tab, bool(derivatives))
    if not derivatives:
        return v.reshape(shape + (4,))
    return v.reshape(shape + (4,)), va.reshape(shape + (4,)), vb.reshape(shape + (4,))


def full_slip_boundary_table(a, *, table: DFTable | None = None) -> float | np.ndarray:
    """Interpolated full-slip boundary ``b_c(a)`` (Figure 5), vectorized.

    ``b_c`` is tabulated with the describing functions (error about 1e-9 at
    the nodes and below 3e-7 between them for ``a <= 1000``; beyond,
    ``sqrt(a) (c0 + c1 rho + c2 rho^2)`` through exact values at ``a = 1000,
    1e4, 1e5``, within 1e-6 relative).  Returns ``nan`` where ``a <= 1``
    (stuck for every ``b <= a``).
    """
    aa = check_nonneg_array("a", a)
    tab = load_table() if table is None else table
    flat = np.ascontiguousarray(aa).reshape(-1)
    out = np.empty(flat.shape[0])
    ka = tab.kernel_arrays
    _tk.eval_bcrit(flat, ka.bcq, ka.xg, ka.xlut, ka.par, out)
    out[out < 0.0] = np.nan
    res = out.reshape(aa.shape)
    return float(res) if res.ndim == 0 else res


def df_table_fields(a, b, *, table: DFTable | None = None) -> dict:
    """Tabulated describing functions with energy and regime, as a dict of fields.

    The fields of :class:`contact.DescribingFunction` in its order, arrays of
    the broadcast shape (floats, a ``str`` regime and a ``bool`` for scalar
    input): ``a, b`` as given, ``fs_u, fc_u, fs_v, fc_v`` [1], ``energy = pi
    (a fc_u + b fc_v)`` [(mu n)^2/k] (damping and energy ``>= 0``: an
    undershoot of the interpolant below 0, at most 1e-10, is returned as 0),
    ``regime`` (``"stuck"`` for ``max(a,
    b) <= 1``, else ``"stick-slip"`` below the interpolated full-slip
    boundary, ``"slip"`` above) and ``swapped`` (``b > a``).  Used by
    ``describing_function(a, b, method="table")``
    (:func:`contact.ellipse.df_table_namedtuple`).
    """
    A, B, shape = _prepare(a, b)
    tab = load_table() if table is None else table
    v = _run(A, B, tab, False)[0]
    # damping >= 0: the interpolant undershoots by up to ~1e-12 where the exact
    # damping is smaller still (near a = 1 and b << 1); such values are 0
    fc = v[:, 1::2]
    fc[(fc < 0.0) & (fc >= -1e-10)] = 0.0
    major = np.maximum(A, B)
    minor = np.minimum(A, B)
    bc = np.empty(A.shape[0])
    ka = tab.kernel_arrays
    _tk.eval_bcrit(major, ka.bcq, ka.xg, ka.xlut, ka.par, bc)
    regime = np.where(major <= 1.0, "stuck", np.where(minor < bc, "stick-slip", "slip"))
    with np.errstate(over="ignore", invalid="ignore"):
        energy = math.pi * (A * v[:, 1] + B * v[:, 3])
    if not np.all(np.isfinite(energy)):
        i = int(np.argmin(np.isfinite(energy)))
        raise FrictionInputError(f"`a` and `b` must keep the energy per cycle, about 4 (a + b), finite, "
                                 f"got a = {float(A[i])!r}, b = {float(B[i])!r}")
    swapped = B > A
    cols = (A, B, v[:, 0], v[:, 1], v[:, 2], v[:, 3], energy, regime, swapped)
    names = ("a", "b", "fs_u", "fc_u", "fs_v", "fc_v", "energy", "regime", "swapped")
    if shape == ():
        kinds = (float,) * 7 + (str, bool)
        return {n: k(c[0]) for n, k, c in zip(names, kinds, cols)}
    return {n: c.reshape(shape) for n, c in zip(names, cols)}
