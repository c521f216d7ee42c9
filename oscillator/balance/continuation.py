"""Newton's method and pseudo-arclength continuation for ``R(y, lam) = 0``.

Generic machinery (used by the FRF driver :mod:`oscillator.balance.frf`,
tested on a Duffing oscillator): ``R: R^{n+1} -> R^n`` with ``x = (y, lam)``, given by a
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
from typing import Any, Callable, List, Optional

import numpy as np

from scipy.linalg.lapack import dgetrf, dgetrs

__all__ = ["NewtonResult", "newton", "BranchError", "tangent", "BranchPoint", "Branch", "StepControl",
           "trace_branch"]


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
    c = None if fix else np.ascontiguousarray(constraint, dtype=float)
    while r > tol * scale and it < maxit:
        it += 1
        cres = 0.0 if fix else float(c @ x) - target
        dx = _newton_step(J, R, c, cres, fix)
        if dx is None:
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


def _solve(A: np.ndarray, b: np.ndarray) -> Optional[np.ndarray]:
    """``x`` with ``A x = b`` by one LAPACK LU (``dgetrf``/``dgetrs``, partial pivoting) of the
    square C-ordered ``A`` (overwritten), or None if ``A`` is singular (a zero pivot) or its
    factors are not finite.

    LAPACK works in Fortran order: ``A.T`` is that without a copy, so ``A^T`` is factored and
    the transposed system solved (``trans=1``).
    """
    lu, piv, info = dgetrf(A.T, overwrite_a=True)
    if info != 0 or not np.all(np.isfinite(lu.diagonal())):
        return None
    return dgetrs(lu, piv, b, trans=1)[0]


def _bordered(J: np.ndarray, c: np.ndarray, sigma: Optional[np.ndarray] = None) -> np.ndarray:
    """The bordered matrix ``[J; c^T]`` (``sigma``: ``[J diag(sigma); c^T]``), shape
    (n + 1, n + 1), C order."""
    n = J.shape[0]
    A = np.empty((n + 1, n + 1))
    if sigma is None:
        A[:n] = J
    else:
        np.multiply(J, sigma, out=A[:n])
    A[n] = c
    return A


def _newton_step(J: np.ndarray, R: np.ndarray, c: Optional[np.ndarray], cres: float,
                 fix: bool) -> Optional[np.ndarray]:
    """Newton step ``dx`` (n + 1,) for ``R(x) = 0`` plus one equation, or None if singular.

    The bordered system ``[J; c^T] dx = -[R; cres]`` (one LAPACK LU of size n + 1).  ``fix``:
    keep ``x[n]`` (``dx[n] = 0``): the same with ``c = e_{n+1}``, ``cres = 0``, which is
    ``J[:, :n] dx[:n] = -R`` (singular with ``J[:, :n]``).
    """
    n = R.shape[0]
    if fix:
        c = np.zeros(n + 1)
        c[n] = 1.0
        cres = 0.0
    b = np.empty(n + 1)
    b[:n] = -R
    b[n] = -cres
    dx = _solve(_bordered(J, c), b)
    if fix and dx is not None:
        dx[n] = 0.0
    return dx


def _bordered_tangent(J: np.ndarray, sigma: np.ndarray, prev: np.ndarray) -> Optional[np.ndarray]:
    """Unit null vector ``t`` of ``J diag(sigma)`` with ``t . prev > 0``, or None if singular.

    The bordered system ``[J diag(sigma); prev^T] t = e_{n+1}`` (``J diag(sigma) t = 0``,
    ``prev . t = 1`` before normalising; in unscaled coordinates ``z = sigma t`` it is
    ``[J; (prev / sigma)^T] z = e_{n+1}``, scaled here so that no ``sigma`` is divided by), one
    LAPACK LU of size n + 1.
    """
    n = J.shape[0]
    b = np.zeros(n + 1)
    b[n] = 1.0
    t = _solve(_bordered(J, prev, sigma), b)
    if t is None:
        return None
    s = math.sqrt(float(t @ t))
    if not (s > 0.0 and math.isfinite(s)):
        return None
    return t / s


#: Largest accepted ``max |J diag(sigma) t| / max_i sum_j |J_ij sigma_j|`` of a tangent
#: bordered by ``e_lam`` (:func:`tangent` without ``prev``), else the SVD.
NULL_TOL = 1e-9


def _null_residual(J: np.ndarray, sigma: np.ndarray, t: np.ndarray) -> float:
    """``max |J diag(sigma) t|`` relative to the largest row sum of ``|J diag(sigma)|``."""
    Js = np.abs(J) @ np.abs(sigma)
    den = float(np.max(Js)) if Js.size else 0.0
    return float(np.max(np.abs(J @ (sigma * t)))) / den if den > 0.0 else math.inf


class BranchError(RuntimeError):
    """The branch cannot be continued (no tangent at a point): ends the trace with a message."""


def tangent(J: np.ndarray, sigma: np.ndarray, prev: Optional[np.ndarray] = None) -> np.ndarray:
    """Unit tangent of the branch in scaled coordinates ``x / sigma``.

    Null vector of ``J diag(sigma)`` (returned in scaled coordinates), oriented
    so that ``t . prev > 0`` (or ``t_lam > 0`` without ``prev``).  One LAPACK LU of
    the bordered matrix (``prev`` or, without it, ``e_lam`` as the border; the latter
    is kept only if ``J diag(sigma) t`` vanishes to ``NULL_TOL``, which fails near a
    fold in ``lam``); the SVD where that fails.  Raises :class:`BranchError` if
    ``J diag(sigma)`` is not finite or its SVD fails.
    """
    if prev is not None:
        t = _bordered_tangent(J, sigma, prev)
        if t is not None:
            return t
    else:
        e = np.zeros(J.shape[1])
        e[-1] = 1.0
        t = _bordered_tangent(J, sigma, e)
        if t is not None and _null_residual(J, sigma, t) <= NULL_TOL:
            return t
    # SVD: last right singular vector
    Js = J * sigma[None, :]
    if not np.all(np.isfinite(Js)):
        raise BranchError("non-finite Jacobian: no tangent")
    try:
        _, _, vt = np.linalg.svd(Js)
    except np.linalg.LinAlgError as exc:
        raise BranchError(f"no tangent ({exc})") from None
    t = vt[-1]
    if prev is not None:
        if t @ prev < 0:
            t = -t
    elif t[-1] < 0:
        t = -t
    return t


@dataclass
class BranchPoint:
    """One converged point of a branch (its Jacobian is not kept: n^2 numbers per point)."""

    x: np.ndarray
    t: np.ndarray          # unit tangent in scaled coordinates
    sigma: np.ndarray      # scales used for t
    residual: float
    iterations: int
    on_grid: bool
    grid_index: int        # index into the requested grid (-1 if auxiliary)
    extra: Any = None      # what ``trace_branch``'s ``on_point`` returned for this point


@dataclass
class Branch:
    """A traced branch: points in branch order, folds, status."""

    points: List[BranchPoint] = field(default_factory=list)
    folds: List[int] = field(default_factory=list)   # indices i: t_lam changes sign between i-1 and i
    success: bool = True
    message: str = ""
    steps: int = 0
    evaluations: int = 0


@dataclass(frozen=True)
class StepControl:
    """Newton and step-size settings of :func:`trace_branch` (see its parameters)."""

    tol: float = 1e-10
    maxit: int = 12
    ds0: float = 1.0
    ds_min: float = 1e-6
    ds_max: float = 4.0
    max_turn: float = 0.5
    ds_corner: float = 1e-3
    max_steps: int = 100000


def trace_branch(ev: Callable, x0: np.ndarray, grid: np.ndarray, *,
                 y_scale: Callable[[np.ndarray], float], tol: float = 1e-10,
                 maxit: int = 12, ds0: float = 1.0, ds_min: float = 1e-6, ds_max: float = 4.0,
                 max_turn: float = 0.5, ds_corner: float = 1e-3, max_steps: int = 100000,
                 stop_lam: Optional[float] = None,
                 on_point: Optional[Callable[[np.ndarray], Any]] = None) -> Branch:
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
    on_point : callable, optional
        ``on_point(x)`` for every point of the branch, called right after the Newton solve that
        found it (so ``ev``'s last evaluation was at ``x``); its result is ``BranchPoint.extra``.

    Returns
    -------
    Branch
    """
    ctl = StepControl(tol, maxit, ds0, ds_min, ds_max, max_turn, ds_corner, max_steps)
    tracer = _Tracer(ev, grid, y_scale, ctl, stop_lam, on_point)
    try:
        return tracer.run(x0)
    except BranchError as exc:
        lam = tracer.br.points[-1].x[-1] if tracer.br.points else float(grid[0])
        tracer.fail(f"{exc} at lam = {lam:.8g}")
        return tracer.br


