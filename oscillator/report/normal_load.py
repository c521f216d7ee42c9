"""Report section "Variable normal load and separation": the 3D-contact benchmark (issue 14).

The benchmark model ``table1_3d.json`` (package data: :func:`oscillator.model.example_path`;
Table 1 with normal components ``phi_z = (0.4, -0.3)`` of the mode shapes at a 3D contact,
``kn = 40`` N/m; ``docs/mhb.md``, "Structures with 3D contacts") has a normal load ``n(t) = max(0, n0 + kn u_z(t))`` that follows
the motion, and the contact opens during part of the cycle near the resonances for small
preloads ``n0``.  :func:`normal_load_study` computes, into the report directory,

* the frequency responses (``|X_1|`` of the contact's ``x``) for several preloads by the
  multi-harmonic balance (:func:`oscillator.multi_harmonic_balance`, ``H >= 7``, AFT of the
  exact 3D law) and, as markers, by direct time integration of the same model
  (:func:`oscillator.time_integrate_contacts`, from the MHB point), with ``|MHB/TI - 1|``
  checked against :data:`NORMAL_LOAD_TOLERANCE` (0.5 %, the issue's figure);
* the fraction of the cycle the contact is open along each response
  (:attr:`oscillator.balance.results.MHBPoint.open_fraction`, and the fraction of time steps
  with ``n = 0`` of each time integration);
* the preload minimising the peak ``|X_1|`` over the band (:func:`optimal_preload`,
  :mod:`oscillator.report.normal_load_optimum`: a coarse log-spaced scan brackets the minimum,
  Brent's bounded method refines it; the result is checked against the scan);
* co-simulation points through the hook ``cosim`` (:data:`Cosim3D`; the report passes
  :class:`oscillator.report.normal_load_cosim.FMUCosim3D`: the 3D FMU pair, Gauss-Seidel, from the
  MHB point) at ``settings.cosim_freqs`` for the ``settings.cosim_preloads`` smallest preloads,
  against the time integration there (:data:`~oscillator.report.normal_load_cosim.COSIM3D_TOLERANCE`),
  with their open fraction beside the MHB's.

Files: ``normal_load.png``, ``normal_load_frf.csv``, ``normal_load_ti.csv``,
``normal_load_optimum.csv``, ``normal_load_cosim.csv`` (with co-simulation points).  :meth:`NormalLoadStudy.section` is the report section,
:meth:`NormalLoadStudy.checks` the ``summary.json`` entries.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from contact import FrictionInputError

from ..balance.multi import mhb_point, multi_harmonic_balance
from ..balance.results import MHBResult
from ..model.contacts import ModalContact
from ..model.examples import example_path
from ..model.system import ModalSystem
from ..timeint.contacts import time_integrate_contacts
from .compare import Comparison, compare_frf_ti
from .csvfile import save_png, write_csv
from .normal_load_cosim import COSIM3D_TOLERANCE, COSIM_COLUMNS, cosim_checks, cosim_ok, cosim_row, cosim_table
from .normal_load_optimum import PreloadOptimum, frf_peak, optimal_preload
from .rows import percent
from .sections import Figure, Section, Table
from .study import StudyProgress, section_checks, study_function

__all__ = ["MODEL", "PRELOADS", "NORMAL_LOAD_TOLERANCE", "COSIM3D_TOLERANCE", "Cosim3D", "StudySettings",
           "study_settings", "PreloadOptimum", "frf_peak", "optimal_preload", "NormalLoadStudy",
           "normal_load_study", "plot_normal_load"]

#: The benchmark model (package data, there in an installed package as in a checkout).
MODEL = example_path("table1_3d.json")
#: Preloads ``n0`` [N] of the frequency responses.
PRELOADS = (0.5, 1.0, 2.0, 4.0)
#: Tolerance of issue 14 on ``|MHB/TI - 1|`` of the x amplitude (H >= 7), openings included.
NORMAL_LOAD_TOLERANCE = 0.005
#: ``cosim(contact, freq_hz, mhb_point)`` -> a result with ``amp_x`` [m] and ``success`` (and
#: optionally ``open_fraction``, ``cycles``): one co-simulation of the benchmark at preload
#: ``contact.n0``; ``mhb_point`` is the MHB solution there (a possible start).  A ``describe()``
#: method, if any, is the section's description of the runs.
Cosim3D = Callable[[ModalContact, float, Any], Any]


@dataclass(frozen=True)
class StudySettings:
    """Grids and resolutions of the study (``quick`` or full, :func:`study_settings`)."""

    harmonics: int
    samples: int
    band: Tuple[float, float]
    step: float
    ti_step: float
    steps_per_period: int
    opt_step: float
    bounds: Tuple[float, float]
    n_scan: int
    xtol: float
    cosim_freqs: Tuple[float, ...]
    cosim_preloads: int = 0   # co-simulate the ... smallest preloads (0: all)

    def grid(self, step: float) -> np.ndarray:
        lo, hi = self.band
        return np.round(lo + step * np.arange(int(round((hi - lo) / step)) + 1), 10)


def study_settings(quick: bool) -> StudySettings:
    """The report's settings: ``quick`` H = 7, S = 256, 41 MHB and 17 TI frequencies per preload
    (0.8-1.6 Hz), a 5-point scan on 1-5 N, co-simulation at 3 frequencies of the smallest
    preload; full H = 9, S = 512, 161 and 41 frequencies, an 11-point scan on 0.5-8 N,
    co-simulation at 12 frequencies (0.9-1.45 Hz) of every preload (not 1.5 Hz: at n0 = 4 N the
    slip offset relaxes so slowly there that the time integration needs 8100 periods; measured).  The peaks are refined along the branch, so the grid of the
    optimisation (0.04 Hz quick, 0.01 Hz full) only has to catch every peak."""
    if quick:
        return StudySettings(7, 256, (0.8, 1.6), 0.02, 0.05, 1024, 0.04, (1.0, 5.0), 5, 0.05,
                             (0.95, 1.1, 1.25), 1)
    return StudySettings(9, 512, (0.8, 1.6), 0.005, 0.02, 2048, 0.01, (0.5, 8.0), 11, 1e-3,
                         tuple(np.round(np.arange(0.9, 1.4501, 0.05), 10)))


class _AllPoints:
    """An FRF as :func:`compare_frf_ti` sees it, with its peaks: ``at(f)`` is every converged
    point at ``f``, of the branch and ``extra`` (MHB solutions at the refined peaks)."""

    def __init__(self, r: MHBResult, label: float, extra: Sequence[Any] = ()) -> None:
        self.r = r
        self.normal_load = label
        self.extra = list(extra)

    def at(self, freq_hz: float) -> list:
        return [p for p in list(self.r.points) + self.extra
                if p.success and abs(p.freq_hz - freq_hz) <= 1e-9 * max(1.0, freq_hz)]

    def largest_at(self, freq_hz: float):
        """The largest-amplitude solution at ``freq_hz``, or None."""
        cands = self.at(freq_hz)
        return max(cands, key=lambda p: p.amp_x) if cands else None


def _view(system: ModalSystem, ct: ModalContact, r: MHBResult, s: StudySettings) -> _AllPoints:
    """The response with an MHB solution at each refined peak (from the nearest branch point)."""
    extra = []
    for pk in r.peaks:
        near = min((p for p in r.points if p.success), key=lambda p: abs(p.freq_hz - pk.freq_hz))
        extra.append(mhb_point(system, [ct], pk.freq_hz, harmonics=s.harmonics, samples=s.samples,
                               initial=near))
    return _AllPoints(r, float(ct.n0), extra)


def _ti_comparison(system: ModalSystem, ct: ModalContact, view: _AllPoints, freqs, spp: int) -> Comparison:
    """MHB vs TI (from the largest-amplitude MHB solution at each frequency) at ``freqs``."""

    def integrate(fr):
        return time_integrate_contacts(system, [ct], fr, steps_per_period=spp, initial=view.largest_at(fr))

    return compare_frf_ti(view, freqs, integrate)


def _ti_open(ti) -> float:
    """Fraction of the last period's time steps with ``n = 0`` (contact 0) [1]."""
    return float(np.mean(ti.f[:, 0, 2] <= 0.0))


