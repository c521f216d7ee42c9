"""Harmonic balance against direct time integration of the same model (Section 5.3).

:func:`compare_hb_ti` integrates the modal equations until periodic at a set of frequencies and
compares the fundamental of ``x(t)`` with the harmonic-balance ``|X|``; :func:`compare_frf_ti`
does the same for any frequency response (single-term or multi-harmonic) and any time
integrator.  Where the harmonic balance has several solutions at a frequency (a folded response),
the one closest to the time-integration result is used.

For the report, :func:`comparison_tables` reads the same comparison (and co-simulation against
time integration) from the rows of the validation sweep, and :func:`mhb_check` repeats it with
multi-harmonic balance where single-term harmonic balance is beyond :data:`HB_TI_TOLERANCE`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence

import numpy as np

from contact import FrictionInputError

from ..balance.multi import multi_harmonic_balance
from ..balance.results import FRFResult
from ..balance.single import FIG8_LOADS, harmonic_balance, hb_point
from ..model.contacts import resolve_contact
from ..model.system import ModalSystem
from ..timeint.single import TimeIntResult, time_integrate
from .csvfile import write_csv
from .rows import index_rows, load_label, ok_rows, percent_columns

__all__ = ["Comparison", "compare_hb_ti", "compare_frf_ti", "HB_TI_TOLERANCE", "COSIM_TI_TOLERANCE",
           "ComparisonTables", "comparison_tables", "MHBCheck", "mhb_check", "MHB_CHECK_COLUMNS",
           "SUMMARY_TABLE_COLUMNS", "COSIM_TABLE_COLUMNS", "MHB_CHECK_TABLE_COLUMNS"]

#: Tolerance of the oscillator issue on |HB/TI - 1| (x amplitude), per load.
#: Single-term harmonic balance exceeds it at n = 2 near 1.04 Hz (4.5 %,
#: docs/table2.md; multi-harmonic balance with H >= 3 brings it to 0.14 %).
HB_TI_TOLERANCE = 0.02
#: Tolerance of the FMU issue on |cosim/TI - 1| at 400 steps per period.
COSIM_TI_TOLERANCE = 0.005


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


def compare_frf_ti(frf, freqs_hz, integrate: Callable[[float], Any], *, normal_load: Any = None,
                   fallback: Optional[Callable[[float, Any], Any]] = None,
                   progress: Optional[Callable[[int, int], None]] = None) -> Comparison:
    """Compare a frequency response with time integration at ``freqs_hz``.

    Parameters
    ----------
    frf
        A frequency response with ``at(freq_hz) -> [point, ...]`` (points with ``amp_x``,
        ``amp_y``): :class:`oscillator.FRFResult` or :class:`oscillator.MHBResult`.
    freqs_hz : array_like
        Frequencies [Hz], on the grid of ``frf``.
    integrate : callable
        ``integrate(freq_hz)`` -> a time-integration result (``amp_x``, ``amp_y``, ``success``).
    normal_load : optional
        Stored in the result (default ``frf.normal_load``).
    fallback : callable, optional
        ``fallback(freq_hz, ti)`` -> a point, used where ``frf`` has no solution at a frequency;
        without it the harmonic-balance amplitude is NaN there.
    progress : callable, optional
        ``progress(i, m)`` after each time integration.
    """
    f = np.asarray(freqs_hz, dtype=float).ravel()
    if f.size == 0:
        raise FrictionInputError("`freqs_hz` must not be empty")
    hx, hy, tx, ty, tis = [], [], [], [], []
    ok = True
    for i, fr in enumerate(f):
        ti = integrate(float(fr))
        ok &= bool(ti.success)
        cands = frf.at(float(fr))
        if not cands and fallback is not None:
            cands = [fallback(float(fr), ti)]
        best = min(cands, key=lambda p: abs(p.amp_x - ti.amp_x)) if cands else None
        hx.append(best.amp_x if best else math.nan)
        hy.append(best.amp_y if best else math.nan)
        tx.append(ti.amp_x)
        ty.append(ti.amp_y)
        tis.append(ti)
        if progress is not None:
            progress(i + 1, f.size)
    hx, hy, tx, ty = map(np.array, (hx, hy, tx, ty))
    dev = hx / tx - 1.0
    j = int(np.nanargmax(np.abs(dev)))
    return Comparison(frf.normal_load if normal_load is None else normal_load, f, hx, tx, hy, ty, dev,
                      float(abs(dev[j])), float(f[j]), tis, bool(ok))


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

    def integrate(fr):
        return time_integrate(system, spec, fr, steps_per_period=steps_per_period, tol=tol)

    def fallback(fr, ti):
        return hb_point(system, spec, fr, provider=provider, initial=np.array([ti.X, ti.Y]))

    return compare_frf_ti(hb, f, integrate, normal_load=spec.label, fallback=fallback, progress=progress)


# ------------------------------------------------------------------ the report's tables
COMPARISON_COLUMNS = ["normal_load [N]", "freq_hz [Hz]", "hb_amp_x [m]", "ti_amp_x [m]", "cosim_amp_x [m]",
                      "hb/ti-1 [-]", "cosim/ti-1 [-]", "tag"]
SUMMARY_COLUMNS = ["normal_load [N]", "TI points", "max |HB/TI-1|", "at [Hz]", f"<= {HB_TI_TOLERANCE:.0%}",
                   "cosim points", "max |cosim/TI-1|", "at [Hz]", f"<= {COSIM_TI_TOLERANCE:.1%}"]
MHB_CHECK_COLUMNS = ["normal_load [N]", "harmonics", "TI points", "max |MHB/TI-1|", "at [Hz]", "success"]
#: The report's tables of the same data: every deviation in percent (the CSV files: fractions).
SUMMARY_TABLE_COLUMNS = ["normal_load [N]", "TI points", "max |HB/TI-1| [%]", "at [Hz]",
                         f"<= {HB_TI_TOLERANCE:.0%}", "cosim points", "max |cosim/TI-1| [%]", "at [Hz]",
                         f"<= {COSIM_TI_TOLERANCE:.1%}"]
COSIM_TABLE_COLUMNS = ["normal_load [N]", "freq_hz [Hz]", "HB [m]", "TI [m]", "cosim [m]", "HB/TI-1 [%]",
                       "cosim/TI-1 [%]", "tag"]
MHB_CHECK_TABLE_COLUMNS = ["normal_load [N]", "harmonics", "TI points", "max |MHB/TI-1| [%]", "at [Hz]",
                           "success"]


@dataclass
class ComparisonTables:
    """HB vs TI vs co-simulation from the validation sweep (``comparison*.csv``).

    Attributes
    ----------
    rows : list of list
        ``comparison.csv``: every time-integration point (:data:`COMPARISON_COLUMNS`).
    summary : list of list
        ``comparison_summary.csv``: the largest deviations per load (:data:`SUMMARY_COLUMNS`).
    hb_ti_max_rel_dev, cosim_ti_max_rel_dev : dict
        ``load label -> max |HB/TI - 1|`` (NaN without TI points) and ``max |cosim/TI - 1|``
        (loads with co-simulation points only).
    files : list of str
    """

    rows: List[list]
    summary: List[list]
    hb_ti_max_rel_dev: Dict[str, float]
    cosim_ti_max_rel_dev: Dict[str, float]
    files: List[str]
    summary_head: List[str] = field(default_factory=lambda: list(SUMMARY_COLUMNS))

    @property
    def cosim_rows(self) -> List[list]:
        """The rows with a co-simulation point."""
        return [r for r in self.rows if r[4] is not None]

    def summary_table(self) -> List[list]:
        """:attr:`summary` as the report's table shows it (:data:`SUMMARY_TABLE_COLUMNS`: percent)."""
        return percent_columns(self.summary, (2, 6))

    def cosim_table(self) -> List[list]:
        """:attr:`cosim_rows` as the report's table shows it (:data:`COSIM_TABLE_COLUMNS`: percent)."""
        return percent_columns(self.cosim_rows, (5, 6))


