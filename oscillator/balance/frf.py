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

The problem says how ``Re X`` and ``Im X`` follow from its unknowns (:attr:`FRFProblem.amp_rows`,
a linear map); that is all the balances differ in here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, List, Optional, Protocol, Sequence, Tuple

import numpy as np
from scipy.optimize import brentq

from contact.validation import FrictionInputError, memory_limit_error

from .continuation import Branch, BranchPoint, NewtonResult, newton, tangent, trace_branch
from .results import HBPoint, Peak

__all__ = ["FRFProblem", "FRFTrace", "MAX_BALANCE_BYTES", "MAX_OMEGA_TERM", "check_freqs", "check_freq_range",
           "check_mhb_memory", "amplitude_scale", "static_response", "cycle_energy", "solve_start", "trace_frf",
           "find_peaks", "refine_peak"]

#: dimensionless linear amplitudes in ``[2**-SCALE_BAND, 2**SCALE_BAND]`` are solved unscaled
SCALE_BAND = 20
#: largest and smallest amplitude with a representable scale: ``2**SCALE_LIMIT``, ``2**-SCALE_FLOOR``
#: (the describing functions are evaluated at ``c`` times the resonant amplitude: headroom above)
SCALE_LIMIT = 1000
SCALE_FLOOR = 1020


class FRFProblem(Protocol):
    """What the driver needs of a condensed balance problem.

    ``x = (y, f_hz)``, shape (n + 1,); ``prob(x) -> (R, J)`` with ``R`` (n,)
    and ``J = dR/dx`` (n, n + 1).
    """

    #: (2, n + 1): ``amp_rows @ x`` is (``Re X``, ``Im X``), the fundamental of contact 0's ``x``
    #: (scaled as the problem likes)
    amp_rows: np.ndarray
    #: the problem is linear (no friction contact): one Newton step is exact
    linear_only: bool

    def __call__(self, x: np.ndarray) -> Tuple[np.ndarray, np.ndarray]: ...

    def guesses(self, f_hz: float, initial: Any) -> List[np.ndarray]:
        """Starting guesses at ``f_hz`` (``initial`` first, if given)."""

    def y_scale(self, x: np.ndarray) -> float:
        """Scale of ``y`` at ``x`` for the continuation (:func:`trace_branch`)."""

    def points(self, xs, residual, iterations, success, on_grid) -> List[HBPoint]:
        """Result points of the solutions ``xs`` (P, n + 1).  A problem with an ``on_point(x)``
        method (called at every branch point right after its Newton solve, the result kept in
        ``BranchPoint.extra``) also takes ``exponents=``, the list of those results."""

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


#: Largest modal dynamic-stiffness term ``m_r max(omega_r^2, (h omega)^2)`` [N/m] a balance accepts
#: (2**1000, 1e301: headroom for the sums of the condensed receptances; see :func:`check_freq_range`).
MAX_OMEGA_TERM = 2.0 ** 1000


def check_freq_range(system, fmax: float, harmonic: int = 1, name: str = "freqs_hz") -> None:
    """Reject frequencies whose modal dynamic stiffness is not a float, before any is formed.

    ``m_r (omega_r^2 - (h omega)^2 + 2 i zeta_r omega_r h omega)`` for the
    highest harmonic ``h = harmonic`` at ``omega = 2 pi fmax`` must stay below
    :data:`MAX_OMEGA_TERM` (formed in logarithms: no overflow, no warning).

    Parameters
    ----------
    system : ModalSystem
    fmax : float
        Highest frequency [Hz] (checked finite and > 0).
    harmonic : int
        Highest harmonic balanced (1 for the single-term balance).
    name : str
        The parameter named in the error (``freqs_hz``, ``freq_hz``).

    Raises
    ------
    FrictionInputError
        "`freqs_hz` (a frequency grid's `fmax`) must be <= 3.6e+149 [Hz] for this model (the modal
        dynamic stiffness m_r (h omega)^2, h <= 1, must stay below 2**1000), got 1e+307".
    """
    m = float(np.max(system.mass))
    lg_w = math.log2(2.0 * math.pi * harmonic) + math.log2(fmax)
    if math.log2(m) + 2.0 * lg_w <= 1000.0:
        return
    most = 2.0 ** (0.5 * (1000.0 - math.log2(m))) / (2.0 * math.pi * harmonic)
    where = " (a frequency grid's `fmax`)" if name == "freqs_hz" else ""
    raise FrictionInputError(
        f"`{name}`{where} must be <= {most:.3g} [Hz] for this model (the modal dynamic stiffness "
        f"m_r (h omega)^2, h <= {harmonic}, must stay below 2**1000), got {fmax:.6g}")


