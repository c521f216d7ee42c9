"""Report section "A structure with a distributed friction interface": the FE benchmark (issue 20).

The structure is :func:`oscillator.model.fe_structure.friction_beam_model`: a steel cantilever
strip of 3D Euler-Bernoulli frame elements whose lower face is clamped over its first 60 mm onto a
rigid ground through ``C`` 3D friction contact nodes (preload ``n0``, normal stiffness ``kn``,
tangential ``k``), reduced to its ``N`` lowest modes (``docs/examples/friction_beam.md``).  A
lateral harmonic force at the tip bends it in the plane of the interface.
:func:`friction_interface_study` computes, into the report directory,

* the linear limits of the interface (free, slipping without friction, stuck): the reduced
  model's natural frequencies against the full FE model's with the same springs
  (:meth:`~oscillator.model.fe_structure.FrictionBeam.natural_frequencies`), and the free beam's
  first bending frequency against the closed form ``(beta_1 L)^2 / (2 pi L^2) sqrt(EI / rho A)``;
* for each preload (total clamp force ``P``), the frequency response of the tip by the
  multi-harmonic balance (:func:`oscillator.multi_harmonic_balance`, ``H = 7``, AFT of the exact
  3D law at every node) near the first bending resonance, its peak (the vertex of the parabola
  through the branch points around the largest tip amplitude, solved there by
  :func:`oscillator.mhb_point`), and direct time integration of the same model
  (:func:`oscillator.time_integrate_contacts`, from the MHB point, until periodic) at the peak and
  two more frequencies; ``|MHB/TI - 1|`` of the tip's fundamental amplitude is checked against
  :data:`FRICTION_INTERFACE_TOLERANCE` (0.5 %, the issue's arbiter) at the peak and against
  :data:`~oscillator.report.compare.HB_TI_TOLERANCE` (2 %, the oscillator issue's) off the peak,
  where the response is smaller and the contact forces' harmonics above ``H`` weigh more (measured on
  the coarse quick model: 0.6-1.1 % there, against 0.1-0.2 % at the peaks);
* how many nodes stick, stick-slip or separate at each point (the micro-slip front).

The check fails when a time integration is not periodic, an MHB point did not converge, a
deviation exceeds the tolerance, or no node slips at a peak (no friction to test).  The size of the
full (non-quick) model is set at the top of the module (:data:`FULL`); quick mode takes the coarse
:data:`QUICK` model.  Files: ``friction_interface.png``, ``friction_interface_frf.csv``,
``friction_interface_ti.csv``, ``friction_interface_limits.csv``.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from contact import FrictionInputError

from ..balance.multi import mhb_point, multi_harmonic_balance
from ..balance.results import MHBPoint, MHBResult
from ..model.fe_structure import CANTILEVER_BETA_L, LIMITS, FrictionBeam, friction_beam_model
from ..timeint.contacts import ContactsTimeIntResult, time_integrate_contacts
from .compare import HB_TI_TOLERANCE
from .csvfile import save_png, write_csv
from .rows import percent
from .sections import Figure, Section, Table
from .study import StudyProgress, section_checks, study_function

__all__ = ["TITLE", "FRICTION_INTERFACE_TOLERANCE", "HB_TI_TOLERANCE", "InterfaceSettings", "FULL", "QUICK", "interface_settings",
           "PreloadResponse", "InterfaceStudy", "friction_interface_study", "plot_friction_interface"]

TITLE = "A structure with a distributed friction interface"
#: The issue's arbiter: ``|MHB/TI - 1|`` of the tip's fundamental amplitude at the peak, H >= 7
#: (off the peak: :data:`HB_TI_TOLERANCE`).
FRICTION_INTERFACE_TOLERANCE = 0.005


@dataclass(frozen=True)
class InterfaceSettings:
    """The model and the grids of the study.

    ``n_contacts``, ``n_across``, ``n_modes``: the model (:func:`friction_beam_model`);
    ``preloads``: total clamp preloads [N]; ``harmonics``, ``samples``: the MHB; ``grid_points``:
    frequencies of the MHB grid between 0.97 times the slipping limit's and 1.03 times the stuck
    limit's first natural frequency; ``steps_per_period``: the time integration's; ``ti_fractions``:
    besides the peak, the time-integration frequencies as fractions of the band.
    """

    n_contacts: int
    n_across: int
    n_modes: int
    preloads: Tuple[float, ...]
    harmonics: int = 7
    samples: int = 256
    grid_points: int = 9
    steps_per_period: int = 2048
    ti_fractions: Tuple[float, ...] = (0.2, 0.8)

    def model(self, preload: float) -> FrictionBeam:
        return friction_beam_model(self.n_contacts, n_across=self.n_across, n_modes=self.n_modes,
                                   preload=preload)


#: The full-size model of the report (not quick): 100 3D contact nodes (50 sections of 2), 20 modes.
#: The whole section takes 41 s on the 2-core machine (MHB in modal space, 45-48 ms per branch point;
#: most of it time integration; 561 s with the contact-space solver of before); lower the size here
#: for a faster full report.
FULL = InterfaceSettings(n_contacts=100, n_across=2, n_modes=20, preloads=(100.0, 200.0, 400.0), grid_points=11)
#: The coarse model of quick mode: 10 contact nodes along the centre line, 16 modes (stuck-limit
#: truncation error 0.32 % on the first mode, 0.43 % at most on the first three).
QUICK = InterfaceSettings(n_contacts=10, n_across=1, n_modes=16, preloads=(100.0, 200.0), samples=128,
                          grid_points=7)


def interface_settings(quick: bool) -> InterfaceSettings:
    """:data:`QUICK` or :data:`FULL`."""
    return QUICK if quick else FULL


@dataclass
class PreloadResponse:
    """One preload's response and its check.

    Attributes
    ----------
    preload : float
        Total clamp preload [N].
    frf : MHBResult
    tip : ndarray, shape (P,)
        Tip amplitude (fundamental, along the force) of each branch point [m].
    peak : MHBPoint
        The MHB solution at the tip's peak.
    peak_freq_hz, peak_amp : float
    ti_freqs, mhb_amp, ti_amp, rel_dev : ndarray, shape (M,)
        The time-integration points (the peak first): MHB and TI tip amplitudes [m],
        ``MHB/TI - 1`` (NaN where the MHB point failed).
    ti : list of ContactsTimeIntResult
    regimes : list of dict
        Per time-integration point, the MHB's count of nodes per regime.
    """

    preload: float
    frf: MHBResult = field(repr=False)
    tip: np.ndarray = field(repr=False)
    peak: MHBPoint = field(repr=False)
    peak_freq_hz: float
    peak_amp: float
    ti_freqs: np.ndarray
    mhb_amp: np.ndarray
    ti_amp: np.ndarray
    rel_dev: np.ndarray
    ti: List[ContactsTimeIntResult] = field(repr=False)
    regimes: List[Dict[str, int]]

    @property
    def label(self) -> str:
        return f"{self.preload:g}"

    @property
    def max_abs_rel_dev(self) -> float:
        """Largest ``|MHB/TI - 1|`` over the time-integration points (NaN if an MHB point failed)."""
        return float(np.max(np.abs(self.rel_dev))) if np.all(np.isfinite(self.rel_dev)) else math.nan

    @property
    def peak_rel_dev(self) -> float:
        """``MHB/TI - 1`` at the peak."""
        return float(self.rel_dev[0])

    @property
    def within_tolerance(self) -> bool:
        """``|MHB/TI - 1|`` within :data:`FRICTION_INTERFACE_TOLERANCE` at the peak and
        :data:`HB_TI_TOLERANCE` elsewhere (False if an MHB point failed)."""
        d = np.abs(self.rel_dev)
        return bool(np.all(np.isfinite(d)) and d[0] <= FRICTION_INTERFACE_TOLERANCE
                    and np.all(d[1:] <= HB_TI_TOLERANCE))

    @property
    def periodic(self) -> bool:
        return all(t.success for t in self.ti)

    @property
    def slips_at_peak(self) -> bool:
        """Some node slips (stick-slip, slip or separating) at the peak: friction is tested."""
        return any(k != "stuck" and n > 0 for k, n in self.regimes[0].items())

    @property
    def ok(self) -> bool:
        return bool(self.frf.success and self.peak.success and self.periodic and self.slips_at_peak
                    and self.within_tolerance)


@dataclass
class InterfaceStudy:
    """Result of :func:`friction_interface_study`.

    Attributes
    ----------
    settings : InterfaceSettings
    beam : FrictionBeam
        The model at the first preload (the linear limits do not depend on the preload).
    limits : list of list
        Rows ``[limit, mode, FE [Hz], reduced [Hz], reduced/FE - 1]`` (first three modes).
    closed_form : tuple of float
        ``(closed form, FE)`` first bending frequency of the free cantilever [Hz].
    responses : list of PreloadResponse
    files : list of str
    seconds : float
    """

    settings: InterfaceSettings
    beam: FrictionBeam = field(repr=False)
    limits: List[list] = field(default_factory=list)
    closed_form: Tuple[float, float] = (math.nan, math.nan)
    responses: List[PreloadResponse] = field(default_factory=list)
    files: List[str] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def max_rel_dev(self) -> Dict[str, float]:
        """``preload label -> max |MHB/TI - 1|`` over its points (NaN if an MHB point failed)."""
        return {r.label: r.max_abs_rel_dev for r in self.responses}

    @property
    def peak_rel_dev(self) -> Dict[str, float]:
        """``preload label -> MHB/TI - 1`` at the peak."""
        return {r.label: r.peak_rel_dev for r in self.responses}

    @property
    def beyond_tolerance(self) -> Dict[str, float]:
        """The preloads that fail (:attr:`PreloadResponse.ok`), with their largest deviation."""
        return {r.label: r.max_abs_rel_dev for r in self.responses if not r.ok}

    @property
    def limits_max_rel_err(self) -> float:
        return float(max(abs(r[4]) for r in self.limits))

    @property
    def ok(self) -> bool:
        """Every preload's MHB converged, its time integrations periodic and within the tolerance,
        and some node slipping at its peak."""
        return bool(self.responses and all(r.ok for r in self.responses))

    def checks(self) -> dict:
        """The ``summary.json`` entries (``friction_interface_*``)."""
        return section_checks("friction_interface", dict(
            mhb_ti_peak_rel_dev=self.peak_rel_dev, mhb_ti_max_rel_dev=self.max_rel_dev,
            beyond_tolerance=self.beyond_tolerance, linear_limits_max_rel_err=self.limits_max_rel_err,
            ok=self.ok))

    def summary_line(self) -> str:
        s = self.settings
        devs = ", ".join(f"P = {r.label} N: {100 * abs(r.peak_rel_dev):.3f} % (elsewhere up to "
                         f"{100 * r.max_abs_rel_dev:.3f} %)" for r in self.responses)
        return (f"{TITLE} (FE cantilever, {s.n_contacts} 3D contact nodes, {s.n_modes} modes): MHB (H = "
                f"{s.harmonics}) vs time integration of the tip amplitude, |MHB/TI - 1| at the peak per preload "
                f"{devs} (tolerance {100 * FRICTION_INTERFACE_TOLERANCE:.1f} % at the peak, "
                f"{100 * HB_TI_TOLERANCE:.0f} % elsewhere): {'passed' if self.ok else 'FAILED'}; reduced vs FE "
                f"linear limits within {100 * self.limits_max_rel_err:.3f} % (first three modes).")

    def section(self) -> Section:
        return friction_interface_section(self)


# ------------------------------------------------------------------ the study
def _limit_rows(beam: FrictionBeam, count: int = 3) -> List[list]:
    rows = []
    for lim in LIMITS:
        fe = beam.natural_frequencies(lim, reduced=False, count=count)
        red = beam.natural_frequencies(lim, count=count)
        rows += [[lim, i + 1, float(a), float(b), float(b / a - 1)] for i, (a, b) in enumerate(zip(fe, red))]
    return rows


def _closed_form(beam: FrictionBeam) -> Tuple[float, float]:
    """The free cantilever's first lateral bending frequency: closed form and FE [Hz]."""
    p = beam.parameters
    b, h, L = p["width"], p["height"], p["length"]
    inertia = min(h * b ** 3, b * h ** 3) / 12.0
    f1 = CANTILEVER_BETA_L[0] ** 2 / (2 * math.pi * L ** 2) * math.sqrt(p["youngs_modulus"] * inertia
                                                                       / (p["density"] * b * h))
    return f1, float(beam.natural_frequencies("free", reduced=False, count=1)[0])


