"""oscillator.sweep.jobs: job identity and validation, the job function, the FMUs on a worker.

Reference values: the library functions themselves (see test_runner.py); the shipped FMU bytes
(their SHA-256) for the workers' copies.
"""

from __future__ import annotations

import hashlib
import math
import os
import stat
import tempfile

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _support.fmu import fmus  # noqa: F401 (session fixture)
from _support.sweep import FAILING_ERROR, failing_job
from contact import FrictionInputError
from oscillator.sweep import COLUMNS, MAX_JOBS, SweepJob, make_grid, run_job, run_sweep
from oscillator.sweep.jobs import pack_fmus, release_worker_fmus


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
    r = run_job(failing_job())
    assert set(r) == set(COLUMNS)
    assert r["status"] == "error" and r["error"].startswith(FAILING_ERROR)
    assert r["amp_x"] is None and r["elapsed_s"] >= 0.0


@pytest.mark.parametrize("kw, match", [
    (dict(freq_hz=math.nan), "`freq_hz` must be finite, got nan"),
    (dict(freq_hz=0.0), "`freq_hz` must be > 0, got 0.0"),
    (dict(freq_hz="1.2x"), "`freq_hz` must be a real number"),
    (dict(normal_load=-1.0), "`normal_load` must be >= 0, got -1.0"),
    (dict(normal_load=math.inf), "`normal_load` must be finite"),
    (dict(mu=-1.0), "`mu` must be >= 0, got -1.0"),
    (dict(mu=math.nan), "`mu` must be finite"),
    (dict(mu=1j), "`mu` must be a real number"),
    (dict(k=(20.0, 30.0, 20.0)), "`k` must be symmetric positive definite"),
    (dict(k=(-20.0, 0.0, 20.0)), "`k` must be symmetric positive definite"),
    (dict(k=-5.0), "`k` must be > 0, got -5.0"),
    (dict(k=(20.0, math.inf, 20.0)), "`k` must be finite"),
    (dict(k=[[20.0, 0.0], [0.0, 20.0]]), "`k` must be a number or"),
    (dict(k="20"), "`k` must be a number or"),
    (dict(steps_per_period=4), "`steps_per_period` must be an integer >= 8, got 4"),
    (dict(steps_per_period=64.5), "`steps_per_period` must be an integer"),
    (dict(tag=3), "`tag` must be a string"),
    (dict(kind=["timeint"]), "`kind` must be one of"),
])
def test_bad_points_are_rejected_when_the_job_is_made(kw, match):
    """Every point is checked before anything runs (the CLI exits 2 with the message)."""
    args = dict(kind="timeint", normal_load=1.0, freq_hz=1.2) | kw
    with pytest.raises(FrictionInputError, match=match.replace("(", r"\(")):
        SweepJob(args.pop("kind"), args.pop("normal_load"), args.pop("freq_hz"), **args)


def test_grid_size_is_bounded_before_it_is_built():
    with pytest.raises(FrictionInputError, match=f"at most {MAX_JOBS} jobs"):
        make_grid(range(1000), range(1, 1001))                 # 1e6 jobs: refused, not built
    assert len(make_grid([1.0], [1.2], kinds=("timeint", "cosim"))) == 2


# ------------------------------------------------------------------ the FMUs on a worker
def _frictionfmu_dirs(folder) -> set:
    return {e for e in os.listdir(folder) if e.startswith("frictionfmu")}


def test_shipped_fmus_private_checked_and_removed(fmus, tmp_path, monkeypatch):  # noqa: F811
    """A file planted at the old guessable path is not used; the copies live in a new 0700
    directory, equal the shipped bytes, and are gone after the sweep; the directory a dead
    process left (a worker killed with SIGKILL) is removed, one of a live process kept."""
    import subprocess
    import sys
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    blobs = pack_fmus(fmus["contact"], fmus["oscillator"])
    planted = tmp_path / f"frictionfmu-worker-{os.getpid()}-{blobs['sha256'][:12]}"
    planted.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True).stdout.strip()
    (tmp_path / f"frictionfmu-worker-{dead}-abcd_123").mkdir()       # its process has ended
    live = tmp_path / f"frictionfmu-worker-{os.getppid()}-abcd_123"
    live.mkdir()
    for name in ("contact", "oscillator"):
        (planted / blobs[name + "_name"]).write_bytes(b"not an FMU")   # loading it would fail
    seen = []

    def on_row(row):
        new = _frictionfmu_dirs(tmp_path) - {planted.name, live.name}
        assert len(new) == 1
        d = tmp_path / new.pop()
        assert stat.S_IMODE(d.stat().st_mode) == 0o700
        seen.append({hashlib.sha256(f.read_bytes()).hexdigest() for f in d.iterdir()})

    job = SweepJob("cosim", 2.0, 1.3, steps_per_period=64)
    r = run_sweep([job], scheduler="serial", contact_fmu=fmus["contact"], oscillator_fmu=fmus["oscillator"],
                  on_row=on_row)
    assert r.success, r.message
    assert seen == [{blobs["contact_sha256"], blobs["oscillator_sha256"]}]
    assert _frictionfmu_dirs(tmp_path) == {planted.name, live.name}   # ours and the dead one removed


def test_tampered_bytes_are_refused(fmus, tmp_path, monkeypatch):  # noqa: F811
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    blobs = pack_fmus(fmus["contact"], fmus["oscillator"])
    blobs["contact"] = blobs["contact"][:-1] + bytes([blobs["contact"][-1] ^ 1])
    row = run_job(SweepJob("cosim", 2.0, 1.3, steps_per_period=64), blobs)
    release_worker_fmus()
    assert row["status"] == "error" and "do not match their SHA-256" in row["error"]
    assert _frictionfmu_dirs(tmp_path) == set()


def test_a_file_that_is_not_an_fmu_is_bad_input(tmp_path):
    bad = tmp_path / "FrictionContact2D.fmu"
    bad.write_bytes(b"root:x:0:0:root:/root:/bin/bash\n")
    with pytest.raises(FrictionInputError, match="`contact_fmu` must be an FMU"):
        pack_fmus(bad, bad)
