"""The suite's few long subprocess jobs, run early on the core that pytest leaves idle.

pytest runs one test at a time, so on the 2-core CI machine one core is idle most of the time.
A handful of inputs of the suite are long subprocess runs that nothing before them changes: the
session's native FMU build (tests/_support/native.py), ``frictionfmu reproduce --quick``
(tests/oscillator/report/test_reproduce.py), the installed package's virtual environment and
the commands the install tests run in it (tests/test_install.py).  Run in their tests they took
about 205 s of a 580 s suite on the 2-core machine (a clean-clone CI run, 2026-12-24).  Each is a
**job**, declared beside the tests that use it::

    @background.job("venv", __file__, tests=("test_the_installed_package_runs_from_the_wheel", ...))
    def _venv(ctx):                       # runs on the background thread, or in the test
        return make_venv(ctx.mktemp("install"), ctx.environ)

``tests`` names the test functions of the declaring module (``__file__``) that need the job
(or one case of a parametrized test: ``"test_benchmark_smoke[bench_ab.py]"``);
a job behind a shared fixture names that fixture instead (``fixture="native_fmus"``: any selected
test that uses it).  After collection, :func:`select` keeps the jobs with at least one of those
tests selected and not skipped; :func:`start` (tests/conftest.py's session fixture, before the
first test) runs them one after the other on one background thread, in the order they were
declared, by ``rank`` first (default 0; lower first): one job at a time (a job's command may itself
use both cores for a while, as the README's sweep does).  A test (or fixture) calls
:func:`result`: the job's return value, waiting for it if it is still running.  If the
background thread has not started the job yet, the caller claims it and runs it itself, so a
test never waits behind jobs it does not need; a job no selected test declared runs when a test
asks for it (:func:`start` must have been called: the session fixture of tests/conftest.py does).

A job function gets a :class:`Context`: ``ctx.environ`` (the environment when the jobs were
started: a job never sees what a test sets meanwhile), ``ctx.mktemp`` (pytest's
``tmp_path_factory.mktemp``) and ``ctx.run`` (``subprocess.run`` with ``capture_output`` and
``text``; the command runs in a process group of its own, which :func:`stop` kills).  The job's
exception is raised again by :func:`result` in each test that asks.  What a job computes must
not depend on the tests that run before it (only on the checkout and the session's folders); a
job may use another's :func:`result`.
"""

from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


_POSIX = hasattr(os, "killpg")


class _Popen(subprocess.Popen):
    """``subprocess.Popen`` that keeps the CPU time [s] of the child and of the descendants it
    waited for (``os.wait4``'s user + system time) in ``cpu_s`` (POSIX; 0 elsewhere)."""

    cpu_s = 0.0

    def _try_wait(self, wait_flags):       # CPython's one waitpid call of Popen, made a wait4
        if not hasattr(os, "wait4"):       # pragma: no cover - Windows
            return super()._try_wait(wait_flags)
        try:
            pid, sts, usage = os.wait4(self.pid, wait_flags)
        except ChildProcessError:
            return self.pid, 0
        if pid == self.pid:
            self.cpu_s = usage.ru_utime + usage.ru_stime
        return pid, sts


def _kill(proc: subprocess.Popen) -> None:
    """Kill ``proc`` and, on POSIX, its process group (a job's Dask workers, zig, pip)."""
    try:
        if _POSIX:
            os.killpg(proc.pid, signal.SIGKILL)
        else:  # pragma: no cover - Windows
            proc.kill()
    except (ProcessLookupError, PermissionError):
        pass


@dataclass
class Context:
    """What a job function gets: the environment at :func:`start`, folders, a killable ``run``."""

    environ: dict
    tmp_path_factory: Any = None
    _procs: list = field(default_factory=list)
    _lock: threading.Lock = field(default_factory=threading.Lock)
    stopped: bool = False
    _cpu: dict = field(default_factory=dict)   # thread id -> CPU time of its commands so far [s]

    def mktemp(self, name: str) -> Path:
        """A new folder in pytest's base temporary folder (``tmp_path_factory.mktemp``)."""
        return self.tmp_path_factory.mktemp(name)

    def run(self, argv, *, cwd=None, env=None, timeout: float = 900.0) -> subprocess.CompletedProcess:
        """``subprocess.run(argv, cwd=, env=, capture_output=True, text=True, timeout=)``; ``env``
        defaults to :attr:`environ`."""
        with self._lock:
            if self.stopped:
                raise RuntimeError("the background jobs were stopped (the session is ending)")
            proc = _Popen([str(a) for a in argv], cwd=None if cwd is None else str(cwd),
                                    env=self.environ if env is None else env, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True, start_new_session=_POSIX)
            self._procs.append(proc)
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            _kill(proc)
            proc.communicate()
            raise
        finally:
            with self._lock:
                self._procs.remove(proc)
                tid = threading.get_ident()
                self._cpu[tid] = self._cpu.get(tid, 0.0) + proc.cpu_s
        return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)

    def cpu_s(self) -> float:
        """The CPU time [s] of the commands this thread ran so far (each command's own and that
        of the descendants it waited for: Dask's workers, zig)."""
        with self._lock:
            return self._cpu.get(threading.get_ident(), 0.0)

    def running(self) -> int:
        """How many subprocesses of :meth:`run` are running."""
        with self._lock:
            return len(self._procs)

    def kill(self) -> None:
        with self._lock:
            self.stopped = True
            for proc in self._procs:
                _kill(proc)