@dataclass
class NormalLoadStudy:
    """Result of :func:`normal_load_study`.

    Attributes
    ----------
    settings : StudySettings
    preloads : list of float
        ``n0`` of ``frfs`` [N]; the last is the optimum's (when it was found).
    frfs : list of MHBResult
    views : list
        Per response, its solutions by frequency (``at(f)``, ``largest_at(f)``), the refined
        peaks included.
    comparisons : list of Comparison
        MHB vs TI per response (``rel_dev = MHB/TI - 1``).
    ti_open : list of ndarray
        Fraction of the time steps with ``n = 0`` of each time integration, per response.
    optimum : PreloadOptimum or None
    cosim_rows : list of list
        Rows of :data:`~oscillator.report.normal_load_cosim.COSIM_COLUMNS` (``n0``, frequency,
        TI and co-simulation ``|X_1|``, ``cosim/TI - 1``, open fraction by MHB and co-simulation,
        periods, periodic); empty without the ``cosim`` hook.
    cosim_errors : list of str
        Co-simulation points that raised (``n0``, frequency, the error).
    cosim_note : str
        The co-simulation setup (the hook's ``describe()``), or why it did not run.
    files : list of str
    seconds : float
    skipped : str
        Why the study did not run (empty if it ran).
    """

    settings: StudySettings
    preloads: List[float] = field(default_factory=list)
    frfs: List[MHBResult] = field(default_factory=list, repr=False)
    views: List[_AllPoints] = field(default_factory=list, repr=False)
    comparisons: List[Comparison] = field(default_factory=list, repr=False)
    ti_open: List[np.ndarray] = field(default_factory=list, repr=False)
    optimum: Optional[PreloadOptimum] = None
    cosim_rows: List[list] = field(default_factory=list)
    cosim_errors: List[str] = field(default_factory=list)
    cosim_note: str = ""
    cosim_skipped: str = ""
    files: List[str] = field(default_factory=list)
    seconds: float = 0.0
    skipped: str = ""

    def labels(self) -> List[str]:
        n_opt = len(self.preloads) - (1 if self.optimum is not None else 0)
        return [f"{n:g}" if i < n_opt else f"{n:.4g} (optimum)" for i, n in enumerate(self.preloads)]

    def _legend(self, i: int) -> str:
        k = self.labels()[i]
        return f"n0 = {k.replace(' (optimum)', ' N (optimum)')}" if "optimum" in k else f"n0 = {k} N"

    @property
    def max_rel_dev(self) -> Dict[str, float]:
        """``n0 label -> max |MHB/TI - 1|`` (NaN if the MHB has no solution at a TI frequency)."""
        return {k: (c.max_abs_rel_dev if np.all(np.isfinite(c.rel_dev)) else math.nan)
                for k, c in zip(self.labels(), self.comparisons)}

    @property
    def beyond_tolerance(self) -> Dict[str, float]:
        return {k: v for k, v in self.max_rel_dev.items() if not v <= NORMAL_LOAD_TOLERANCE}

    @property
    def max_open_fraction(self) -> Dict[str, float]:
        """``n0 label -> largest MHB open fraction along the response`` [1]."""
        return {k: float(np.nanmax(r.open_fractions(0))) for k, r in zip(self.labels(), self.frfs)}

    @property
    def ok(self) -> bool:
        """Ran, MHB within tolerance of TI everywhere, the optimum found and consistent, and every
        co-simulation point (if any) periodic and within tolerance of TI."""
        return bool(not self.skipped and not self.beyond_tolerance and self.optimum is not None
                    and self.optimum.success and all(c.success for c in self.comparisons)
                    and cosim_ok(self.cosim_rows, self.cosim_errors))

    def checks(self) -> dict:
        """The ``summary.json`` entries (``normal_load_*``)."""
        if self.skipped:
            return section_checks("normal_load", {"skipped": self.skipped})
        return section_checks("normal_load", dict(
            mhb_ti_max_rel_dev=self.max_rel_dev, beyond_tolerance=self.beyond_tolerance,
            max_open_fraction=self.max_open_fraction,
            optimum=self.optimum.to_dict() if self.optimum is not None else None,
            cosim=cosim_checks(self.cosim_rows, self.cosim_errors, self.cosim_note, self.cosim_skipped),
            ok=self.ok))

    def summary_line(self) -> str:
        if self.skipped:
            return f"Variable normal load and separation: not run ({self.skipped})."
        s = self.settings
        devs = ", ".join(f"n0 = {k}: {100 * v:.3f} %" for k, v in self.max_rel_dev.items())
        mo = self.max_open_fraction
        k_open = max(mo, key=mo.get)
        txt = (f"Variable normal load and separation (3D contact, benchmark table1_3d.json): MHB (H = "
               f"{s.harmonics}) vs time integration, largest |MHB/TI - 1| of the x amplitude per preload "
               f"{devs} (tolerance {100 * NORMAL_LOAD_TOLERANCE:.1f} %); the contact is open up to "
               f"{100 * mo[k_open]:.1f} % of the cycle (n0 = {k_open} N).")
        o = self.optimum
        if o is not None:
            txt += (f" Preload minimising the peak x amplitude: n0 = {o.n0:.4g} N (peak {o.peak_amp_x:.5g} m "
                    f"at {o.peak_freq_hz:.4f} Hz; consistent with the coarse scan: "
                    f"{'yes' if o.consistent else 'NO'}).")
        rows = self.cosim_rows
        if rows:
            txt += (f" Co-simulation of the 3D FMUs vs time integration at {len(rows)} points: largest "
                    f"|cosim/TI - 1| {100 * max(abs(r[4]) for r in rows):.3f} % (tolerance "
                    f"{100 * COSIM3D_TOLERANCE:.1f} %), "
                    f"open up to {100 * max(r[6] for r in rows):.1f} % of the cycle.")
        return txt

    def section(self) -> Section:
        """The report section."""
        return normal_load_section(self)


