"""The preload minimising the peak of a 3D contact's frequency response (MHB; issue 14).

Part of the report section "Variable normal load and separation"
(:mod:`oscillator.report.normal_load`, which re-exports these names):
:func:`frf_peak` of a response and :func:`optimal_preload`, a coarse log-spaced scan of
``n0 -> max_band |X_1|`` refined by Brent's bounded method, checked against the scan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np
from scipy.optimize import minimize_scalar

from contact import FrictionInputError
from contact.validation import check_int, check_scalar

from ..balance.multi import multi_harmonic_balance
from ..balance.results import MHBResult
from ..model.contacts import ModalContact
from ..model.system import ModalSystem

__all__ = ["PreloadOptimum", "frf_peak", "optimal_preload"]


def frf_peak(r: MHBResult) -> Tuple[float, float]:
    """``(max |X_1|, its frequency)`` over the band: refined peaks and converged grid points [m, Hz]."""
    best = (-1.0, math.nan)
    for pk in r.peaks:
        if pk.amp_x > best[0]:
            best = (float(pk.amp_x), float(pk.freq_hz))
    for p in r.points:
        if p.on_grid and p.success and p.amp_x > best[0]:
            best = (float(p.amp_x), float(p.freq_hz))
    return best


@dataclass
class PreloadOptimum:
    """Result of :func:`optimal_preload`.

    Attributes
    ----------
    n0 : float
        Brent's minimiser of the peak ``|X_1|`` [N].
    peak_amp_x, peak_freq_hz : float
        The peak there [m], [Hz].
    scan : list of (float, float, float)
        ``(n0, peak |X_1|, peak frequency)`` of the coarse scan.
    evaluations : list of (float, float, float)
        The same for every preload evaluated (scan and Brent), by increasing ``n0``.
    bracket : (float, float)
        The scan neighbours of the scan's minimum, Brent's interval [N].
    consistent : bool
        The optimum is inside the bracket, not at a bound of the scan, and its peak is not above
        the scan's smallest peak (the check against the coarse scan).
    success : bool
        ``consistent``, Brent converged and every evaluated response was complete.
    message : str
    """

    n0: float
    peak_amp_x: float
    peak_freq_hz: float
    scan: List[Tuple[float, float, float]]
    evaluations: List[Tuple[float, float, float]]
    bracket: Tuple[float, float]
    consistent: bool
    success: bool
    message: str

    def to_dict(self) -> dict:
        return {"n0": self.n0, "peak_amp_x": self.peak_amp_x, "peak_freq_hz": self.peak_freq_hz,
                "bracket": list(self.bracket), "consistent_with_scan": self.consistent,
                "evaluations": len(self.evaluations), "success": self.success, "message": self.message,
                "scan": [{"n0": n, "peak_amp_x": a, "peak_freq_hz": f} for n, a, f in self.scan]}


def optimal_preload(system: ModalSystem, contact: ModalContact, freqs_hz, *, harmonics: int = 7,
                    samples: int = 256, bounds=(1.0, 5.0), n_scan: int = 5, xtol: float = 0.05,
                    progress: Optional[Callable[[int, int], None]] = None) -> PreloadOptimum:
    """Preload ``n0`` of a 3D contact that minimises the peak ``|X_1|`` over a band (MHB).

    ``n0 -> max_band |X_1|`` (each value a multi-harmonic balance response with refined peaks,
    :func:`frf_peak`) is scanned at ``n_scan`` log-spaced preloads in ``bounds``; Brent's bounded
    method refines the minimum between the scan neighbours of the scan's minimum to ``xtol`` [N].

    Parameters
    ----------
    system : ModalSystem
    contact : ModalContact
        A 3D contact (its ``n0`` is replaced).
    freqs_hz : array_like
        The band's grid [Hz].
    harmonics, samples : int
        MHB settings.
    bounds : (float, float)
        Scan interval [N], ``0 < lo < hi``.
    n_scan : int
        Scan points, ``>= 3``.
    xtol : float
        Tolerance on ``n0`` [N].
    progress : callable, optional
        ``progress(i, n)`` after each evaluation (``n`` an estimate until the end).
    """
    if not isinstance(contact, ModalContact) or not contact.is_3d:
        raise FrictionInputError(f"`contact` must be a 3D ModalContact (kn, n0), got {contact!r:.80}")
    if np.ndim(bounds) != 1 or len(bounds) != 2:
        raise FrictionInputError(f"`bounds` must be (lo, hi), got {bounds!r}")
    lo = check_scalar("bounds[0]", bounds[0], minimum=None)
    hi = check_scalar("bounds[1]", bounds[1], minimum=None)
    if not 0.0 < lo < hi:
        raise FrictionInputError(f"`bounds` must satisfy 0 < lo < hi, got {tuple(bounds)!r}")
    n_scan = check_int("n_scan", n_scan, 3)
    xtol = check_scalar("xtol", xtol, strict=True)
    f = np.asarray(freqs_hz, dtype=float)
    memo: Dict[float, Tuple[float, float, bool]] = {}
    total = n_scan + 20

    def peak(n0) -> float:
        n0 = float(n0)
        if n0 not in memo:
            r = multi_harmonic_balance(system, [contact.with_preload(n0)], f, harmonics=harmonics,
                                       samples=samples)
            memo[n0] = (*frf_peak(r), bool(r.success))
            if progress is not None:
                progress(min(len(memo), total - 1), total)
        return memo[n0][0]

    ns = np.geomspace(lo, hi, n_scan)
    vals = [peak(n) for n in ns]
    i = int(np.argmin(vals))
    bracket = (float(ns[max(i - 1, 0)]), float(ns[min(i + 1, n_scan - 1)]))
    res = minimize_scalar(peak, bounds=bracket, method="bounded", options={"xatol": xtol, "maxiter": 40})
    n_best = float(res.x)
    amp, fpk, _ = memo[n_best] if n_best in memo else (peak(n_best), *memo[n_best][1:])
    interior = 0 < i < n_scan - 1
    consistent = bool(interior and bracket[0] <= n_best <= bracket[1] and amp <= min(vals) * (1 + 1e-9))
    complete = all(v[2] for v in memo.values())
    success = bool(consistent and res.success and complete)
    msg = ("converged" if success else "minimum at a bound of the scan" if not interior else
           "Brent's optimum is above the scan's minimum" if not consistent else
           "a response was incomplete" if not complete else "Brent did not converge")
    if progress is not None:
        progress(total, total)
    return PreloadOptimum(n_best, float(amp), float(fpk), [(float(n), memo[float(n)][0], memo[float(n)][1])
                                                        for n in ns],
                          sorted((n, v[0], v[1]) for n, v in memo.items()), bracket, consistent, success, msg)
