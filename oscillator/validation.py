"""Harmonic balance against direct time integration of the same model (Section 5.3).

:func:`compare_hb_ti` integrates the modal equations until periodic at a set of
frequencies and compares the fundamental of ``x(t)`` with the harmonic-balance
``|X|``.  Where the harmonic balance has several solutions at a frequency (a
folded response), the one closest to the time-integration result is used.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, List, Optional

import numpy as np

from contact import FrictionInputError

from .harmonic_balance import FRFResult, harmonic_balance, hb_point
from .modal import ModalSystem, resolve_contact
from .timeint import TimeIntResult, time_integrate

__all__ = ["Comparison", "compare_hb_ti"]


@dataclass
class Comparison:
    """HB vs TI at a set of frequencies for one contact.

    Attributes
    ----------
    normal_load : float or "stuck"
    freq_hz, amp_x_hb, amp_x_ti, amp_y_hb, amp_y_ti, rel_dev : ndarray, shape (M,)
        ``rel_dev = amp_x_hb / amp_x_ti - 1``.
    max_abs_rel_dev : float
    freq_at_max : float
    ti : list of TimeIntResult
    success : bool
        Every time integration became periodic.
    """

    normal_load: Any
    freq_hz: np.ndarray
    amp_x_hb: np.ndarray
    amp_x_ti: np.ndarray
    amp_y_hb: np.ndarray
    amp_y_ti: np.ndarray
    rel_dev: np.ndarray
    max_abs_rel_dev: float
    freq_at_max: float
    ti: List[TimeIntResult] = field(repr=False)
    success: bool = True

    def to_dict(self) -> dict:
        return {"normal_load": self.normal_load, "freq_hz": self.freq_hz.tolist(),
                "amp_x_hb": self.amp_x_hb.tolist(), "amp_x_ti": self.amp_x_ti.tolist(),
                "rel_dev": self.rel_dev.tolist(), "max_abs_rel_dev": self.max_abs_rel_dev,
                "freq_at_max": self.freq_at_max, "ti_periodic": self.success}


def compare_hb_ti(system: ModalSystem, contact: Any, freqs_hz, *, hb: Optional[FRFResult] = None,
                  provider=None, steps_per_period: int = 1024, tol: float = 1e-9,
                  progress: Optional[Callable[[int, int], None]] = None) -> Comparison:
    """Compare harmonic balance and time integration at ``freqs_hz``.

    Parameters
    ----------
    system, contact
        As for :func:`oscillator.harmonic_balance`.
    freqs_hz : array_like
        Frequencies [Hz].  If ``hb`` is given they should be on its grid (the
        grid solutions are used); otherwise the harmonic balance is traced over
        exactly these frequencies.
    hb : FRFResult, optional
        A harmonic-balance result to reuse.
    steps_per_period, tol
        Time-integration settings (see :func:`oscillator.time_integrate`).
    progress : callable, optional
        ``progress(i, m)`` after each time integration.
    """
    spec = resolve_contact(system, contact)
    f = np.asarray(freqs_hz, dtype=float).ravel()
    if f.size == 0:
        raise FrictionInputError("`freqs_hz` must not be empty")
    if hb is None:
        hb = harmonic_balance(system, spec, f, provider=provider)
    hx, hy, tx, ty, tis = [], [], [], [], []
    ok = True
    for i, fr in enumerate(f):
        ti = time_integrate(system, spec, float(fr), steps_per_period=steps_per_period, tol=tol)
        ok &= ti.success
        cands = hb.at(float(fr))
        if not cands:
            cands = [hb_point(system, spec, float(fr), provider=provider,
                              initial=np.array([ti.X, ti.Y]))]
        best = min(cands, key=lambda p: abs(p.amp_x - ti.amp_x))
        hx.append(best.amp_x)
        hy.append(best.amp_y)
        tx.append(ti.amp_x)
        ty.append(ti.amp_y)
        tis.append(ti)
        if progress is not None:
            progress(i + 1, f.size)
    hx, hy, tx, ty = map(np.array, (hx, hy, tx, ty))
    dev = hx / tx - 1.0
    j = int(np.argmax(np.abs(dev)))
    return Comparison(spec.label, f, hx, tx, hy, ty, dev, float(abs(dev[j])), float(f[j]), tis, bool(ok))
