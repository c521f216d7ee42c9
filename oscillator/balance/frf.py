"""The one frequency-response driver of the harmonic balance: start, trace, folds, peaks.

Both balances (the single-term one of :mod:`oscillator.balance.single`, the
multi-harmonic one of :mod:`oscillator.balance.multi`) solve a condensed
problem ``R(y, f) = 0`` in their own unknowns ``x = (y, f_hz)``.  This module
follows it over a frequency grid the same way for both:

1. the frequencies are checked (:func:`check_freqs`);
2. the first point is solved by Newton's method from the problem's guesses
   (:func:`solve_start`: the first that converges, else the best);
3. the branch is traced by pseudo-arclength continuation
   (:func:`oscillator.balance.continuation.trace_branch`), through folds;
4. folds are located where ``df/ds`` changes sign, and resonance peaks of
   ``|X|^2`` (the fundamental of contact 0's ``x``) are refined between
   branch points (:func:`find_peaks`, :func:`refine_peak`).

The problem says which unknowns are ``Re X`` and ``Im X`` (:attr:`FRFProblem.amp_index`);
that is all the two balances differ in here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Optional, Protocol, Sequence, Tuple

import numpy as np
from scipy.optimize import brentq

from contact._validation import FrictionInputError

from .continuation import Branch, BranchPoint, NewtonResult, newton, tangent, trace_branch
from .results import HBPoint, Peak

__all__ = ["FRFProblem", "FRFTrace", "check_freqs", "solve_start", "trace_frf", "find_peaks",
           "refine_peak"]


class FRFProblem(Protocol):
    """What the driver needs of a condensed balance problem.

    ``x = (y, f_hz)``, shape (n + 1,); ``prob(x) -> (R, J)`` with ``R`` (n,)
    and ``J = dR/dx`` (n, n + 1).
    """

    #: indices of ``Re X``, ``Im X`` (the fundamental of contact 0's ``x``) in ``x``
    amp_index: Tuple[int, int]
    #: the problem is linear (no friction contact): one Newton step is exact
    linear_only: bool

    def __call__(self, x: np.ndarray) -> Tuple[np.ndarray, np.ndarray]: ...

    def guesses(self, f_hz: float, initial: Any) -> List[np.ndarray]:
        """Starting guesses at ``f_hz`` (``initial`` first, if given)."""

    def y_scale(self, x: np.ndarray) -> float:
        """Scale of ``y`` at ``x`` for the continuation (:func:`trace_branch`)."""

    def points(self, xs, residual, iterations, success, on_grid) -> List[HBPoint]:
        """Result points of the solutions ``xs`` (P, n + 1)."""

    def point(self, x, residual, iterations, success, on_grid) -> HBPoint:
        """The result point of one solution."""


@dataclass
class FRFTrace:
    """What :func:`trace_frf` found: the fields of an :class:`FRFResult` but the labels."""

    points: List[HBPoint]
    peaks: List[Peak]
    folds_hz: List[float]
    success: bool
    message: str


def check_freqs(freqs_hz) -> np.ndarray:
    """The frequency grid [Hz] as a float array, shape (G,): finite, > 0, strictly increasing."""
    f = np.asarray(freqs_hz, dtype=float).ravel()
    if f.size < 1 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise FrictionInputError(f"`freqs_hz` must be finite, > 0 and non-empty, got {freqs_hz!r}")
    if f.size > 1 and np.any(np.diff(f) <= 0):
        raise FrictionInputError("`freqs_hz` must be strictly increasing")
    return f


def solve_start(prob: FRFProblem, guesses: Sequence[np.ndarray], tol: float) -> NewtonResult:
    """Newton's method (at fixed frequency) from each guess: the first that converges, else the best."""
    best = None
    for g in guesses:
        r = newton(prob, g, tol=tol, maxit=40)
        if r.success:
            return r
        if best is None or r.residual < best.residual:
            best = r
    return best


