"""``frictionfmu reproduce``: the report of the whole paper (:func:`oscillator.reproduce`).

Added to the console script by :func:`register` (see :mod:`oscillator.cli`).  One progress bar
per stage on a terminal (none with ``--json``).  The co-simulation points run the native FMUs
where they are built or can be built (``--fmus auto``, :mod:`oscillator.report.fmus`); the
report states which build ran.

``--out`` must be a folder that can be written into (created if missing): an existing file, a
folder that cannot be created, or a write that fails during the run (read-only, full disk) exits 2
with the error naming ``out`` (one JSON object ``{"error": ...}`` with ``--json``).  Every file of
the report is written atomically.
"""

from __future__ import annotations

from contact.cli_common import Progress, add_json_flag

from ..report.fmus import REPORT_FMUS
from ..report.reproduce import reproduce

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
    """``progress(done, total, stage)`` of :func:`oscillator.reproduce`: one
    :class:`~contact.cli_common.Progress` bar per stage (its own clock), silent with ``--json``."""

    def __init__(self, args) -> None:
        self.args = args
        self.stage = None
        self.bar = None

    def __call__(self, done: int, total: int, stage: str) -> None:
        if stage != self.stage:
            self.close()
            self.stage, self.bar = stage, Progress.for_args(self.args, stage, label_width=22)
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
    for f in p["failures"]:
        rows.append(f"  FAILED {f['job']}: {f['error']}")
    return "\n".join(rows)


def register(subparsers) -> None:
    """Add ``reproduce`` to the ``frictionfmu`` CLI."""
    p = subparsers.add_parser(
        "reproduce", help="reproduce the paper: figures, tables, validation sweeps, index.html",
        description="Write a report of Yang & Menq (1998): Figures 3-6 and 8, Table 2, harmonic balance "
        "checked against time integration and FMU co-simulation (run on Dask), as PNG/CSV files and a "
        "self-contained index.html.")
    p.add_argument("--out", default="report",
                   help="report folder, created if missing; not an existing file (default report/)")
    p.add_argument("--quick", action="store_true", help="coarser validation sweep (35-80 s on 2 cores, under 1.5 min)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="existing Dask scheduler tcp://HOST:PORT (default: a LocalCluster), or 'serial'")
    p.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: the cores)")
    p.add_argument("--resume", action="store_true", help="reuse the finished jobs of OUT/jobs.jsonl")
    p.add_argument("--fmu-dir", default=None, metavar="DIR",
                   help="directory with the FMUs (default: build them from this checkout into OUT/fmu)")
    p.add_argument("--fmus", choices=REPORT_FMUS, default="auto",
                   help="FMU build of the co-simulation points: auto (default: native when built or "
                   "buildable, else pythonfmu), native or pythonfmu")
    p.add_argument("--no-scaling", action="store_true", help="skip the 1-vs-2-worker measurement")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_reproduce, format_text=_fmt_reproduce)
