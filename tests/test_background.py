"""The suite's background jobs (tests/_support/background.py): each job runs once, on the
background thread or in the test that asks first; a test gets the job's value or its exception;
the environment is the one at the start; the end of the session kills a running job."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

import pytest

from _support.background import Jobs


class _Factory:
    def mktemp(self, name):
        raise AssertionError("not used here")


def _item(path, name, fixtures=(), skipped=False):
    return SimpleNamespace(path=path, originalname=name, name=name, fixturenames=fixtures,
                           get_closest_marker=lambda m: object() if (skipped and m == "skip") else None)


def test_selected_jobs_run_once_on_the_thread_in_order():
    jobs, ran = Jobs(), []
    for name in ("a", "b"):
        @jobs.job(name, __file__, tests=(f"test_{name}",))
        def fn(ctx, name=name):
            ran.append((name, threading.current_thread().name))
            return name.upper()

    @jobs.job("unused", __file__, tests=("test_other",))
    def unused(ctx):
        ran.append(("unused", threading.current_thread().name))

    assert jobs.select([_item(__file__, "test_b"), _item(__file__, "test_a")]) == ["a", "b"]
    jobs.start(_Factory())
    jobs.thread.join(10)
    assert jobs.result("a") == "A" and jobs.result("b") == "B" and jobs.result("a") == "A"
    assert ran == [("a", "suite-background-jobs"), ("b", "suite-background-jobs")]
    lines = jobs.report()
    assert [ln.split(":")[0] for ln in lines] == ["a", "b"] and all("in the background" in ln for ln in lines)
    jobs.stop()


def test_jobs_run_by_rank_then_in_declaration_order():
    jobs, ran = Jobs(), []
    for name, rank in (("a", 0), ("b", -1), ("c", 2), ("d", -1), ("e", 0)):
        jobs.job(name, __file__, tests=("t",), rank=rank)(lambda ctx, name=name: ran.append(name))
    assert jobs.select([_item(__file__, "t")]) == ["b", "d", "a", "e", "c"]
    jobs.start(_Factory())
    jobs.thread.join(10)
    assert ran == ["b", "d", "a", "e", "c"]


def test_selection_by_fixture_and_skips():
    jobs = Jobs()
    jobs.job("by-fixture", "elsewhere.py", fixture="native_fmus")(lambda ctx: None)
    jobs.job("by-name", __file__, tests=("test_x",))(lambda ctx: None)
    assert jobs.select([_item("other.py", "test_y", fixtures=("native_fmus",)),
                        _item(__file__, "test_x", skipped=True),       # skipped: not needed
                        _item("other.py", "test_x")]) == ["by-fixture"]    # another module's test_x


def test_a_job_the_thread_has_not_reached_runs_in_the_test():
    jobs, release = Jobs(), threading.Event()

    @jobs.job("slow", __file__, tests=("t",))
    def slow(ctx):
        release.wait(10)
        return threading.current_thread().name

    @jobs.job("later", __file__, tests=("t",))
    def later(ctx):
        return threading.current_thread().name

    jobs.select([_item(__file__, "t")])
    jobs.start(_Factory())
    assert jobs.result("later") == threading.current_thread().name      # not behind "slow"
    release.set()
    assert jobs.result("slow") == "suite-background-jobs"
    assert [ln.split(" in the ")[1].split(",")[0] for ln in jobs.report()] == ["background", "test"]
    jobs.stop()


def test_an_unselected_job_runs_when_asked():
    jobs = Jobs()
    jobs.job("a", __file__, tests=("t",))(lambda ctx: 42)
    jobs.start(_Factory())
    assert jobs.thread is None and jobs.result("a") == 42
    with pytest.raises(RuntimeError, match="before start"):
        j2 = Jobs()
        j2.job("b", __file__)(lambda ctx: 1)
        j2.result("b")


def test_the_exception_reaches_every_test_that_asks():
    jobs = Jobs()

    @jobs.job("bad", __file__, tests=("t",))
    def bad(ctx):
        raise ValueError("the job's own error")

    jobs.select([_item(__file__, "t")])
    jobs.start(_Factory())
    for _ in range(2):
        with pytest.raises(ValueError, match="the job's own error"):
            jobs.result("bad")
    jobs.stop()


def test_the_environment_is_the_one_at_the_start(monkeypatch):
    jobs, go = Jobs(), threading.Event()
    monkeypatch.setenv("FRICTIONFMU_BACKGROUND_PROBE", "at start")

    @jobs.job("env", __file__, tests=("t",))
    def env(ctx):
        go.wait(10)
        return ctx.run([sys.executable, "-c", "import os; print(os.environ['FRICTIONFMU_BACKGROUND_PROBE'])"])

    jobs.select([_item(__file__, "t")])
    jobs.start(_Factory())
    monkeypatch.setenv("FRICTIONFMU_BACKGROUND_PROBE", "set by a test meanwhile")
    go.set()
    r = jobs.result("env")
    assert r.returncode == 0 and r.stdout.strip() == "at start"
    assert os.environ["FRICTIONFMU_BACKGROUND_PROBE"] == "set by a test meanwhile"


def test_stop_kills_the_running_job_and_starts_no_other():
    jobs, ran = Jobs(), []

    @jobs.job("sleeper", __file__, tests=("t",))
    def sleeper(ctx):
        return ctx.run([sys.executable, "-c", "import time; time.sleep(60)"])

    @jobs.job("next", __file__, tests=("t",))
    def nxt(ctx):
        ran.append(1)

    jobs.select([_item(__file__, "t")])
    jobs.start(_Factory())
    deadline = time.monotonic() + 10
    while not jobs.ctx.running() and time.monotonic() < deadline:     # the sleeper is running
        time.sleep(0.01)
    t0 = time.monotonic()
    jobs.stop()
    assert not jobs.thread.is_alive() and time.monotonic() - t0 < 10   # killed, not waited for
    r = jobs.result("sleeper")
    assert isinstance(r, subprocess.CompletedProcess) and r.returncode != 0
    assert ran == [] and jobs.jobs["next"].state == "pending"


@pytest.mark.skipif(not hasattr(os, "wait4"), reason="the CPU time comes from os.wait4 (POSIX)")
def test_cpu_time_of_a_job_counts_its_commands_and_their_waited_children():
    """A job whose command burns CPU in a child it waits for reports that CPU time; a job whose
    command sleeps reports almost none (wall time is not CPU time)."""
    jobs = Jobs()
    burn = ("import subprocess, sys; subprocess.run([sys.executable, '-c', "
            "'import time\\nt = time.process_time()\\nwhile time.process_time() - t < 0.6: pass'])")

    @jobs.job("burn", __file__, tests=("t",))
    def _burn(ctx):
        return ctx.run([sys.executable, "-c", burn]).returncode

    @jobs.job("sleep", __file__, tests=("t",))
    def _sleep(ctx):
        return ctx.run([sys.executable, "-c", "import time; time.sleep(0.6)"]).returncode

    jobs.select([_item(__file__, "t")])
    jobs.start(_Factory())
    assert jobs.result("burn") == 0 and jobs.result("sleep") == 0
    cpu = {j.name: j.cpu_s for j in jobs.jobs.values()}
    assert 0.6 <= cpu["burn"] < 30, cpu             # the grandchild's 0.6 s, plus two interpreters
    assert cpu["sleep"] < 0.5, cpu                  # one interpreter's start (~0.03 s), no sleep
    assert all(" s of CPU" in ln for ln in jobs.report())
    jobs.stop()
