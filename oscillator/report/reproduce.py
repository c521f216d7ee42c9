"""``frictionfmu reproduce``: the whole paper as a self-contained report, checked.

:func:`reproduce` writes into ``out``:

* Figures 3/4, 5 and 6 of the contact library with their data
  (:mod:`oscillator.report.contact_figures`);
* Figure 8 (``figure8.png``): the x-amplitude FRFs of the Table 1 oscillator
  for ``n = 0, 0.5, 1, 2, 5, 10, 15, 20`` and fully stuck by single-term
  harmonic balance (lines), with direct time-integration points over the whole
  band and FMU co-simulation points over the resonance band (markers);
  ``figure8_hb.csv``, ``validation.csv`` (every job) behind it;
* Table 2 beside the paper's printed values (``table2.csv``), time integration
  at each harmonic-balance peak;
* the harmonic balance vs time integration vs co-simulation table with the
  differences (``comparison.csv``) and the per-load summary
  (``comparison_summary.csv``);
* "Variable normal load and separation": the 3D-contact benchmark's FRFs for several
  preloads by MHB, time integration and co-simulation of the 3D FMU pair (the staged
  :class:`~oscillator.report.fmus.FMUSet`'s ``contact3d``/``oscillator3d``;
  :mod:`oscillator.report.normal_load_cosim`), the open fraction, the preload minimising the peak
  (``normal_load*.csv``, ``normal_load.png``; :mod:`oscillator.report.normal_load`);
* "A structure with a distributed friction interface": the FE benchmark structure (a cantilever
  clamped through 3D friction contact nodes, :func:`oscillator.friction_beam_model`), its linear
  limits against the FE model, its FRFs for several preloads by MHB checked against time
  integration (``friction_interface*.csv``, ``friction_interface.png``;
  :mod:`oscillator.report.friction_interface`; quick mode: a coarse version);
* "Nonlinear modes": EPMC backbones (frequency and modal damping ratio vs modal amplitude,
  :func:`oscillator.nonlinear_mode`) of both Table 1 modes for several normal loads with the forced
  peaks (each mode forced alone: checked on the backbone; Figure 8's: drawn), and of the 3D
  benchmark with its open fraction (``nonlinear_modes*.csv``, ``nonlinear_modes.png``;
  :mod:`oscillator.report.nonlinear_modes`);
* the scaling measurement of the validation engine on 1 and 2 workers
  (``scaling.csv``) and the cost per co-simulation point;
* ``index.html``: one self-contained page (figures embedded) with all of it,
  the parameters, the package versions and the run time of each stage;
  ``summary.json``: the summary printed by ``--json``.

Every file is written atomically (:func:`oscillator.report.csvfile.atomic_write`: a temporary
file in ``out``, then :func:`os.replace`).  ``out`` must be a folder that can be written into
(created if missing): an existing file, or a folder that cannot be created or written (read-only,
full), is a :class:`~contact.FrictionInputError` naming ``out``, before and during the run.

The time-integration and co-simulation points are independent jobs run by
:func:`oscillator.sweep.run_sweep` on Dask (a ``LocalCluster`` sized to the
machine, or ``scheduler``); they are journaled in ``out/jobs.jsonl`` as
they arrive, and ``resume=True`` computes only the missing ones.  A failed job
is listed in the report with its error; the others' results are kept.

FMUs (:mod:`oscillator.report.fmus`): the native pair (``docs/native.md``)
whenever it is built or can be built, else the pythonfmu pair: ``fmu_dir``
(its ``native/`` folder first) if given, checked before any work (a folder holding
``FrictionContact2D.fmu`` and ``ModalOscillator2DOF.fmu``, in it or in its ``native/``
folder, and the 3D pair ``FrictionContact3D.fmu``, ``ModalOscillator3D.fmu``; else a
:class:`~contact.FrictionInputError` naming ``fmu_dir``); otherwise the FMUs of
:func:`fmu_src.dist.find_fmus` (``$FRICTIONFMU_DIST``, ``./dist`` if built from the current
sources, else the user cache, built there once), copied into ``out/fmu/`` (native:
``out/fmu/native/``).  ``summary.json`` (``fmu_build``), the parameters and the co-simulation
table of ``index.html`` state the build that ran.

Progress: ``progress(done, total, stage)`` is called as each stage advances, first with
``(0, 0, stage)`` when it starts (``total = 0``: not known yet), so that a stage whose first step
is long (the Numba compilation of a first run) is seen to start (the library draws nothing
itself; ``frictionfmu reproduce`` passes :class:`contact.cli_common.Progress` bars).

A section that could not run (``checks["not_run"]``: the benchmark model (of "Variable normal
load and separation" or of "Nonlinear modes") or the 3D FMU pair missing, fewer than two
co-simulation jobs to measure the scaling with) makes the report fail: the headline names it
("1 section not run: ..."), ``success`` is false, ``frictionfmu reproduce`` exits 1 and the
run-time table says "not run".  Only a part switched off by an
argument (``scaling=False``, ``scheduler``) is left out silently.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from contact import FrictionInputError
from contact.cli_common import Progress, to_jsonable
from fmu_src.dist import check_caches

from ..balance.multi import hb_stability
from ..balance.single import FIG8_LOADS, frequency_grid, frequency_sweep, hb_point
from ..model.system import ModalSystem
from ..sweep.jobs import SweepJob
from ..sweep.journal import write_table
from ..sweep.runner import check_cluster_args, run_sweep
from . import html
from .compare import COSIM_TI_TOLERANCE, HB_TI_TOLERANCE, comparison_tables, mhb_check
from .contact_figures import ContactFigures, contact_figures
from .csvfile import atomic_write, check_folder_name, save_png, write_csv, write_json
from .figures import plot_figure8
from .fmus import REPORT_FMUS, check_fmu_dir, stage_fmus
from .friction_interface import friction_interface_study
from .normal_load import MODEL as NORMAL_LOAD_MODEL
from .normal_load import normal_load_study
from .normal_load_cosim import report_cosim3d
from .nonlinear_modes import TITLE as NONLINEAR_MODES_TITLE
from .nonlinear_modes import nonlinear_modes_study
from .rows import index_rows, load_label, ok_rows
from .scaling import Scaling, load_average, measure_scaling
from .sections import build_report, verdict
from .table2 import Table2, build_table2

__all__ = ["ReproduceResult", "reproduce", "validation_jobs", "check_out_dir", "check_out_dir_name",
           "HB_TI_TOLERANCE", "COSIM_TI_TOLERANCE"]

#: ``progress(done, total, stage)``: the stage ``stage`` has done ``done`` of ``total`` steps.
ProgressCallback = Callable[[int, int, str], Any]


@dataclass(frozen=True)
class Grids:
    """The validation grids of the report (``quick`` or full)."""

    ti_freqs: np.ndarray
    cosim_freqs: np.ndarray
    cosim_loads: List[float]
    scaling_jobs: int


def _grids(quick: bool) -> Grids:
    if quick:
        return Grids(np.round(np.arange(0.80, 1.7001, 0.05), 10), np.array([1.0, 1.15, 1.3, 1.45]),
                     [0.5, 2.0, 5.0, 20.0], 4)
    return Grids(np.round(np.arange(0.80, 1.7001, 0.02), 10), np.round(np.arange(0.90, 1.6001, 0.05), 10),
                 [0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0], 12)


def validation_jobs(quick: bool = False, hb_peaks: Optional[Dict[Any, List[float]]] = None) -> List[SweepJob]:
    """The report's time-integration and co-simulation jobs.

    Time integration at every load of Figure 8 over the band (0.05 Hz apart
    with ``quick``, else 0.02 Hz), plus at every harmonic-balance peak
    (``hb_peaks``: load -> peak frequencies, tag ``"table2"``); co-simulation
    over the resonance band (``quick``: 4 loads x 4 frequencies; else 7 loads
    x 0.9-1.6 Hz by 0.05 Hz).
    """
    g = _grids(quick)
    jobs: List[SweepJob] = []
    for n in FIG8_LOADS:
        for f in g.ti_freqs:
            jobs.append(SweepJob("timeint", n, float(f), tag="fig8"))
    keys = {j.key for j in jobs}
    for n, fs in (hb_peaks or {}).items():
        for f in fs:
            j = SweepJob("timeint", n, float(f), tag="table2")
            if j.key not in keys:
                jobs.append(j)
                keys.add(j.key)
    for n in g.cosim_loads:
        for f in g.cosim_freqs:
            jobs.append(SweepJob("cosim", n, float(f), tag="fig8"))
            j = SweepJob("timeint", n, float(f), tag="cosim-ref")
            if j.key not in keys:
                jobs.append(j)
                keys.add(j.key)
    return jobs


@dataclass
class ReproduceResult:
    """Result of :func:`reproduce`: the summary printed by ``--json``.

    Attributes
    ----------
    out : str
        Report directory.
    index : str
        Path of ``index.html``.
    files : list of str
        Files written (relative to ``out``).
    stages : list of dict
        ``{"name", "seconds", "status"}`` of each stage.
    checks : dict
        Measured agreement figures (see ``index.html``), as fractions [1] (the page's tables give
        them in percent); ``not_run``: ``[{"section", "reason"}]`` of the sections that could not
        run.
    failures : list of dict
        ``{"job", "error"}`` of the failed jobs.
    success : bool
        Every section ran (``checks["not_run"]`` empty: a section that could not run is a failure,
        its stage's status "not run: ..."), no failed job and no check beyond its tolerance
        (single-term harmonic balance beyond its tolerance where multi-harmonic balance agrees is
        the expected single-harmonic truncation: named in ``message``, not a failure;
        :func:`oscillator.report.sections.verdict`).
    message : str
        One line: the verdict as the headline of ``index.html`` states it (what failed, and the
        expected disagreements by name), then the folder and the run time.
    scaling : dict
        The 1-vs-2-worker measurement (``{}`` if not run).
    sweep : dict
        :meth:`oscillator.SweepResult.summary` of the validation sweep.
    fmu_build : str
        Build of the FMUs of the co-simulation points: ``"native"`` or ``"pythonfmu"``.
    """

    out: str
    index: str
    files: List[str]
    stages: List[dict]
    checks: dict
    failures: List[dict]
    success: bool
    message: str
    scaling: dict = field(default_factory=dict)
    sweep: dict = field(default_factory=dict)
    fmu_build: str = "pythonfmu"

    def to_dict(self) -> dict:
        return {"out": self.out, "index": self.index, "files": self.files, "stages": self.stages,
                "checks": self.checks, "failures": self.failures, "scaling": self.scaling,
                "sweep": self.sweep, "success": self.success, "message": self.message,
                "fmu_build": self.fmu_build}


class _Stages:
    """Runs the report's stages in order, timing each and reporting its progress."""

    def __init__(self, progress: Optional[ProgressCallback]) -> None:
        self.items: List[dict] = []
        self.progress = progress

    def run(self, name: str, fn: Callable[[Callable[[int, int], None]], Any]) -> Any:
        """``fn(progress)`` with ``progress(i, n)`` forwarded as ``self.progress(i, n, name)``."""
        cb = self.progress

        def progress(i: int, n: int, *_rest) -> None:
            if cb is not None:
                cb(i, n, name)

        t0 = time.perf_counter()
        status = "ok"
        progress(0, 0)    # the stage starts, its total not known yet
        try:
            return fn(progress)
        except BaseException as exc:
            status = f"failed: {type(exc).__name__}: {exc}"
            raise
        finally:
            self.items.append({"name": name, "seconds": time.perf_counter() - t0, "status": status})

    def mark_not_run(self, name: str, reason: str) -> None:
        """The stage ``name`` ran but its part of the report could not: status ``"not run: reason"``."""
        for item in self.items:
            if item["name"] == name:
                item["status"] = f"not run: {reason}"


# ------------------------------------------------------------------ stages
def _stage_hb(out: Path, progress) -> tuple:
    """Figure 8 by harmonic balance: the results and ``figure8_hb.csv``."""
    res = frequency_sweep(ModalSystem.yang_menq(), FIG8_LOADS, frequency_grid(), progress=progress)
    rows = []
    for r in res:
        for p, fr, on in zip(r.points, r.freq_hz, r.on_grid):
            rows.append([load_label(r.normal_load), fr, p.amp_x, p.amp_y, p.aspect_ratio, p.regime,
                         bool(on), bool(p.success)])
    name = write_csv(out / "figure8_hb.csv",
                     ["normal_load [N]", "freq_hz [Hz]", "amp_x [m]", "amp_y [m]", "aspect_ratio [-]",
                      "regime", "on_grid", "success"], rows)
    return res, name


def _table2(out: Path, rows: List[dict], hb_res) -> Table2:
    """Table 2 with time integration from the validation sweep (``table2.csv``)."""
    system = ModalSystem.yang_menq()
    idx = index_rows(rows)

    def ti_at(n, f):
        ti = idx.get(("timeint", n, round(f, 9)))
        return (ti["amp_x"], ti["aspect_ratio"]) if ti is not None and ti["status"] == "ok" else None

    t2 = build_table2(hb_res, ti_at, hb_at=lambda n, f: hb_point(system, n, f).aspect_ratio)
    t2.write_csv(out / "table2.csv")
    return t2


class _WithStability:
    """An FRF result with the per-point ``stable`` of :func:`hb_stability` (what ``plot_figure8``
    dashes)."""

    def __init__(self, result, stable: np.ndarray):
        self._result, self.stable = result, stable

    def __getattr__(self, name):
        return getattr(self._result, name)


def _figure8(out: Path, hb_res, rows: List[dict]) -> Tuple[str, dict]:
    """``figure8.png``, with the Hill stability of every harmonic-balance point (unstable segments
    dashed), and the stability counts per load (``unstable``, ``undetermined``, ``points``)."""
    def points(kind, n):
        sel = ok_rows(rows, kind, n)
        return [r["freq_hz"] for r in sel], [r["amp_x"] for r in sel]

    system = ModalSystem.yang_menq()
    curves, stab = [], {"unstable": {}, "undetermined": {}, "points": 0}
    for r in hb_res:
        st, known = hb_stability(system, r)
        curves.append(_WithStability(r, st))
        stab["unstable"][load_label(r.normal_load)] = int(np.sum(~st))
        stab["undetermined"][load_label(r.normal_load)] = int(np.sum(~known))
        stab["points"] += int(st.size)
    fig = plot_figure8(curves, ti=[points("timeint", r.normal_load) for r in hb_res],
                       cosim=[points("cosim", r.normal_load) for r in hb_res], xlim=(0.8, 1.7))
    return save_png(fig, out / "figure8.png", dpi=120), stab


def _beyond(devs: Dict[str, Any], tol: float) -> Dict[str, Any]:
    return {k: v for k, v in devs.items() if not (isinstance(v, float) and v <= tol)}


def _checks(contact: ContactFigures, comp, t2: Table2, sweep, mhb) -> dict:
    """The ``checks`` of ``summary.json`` (``contact_beyond_tolerance`` is added at the end)."""
    checks: Dict[str, Any] = {"hb_ti_max_rel_dev": comp.hb_ti_max_rel_dev,
                              "cosim_ti_max_rel_dev": comp.cosim_ti_max_rel_dev,
                              "table2_linear_rows_match_paper": t2.linear_rows_match_paper}
    checks.update({f"contact_{k}": v for k, v in contact.checks.items()})
    checks["not_periodic"] = [{"job": r["key"], "message": r["message"]} for r in sweep.rows
                              if r["status"] == "ok" and not r["success"]]
    checks["hb_ti_beyond_tolerance"] = _beyond(comp.hb_ti_max_rel_dev, HB_TI_TOLERANCE)
    checks["cosim_ti_beyond_tolerance"] = _beyond(comp.cosim_ti_max_rel_dev, COSIM_TI_TOLERANCE)
    checks["mhb_ti_max_rel_dev"] = mhb.max_rel_dev if mhb else {}
    checks["mhb_ti_beyond_tolerance"] = {k: v for k, v in checks["mhb_ti_max_rel_dev"].items()
                                         if not (v <= HB_TI_TOLERANCE)}
    return checks


#: Titles of the parts of the report that can fail to run, as the headline names them.
NORMAL_LOAD_TITLE = "Variable normal load and separation"
COSIM3D_TITLE = f"{NORMAL_LOAD_TITLE}: co-simulation of the 3D FMUs"
SCALING_TITLE = "Validation engine: 1 worker vs 2 workers"
#: The 3D benchmark of "Nonlinear modes": the same file, a name of its own (a test takes either away).
NONLINEAR_MODES_MODEL = NORMAL_LOAD_MODEL


def _not_run(stages: "_Stages", nls, scal: Optional[Scaling], nms=None) -> List[dict]:
    """``[{"section", "reason"}]`` of the parts of the report that could not run (a failure of the
    report: :func:`~oscillator.report.sections.verdict`); their stages say "not run: ...".  A part the
    caller switched off (``scaling=False``, or a ``scheduler``) is not listed."""
    items = []
    if nls.skipped:
        items.append(({"section": NORMAL_LOAD_TITLE, "reason": nls.skipped}, "normal load and separation"))
    elif nls.cosim_skipped:
        items.append(({"section": COSIM3D_TITLE, "reason": nls.cosim_skipped}, "normal load and separation"))
    if nms is not None and nms.skipped:
        items.append(({"section": NONLINEAR_MODES_TITLE, "reason": nms.skipped}, "nonlinear modes"))
    if scal is not None and not scal.measured:
        items.append(({"section": SCALING_TITLE, "reason": scal.skipped}, "scaling 1 vs 2 workers"))
    for item, stage in items:
        stages.mark_not_run(stage, item["reason"])
    return [item for item, _ in items]


def _check_progress(progress) -> Optional[ProgressCallback]:
    if progress is None or progress is False:
        return None
    if progress is True:  # compatibility: the terminal bar that the CLI draws
        return Progress(label_width=22)
    if not callable(progress):
        raise FrictionInputError("`progress` must be a callable progress(done, total, stage) or None, "
                                 f"got {progress!r}")
    return progress


def check_out_dir_name(out) -> None:
    """``out`` must be a name UTF-8 and the file system's encoding can encode (the report writes
    it into ``index.html`` and ``summary.json``; :func:`oscillator.report.csvfile.check_folder_name`),
    else a :class:`~contact.FrictionInputError` naming ``out``."""
    check_folder_name(out, "out", "the report names it in index.html and summary.json")


def check_out_dir(out) -> Path:
    """The report folder ``out``, created if missing; a :class:`~contact.FrictionInputError` naming
    ``out`` if its name cannot be encoded in UTF-8 or the file system's encoding, if it is an
    existing file, cannot be created or cannot be written into."""
    try:
        out = Path(out)
    except TypeError:
        raise FrictionInputError(f"`out` must be a folder path, got {out!r}") from None
    check_out_dir_name(out)
    if out.exists() and not out.is_dir():
        raise FrictionInputError(f"`out` must be a folder, got the existing file {str(out)!r}")
    try:
        out.mkdir(parents=True, exist_ok=True)
        # a write probe: permissions alone do not tell (root, read-only mounts, ACLs)
        with atomic_write(out / ".frictionfmu-write-test", "w"):
            pass
        (out / ".frictionfmu-write-test").unlink()
    except OSError as exc:
        raise FrictionInputError(f"`out` must be a writable folder, got {str(out)!r}: "
                                 f"{exc.strerror or exc}") from None
    return out


def _in_folder(folder: Path, name) -> bool:
    try:
        return Path(os.path.abspath(os.fsdecode(name))).is_relative_to(Path(os.path.abspath(folder)))
    except (TypeError, ValueError):
        return False


def _run_sweep_stages(stages: _Stages, out: Path, quick: bool, scheduler, n_workers, resume, fmu_dir,
                      scaling: bool, extra_jobs, fmu_choice: str, load_start) -> tuple:
    """The stages up to the validation sweep and the scaling measurement."""
    contact = stages.run("contact figures", lambda p: contact_figures(out, quick=quick, progress=p))
    hb_res, hb_file = stages.run("harmonic balance", lambda p: _stage_hb(out, p))
    fmus = stages.run("FMUs", lambda p: stage_fmus(out, fmu_dir, p, fmu_choice))
    peaks = {r.normal_load: [pk.freq_hz for pk in r.peaks] for r in hb_res}
    jobs = validation_jobs(quick, peaks) + list(extra_jobs)
    sweep = stages.run("validation sweep", lambda p: run_sweep(
        jobs, scheduler=scheduler, n_workers=n_workers, journal=out / "jobs.jsonl", resume=resume,
        contact_fmu=fmus.contact, oscillator_fmu=fmus.oscillator, fmus=fmus.build, progress=p))
    write_table(sweep.rows, out / "validation.csv")
    files = contact.files + [hb_file, "jobs.jsonl", "validation.csv"]
    scal: Optional[Scaling] = None
    if scaling:
        scal = stages.run("scaling 1 vs 2 workers", lambda p: measure_scaling(
            out, sweep.rows, fmus, _grids(quick).scaling_jobs, p, load_start=load_start))
        if scal.file:
            files.append(scal.file)
    return contact, hb_res, fmus, jobs, sweep, scal, files


def reproduce(out, *, quick: bool = False, scheduler: Optional[str] = None,
              n_workers: Optional[int] = None, resume: bool = False, fmu_dir=None,
              scaling: Optional[bool] = None, progress: Union[ProgressCallback, bool, None] = None,
              extra_jobs: Sequence[SweepJob] = (), command: Optional[str] = None,
              fmus: str = "auto") -> ReproduceResult:
    """Reproduce the paper into ``out`` (module docstring).

    Parameters
    ----------
    out : path
        Report directory (created; :func:`check_out_dir`).
    quick : bool
        Coarser validation grids (a first run takes several minutes on 2 cores while the Numba
        kernels compile and the FMUs are built; later runs are faster).
    scheduler : str, optional
        ``None``: a ``LocalCluster`` of ``n_workers`` processes; an address
        ``tcp://HOST:PORT``; ``"serial"``.
    n_workers : int, optional
        Local cluster size (default: the usable cores).
    resume : bool
        Reuse the finished jobs of ``out/jobs.jsonl``.
    fmu_dir : path, optional
        Directory holding ``FrictionContact2D.fmu`` and ``ModalOscillator2DOF.fmu``
        (the pair in its ``native/`` folder is preferred) and the 3D pair, checked before any
        work (:func:`oscillator.report.fmus.check_fmu_dir`).
    scaling : bool, optional
        Measure the validation engine on 1 and 2 workers (default: yes with
        the local cluster, no with ``scheduler``).
    progress : callable, optional
        ``progress(done, total, stage)`` as each stage advances, ``(0, 0, stage)`` first
        (``stage``: its name, as in ``stages``).  Nothing is drawn by default; ``True`` (kept for
        compatibility) draws :class:`contact.cli_common.Progress` on stderr (a live bar on a
        terminal, plain lines otherwise).
    extra_jobs : sequence of SweepJob
        Jobs added to the validation sweep (reported like the others).
    command : str, optional
        The command line shown in the report.
    fmus : {"auto", "native", "pythonfmu"}
        Build of the co-simulation FMUs: ``"auto"`` (default) the native pair
        when it is built or can be built, else pythonfmu
        (:func:`oscillator.report.fmus.stage_fmus`); ``"native"`` or an error;
        ``"pythonfmu"``.

    Returns
    -------
    ReproduceResult

    Raises
    ------
    contact.FrictionInputError
        Invalid arguments; ``out`` an existing file, a name UTF-8 cannot encode, or a folder that
        cannot be created or written into (also when a write fails during the run: read-only,
        full disk); ``fmu_dir`` missing or without the report's FMUs.  All but the writes during
        the run are checked before any work.
    PermissionError
        Without ``fmu_dir``: a user cache of FMUs that another user could write
        (:func:`fmu_src.dist.check_caches`), before any work.
    """
    check_cluster_args(scheduler, n_workers)
    if fmus not in REPORT_FMUS:
        raise FrictionInputError(f"`fmus` must be one of {', '.join(map(repr, REPORT_FMUS))}, got {fmus!r}")
    progress = _check_progress(progress)
    if fmu_dir is not None:      # before any work: a wrong folder is bad input, not failed jobs
        fmu_dir = check_fmu_dir(fmu_dir, fmus)
    else:                        # the FMUs come from the user cache: refused now, not after 15 s
        check_caches()
    out = check_out_dir(out)
    try:
        return _reproduce(out, quick, scheduler, n_workers, resume, fmu_dir, scaling, progress, extra_jobs,
                          command, fmus)
    except OSError as exc:  # a read-only or full report folder: bad input, named
        if exc.filename is None or not _in_folder(out, exc.filename):
            raise
        raise FrictionInputError(f"`out` could not be written: {os.fsdecode(exc.filename)!r}: "
                                 f"{exc.strerror or exc}") from None


def _reproduce(out: Path, quick, scheduler, n_workers, resume, fmu_dir, scaling, progress, extra_jobs,
               command, fmus) -> ReproduceResult:
    """:func:`reproduce` once its arguments are checked."""
    t_all = time.perf_counter()
    load_start = load_average()
    if scaling is None:
        scaling = scheduler is None
    stages = _Stages(progress)
    contact, hb_res, fmu_set, jobs, sweep, scal, files = _run_sweep_stages(
        stages, out, quick, scheduler, n_workers, resume, fmu_dir, scaling, extra_jobs, fmus, load_start)

    def tables(p):
        p(0, 3)
        comp = comparison_tables(out, sweep.rows)
        p(1, 3)
        t2 = _table2(out, sweep.rows, hb_res)
        p(2, 3)
        fig8, fig8_stab = _figure8(out, hb_res, sweep.rows)
        p(3, 3)
        return comp, t2, fig8, fig8_stab

    comp, t2, fig8, fig8_stab = stages.run("figure 8 and tables", tables)
    files += comp.files + [t2.file, fig8]
    over = sorted(_beyond(comp.hb_ti_max_rel_dev, HB_TI_TOLERANCE))
    mhb = None
    if over:
        mhb = stages.run("multi-harmonic check", lambda p: mhb_check(out, sweep.rows, over, progress=p))
        files.append(mhb.file)
    cosim3d, no_cosim3d = report_cosim3d(fmu_set, NORMAL_LOAD_MODEL)   # the 3D pair beside the 2D one
    nls = stages.run("normal load and separation", lambda p: normal_load_study(
        out, quick=quick, model=NORMAL_LOAD_MODEL, progress=p, cosim=cosim3d, cosim_skipped=no_cosim3d))
    files += nls.files
    fis = stages.run("friction interface", lambda p: friction_interface_study(out, quick=quick, progress=p))
    files += fis.files
    nms = stages.run("nonlinear modes", lambda p: nonlinear_modes_study(
        out, quick=quick, model=NONLINEAR_MODES_MODEL, figure8=hb_res, progress=p))
    files += nms.files
    checks = _checks(contact, comp, t2, sweep, mhb)
    checks["figure8_unstable_points"] = fig8_stab["unstable"]
    checks["figure8_stability_undetermined"] = fig8_stab["undetermined"]
    checks["contact_beyond_tolerance"] = contact.beyond_tolerance()
    checks.update(nls.checks())
    checks.update(fis.checks())
    checks.update(nms.checks())
    checks["not_run"] = _not_run(stages, nls, scal, nms)
    failures = [{"job": r["key"], "error": r["error"]} for r in sweep.failures]
    success, headline = verdict(checks, failures, len(jobs))
    report = build_report(
        command=command or (f"oscillator.reproduce.reproduce({str(out)!r}, quick={quick}, "
                            f"scheduler={scheduler!r})"),
        quick=quick, grids=_grids(quick), fmu_source=fmu_set.source, fmu_build=fmu_set.build, sweep=sweep,
        contact_sections=contact.sections, table2=t2, comparison=comp, mhb=mhb, scaling=scal,
        checks=checks, failures=failures, stages=stages.items, headline=headline, success=success,
        figure8_stability=fig8_stab,
        extra_sections=[nls.section(), fis.section(), nms.section()],
        extra_summary=[nls.summary_line(), fis.summary_line(), nms.summary_line()])
    t0 = time.perf_counter()
    index = html.write_index_html(out, report)
    stages.items.append({"name": "index.html", "seconds": time.perf_counter() - t0, "status": "ok"})
    files.append("index.html")
    msg = f"{headline} Report in {out} ({time.perf_counter() - t_all:.1f} s)."
    res = ReproduceResult(out=str(out), index=str(index), files=files, stages=stages.items, checks=checks,
                          failures=failures, success=success, message=msg,
                          scaling=scal.to_dict() if scal is not None else {}, sweep=sweep.summary(),
                          fmu_build=fmu_set.build)
    write_json(out / "summary.json", to_jsonable(res.to_dict()))
    return res