# ------------------------------------------------------------------ the study
def _cosim_rows(cosim: Cosim3D, s: StudySettings, cts: Sequence[ModalContact], views, comps,
                tick) -> Tuple[List[list], List[str]]:
    """The hook at ``s.cosim_freqs`` (on the MHB grid) for the ``s.cosim_preloads`` smallest
    preloads (0: all), against the TI there; ``(rows, errors)``."""
    order = sorted(range(len(cts)), key=lambda i: cts[i].n0)
    rows, errors = [], []
    for i in sorted(order[:s.cosim_preloads] if s.cosim_preloads else order):
        ct, view, c = cts[i], views[i], comps[i]
        for fr in _on_grid(s, s.cosim_freqs):
            j = int(np.argmin(np.abs(c.freq_hz - fr)))
            p = view.largest_at(float(fr))
            try:
                res = cosim(ct, float(fr), p)
            except Exception as exc:  # an FMU that fails is reported, the MHB and TI results stay
                errors.append(f"n0 = {ct.n0:g} N, {fr:g} Hz: {type(exc).__name__}: {str(exc)[:300]}")
                continue
            finally:
                tick()
            rows.append(cosim_row(ct.n0, fr, c.amp_x_ti[j], p, res))
    return rows, errors


def _on_grid(s: StudySettings, freqs) -> np.ndarray:
    """``freqs`` moved to the nearest frequencies of the MHB grid."""
    g = s.grid(s.step)
    return g[np.unique(np.abs(np.asarray(freqs, float)[:, None] - g[None, :]).argmin(axis=1))]