@dataclass
class Job:
    name: str
    fn: Callable[[Context], Any]
    module: str                 # the declaring module's file
    tests: tuple                # the test functions of that module that need it
    fixture: str | None         # ... or: the tests that use this fixture
    rank: int = 0               # the thread runs the lower ranks first
    wanted: bool = False
    state: str = "pending"      # pending -> running -> done
    value: Any = None
    error: BaseException | None = None
    done: threading.Event = field(default_factory=threading.Event)
    where: str = ""             # "background" or "test": who ran it
    began_s: float = 0.0        # when it started, from start() [s]
    run_s: float = 0.0          # how long it ran [s]
    asked_s: float | None = None  # when a test first asked for it, from start() [s]
    waited_s: float = 0.0       # how long the tests waited for it [s]
    cpu_s: float = 0.0          # the CPU time of its commands (Context.run) [s]


class Jobs:
    """A set of jobs and the one thread that runs them (the suite's: :data:`SESSION`)."""

    def __init__(self):
        self.jobs: dict = {}
        self.ctx: Context | None = None
        self.thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self._t0 = time.monotonic()

    def job(self, name: str, module_file: str, *, tests=(), fixture: str | None = None,
            rank: int = 0) -> Callable:
        """Declare the decorated ``fn(ctx)`` as the job ``name``, needed by the test functions
        ``tests`` of the test module ``module_file``, or by every test that uses ``fixture``
        (declared at the module's import: collection).  ``rank``: the thread runs the jobs of a
        lower rank first (a job the first tests need; a job that should find the Numba cache the
        jobs before it filled), each rank in declaration order."""
        module = os.path.realpath(module_file)

        def declare(fn):
            old = self.jobs.get(name)
            if old is not None and old.module != module:
                raise ValueError(f"background job {name!r} declared twice: {old.module} and {module}")
            self.jobs[name] = Job(name, fn, module, tuple(tests), fixture, rank)
            return fn

        return declare

    def select(self, items) -> list:
        """Mark the jobs some of ``items`` (the collected test items, skips already added) need;
        returns their names, in declaration order."""
        for item in items:
            if item.get_closest_marker("skip") is not None:
                continue
            path = os.path.realpath(str(item.path))
            names = {getattr(item, "originalname", item.name), item.name}
            fixtures = getattr(item, "fixturenames", ())
            for j in self.jobs.values():
                if (j.module == path and names & set(j.tests)) or (j.fixture is not None and j.fixture in fixtures):
                    j.wanted = True
        return [j.name for j in self._ordered() if j.wanted]

    def _ordered(self) -> list:
        """The jobs in the order the thread runs them: by rank, each rank in declaration order."""
        return sorted(self.jobs.values(), key=lambda j: j.rank)

    def start(self, tmp_path_factory) -> None:
        """Start the selected jobs on one background thread (once)."""
        if self.ctx is not None:
            return
        self.ctx = Context(dict(os.environ), tmp_path_factory)
        self._t0 = time.monotonic()
        if any(j.wanted for j in self.jobs.values()):
            self.thread = threading.Thread(target=self._loop, name="suite-background-jobs", daemon=True)
            self.thread.start()

    def result(self, name: str):
        """The return value of job ``name`` (its exception raised again): waited for if it is
        running, run here and now if the background thread has not started it."""
        j = self.jobs[name]
        if j.asked_s is None and threading.current_thread() is not self.thread:
            j.asked_s = time.monotonic() - self._t0
        if self._claim(j):
            if self.ctx is None:
                raise RuntimeError(f"background job {name!r} asked for before start()")
            self._execute(j, "background" if threading.current_thread() is self.thread else "test")
        t0 = time.monotonic()
        j.done.wait()
        j.waited_s += time.monotonic() - t0
        if j.error is not None:
            raise j.error
        return j.value

    def stop(self) -> None:
        """No job starts any more, a running job's subprocess is killed, the thread is joined."""
        if self.ctx is not None:
            self.ctx.kill()
        if self.thread is not None:
            self.thread.join(timeout=60)

    def _claim(self, j: Job) -> bool:
        with self._lock:
            if j.state != "pending":
                return False
            j.state = "running"
            return True

    def report(self) -> list:
        """One line per job that ran: who ran it, when [s from :meth:`start`] and how long, when
        a test first asked for it and how long the tests waited."""
        def line(j):
            asked = "" if j.asked_s is None else f"; first asked at {j.asked_s:.0f} s, waited {j.waited_s:.1f} s"
            failed = " (failed)" if j.error is not None else ""
            span = f"{j.began_s:.0f}-{j.began_s + j.run_s:.0f} s"
            return (f"{j.name}: {j.run_s:.1f} s in the {j.where}, {span}, {j.cpu_s:.0f} s of CPU"
                    f"{asked}{failed}")

        return [line(j) for j in self._ordered() if j.where]

    def _execute(self, j: Job, where: str) -> None:
        j.where, t0, cpu0 = where, time.monotonic(), self.ctx.cpu_s()
        j.began_s = t0 - self._t0
        try:
            j.value = j.fn(self.ctx)
        except BaseException as exc:   # noqa: BLE001 - raised again in the test that asks
            j.error = exc
        finally:
            j.run_s = time.monotonic() - t0
            j.cpu_s = self.ctx.cpu_s() - cpu0
            j.state = "done"
            j.done.set()

    def _loop(self) -> None:
        for j in self._ordered():
            if j.wanted and not self.ctx.stopped and self._claim(j):
                self._execute(j, "background")


#: the suite's jobs; the module's functions are its methods
SESSION = Jobs()
job, select, start, result, stop, report = (SESSION.job, SESSION.select, SESSION.start, SESSION.result,
                                            SESSION.stop, SESSION.report)