#: Memory [bytes] a multi-harmonic balance may ask for (see :func:`check_mhb_memory`).
MAX_BALANCE_BYTES = 2 ** 30
#: numbers [8 bytes] of one group of contacts projected onto the modes in modal space (32 MB)
MODAL_GROUP_NUMBERS = 4 * 2 ** 20


def check_mhb_memory(harmonics: int, samples: int, n_contacts: int, dims: int,
                     limit: int = MAX_BALANCE_BYTES, *, modes: Optional[int] = None) -> int:
    """Bound the memory of a multi-harmonic balance, before anything is allocated.

    As :func:`oscillator.timeint.single.check_timeint_memory` for the time
    integration: it returns the memory needed [bytes] and raises the same
    :class:`FrictionInputError`, here naming ``harmonics`` (when the
    Jacobians alone exceed the limit at the least ``samples = 4 H + 4``) or
    ``samples``, its largest allowed value and the memory the call would
    need: "`samples` must be <= 2581086 (memory limit 1 GiB: 52 numbers per
    sample at H = 3), got 1000000000000, which would need 4.16e+05 GB".  With ``M = 2 H + 1`` real coefficients, ``S`` samples,
    ``C`` contacts of ``d`` coordinates, the AFT keeps about ``2 S M + (12 d
    + 14) C S`` numbers (the transforms, displacement, slip-limit and force
    samples) and ``C (d M)^2`` (its Jacobian blocks), 8 bytes each.  In contact space
    (``modes`` None) with ``n = d C M`` unknowns Newton's method adds ``5 n^2
    + 4 (H + 1) (d C)^2`` (the Jacobians, the condensed receptances); in modal
    space with ``n = N M`` unknowns (``N = modes``) ``6 n^2 + min(G, n M d C)
    + 4 (H + 1) N`` (the Jacobians and the modal contact stiffness, one group
    of projected contacts, ``G =`` :data:`MODAL_GROUP_NUMBERS`, the
    receptances).  ``docs/mhb.md`` ("Memory") compares this with measured peaks.
    """
    H, S, C, d = int(harmonics), int(samples), int(n_contacts), int(dims)
    N = None if modes is None else int(modes)

    def need(h, s):
        m = 2 * h + 1
        aft = 2 * s * m + (12 * d + 14) * C * s + C * (d * m) ** 2
        if N is None:
            n = d * C * m
            return 8 * (aft + 5 * n * n + 4 * (h + 1) * (d * C) ** 2)
        n = N * m
        return 8 * (aft + 6 * n * n + min(MODAL_GROUP_NUMBERS, n * m * d * C) + 4 * (h + 1) * N)

    total = need(H, S)
    if total <= limit:
        return total
    if need(H, 4 * H + 4) > limit:
        most = 1
        while need(2 * most, 8 * most + 4) <= limit:
            most *= 2
        lo, hi = most, 2 * most  # need(lo) <= limit < need(hi)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if need(mid, 4 * mid + 4) <= limit else (lo, mid)
        what = f"{d * C} contact coordinates" if N is None else f"{N} modes"
        raise memory_limit_error("harmonics", H, lo, limit, f"the Jacobians of {what} grow as H^2", total)
    per = need(H, 1) - need(H, 0)
    raise memory_limit_error("samples", S, (limit - need(H, 0)) // per, limit,
                             f"{per // 8} numbers per sample at H = {H}", total)


