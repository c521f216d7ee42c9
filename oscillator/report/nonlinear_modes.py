"""Report section "Nonlinear modes": EPMC backbones of Table 1 and of the 3D benchmark (issue 21).

:func:`nonlinear_modes_study` computes, into the report directory,

* the backbones (natural frequency [Hz] and modal damping ratio against the modal amplitude, the
  amplitude of the fundamental of ``q_K`` [m]) of both modes of the Table 1 oscillator
  (:meth:`oscillator.ModalSystem.yang_menq`, one 2D contact) for several normal loads
  (:data:`LOADS`, :data:`QUICK_LOADS`) by :func:`oscillator.nonlinear_mode`: the exact law by AFT
  with ``H = 5`` (the lines of the figure) and the single-term balance with the describing
  functions of Figure 8 (``method="df"``, the check's reference);
* the peaks of forced responses drawn on them: (i) each mode forced alone (1 N on ``q_K``, the
  other mode unforced) by the single-term harmonic balance of Figure 8
  (:func:`oscillator.balance.single.frequency_sweep`); the two modes of Table 1 move the contact
  on the straight lines ``(1, 1)`` and ``(1, -1)`` and the isotropic contact does not couple them
  there, so the forced response is one nonlinear mode and its peak must lie on that backbone:
  **the check**, ``|f_peak / f_backbone(a_peak) - 1| <=`` :data:`PEAK_TOLERANCE` (0.5 %, issue
  21) with ``f_backbone`` the single-term backbone solved at the peak's modal amplitude (measured:
  -0.21 % at n = 2 N, where ``D`` = 14 %, down to -0.03 % at 20 N: the peak of ``|X|`` lies
  slightly below the backbone, the more so the larger ``D``); (ii) the peaks of
  Figure 8 itself (both modes forced by 1 N in phase), drawn and listed but not checked: the other
  mode's off-resonant response is 14-85 % of the peak's modal amplitude there, which moves the
  contact on an ellipse and couples the modes through the contact (measured 0.05-4 % off the
  backbones);
* the backbone of both modes of the 3D benchmark (``table1_3d.json``, 3D contact with preload,
  ``H = 5``) with the fraction of the period the contact is open, and the peaks of each mode forced
  alone (:data:`FORCES_3D`) by multi-harmonic balance (``H = 5``) on it, checked with the same
  tolerance against the ``H = 5`` backbone at the peak's amplitude (measured: mode 1 +0.29 % /
  +0.31 % at F = 1 / 3 N, mode 2 +0.04 % / +0.06 %; the other mode takes part through the normal
  direction there, 13-17 % of ``|q_K|``).

The check fails when a backbone does not reach every amplitude or a single-mode peak (Table 1 or
3D) lies beyond the tolerance.  If the 3D model file is missing the section is not run (a failure of the report,
:func:`oscillator.report.reproduce._not_run`).  Files: ``nonlinear_modes.png``,
``nonlinear_modes_backbones.csv``, ``nonlinear_modes_peaks.csv``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from contact import FrictionInputError

from ..balance.multi import mhb_point, multi_harmonic_balance
from ..balance.nlmode import NonlinearMode, nonlinear_mode
from ..balance.results import FRFResult
from ..balance.single import frequency_grid, frequency_sweep, hb_point
from ..model.system import ModalSystem
from .csvfile import save_png, write_csv
from .normal_load import MODEL
from .rows import percent
from .sections import Figure, Section, Table
from .study import StudyProgress, section_checks, study_function

__all__ = ["TITLE", "PEAK_TOLERANCE", "LOADS", "QUICK_LOADS", "ModePeak", "NonlinearModesStudy",
           "nonlinear_modes_study", "plot_nonlinear_modes"]

TITLE = "Nonlinear modes"
#: Issue 21: a forced peak's frequency lies on the backbone within 0.5 % at its modal amplitude.
PEAK_TOLERANCE = 0.005
#: Normal loads [N] of the Table 1 backbones (full report) and of quick mode.
LOADS = (0.5, 2.0, 5.0, 10.0, 20.0)
QUICK_LOADS = (2.0, 5.0, 10.0)
#: Modal amplitudes [m] of the backbones (log grid, both ends).
AMPLITUDES = (1e-3, 10.0)
#: Modal forces [N] of the 3D benchmark's peaks (each mode forced alone), and their frequency step [Hz].
FORCES_3D = (1.0, 3.0)
STEP_3D = 0.005
HARMONICS = 5
SAMPLES = 128


@dataclass
class ModePeak:
    """A forced peak beside the backbone of its mode.

    Attributes
    ----------
    normal_load : float
        [N].
    mode : int
        The mode whose modal amplitude dominates at the peak (0-based).
    forcing : str
        ``"mode alone"`` (1 N on ``q_mode`` only: checked) or ``"figure 8"`` (both modes, as the paper).
    freq_hz : float
        Peak of ``|X|`` [Hz] (single-term harmonic balance, refined).
    amplitude, other_amplitude : float
        ``|q_mode|`` and the other mode's ``|q|`` at the peak [m].
    backbone_freq_hz, backbone_damping : float
        The single-term backbone at ``amplitude`` (interpolated in ``log a``).
    backbone_h5_freq_hz : float
        The ``H = 5`` AFT backbone there.
    refined : bool
        The peak was located between the grid frequencies (else it is a grid point).
    model : str
        ``"table1"`` (single-term forced response, 2D contact at ``normal_load``) or ``"table1_3d"``
        (multi-harmonic balance ``H = 5``, the 3D contact at its preload ``normal_load``; the
        backbone columns are then the ``H = 5`` backbone's).
    force : float
        The modal force on ``q_mode`` [N].
    """

    normal_load: float
    mode: int
    forcing: str
    freq_hz: float
    amplitude: float
    other_amplitude: float
    backbone_freq_hz: float
    backbone_damping: float
    backbone_h5_freq_hz: float
    refined: bool = True
    model: str = "table1"
    force: float = 1.0

    @property
    def rel_dev(self) -> float:
        """``f_peak / f_backbone - 1`` (single-term backbone)."""
        return self.freq_hz / self.backbone_freq_hz - 1.0

    @property
    def checked(self) -> bool:
        return self.forcing == "mode alone"

    @property
    def label(self) -> str:
        if self.model == "table1":
            return f"n = {self.normal_load:g} N, mode {self.mode + 1}"
        return f"3D benchmark, F = {self.force:g} N, mode {self.mode + 1}"


@dataclass
class NonlinearModesStudy:
    """Result of :func:`nonlinear_modes_study`.

    Attributes
    ----------
    loads : tuple of float
    backbones : dict
        ``(normal load, mode) -> NonlinearMode`` by AFT, ``H = 5`` (Table 1).
    backbones_df : dict
        The same by the single-term describing functions (the check's reference).
    backbones_3d : list of NonlinearMode
        Modes 1 and 2 of the 3D benchmark.
    peaks : list of ModePeak
    files : list of str
    seconds : float
    skipped : str
        Why the section could not run ("" if it ran).
    """

    loads: tuple
    backbones: Dict[tuple, NonlinearMode] = field(default_factory=dict, repr=False)
    backbones_df: Dict[tuple, NonlinearMode] = field(default_factory=dict, repr=False)
    backbones_3d: List[NonlinearMode] = field(default_factory=list, repr=False)
    peaks: List[ModePeak] = field(default_factory=list)
    files: List[str] = field(default_factory=list)
    seconds: float = 0.0
    skipped: str = ""

    @property
    def all_backbones(self) -> List[NonlinearMode]:
        return list(self.backbones.values()) + list(self.backbones_df.values()) + list(self.backbones_3d)

    @property
    def converged(self) -> bool:
        return bool(self.all_backbones) and all(m.success for m in self.all_backbones)

    @property
    def peak_rel_dev(self) -> Dict[str, float]:
        """``label -> f_peak / f_backbone - 1`` of the checked peaks (each mode forced alone)."""
        return {p.label: float(p.rel_dev) for p in self.peaks if p.checked}

    @property
    def figure8_peak_rel_dev(self) -> Dict[str, float]:
        """The same for the peaks of Figure 8 (both modes forced; not checked)."""
        return {p.label: float(p.rel_dev) for p in self.peaks if not p.checked}

    @property
    def beyond_tolerance(self) -> Dict[str, float]:
        return {k: v for k, v in self.peak_rel_dev.items() if not abs(v) <= PEAK_TOLERANCE}

    @property
    def max_open_fraction_3d(self) -> float:
        v = [p.open_fraction[0] for m in self.backbones_3d for p in m.points if p.open_fraction[0] is not None]
        return float(max(v)) if v else math.nan

    @property
    def ok(self) -> bool:
        """Every backbone converged at every amplitude, and every checked peak within the tolerance."""
        return bool(not self.skipped and self.converged and self.peak_rel_dev and not self.beyond_tolerance)

    def checks(self) -> dict:
        """The ``summary.json`` entries (``nonlinear_modes_*``)."""
        if self.skipped:
            return section_checks("nonlinear_modes", {"skipped": self.skipped})
        return section_checks("nonlinear_modes", {
            "peak_rel_dev": self.peak_rel_dev, "figure8_peak_rel_dev": self.figure8_peak_rel_dev,
            "beyond_tolerance": self.beyond_tolerance, "3d_max_open_fraction": self.max_open_fraction_3d,
            "ok": self.ok})

    def summary_line(self) -> str:
        if self.skipped:
            return f"{TITLE}: not run ({self.skipped})."
        chk = self.peak_rel_dev
        fig8 = self.figure8_peak_rel_dev
        worst = max(chk, key=lambda k: abs(chk[k])) if chk else None
        f8 = (f"{100 * min(abs(v) for v in fig8.values()):.2f}-{100 * max(abs(v) for v in fig8.values()):.2f} %"
              if fig8 else "none")
        return (f"{TITLE} (EPMC backbones of Table 1 at n = {', '.join(f'{n:g}' for n in self.loads)} N and of "
                f"the 3D benchmark): the forced peaks of each mode forced alone lie on its backbone (Table 1: the "
                f"single-term one; 3D: H = {HARMONICS}) within "
                f"{100 * abs(chk[worst]) if worst else math.nan:.3f} % (largest, {worst}; tolerance "
                f"{100 * PEAK_TOLERANCE:.1f} %): {'passed' if self.ok else 'FAILED'}; the peaks of Figure 8 "
                f"(both modes forced, not checked) lie {f8} off; the 3D contact is open up to "
                f"{100 * self.max_open_fraction_3d:.0f} % of the period on its backbones.")

    def section(self) -> Section:
        return nonlinear_modes_section(self)


# ------------------------------------------------------------------ the study
def _interp(m: NonlinearMode, a: float, what: str) -> float:
    """The backbone's ``what`` at modal amplitude ``a`` (a point of it: the study solves the backbone
    at every peak's amplitude; else linear in ``log a``; NaN outside)."""
    amp = m.modal_amplitude
    if amp.size < 2 or not amp[0] <= a <= amp[-1]:
        return math.nan
    return float(np.interp(math.log(a), np.log(amp), getattr(m, what)))


def _forced_peaks(system: ModalSystem, res: Sequence[FRFResult], forcing: str, only_mode: Optional[int],
                  loads: tuple) -> List[tuple]:
    """``(normal load, mode, forcing, peak frequency, |q| at the peak, refined)`` of the responses' peaks at
    ``loads`` (the modal amplitudes by :func:`hb_point` at the refined peak frequency)."""
    out = []
    for r in res:
        n = r.normal_load
        if isinstance(n, str) or float(n) not in loads:
            continue
        for pk in r.peaks:
            q = np.abs(hb_point(system, float(n), pk.freq_hz).modal_amplitudes)
            out.append((float(n), int(np.argmax(q)) if only_mode is None else only_mode, forcing,
                        float(pk.freq_hz), q, bool(pk.refined)))
    return out


def _amplitudes(pts: int, extra: Sequence[float]) -> np.ndarray:
    """The log grid of :data:`AMPLITUDES` with ``pts`` points, and the ``extra`` amplitudes (the
    peaks': the backbone is solved there, not interpolated)."""
    a = np.concatenate([np.geomspace(*AMPLITUDES, pts), [x for x in extra if AMPLITUDES[0] < x < AMPLITUDES[1]]])
    a = np.unique(a)
    return a[np.concatenate([[True], np.diff(np.log(a)) > 1e-9])]


@study_function
def nonlinear_modes_study(out, *, quick: bool = False, loads: Optional[Sequence[float]] = None, model=MODEL,
                          figure8: Optional[Sequence[FRFResult]] = None,
                          progress: Optional[StudyProgress] = None) -> NonlinearModesStudy:
    """%(summary)s

    Parameters
    ----------
    %(out)s
    quick : bool
        Fewer loads (:data:`QUICK_LOADS`, else :data:`LOADS`) and amplitudes.
    loads : sequence of float, optional
        Normal loads [N] instead.
    model : path
        The 3D benchmark model (default :data:`oscillator.report.normal_load.MODEL`); if missing the
        section is not run (``skipped`` says why).
    figure8 : sequence of FRFResult, optional
        The report's Figure 8 responses (their peaks are drawn); default: computed at ``loads``.
    %(progress)s
    """
    t0 = time.perf_counter()
    ls = tuple(float(n) for n in (loads if loads is not None else (QUICK_LOADS if quick else LOADS)))
    if not ls or not all(math.isfinite(n) and n > 0 for n in ls):
        raise FrictionInputError(f"`loads` must be finite normal loads > 0 [N], got {list(ls)!r}")
    st = NonlinearModesStudy(ls)
    if not Path(model).is_file():
        st.skipped = f"benchmark model {model} not found"
        st.seconds = time.perf_counter() - t0
        return st
    pts = 50 if quick else 100
    system = ModalSystem.yang_menq()
    total = 2 * len(ls) + system.n_modes + 2
    done = [0]

    def tick():
        done[0] += 1
        if progress is not None:
            progress(min(done[0], total - 1), total)

    grid = frequency_grid()
    found = []
    for K in range(system.n_modes):
        force = np.zeros(system.n_modes)
        force[K] = 1.0
        alone = dataclasses.replace(system, force_amplitude=force)
        found += _forced_peaks(alone, frequency_sweep(alone, ls, grid), "mode alone", K, ls)
        tick()
    fig8 = figure8 if figure8 is not None else frequency_sweep(system, ls, grid)
    found += _forced_peaks(system, fig8, "figure 8", None, ls)
    tick()
    for n in ls:
        for K in range(system.n_modes):
            amps = _amplitudes(pts, [q[K] for n_, K_, _, _, q, _ in found if (n_, K_) == (n, K)])
            st.backbones[(n, K)] = nonlinear_mode(system, K, amps, contacts=n, harmonics=HARMONICS,
                                                  samples=SAMPLES)
            st.backbones_df[(n, K)] = nonlinear_mode(system, K, amps, contacts=n, harmonics=1, method="df")
            tick()
    for n, K, forcing, f, q, refined in found:
        df, h5 = st.backbones_df[(n, K)], st.backbones[(n, K)]
        st.peaks.append(ModePeak(n, K, forcing, f, float(q[K]), float(np.delete(q, K).max()),
                                 _interp(df, q[K], "freq_hz"), _interp(df, q[K], "damping_ratio"),
                                 _interp(h5, q[K], "freq_hz"), refined))
    s3 = ModalSystem.from_file(model)
    st.backbones_3d = [_backbone_3d(s3, K, pts, st) for K in range(s3.n_modes)]
    tick()
    st.files = _write_files(Path(out), st)
    st.seconds = time.perf_counter() - t0
    if progress is not None:
        progress(total, total)
    return st


def _backbone_3d(s3: ModalSystem, K: int, pts: int, st: NonlinearModesStudy) -> NonlinearMode:
    """Mode ``K`` of the 3D benchmark: its backbone, and the peaks of ``q_K`` forced alone by each of
    :data:`FORCES_3D` (multi-harmonic balance over the backbone's band) on it (``st.peaks``)."""
    kw = dict(harmonics=HARMONICS, samples=SAMPLES)
    bb = nonlinear_mode(s3, K, _amplitudes(pts, []), **kw)
    if not bb.points:
        return bb
    lo, hi = 0.97 * float(np.min(bb.freq_hz)), 1.03 * bb.linear_freq_hz
    grid = np.round(np.arange(lo, hi, STEP_3D), 6)
    found = []
    for F in FORCES_3D:
        force = np.zeros(s3.n_modes)
        force[K] = F
        alone = dataclasses.replace(s3, force_amplitude=force)
        for pk in multi_harmonic_balance(alone, None, grid, **kw).peaks:
            p = mhb_point(alone, None, pk.freq_hz, **kw)
            q = np.abs(p.modal_harmonics[1]) if p.success else np.full(s3.n_modes, math.nan)
            found.append((F, float(pk.freq_hz), q, bool(pk.refined)))
    bb = nonlinear_mode(s3, K, _amplitudes(pts, [q[K] for _, _, q, _ in found if math.isfinite(q[K])]), **kw)
    n0 = float(s3.contacts[0].n0) if s3.contacts and s3.contacts[0].is_3d else math.nan
    for F, f, q, refined in found:
        fb = _interp(bb, q[K], "freq_hz") if math.isfinite(q[K]) else math.nan
        st.peaks.append(ModePeak(n0, K, "mode alone", f, float(q[K]), float(np.delete(q, K).max()), fb,
                                 _interp(bb, q[K], "damping_ratio") if math.isfinite(q[K]) else math.nan, fb,
                                 refined, "table1_3d", F))
    return bb


BACKBONE_COLUMNS = ["model", "normal_load [N]", "mode", "method", "modal_amplitude [m]", "freq_hz [Hz]",
                    "damping_ratio [-]", "energy_per_cycle [J]", "regime", "open_fraction [-]", "success"]
PEAK_COLUMNS = ["model", "normal_load [N]", "mode", "forcing", "force [N]", "peak_freq_hz [Hz]", "modal_amplitude [m]",
                "other_mode_amplitude [m]", "backbone_freq_hz [Hz]", "backbone_damping_ratio [-]",
                "peak/backbone-1 [-]", "backbone_h5_freq_hz [Hz]", "refined", "checked"]


def _backbone_rows(name: str, n, m: NonlinearMode, method: str) -> List[list]:
    return [[name, n, m.mode + 1, method, p.modal_amplitude, p.freq_hz, p.damping_ratio, p.energy_per_cycle,
             "/".join(p.contact_regimes), p.open_fraction[0] if p.open_fraction[0] is not None else "",
             bool(p.success)] for p in m.points]


def _write_files(out: Path, st: NonlinearModesStudy) -> List[str]:
    rows = []
    for (n, _K), m in st.backbones.items():
        rows += _backbone_rows("table1", n, m, f"AFT H={m.harmonics}")
    for (n, _K), m in st.backbones_df.items():
        rows += _backbone_rows("table1", n, m, "DF H=1")
    for m in st.backbones_3d:
        rows += _backbone_rows("table1_3d", "", m, f"AFT H={m.harmonics}")
    peaks = [[p.model, p.normal_load, p.mode + 1, p.forcing, p.force, p.freq_hz, p.amplitude, p.other_amplitude,
              p.backbone_freq_hz, p.backbone_damping, p.rel_dev, p.backbone_h5_freq_hz, p.refined, p.checked] for p in st.peaks]
    return [write_csv(out / "nonlinear_modes_backbones.csv", BACKBONE_COLUMNS, rows),
            write_csv(out / "nonlinear_modes_peaks.csv", PEAK_COLUMNS, peaks),
            save_png(plot_nonlinear_modes(st), out / "nonlinear_modes.png", dpi=110)]


# ------------------------------------------------------------------ figure and section
def _pct(v: float) -> str:
    return f"{100 * v:.2f} %" if math.isfinite(v) else "n/a"


def plot_nonlinear_modes(st: NonlinearModesStudy):
    """Four panels: Table 1's backbones (frequency, damping ratio vs modal amplitude; mode 1 solid,
    mode 2 dashed, a colour per load) with the forced peaks (filled: each mode forced alone, open
    squares: Figure 8); the 3D benchmark's backbones and its open fraction.

    Returns a bare :class:`matplotlib.figure.Figure` (no pyplot).
    """
    from matplotlib import colormaps
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(12.0, 8.6))
    fig.subplots_adjust(hspace=0.3, wspace=0.3)
    ax = [fig.add_subplot(2, 2, i) for i in range(1, 5)]
    cmap = colormaps["tab10"]
    col = {n: cmap(i % 10) for i, n in enumerate(st.loads)}
    for (n, K), m in st.backbones.items():
        ls = "-" if K == 0 else "--"
        lab = f"n = {n:g} N" if K == 0 else None
        ax[0].semilogx(m.modal_amplitude, m.freq_hz, ls, color=col[n], lw=1.3, label=lab)
        ax[1].semilogx(m.modal_amplitude, 100 * m.damping_ratio, ls, color=col[n], lw=1.3, label=lab)
    for p in st.peaks:
        if p.model != "table1":   # the 3D benchmark's: on its panels
            ax[2].plot(p.amplitude, p.freq_hz, ls="none", ms=6, marker="o", mfc="k", mec="k")
            ax[3].plot(p.amplitude, 100 * p.backbone_damping, ls="none", ms=6, marker="o", mfc="k", mec="k")
            continue
        kw = (dict(marker="o", mfc=col[p.normal_load]) if p.checked else dict(marker="s", mfc="none"))
        ax[0].plot(p.amplitude, p.freq_hz, ls="none", ms=6, mec=col[p.normal_load], **kw)
        ax[1].plot(p.amplitude, 100 * p.backbone_damping, ls="none", ms=6, mec=col[p.normal_load], **kw)
    ax[0].plot([], [], "k-", label="mode 1")
    ax[0].plot([], [], "k--", label="mode 2")
    ax[0].plot([], [], "ko", label="peak, mode forced alone")
    ax[0].plot([], [], "ks", mfc="none", label="peak of Figure 8")
    ax[0].set_title(f"Table 1: backbones (EPMC, H = {HARMONICS}) and forced peaks", fontsize=10)
    ax[1].set_title("Table 1: modal damping ratio (peaks at their amplitude)", fontsize=10)
    ax[0].set_ylabel("frequency [Hz]")
    ax[1].set_ylabel("modal damping ratio [%]")
    twin = ax[3].twinx()
    for m, ls in zip(st.backbones_3d, ("-", "--")):
        ax[2].semilogx(m.modal_amplitude, m.freq_hz, "k" + ls, lw=1.3, label=f"mode {m.mode + 1}")
        ax[3].semilogx(m.modal_amplitude, 100 * m.damping_ratio, "k" + ls, lw=1.3, label=f"mode {m.mode + 1}: D")
        ax[3].semilogx(m.modal_amplitude, 100 * m.decay_damping_ratio, color="0.6", ls=ls, lw=1.0,
                       label=f"mode {m.mode + 1}: D_E (free decay)")
        of = [p.open_fraction[0] or 0.0 for p in m.points]
        twin.semilogx(m.modal_amplitude, 100 * np.array(of), "C3" + ls, lw=1.3, label=f"mode {m.mode + 1}: open")
    ax[2].plot([], [], "ko", label=f"MHB peak, mode forced alone (F = {', '.join(f'{F:g}' for F in FORCES_3D)} N)")
    ax[2].set_title(f"3D benchmark (table1_3d.json): backbones (EPMC, H = {HARMONICS})", fontsize=10)
    ax[2].set_ylabel("frequency [Hz]")
    ax[3].set_title("3D benchmark: damping ratio D (black), free decay's D_E (gray), open fraction (red)",
                    fontsize=9)
    ax[3].set_ylabel("modal damping ratio [%]")
    twin.set_ylabel("open fraction of the period [%]", color="C3")
    twin.legend(fontsize=7, loc="center right")
    for a in ax:
        a.set_xlabel("modal amplitude |q_K| (fundamental) [m]")
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7)
    return fig


