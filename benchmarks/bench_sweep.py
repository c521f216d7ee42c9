#!/usr/bin/env python3
"""Wall time of a validation sweep on 1 vs 2 Dask workers, and the cost per co-simulation point.

The jobs are those of ``frictionfmu reproduce`` (:func:`oscillator.report.reproduce.validation_jobs`):
by default the co-simulation jobs of the quick report (4 loads x 4
frequencies) plus its time-integration jobs.  Each configuration runs on a
fresh ``LocalCluster`` of single-threaded worker processes; the wall time is
measured from the first submission to the last result, after the workers
were started and warmed up (start-up printed apart).  The rows of every run
must be identical (the worker count does not change a number).

Usage::

    python benchmarks/bench_sweep.py [--full] [--workers 1 2] [--dist DIR] [--json]

``--dist`` uses already built FMUs (default: build into a temporary folder).
``FRICTIONFMU_BENCH_SMOKE=1`` (``benchmarks/smoke.py``): one time-integration and one
co-simulation job (``--max-jobs``) on one worker, the FMUs of the user cache
(``fmu_src.dist.cached_build``).
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import smoke  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--full", action="store_true", help="the full report's jobs (7 loads x 15 frequencies)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--dist", default=None, help="directory with the built FMUs")
    ap.add_argument("--no-timeint", action="store_true", help="co-simulation jobs only")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--max-jobs", type=int, default=None,
                    help="at most this many jobs of each kind (default: all)")
    smoke.tiny(ap, workers=[1], max_jobs=1)
    args = ap.parse_args()

    from oscillator.report.reproduce import validation_jobs
    from oscillator.sweep import default_workers, run_sweep

    if args.dist is None and smoke.enabled():
        from fmu_src.dist import cached_build

        dist = Path(cached_build()["contact"]).parent
    elif args.dist is None:
        tmp = tempfile.mkdtemp(prefix="bench_sweep_")
        subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), "--out", tmp], check=True,
                       capture_output=True)
        dist = Path(tmp)
    else:
        dist = Path(args.dist)
    fmus = {"contact_fmu": dist / "FrictionContact2D.fmu", "oscillator_fmu": dist / "ModalOscillator2DOF.fmu"}
    jobs = validation_jobs(quick=not args.full)
    if args.no_timeint:
        jobs = [j for j in jobs if j.kind == "cosim"]
    if args.max_jobs is not None:
        m = args.max_jobs
        jobs = [j for j in jobs if j.kind == "timeint"][:m] + [j for j in jobs if j.kind == "cosim"][:m]
    n_cos = sum(j.kind == "cosim" for j in jobs)
    runs = {}
    ref = None
    for w in args.workers:
        t0 = time.perf_counter()
        r = run_sweep(jobs, n_workers=w, **fmus)
        total = time.perf_counter() - t0
        rows = [(x["key"], x["amp_x"], x["status"]) for x in r.rows]
        if ref is None:
            ref = rows
        cos = [x for x in r.rows if x["kind"] == "cosim" and x["status"] == "ok"]
        runs[w] = {"wall_s": r.wall_s, "startup_s": r.startup_s, "total_s": total, "sum_job_s": r.job_seconds,
                   "failed": r.n_failed, "identical_to_first": rows == ref,
                   "cosim_mean_s": sum(x["elapsed_s"] for x in cos) / max(len(cos), 1),
                   "cosim_us_per_step": 1e6 * sum(x["elapsed_s"] for x in cos) / max(sum(x["steps"] for x in cos), 1)}
    base = runs[args.workers[0]]["wall_s"]
    out = {"machine": f"{platform.processor() or platform.machine()}, {default_workers()} usable cores",
           "jobs": len(jobs), "cosim_jobs": n_cos, "runs": {str(k): v for k, v in runs.items()},
           "speedup": {str(w): base / runs[w]["wall_s"] for w in args.workers}}
    if args.json:
        print(json.dumps(out))
        return
    print(f"{len(jobs)} jobs ({n_cos} co-simulation), {out['machine']}")
    print(f"{'workers':>8} {'wall [s]':>9} {'start-up [s]':>13} {'sum of jobs [s]':>16} {'speed-up':>9} "
          f"{'cosim point [s]':>16} {'us/step':>8} identical")
    for w in args.workers:
        r = runs[w]
        print(f"{w:>8} {r['wall_s']:9.2f} {r['startup_s']:13.2f} {r['sum_job_s']:16.2f} "
              f"{out['speedup'][str(w)]:9.2f} {r['cosim_mean_s']:16.3f} {r['cosim_us_per_step']:8.1f} "
              f"{r['identical_to_first']}")


if __name__ == "__main__":
    main()