def _ti_tip(ti: ContactsTimeIntResult, beam: FrictionBeam) -> float:
    """The tip's fundamental amplitude over the last period of a time integration [m]."""
    q1 = 2.0 * np.fft.rfft(ti.q, axis=0)[1] / ti.q.shape[0]
    return float(abs(beam.response(q1)))


def _peak(beam: FrictionBeam, r: MHBResult, tip: np.ndarray, s: InterfaceSettings) -> MHBPoint:
    """The MHB solution at the vertex of the parabola through the three branch points nearest the
    largest tip amplitude (that point itself if the vertex is outside them, or not higher)."""
    ok = [i for i, p in enumerate(r.points) if p.success]
    if not ok:      # nothing converged: solve in the middle of the band (its failure is reported)
        f = float(np.median([p.freq_hz for p in r.points]))
        return mhb_point(beam.system, None, f, harmonics=s.harmonics, samples=s.samples)
    i = max(ok, key=lambda j: tip[j])
    f0 = r.points[i].freq_hz
    nb = sorted(ok, key=lambda j: abs(r.points[j].freq_hz - f0))[:3]
    fs = np.array([r.points[j].freq_hz for j in nb])
    fpk = f0
    if len(nb) == 3 and np.ptp(fs) > 0:
        c = np.polyfit(fs - f0, tip[nb], 2)
        if c[0] < 0 and fs.min() <= f0 - c[1] / (2 * c[0]) <= fs.max():
            fpk = f0 - c[1] / (2 * c[0])
    if fpk == f0:
        return r.points[i]
    p = mhb_point(beam.system, None, float(fpk), harmonics=s.harmonics, samples=s.samples, initial=r.points[i])
    return p if p.success and abs(beam.response(p.modal_harmonics[1])) >= tip[i] else r.points[i]


