"""Newton's method and pseudo-arclength continuation for ``R(y, lam) = 0``.

Generic machinery (used by :mod:`oscillator.harmonic_balance`, tested on a
Duffing oscillator): ``R: R^{n+1} -> R^n`` with ``x = (y, lam)``, given by a
callable ``ev(x) -> (R, J)`` with ``J = dR/dx`` of shape ``(n, n + 1)``.

Predictor-corrector along the branch ``x(s)``:

* tangent ``t``: the unit null vector of ``J`` (in the scaled coordinates
  ``x / sigma``), oriented by the previous tangent;
* predictor ``x + ds t``;
* corrector: Newton's method on ``R = 0`` plus one scalar constraint.  Where
  the branch is a graph over ``lam`` (``t_lam`` not small) and the next
  requested ``lam`` is within the allowed step, the constraint is
  ``lam = lam_next`` (so the requested grid is hit exactly).  Otherwise it is
  the pseudo-arclength condition ``t . (x - x_pred) = 0`` (Keller), which stays
  regular through turning points (folds), where ``dlam / ds = 0``.
* Grid values passed by an arclength step (in either direction, so every
  solution on a folded part is found) are solved at fixed ``lam`` from the
  interpolated guess.
* Step control: grow after easy corrections, halve and retry after a failed
  one or a jump (corrector distance > 0.5 step, or tangent turning by more
  than ``max_turn``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np

from . import _kernels

_DUMMY = np.zeros(1)

__all__ = ["NewtonResult", "newton", "tangent", "BranchPoint", "Branch", "trace_branch"]


@dataclass
class NewtonResult:
    """Result of :func:`newton`.

    Attributes
    ----------
    x : ndarray, shape (n + 1,)
    R : ndarray, shape (n,)
        Residual at ``x``.
    J : ndarray, shape (n, n + 1)
        Jacobian at ``x``.
    residual : float
        ``max |R|``.
    iterations : int
    success : bool
    message : str
    """

    x: np.ndarray
    R: np.ndarray
    J: np.ndarray
    residual: float
    iterations: int
    success: bool
    message: str


def newton(ev: Callable, x0, *, constraint: Optional[np.ndarray] = None, target: float = 0.0,
           fix_lam: bool = True, tol: float = 1e-10, maxit: int = 25,
           max_halvings: int = 6) -> NewtonResult:
    """Damped Newton's method on ``R(x) = 0`` with one extra equation.

    Parameters
    ----------
    ev : callable
        ``ev(x) -> (R, J)``.
    x0 : array_like, shape (n + 1,)
        Initial guess (its last entry is ``lam``).
    constraint : ndarray, shape (n + 1,), optional
        Extra equation ``constraint . x = target`` (pseudo-arclength).  When
        absent and ``fix_lam``, ``lam`` is kept at ``x0[-1]``.
    tol : float
        Convergence when ``max |R| <= tol * max(1, max |y|)``.
    maxit, max_halvings : int
        Iteration limit; step halvings of the line search on ``max |R|``.
    """
    x = np.array(x0, dtype=float)
    n = x.size - 1
    R, J = ev(x)
    scale = max(1.0, float(np.max(np.abs(x[:n]))))
    r = float(np.max(np.abs(R))) if R.size else 0.0
    it = 0
    if not math.isfinite(r):
        return NewtonResult(x, R, J, r, 0, False, "non-finite residual at the initial guess")
    fix = constraint is None
    cvec = np.zeros(n + 1) if fix else np.ascontiguousarray(constraint, dtype=float)
    c = cvec
    dx = np.empty(n + 1)
    while r > tol * scale and it < maxit:
        it += 1
        cres = 0.0 if fix else float(c @ x) - target
        if not _kernels.newton_step(J, R, cvec, cres, fix, dx):
            return NewtonResult(x, R, J, r, it, False,
                                "singular Jacobian (fold at fixed lam?)" if fix else "singular bordered Jacobian")
        if not np.all(np.isfinite(dx)):
            return NewtonResult(x, R, J, r, it, False, "non-finite Newton step")
        alpha = 1.0
        rn = math.inf
        for _ in range(max_halvings + 1):
            xn = x + alpha * dx
            Rn, Jn = ev(xn)
            rn = float(np.max(np.abs(Rn)))
            if math.isfinite(rn) and rn < (1.0 - 1e-4 * alpha) * r + tol * scale:
                break
            alpha *= 0.5
        if not math.isfinite(rn):
            return NewtonResult(x, R, J, r, it, False, "non-finite residual in line search")
        x, R, J, r = xn, Rn, Jn, rn
        scale = max(1.0, float(np.max(np.abs(x[:n]))))
    ok = bool(r <= tol * scale)
    msg = "converged" if ok else f"no convergence in {maxit} iterations (residual {r:.2e})"
    return NewtonResult(x, R, J, r, it, ok, msg)


def tangent(J: np.ndarray, sigma: np.ndarray, prev: Optional[np.ndarray] = None) -> np.ndarray:
    """Unit tangent of the branch in scaled coordinates ``x / sigma``.

    Null vector of ``J diag(sigma)`` (returned in scaled coordinates), oriented
    so that ``t . prev > 0`` (or ``t_lam > 0`` without ``prev``).
    """
    if prev is not None:
        t = np.empty(J.shape[1])
        if _kernels.null_tangent(np.ascontiguousarray(J), np.ascontiguousarray(sigma, dtype=float),
                                 np.ascontiguousarray(prev, dtype=float), t):
            return t
    # SVD: last right singular vector
    _, _, vt = np.linalg.svd(J * sigma[None, :])
    t = vt[-1]
    if prev is not None:
        if t @ prev < 0:
            t = -t
    elif t[-1] < 0:
        t = -t
    return t


@dataclass
class BranchPoint:
    """One converged point of a branch."""

    x: np.ndarray
    J: np.ndarray
    t: np.ndarray          # unit tangent in scaled coordinates
    sigma: np.ndarray      # scales used for t
    residual: float
    iterations: int
    on_grid: bool
    grid_index: int        # index into the requested grid (-1 if auxiliary)


@dataclass
class Branch:
    """A traced branch: points in branch order, folds, status."""

    points: List[BranchPoint] = field(default_factory=list)
    folds: List[int] = field(default_factory=list)   # indices i: t_lam changes sign between i-1 and i
    success: bool = True
    message: str = ""
    steps: int = 0
    evaluations: int = 0


def trace_branch(ev: Callable, x0: np.ndarray, grid: np.ndarray, *,
                 y_scale: Callable[[np.ndarray], float], tol: float = 1e-10,
                 maxit: int = 12, ds0: float = 1.0, ds_min: float = 1e-6, ds_max: float = 4.0,
                 max_turn: float = 0.5, ds_corner: float = 1e-3, max_steps: int = 100000,
                 stop_lam: Optional[float] = None) -> Branch:
    """Trace ``R(y, lam) = 0`` from a solution at ``grid[0]`` past ``grid[-1]``.

    Parameters
    ----------
    ev : callable
        ``ev(x) -> (R, J)``.
    x0 : ndarray, shape (n + 1,)
        Converged solution at ``lam = grid[0]``.
    grid : ndarray, shape (G,)
        Increasing ``lam`` values at which solutions are wanted.
    y_scale : callable
        ``y_scale(x) -> sigma_y``: the scale of ``y`` at ``x``; ``lam`` is scaled
        by the grid spacing, so ``ds = 1`` is about one grid step or a relative
        change ``sigma_y`` of ``y``.
    tol, maxit : Newton tolerance and iteration limit.
    ds0, ds_min, ds_max : initial, minimum, maximum step (scaled units).
    max_turn : float
        Largest accepted angle [rad] between successive tangents.
    ds_corner : float
        Below this step a larger turn is accepted (corner of the branch).
    stop_lam : float, optional
        Stop when ``lam`` passes this (default ``grid[-1]``); also stops when the
        branch leaves ``[grid[0] - spacing, ...]`` backwards.

    Returns
    -------
    Branch
    """
    grid = np.asarray(grid, dtype=float)
    G = grid.size
    n = x0.size - 1
    dl = float(np.min(np.diff(grid))) if G > 1 else 1.0
    lam_end = float(grid[-1]) if stop_lam is None else float(stop_lam)
    lam_lo = float(grid[0]) - dl

    def sig(x):
        s = np.full(n + 1, max(float(y_scale(x)), 1e-300))
        s[-1] = dl
        return s

    br = Branch()
    res = newton(ev, x0, tol=tol, maxit=maxit)
    br.evaluations += res.iterations + 1
    if not res.success:
        br.success = False
        br.message = f"initial point: {res.message}"
        return br
    s = sig(res.x)
    t = tangent(res.J, s)
    br.points.append(BranchPoint(res.x, res.J, t, s, res.residual, res.iterations, True, 0))
    cur = br.points[-1]
    ds = ds0
    eps = 1e-9 * dl

    def solve_grid(xg, g_index):
        r = newton(ev, xg, tol=tol, maxit=maxit)
        br.evaluations += r.iterations + 1
        return r

    while br.steps < max_steps:
        lam = cur.x[-1]
        gi = int(np.searchsorted(grid, lam + eps, side="right"))  # next grid value ahead
        if lam >= lam_end - eps and cur.t[-1] > 0 and gi >= G:
            break
        if lam < lam_lo and cur.t[-1] < 0:
            br.success = False
            br.message = f"branch left the band backwards at lam = {lam:.6g}"
            break
        br.steps += 1
        s = cur.sigma
        t = cur.t
        took = False
        if gi < G and t[-1] > 0.2:
            ds_req = (grid[gi] - lam) / dl / t[-1]
            if ds_req <= ds * 1.0000001:
                xp = cur.x + ds_req * t * s
                xp[-1] = grid[gi]
                r = newton(ev, xp, tol=tol, maxit=maxit)
                br.evaluations += r.iterations + 1
                if r.success:
                    s2 = sig(r.x)
                    t2 = tangent(r.J, s2, t * s / s2)
                    jump = np.linalg.norm((r.x - xp) / s) / max(ds_req, 1e-12)
                    turn = math.acos(min(1.0, max(-1.0, float(t2 @ (t * s / s2) /
                                                               np.linalg.norm(t * s / s2)))))
                    if jump < 0.5 and turn < max_turn and t2[-1] > 0:
                        br.points.append(BranchPoint(r.x, r.J, t2, s2, r.residual, r.iterations,
                                                     True, gi))
                        cur = br.points[-1]
                        took = True
                        if r.iterations <= 3:
                            ds = min(ds * 1.5, ds_max)
                        elif r.iterations >= 7:
                            ds = max(ds * 0.7, ds_min)
        if took:
            continue
        # pseudo-arclength step
        xp = cur.x + ds * t * s
        c = t / s
        r = newton(ev, xp, constraint=c, target=float(c @ xp), tol=tol, maxit=maxit)
        br.evaluations += r.iterations + 1
        ok = r.success
        if ok:
            s2 = sig(r.x)
            tp = t * s / s2
            t2 = tangent(r.J, s2, tp)
            jump = np.linalg.norm((r.x - xp) / s) / ds
            turn = math.acos(min(1.0, max(-1.0, float(t2 @ tp / np.linalg.norm(tp)))))
            # a corner of the branch (the describing functions are only C0 in
            # their derivatives at the stick/slip boundary a = 1) turns the
            # tangent by a finite angle however small the step: accept it once
            # the step is tiny and the corrector stays close
            ok = (jump < 0.5 and turn < max_turn) or (ds <= ds_corner and jump < 2.0)
        if not ok and ds <= ds_corner and abs(t[-1]) > 1e-3:
            # a corner that the tangent predictor cannot turn: step past it at
            # fixed lam (the branch is a graph over lam on both sides), keeping
            # the direction of travel in lam
            xc = cur.x.copy()
            xc[-1] += math.copysign(0.05 * dl, t[-1])
            rc = newton(ev, xc, tol=tol, maxit=maxit)
            br.evaluations += rc.iterations + 1
            if rc.success and np.linalg.norm((rc.x - cur.x) / s) < 2.0:
                s2 = sig(rc.x)
                t2 = tangent(rc.J, s2)
                if (t2[-1] > 0) != (t[-1] > 0):
                    t2 = -t2
                r = rc
                ok = True
                ds = max(ds, 0.05)
        if not ok:
            ds *= 0.5
            if ds < ds_min:
                br.success = False
                br.message = (f"step size below ds_min at lam = {cur.x[-1]:.8g}"
                              f" ({r.message if not r.success else 'jump/turn'})")
                break
            continue
        on = np.flatnonzero(np.abs(grid - r.x[-1]) <= eps)
        new = BranchPoint(r.x, r.J, t2, s2, r.residual, r.iterations, on.size > 0,
                          int(on[0]) if on.size else -1)
        # grid values crossed by this step, in the direction of travel
        l0, l1 = cur.x[-1], r.x[-1]
        if l1 > l0:
            crossed = [i for i in range(G) if l0 + eps < grid[i] < l1 - eps]
        else:
            crossed = [i for i in range(G) if l1 + eps < grid[i] < l0 - eps][::-1]
        fold = (t2[-1] > 0) != (cur.t[-1] > 0)
        for i in crossed:
            w = (grid[i] - l0) / (l1 - l0)
            xg = (1.0 - w) * cur.x + w * r.x
            xg[-1] = grid[i]
            rg = solve_grid(xg, i)
            if rg.success:
                sg = sig(rg.x)
                tg = tangent(rg.J, sg, (1 - w) * cur.t * cur.sigma / sg + w * t2 * s2 / sg)
                br.points.append(BranchPoint(rg.x, rg.J, tg, sg, rg.residual, rg.iterations,
                                             True, i))
        if fold:
            br.folds.append(len(br.points))
        br.points.append(new)
        cur = new
        if r.iterations <= 3:
            ds = min(ds * 1.5, ds_max)
        elif r.iterations >= 7:
            ds = max(ds * 0.7, ds_min)
    else:
        br.success = False
        br.message = f"max_steps = {max_steps} reached at lam = {cur.x[-1]:.8g}"
    if br.success and not br.message:
        br.message = f"traced {len(br.points)} points, {len(br.folds)} folds"
    return br