def _ti_freqs(s: StudySettings, r: MHBResult) -> np.ndarray:
    """The TI frequencies: the TI grid and the co-simulation frequencies (both moved onto the MHB
    grid) and the refined peaks."""
    f = np.concatenate([_on_grid(s, np.concatenate([s.grid(s.ti_step), s.cosim_freqs])),
                        [pk.freq_hz for pk in r.peaks]])
    return np.unique(f)


@study_function
def normal_load_study(out, *, quick: bool = False, model=MODEL, preloads: Sequence[float] = PRELOADS,
                      cosim: Optional[Cosim3D] = None, cosim_skipped: str = "", optimum: bool = True,
                      progress: Optional[StudyProgress] = None) -> NormalLoadStudy:
    """%(summary)s

    Parameters
    ----------
    %(out)s
    quick : bool
        Coarser settings (:func:`study_settings`; about 10 s on 2 cores).
    model : path
        The benchmark model file (default :data:`MODEL`); if it does not exist the study is
        skipped (``skipped`` says why).
    preloads : sequence of float
        ``n0`` of the responses [N], ``> 0``.
    cosim : callable, optional
        The co-simulation hook (:data:`Cosim3D`), at ``settings.cosim_freqs`` for the
        ``settings.cosim_preloads`` smallest preloads (0: all).
    cosim_skipped : str
        Without ``cosim``: why there is no co-simulation (default "no co-simulation hook given").
    optimum : bool
        Also find the preload minimising the peak (:func:`optimal_preload`).
    %(progress)s
    """
    t0 = time.perf_counter()
    s = study_settings(bool(quick))
    ns = [float(n) for n in preloads]
    if not ns or not all(n > 0 and math.isfinite(n) for n in ns):
        raise FrictionInputError(f"`preloads` must be finite numbers > 0, got {list(preloads)!r}")
    if not Path(model).is_file():
        return NormalLoadStudy(s, skipped=f"benchmark model {model} not found")
    system = ModalSystem.from_file(model)
    base = next((c for c in system.contacts if c.is_3d), None)
    if base is None:
        raise FrictionInputError(f"`model` must have a 3D contact (kn, n0), got {model}")
    total = [2 * len(ns) + 2 + (s.n_scan + 20 if optimum else 0)]
    done = [0]

    def tick(*_):
        done[0] += 1
        if progress is not None:
            progress(min(done[0], total[0] - 1), total[0])

    opt = None
    if optimum:
        opt = optimal_preload(system, base, s.grid(s.opt_step), harmonics=s.harmonics, samples=s.samples,
                              bounds=s.bounds, n_scan=s.n_scan, xtol=s.xtol, progress=tick)
        ns = ns + [opt.n0]
    cts = [base.with_preload(n) for n in ns]
    if cosim is not None:   # the co-simulation points, known once the optimum is
        total[0] += _on_grid(s, s.cosim_freqs).size * min(s.cosim_preloads or len(cts), len(cts))
    frfs, views, comps = [], [], []
    for ct in cts:
        frfs.append(multi_harmonic_balance(system, [ct], s.grid(s.step), harmonics=s.harmonics,
                                           samples=s.samples))
        views.append(_view(system, ct, frfs[-1], s))
        tick()
        comps.append(_ti_comparison(system, ct, views[-1], _ti_freqs(s, frfs[-1]), s.steps_per_period))
        tick()
    st = NormalLoadStudy(s, ns, frfs, views, comps, [np.array([_ti_open(t) for t in c.ti]) for c in comps],
                         opt)
    if cosim is not None:
        st.cosim_rows, st.cosim_errors = _cosim_rows(cosim, s, cts, views, comps, tick)
        st.cosim_note = cosim.describe() if hasattr(cosim, "describe") else "a co-simulation hook"
    else:
        st.cosim_skipped = cosim_skipped or "no co-simulation hook given"
        st.cosim_note = st.cosim_skipped
    st.files = _write_files(Path(out), st)
    st.seconds = time.perf_counter() - t0
    if progress is not None:
        progress(total[0], total[0])
    return st


