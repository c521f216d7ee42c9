"""Tests of the tabulated describing functions :mod:`contact.table`.

Reference values and their sources
----------------------------------
* The exact solver :func:`contact.describing_function` (fixed points of the
  half-cycle maps, ~1e-10, an independent computation): the table must be
  within the issue's bound ``1e-4`` on ``0 <= b <= a <= 1000`` (the generator
  measured about 4e-6, ``TABLE_INFO["errors"]``).
* Closed forms: stuck ``a <= 1`` (``fs_u = a, fs_v = b, fc = 0``, exact to
  the last bit), circle eqs. (22)-(23), one-dimensional motion eqs.
  (28)-(29) (the table's nodes on ``b = a`` and ``b = 0`` are these closed
  forms; between nodes the interpolation error, ~1e-7, is the tolerance).
* Rigid-Coulomb limit :func:`contact.rigid_coulomb_df` for ``a -> inf``: the
  correction vanishes like ``a^{-1/2}`` (``fs_u -> 16/(3 pi) a^{-1/2}`` for
  ``b = 0``, eq. 28).
* C1: the interpolant's own finite differences (central, step ~1e-6 of the
  local scale, truncation ~1e-10) and its left/right limits across the cell
  lines, the full-slip boundary, ``b = a`` and ``a = 1000``.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import contact
from contact import FrictionInputError, describing_function, full_slip_boundary, rigid_coulomb_df
from contact.ellipse import df_table_namedtuple
from contact import table as T

BOUND = 1e-4  # the bound on |table - exact|, 0 <= b <= a <= 1000
TAB = T.load_table()
A_MAX = TAB.a_max


def _exact(a, b):
    return np.array([describing_function(float(x), float(y))[2:6] for x, y in zip(a, b)])


def _swap4(v):
    return v[..., [2, 3, 0, 1]]


# --------------------------------------------------------------------------- accuracy
def _sample(region: str, rng):
    if region == "uniform":
        a = 10 ** rng.uniform(0.0, 3.0, 120)
        return a, a * rng.uniform(0, 1, a.size)
    if region == "near a = 1":
        a = 1.0 + 10 ** rng.uniform(-6, -1, 40)
        return a, a * rng.uniform(0, 1, a.size)
    if region == "near b = 0":
        a = 10 ** rng.uniform(0.001, 3.0, 30)
        return a, a * 10 ** rng.uniform(-8, -2, a.size)
    if region == "near b = a":
        a = 10 ** rng.uniform(0.001, 3.0, 30)
        return a, a * (1.0 - 10 ** rng.uniform(-8, -2, a.size))
    if region == "near the full-slip boundary":
        # both sides, 1e-6 .. 1e-2 of b_c (the exact solver is unreliable within ~1e-9)
        a = 1.0 + 10 ** rng.uniform(-3, math.log10(A_MAX - 1.0), 50)
        bc = np.array([full_slip_boundary(x) for x in a])
        rel = 10 ** rng.uniform(-6, -2, a.size) * rng.choice([-1.0, 1.0], a.size)
        return a, np.minimum(a, bc * (1.0 + rel))
    if region == "corner (1, 1)":
        a = 1.0 + 10 ** rng.uniform(-4, -2, 20)
        bc = np.array([full_slip_boundary(x) for x in a])
        w = 10 ** rng.uniform(-4, 0, a.size)
        return a, np.where(rng.uniform(size=a.size) < 0.5, bc * (1 - w * 1e-3), bc + w * (a - bc))
    raise ValueError(region)


@pytest.mark.parametrize("region", ["uniform", "near a = 1", "near b = 0", "near b = a",
                                    "near the full-slip boundary", "corner (1, 1)"])
def test_against_exact_solver(region):
    rng = np.random.default_rng(sum(map(ord, region)))
    a, b = _sample(region, rng)
    err = np.abs(T.df_table(a, b) - _exact(a, b)).max(axis=1)
    k = int(np.argmax(err))
    assert err[k] <= BOUND, f"{region}: {err[k]:.2e} at (a, b) = ({a[k]!r}, {b[k]!r})"


def test_recorded_errors_within_bound():
    info = T.TABLE_INFO
    assert info["errors"]["overall"]["max_abs"] <= BOUND
    assert info["errors"]["overall"]["points"] >= 3000
    for v in info["errors"].values():
        assert v["max_abs"] <= BOUND
    assert set(info["far_errors"]) == {"2000", "5000", "10000", "100000"}


# --------------------------------------------------------------------------- closed forms
def test_stuck_closed_form_exact():
    a = np.array([0.0, 1e-300, 0.3, 0.5, 0.999999, 1.0, 1.0])
    b = np.array([0.0, 0.0, 0.1, 0.5, 0.2, 0.0, 1.0])
    for aa, bb in ((a, b), (b, a)):  # also swapped (b > a)
        v, da, db = T.df_table(aa, bb, derivatives=True)
        np.testing.assert_array_equal(v, np.column_stack([aa, 0 * aa, bb, 0 * aa]))
        np.testing.assert_array_equal(da, np.tile([1.0, 0, 0, 0], (aa.size, 1)))
        np.testing.assert_array_equal(db, np.tile([0, 0, 1.0, 0], (aa.size, 1)))


def test_continuous_at_a_equal_1():
    # values continuous across a = 1 (the derivatives are not: kink, eq. 29)
    b = np.linspace(0.0, 1.0, 41)
    for e in (1e-12, 1e-9):
        below = T.df_table(np.full_like(b, 1.0), b * (1 - e))
        above = T.df_table(np.full_like(b, 1.0 + e), b)
        # the circle's fc = sqrt(1 - 1/a^2) ~ sqrt(2 e) is the largest change
        assert np.abs(above - below).max() <= 2.0 * math.sqrt(2.0 * e)


def test_closed_forms_circle_and_1d():
    a = np.concatenate([1.0 + np.geomspace(1e-5, 1.0, 25), np.geomspace(2.0, A_MAX, 25)])
    v = T.df_table(a, a)
    fs = 1.0 / a
    fc = np.sqrt(1.0 - fs ** 2)
    np.testing.assert_allclose(v, np.column_stack([fs, fc, fs, fc]), rtol=0, atol=2e-7)  # eqs. 22-23
    v = T.df_table(a, 0.0)
    th1 = np.arccos(1.0 - 2.0 / a)
    fs = a / math.pi * (th1 - 0.5 * np.sin(2.0 * th1))
    fc = 4.0 / math.pi * (1.0 - 1.0 / a)
    np.testing.assert_allclose(v, np.column_stack([fs, fc, 0 * a, 0 * a]), rtol=0, atol=2e-7)  # eqs. 28-29
    assert np.all(v[:, 2:] == 0.0)  # f_v = 0 for one-dimensional motion, exactly


# --------------------------------------------------------------------------- derivatives, C1
def _fd_points(rng, n):
    a = np.concatenate([1.0 + 10 ** rng.uniform(-3, 0, n // 4), 10 ** rng.uniform(0.3, 3.0, n // 2),
                        10 ** rng.uniform(3.0, 6.0, n // 4)])
    b = a * rng.uniform(0.0, 1.0, a.size)
    swap = rng.uniform(size=a.size) < 0.3
    return np.where(swap, b, a), np.where(swap, a, b)


def test_derivatives_match_finite_differences():
    rng = np.random.default_rng(11)
    a, b = _fd_points(rng, 800)
    v, da, db = T.df_table(a, b, derivatives=True)
    # step well below the local scales (a - 1 near a = 1; b near b = 0)
    major = np.maximum(a, b)
    h = 1e-7 * np.minimum(major - 1.0, major)[:, None]
    fa = (T.df_table(a + h[:, 0], b) - T.df_table(a - h[:, 0], b)) / (2 * h)
    fb = (T.df_table(a, b + h[:, 0]) - T.df_table(a, b - h[:, 0])) / (2 * h)
    scale = np.abs(np.concatenate([da, db], axis=1)).max(axis=1, keepdims=True)
    for fd, an, name in ((fa, da, "d/da"), (fb, db, "d/db")):
        bad = np.abs(fd - an) > 1e-5 * scale + 1e-9
        k = np.argwhere(bad)
        assert not bad.any(), f"{name} at (a, b) = ({a[k[0, 0]]!r}, {b[k[0, 0]]!r}): {an[k[0, 0]]} vs {fd[k[0, 0]]}"


def _assert_no_jump(evaluate, label, floor_v=1e-13, floor_d=1e-8):
    """Left/right limits at a line: ``evaluate(k)`` at offsets k = -3, -1, 1, 3.

    The change across the line (k = -1 -> 1) must not exceed that over the
    same distance on either side (k = -3 -> -1, 1 -> 3) by more than round-off:
    for a C1 function all three are ~2 eps f'; a jump would not shrink with
    the offset.  Round-off floors (relative to the largest of the four
    functions): 1e-13 for values; 1e-8 for derivatives, whose ``y`` part
    divides node-value differences by the cell width (1e-7 next to the
    full-slip boundary).
    """
    g = [evaluate(k) for k in (-3, -1, 1, 3)]
    for c, name in enumerate(("values", "d/da", "d/db")):
        across = np.abs(g[2][c] - g[1][c])
        sides = np.abs(g[3][c] - g[2][c]) + np.abs(g[1][c] - g[0][c])
        scale = np.abs(g[1][c]).max(axis=-1, keepdims=True) + 1e-300
        tol = sides + (floor_v if c == 0 else floor_d) * scale
        bad = across > tol
        assert not bad.any(), f"{label}: jump in {name}, {across[bad].max():.3g} > {tol[bad].min():.3g}"


def _b_of(a, y):
    bc = T.full_slip_boundary_table(a)
    return np.where(y <= 1.0, y * bc, bc + (y - 1.0) * (a - bc))


def test_c1_across_s_nodes():
    # a on the x-node lines (s = sqrt(a - 1) nodes), fixed y (boundary-fitted lines)
    s = TAB.s[(TAB.s > 0.01) & (TAB.s < TAB.s[-1])]
    y = np.array([0.0, 0.3, 0.9999999, 1.0, 1.0000005, 1.4, 1.999])
    S, Y = np.meshgrid(s, y, indexing="ij")
    S, Y = S.ravel(), Y.ravel()
    h = 1e-6 * np.diff(TAB.s).min()

    def at(k):
        a = 1.0 + (S + k * h) ** 2
        return T.df_table(a, _b_of(a, Y), derivatives=True)

    _assert_no_jump(at, "s nodes")


@pytest.mark.parametrize("a", [1.0005, 1.003, 1.05, 1.7, 3.0, 20.0, 150.0, 999.0])
def test_c1_across_y_nodes_and_boundary(a):
    y = TAB.y[1:-1]  # interior nodes, with the boundary y = 1 (b = b_c)
    b = _b_of(np.full_like(y, a), y)
    assert np.any(b == T.full_slip_boundary_table(a))
    gaps = np.diff(np.concatenate([[0.0], b, [a]]))
    h = 1e-4 * np.minimum(gaps[:-1], gaps[1:])
    _assert_no_jump(lambda k: T.df_table(a, b + k * h, derivatives=True), f"y nodes at a = {a}")


def test_c1_across_diagonal_and_swap():
    a = np.concatenate([1.0 + np.geomspace(1e-3, 1.0, 15), np.geomspace(2.0, A_MAX * 0.999, 15)])
    h = 1e-9 * a
    _assert_no_jump(lambda k: T.df_table(a, a + k * h, derivatives=True), "b = a (table)")
    # a > A: continuous (symmetrized far field); its derivatives are continuous
    # only to ~1e-6 of their size (below 1e-8 absolute), documented
    a = np.geomspace(A_MAX * 1.001, 1e6, 20)
    lo = T.df_table(a, a * (1 - 1e-13), derivatives=True)
    hi = T.df_table(a, a * (1 + 1e-13), derivatives=True)
    assert np.abs(lo[0] - hi[0]).max() <= 1e-12
    for c in (1, 2):
        jump = np.abs(lo[c] - hi[c])
        assert jump.max() <= 1e-8
        assert np.all(jump <= 1e-5 * np.abs(lo[c]).max(axis=1, keepdims=True))


def test_c1_at_a_max():
    b = np.concatenate([[0.0], np.geomspace(1e-3, A_MAX * 0.9999, 60)])
    lo = T.df_table(A_MAX * (1 - 1e-13), b, derivatives=True)
    hi = T.df_table(A_MAX * (1 + 1e-13), b, derivatives=True)
    assert np.abs(lo[0] - hi[0]).max() <= 1e-12  # values: exact continuation
    assert np.abs(lo[2] - hi[2]).max() <= 1e-10  # d/db: exact up to round-off
    assert np.abs(lo[1] - hi[1]).max() <= 1e-8   # d/da: Q(beta) tabulated, ~1e-9


def test_far_field_c1_across_its_outer_join():
    # b = sqrt(a A): the far field switches from the table-based to the outer form
    a = np.geomspace(1.1 * A_MAX, 1e7, 30)
    b = np.sqrt(a * A_MAX)
    h = 1e-9 * b
    _assert_no_jump(lambda k: T.df_table(a, b + k * h, derivatives=True), "b = sqrt(a A)")


# --------------------------------------------------------------------------- API behaviour
def test_swap_rule():
    rng = np.random.default_rng(3)
    a = 10 ** rng.uniform(-1, 4, 300)
    b = a * rng.uniform(0, 1, 300)
    v, da, db = T.df_table(a, b, derivatives=True)
    w, wa, wb = T.df_table(b, a, derivatives=True)
    np.testing.assert_array_equal(w, _swap4(v))
    np.testing.assert_array_equal(wa, _swap4(db))
    np.testing.assert_array_equal(wb, _swap4(da))
    # same convention as the exact solver
    ex = describing_function(0.7, 2.5)
    np.testing.assert_allclose(T.df_table(0.7, 2.5), ex[2:6], atol=BOUND)
    assert df_table_namedtuple(0.7, 2.5).swapped and ex.swapped


def test_broadcast_shapes():
    assert T.df_table(2.0, 0.5).shape == (4,)
    v, da, db = T.df_table(np.ones((3, 1)) * 2.0, [0.1, 0.5, 1.0, 1.9], derivatives=True)
    assert v.shape == da.shape == db.shape == (3, 4, 4)
    assert T.df_table([], []).shape == (0, 4)
    assert T.df_table(np.zeros((2, 0)), 1.0).shape == (2, 0, 4)
    ref = T.df_table(np.array([2.0, 3.0]), np.array([0.5, 0.5]))
    np.testing.assert_array_equal(T.df_table([2.0, 3.0], 0.5), ref)
    # non-contiguous input
    x = np.linspace(1.0, 50.0, 20)[::3]
    np.testing.assert_array_equal(T.df_table(x, x / 3), T.df_table(x.copy(), x.copy() / 3))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -0.1, -1e-300])
@pytest.mark.parametrize("name", ["a", "b"])
def test_bad_input(bad, name):
    args = {"a": 2.0, "b": 0.5}
    args[name] = bad
    with pytest.raises(FrictionInputError, match=f"`{name}` must be") as exc:
        T.df_table(args["a"], args["b"])
    assert repr(float(bad)) in str(exc.value)
    args[name] = [1.0, bad]
    with pytest.raises(FrictionInputError, match=rf"`{name}`.* at index \(1,\)"):
        df_table_namedtuple(args["a"], args["b"])


def test_bad_input_types_and_shapes():
    with pytest.raises(FrictionInputError, match="`a` must be a real number"):
        T.df_table("x", 1.0)
    with pytest.raises(FrictionInputError, match="`b` must be a real number"):
        T.df_table(1.0, None)
    with pytest.raises(FrictionInputError, match="broadcast"):
        T.df_table([1.0, 2.0], [1.0, 2.0, 3.0])
    with pytest.raises(FrictionInputError):
        describing_function(2.0, -1.0, method="table")


def test_namedtuple_and_method_table():
    for b, regime in ((0.5, "stick-slip"), (1.0, "slip")):  # b_c(3) = 0.9032
        d = describing_function(3.0, b, method="table")
        assert isinstance(d, contact.DescribingFunction)
        assert isinstance(d.fs_u, float) and isinstance(d.regime, str) and isinstance(d.swapped, bool)
        assert d.energy == pytest.approx(math.pi * (3.0 * d.fc_u + b * d.fc_v), rel=1e-15)
        ex = describing_function(3.0, b)
        assert d.regime == ex.regime == regime
        assert abs(d.energy - ex.energy) <= 2 * math.pi * 3.0 * BOUND
    a = np.array([0.5, 0.9, 1.5, 1.5, 2500.0, 2500.0, 0.4])
    b = np.array([0.2, 0.9, 0.3, 1.2, 5.0, 600.0, 3.0])
    nt = df_table_namedtuple(a, b)
    assert list(nt.regime) == ["stuck", "stuck", "stick-slip", "slip", "stick-slip", "slip", "stick-slip"]
    np.testing.assert_array_equal(nt.swapped, b > a)
    np.testing.assert_array_equal(nt.a, a)
    np.testing.assert_allclose(nt.energy, math.pi * (a * nt.fc_u + b * nt.fc_v), rtol=1e-15)


@pytest.mark.parametrize("a", [1.0001, 1.5, 4.0, 37.0, 300.0, 1000.0])
def test_full_slip_boundary_table(a):
    # tabulated b_c(a) against the exact boundary (Figure 5): cubic Hermite in
    # s = sqrt(a - 1) between nodes where it is exact, ~2e-7 (documented)
    assert T.full_slip_boundary_table(a) == pytest.approx(full_slip_boundary(a), abs=3e-7)
    node = TAB.a[np.argmin(np.abs(TAB.a - a))]
    assert T.full_slip_boundary_table(node) == pytest.approx(full_slip_boundary(node), abs=1e-9)


def test_full_slip_boundary_table_far_and_stuck():
    # beyond A: sqrt(a) (c0 + c1 rho + c2 rho^2) fitted to exact values; b_c -> 0.47658 sqrt(a)
    for a, ref in ((2000.0, 21.31527889257079), (5000.0, 33.7002679475603)):  # exact, tol 1e-12
        assert T.full_slip_boundary_table(a) == pytest.approx(ref, rel=1e-6)
    assert math.isnan(T.full_slip_boundary_table(0.5))
    assert T.full_slip_boundary_table(1e12) / 1e6 == pytest.approx(0.476578, rel=1e-4)


# --------------------------------------------------------------------------- large a
@pytest.mark.parametrize("a", [2000.0, 5000.0])
def test_large_a_against_exact(a):
    bc = full_slip_boundary(a)
    b = np.array([0.0, 0.3 * bc, 0.99 * bc, 1.01 * bc, 0.02 * a, 0.1 * a, 0.5 * a, a])
    err = np.abs(T.df_table(np.full_like(b, a), b) - _exact(np.full_like(b, a), b)).max()
    far = T.TABLE_INFO["far_errors"]
    documented = max(v["max_abs"] for v in far.values())
    assert err <= max(3 * documented, 1e-5)


def test_large_a_tends_to_rigid_coulomb():
    lam = np.array([0.0, 1e-3, 0.05, 0.3, 0.7, 1.0])
    fcu, fcv = rigid_coulomb_df(lam)
    rc = np.column_stack([0 * lam, fcu, 0 * lam, fcv])
    prev = None
    for a in (1e5, 1e7, 1e9):
        d = np.abs(T.df_table(a, a * lam) - rc).max()
        # fs_u ~ (16 / 3 pi) a^(-1/2) for b = 0 (eq. 28); 1e-6 of slack (the
        # rigid-Coulomb limit itself is exact to round-off, contact.closed_forms)
        assert d <= 2.0 / math.sqrt(a) + 1e-6
        if prev is not None:
            assert d < prev
        prev = d
    v = T.df_table(1e9, 0.0)
    assert v[0] * math.sqrt(1e9) == pytest.approx(16.0 / (3.0 * math.pi), rel=1e-3)


# --------------------------------------------------------------------------- generator, invariants
def _load_script():
    path = Path(__file__).resolve().parents[2] / "scripts" / "make_df_table.py"
    spec = importlib.util.spec_from_file_location("make_df_table", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_grid_is_the_documented_one():
    gen = _load_script()
    x, dx, a, d1, d2, jb = gen.make_grid(gen.GRID)
    nx = gen.GRID["nx"]
    np.testing.assert_array_equal(TAB.dist_stick, d1)
    np.testing.assert_array_equal(TAB.dist_slip, d2)
    np.testing.assert_allclose(TAB.s, gen.GRID["s0"] * np.sinh(x[: nx + 1]), rtol=1e-15, atol=0)
    assert TAB.jb == jb and TAB.a_max == gen.GRID["a_max"] == 1000.0
    assert T.TABLE_INFO["grid"]["nodes"] == TAB.node.shape[0] * TAB.node.shape[1]
    assert Path(T.__file__).with_name("data").joinpath("df_table.npz").stat().st_size < 5e6


@settings(deadline=None, max_examples=60)
@given(a=st.floats(0.0, 3000.0), b=st.floats(0.0, 3000.0))
def test_invariants(a, b):
    v, da, db = T.df_table(a, b, derivatives=True)
    w = T.df_table(b, a)
    assert np.array_equal(w, _swap4(v)) if a != b else np.allclose(w, _swap4(v), rtol=0, atol=1e-14)
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(da)) and np.all(np.isfinite(db))
    # dissipation is non-negative; the Fourier coefficients of a unit force are <= 4/pi
    assert math.pi * (a * v[1] + b * v[3]) >= -1e-9 * max(a, b, 1.0)
    if max(a, b) > 1.0:
        assert np.all(np.abs(v) <= 4.0 / math.pi + 1e-6)


# --------------------------------------------------------------------------- kernel arrays
def test_kernel_arrays_named_fields():
    """The kernels' table arrays are a NamedTuple; the kernel entries give df_table's values exactly."""
    from contact import _table_kernels as TK
    ka = TAB.kernel_arrays
    assert isinstance(ka, T.TableArrays) and ka._fields == (
        "node", "bcq", "xg", "xlut", "dist", "lut", "par", "qb", "qv", "far")
    assert TAB.arrays() is ka
    a = np.array([0.5, 2.0, 3.0, 5e3])
    b = np.array([0.2, 1.0, 4.0, 10.0])
    v, va, vb = (np.empty((4, 4)) for _ in range(3))
    TK.eval_derivs(a, b, *ka, v, va, vb)
    ref = T.df_table(a, b, derivatives=True)
    for got, want in zip((v, va, vb), ref):
        np.testing.assert_array_equal(got, want)
    w = np.empty((4, 4))
    TK.eval_values(a, b, *ka, w)
    np.testing.assert_array_equal(w, ref[0])
    bc = np.empty(4)
    TK.eval_bcrit(a, ka.bcq, ka.xg, ka.xlut, ka.par, bc)
    np.testing.assert_array_equal(bc[1:], T.full_slip_boundary_table(a[1:]))
    assert bc[0] == -1.0
