"""The report's measurement of the validation engine: the same jobs on 1 and on 2 workers.

A speed-up alone misleads at a few jobs or on a loaded machine, so :class:`Scaling` also records
what it means (:attr:`Scaling.comment`): the best speed-up these job times allow on 2 workers
(whole jobs cannot be split), the overhead per job against the work per job (1-worker run: wall
time minus the jobs' own run times), how much slower each job ran on 2 workers than on 1 (the
workers did not get a core each: other processes' load), and the load average
(:func:`os.getloadavg`) at the start of the report and around the measurement, with the core
count.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, List, Optional, Sequence

import numpy as np

from ..sweep.jobs import SweepJob
from ..sweep.runner import default_workers, run_sweep
from .csvfile import write_csv

__all__ = ["Scaling", "measure_scaling", "load_average", "best_speedup", "SCALING_COLUMNS",
           "SLOWDOWN_LOADED", "OVERHEAD_DOMINATES", "VERDICTS"]

#: Columns of ``scaling.csv``.
SCALING_COLUMNS = ["workers", "jobs", "wall_s [s]", "startup_s [s]", "sum_job_s [s]", "identical_to_validation",
                   "load_avg_1min_before [-]", "load_avg_1min_after [-]"]

#: Jobs that ran this much slower (sum of run times) on 2 workers than on 1: the two workers did
#: not each have a core (on an idle 2-core machine the ratio is about 1.0-1.1).
SLOWDOWN_LOADED = 1.25
#: Overhead per job above this fraction of the work per job: the jobs are too short to scale.
OVERHEAD_DOMINATES = 0.25
#: The last clause of :attr:`Scaling.comment`: what the measured speed-up says.
VERDICTS = {
    "loaded": "the machine was loaded, so this speed-up measures the load, not the engine (the two "
              "workers did not each get a core); measure on an idle machine",
    "overhead": "the overhead dominates: these jobs are too short for 2 workers to pay",
    "scales": "the engine scales as these job times allow",
}


def load_average() -> List[float]:
    """:func:`os.getloadavg` (1, 5, 15 min) [-]; NaNs where the platform has none."""
    try:
        return [float(v) for v in os.getloadavg()]
    except (AttributeError, OSError):  # pragma: no cover - not Unix
        return [math.nan] * 3


def best_speedup(job_s: Sequence[float], workers: int = 2) -> float:
    """The largest speed-up whole jobs of these run times [s] allow on ``workers`` workers.

    Sum of the times over the makespan of the longest-first greedy schedule (at most 4/3 of the
    optimum, Graham 1969; exact for equal times): 2.0 for 4 equal jobs on 2 workers, 1.5 for 3.
    """
    t = sorted((float(x) for x in job_s), reverse=True)
    if not t or sum(t) <= 0.0:
        return math.nan
    load = [0.0] * workers
    for x in t:
        load[load.index(min(load))] += x
    return sum(t) / max(load)


@dataclass
class Scaling:
    """Wall time of the same co-simulation jobs on a 1-worker and a 2-worker ``LocalCluster``.

    Attributes
    ----------
    jobs : int
        Co-simulation jobs measured (those of median cost in the validation sweep).
    wall_1_s, wall_2_s : float
        Wall time from the first submission to the last result [s].
    speedup : float
        ``wall_1_s / wall_2_s``.
    startup_1_s, startup_2_s : float
        Time to start and warm the cluster [s].
    cost_per_point_s, cost_per_point_median_s : float
        Mean and median run time of the sweep's co-simulation jobs [s].
    cosim_points : int
        Successful co-simulation jobs of the sweep.
    us_per_step : float
        Run time per coupled step over those jobs [us].
    identical : bool
        Both runs gave amplitudes identical to the validation sweep's.
    failed : int
        Failed jobs of the two runs.
    file : str
        ``scaling.csv``.
    skipped : str, optional
        Why nothing was measured (then the other fields are unset).
    best_speedup : float
        The largest speed-up these jobs' run times (1-worker run) allow on 2 workers
        (:func:`best_speedup`).
    work_per_job_s : float
        Mean run time of a job on 1 worker [s].
    overhead_per_job_s : float
        ``(wall_1_s - sum of the job times) / jobs`` on 1 worker: dispatch, transfer [s].
    slowdown_2 : float
        Sum of the job times on 2 workers over that on 1 (1.0: each worker had a core).
    load_start, load_before, load_after : list of float
        :func:`os.getloadavg` (1, 5, 15 min) at the start of the report, before and after the
        measurement (the latter two include the report's own work).
    cpu_count : int
        :func:`os.cpu_count`.
    usable_cores : int
        Cores this process may use.
    """

    jobs: int = 0
    wall_1_s: float = math.nan
    wall_2_s: float = math.nan
    speedup: float = math.nan
    startup_1_s: float = math.nan
    startup_2_s: float = math.nan
    cost_per_point_s: float = math.nan
    cost_per_point_median_s: float = math.nan
    cosim_points: int = 0
    us_per_step: float = math.nan
    identical: bool = False
    failed: int = 0
    file: Optional[str] = None
    skipped: Optional[str] = None
    best_speedup: float = math.nan
    work_per_job_s: float = math.nan
    overhead_per_job_s: float = math.nan
    slowdown_2: float = math.nan
    load_start: List[float] = field(default_factory=lambda: [math.nan] * 3)
    load_before: List[float] = field(default_factory=lambda: [math.nan] * 3)
    load_after: List[float] = field(default_factory=lambda: [math.nan] * 3)
    cpu_count: int = 0
    usable_cores: int = 0

    @property
    def measured(self) -> bool:
        return self.skipped is None

    @property
    def loaded(self) -> bool:
        """The two workers did not each get a core: the jobs ran :data:`SLOWDOWN_LOADED` times
        slower on 2 workers, or other processes kept a core busy when the report started."""
        return bool(self.slowdown_2 > SLOWDOWN_LOADED
                    or self.load_start[0] > max(self.usable_cores, 1) - 0.5)

    @property
    def comment(self) -> str:
        """What :attr:`speedup` means at this job count and load (one paragraph)."""
        if not self.measured:
            return f"not measured: {self.skipped}"
        verdict = VERDICTS["loaded" if self.loaded else "overhead"
                           if self.overhead_per_job_s > OVERHEAD_DOMINATES * self.work_per_job_s else "scales"]
        return (f"Speed-up {self.speedup:.2f} of at most {self.best_speedup:.2f} that {self.jobs} whole "
                f"jobs allow on 2 workers; per job {1e3 * self.work_per_job_s:.0f} ms of work against "
                f"{1e3 * self.overhead_per_job_s:.0f} ms of overhead (1 worker: wall time minus the "
                f"jobs' own times); on 2 workers each job ran {self.slowdown_2:.2f}x as long as on 1. "
                f"Load average (1 min) {self.load_start[0]:.2f} when the report started, "
                f"{self.load_before[0]:.2f} before and {self.load_after[0]:.2f} after this "
                f"measurement (these include the report's own sweep), on {self.usable_cores} usable "
                f"core(s) ({self.cpu_count} CPUs): {verdict}.")

    def to_dict(self) -> dict:
        """The ``scaling`` object of ``summary.json`` (``{"skipped": reason}`` if skipped)."""
        if self.skipped is not None:
            return {"skipped": self.skipped}
        return {"jobs": self.jobs, "wall_1_s": self.wall_1_s, "wall_2_s": self.wall_2_s,
                "speedup": self.speedup, "startup_1_s": self.startup_1_s, "startup_2_s": self.startup_2_s,
                "cost_per_point_s": self.cost_per_point_s,
                "cost_per_point_median_s": self.cost_per_point_median_s, "cosim_points": self.cosim_points,
                "us_per_step": self.us_per_step, "identical": self.identical, "failed": self.failed,
                "file": self.file, "best_speedup": self.best_speedup, "work_per_job_s": self.work_per_job_s,
                "overhead_per_job_s": self.overhead_per_job_s, "slowdown_2": self.slowdown_2,
                "load_start": list(self.load_start), "load_before": list(self.load_before),
                "load_after": list(self.load_after), "cpu_count": self.cpu_count,
                "usable_cores": self.usable_cores, "loaded": self.loaded, "comment": self.comment}


def measure_scaling(out: Path, rows: List[dict], fmus, n_jobs: int,
                    progress: Callable[[int, int], None],
                    load_start: Optional[Sequence[float]] = None) -> Scaling:
    """Run ``n_jobs`` co-simulation jobs of median cost on 1 and on 2 workers; write ``scaling.csv``.

    Parameters
    ----------
    out : Path
        Report directory.
    rows : list of dict
        Rows of the validation sweep.
    fmus
        With ``contact`` and ``oscillator``: the FMU paths.
    n_jobs : int
        Jobs to measure.
    progress : callable
        ``progress(i, n)`` after each job of the two runs.
    load_start : sequence of 3 float, optional
        :func:`load_average` when the report started (default: now).
    """
    ok = [r for r in rows if r["kind"] == "cosim" and r["status"] == "ok"]
    if len(ok) < 2:
        return Scaling(skipped="fewer than 2 successful co-simulation jobs")
    # the jobs of median cost: outliers (a slow, non-converging point) would measure the
    # longest job, not the engine
    ok.sort(key=lambda r: r["elapsed_s"])
    m = min(n_jobs, len(ok))
    lo = (len(ok) - m) // 2
    pick = ok[lo:lo + m]
    jobs = [SweepJob("cosim", r["normal_load"], r["freq_hz"], tag="scaling") for r in pick]
    res = {}
    total = 2 * len(jobs)
    done = [0]

    def prog(i, n, row):
        done[0] += 1
        progress(done[0], total)

    load_start = list(load_start) if load_start is not None else load_average()
    for w in (1, 2):
        before = load_average()
        s = run_sweep(jobs, n_workers=w, contact_fmu=fmus.contact, oscillator_fmu=fmus.oscillator,
                      progress=prog)
        same = all(a["amp_x"] == b["amp_x"] for a, b in zip(s.rows, pick))
        res[w] = {"wall_s": s.wall_s, "startup_s": s.startup_s, "job_seconds": s.job_seconds,
                  "failed": s.n_failed, "identical_to_validation": same, "load_before": before,
                  "load_after": load_average(), "times": [r.get("elapsed_s") or 0.0 for r in s.rows]}
    steps = sum(r["steps"] for r in ok)
    file = write_csv(out / "scaling.csv", SCALING_COLUMNS,
                     [[w, len(jobs), res[w]["wall_s"], res[w]["startup_s"], res[w]["job_seconds"],
                       res[w]["identical_to_validation"], res[w]["load_before"][0], res[w]["load_after"][0]]
                      for w in (1, 2)])
    n = len(jobs)
    j1, j2 = res[1]["job_seconds"], res[2]["job_seconds"]
    return Scaling(
        best_speedup=best_speedup(res[1]["times"]), work_per_job_s=j1 / n,
        overhead_per_job_s=max(res[1]["wall_s"] - j1, 0.0) / n,
        slowdown_2=j2 / j1 if j1 > 0 else math.nan, load_start=load_start,
        load_before=res[1]["load_before"], load_after=res[2]["load_after"],
        cpu_count=os.cpu_count() or 0, usable_cores=default_workers(),
        jobs=len(jobs), wall_1_s=res[1]["wall_s"], wall_2_s=res[2]["wall_s"],
        speedup=res[1]["wall_s"] / res[2]["wall_s"] if res[2]["wall_s"] > 0 else math.nan,
        startup_1_s=res[1]["startup_s"], startup_2_s=res[2]["startup_s"],
        cost_per_point_s=float(np.mean([r["elapsed_s"] for r in ok])),
        cost_per_point_median_s=float(np.median([r["elapsed_s"] for r in ok])), cosim_points=len(ok),
        us_per_step=1e6 * sum(r["elapsed_s"] for r in ok) / steps if steps else math.nan,
        identical=bool(res[1]["identical_to_validation"] and res[2]["identical_to_validation"]),
        failed=res[1]["failed"] + res[2]["failed"], file=file)