FRF_COLUMNS = ["n0 [N]", "freq_hz [Hz]", "amp_x [m]", "amp_y [m]", "open_fraction [-]", "regime",
               "on_grid", "success"]
TI_COLUMNS = ["n0 [N]", "freq_hz [Hz]", "mhb_amp_x [m]", "ti_amp_x [m]", "mhb/ti-1 [-]",
              "mhb_open_fraction [-]", "ti_open_fraction [-]", "ti_periodic"]
OPTIMUM_COLUMNS = ["n0 [N]", "peak_amp_x [m]", "peak_freq_hz [Hz]", "in_scan"]


def _ti_rows(st: NormalLoadStudy) -> List[list]:
    rows = []
    for n, v, c, op in zip(st.preloads, st.views, st.comparisons, st.ti_open):
        for j, fr in enumerate(c.freq_hz):
            p = v.largest_at(float(fr))
            rows.append([n, float(fr), float(c.amp_x_hb[j]), float(c.amp_x_ti[j]), float(c.rel_dev[j]),
                         p.open_fraction[0] if p is not None else None, float(op[j]), bool(c.ti[j].success)])
    return rows


def _write_files(out: Path, st: NormalLoadStudy) -> List[str]:
    rows = [[n, p.freq_hz, p.amp_x, p.amp_y, p.open_fraction[0], p.regime, bool(p.on_grid), bool(p.success)]
            for n, r in zip(st.preloads, st.frfs) for p in r.points]
    files = [write_csv(out / "normal_load_frf.csv", FRF_COLUMNS, rows),
             write_csv(out / "normal_load_ti.csv", TI_COLUMNS, _ti_rows(st))]
    if st.optimum is not None:
        scan = {n for n, _, _ in st.optimum.scan}
        files.append(write_csv(out / "normal_load_optimum.csv", OPTIMUM_COLUMNS,
                               [[n, a, f, n in scan] for n, a, f in st.optimum.evaluations]))
    if st.cosim_rows:
        files.append(write_csv(out / "normal_load_cosim.csv", COSIM_COLUMNS, st.cosim_rows))
    files.append(save_png(plot_normal_load(st), out / "normal_load.png", dpi=110))
    return files


