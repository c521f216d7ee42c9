"""Tests of the scaling measurement's interpretation (``oscillator/report/scaling.py``).

Reference values: the longest-first schedule of whole jobs on 2 workers, worked by hand; the
report's own thresholds (:data:`SLOWDOWN_LOADED`, :data:`OVERHEAD_DOMINATES`).  The measurement
itself runs in ``test_reproduce.py`` (the real ``reproduce --quick``).
"""

from __future__ import annotations

import math

import pytest

from oscillator.report.scaling import (OVERHEAD_DOMINATES, SLOWDOWN_LOADED, Scaling, best_speedup,
                                       load_average)


@pytest.mark.parametrize("times, expect", [
    ([0.3] * 4, 2.0),            # 4 equal jobs: 2 each
    ([0.3] * 3, 1.5),            # 3 equal jobs: 2 + 1
    ([3.0, 1.0, 1.0, 1.0], 2.0),  # 3 | 1 + 1 + 1
    ([5.0, 1.0], 1.2),           # the long job bounds the wall time: 6 / 5
    ([1.0], 1.0),
])
def test_best_speedup(times, expect):
    assert best_speedup(times) == pytest.approx(expect)
    assert math.isnan(best_speedup([]))


def _scaling(**kw):
    base = dict(jobs=4, wall_1_s=1.48, wall_2_s=0.82, speedup=1.48 / 0.82, best_speedup=2.0,
                work_per_job_s=0.34, overhead_per_job_s=0.03, slowdown_2=1.05,
                load_start=[0.3, 0.5, 0.8], load_before=[1.9, 1.2, 0.9], load_after=[1.8, 1.2, 0.9],
                cpu_count=2, usable_cores=2, file="scaling.csv")
    base.update(kw)
    return Scaling(**base)


def test_comment_idle_machine():
    s = _scaling()
    assert not s.loaded
    c = s.comment
    assert "Speed-up 1.80 of at most 2.00 that 4 whole jobs allow" in c
    assert "340 ms of work against 30 ms of overhead" in c
    assert "Load average (1 min) 0.30 when the report started" in c and "2 usable core(s) (2 CPUs)" in c
    assert c.endswith("the engine scales as these job times allow.")
    d = s.to_dict()
    assert d["comment"] == c and d["loaded"] is False and d["load_start"] == [0.3, 0.5, 0.8]


def test_comment_loaded_machine():
    """Issue 12: a speed-up of 0.97 under load was shown with no comment.  Either sign of load
    (jobs slower on 2 workers; a core busy before the report started) says so."""
    for kw in ({"slowdown_2": SLOWDOWN_LOADED + 0.6, "speedup": 0.97},
               {"load_start": [3.1, 2.0, 1.0], "speedup": 0.97}):
        s = _scaling(**kw)
        assert s.loaded
        assert "Speed-up 0.97" in s.comment
        assert "the machine was loaded, so this speed-up measures the load, not the engine" in s.comment


def test_comment_overhead_dominates():
    s = _scaling(work_per_job_s=0.01, overhead_per_job_s=0.01 * (OVERHEAD_DOMINATES + 0.5), speedup=1.1)
    assert not s.loaded and "the overhead dominates" in s.comment


def test_skipped_and_load_average():
    s = Scaling(skipped="fewer than 2 successful co-simulation jobs")
    assert s.to_dict() == {"skipped": "fewer than 2 successful co-simulation jobs"}
    assert s.comment.startswith("not measured")
    la = load_average()
    assert len(la) == 3 and all(v >= 0.0 for v in la)
