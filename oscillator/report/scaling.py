"""The report's measurement of the validation engine: the same jobs on 1 and on 2 workers."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, List, Optional

import numpy as np

from ..sweep.jobs import SweepJob
from ..sweep.runner import run_sweep
from .csvfile import write_csv

__all__ = ["Scaling", "measure_scaling", "SCALING_COLUMNS"]

#: Columns of ``scaling.csv``.
SCALING_COLUMNS = ["workers", "jobs", "wall_s [s]", "startup_s [s]", "sum_job_s [s]", "identical_to_validation"]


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

    @property
    def measured(self) -> bool:
        return self.skipped is None

    def to_dict(self) -> dict:
        """The ``scaling`` object of ``summary.json`` (``{"skipped": reason}`` if skipped)."""
        if self.skipped is not None:
            return {"skipped": self.skipped}
        return {"jobs": self.jobs, "wall_1_s": self.wall_1_s, "wall_2_s": self.wall_2_s,
                "speedup": self.speedup, "startup_1_s": self.startup_1_s, "startup_2_s": self.startup_2_s,
                "cost_per_point_s": self.cost_per_point_s,
                "cost_per_point_median_s": self.cost_per_point_median_s, "cosim_points": self.cosim_points,
                "us_per_step": self.us_per_step, "identical": self.identical, "failed": self.failed,
                "file": self.file}


def measure_scaling(out: Path, rows: List[dict], fmus, n_jobs: int,
                    progress: Callable[[int, int], None]) -> Scaling:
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

    for w in (1, 2):
        s = run_sweep(jobs, n_workers=w, contact_fmu=fmus.contact, oscillator_fmu=fmus.oscillator,
                      progress=prog)
        same = all(a["amp_x"] == b["amp_x"] for a, b in zip(s.rows, pick))
        res[w] = {"wall_s": s.wall_s, "startup_s": s.startup_s, "job_seconds": s.job_seconds,
                  "failed": s.n_failed, "identical_to_validation": same}
    steps = sum(r["steps"] for r in ok)
    file = write_csv(out / "scaling.csv", SCALING_COLUMNS,
                     [[w, len(jobs), res[w]["wall_s"], res[w]["startup_s"], res[w]["job_seconds"],
                       res[w]["identical_to_validation"]] for w in (1, 2)])
    return Scaling(
        jobs=len(jobs), wall_1_s=res[1]["wall_s"], wall_2_s=res[2]["wall_s"],
        speedup=res[1]["wall_s"] / res[2]["wall_s"] if res[2]["wall_s"] > 0 else math.nan,
        startup_1_s=res[1]["startup_s"], startup_2_s=res[2]["startup_s"],
        cost_per_point_s=float(np.mean([r["elapsed_s"] for r in ok])),
        cost_per_point_median_s=float(np.median([r["elapsed_s"] for r in ok])), cosim_points=len(ok),
        us_per_step=1e6 * sum(r["elapsed_s"] for r in ok) / steps if steps else math.nan,
        identical=bool(res[1]["identical_to_validation"] and res[2]["identical_to_validation"]),
        failed=res[1]["failed"] + res[2]["failed"], file=file)