# ------------------------------------------------------------------ figure and section
def plot_normal_load(st: NormalLoadStudy):
    """Three panels: ``|X_1|`` by MHB (lines) and TI (circles) per preload, the open fraction
    along each response, and the peak ``|X_1|`` against the preload (scan, Brent, optimum).

    Returns a bare :class:`matplotlib.figure.Figure` (no pyplot).
    """
    from matplotlib import colormaps
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(15.0, 4.6))
    ax1, ax2, ax3 = (fig.add_subplot(1, 3, i) for i in (1, 2, 3))
    cmap = colormaps["tab10"]
    labels = st.labels()
    for i, (r, c, op) in enumerate(zip(st.frfs, st.comparisons, st.ti_open)):
        is_opt = "optimum" in labels[i]
        col = "black" if is_opt else cmap(i % 10)
        ls = "--" if is_opt else "-"
        lab = st._legend(i)
        ax1.plot(r.freq_hz, r.amp_x, color=col, ls=ls, lw=1.2, label=lab)
        ax1.plot(c.freq_hz, c.amp_x_ti, ls="none", marker="o", ms=4, mfc="none", mec=col)
        ax2.plot(r.freq_hz, 100 * r.open_fractions(0), color=col, ls=ls, lw=1.2, label=lab)
        ax2.plot(c.freq_hz, 100 * op, ls="none", marker="o", ms=4, mfc="none", mec=col)
    for row in st.cosim_rows:
        ax1.plot([row[1]], [row[3]], "kx", ms=7)
        ax2.plot([row[1]], [100 * row[6]], "kx", ms=7)
    ax1.plot([], [], "ko", mfc="none", ms=4, label="time integration")
    if st.cosim_rows:
        ax1.plot([], [], "kx", ms=7, label="co-simulation (3D FMUs)")
    ax1.set_xlabel("excitation frequency [Hz]")
    ax1.set_ylabel("x amplitude (fundamental) [m]")
    ax1.set_title(f"MHB (H = {st.settings.harmonics}, lines), time integration (o)"
                  + (", co-simulation (x)" if st.cosim_rows else ""), fontsize=10)
    ax2.set_xlabel("excitation frequency [Hz]")
    ax2.set_ylabel("contact open [% of the cycle]")
    ax2.set_title("fraction of the cycle with n = 0", fontsize=10)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    o = st.optimum
    if o is not None:
        ev = np.array(o.evaluations)
        sc = np.array(o.scan)
        ax3.plot(ev[:, 0], ev[:, 1], "-", color="0.6", lw=0.8)
        ax3.plot(sc[:, 0], sc[:, 1], "s", ms=5, mfc="none", mec="tab:blue", label="coarse scan")
        ax3.plot(ev[:, 0], ev[:, 1], ".", color="tab:red", ms=4, label="Brent evaluations")
        ax3.plot([o.n0], [o.peak_amp_x], "k*", ms=11, label=f"optimum n0 = {o.n0:.3g} N")
        ax3.legend(fontsize=7)
    ax3.set_xlabel("preload n0 [N]")
    ax3.set_ylabel("peak x amplitude over the band [m]")
    ax3.set_title("peak against preload (MHB)", fontsize=10)
    ax3.grid(alpha=0.3, which="both")
    return fig