def _turn(t2: np.ndarray, tp: np.ndarray) -> float:
    """Angle [rad] between the tangent ``t2`` and the (rescaled) previous tangent ``tp``."""
    return math.acos(min(1.0, max(-1.0, float(t2 @ tp / np.linalg.norm(tp)))))


class _Tracer:
    """The predictor-corrector loop of :func:`trace_branch` (module docstring), one step kind a method."""

    def __init__(self, ev: Callable, grid, y_scale: Callable, ctl: StepControl,
                 stop_lam: Optional[float], on_point: Optional[Callable] = None) -> None:
        self.ev = ev
        self.on_point = on_point
        self.grid = grid = np.asarray(grid, dtype=float)
        self.G = grid.size
        self.y_scale = y_scale
        self.ctl = ctl
        self.dl = float(np.min(np.diff(grid))) if self.G > 1 else 1.0
        self.lam_end = float(grid[-1]) if stop_lam is None else float(stop_lam)
        self.lam_lo = float(grid[0]) - self.dl
        self.eps = 1e-9 * self.dl
        self.ds = ctl.ds0
        self.br = Branch()

    # ------------------------------------------------------------ helpers
    def sig(self, x: np.ndarray) -> np.ndarray:
        s = np.full(x.size, max(float(self.y_scale(x)), 1e-300))
        s[-1] = self.dl
        return s

    def newton(self, x: np.ndarray, **constraint) -> NewtonResult:
        r = newton(self.ev, x, tol=self.ctl.tol, maxit=self.ctl.maxit, **constraint)
        self.br.evaluations += r.iterations + 1
        return r

    def adapt(self, iterations: int) -> None:
        """Grow the step after an easy correction, shrink it after a hard one."""
        if iterations <= 3:
            self.ds = min(self.ds * 1.5, self.ctl.ds_max)
        elif iterations >= 7:
            self.ds = max(self.ds * 0.7, self.ctl.ds_min)

    def fail(self, message: str) -> None:
        self.br.success = False
        self.br.message = message

    def point(self, x, r: NewtonResult, t, s, on_grid: bool, index: int) -> BranchPoint:
        """A new point, made right after the Newton solve ``r`` that found ``x`` (``on_point``)."""
        extra = self.on_point(x) if self.on_point is not None else None
        return BranchPoint(x, t, s, r.residual, r.iterations, on_grid, index, extra)

    def append(self, x, r: NewtonResult, t, s, on_grid: bool, index: int) -> BranchPoint:
        p = self.point(x, r, t, s, on_grid, index)
        self.br.points.append(p)
        return p

    # ---------------------------------------------------------- the loop
    def run(self, x0: np.ndarray) -> Branch:
        br = self.br
        res = self.newton(x0)
        if not res.success:
            self.fail(f"initial point: {res.message}")
            return br
        s = self.sig(res.x)
        cur = self.append(res.x, res, tangent(res.J, s), s, True, 0)
        while br.steps < self.ctl.max_steps:
            lam = cur.x[-1]
            gi = int(np.searchsorted(self.grid, lam + self.eps, side="right"))  # next grid value ahead
            if lam >= self.lam_end - self.eps and cur.t[-1] > 0 and gi >= self.G:
                break
            if lam < self.lam_lo and cur.t[-1] < 0:
                self.fail(f"branch left the band backwards at lam = {lam:.6g}")
                break
            br.steps += 1
            nxt = self.grid_step(cur, gi)
            if nxt is None:
                nxt = self.arclength_step(cur)
                if nxt is False:
                    break
            if nxt is not True:
                cur = nxt
        else:
            self.fail(f"max_steps = {self.ctl.max_steps} reached at lam = {cur.x[-1]:.8g}")
        if br.success and not br.message:
            br.message = f"traced {len(br.points)} points, {len(br.folds)} folds"
        return br

    # -------------------------------------------------------- step kinds
    def grid_step(self, cur: BranchPoint, gi: int) -> Optional[BranchPoint]:
        """Straight to the next grid value at fixed ``lam`` where the branch is a graph over ``lam``.

        Returns the new point, or None when the step does not apply or is rejected.
        """
        s, t = cur.sigma, cur.t
        if not (gi < self.G and t[-1] > 0.2):
            return None
        ds_req = (self.grid[gi] - cur.x[-1]) / self.dl / t[-1]
        if not ds_req <= self.ds * 1.0000001:
            return None
        xp = cur.x + ds_req * t * s
        xp[-1] = self.grid[gi]
        r = self.newton(xp)
        if not r.success:
            return None
        s2 = self.sig(r.x)
        t2 = tangent(r.J, s2, t * s / s2)
        jump = np.linalg.norm((r.x - xp) / s) / max(ds_req, 1e-12)
        if not (jump < 0.5 and _turn(t2, t * s / s2) < self.ctl.max_turn and t2[-1] > 0):
            return None
        p = self.append(r.x, r, t2, s2, True, gi)
        self.adapt(r.iterations)
        return p

    def arclength_step(self, cur: BranchPoint):
        """A pseudo-arclength step (or the corner step), then the grid values it crossed.

        Returns the new point, True to retry with the halved step, or False
        when the step size fell below ``ds_min`` (the branch failed).
        """
        s, t, ds = cur.sigma, cur.t, self.ds
        xp = cur.x + ds * t * s
        c = t / s
        r = self.newton(xp, constraint=c, target=float(c @ xp))
        ok = r.success
        s2 = t2 = None
        if ok:
            s2 = self.sig(r.x)
            tp = t * s / s2
            t2 = tangent(r.J, s2, tp)
            jump = np.linalg.norm((r.x - xp) / s) / ds
            # a corner of the branch (the describing functions are only C0 in
            # their derivatives at the stick/slip boundary a = 1) turns the
            # tangent by a finite angle however small the step: accept it once
            # the step is tiny and the corrector stays close
            ok = (jump < 0.5 and _turn(t2, tp) < self.ctl.max_turn) or (ds <= self.ctl.ds_corner and jump < 2.0)
        if not ok and ds <= self.ctl.ds_corner and abs(t[-1]) > 1e-3:
            corner = self.corner_step(cur)
            if corner is not None:
                r, s2, t2 = corner
                ok = True
                self.ds = max(self.ds, 0.05)
        if not ok:
            self.ds *= 0.5
            if self.ds < self.ctl.ds_min:
                self.fail(f"step size below ds_min at lam = {cur.x[-1]:.8g}"
                          f" ({r.message if not r.success else 'jump/turn'})")
                return False
            return True
        new = self.accept(cur, r, s2, t2)
        self.adapt(r.iterations)
        return new

    def corner_step(self, cur: BranchPoint):
        """Step past a corner that the tangent predictor cannot turn, at fixed ``lam``.

        The branch is a graph over ``lam`` on both sides; the direction of
        travel in ``lam`` is kept.  Returns ``(result, sigma, tangent)`` or None.
        """
        s, t = cur.sigma, cur.t
        xc = cur.x.copy()
        xc[-1] += math.copysign(0.05 * self.dl, t[-1])
        rc = self.newton(xc)
        if not (rc.success and np.linalg.norm((rc.x - cur.x) / s) < 2.0):
            return None
        s2 = self.sig(rc.x)
        t2 = tangent(rc.J, s2)
        if (t2[-1] > 0) != (t[-1] > 0):
            t2 = -t2
        return rc, s2, t2

    def accept(self, cur: BranchPoint, r: NewtonResult, s2, t2) -> BranchPoint:
        """Add the grid values crossed from ``cur`` to ``r.x`` (in the direction of travel), a
        fold if ``dlam/ds`` changed sign, and the new point."""
        grid, eps, G = self.grid, self.eps, self.G
        on = np.flatnonzero(np.abs(grid - r.x[-1]) <= eps)
        new = self.point(r.x, r, t2, s2, on.size > 0, int(on[0]) if on.size else -1)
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
            rg = self.newton(xg)
            if rg.success:
                sg = self.sig(rg.x)
                tg = tangent(rg.J, sg, (1 - w) * cur.t * cur.sigma / sg + w * t2 * s2 / sg)
                self.append(rg.x, rg, tg, sg, True, i)
        if fold:
            self.br.folds.append(len(self.br.points))
        self.br.points.append(new)
        return new
