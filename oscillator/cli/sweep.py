"""``frictionfmu sweep``: the report's validation engine on a user's grid of points.

Added to the console script by :func:`register` (see :mod:`oscillator.cli`).  The jobs are the
product of the given normal loads, frequencies, friction coefficients, stiffnesses and kinds, or
the rows of a ``--grid`` CSV; :func:`oscillator.run_sweep` runs them on Dask and the table is
written by :func:`oscillator.write_table`.  ``--native`` runs the co-simulation jobs with the native
FMUs (``dist/native/``); each row records the build that ran (``fmu_build``).  ``--kind mhb``
makes one frequency response by multi-harmonic balance over all the frequencies per load set
(:class:`oscillator.sweep.MHBJob`: ``--model FILE`` or Table 1, ``--normal-load`` or
``--load-scale``, ``--mu``, ``--k``, ``--harmonics``, ``--samples``); a sweep in which such an FRF
did not converge exits 1 as well.

Every input is checked before a job runs (exit 2): each point (:class:`oscillator.sweep.SweepJob`),
at most :data:`oscillator.sweep.MAX_JOBS` jobs, a ``--grid`` file of at most
:data:`GRID_MAX_BYTES` of UTF-8 CSV, ``--out`` and ``--journal`` writable regular files.  A sweep
in which a job failed exits 1 and says in one line how many failed and why (``message``).  A journal
that already holds rows is refused (exit 2) unless ``--resume`` continues it or ``--overwrite``
replaces it; one another sweep is writing is refused (exit 2, "journal in use").
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import math
import os
import stat
from pathlib import Path
from typing import List

import numpy as np

from contact import FrictionInputError
from contact.validation import check_scalar
from contact.cli_common import Progress, parse_int, parse_real

from ..model.io import check_csv_row, csv_header, excerpt
from ..sweep.jobs import MAX_JOBS, SweepJob, check_job_count
from ..sweep.journal import check_output_path, write_table
from ..sweep.mhb import MHBJob, make_mhb_grid
from ..sweep.runner import run_sweep
from .common import add_dask_options, failure_rows, parse_normal_load, parse_stiffness, subcommand

__all__ = ["register"]


#: Largest ``--grid`` CSV file read [bytes].
GRID_MAX_BYTES = 64 * 2**20


def _read_grid_text(path: str) -> str:
    """The ``--grid`` file as text: a regular file of at most GRID_MAX_BYTES, UTF-8 (a BOM is dropped)."""
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise FrictionInputError(f"`--grid` file not found: {path!r}") from None
    except OSError as exc:
        raise FrictionInputError(f"`--grid` {path!r} cannot be read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise FrictionInputError(f"`--grid` must be a regular file, got {path!r}")
    if st.st_size > GRID_MAX_BYTES:
        raise FrictionInputError(f"`--grid` must be at most {GRID_MAX_BYTES} bytes, got {st.st_size}")
    try:
        with open(p, "rb") as fh:
            data = fh.read(GRID_MAX_BYTES + 1)
    except OSError as exc:
        raise FrictionInputError(f"`--grid` {path!r} cannot be read: {exc.strerror or exc}") from None
    try:
        return data[:GRID_MAX_BYTES].decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise FrictionInputError(f"`--grid` must be UTF-8 text, got invalid byte(s) on line {line}") from None


def _grid_from_csv(path: str, args) -> List[SweepJob]:
    """Jobs from a CSV with columns normal_load, freq_hz and optionally kind, mu, k_xx, k_xy, k_yy,
    steps_per_period, start, tag (at most MAX_JOBS jobs).  The header and the rows follow the rule
    of every CSV table the package reads (:func:`oscillator.model.io.csv_header`,
    :func:`~oscillator.model.io.check_csv_row`): no column twice, one value per column; empty lines
    are skipped."""
    rd = csv.reader(io.StringIO(_read_grid_text(path), newline=""))
    shown = excerpt(path, 200)
    jobs: List[SweepJob] = []
    try:
        first = next((r for r in rd if r), None)
        head = csv_header(first or [], "--grid", shown)
        if not {"normal_load", "freq_hz"} <= set(head):
            raise FrictionInputError("`--grid` must have columns normal_load and freq_hz, got "
                                     f"{head!r:.200}")
        for cells in rd:
            if not cells:
                continue
            i = rd.line_num
            check_csv_row(cells, head, i, "--grid", shown)
            try:
                jobs.extend(_grid_row_jobs(dict(zip(head, cells)), i, args))
            except FrictionInputError as exc:
                raise FrictionInputError(f"`--grid` line {i}: {exc}") from None
            check_job_count(len(jobs), "`--grid`")
    except csv.Error as exc:       # a NUL byte, a field over csv.field_size_limit(), ...
        raise FrictionInputError(f"`--grid` line {rd.line_num}: not a valid CSV row ({exc})") from None
    return jobs


def _grid_row_jobs(row: dict, i: int, args) -> List[SweepJob]:
    def get(name, conv, default=None):
        v = (row.get(name) or "").strip()
        if not v:
            return default
        try:
            return conv(v)
        except (ValueError, argparse.ArgumentTypeError):
            raise FrictionInputError(f"invalid {name} {v!r:.80}") from None
    k = None
    if (row.get("k_xx") or "").strip():
        kxx = get("k_xx", float)
        k = (kxx, get("k_xy", float, 0.0), get("k_yy", float, kxx))
    return [SweepJob(kind, get("normal_load", parse_normal_load), get("freq_hz", float),
                     mu=get("mu", float), k=k,
                     steps_per_period=get("steps_per_period", int, args.steps_per_period),
                     start=get("start", str, args.start), tag=get("tag", str, ""))
            for kind in ([get("kind", str)] if get("kind", str) else args.kind)]


def _frequencies(args) -> List[float]:
    """``--freq``, or the grid ``--fmin``..``--fmax`` by ``--step`` (at most MAX_JOBS points)."""
    if args.freq is not None:
        return list(args.freq)
    if args.fmin is None or args.fmax is None:
        raise FrictionInputError("`--freq F ...` or `--fmin`/`--fmax` is required")
    fmin = check_scalar("--fmin", args.fmin, minimum=0.0, strict=True)
    fmax = check_scalar("--fmax", args.fmax, minimum=0.0, strict=True)
    step = check_scalar("--step", args.step, minimum=0.0, strict=True)
    if fmax < fmin:
        raise FrictionInputError(f"`--fmax` must be >= `--fmin`, got {fmax!r} < {fmin!r}")
    span = (fmax - fmin) / step                       # may be inf for a tiny step: no int() of it
    if not span + 1 <= MAX_JOBS:
        raise FrictionInputError(f"`--fmin`/`--fmax`/`--step` must give at most {MAX_JOBS} frequencies "
                                 f"(MAX_JOBS), got {span + 1:.6g}")
    m = int(np.floor(span + 1e-9)) + 1
    return [round(fmin + i * step, 12) for i in range(m)]


#: Options of the ``mhb`` kind only (dest, flag).
_MHB_ONLY = (("model", "--model"), ("load_scale", "--load-scale"), ("harmonics", "--harmonics"),
             ("samples", "--samples"))


def _check_kind_options(args) -> None:
    """The ``mhb`` options need ``--kind mhb``; ``--grid`` makes point jobs only."""
    if "mhb" not in args.kind:
        for dest, flag in _MHB_ONLY:
            if getattr(args, dest) is not None:
                raise FrictionInputError(f"`{flag}` applies to `--kind mhb` only, got --kind {' '.join(args.kind)}")
    if args.grid is not None and "mhb" in args.kind:
        raise FrictionInputError("`--grid` gives points (timeint, cosim): give an mhb study with "
                                 "--normal-load or --load-scale and --freq or --fmin/--fmax")
    if args.load_scale is not None and args.normal_load is not None:
        raise FrictionInputError("`--load-scale` and `--normal-load` must not both be given (one load "
                                 "set per job: a normal load for every contact, or the model's loads scaled)")
    for dest, flag in _MHB_ONLY[:2]:            # they change the model: the points would run another
        if getattr(args, dest) is not None and set(args.kind) != {"mhb"}:
            raise FrictionInputError(f"`{flag}` applies to `--kind mhb` only (the points run Table 1): give "
                                     f"--kind mhb alone, got --kind {' '.join(args.kind)}")


def _mhb_jobs(args, freqs) -> List[MHBJob]:
    """One FRF job per load set (``--normal-load`` or ``--load-scale``), ``mu`` and ``k``."""
    check_job_count(math.prod(map(len, (args.mu or [None], args.k or [None],
                                        args.normal_load or args.load_scale or [None]))), "the grid")
    return make_mhb_grid(args.model, freqs, normal_loads=args.normal_load or [None],
                         load_scales=args.load_scale or [None], mus=args.mu or [None], ks=args.k or [None],
                         harmonics=5 if args.harmonics is None else args.harmonics,
                         samples=256 if args.samples is None else args.samples)


def _jobs(args) -> list:
    """The jobs of ``--grid``, or the product of the grid options (no co-simulation of 'stuck');
    ``--kind mhb``: one FRF over all the frequencies per load set, ``mu`` and ``k``."""
    _check_kind_options(args)
    points = [k for k in args.kind if k != "mhb"]
    if args.grid is not None:
        jobs = _grid_from_csv(args.grid, args)
    else:
        if args.normal_load is None and (points or args.model is None) and args.load_scale is None:
            raise FrictionInputError("`--normal-load` (or `--grid FILE.csv`) is required")
        freqs = _frequencies(args)
        jobs = _mhb_jobs(args, freqs) if "mhb" in args.kind else []
        axes = (points, args.mu or [None], args.k or [None], args.normal_load or [], freqs)
        check_job_count(len(jobs) + math.prod(map(len, axes)), "the grid")          # before building it
        jobs += [SweepJob(kind, n, f, mu=mu, k=k, steps_per_period=args.steps_per_period, start=args.start)
                 for kind, mu, k, n, f in itertools.product(*axes)
                 if not (kind == "cosim" and n == "stuck")]
    if not jobs:
        raise FrictionInputError("the grid is empty")
    return jobs


def _cmd_sweep(args) -> dict:
    jobs = _jobs(args)
    out = Path(args.out)
    if out.suffix.lower() not in (".csv", ".parquet"):
        raise FrictionInputError(f"`--out` must end in .csv or .parquet, got {args.out!r}")
    journal = Path(args.journal) if args.journal else out.with_name(out.name + ".jsonl")
    check_output_path(out, "--out")                  # before any job runs
    check_output_path(journal, "--journal")
    if out.resolve() == journal.resolve():
        raise FrictionInputError(f"`--journal` must not be the `--out` file, got {str(journal)!r}")
    for name in ("contact_fmu", "oscillator_fmu"):     # a path given must name a file: bad input
        given = getattr(args, name)
        if given is not None and any(j.kind == "cosim" for j in jobs) and not Path(given).is_file():
            raise FrictionInputError(f"`--{name.replace('_', '-')}` not found: {str(given)!r}")
    scheduler = "serial" if args.serial else args.scheduler
    with Progress.for_args(args, "sweep") as bar:
        res = run_sweep(jobs, scheduler=scheduler, n_workers=args.workers, journal=journal,
                        resume=args.resume, overwrite=args.overwrite, contact_fmu=args.contact_fmu,
                        oscillator_fmu=args.oscillator_fmu, fmus="native" if args.native else "pythonfmu",
                        progress=bar)
    try:
        write_table(res.rows, out)
    except FrictionInputError as exc:
        raise FrictionInputError(f"{exc} (the {len(res.rows)} rows are in the journal {str(journal)!r}: "
                                 "run again with --resume)") from None
    d = res.summary()
    d["out"] = str(out)
    unconverged = [r for r in res.rows if r["kind"] == "mhb" and r["status"] == "ok" and not r["success"]]
    if unconverged and d["success"]:           # an FRF that did not converge: exit 1, as `frf` does
        d["success"] = False
        d["message"] += (f"; {len(unconverged)} frequency response(s) not converged, first "
                         f"{unconverged[0]['key']}: {' '.join(str(unconverged[0]['message']).split())[:200]}")
    d["rows"] = [{k: r.get(k) for k in ("key", "status", "amp_x", "amp_y", "aspect_ratio", "hb_amp_x",
                                         "elapsed_s", "error", "fmu_build", "success", "peak_freq_hz",
                                         "peak_amp_x", "n_peaks")} for r in res.rows]
    return d


def _fmt_sweep(p: dict) -> str:
    rows = [p["message"], f"table: {p['out']} (journal {p['journal']})"]
    for r in p["rows"]:
        if r["key"].startswith("mhb|") and r["status"] == "ok":
            load = r["key"].split("|")[2]
            top = ("no converged point" if r["peak_amp_x"] is None else
                   f"largest x amplitude {r['peak_amp_x']:.6g} m at {r['peak_freq_hz']:.6g} Hz")
            rows.append(f"  mhb {load}: {top}, {r['n_peaks']} peak(s){'' if r['success'] else ', NOT converged'}")
    return "\n".join(rows + failure_rows(p["failures"], "key"))


@subcommand("sweep", handler=_cmd_sweep, format_text=_fmt_sweep,
            help="time integration / co-simulation over a grid of points, on Dask")
def register(s) -> None:
    """Steady-state responses of the Table 1 oscillator over the product of the given normal loads,
    frequencies, friction coefficients and contact stiffnesses (or a --grid CSV), by time
    integration and/or FMU co-simulation, as independent Dask jobs; --kind mhb: one frequency
    response by multi-harmonic balance per load set (of --model or Table 1) as a job. Rows are
    journaled as they arrive (OUT.jsonl, locked while a sweep writes it); --resume computes only the
    missing ones, --overwrite replaces a journal that holds rows."""
    s.add_argument("--normal-load", type=parse_normal_load, nargs="+", metavar="N",
                   help="normal loads [N] or 'stuck' (mhb with --model: every contact at each load, a 3D "
                   "contact at each preload n0; without: the model's own loads)")
    s.add_argument("--freq", type=parse_real, nargs="+", metavar="F", help="frequencies [Hz]")
    s.add_argument("--fmin", type=parse_real, default=None, help="or a grid: first frequency [Hz]")
    s.add_argument("--fmax", type=parse_real, default=None, help="last frequency [Hz]")
    s.add_argument("--step", type=parse_real, default=0.05, help="frequency step [Hz] (default 0.05)")
    s.add_argument("--mu", type=parse_real, nargs="+", default=None, help="friction coefficients [1] (default 0.5)")
    s.add_argument("--k", type=parse_stiffness, nargs="+", default=None, metavar="K",
                   help="contact stiffnesses [N/m]: 20 or 20,5,10 for (k_xx,k_xy,k_yy) (default 20)")
    s.add_argument("--kind", nargs="+", choices=("timeint", "cosim", "mhb"), default=["timeint"],
                   help="timeint (default), cosim (points) and/or mhb (one multi-harmonic-balance FRF over "
                   "all the frequencies per load set)")
    s.add_argument("--model", metavar="FILE", default=None,
                   help="mhb: modal model with its contacts (JSON, or a CSV mode table; docs/mhb.md) instead of "
                   "Table 1; its content's SHA-256 is in the job key")
    s.add_argument("--load-scale", type=parse_real, nargs="+", default=None, metavar="S",
                   help="mhb: factors [1] on the model's normal loads and 3D preloads n0 (one FRF each), instead "
                   "of --normal-load (every contact at that load or preload)")
    s.add_argument("--harmonics", type=parse_int, default=None, metavar="H",
                   help="mhb: harmonics 0..H (default 5)")
    s.add_argument("--samples", type=parse_int, default=None, metavar="S",
                   help="mhb: AFT samples per period (default 256, >= 4H + 4)")
    s.add_argument("--steps-per-period", type=parse_int, default=None,
                   help="default 1024 (timeint) / 400 (cosim)")
    s.add_argument("--start", choices=("hb", "rest"), default="hb",
                   help="initial state: the harmonic-balance solution (default) or rest")
    s.add_argument("--grid", default=None, metavar="CSV",
                   help="points from a CSV (columns normal_load, freq_hz[, kind, mu, k_xx, k_xy, k_yy, "
                   "steps_per_period, start, tag])")
    s.add_argument("--out", required=True, metavar="FILE", help="result table, .csv or .parquet")
    s.add_argument("--journal", default=None, help="journal (default OUT.jsonl)")
    again = s.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true", help="compute only the points missing from the journal")
    again.add_argument("--overwrite", action="store_true",
                       help="replace a journal that already holds rows (without it, or --resume, such a "
                       "journal is refused)")
    add_dask_options(s, "existing Dask scheduler tcp://HOST:PORT (default: a LocalCluster)")
    s.add_argument("--serial", action="store_true", help="run in this process (no Dask)")
    s.add_argument("--native", action="store_true",
                   help="co-simulate with the native FMUs (dist/native/, `frictionfmu build-fmu --native`) "
                   "instead of the pythonfmu ones; --contact-fmu and --oscillator-fmu still win")
    s.add_argument("--contact-fmu", default=None, metavar="FMU", help="default dist/FrictionContact2D.fmu")
    s.add_argument("--oscillator-fmu", default=None, metavar="FMU", help="default dist/ModalOscillator2DOF.fmu")
