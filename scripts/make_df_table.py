"""Generate the describing-function table ``contact/data/df_table.npz``.

Deterministic: a fixed grid (``GRID`` below, documented in
:mod:`contact.table`), node values from the exact solver
(:func:`contact.describing_function`, ~1e-10), node derivatives from cubic
splines of the node values, and a validation sample with a fixed seed whose
measured errors are stored in the table (``TABLE_INFO["errors"]``).  The
output bytes depend only on the grid, the solver and the library versions
(no dates; the zip entries carry a fixed timestamp).

    PYTHONPATH=. python scripts/make_df_table.py [--processes 2] [--out PATH]

Runtime on the reference machine (2 cores, 2 GHz): 40-80 s with two
processes, depending on the load (20 000 nodes at ~1 ms, b_c at the 154
``s`` nodes and at a = 1e4, 1e5, and the validation sample of 3 100 points
plus 36 at a = 2000 .. 1e5); progress goes to stderr.  ``--processes 1``
gives the same bytes.

Grid (``GRID`` below)
---------------------
``s = sqrt(a - 1)``: ``s_i = s0 sinh(i dx)``, ``i = 0..NX``, from ``a = 1``
to ``a = A = 1000`` (plus ``x_extra`` nodes beyond ``A``, used only so that
the splines in ``s`` have no end effect at ``A``).
``y``: stick-slip side ``y = b / b_c(a) in [0, 1]``, full-slip side ``y = 1 +
(b - b_c)/(a - b_c) in [1, 2]``; on each side the distance ``d`` to the
boundary ``y = 1`` takes the values ``0, d_min, d_min (1 + r), ...``
(geometric, ratio ``r``) until the step reaches ``h_max``, then uniform steps
``<= h_max`` to ``d = 1``.
``b_c(a)``: :func:`contact.full_slip_boundary` (``tol=1e-12``); for ``a - 1 <
SMALL_E`` by bisection on the existence of a full-slip orbit with ``c >= 0``
(see the note at ``SMALL_E``).
Node values: the exact solver; on ``y = 1`` the full-slip orbit at ``b_c``
itself (the solver's regime detection is ill-conditioned there); on ``a = 1``
the stuck closed form.
Node derivatives: cubic splines of the node values in ``b`` along each line
``a = a_i`` (stick-slip side not-a-knot; full-slip side clamped to the
stick-slip side's slope at ``b_c``) and in ``s`` along each line ``y = y_j``
(clamped to zero slope at ``s = 0`` on the stick-slip side, where the
functions are even in ``s``).
Large ``a``: ``Q(beta)`` from the table's values and derivatives on ``a = A``
(blended into its outer form ``(0, 0, 1/A, 0)`` for ``beta`` from 3 to 10),
``b_c = sqrt(a) (c0 + c1 rho + c2 rho^2)`` through ``b_c(A)`` and the exact
``b_c`` at ``a = 1e4, 1e5``.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import math
import multiprocessing as mp
import os
import platform
import sys
import time
import zipfile

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import contact  # noqa: E402
from contact import _ellipse_kernels  # noqa: E402
from contact import _ellipse_orbit_kernels  # noqa: E402
from contact import table as _table  # noqa: E402
from contact._table_kernels import RC_FLOOR  # noqa: E402
from contact.closed_forms import rigid_coulomb_kernel  # noqa: E402

GRID = {
    "a_max": 1000.0,
    "s0": 0.02,
    "nx": 150,
    # extra x nodes beyond A, only so that the x-splines have no end effect at A
    "x_extra": 3,
    "stick": {"d_min": 1e-7, "ratio": 1.4, "h_max": 0.03},
    "slip": {"d_min": 1e-6, "ratio": 1.4, "h_max": 0.03},
    # exact b_c at these a (beyond A) fix b_c(a) = sqrt(a) (c0 + c1 rho + c2 rho^2)
    "bc_far_a": [1.0e4, 1.0e5],
    # far field: Q(beta) from the table for beta <= 3, the outer form for beta >= 10
    "q_blend_beta": [3.0, 10.0],
    "q_sub": 4,
}
VALIDATION_SEED = 20240611
_OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "contact", "data", "df_table.npz")


# ------------------------------------------------------------------ grid
def boundary_distances(d_min: float, ratio: float, h_max: float) -> np.ndarray:
    """Distances ``0, d_min, ...`` to the boundary: geometric, then uniform to 1."""
    d = [0.0, d_min]
    step = d_min
    while True:
        step *= ratio
        if step >= h_max or d[-1] + step >= 1.0:
            break
        d.append(d[-1] + step)
    rest = 1.0 - d[-1]
    n = int(math.ceil(rest / h_max - 1e-9))
    d.extend(d[-1] + rest * np.arange(1, n + 1) / n)
    d[-1] = 1.0
    return np.array(d)


def make_grid(grid: dict):
    """x nodes, a nodes (including the extra ones), boundary distances and the index jb of y = 1."""
    A = grid["a_max"]
    s0 = grid["s0"]
    nx = grid["nx"]
    xmax = math.asinh(math.sqrt(A - 1.0) / s0)
    dx = xmax / nx
    x = dx * np.arange(nx + 1 + grid["x_extra"])
    a = 1.0 + (s0 * np.sinh(x)) ** 2
    a[0] = 1.0
    a[nx] = A
    d1 = boundary_distances(**grid["stick"])
    d2 = boundary_distances(**grid["slip"])
    jb = len(d1) - 1
    return x, dx, a, d1, d2, jb


def node_bs(a: float, bc: float, d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Minor semi-axes of the nodes on the line ``a``: ``b_c (1 - d)``, then ``b_c + d (a - b_c)``."""
    b = np.concatenate([bc * (1.0 - d1[::-1]), bc + d2[1:] * (a - bc)])
    b[len(d1) - 1] = bc
    b[-1] = a
    return b


