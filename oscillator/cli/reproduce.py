"""``frictionfmu reproduce``: the report of the whole paper (:func:`oscillator.reproduce`).

Added to the console script by :func:`register` (see :mod:`oscillator.cli`).  Progress on stderr:
a first line at once (what the run does; a first run compiles the Numba kernels and builds the
FMUs), then per stage its name, done/total and elapsed time, a live bar on a terminal and
plain rate-limited lines otherwise (also with ``--json``, whose one JSON object stays alone on
stdout).  The co-simulation points run the native FMUs
where they are built or can be built (``--fmus auto``, :mod:`oscillator.report.fmus`); the
report states which build ran.

``--out`` must be a folder that can be written into (created if missing): an existing file, a
folder that cannot be created, or a write that fails during the run (read-only, full disk) exits 2
with the error naming ``out`` (one JSON object ``{"error": ...}`` with ``--json``); so does a
name that UTF-8 cannot encode (``$'x\\xff'``), before any work.  ``--fmu-dir`` is checked before
any work too (an existing folder holding the report's FMUs, else exit 2 naming ``fmu_dir``).  A
section of the report that could not run makes it fail (exit 1, "1 section not run: ...").  Every file of
the report is written atomically.
"""

from __future__ import annotations

from contact.cli_common import Progress

from ..report.fmus import REPORT_FMUS
from ..report.reproduce import reproduce
from .common import add_dask_options, failure_rows, subcommand

__all__ = ["register"]


def _command(args) -> str:
    """The command line as the report shows it."""
    parts = ["frictionfmu", "reproduce", "--out", str(args.out)]
    for flag, on in (("--quick", args.quick), ("--resume", args.resume), ("--no-scaling", args.no_scaling),
                     ("--json", args.json)):
        if on:
            parts.append(flag)
    for flag, v in (("--scheduler", args.scheduler), ("--workers", args.workers), ("--fmu-dir", args.fmu_dir),
                    ("--fmus", None if args.fmus == "auto" else args.fmus)):
        if v is not None:
            parts += [flag, str(v)]
    return " ".join(parts)


class _StageBars:
    """``progress(done, total, stage)`` of :func:`oscillator.reproduce` on stderr: one
    :class:`~contact.cli_common.Progress` per stage (its own clock; a live bar on a terminal,
    plain lines otherwise, also with ``--json``), after a first line saying what the run does."""

    def __init__(self, args, stream=None) -> None:
        self.args = args
        self.stream = stream
        self.stage = None
        self.bar = None

    def start(self) -> None:
        """The first line, before the first stage (a first run is silent for a while otherwise:
        the Numba kernels compile and the FMUs are built)."""
        Progress.for_args(self.args, "reproduce", stream=self.stream).note(
            f"writing the report into {self.args.out} ({'quick' if self.args.quick else 'full'}); "
            "a first run compiles the Numba kernels and builds the FMUs (several minutes), "
            "later runs reuse both")

    def __call__(self, done: int, total: int, stage: str) -> None:
        if self.stage is None:       # the first call: the arguments are checked, the work starts
            self.start()
        if stage != self.stage:
            self.close()
            self.stage = stage
            self.bar = Progress.for_args(self.args, stage, label_width=22, stream=self.stream)
        self.bar(done, total)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _cmd_reproduce(args) -> dict:
    bars = _StageBars(args)
    try:
        r = reproduce(args.out, quick=args.quick, scheduler=args.scheduler, n_workers=args.workers,
                      resume=args.resume, fmu_dir=args.fmu_dir,
                      scaling=(False if args.no_scaling else None), progress=bars,
                      command=_command(args), fmus=args.fmus)
    finally:
        bars.close()
    return r.to_dict()


def _fmt_reproduce(p: dict) -> str:
    rows = [p["message"], f"open {p['index']}", "stages:"]
    for s in p["stages"]:
        rows.append(f"  {s['name']:<26} {s['seconds']:8.2f} s  {s['status']}")
    return "\n".join(rows + failure_rows(p["failures"], "job"))


@subcommand("reproduce", handler=_cmd_reproduce, format_text=_fmt_reproduce,
            help="reproduce the paper: figures, tables, validation sweeps, index.html")
def register(p) -> None:
    """Write a report of Yang & Menq (1998): Figures 3-6 and 8, Table 2, harmonic balance checked
    against time integration and FMU co-simulation (run on Dask), as PNG/CSV files and a
    self-contained index.html."""
    p.add_argument("--out", default="report",
                   help="report folder, created if missing; not an existing file (default report/)")
    p.add_argument("--quick", action="store_true",
                   help="coarser validation grids; the first run takes several minutes (the Numba "
                   "kernels compile and the FMUs are built into the user cache), later runs are faster")
    add_dask_options(p, "existing Dask scheduler tcp://HOST:PORT (default: a LocalCluster), or 'serial'")
    p.add_argument("--resume", action="store_true", help="reuse the finished jobs of OUT/jobs.jsonl")
    p.add_argument("--fmu-dir", default=None, metavar="DIR",
                   help="folder with FrictionContact2D.fmu, ModalOscillator2DOF.fmu and the 3D pair "
                   "(its native/ pair first), checked before any work (default: $FRICTIONFMU_DIST, ./dist "
                   "if built from these sources, else the user cache, where they are built once; "
                   "copied into OUT/fmu)")
    p.add_argument("--fmus", choices=REPORT_FMUS, default="auto",
                   help="FMU build of the co-simulation points: auto (default: native when built or "
                   "buildable, else pythonfmu), native or pythonfmu")
    p.add_argument("--no-scaling", action="store_true", help="skip the 1-vs-2-worker measurement")