def _at(r: MHBResult, tip: np.ndarray, f: float) -> Tuple[Optional[MHBPoint], float]:
    """The largest-tip converged branch point at ``f`` and its tip amplitude."""
    cands = [(tip[j], p) for j, p in enumerate(r.points) if p.success and abs(p.freq_hz - f) <= 1e-9 * f]
    if not cands:
        return None, math.nan
    a, p = max(cands, key=lambda t: t[0])
    return p, float(a)


def _response(beam: FrictionBeam, s: InterfaceSettings, tick) -> PreloadResponse:
    lo = 0.97 * beam.natural_frequencies("slipping", count=1)[0]
    hi = 1.03 * beam.natural_frequencies("stuck", count=1)[0]
    grid = np.round(np.linspace(lo, hi, s.grid_points), 6)
    r = multi_harmonic_balance(beam.system, None, grid, harmonics=s.harmonics, samples=s.samples,
                               refine_peaks=False)   # the peak of the tip, not of contact 0: _peak
    tip = np.array([abs(beam.response(p.modal_harmonics[1])) for p in r.points])
    tick()
    pk = _peak(beam, r, tip, s)
    points = [(pk.freq_hz, pk, float(abs(beam.response(pk.modal_harmonics[1]))))]
    for frac in s.ti_fractions:
        f = float(grid[int(round(frac * (grid.size - 1)))])
        p, a = _at(r, tip, f)
        points.append((f, p, a))
    tis, mhb, tia, regimes = [], [], [], []
    for f, p, a in points:
        ti = time_integrate_contacts(beam.system, None, f, steps_per_period=s.steps_per_period, initial=p)
        tis.append(ti)
        mhb.append(a if p is not None and p.success else math.nan)
        tia.append(_ti_tip(ti, beam))
        regimes.append(dict(Counter(p.contact_regimes)) if p is not None else {})
        tick()
    mhb_a, ti_a = np.array(mhb), np.array(tia)
    return PreloadResponse(beam.parameters["preload"], r, tip, pk, float(pk.freq_hz), points[0][2],
                           np.array([f for f, _, _ in points]), mhb_a, ti_a, mhb_a / ti_a - 1.0, tis, regimes)


