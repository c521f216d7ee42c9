"""The report as data: sections, figures and tables (dataclasses), and the oscillator's sections.

:class:`Report` is what :func:`oscillator.report.html.write_index_html` renders (it also takes the
equivalent dictionary, format in :mod:`oscillator.report.html`).  :func:`build_report` assembles
it from the typed results of the report's stages: the contact figures
(:class:`~oscillator.report.contact_figures.ContactFigures`), Table 2
(:class:`~oscillator.report.table2.Table2`), the comparison tables
(:class:`~oscillator.report.compare.ComparisonTables`,
:class:`~oscillator.report.compare.MHBCheck`) and the scaling measurement
(:class:`~oscillator.report.scaling.Scaling`).
"""

from __future__ import annotations

import datetime as _dt
import math
import platform
from dataclasses import asdict, dataclass, field
from importlib import metadata
from typing import Any, Dict, List, Optional, Sequence

from ..balance.single import FIG8_LOADS
from ..model.system import ModalSystem
from ..sweep.runner import default_workers
from .compare import (COSIM_TABLE_COLUMNS, COSIM_TI_TOLERANCE, HB_TI_TOLERANCE, MHB_CHECK_TABLE_COLUMNS,
                      SUMMARY_TABLE_COLUMNS, ComparisonTables, MHBCheck)
from .rows import load_label
from .scaling import Scaling
from .table2 import Table2

__all__ = ["Figure", "Table", "Section", "Report", "build_report", "package_versions", "verdict", "PACKAGES"]

#: Distributions whose versions the report lists.
PACKAGES = ("frictionfmu", "numpy", "scipy", "numba", "llvmlite", "matplotlib", "fmpy", "pythonfmu",
            "dask", "distributed", "libcosimpy", "pyarrow")

TITLE = "frictionfmu: Yang & Menq (1998) reproduced"


@dataclass
class Figure:
    """A figure of a section: ``file`` (PNG in the report directory, embedded) and its caption."""

    file: str
    caption: str = ""


@dataclass
class Table:
    """A table of a section; cells are str, int, float, bool or ``None``; ``csv`` names the file
    holding the same data (linked)."""

    caption: str
    columns: List[str]
    rows: List[list]
    csv: Optional[str] = None


@dataclass
class Section:
    """A section of the report page (``id`` is its anchor)."""

    id: str
    title: str
    text: List[str] = field(default_factory=list)
    figures: List[Figure] = field(default_factory=list)
    tables: List[Table] = field(default_factory=list)


@dataclass
class Report:
    """Everything ``index.html`` shows (:func:`oscillator.report.html.write_index_html`)."""

    title: str
    generated: str
    command: str
    summary: List[str]
    parameters: Dict[str, Any]
    versions: Dict[str, str]
    stages: List[dict]
    sections: List[Section]
    failures: List[dict]
    headline: str = ""
    success: Optional[bool] = None

    def to_dict(self) -> dict:
        """The report dictionary (format in :mod:`oscillator.report.html`)."""
        return asdict(self)


def package_versions() -> Dict[str, str]:
    """Python, the :data:`PACKAGES`, the platform and the usable cores."""
    out = {"python": platform.python_version()}
    for p in PACKAGES:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = "not installed"
    out["platform"] = platform.platform()
    out["cpu"] = f"{default_workers()} core(s) usable, {platform.machine()}"
    return out


def _pct(v) -> Optional[str]:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.3f} %"


def _devs(d: Dict[str, float]) -> str:
    return ", ".join(f"n = {k}: {_pct(v)}" for k, v in d.items())


# ---------------------------------------------------------------- the verdict
def _load_name(label: str) -> str:
    """``"2"`` -> ``"2 N"``; ``"stuck"`` as it is."""
    return label if label == "stuck" else f"{label} N"


def _loads(d: Dict[str, Any]) -> str:
    return ", ".join(_load_name(k) for k in sorted(d))