def comparison_tables(out: Path, rows: List[dict], loads: Sequence = FIG8_LOADS) -> ComparisonTables:
    """Write ``comparison.csv`` and ``comparison_summary.csv`` from the sweep ``rows``."""
    idx = index_rows(rows)
    comp_rows, summary = [], []
    hb_dev: Dict[str, float] = {}
    co_dev: Dict[str, float] = {}
    for n in loads:
        lab = load_label(n)
        ti_rows = ok_rows(rows, "timeint", n)
        devs = [(abs(r["rel_dev_hb"]), r["freq_hz"]) for r in ti_rows if r["rel_dev_hb"] is not None]
        cdevs = []
        for r in ti_rows:
            c = idx.get(("cosim", n, round(float(r["freq_hz"]), 9)))
            cos_amp = dev_c = None
            if c is not None and c["status"] == "ok" and r["amp_x"]:
                cos_amp = c["amp_x"]
                dev_c = cos_amp / r["amp_x"] - 1.0
                cdevs.append((abs(dev_c), r["freq_hz"]))
            comp_rows.append([lab, r["freq_hz"], r["hb_amp_x"], r["amp_x"], cos_amp, r["rel_dev_hb"], dev_c,
                              r["tag"]])
        mx = max(devs) if devs else (math.nan, math.nan)
        cmx = max(cdevs) if cdevs else (None, None)
        hb_dev[lab] = mx[0]
        if cdevs:
            co_dev[lab] = cmx[0]
        summary.append([lab, len(devs), mx[0], mx[1], mx[0] <= HB_TI_TOLERANCE if devs else None,
                        len(cdevs), cmx[0], cmx[1], (cmx[0] <= COSIM_TI_TOLERANCE) if cdevs else None])
    f1 = write_csv(out / "comparison.csv", COMPARISON_COLUMNS, comp_rows)
    f2 = write_csv(out / "comparison_summary.csv", SUMMARY_COLUMNS, summary)
    return ComparisonTables(comp_rows, summary, hb_dev, co_dev, [f1, f2])