@study_function
def friction_interface_study(out, *, quick: bool = False, settings: Optional[InterfaceSettings] = None,
                             progress: Optional[StudyProgress] = None) -> InterfaceStudy:
    """%(summary)s

    Parameters
    ----------
    %(out)s
    quick : bool
        The coarse model :data:`QUICK` (else :data:`FULL`).
    settings : InterfaceSettings, optional
        Instead of :data:`QUICK` / :data:`FULL`.
    %(progress)s
    """
    t0 = time.perf_counter()
    s = interface_settings(bool(quick)) if settings is None else settings
    if not isinstance(s, InterfaceSettings):
        raise FrictionInputError(f"`settings` must be an InterfaceSettings, got {type(s).__name__}")
    ps = [float(p) for p in s.preloads]
    if not ps or not all(p > 0 and math.isfinite(p) for p in ps):
        raise FrictionInputError(f"`settings.preloads` must be finite numbers > 0, got {list(s.preloads)!r}")
    total = len(ps) * (2 + len(s.ti_fractions)) + 1
    done = [0]

    def tick():
        done[0] += 1
        if progress is not None:
            progress(min(done[0], total - 1), total)

    beam = s.model(ps[0])
    st = InterfaceStudy(s, beam, _limit_rows(beam), _closed_form(beam))
    tick()
    for P in ps:
        st.responses.append(_response(beam if P == ps[0] else s.model(P), s, tick))
    st.files = _write_files(Path(out), st)
    st.seconds = time.perf_counter() - t0
    if progress is not None:
        progress(total, total)
    return st