def verdict(checks: dict, failures: Sequence[dict], n_jobs: int) -> tuple:
    """``(success, headline)`` of the report: the one line at the top of ``index.html`` and of
    ``summary.json``'s message.

    Success: every section ran (``checks["not_run"]`` empty: a section that could not run, such as
    a missing benchmark model, is named first, "1 section not run: ..."; only a part the caller
    switched off is left out silently), no failed job, every job periodic, co-simulation within
    :data:`COSIM_TI_TOLERANCE` of time integration, Table 2's linear rows as printed, the contact figures' checks within
    their limits, multi-harmonic balance within :data:`HB_TI_TOLERANCE` wherever single-term
    harmonic balance is not, and the 3D-contact, FE-structure and nonlinear-mode studies passed
    (``normal_load_ok``, ``friction_interface_ok``, ``nonlinear_modes_ok``).  Single-term harmonic
    balance beyond its tolerance is the single-harmonic truncation, an expected disagreement when multi-harmonic balance agrees: the
    headline names it, with both deviations, in either case.

    Parameters
    ----------
    checks : dict
        The ``checks`` of ``summary.json`` (with ``contact_beyond_tolerance``).
    failures : sequence of dict
        The failed jobs.
    n_jobs : int
        Validation jobs in all.

    Returns
    -------
    (bool, str)
    """
    problems = []
    not_run = checks.get("not_run") or []    # parts that could not run: never a pass
    if not_run:
        problems.append(f"{len(not_run)} section{'s' if len(not_run) > 1 else ''} not run: "
                        + "; ".join(f"{x['section']} ({x['reason']})" for x in not_run))
    if failures:
        problems.append(f"{len(failures)} of {n_jobs} validation jobs failed")
    if checks["not_periodic"]:
        problems.append(f"{len(checks['not_periodic'])} jobs not periodic")
    if checks["cosim_ti_beyond_tolerance"]:
        problems.append(f"co-simulation beyond {COSIM_TI_TOLERANCE:.1%} of time integration at n = "
                        + _loads(checks["cosim_ti_beyond_tolerance"]))
    if not checks["table2_linear_rows_match_paper"]:
        problems.append("Table 2's linear rows differ from the paper's")
    if checks.get("contact_beyond_tolerance"):
        problems.append("contact-figure checks beyond their limits: "
                        + ", ".join(sorted(checks["contact_beyond_tolerance"])))
    if checks["mhb_ti_beyond_tolerance"]:
        problems.append(f"multi-harmonic balance beyond {HB_TI_TOLERANCE:.0%} of time integration at n = "
                        + _loads(checks["mhb_ti_beyond_tolerance"]))
    if checks.get("normal_load_ok") is False:  # oscillator.report.normal_load
        problems.append("the 3D-contact study (MHB vs TI beyond 0.5 % or no consistent optimum)")
    if checks.get("friction_interface_ok") is False:  # oscillator.report.friction_interface
        problems.append("the FE structure with a friction interface (MHB vs TI beyond tolerance at P = "
                        + ", ".join(f"{k} N" for k in checks.get("friction_interface_beyond_tolerance", {}))
                        + ", a time integration not periodic, an MHB point not converged or no node slipping)")
    if checks.get("nonlinear_modes_ok") is False:  # oscillator.report.nonlinear_modes
        bad = checks.get("nonlinear_modes_beyond_tolerance", {})
        problems.append("the nonlinear modes (a backbone not converged"
                        + (f", or a forced peak off its backbone by more than 0.5 % at {', '.join(sorted(bad))}"
                           if bad else "") + ")")
    head = (f"FAILED: {'; '.join(problems)}" if problems else
            f"All checks passed ({n_jobs} validation jobs, none failed)")
    hb = checks["hb_ti_beyond_tolerance"]
    if hb:
        mhb = checks.get("mhb_ti_max_rel_dev", {})
        per = "; ".join(f"n = {_load_name(k)}: {_pct(v)}, H = 5: {_pct(mhb.get(k))}"
                        for k, v in sorted(hb.items()))
        kind = "expected disagreement" if not checks["mhb_ti_beyond_tolerance"] else "disagreement"
        head += (f"; {kind}: single-term harmonic balance differs from time integration by more than "
                 f"{HB_TI_TOLERANCE:.0%} ({per}), the single-harmonic truncation (the contact force "
                 "there has strong higher harmonics); multi-harmonic balance on the same points "
                 + ("agrees" if not checks["mhb_ti_beyond_tolerance"] else "does not agree either"))
    return not problems, head + "."