# ------------------------------------------------------------------ workers
# Near a = 1 the exact solver has a dead band just above b_c: for a - 1 below
# about 2e-5 the Newton iteration of the full-slip orbit does not converge for
# b_c < b < b_c + ~2e-9, describing_function raises there, and
# full_slip_boundary returns the top of that band instead of b_c (its b_c is
# ~2e-9 too large; the functions rise like sqrt(b - b_c) on the full-slip
# side, so that is worth up to 5e-5).  The generator therefore uses a bracketing
# solver for the full-slip orbit (below) where Newton fails, and finds b_c for
# a - 1 < SMALL_E by bisection on the existence of a full-slip orbit with c >= 0.
SMALL_E = 1e-4


def _slip_residual_fn(a, b, h, buf):
    def R(p):
        fx, fy = math.cos(p), math.sin(p)
        _ellipse_kernels.ell_slip(a, b, 0.0, fx, fy, math.pi, h, False, buf)
        # angle from -f(0) to f(pi), as in contact._ellipse_orbit_kernels.full_slip_orbit
        return math.atan2(-fx * buf[2] + fy * buf[1], -fx * buf[1] - fy * buf[2])
    return R


def full_slip_orbit(a: float, b: float):
    """Full-slip periodic orbit ``out`` (see ``contact._ellipse_kernels.ell_slip``) or None.

    Newton's method of :mod:`contact.ellipse` first; where it fails, the
    stable fixed point of the half-cycle map of the slip angle by Brent's
    method on a bracketing scan.  None if no orbit with ``c >= 0`` exists.
    """
    out = np.empty(11)
    _, _, res = _ellipse_orbit_kernels.full_slip_orbit(a, b, out)
    if abs(res) < 1e-10 and out[8] > -1e-9:
        return out
    h = _ellipse_orbit_kernels.hmax(a)
    buf = np.empty(10)
    R = _slip_residual_fn(a, b, h, buf)
    ps = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 361)
    rs = [R(p) for p in ps]
    for k in range(len(ps) - 1):
        if rs[k] > 0.0 >= rs[k + 1] and rs[k] - rs[k + 1] < 1.0:
            p = brentq(R, ps[k], ps[k + 1], xtol=1e-15, rtol=1e-15, maxiter=200)
            if abs(R(p)) < 1e-10 and buf[8] > -1e-9:
                return buf.copy()
            return None
    return None


def _df_of_orbit(out):
    # full-cycle integrals are twice the half-cycle ones (as contact.ellipse._df_from)
    return (2.0 * out[3] / math.pi, -2.0 * out[4] / math.pi, 2.0 * out[5] / math.pi, 2.0 * out[6] / math.pi)