FRF_COLUMNS = ["preload [N]", "freq_hz [Hz]", "tip_amp [m]", "edge_amp_t1 [m]", "stuck_nodes", "slipping_nodes",
               "success"]
TI_COLUMNS = ["preload [N]", "freq_hz [Hz]", "mhb_tip_amp [m]", "ti_tip_amp [m]", "mhb/ti-1 [-]", "ti_periodic",
              "ti_periods", "stuck_nodes", "slipping_nodes", "peak"]
LIMIT_COLUMNS = ["limit", "mode", "FE [Hz]", "reduced [Hz]", "reduced/FE-1 [-]"]


def _counts(reg: Dict[str, int]) -> Tuple[int, int]:
    stuck = reg.get("stuck", 0)
    return stuck, sum(reg.values()) - stuck


def _write_files(out: Path, st: InterfaceStudy) -> List[str]:
    frf = []
    for r in st.responses:
        for p, a in zip(r.frf.points, r.tip):
            frf.append([r.preload, p.freq_hz, float(a), p.amp_x, *_counts(Counter(p.contact_regimes)),
                        bool(p.success)])
    ti = [[r.preload, float(f), float(m), float(t), float(d), bool(x.success), int(x.cycles), *_counts(g), j == 0]
          for r in st.responses for j, (f, m, t, d, x, g) in
          enumerate(zip(r.ti_freqs, r.mhb_amp, r.ti_amp, r.rel_dev, r.ti, r.regimes))]
    return [write_csv(out / "friction_interface_frf.csv", FRF_COLUMNS, frf),
            write_csv(out / "friction_interface_ti.csv", TI_COLUMNS, ti),
            write_csv(out / "friction_interface_limits.csv", LIMIT_COLUMNS, st.limits),
            save_png(plot_friction_interface(st), out / "friction_interface.png", dpi=110)]


# ------------------------------------------------------------------ figure and section
def plot_friction_interface(st: InterfaceStudy):
    """Two panels: the tip amplitude by MHB (lines) and TI (circles) per preload with the stuck and
    slipping linear limits (dashed, dotted); the number of nodes slipping along each response.

    Returns a bare :class:`matplotlib.figure.Figure` (no pyplot).
    """
    from matplotlib import colormaps
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(12.0, 4.6))
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    cmap = colormaps["tab10"]
    lo = min(float(np.min(r.frf.freq_hz)) for r in st.responses)
    hi = max(float(np.max(r.frf.freq_hz)) for r in st.responses)
    f = np.linspace(lo, hi, 400)
    ax1.semilogy(f, np.abs(st.beam.linear_response(f, "stuck")), "k--", lw=1.0, label="stuck (linear)")
    ax1.semilogy(f, np.abs(st.beam.linear_response(f, "slipping")), "k:", lw=1.0, label="slipping = free (linear)")
    for i, r in enumerate(st.responses):
        col = cmap(i % 10)
        ax1.semilogy(r.frf.freq_hz, r.tip, color=col, lw=1.3, label=f"P = {r.preload:g} N")
        ax1.plot(r.ti_freqs, r.ti_amp, ls="none", marker="o", ms=5, mfc="none", mec=col)
        slip = [_counts(Counter(p.contact_regimes))[1] for p in r.frf.points]
        ax2.plot(r.frf.freq_hz, slip, color=col, lw=1.3, label=f"P = {r.preload:g} N")
    ax1.plot([], [], "ko", mfc="none", ms=5, label="time integration")
    ax1.set_ylim(0.5 * min(float(np.min(r.tip)) for r in st.responses),
                 2.0 * max(float(np.max(r.tip)) for r in st.responses))
    ax1.set_xlabel("excitation frequency [Hz]")
    ax1.set_ylabel("tip amplitude (fundamental, along the force) [m]")
    ax1.set_title(f"MHB (H = {st.settings.harmonics}, lines), time integration (o)", fontsize=10)
    ax2.set_xlabel("excitation frequency [Hz]")
    ax2.set_ylabel(f"nodes not stuck (of {st.settings.n_contacts})")
    ax2.set_title("the slip front: nodes that slip during the cycle (MHB)", fontsize=10)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    return fig