# ---------------------------------------------------------------- parameters, summary
#: What each FMU build is, for the report's parameters.
FMU_BUILD_TEXT = {
    "native": "native (the library's Numba kernels compiled into a C FMI 2.0 library, no Python at "
              "run time; docs/native.md)",
    "pythonfmu": "pythonfmu (the library's Python code and Numba kernels inside the FMUs, run by "
                 "pythonfmu; docs/fmu.md)",
}


def _parameters(grids, fmu_source: str, quick: bool, sweep, fmu_build: str) -> Dict[str, Any]:
    system = ModalSystem.yang_menq()
    return {
        "modal masses [kg]": ", ".join(f"{v:g}" for v in system.mass),
        "natural frequencies [Hz]": ", ".join(f"{v:g}" for v in system.freq_hz),
        "damping ratios [-]": ", ".join(f"{v:g}" for v in system.damping_ratio),
        "mode shapes (x, y)": "; ".join(f"({r[0]:g}, {r[1]:g})" for r in system.mode_shape),
        "modal excitation [N]": ", ".join(f"{a:g} at {p:g} deg" for a, p in
                                          zip(system.force_amplitude, system.force_phase_deg)),
        "contact stiffness k [N/m]": "diag(20, 20)",
        "friction coefficient mu [-]": f"{system.mu:g}",
        "normal loads n [N]": ", ".join(load_label(n) for n in FIG8_LOADS),
        "harmonic balance grid": "0.8-1.7 Hz by 0.0025 Hz (361 points), describing-function table",
        "time integration": "1024 steps per period, periodicity tol 1e-9, start from the HB solution",
        "time-integration frequencies": f"{len(grids.ti_freqs)} from {grids.ti_freqs[0]:g} to "
                                        f"{grids.ti_freqs[-1]:g} Hz, plus the HB peaks",
        "co-simulation": f"400 steps per period (Gauss-Seidel), tol 1e-6, loads "
                         f"{', '.join(load_label(n) for n in grids.cosim_loads)} at "
                         f"{', '.join(f'{f:g}' for f in grids.cosim_freqs)} Hz",
        "FMUs": fmu_source,
        "FMU build": FMU_BUILD_TEXT.get(fmu_build, fmu_build),
        "mode": "quick" if quick else "full",
        "scheduler": sweep.scheduler,
        "workers": sweep.workers,
    }


def _summary(sweep, checks: dict, table2: Table2, mhb: Optional[MHBCheck], scaling: Optional[Scaling],
             failures: Sequence[dict], fmu_build: str) -> List[str]:
    summ = [f"Validation sweep: {sweep.message}.",
            "Harmonic balance vs time integration (x amplitude): largest deviation per load "
            + _devs(checks["hb_ti_max_rel_dev"]) + ".",
            f"FMU co-simulation ({fmu_build} FMUs) vs time integration: "
            + _devs(checks["cosim_ti_max_rel_dev"]) + ".",
            f"Table 2, linear rows (n = 0 and stuck): peak frequencies and aspect ratios (at the printed "
            f"frequencies) equal the paper's printed values to its 2 decimals: "
            f"{'yes' if table2.linear_rows_match_paper else 'NO'}."]
    if checks["hb_ti_beyond_tolerance"]:
        summ.append(
            "Single-term harmonic balance differs from time integration by more than "
            f"{HB_TI_TOLERANCE:.0%} at n = {', '.join(sorted(checks['hb_ti_beyond_tolerance']))}: this is the "
            "single-harmonic approximation itself (the periodic response there has strong higher "
            "harmonics). Multi-harmonic balance (H = 5, the exact contact law by AFT; frictionfmu frf "
            "--harmonics 5) on the same time-integration points: largest deviation "
            + _devs(mhb.max_rel_dev if mhb else {}) + " (mhb_check.csv).")
    if scaling is not None and scaling.measured:
        s = scaling
        summ.append(f"Scaling: {s.jobs} co-simulation jobs took {s.wall_1_s:.2f} s on 1 worker "
                    f"and {s.wall_2_s:.2f} s on 2 workers. {s.comment} Cost: "
                    f"{s.cost_per_point_s:.2f} s per co-simulation point on average, median "
                    f"{s.cost_per_point_median_s:.2f} s ({s.us_per_step:.1f} us per coupled step).")
    summ.append(f"Failed jobs: {len(failures)}.")
    np_ = checks.get("not_periodic", [])
    summ.append(f"Jobs that did not meet their periodicity criterion within their period limit: {len(np_)}"
                + (": " + "; ".join(f"{x['job']} ({x['message']})" for x in np_) if np_ else "") + ".")
    return summ