def _bcrit(a: float) -> float:
    bc = contact.full_slip_boundary(a, tol=1e-12)
    if a - 1.0 >= SMALL_E:
        return bc

    def g(b):
        out = full_slip_orbit(a, b)
        return -1.0 if out is None else out[8]

    lo, hi = bc - 1e-9, bc + 1e-9
    while g(hi) <= 0.0:
        hi += 1e-9
    while g(lo) > 0.0:
        lo -= 1e-9
    return float(brentq(g, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200))


def _node(task):
    """(i, j, a, b, kind) -> (i, j, values[4], regime, seconds)."""
    i, j, a, b, kind = task
    t0 = time.perf_counter()
    if kind == "boundary":
        out = full_slip_orbit(a, b)
        if out is None:
            # degenerate exactly at b_c: the stick-slip limit (stick phases of zero length)
            d = contact.describing_function(a, b * (1.0 - 1e-13))
            vals, regime = (d.fs_u, d.fc_u, d.fs_v, d.fc_v), ("boundary" if d.regime == "stick-slip" else
                                                                "boundary-failed")
        else:
            vals, regime = _df_of_orbit(out), "boundary"
    else:
        try:
            d = contact.describing_function(a, b)
            vals, regime = (d.fs_u, d.fc_u, d.fs_v, d.fc_v), d.regime
        except RuntimeError:
            out = full_slip_orbit(a, b)  # the dead band above b_c near a = 1
            vals, regime = (_df_of_orbit(out), "slip") if out is not None else ((math.nan,) * 4, "failed")
    return i, j, vals, regime, time.perf_counter() - t0


def _exact(ab):
    a, b = ab
    try:
        d = contact.describing_function(a, b)
        return (d.fs_u, d.fc_u, d.fs_v, d.fc_v)
    except RuntimeError:
        return (math.nan,) * 4


