"""Wall times of the README's command-line figures: the report and ``surfaces``.

Usage::

    python benchmarks/bench_report.py [--full] [--cold] [--json]

Runs, each in a fresh subprocess from a temporary folder (a private FMU cache,
warmed first so the FMU build is not counted unless ``--cold``):

* ``frictionfmu reproduce --quick --out DIR`` (warm Numba cache), with its job
  count and the number of co-simulation jobs read from ``summary.json``;
* with ``--cold``: the same with an empty Numba cache and an empty FMU cache
  (what a fresh install pays once);
* with ``--full``: ``frictionfmu reproduce --out DIR``;
* ``frictionfmu surfaces --plot figure6.png`` (the table, 81 x 81 grid).

Prints the date, the machine and the 1-minute load average before and after
each run (the README's figures must come from an idle machine: load < 0.3).

``FRICTIONFMU_BENCH_SMOKE=1`` (``benchmarks/smoke.py``): only ``surfaces`` on an 11 x 11
grid; the reports (minutes even with ``--quick``) are left out, and say so
(``tests/oscillator/report/test_reproduce.py`` runs ``reproduce --quick``).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import smoke


def _load() -> float:
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def _timed(cmd, cwd, env) -> dict:
    before = _load()
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr[-3000:]}")
    return {"cmd": " ".join(cmd[1:]), "wall_s": wall, "rc": r.returncode, "load_before": before,
            "load_after": _load()}


def _summary(out: Path) -> dict:
    import csv

    s = json.loads((out / "summary.json").read_text())
    sweep = s.get("sweep") or {}
    with open(out / "validation.csv", newline="", encoding="utf-8") as f:
        kinds = [row.get("kind") for row in csv.DictReader(f)]
    return {"n_jobs": sweep.get("n_jobs", len(kinds)), "n_cosim": kinds.count("cosim"), "success": s.get("success"),
            "message": s.get("message"), "fmu_build": s.get("fmu_build"),
            "stages": s.get("stages")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--full", action="store_true", help="also the full report")
    ap.add_argument("--cold", action="store_true", help="also a cold run (empty Numba and FMU caches)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--surfaces-n", type=int, default=None,
                    help="grid points per direction of `surfaces` (default: its own, 81)")
    ap.add_argument("--no-reports", action="store_true", help="leave out the `reproduce` runs")
    smoke.tiny(ap, surfaces_n=11, no_reports=True)
    args = ap.parse_args(argv)
    exe = shutil.which("frictionfmu") or sys.exit("frictionfmu is not installed")
    res = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="minutes"),
           "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
                      f"Python {platform.python_version()}", "runs": {}}
    with tempfile.TemporaryDirectory(prefix="bench_report_") as tmpd:
        tmp = Path(tmpd)
        env = dict(os.environ, FRICTIONFMU_FMU_CACHE=str(tmp / "fmu-cache"), MPLBACKEND="Agg")
        env.pop("FRICTIONFMU_DIST", None)
        if not args.no_reports:
            warm_up = _timed([exe, "reproduce", "--quick", "--out", str(tmp / "warmup"), "--json"], tmp, env)
            res["runs"]["warm-up (FMU build, Numba cache filled)"] = warm_up
            r = _timed([exe, "reproduce", "--quick", "--out", str(tmp / "quick"), "--json"], tmp, env)
            r.update(_summary(tmp / "quick"))
            res["runs"]["reproduce --quick (warm)"] = r
        if args.cold and not args.no_reports:
            cold = dict(env, NUMBA_CACHE_DIR=str(tmp / "numba-cold"), FRICTIONFMU_FMU_CACHE=str(tmp / "fmu-cold"),
                        FRICTIONFMU_CACHE_DIR=str(tmp / "fmu-runtime-cold"))
            r = _timed([exe, "reproduce", "--quick", "--out", str(tmp / "cold"), "--json"], tmp, cold)
            r.update(_summary(tmp / "cold"))
            res["runs"]["reproduce --quick (cold: empty Numba and FMU caches)"] = r
        if args.full and not args.no_reports:
            r = _timed([exe, "reproduce", "--out", str(tmp / "full"), "--json"], tmp, env)
            r.update(_summary(tmp / "full"))
            res["runs"]["reproduce (full)"] = r
        grid = [] if args.surfaces_n is None else ["--n", str(args.surfaces_n)]
        r = _timed([exe, "surfaces", "--plot", str(tmp / "figure6.png"), *grid, "--json"], tmp, env)
        res["runs"][" ".join(["surfaces --plot figure6.png", *grid])] = r
        if args.no_reports:
            res["not_run"] = ["reproduce (--no-reports)"]
    if args.json:
        print(json.dumps(res))
        return 0
    print(f"{res['date']}  {res['machine']}")
    for name, r in res["runs"].items():
        extra = f", {r['n_jobs']} jobs ({r['n_cosim']} co-simulations)" if r.get("n_jobs") else ""
        print(f"{name:<55} {r['wall_s']:7.1f} s  (load {r['load_before']:.2f} -> {r['load_after']:.2f}{extra})")
    for name in res.get("not_run", []):
        print(f"{name:<55} not run")
    return 0


if __name__ == "__main__":
    sys.exit(main())