@dataclass
class MHBCheck:
    """Multi-harmonic balance against the sweep's time-integration points (``mhb_check.csv``).

    Attributes
    ----------
    max_rel_dev : dict
        ``load label -> max |MHB/TI - 1|``.
    rows : list of list
        :data:`MHB_CHECK_COLUMNS`.
    file : str
    harmonics : int
    """

    max_rel_dev: Dict[str, float]
    rows: List[list]
    file: str
    harmonics: int

    def table(self) -> List[list]:
        """:attr:`rows` as the report's table shows them (:data:`MHB_CHECK_TABLE_COLUMNS`: percent)."""
        return percent_columns(self.rows, (3,))


def mhb_check(out: Path, rows: List[dict], loads: Sequence[str], harmonics: int = 5,
              progress: Optional[Callable[[int, int], None]] = None) -> MHBCheck:
    """Multi-harmonic balance (``harmonics``) against the same time-integration points, for the
    loads (labels) where single-term harmonic balance is beyond :data:`HB_TI_TOLERANCE`;
    ``progress(i, n)`` after each load."""
    system = ModalSystem.yang_menq()
    res: Dict[str, float] = {}
    table = []
    for k, lab in enumerate(loads):
        if progress is not None:
            progress(k, len(loads))
        n = "stuck" if lab == "stuck" else float(lab)
        ti = sorted({round(float(r["freq_hz"]), 12): r for r in rows
                     if r["kind"] == "timeint" and r["normal_load"] == n and r["status"] == "ok"}.items())
        if not ti:
            continue
        f = np.array([k for k, _ in ti])
        a_ti = np.array([r["amp_x"] for _, r in ti])
        m = multi_harmonic_balance(system, n, f, harmonics=harmonics, refine_peaks=False)
        a = np.asarray(m.amp_x)[np.asarray(m.on_grid)]
        dev = np.abs(a / a_ti - 1.0)
        i = int(np.argmax(dev))
        res[lab] = float(dev[i])
        table.append([lab, harmonics, len(f), float(dev[i]), float(f[i]), bool(m.success)])
    if progress is not None:
        progress(len(loads), len(loads))
    name = write_csv(out / "mhb_check.csv", MHB_CHECK_COLUMNS, table)
    return MHBCheck(res, table, name, harmonics)