def nonlinear_modes_section(st: NonlinearModesStudy) -> Section:
    """The section "Nonlinear modes" of the report."""
    if st.skipped:
        return Section("nonlinear-modes", TITLE, [f"Not run: {st.skipped}."])
    checked = [p for p in st.peaks if p.checked and p.model == "table1"]
    worst = max(checked, key=lambda p: abs(p.rel_dev)) if checked else None
    h5 = max((abs(p.backbone_h5_freq_hz / p.backbone_freq_hz - 1) for p in checked), default=math.nan)
    p3 = [p for p in st.peaks if p.model != "table1"]
    d3 = {K: [abs(p.rel_dev) for p in p3 if p.mode == K] for K in sorted({p.mode for p in p3})}
    f8 = [abs(v) for v in st.figure8_peak_rel_dev.values()]
    lo8, hi8 = (min(f8), max(f8)) if f8 else (math.nan, math.nan)
    text = [
        "The backbone of a friction-damped mode: its natural frequency and modal damping ratio against "
        "the modal amplitude (the fundamental of q_K), by the extended periodic motion concept (EPMC, "
        "Krack 2015; oscillator.nonlinear_mode, docs/nlmode.md): harmonic balance of the autonomous "
        "system with an artificial negative damping -xi M q' that makes the damped free motion periodic, "
        f"D = xi / (2 omega). Lines: the exact contact law by AFT with H = {HARMONICS} harmonics "
        f"({SAMPLES} samples); Table 1 at the normal loads n = {', '.join(f'{n:g}' for n in st.loads)} N, "
        "and both modes of the 3D benchmark (table1_3d.json: a 3D contact with preload and normal "
        "stiffness), whose contact opens during part of the period at large amplitudes.",
        "Forced peaks (single-term harmonic balance, the describing functions of Figure 8) drawn on the "
        "backbones at their modal amplitude: filled circles, each mode forced alone (1 N on q_K); open "
        "squares, the peaks of Figure 8 (both modes forced by 1 N in phase). The two modes of Table 1 move "
        "the contact on the straight lines (1, 1) and (1, -1), which the isotropic contact does not "
        "couple, so a mode forced alone responds in that nonlinear mode and its peak must lie on the "
        "backbone: the check, |f_peak / f_backbone - 1| <= "
        f"{100 * PEAK_TOLERANCE:.1f} % (issue 21), f_backbone the single-term backbone (the same "
        "describing functions) solved at the peak's modal amplitude; the H = 5 backbone differs from it by "
        f"{_pct(h5)} at most at these peaks (nonlinear_modes_peaks.csv). Measured: the largest deviation "
        f"{_pct(worst.rel_dev) if worst else 'none'}"
        + (f" ({worst.label}, where D = {_pct(worst.backbone_damping)})" if worst else "")
        + f", {len([p for p in checked if not abs(p.rel_dev) <= PEAK_TOLERANCE])} of {len(checked)} peaks "
        "beyond the tolerance; the peak of |X| of a "
        "mode forced alone lies slightly below the backbone, the more so the larger D. The peaks of Figure 8 are not "
        "checked: there the other mode's off-resonant response is a large fraction of the peak's modal "
        "amplitude (column 'other mode'), the contact moves on an ellipse and couples the modes, and a "
        f"peak is no longer one mode's; they lie {_pct(lo8)} to {_pct(hi8)} off the backbones.",
        "The 3D benchmark (filled circles on its panels): each mode forced alone by a modal force F = "
        f"{', '.join(f'{F:g}' for F in FORCES_3D)} N, the frequency response by multi-harmonic balance "
        f"(H = {HARMONICS}, AFT of the 3D law, {STEP_3D:g} Hz grid, peaks refined), its peak against the "
        f"H = {HARMONICS} backbone solved at the peak's |q_K|, with the same tolerance (the peak of |X|, the "
        "contact's x displacement, as for Table 1; docs/nlmode.md finds the peak of |q_K| on a finer grid "
        "closer to the backbone). Here the other mode "
        "takes part through the normal direction of the contact (column 'other mode'), which the backbone "
        "of one mode also carries. Measured: "
        + "; ".join(f"mode {K + 1} within {_pct(max(v))}" for K, v in d3.items() if v) + "."]
    rows = [["Table 1" if p.model == "table1" else "3D", f"{p.normal_load:g}", p.mode + 1, p.forcing,
             f"{p.force:g}", p.freq_hz, p.amplitude, p.other_amplitude,
             p.backbone_freq_hz, percent(p.backbone_damping), percent(p.rel_dev),
             (bool(abs(p.rel_dev) <= PEAK_TOLERANCE) if p.checked else None)] for p in st.peaks]
    bb = []
    for m in st.backbones_3d:
        of = [p.open_fraction[0] or 0.0 for p in m.points]
        first = next((p.modal_amplitude for p, o in zip(m.points, of) if o > 0), None)
        bb.append([m.mode + 1, m.linear_freq_hz, m.freq_hz[-1], percent(float(np.max(m.damping_ratio))),
                   first, percent(float(max(of))), bool(m.success)])
    tables = [Table("Forced peaks against the backbones at the peak's modal amplitude (Table 1: the "
                    "single-term backbone; 3D: the H = 5 one; percent, nonlinear_modes_peaks.csv holds fractions)",
                    ["model", "n or n0 [N]", "mode", "forcing", "F [N]", "peak [Hz]", "|q_K| [m]", "other mode |q| [m]",
                     "backbone [Hz]", "backbone D [%]", "peak/backbone - 1 [%]", "within 0.5 %"],
                    rows, "nonlinear_modes_peaks.csv"),
              Table("3D benchmark: the backbones (stuck linear frequency, frequency at the largest amplitude, "
                    "largest damping ratio, first amplitude where the contact opens, largest open fraction)",
                    ["mode", "stuck [Hz]", "at the largest amplitude [Hz]", "max D [%]",
                     "opens from |q_K| [m]", "max open fraction [%]", "converged"],
                    bb, "nonlinear_modes_backbones.csv")]
    return Section("nonlinear-modes", TITLE, text,
                   [Figure("nonlinear_modes.png", "Backbones of Table 1 (both modes, several normal loads) "
                           "with the forced peaks at their modal amplitude (filled: mode forced alone, "
                           "checked; open squares: Figure 8), and of the 3D benchmark with its multi-harmonic "
                           "forced peaks (each mode forced alone, checked) and the fraction of "
                           "the period its contact is open; gray: the damping ratio a free decay shows, "
                           "D_E = E_diss / (2 pi dE/d ln a) (docs/nlmode.md) (data: nonlinear_modes_backbones.csv, "
                           "nonlinear_modes_peaks.csv).")], tables)