def friction_interface_section(st: InterfaceStudy) -> Section:
    """The section "A structure with a distributed friction interface" of the report."""
    s = st.settings
    p = st.beam.parameters
    cf, fe = st.closed_form
    text = [
        f"A steel cantilever strip (L = {1e3 * p['length']:g} mm, {1e3 * p['width']:g} x {1e3 * p['height']:g} mm, "
        f"E = {p['youngs_modulus'] / 1e9:g} GPa, rho = {p['density']:g} kg/m^3) of 3D Euler-Bernoulli frame "
        f"elements, welded at its root and clamped over its first {1e3 * p['clamp_length']:g} mm onto a rigid "
        f"ground through {s.n_contacts} 3D friction contact nodes ({s.n_contacts // s.n_across} sections of "
        f"{s.n_across}; mu = {p['mu']:g}, interface stiffness {p['kt_area']:.3g} / {p['kn_area']:.3g} N/m^3 "
        "tangential / normal, the preload shared uniformly), reduced to its "
        f"{s.n_modes} lowest modes without contact springs, 0.5 % modal damping, a harmonic lateral force "
        f"of {np.linalg.norm(p['force']):g} N at the tip (oscillator.friction_beam_model; "
        "docs/examples/friction_beam.md)."
        + (" Quick mode: a coarse version of the model." if s is QUICK or s.n_contacts < FULL.n_contacts else ""),
        f"The FE model against the closed form: first bending frequency {fe:.6g} Hz, closed form "
        f"(beta_1 L = 1.8751) {cf:.6g} Hz ({100 * (fe / cf - 1):+.2g} %). The reduced model's linear limits "
        "against the full FE model with the same springs (free: no springs; slipping: normal springs kn "
        "only; stuck: k, k, kn at every node) are in the first table; the reduced model is a Ritz "
        "projection, so its frequencies lie above the FE model's by the modal-truncation error.",
        f"Lines: multi-harmonic balance (H = {s.harmonics}, S = {s.samples} AFT samples of the exact 3D law at "
        f"every node, {s.grid_points} grid frequencies); circles: direct time integration of the same model "
        f"({s.steps_per_period} steps per period, until periodic, from the MHB point) at the tip's peak and "
        f"two more frequencies. Tolerance on |MHB/TI - 1| of the tip's fundamental amplitude: "
        f"{100 * FRICTION_INTERFACE_TOLERANCE:.1f} % at the peak (issue 20), {100 * HB_TI_TOLERANCE:.0f} % "
        "elsewhere (the oscillator issue's; off the peak the response is smaller and the contact forces' "
        "harmonics above H weigh more). A preload passes when every MHB point "
        "converged, every time integration became periodic, every deviation is within the tolerance and "
        "some node slips at the peak."]
    rows = []
    for r in st.responses:
        st_, sl = _counts(r.regimes[0])
        rows.append([r.label, r.peak_freq_hz, r.peak_amp, st_, sl, percent(r.peak_rel_dev), int(r.ti_freqs.size),
                     percent(r.max_abs_rel_dev), bool(r.periodic), bool(r.ok)])
    lim_rows = [[a, b, c, d, percent(e)] for a, b, c, d, e in st.limits]
    tables = [Table("Linear limits: first three natural frequencies, reduced model vs FE model",
                    ["limit", "mode", "FE [Hz]", "reduced [Hz]", "reduced/FE - 1 [%]"], lim_rows,
                    "friction_interface_limits.csv"),
              Table("Per preload: the tip's peak, the nodes at the peak, MHB vs time integration (percent; "
                    "friction_interface_ti.csv holds fractions)",
                    ["P [N]", "peak [Hz]", "peak tip amplitude [m]", "stuck nodes", "slipping nodes",
                     "MHB/TI-1 at the peak [%]", "TI points", "max |MHB/TI-1| [%]", "TI periodic", "passed"],
                    rows, "friction_interface_ti.csv")]
    return Section("friction-interface", TITLE, text,
                   [Figure("friction_interface.png", "Tip amplitude by MHB (lines) and time integration (o) "
                           "per preload, with the stuck and slipping linear limits (the free beam's response "
                           "is the slipping one's near this mode: the normal springs do not move the lateral "
                           "bending); the number of nodes that slip during the cycle (data: "
                           "friction_interface_frf.csv, friction_interface_ti.csv).")], tables)