def normal_load_section(st: NormalLoadStudy) -> Section:
    """The section "Variable normal load and separation" of the report."""
    title = "Variable normal load and separation (3D contact)"
    if st.skipped:
        return Section("normal-load", title, [f"Not run: {st.skipped}."])
    s = st.settings
    text = [
        "The Table 1 oscillator with a 3D contact (the example model table1_3d.json: normal components "
        "(0.4, -0.3) of the mode shapes at the contact, normal stiffness kn = 40 N/m, k = 20 N/m, "
        "mu = 0.5): the normal load n(t) = max(0, n0 + kn u_z(t)) follows the motion, the slip limit "
        "is mu n(t) and the contact opens (zero force) while n = 0. The preload n0 is the parameter.",
        f"Lines: multi-harmonic balance (H = {s.harmonics}, S = {s.samples} AFT samples of the exact 3D "
        f"law, {s.step:g} Hz grid, peaks refined); circles: direct time integration of the same model "
        f"({s.steps_per_period} steps per period, to its periodic state from the MHB point). Tolerance "
        f"on |MHB/TI - 1| of the x amplitude: {100 * NORMAL_LOAD_TOLERANCE:.1f} % (issue 14). The open "
        f"fraction is the fraction of the AFT samples (MHB) or time steps (TI) with n = 0.",
        "The preload minimising the peak x amplitude over the band: a coarse log-spaced scan brackets "
        "the minimum, Brent's bounded method refines it (each evaluation a full MHB response on a "
        f"{s.opt_step:g} Hz grid with refined peaks); its response is the dashed black curve.",
        _cosim_text(st)]
    rows = []
    for k, r, c, op in zip(st.labels(), st.frfs, st.comparisons, st.ti_open):
        amp, fpk = frf_peak(r)
        rows.append([k, fpk, amp, percent(np.nanmax(r.open_fractions(0))), percent(np.max(op)),
                     int(c.freq_hz.size), percent(c.max_abs_rel_dev), c.freq_at_max,
                     bool(c.max_abs_rel_dev <= NORMAL_LOAD_TOLERANCE)])
    tables = [Table("Per preload: peak, largest open fraction, MHB vs time integration (percent; "
                    "normal_load_ti.csv holds fractions)",
                    ["n0 [N]", "peak [Hz]", "peak |X1| [m]", "open max (MHB) [%]", "open max (TI) [%]",
                     "TI points", "max |MHB/TI-1| [%]", "at [Hz]", f"<= {100 * NORMAL_LOAD_TOLERANCE:.1f} %"],
                    rows, "normal_load_ti.csv")]
    o = st.optimum
    if o is not None:
        tables.append(Table(
            f"Preload minimising the peak: {o.message}; Brent's interval {o.bracket[0]:.4g}-{o.bracket[1]:.4g} "
            f"N; consistent with the coarse scan (inside the bracket, peak not above the scan's "
            f"smallest): {'yes' if o.consistent else 'NO'}",
            ["n0 [N]", "peak |X1| [m]", "peak [Hz]", "scan point"],
            [[n, a, f, n in {x for x, _, _ in o.scan}] for n, a, f in o.evaluations] +
            [[f"optimum {o.n0:.6g}", o.peak_amp_x, o.peak_freq_hz, None]], "normal_load_optimum.csv"))
    if st.cosim_rows:
        tables.append(cosim_table(st.cosim_rows))
    return Section("normal-load", title, text, [Figure("normal_load.png", "MHB (lines), time integration "
                   "(o) and co-simulation (x): the x amplitude and the open fraction; the peak against the "
                   "preload (data: normal_load_frf.csv, normal_load_ti.csv, normal_load_optimum.csv"
                   + (", normal_load_cosim.csv" if st.cosim_rows else "") + ").")], tables)


def _cosim_text(st: NormalLoadStudy) -> str:
    """The section's paragraph on the co-simulation points."""
    if st.cosim_skipped:
        return f"Co-simulation: not run ({st.cosim_skipped})."
    txt = (f"Co-simulation (crosses): {st.cosim_note}, at {len(st.cosim_rows)} points, against the time "
           f"integration at the same frequency (tolerance {100 * COSIM3D_TOLERANCE:.1f} % on |cosim/TI - 1| of "
           "the x amplitude, as for the 2D co-simulation; Gauss-Seidel, second order in the step, agrees with "
           "time integration to about 0.002 % at 1 Hz, n0 = 1 N, and to 0.01 % at most points here), while "
           "the first-order Jacobi scheme of fixed-step masters such as "
           "libcosim is 4.7 % off in the y amplitude there at 400 steps per period). The open fraction of "
           "the co-simulation is the fraction of its communication points with n = 0.")
    if st.cosim_errors:
        txt += " Failed points: " + "; ".join(st.cosim_errors) + "."
    return txt