# ---------------------------------------------------------------- the oscillator's sections
def figure8_section(stability: Optional[dict] = None) -> Section:
    paras = ["The x-amplitude (fundamental harmonic) of the Table 1 oscillator for each normal load, "
             "by single-term harmonic balance with the describing functions (lines, pseudo-arclength "
             "continuation on 361 frequencies), by direct time integration of the same model with the "
             "exact contact law (circles: the arbiter), and by co-simulation of the two FMUs "
             "(crosses: ModalOscillator2DOF.fmu and FrictionContact2D.fmu coupled by the fmpy "
             "master of oscillator.cosim, 400 steps per period)."]
    if stability is not None:
        unstable = sum(stability["unstable"].values())
        unknown = sum(stability["undetermined"].values())
        paras.append(
            f"Stability of every harmonic-balance point by Hill's method (the single-term balance "
            f"solved again by AFT from the point, S = 256, its Floquet exponents; docs/mhb.md, "
            f"\"Stability\"): {stability['points']} points, "
            + (f"{unstable} unstable (drawn dashed)" if unstable else "all stable (no segment dashed)")
            + (f", {unknown} not determined (the AFT solution left the point by more than 1e-3)"
               if unknown else "") + ".")
    return Section("figure8", "Figure 8: frequency response by harmonic balance, checked", paras,
                   [Figure("figure8.png", "Figure 8 (data: figure8_hb.csv, validation.csv).")])


def table2_section(t2: Table2) -> Section:
    return Section(
        "table2", "Table 2: aspect ratio at the resonance peaks, ours beside the paper's",
        ["Peaks of the harmonic-balance |X| located by refinement along the branch; time integration "
         "at each peak frequency. The paper's two linear rows (n = 0, fully stuck) are reproduced; "
         "its intermediate rows are not, and time integration of the same model sides with our "
         "harmonic balance (docs/table2.md). Nothing was tuned to the paper's rows.",
         f"The last column is our aspect ratio at the paper's printed peak frequency: for "
         f"{t2.intermediate_match_at_paper_freq} of the paper's {t2.intermediate_entries} "
         "intermediate entries it is within 0.01 of the paper's value, so the paper's aspect ratios "
         "agree with this model at the paper's frequencies; what differs is where the paper put the "
         "peaks."],
        tables=[Table("Table 2", list(t2.head), t2.cells(), t2.file)])


def comparison_section(comp: ComparisonTables, mhb: Optional[MHBCheck], fmu_build: str = "pythonfmu") -> Section:
    tables = [Table("Largest deviations per normal load", list(SUMMARY_TABLE_COLUMNS), comp.summary_table(),
                    "comparison_summary.csv")]
    if mhb:
        tables.append(Table("Multi-harmonic balance (H = 5) where single-term harmonic balance is beyond "
                            "its tolerance, against the same time-integration points",
                            list(MHB_CHECK_TABLE_COLUMNS), mhb.table(), mhb.file))
    tables.append(Table(f"The co-simulation points (x amplitude [m]; {fmu_build} FMUs); every "
                        "time-integration point is in comparison.csv",
                        list(COSIM_TABLE_COLUMNS), comp.cosim_table(), "comparison.csv"))
    return Section(
        "comparison", "Harmonic balance vs time integration vs FMU co-simulation",
        [f"Tolerances: {HB_TI_TOLERANCE:.0%} for harmonic balance vs time integration (the oscillator "
         f"issue), {COSIM_TI_TOLERANCE:.1%} for co-simulation at 400 steps per period vs time "
         "integration (the FMU issue). Deviations in the tables are in percent, as in the summary; "
         "the CSV files hold them as fractions."],
        tables=tables)


