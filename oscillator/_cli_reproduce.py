"""``frictionfmu reproduce`` (the report of the whole paper) and ``frictionfmu sweep`` (the same engine
on a user's grid).

Registered by :mod:`contact.cli` through :func:`register` (module listed in
``contact.cli.EXTENSIONS``).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

from ._cli import _load, _real  # the same argument types as `frf` / `timeint`

__all__ = ["register"]


def _stiffness(text: str):
    """``20`` (isotropic) or ``20,5,10`` (k_xx, k_xy, k_yy)."""
    parts = text.split(",")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid stiffness: {text!r} (a number or k_xx,k_xy,k_yy)") from None
    if len(vals) == 1:
        return vals[0]
    if len(vals) == 3:
        return tuple(vals)
    raise argparse.ArgumentTypeError(f"invalid stiffness: {text!r} (a number or k_xx,k_xy,k_yy)")


def _show(args) -> bool:
    return (not args.json) and sys.stderr.isatty()


# ------------------------------------------------------------------ reproduce
def _command(args) -> str:
    parts = ["frictionfmu", "reproduce", "--out", str(args.out)]
    for flag, on in (("--quick", args.quick), ("--resume", args.resume), ("--no-scaling", args.no_scaling),
                     ("--json", args.json)):
        if on:
            parts.append(flag)
    for flag, v in (("--scheduler", args.scheduler), ("--workers", args.workers), ("--fmu-dir", args.fmu_dir)):
        if v is not None:
            parts += [flag, str(v)]
    return " ".join(parts)


def _cmd_reproduce(args) -> dict:
    from .reproduce import reproduce

    r = reproduce(args.out, quick=args.quick, scheduler=args.scheduler, n_workers=args.workers,
                  resume=args.resume, fmu_dir=args.fmu_dir,
                  scaling=(False if args.no_scaling else None), progress=_show(args),
                  command=_command(args))
    return r.to_dict()


def _fmt_reproduce(p: dict) -> str:
    rows = [p["message"], f"open {p['index']}", "stages:"]
    for s in p["stages"]:
        rows.append(f"  {s['name']:<26} {s['seconds']:8.2f} s  {s['status']}")
    for f in p["failures"]:
        rows.append(f"  FAILED {f['job']}: {f['error']}")
    return "\n".join(rows)


# ------------------------------------------------------------------ sweep
def _grid_from_csv(path: str, args):
    """Jobs from a CSV with columns normal_load, freq_hz and optionally kind, mu, k_xx, k_xy, k_yy,
    steps_per_period, start, tag."""
    import csv

    from contact import FrictionInputError

    from .sweep import SweepJob

    p = Path(path)
    if not p.is_file():
        raise FrictionInputError(f"`--grid` file not found: {path!r}")
    jobs = []
    with open(p, newline="", encoding="utf-8") as fh:
        rd = csv.DictReader(fh)
        if rd.fieldnames is None or not {"normal_load", "freq_hz"} <= set(rd.fieldnames):
            raise FrictionInputError(f"`--grid` must have columns normal_load and freq_hz, got {rd.fieldnames!r}")
        for i, row in enumerate(rd, start=2):
            def get(name, conv, default=None):
                v = (row.get(name) or "").strip()
                if not v:
                    return default
                try:
                    return conv(v)
                except (ValueError, argparse.ArgumentTypeError):
                    raise FrictionInputError(f"`--grid` line {i}: invalid {name} {v!r}") from None
            k = None
            if (row.get("k_xx") or "").strip():
                kxx = get("k_xx", float)
                k = (kxx, get("k_xy", float, 0.0), get("k_yy", float, kxx))
            for kind in ([get("kind", str)] if get("kind", str) else args.kind):
                jobs.append(SweepJob(kind, get("normal_load", _load), get("freq_hz", float),
                                     mu=get("mu", float), k=k,
                                     steps_per_period=get("steps_per_period", int, args.steps_per_period),
                                     start=get("start", str, args.start), tag=get("tag", str, "")))
    return jobs


def _cmd_sweep(args) -> dict:
    import numpy as np

    from contact import FrictionInputError

    from .sweep import SweepJob, run_sweep, write_table

    if args.grid is not None:
        jobs = _grid_from_csv(args.grid, args)
    else:
        if args.normal_load is None:
            raise FrictionInputError("`--normal-load` (or `--grid FILE.csv`) is required")
        if args.freq is not None:
            freqs = list(args.freq)
        else:
            if args.fmin is None or args.fmax is None:
                raise FrictionInputError("`--freq F ...` or `--fmin`/`--fmax` is required")
            if not args.step > 0:
                raise FrictionInputError(f"`--step` must be > 0, got {args.step!r}")
            if args.fmax < args.fmin:
                raise FrictionInputError(f"`--fmax` must be >= `--fmin`, got {args.fmax!r} < {args.fmin!r}")
            m = int(np.floor((args.fmax - args.fmin) / args.step + 1e-9)) + 1
            freqs = [round(args.fmin + i * args.step, 12) for i in range(m)]
        jobs = []
        for kind, mu, k, n, f in itertools.product(args.kind, args.mu or [None], args.k or [None],
                                                   args.normal_load, freqs):
            if kind == "cosim" and n == "stuck":
                continue
            jobs.append(SweepJob(kind, n, f, mu=mu, k=k, steps_per_period=args.steps_per_period,
                                 start=args.start))
    if not jobs:
        raise FrictionInputError("the grid is empty")
    out = Path(args.out)
    if out.suffix.lower() not in (".csv", ".parquet"):
        raise FrictionInputError(f"`--out` must end in .csv or .parquet, got {args.out!r}")
    journal = Path(args.journal) if args.journal else out.with_name(out.name + ".jsonl")
    show = _show(args)
    t0 = time.perf_counter()

    def progress(i, n, row):
        if show:
            w = 28
            k = int(w * i / max(n, 1))
            sys.stderr.write(f"\rsweep [{'#' * k}{'.' * (w - k)}] {i}/{n} {time.perf_counter() - t0:6.1f}s")
            sys.stderr.flush()

    scheduler = "serial" if args.serial else args.scheduler
    res = run_sweep(jobs, scheduler=scheduler, n_workers=args.workers, journal=journal, resume=args.resume,
                    contact_fmu=args.contact_fmu, oscillator_fmu=args.oscillator_fmu, progress=progress)
    if show:
        sys.stderr.write("\n")
    write_table(res.rows, out)
    d = res.summary()
    d["out"] = str(out)
    d["rows"] = [{k: r.get(k) for k in ("key", "status", "amp_x", "amp_y", "aspect_ratio", "hb_amp_x",
                                         "elapsed_s", "error")} for r in res.rows]
    return d


def _fmt_sweep(p: dict) -> str:
    rows = [p["message"], f"table: {p['out']} (journal {p['journal']})"]
    for f in p["failures"]:
        rows.append(f"  FAILED {f['key']}: {f['error']}")
    return "\n".join(rows)


def register(subparsers) -> None:
    """Add ``reproduce`` and ``sweep`` to the ``frictionfmu`` CLI."""
    try:
        from contact.cli import add_json_flag
    except ImportError:  # pragma: no cover
        def add_json_flag(p):
            p.add_argument("--json", action="store_true", help="print one JSON object on stdout")

    p = subparsers.add_parser(
        "reproduce", help="reproduce the paper: figures, tables, validation sweeps, index.html",
        description="Write a report of Yang & Menq (1998): Figures 3-6 and 8, Table 2, harmonic balance "
        "checked against time integration and FMU co-simulation (run on Dask), as PNG/CSV files and a "
        "self-contained index.html.")
    p.add_argument("--out", default="report", help="report directory (default report/)")
    p.add_argument("--quick", action="store_true", help="coarser validation sweep (35-80 s on 2 cores, under 1.5 min)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="existing Dask scheduler tcp://HOST:PORT (default: a LocalCluster), or 'serial'")
    p.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: the cores)")
    p.add_argument("--resume", action="store_true", help="reuse the finished jobs of OUT/jobs.jsonl")
    p.add_argument("--fmu-dir", default=None, metavar="DIR",
                   help="directory with the FMUs (default: build them from this checkout into OUT/fmu)")
    p.add_argument("--no-scaling", action="store_true", help="skip the 1-vs-2-worker measurement")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_reproduce, format_text=_fmt_reproduce)

    s = subparsers.add_parser(
        "sweep", help="time integration / co-simulation over a grid of points, on Dask",
        description="Steady-state responses of the Table 1 oscillator over the product of the given "
        "normal loads, frequencies, friction coefficients and contact stiffnesses (or a --grid CSV), by "
        "time integration and/or FMU co-simulation, as independent Dask jobs. Rows are journaled as "
        "they arrive (OUT.jsonl); --resume computes only the missing ones.")
    s.add_argument("--normal-load", type=_load, nargs="+", metavar="N", help="normal loads [N] or 'stuck'")
    s.add_argument("--freq", type=_real, nargs="+", metavar="F", help="frequencies [Hz]")
    s.add_argument("--fmin", type=_real, default=None, help="or a grid: first frequency [Hz]")
    s.add_argument("--fmax", type=_real, default=None, help="last frequency [Hz]")
    s.add_argument("--step", type=_real, default=0.05, help="frequency step [Hz] (default 0.05)")
    s.add_argument("--mu", type=_real, nargs="+", default=None, help="friction coefficients (default 0.5)")
    s.add_argument("--k", type=_stiffness, nargs="+", default=None, metavar="K",
                   help="contact stiffnesses [N/m]: 20 or 20,5,10 for (k_xx,k_xy,k_yy) (default 20)")
    s.add_argument("--kind", nargs="+", choices=("timeint", "cosim"), default=["timeint"],
                   help="timeint (default) and/or cosim")
    s.add_argument("--steps-per-period", type=int, default=None,
                   help="default 1024 (timeint) / 400 (cosim)")
    s.add_argument("--start", choices=("hb", "rest"), default="hb",
                   help="initial state: the harmonic-balance solution (default) or rest")
    s.add_argument("--grid", default=None, metavar="CSV",
                   help="points from a CSV (columns normal_load, freq_hz[, kind, mu, k_xx, k_xy, k_yy, "
                   "steps_per_period, start, tag])")
    s.add_argument("--out", required=True, metavar="FILE", help="result table, .csv or .parquet")
    s.add_argument("--journal", default=None, help="journal (default OUT.jsonl)")
    s.add_argument("--resume", action="store_true", help="compute only the points missing from the journal")
    s.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="existing Dask scheduler tcp://HOST:PORT (default: a LocalCluster)")
    s.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: the cores)")
    s.add_argument("--serial", action="store_true", help="run in this process (no Dask)")
    s.add_argument("--contact-fmu", default=None, metavar="FMU", help="default dist/FrictionContact2D.fmu")
    s.add_argument("--oscillator-fmu", default=None, metavar="FMU", help="default dist/ModalOscillator2DOF.fmu")
    add_json_flag(s)
    s.set_defaults(handler=_cmd_sweep, format_text=_fmt_sweep)