def _pmap(pool, fn, items, label, chunksize=4, quiet=False):
    out = []
    n = len(items)
    t0 = time.perf_counter()
    step = max(1, n // 20)
    it = pool.imap(fn, items, chunksize=chunksize) if pool is not None else map(fn, items)
    for k, r in enumerate(it, 1):
        out.append(r)
        if not quiet and (k % step == 0 or k == n):
            el = time.perf_counter() - t0
            print(f"  {label}: {k}/{n} ({el:.0f} s)", file=sys.stderr, flush=True)
    return out


# ------------------------------------------------------------------ splines
def _spline_deriv(t, f, bc_type="not-a-knot"):
    return CubicSpline(t, f, axis=0, bc_type=bc_type)(t, 1)


def build_node_data(sn, a, bcs, d1, d2, jb, F):
    """Node record (NX+1, NY, 16) from node values F (NX+1, NY, 4); sn = sqrt(a - 1)."""
    nx1, ny = F.shape[:2]
    E = np.zeros_like(F)
    for i in range(nx1):
        if i == 0:
            E[0, : jb + 1] = (0.0, 0.0, 1.0, 0.0)  # stuck at a = 1: df/db
            E[0, jb + 1:] = 0.0  # df/dy = 0 (the full-slip side has zero width)
            continue
        bi, ai = bcs[i], a[i]
        bn = node_bs(ai, bi, d1, d2)
        D1 = _spline_deriv(bn[: jb + 1], F[i, : jb + 1])
        D2 = _spline_deriv(bn[jb:], F[i, jb:], bc_type=((1, D1[-1]), "not-a-knot"))
        E[i, : jb + 1] = D1
        E[i, jb + 1:] = D2[1:] * (ai - bi)  # df/dy on the full-slip side
    Fx = np.empty_like(F)
    Ex = np.empty_like(F)
    zero = np.zeros(4)
    for j in range(ny):
        bct = ((1, zero), "not-a-knot") if j <= jb else "not-a-knot"
        Fx[:, j] = _spline_deriv(sn, F[:, j], bc_type=bct)
        Ex[:, j] = _spline_deriv(sn, E[:, j], bc_type=bct)
    return np.ascontiguousarray(np.concatenate([F, Fx, E, Ex], axis=2))


def one_minus_bc_data(sn, bcs):
    """``q = 1 - b_c`` and ``dq/ds`` at the nodes (q = s^2 (1 + O(s^2)): zero slope at s = 0)."""
    q = 1.0 - bcs
    q[0] = 0.0
    qs = _spline_deriv(sn, q, bc_type=((1, 0.0), "not-a-knot"))
    return np.column_stack([q, qs])


# ------------------------------------------------------------------ far field
def far_data(tab_partial, A, d1, d2, bcA, bc_far):
    """Q(beta) nodes/derivatives, outer-join coefficients, b_c fit for a > A."""
    sA = math.sqrt(A)
    bn = node_bs(A, bcA, d1, d2)
    # Q is only C0 across the y nodes (it involves the table's first derivatives):
    # sample it at the nodes and at Q_SUB - 1 points inside each cell
    sub = np.arange(GRID["q_sub"]) / GRID["q_sub"]
    bA = np.concatenate([(bn[:-1, None] + sub[None, :] * np.diff(bn)[:, None]).ravel(), bn[-1:]])
    bet = bA / sA
    v, da, db = _table.df_table(np.full_like(bA, A), bA, derivatives=True, table=tab_partial)
    lam = np.maximum(bA / A, RC_FLOOR)
    rc = rc_eval(lam)
    # Delta'_A = d/drho Delta along fixed beta at rho = 1
    dprime = -2.0 * A * da - bA[:, None] * db
    dprime[:, 1] -= lam * rc[:, 2]
    dprime[:, 3] -= lam * rc[:, 3]
    delta = v.copy()
    delta[:, 1] -= rc[:, 0]
    delta[:, 3] -= rc[:, 1]
    # Q = Delta'_A - Delta_A; it is a small difference of large terms (-2 A T_a - b T_b)
    # where beta is large, so blend it there into the outer form Q = (0, 0, 1/A, 0)
    # (exact up to O(1/A^2)); w = 1 for beta <= beta_1, 0 for beta >= beta_2
    q_out = np.array([0.0, 0.0, 1.0 / A, 0.0])
    b1, b2 = GRID["q_blend_beta"]
    tw = np.clip((np.log(np.maximum(bet, 1e-300)) - math.log(b1)) / math.log(b2 / b1), 0.0, 1.0)
    w = 1.0 - tw * tw * (3.0 - 2.0 * tw)
    Q = w[:, None] * (dprime - delta) + (1.0 - w[:, None]) * q_out
    Qb = _spline_deriv(bet, Q)
    qv = np.column_stack([Q, Qb])
    # joins at beta* = sqrt(A) (the circle b = a = A)
    q0 = Q[-1] - q_out
    q1 = Qb[-1]
    om = np.array([1.0 / (sA * bet[-1]), 0.0, 1.0 / A, 0.0])
    omb = np.array([-1.0 / (sA * bet[-1] ** 2), 0.0, 0.0, 0.0])
    rc1 = rc_eval(np.array([1.0]))[0]
    dA = v[-1] - np.array([0.0, rc1[0], 0.0, rc1[1]])
    dAb = sA * (db[-1] - np.array([0.0, rc1[2], 0.0, rc1[3]]) / A)
    far = np.concatenate([q_out, q0, q1, dA - om, dAb - omb])
    # b_c for a > A
    rows = [(1.0, bcA / sA)] + [(math.sqrt(A / af), bf / math.sqrt(af)) for af, bf in bc_far]
    M = np.array([[1.0, r, r * r] for r, _ in rows])
    c = np.linalg.solve(M, np.array([g for _, g in rows]))
    return bet, qv, far, c


def rc_eval(lam):
    out = np.empty((lam.size, 4))
    buf = np.empty(4)
    for k, lv in enumerate(np.asarray(lam, float).ravel()):
        rigid_coulomb_kernel(float(lv), buf)
        out[k] = buf
    return out


# ------------------------------------------------------------------ validation
def validation_points(rng, A, bc_of):
    """Named (a, b) samples, 0 <= b <= a <= A, fixed seed."""
    pts = {}

    def ab_near_bc(a, rel):
        bc = np.array([bc_of(x) for x in a])
        return np.column_stack([a, np.minimum(a, bc * (1.0 + rel))])

    n = 1000
    a = np.maximum(10 ** rng.uniform(0.0, math.log10(A), n), 1.0 + 1e-9)
    pts["uniform (log a, b/a)"] = np.column_stack([a, a * rng.uniform(0, 1, n)])
    a = 1.0 + 10 ** rng.uniform(-6, -1, 400)
    pts["near a = 1 (a - 1 in 1e-6..0.1)"] = np.column_stack([a, a * rng.uniform(0, 1, 400)])
    a = np.maximum(10 ** rng.uniform(0.0, math.log10(A), 200), 1.0 + 1e-6)
    pts["near b = 0 (b/a < 1e-3)"] = np.column_stack([a, a * 10 ** rng.uniform(-8, -3, 200)])
    pts["near b = a (1 - b/a < 1e-3)"] = np.column_stack([a, a * (1 - 10 ** rng.uniform(-8, -3, 200))])
    a = 1.0 + 10 ** rng.uniform(-4, math.log10(A - 1.0), 600)
    pts["near the full-slip boundary (|b/b_c - 1| in 1e-6..0.1)"] = ab_near_bc(
        a, 10 ** rng.uniform(-6, -1, 600) * rng.choice([-1.0, 1.0], 600))
    a = 1.0 + 10 ** rng.uniform(-6, -2, 400)
    pts["corner (a - 1 < 0.01, |b/b_c - 1| in 3e-8..0.1)"] = ab_near_bc(
        a, 10 ** rng.uniform(-7.5, -1, 400) * rng.choice([-1.0, 1.0], 400))
    a = 10 ** rng.uniform(2, math.log10(A), 300)
    pts["100 < a <= 1000"] = np.column_stack([a, a * rng.uniform(0, 1, 300)])
    return pts


def far_points(rng):
    pts = []
    for a in (2000.0, 5000.0, 1.0e4, 1.0e5):
        lam = np.concatenate([[0.0], 10 ** rng.uniform(-3.5, 0, 7), [1.0]])
        pts += [(a, a * l) for l in lam]
    return np.array(pts)


# ------------------------------------------------------------------ output
def write_npz(path, arrays: dict):
    """np.savez_compressed with fixed zip timestamps (byte-reproducible)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(arrays):
            b = io.BytesIO()
            np.lib.format.write_array(b, np.asanyarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(name + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, b.getvalue())
    data = buf.getvalue()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "wb") as fh:
        fh.write(data)
    return hashlib.sha256(data).hexdigest(), len(data)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--processes", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--out", default=_OUT)
    p.add_argument("--nx", type=int, default=GRID["nx"], help="override the x cells (experiments)")
    p.add_argument("--no-validation", action="store_true", help="skip the validation sample (experiments)")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    grid = json.loads(json.dumps(GRID))
    grid["nx"] = args.nx
    t_start = time.perf_counter()
    x, dx, a, d1, d2, jb = make_grid(grid)
    A = grid["a_max"]
    nx1, ny = a.size, d1.size + d2.size - 1
    log = (lambda *m: None) if args.quiet else (lambda *m: print(*m, file=sys.stderr, flush=True))
    log(f"grid: {grid['nx'] + 1} (+{grid['x_extra']} beyond A) s nodes (s0={grid['s0']}, dx={dx:.5f}), "
        f"{ny} y nodes (boundary index {jb})")
    ctx = mp.get_context("fork") if hasattr(os, "fork") else mp.get_context()
    pool = ctx.Pool(args.processes) if args.processes > 1 else None
    try:
        # warm-up the JIT in the workers
        contact.describing_function(2.0, 0.5)
        t0 = time.perf_counter()
        bcs = np.empty(nx1)
        bcs[0] = 1.0
        bcs[1:] = _pmap(pool, _bcrit, list(a[1:]), "b_c(a)", chunksize=2, quiet=args.quiet)
        t_bc = time.perf_counter() - t0
        tasks = []
        for i in range(1, nx1):
            bn = node_bs(a[i], bcs[i], d1, d2)
            for j in range(ny):
                kind = "boundary" if j == jb else "exact"
                tasks.append((i, j, float(a[i]), float(bn[j]), kind))
        t0 = time.perf_counter()
        res = _pmap(pool, _node, tasks, "nodes", chunksize=8, quiet=args.quiet)
        t_nodes = time.perf_counter() - t0
        F = np.empty((nx1, ny, 4))
        F[0, : jb + 1] = np.column_stack([np.ones(jb + 1), np.zeros(jb + 1), 1.0 - d1[::-1], np.zeros(jb + 1)])
        F[0, jb + 1:] = (1.0, 0.0, 1.0, 0.0)
        problems = []
        slowest = (0.0, None)
        for i, j, vals, regime, sec in res:
            F[i, j] = vals
            expected = "stick-slip" if j < jb else ("slip" if j > jb else "boundary")
            if regime != expected or not all(math.isfinite(v) and abs(v) <= 4 / math.pi + 1e-9 for v in vals):
                problems.append((i, j, float(a[i]), float(node_bs(a[i], bcs[i], d1, d2)[j]), regime, vals))
            if sec > slowest[0]:
                slowest = (sec, (float(a[i]), float(node_bs(a[i], bcs[i], d1, d2)[j])))
        log(f"slowest node: {slowest[0] * 1e3:.0f} ms at (a, b) = {slowest[1]}")
        if problems:
            for pr in problems[:20]:
                log("  node problem:", pr)
            raise RuntimeError(f"{len(problems)} node(s) with an unexpected regime or value")
        nk = grid["nx"] + 1  # drop the extra nodes beyond A once the splines are built
        sn = grid["s0"] * np.sinh(x)
        node = np.ascontiguousarray(build_node_data(sn, a, bcs, d1, d2, jb, F)[:nk])
        qbc = np.ascontiguousarray(one_minus_bc_data(sn, bcs)[:nk])
        sn = np.ascontiguousarray(sn[:nk])
        sn[-1] = math.sqrt(A - 1.0)
        t0 = time.perf_counter()
        bc_far = [(af, float(v)) for af, v in zip(grid["bc_far_a"],
                                                  _pmap(pool, _bcrit, list(grid["bc_far_a"]), "b_c far",
                                                        chunksize=1, quiet=args.quiet))]
        t_far = time.perf_counter() - t0
        par = np.array([grid["s0"], dx, grid["nx"], A, jb, 0.0, 0.0, 0.0])
        tab0 = _table.DFTable(node=node, s=sn, one_minus_bc=qbc, dist_stick=d1, dist_slip=d2, par=par,
                              q_beta=np.array([0.0, 1.0]), q=np.zeros((2, 8)), far=np.zeros(20))
        bet, qv, far, cfar = far_data(tab0, A, d1, d2, bcs[grid["nx"]], bc_far)
        par[5:8] = cfar
        info = {
            "description": "C1 describing-function table of contact.table (Yang & Menq 1998, eq. 15)",
            "grid": {
                "x": f"sqrt(a - 1) = s0 sinh(x), x = i dx, i = 0..{grid['nx']} (a = 1 .. {A:g})",
                "y": "y = b/b_c(a) (stick-slip, 0..1); y = 1 + (b - b_c)/(a - b_c) (full slip, 1..2)",
                "s0": grid["s0"], "nx": grid["nx"], "dx": dx, "ny": int(ny), "jb": int(jb),
                "stick_side": grid["stick"], "slip_side": grid["slip"], "a_max": A,
                "nodes": int((grid["nx"] + 1) * ny), "x_extra": grid["x_extra"], "small_e": SMALL_E,
                "q_blend_beta": GRID["q_blend_beta"],
                "bc_far": {"form": "b_c = sqrt(a) (c0 + c1 rho + c2 rho^2), rho = sqrt(A/a)",
                           "c": [float(c) for c in cfar], "exact_at": bc_far},
            },
            "interpolation": "bicubic Hermite in (s = sqrt(a - 1), y); node derivatives from cubic "
                             "splines of the node values; y-slopes of the stick-slip lines stored as df/db; "
                             "a > A: rigid Coulomb + sqrt(A/a) Delta_A(beta) + (A/a - sqrt(A/a)) Q(beta)",
            "libraries": {"frictionfmu": _version(), "numpy": np.__version__,
                          "scipy": __import__("scipy").__version__,
                          "numba": __import__("numba").__version__,
                          "python": platform.python_version()},
            "validation_seed": VALIDATION_SEED,
            "notes": [
                "exact solver: within ~1e-9 of b_c it may return a spurious stick-slip orbit "
                "(fs_u ~ 2a, seen for a >= 10) or raise; nodes on b_c use the full-slip orbit at b_c",
                "exact solver: for a - 1 < ~2e-5, describing_function raises for b_c < b < b_c + ~2e-9 "
                "and full_slip_boundary returns b_c ~2e-9 too large; the generator uses a bracketing "
                "full-slip solver and bisection for b_c there (a - 1 < SMALL_E)",
                "validation points where the exact solver raises are skipped (solver_failures)",
            ],
        }
        tab = _table.DFTable(node=node, s=sn, one_minus_bc=qbc, dist_stick=d1, dist_slip=d2, par=par,
                             q_beta=bet, q=qv, far=far, info=info)
        timing = {"bcrit_s": t_bc, "nodes_s": t_nodes, "far_bcrit_s": t_far}
        if not args.no_validation:
            t0 = time.perf_counter()
            info["errors"], info["far_errors"] = validate(tab, pool, A, args.quiet)
            timing["validation_s"] = time.perf_counter() - t0
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    arrays = {"format_version": np.array(_table.FORMAT_VERSION), "node": node, "s": sn, "one_minus_bc": qbc,
              "dist_stick": d1, "dist_slip": d2,
              "par": par, "q_beta": bet, "q": qv, "far": far, "info_json": np.array(json.dumps(info, sort_keys=True))}
    digest, size = write_npz(args.out, arrays)
    total = time.perf_counter() - t_start
    log(f"wrote {args.out}: {size / 1e6:.2f} MB, sha256 {digest[:16]}..., "
        f"{(grid['nx'] + 1) * ny} nodes; time {total:.0f} s (" + ", ".join(f"{k} {v:.0f}" for k, v in timing.items()) + ")")
    if "errors" in info:
        for k, v in info["errors"].items():
            log(f"  max error {k}: {v['max_abs']:.2e} at (a, b) = ({v['at'][0]:.6g}, {v['at'][1]:.6g})  [{v['points']} pts]")
        for k, v in info["far_errors"].items():
            log(f"  a = {k}: max error {v['max_abs']:.2e} (rigid Coulomb alone {v['rigid_coulomb_only']:.2e})")
    return 0


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("frictionfmu")
    except Exception:  # not installed (PYTHONPATH run)
        return "0.1.0 (source tree)"


def validate(tab, pool, A, quiet):
    rng = np.random.default_rng(VALIDATION_SEED)
    pts = validation_points(rng, A, lambda x: float(_table.full_slip_boundary_table(x, table=tab)))
    names = list(pts)
    allp = np.concatenate([pts[k] for k in names])
    ex = np.array(_pmap(pool, _exact, [tuple(map(float, r)) for r in allp], "validation", quiet=quiet))
    tv = _table.df_table(allp[:, 0], allp[:, 1], table=tab)
    err = np.abs(tv - ex).max(axis=1)
    errors = {}
    k0 = 0
    tot_max, tot_at = -1.0, None
    for k in names:
        n = len(pts[k])
        e = err[k0:k0 + n]
        ok = np.isfinite(e)
        m = int(np.nanargmax(np.where(ok, e, -1)))
        errors[k] = {"points": int(ok.sum()), "max_abs": float(e[m]), "at": [float(v) for v in allp[k0 + m]],
                     "rms": float(np.sqrt(np.mean(e[ok] ** 2))), "solver_failures": int((~ok).sum())}
        if e[m] > tot_max:
            tot_max, tot_at = float(e[m]), errors[k]["at"]
        k0 += n
    errors["overall"] = {"points": int(np.isfinite(err).sum()), "max_abs": tot_max, "at": tot_at,
                         "rms": float(np.sqrt(np.nanmean(err ** 2))), "solver_failures": int((~np.isfinite(err)).sum())}
    fp = far_points(rng)
    exf = np.array(_pmap(pool, _exact, [tuple(map(float, r)) for r in fp], "validation a > 1000", chunksize=1,
                         quiet=quiet))
    tf = _table.df_table(fp[:, 0], fp[:, 1], table=tab)
    lam = fp[:, 1] / fp[:, 0]
    rcu, rcv = contact.rigid_coulomb_df(lam)
    rc = np.column_stack([0 * rcu, rcu, 0 * rcu, rcv])
    far = {}
    for av in np.unique(fp[:, 0]):
        m = fp[:, 0] == av
        e = np.abs(tf[m] - exf[m]).max(axis=1)
        er = np.abs(rc[m] - exf[m]).max(axis=1)
        far[f"{av:g}"] = {"points": int(m.sum()), "max_abs": float(np.nanmax(e)),
                          "at_b": float(fp[m][np.nanargmax(e), 1]), "rigid_coulomb_only": float(np.nanmax(er))}
    return errors, far


if __name__ == "__main__":
    raise SystemExit(main())