def static_response(Phi, Q, mass, wr) -> np.ndarray:
    """Bound on the static linear response [m] per coordinate: ``sum_r |Phi_rp| |Q_r| / (m_r w_r^2)``.

    ``Phi`` (N, P) mode shapes at the contact coordinates; may be inf (checked
    by :func:`oscillator.balance.frf.amplitude_scale`).
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return np.abs(Phi).T @ (np.abs(Q) / (mass * wr * wr))


def _pow2(m: np.ndarray) -> np.ndarray:
    """Power of two near ``m`` (1 where ``m`` is 0 or not finite)."""
    m = np.asarray(m, dtype=float)
    ok = np.isfinite(m) & (m > 0)
    return np.where(ok, np.ldexp(1.0, np.frexp(np.where(ok, m, 1.0))[1]), 1.0)


def cycle_energy(z, f, weights=1.0) -> np.ndarray:
    """Energy per cycle ``pi sum(w Im(conj(z) f))`` over the last axis [J].

    ``z`` [m] and ``f`` [N] complex amplitudes (harmonic ``h`` weighted by
    ``w = h``).  Formed with power-of-two scales of ``z`` and ``f`` (exact,
    so the value is the plain sum's to the last bit): no overflow of the
    products unless the energy itself exceeds the floats (then inf).  Where
    that scaled-up value is zero within rounding (a stuck contact, ``f = k z``,
    at amplitudes of 1e200) it is 0, not the overflowed rounding noise.
    """
    z = np.asarray(z, dtype=complex)
    f = np.asarray(f, dtype=complex)
    with np.errstate(over="ignore", invalid="ignore"):
        sz = _pow2(np.max(np.abs(z), axis=-1))
        sf = _pow2(np.max(np.abs(f), axis=-1))
        zs = z / sz[..., None]
        fs = f / sf[..., None]
        inner = np.sum(weights * np.imag(np.conj(zs) * fs), axis=-1)
        e = math.pi * inner * sz * sf
        noise = np.abs(inner) <= 64.0 * np.finfo(float).eps * np.sum(np.abs(weights * zs * fs), axis=-1)
        return np.where(~np.isfinite(e) & noise, 0.0, e)


def amplitude_scale(us, static, what: str) -> float:
    """Power of two ``c`` that brings the unknowns of a balance problem to order one.

    Coulomb friction with a linear structure is homogeneous: forcing and slip
    limit scaled together scale the response, so a model can ask for
    dimensionless amplitudes ``k |z| / (mu n)`` of 1e150 or 1e-150 (forcing
    or friction far out of proportion).  The balances then solve for
    ``x / c`` with residuals ``R / c`` (the same Newton iterates, exactly, as
    ``c`` is a power of two) so that no square or norm of the unknowns
    overflows or underflows.  ``c = 1`` for amplitudes within
    ``2**+-SCALE_BAND`` (results there are unchanged to the last bit).

    Parameters
    ----------
    us : float or ndarray
        Scale of the unknowns per coordinate (``k / (mu n)``, 1 for metres).
    static : float or ndarray
        Static linear response per coordinate [m] (``sum_r |phi_r| |Q_r| / (m_r w_r^2)``).
        The amplitude is ``max(us * static)``, formed in logarithms (no overflow).
    what : str
        Names the parameters in the error.

    Returns
    -------
    float
        ``c``; 1 for a zero response; 0 when the amplitude is below
        ``2**-SCALE_FLOOR`` (no scale is representable: the caller decides).

    Raises
    ------
    FrictionInputError
        If the amplitude is not finite or above ``2**SCALE_LIMIT``.
    """
    us = np.asarray(us, dtype=float)
    static = np.asarray(static, dtype=float)
    if not (np.all(np.isfinite(us)) and np.all(np.isfinite(static))):
        raise FrictionInputError(f"{what} must give a finite linear response, got a dimensionless "
                                 "scale or static response that overflows")
    with np.errstate(divide="ignore"):
        lg = np.log2(np.abs(us)) + np.log2(np.abs(static))
    lg = lg[np.isfinite(lg)]
    if lg.size == 0:
        return 1.0
    L = float(np.max(lg))
    if L > SCALE_LIMIT:
        raise FrictionInputError(
            f"{what} must give a linear response below 2**{SCALE_LIMIT} (1e301) [m], or [k |z| / (mu n)] "
            f"with friction, got about 10**{L * math.log10(2.0):.0f} (forcing too large, or mu n too small)")
    if L < -SCALE_FLOOR:
        return 0.0
    if abs(L) <= SCALE_BAND:
        return 1.0
    return math.ldexp(1.0, int(round(L)))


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
    on_point = getattr(prob, "on_point", None)
    br = trace_branch(prob, r0.x, f, y_scale=prob.y_scale, tol=tol, on_point=on_point)
    args = (np.array([p.x for p in br.points]), [p.residual for p in br.points],
            [p.iterations for p in br.points], True, [p.on_grid for p in br.points])
    pts = prob.points(*args, exponents=[p.extra for p in br.points]) if on_point else prob.points(*args)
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


def _amp2(x: np.ndarray, rows: np.ndarray) -> float:
    a = rows @ x
    return float(a @ a)


def find_peaks(prob: FRFProblem, br: Branch, tol: float, refine: bool) -> List[Peak]:
    """Local maxima of ``|X|^2`` along the branch (not at its ends), refined by :func:`refine_peak`."""
    ix = prob.amp_rows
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
    rows = prob.amp_rows
    s = p0.sigma
    c = p0.t / s
    x0 = p0.x
    s_end = float(c @ (p1.x - x0))
    if not s_end > 0:
        return None
    cache = {}

    def solve(sig):
        if cache:  # predictor: along the tangent from the nearest solution so far
            near = min(cache, key=lambda v: abs(v - sig))
            xn, dxn = cache[near]
            guess = xn + dxn * ((sig - near) / float(c @ dxn))
        else:
            w = sig / s_end
            guess = (1.0 - w) * x0 + w * p1.x
        r = newton(prob, guess, constraint=c, target=float(c @ x0 + sig), tol=tol, maxit=20)
        if not r.success:
            raise RuntimeError(r.message)
        t = tangent(r.J, s, p0.t)
        dx = t * s
        cache[sig] = (r.x, dx)
        return 2.0 * float((rows @ r.x) @ (rows @ dx))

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
    return cache[sig][0]
