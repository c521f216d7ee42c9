"""oscillator.sweep.jobs: job identity and validation, the job function.

Reference values: the library functions themselves (see test_runner.py).
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contact import FrictionInputError
from oscillator.sweep import COLUMNS, SweepJob, run_job


def test_job_key_and_validation():
    a = SweepJob("timeint", 5, 1.3)
    assert a.key == SweepJob("timeint", 5.0, 1.3).key
    assert a.key != SweepJob("timeint", 5.0, 1.3 + 1e-15).key
    assert a.key != SweepJob("cosim", 5.0, 1.3).key
    assert a.spp == 1024 and SweepJob("cosim", 5.0, 1.3).spp == 400
    assert SweepJob("timeint", 5, 1.3, k=20).stiffness == (20.0, 0.0, 20.0)
    assert SweepJob.from_dict(a.to_dict()) == a
    with pytest.raises(FrictionInputError, match="`kind`"):
        SweepJob("mhb", 5, 1.3)
    with pytest.raises(FrictionInputError, match="'stuck'"):
        SweepJob("cosim", "stuck", 1.3)
    with pytest.raises(FrictionInputError, match="`normal_load`"):
        SweepJob("timeint", "loose", 1.3)
    with pytest.raises(FrictionInputError, match="`k`"):
        SweepJob("timeint", 5, 1.3, k=(1.0, 2.0))
    with pytest.raises(FrictionInputError, match="`start`"):
        SweepJob("timeint", 5, 1.3, start="warm")


@settings(deadline=None, max_examples=50)
@given(st.floats(0, 1e3), st.floats(0.1, 10), st.floats(0.1, 10))
def test_keys_distinguish_points(n, f1, f2):
    """The journal identifies jobs by key: different points never share one."""
    k1 = SweepJob("timeint", n, f1).key
    k2 = SweepJob("timeint", n, f2).key
    assert (k1 == k2) == (f1 == f2)


def test_run_job_accepts_dict():
    r = run_job({"kind": "timeint", "normal_load": 1.0, "freq_hz": 1.2})
    assert r["status"] == "ok" and r["amp_x"] > 0


def test_failing_job_returns_an_error_row():
    r = run_job(SweepJob("timeint", 2.0, 1.2, mu=-1.0))
    assert set(r) == set(COLUMNS)
    assert r["status"] == "error" and "`mu` must be >= 0, got -1" in r["error"]
    assert r["amp_x"] is None and r["elapsed_s"] >= 0.0