def trace_frf(prob: FRFProblem, f: np.ndarray, tol: float, refine_peaks: bool = True,
              initial: Any = None) -> FRFTrace:
    """Frequency response of ``prob`` over the checked grid ``f`` [Hz] (:func:`check_freqs`).

    Parameters
    ----------
    prob : FRFProblem
    f : ndarray, shape (G,)
    tol : float
        Newton tolerance on the residual (already tightened for a linear problem).
    refine_peaks : bool
        Locate the peaks of ``|X|`` between branch points.
    initial : optional
        Guess at ``f[0]`` (passed to ``prob.guesses``).
    """
    r0 = solve_start(prob, prob.guesses(float(f[0]), initial), tol)
    if not r0.success:
        pts = [prob.point(r0.x, r0.residual, r0.iterations, False, True)]
        return FRFTrace(pts, [], [], False, f"no solution found at {f[0]!r} Hz: {r0.message}")
    if f.size == 1:
        pts = [prob.point(r0.x, r0.residual, r0.iterations, True, True)]
        return FRFTrace(pts, [], [], True, "single frequency")
    br = trace_branch(prob, r0.x, f, y_scale=prob.y_scale, tol=tol)
    pts = prob.points(np.array([p.x for p in br.points]), [p.residual for p in br.points],
                      [p.iterations for p in br.points], True, [p.on_grid for p in br.points])
    reached = {p.grid_index for p in br.points if p.on_grid}
    missing = [i for i in range(f.size) if i not in reached]
    folds = []
    for i in br.folds:
        if 0 < i < len(br.points):
            folds.append(float(0.5 * (br.points[i - 1].x[-1] + br.points[i].x[-1])))
    peaks = find_peaks(prob, br, tol, refine_peaks)
    ok = br.success and not missing
    msg = br.message
    if missing:
        msg += f"; {len(missing)} requested frequencies not reached (first {f[missing[0]]!r} Hz)"
    return FRFTrace(pts, peaks, folds, ok, msg)


def _amp2(x: np.ndarray, ix: Tuple[int, int]) -> float:
    return x[ix[0]] * x[ix[0]] + x[ix[1]] * x[ix[1]]


def find_peaks(prob: FRFProblem, br: Branch, tol: float, refine: bool) -> List[Peak]:
    """Local maxima of ``|X|^2`` along the branch (not at its ends), refined by :func:`refine_peak`."""
    ix = prob.amp_index
    P = br.points
    A = np.array([_amp2(p.x, ix) for p in P])
    out: List[Peak] = []
    for i in range(1, len(P) - 1):
        if not (A[i] > A[i - 1] and A[i] >= A[i + 1]):
            continue
        x = P[i].x
        refined = False
        if refine:
            xr = refine_peak(prob, P[i - 1], P[i + 1], tol)
            if xr is not None and _amp2(xr, ix) >= A[i] * (1.0 - 1e-12):
                x = xr
                refined = True
        pt = prob.point(x, 0.0, 0, True, False)
        out.append(Peak(pt.freq_hz, pt.amp_x, pt.amp_y, pt.aspect_ratio, pt.a_bar, pt.b_bar,
                        pt.regime, refined))
    return out


def refine_peak(prob: FRFProblem, p0: BranchPoint, p1: BranchPoint, tol: float) -> Optional[np.ndarray]:
    """Zero of ``d|X|^2/ds`` along the branch between two points (Brent's method).

    The branch is parameterized by ``sigma = c . (x - p0.x)`` with ``c`` the
    (scaled) tangent at ``p0``: each trial ``sigma`` is a pseudo-arclength
    corrector solve, and ``d|X|^2/ds = grad |X|^2 . t`` uses the tangent from
    the Jacobian there.  Works at a fold as well as on a graph over frequency.
    Returns the solution ``x`` at the peak, or None.
    """
    ir, ii = prob.amp_index
    s = p0.sigma
    c = p0.t / s
    x0 = p0.x
    s_end = float(c @ (p1.x - x0))
    if not s_end > 0:
        return None
    cache = {}

    def solve(sig):
        w = sig / s_end
        guess = (1.0 - w) * x0 + w * p1.x
        r = newton(prob, guess, constraint=c, target=float(c @ x0 + sig), tol=tol, maxit=20)
        if not r.success:
            raise RuntimeError(r.message)
        t = tangent(r.J, s, p0.t)
        dx = t * s
        cache[sig] = r.x
        return 2.0 * (r.x[ir] * dx[ir] + r.x[ii] * dx[ii])

    try:
        g0 = solve(0.0)
        g1 = solve(s_end)
        if not (g0 > 0 > g1):
            return None
        sig = brentq(solve, 0.0, s_end, xtol=1e-13 * max(1.0, s_end), rtol=1e-12, maxiter=60)
    except (RuntimeError, ValueError):
        return None
    if sig not in cache:
        solve(sig)
    return cache[sig]