def scaling_section(s: Scaling) -> Section:
    return Section(
        "scaling", "Validation engine: 1 worker vs 2 workers (Dask LocalCluster)",
        [f"The same {s.jobs} co-simulation jobs (those of median cost in the validation "
         "sweep) on a fresh LocalCluster of 1 and of 2 single-threaded worker processes; wall "
         "time from the first submission to the last result, after the workers were started "
         "and warmed up (start-up shown apart). Results identical to the validation sweep's: "
         f"{'yes' if s.identical else 'NO'}.",
         s.comment,
         f"What the number means: with {s.jobs} whole jobs, 2 workers can at best be "
         f"{s.best_speedup:.2f}x faster (a job is not split); the per-job overhead (dispatch, "
         "result transfer) is paid once per job on either cluster; and the speed-up needs each "
         "worker on a core of its own, so on a loaded machine it falls towards 1 whatever the "
         "engine does. The run times per job on 1 and 2 workers, and the load averages, show "
         "which of these happened."],
        tables=[Table("Scaling", ["workers", "wall [s]", "start-up [s]", "sum of job times [s]", "speed-up"],
                      [[1, s.wall_1_s, s.startup_1_s, s.work_per_job_s * s.jobs, 1.0],
                       [2, s.wall_2_s, s.startup_2_s, s.work_per_job_s * s.jobs * s.slowdown_2, s.speedup]],
                      s.file),
                Table("Cost per co-simulation point (all co-simulation jobs of the sweep)",
                      ["points", "mean per point [s]", "median per point [s]", "per coupled step [us]"],
                      [[s.cosim_points, s.cost_per_point_s, s.cost_per_point_median_s, s.us_per_step]])])


def build_report(*, command: str, quick: bool, grids, fmu_source: str, sweep, contact_sections:
                 Sequence[Section], table2: Table2, comparison: ComparisonTables,
                 mhb: Optional[MHBCheck], scaling: Optional[Scaling], checks: dict,
                 failures: Sequence[dict], stages: Sequence[dict], fmu_build: str = "pythonfmu",
                 headline: str = "", success: Optional[bool] = None,
                 extra_sections: Sequence[Section] = (), extra_summary: Sequence[str] = (),
                 figure8_stability: Optional[dict] = None) -> Report:
    """The report page of :func:`oscillator.reproduce`.

    Parameters
    ----------
    command : str
        The command line shown in the report.
    quick : bool
        Coarse grids (``--quick``).
    grids
        The validation grids (``ti_freqs``, ``cosim_freqs``, ``cosim_loads``).
    fmu_source : str
        Where the FMUs came from.
    fmu_build : str
        Their build, ``"native"`` or ``"pythonfmu"`` (:mod:`oscillator.report.fmus`).
    sweep : SweepResult
        The validation sweep (message, scheduler, workers).
    contact_sections : sequence of Section
        Figures 3-6 (:func:`oscillator.report.contact_figures.contact_figures`).
    table2, comparison, mhb, scaling
        The results of the report's stages (``mhb``, ``scaling``: ``None`` if not run).
    checks : dict
        The checks of ``summary.json`` (``hb_ti_max_rel_dev``, ``cosim_ti_max_rel_dev``,
        ``hb_ti_beyond_tolerance``, ``not_periodic``, ...).
    failures : sequence of dict
        ``{"job", "error"}`` of the failed jobs.
    stages : sequence of dict
        ``{"name", "seconds", "status"}`` of the stages run so far.
    headline, success
        The verdict (:func:`verdict`), shown under the title.
    extra_sections, extra_summary
        Sections after the comparison (the normal-load study,
        :mod:`oscillator.report.normal_load`; the FE structure,
        :mod:`oscillator.report.friction_interface`) and their summary lines.
    figure8_stability : dict, optional
        ``{"unstable", "undetermined": {load: count}, "points"}``: the Hill stability of Figure 8's
        points (a paragraph of its section).
    """
    sections = list(contact_sections)
    sections += [figure8_section(figure8_stability), table2_section(table2), comparison_section(comparison, mhb, fmu_build)]
    sections += list(extra_sections)  # e.g. the normal-load study (oscillator.report.normal_load)
    if scaling is not None and scaling.measured:
        sections.append(scaling_section(scaling))
    return Report(title=TITLE, generated=_dt.datetime.now().isoformat(timespec="seconds"), command=command,
                  summary=_summary(sweep, checks, table2, mhb, scaling, failures, fmu_build) + list(extra_summary),
                  parameters=_parameters(grids, fmu_source, quick, sweep, fmu_build),
                  versions=package_versions(),
                  stages=list(stages), sections=sections, failures=list(failures), headline=headline,
                  success=success)
