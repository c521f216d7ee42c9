"""Running a sweep: the jobs on a Dask cluster (or serially), one row per job.

:func:`run_sweep` runs a list of :class:`oscillator.sweep.SweepJob` and
:class:`oscillator.sweep.MHBJob` on
``dask.distributed``: a ``LocalCluster`` sized to the machine (one
single-threaded worker process per core) by default, or an existing cluster
(``scheduler="tcp://HOST:PORT"``).  ``scheduler="serial"`` runs the same job
function (:func:`oscillator.sweep.run_job`) in this process, one job after
the other (for debugging and as the reference of the tests).

* A job that raises is returned as a row with ``status = "error"`` and the
  error text, a worker that dies is reported the same way: no failure loses
  the other jobs' results.
* Rows are appended to a JSON-lines *journal* as they arrive (one line per
  job, flushed and fsync'ed, :mod:`oscillator.sweep.journal`), so an
  interrupted run keeps what it finished; ``resume=True`` reads the journal
  and runs only the jobs without a successful row (failed jobs are retried).
  The journal is locked while a sweep runs on it: a second sweep on it is
  refused ("journal in use").
  The journal is untrusted: unreadable lines are skipped and every row is
  checked against its job (:func:`oscillator.sweep.journal.validate_row`); an
  invalid row is computed again (both counted in the result).
* At most :data:`oscillator.sweep.jobs.MAX_JOBS` jobs; the jobs, the journal
  and the cluster arguments are checked before anything runs.
* FRF jobs (``kind="mhb"``, :class:`oscillator.sweep.mhb.MHBJob`): each distinct
  model's canonical text is shipped once to every worker (``Client.scatter``), not
  with each job; a worker checks it against the SHA-256 that is part of the job key
  and builds the model with the validating constructors
  (:func:`oscillator.sweep.mhb.pack_model`), so a remote worker needs ``frictionfmu``
  installed, not the client's model files.  These jobs are submitted first (the
  longest), and the balance kernels are compiled (or loaded) on every worker before
  the jobs are timed.
* FMU jobs: the FMU files are read once by the client and shipped to the
  workers as bytes with their SHA-256 (``Client.scatter``); each worker
  process writes its own copy into a private temporary directory, checks it,
  and instantiates its own pair of FMUs, reused for all its jobs
  (``fmi2Reset`` between runs).  At the end of the sweep every worker frees
  its pair and removes the directory
  (:func:`oscillator.sweep.jobs.release_worker_fmus`).  A remote worker therefore needs
  ``frictionfmu`` installed, not the client's files.  ``fmus="native"``
  ships the native build (``dist/native/``, no Python inside the FMUs) in
  place of the pythonfmu one; each ``cosim`` row records the build that ran
  (``fmu_build``), and ``resume`` recomputes the ``cosim`` rows of the other
  build.
"""

from __future__ import annotations

import hashlib
import logging
import os
import time
import uuid
from collections import Counter
from concurrent.futures import CancelledError
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Union

from contact.validation import FrictionInputError, check_int, count_text

from ..cosim.fmus import check_fmu_build
from .jobs import SweepJob, check_job_count, empty_row, pack_fmus, release_worker_fmus, run_job, warm_up
from .mhb import MHBJob, warm_up_mhb
from .journal import Journal, check_output_path, load_journal, validate_row

__all__ = ["CONNECT_TIMEOUT", "MAX_LOCAL_WORKERS", "SweepResult", "check_cluster_args", "default_workers", "failure_summary",
           "run_sweep"]

#: How long to try to reach an existing scheduler (``scheduler="tcp://..."``).
CONNECT_TIMEOUT = "20s"


def default_workers() -> int:
    """Worker processes of the default ``LocalCluster``: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@dataclass
class SweepResult:
    """Result of :func:`run_sweep`.

    Attributes
    ----------
    rows : list of dict
        One row per job, in the order of the jobs (:data:`COLUMNS`).
    n_jobs, n_computed, n_reused, n_failed : int
        Jobs in all, run in this call, taken from the journal (``resume``),
        with ``status = "error"``.
    wall_s : float
        Wall time of the computation (after the cluster was up and warm) [s].
    startup_s : float
        Time to start (or connect to) the cluster and warm the workers [s].
    workers : int
        Worker processes used (1 for ``"serial"``).
    scheduler : str
        ``"serial"``, ``"local"`` or the address of the scheduler.
    job_seconds : float
        Sum of the jobs' own run times [s] (the serial cost).
    success : bool
        ``True`` if no job failed.
    message : str
        One line: the counts, or with failures "3 of 12 jobs failed: 2 x <error>; 1 x
        <error> (...)", the errors grouped by their text, the most frequent first.
    journal : str or None
    failures : list of dict
        The rows with ``status = "error"``.
    fmu_build : str or None
        Build of the FMUs shipped to the ``cosim`` jobs run in this call
        (``"pythonfmu"`` or ``"native"``; ``None`` if none ran).
    journal_skipped : int
        ``resume``: journal lines that could not be read (not UTF-8, not JSON, too long or
        deep, not an object with a string ``key``).
    journal_invalid : int
        ``resume``: successful rows of this sweep's jobs that failed
        :func:`~oscillator.sweep.journal.validate_row` and were computed again.
    """

    rows: List[dict]
    n_jobs: int
    n_computed: int
    n_reused: int
    n_failed: int
    wall_s: float
    startup_s: float
    workers: int
    scheduler: str
    job_seconds: float
    success: bool
    message: str
    journal: Optional[str] = None
    failures: List[dict] = field(default_factory=list)
    fmu_build: Optional[str] = None
    journal_skipped: int = 0
    journal_invalid: int = 0

    def summary(self) -> dict:
        d = {k: getattr(self, k) for k in ("n_jobs", "n_computed", "n_reused", "n_failed", "wall_s",
                                           "startup_s", "workers", "scheduler", "job_seconds",
                                           "success", "message", "journal", "journal_skipped",
                                           "journal_invalid")}
        d["failures"] = [{"key": r["key"], "error": r["error"]} for r in self.failures]
        d["fmu_build"] = self.fmu_build
        return d


def _worker_env() -> dict:
    return {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
            "NUMBA_NUM_THREADS": "1"}


#: Most worker processes of a local cluster: each is a Python process of its own (about 100 MB).
MAX_LOCAL_WORKERS = 256


def check_cluster_args(scheduler: Optional[str], n_workers: Optional[int]) -> None:
    """Validate ``scheduler`` and ``n_workers`` of :func:`run_sweep` (before any work starts);
    ``n_workers`` is an integer in [1, :data:`MAX_LOCAL_WORKERS`]."""
    if n_workers is not None and check_int("n_workers", n_workers, 1) > MAX_LOCAL_WORKERS:
        raise FrictionInputError(f"`n_workers` must be <= {MAX_LOCAL_WORKERS} (a local cluster's worker "
                                 f"processes), got {count_text(n_workers)}")
    if scheduler is not None and scheduler != "serial" and (not isinstance(scheduler, str)
                                                            or "://" not in scheduler):
        raise FrictionInputError(
            f"`scheduler` must be None, 'serial' or an address like 'tcp://HOST:PORT', got {scheduler!r}")


def run_sweep(jobs: Sequence[SweepJob], *, scheduler: Optional[str] = None,
              n_workers: Optional[int] = None, journal: Union[str, Path, None] = None,
              resume: bool = False, contact_fmu=None, oscillator_fmu=None, fmus: str = "pythonfmu",
              progress: Optional[Callable[[int, int, dict], None]] = None,
              on_row: Optional[Callable[[dict], None]] = None, overwrite: bool = True) -> SweepResult:
    """Run the jobs on Dask (or serially) and collect one row per job.

    Parameters
    ----------
    jobs : sequence of SweepJob or MHBJob
        Points (``timeint``, ``cosim``) and frequency responses (``mhb``), in any mix.
    scheduler : str, optional
        ``None`` (default): a new ``dask.distributed.LocalCluster`` with
        ``n_workers`` single-threaded worker processes; ``"tcp://HOST:PORT"``:
        an existing scheduler; ``"serial"``: this process, no Dask.
    n_workers : int, optional
        Local cluster size (default :func:`default_workers`, the cores).
    journal : path, optional
        JSON-lines file the rows are appended to as they arrive (a regular
        file in a writable folder, checked first).  It is locked (exclusive,
        non-blocking) from before it is read until the call returns: a second
        sweep on the same journal, resumed or not, is refused with "journal in
        use" and leaves this one's rows alone.
    resume : bool
        Keep the journal's successful rows of these jobs and run only the
        other jobs (without it the journal is emptied first); unreadable lines
        are skipped, a row that fails
        :func:`~oscillator.sweep.journal.validate_row` and a ``cosim`` row of
        the other FMU build than this call's are run again.
    contact_fmu, oscillator_fmu : path, optional
        FMUs for the ``cosim`` jobs (default
        :func:`oscillator.cosim.default_fmu_paths` of the build ``fmus``; a
        path given wins).
    fmus : {"pythonfmu", "native"}
        Which build of the FMUs the ``cosim`` jobs run (default
        ``"pythonfmu"``; ``"native"``: ``dist/native/``).
    progress : callable, optional
        ``progress(done, total, row)`` after each job.
    on_row : callable, optional
        ``on_row(row)`` for each new row, as it arrives.
    overwrite : bool
        Without ``resume``: empty a journal that already holds rows (default ``True``, what
        :func:`oscillator.report.reproduce` relies on); ``False`` refuses it instead (the
        ``sweep`` command line without ``--overwrite``).

    Returns
    -------
    SweepResult
        ``success`` is ``False`` if any job failed; ``message`` then says in one line how
        many and why.

    Notes
    -----
    Dask starts the worker processes of a local cluster by spawning a new interpreter, which
    imports the calling script again: a script that calls :func:`run_sweep` must do so under
    ``if __name__ == "__main__":``, or every worker would start the sweep itself.

    Raises
    ------
    FrictionInputError
        Before any job runs: more than :data:`~oscillator.sweep.jobs.MAX_JOBS` jobs, jobs
        that are not distinct :class:`SweepJob`, bad cluster arguments, a ``journal`` that is
        not a writable regular file (or, with ``resume``, larger than
        :data:`~oscillator.sweep.journal.JOURNAL_MAX_BYTES`), a journal another sweep holds
        ("journal in use: <path>"), a journal with rows without ``resume`` or ``overwrite``,
        an FMU file that is not an FMU.
        During the run: a journal write that fails (a full disk).
    """
    jobs = list(jobs)
    keys = _check_jobs(jobs)
    check_cluster_args(scheduler, n_workers)
    fmus = check_fmu_build(fmus)
    if resume and journal is None:
        raise FrictionInputError("`resume` needs a `journal`")
    jpath = check_output_path(journal, "journal") if journal is not None else None
    blobs = pack_fmus(contact_fmu, oscillator_fmu, fmus) if any(j.kind == "cosim" for j in jobs) else None
    # locked before it is read (resume) or emptied: a second run on it is refused at once
    jr = Journal(jpath, append=resume, overwrite=overwrite)
    try:
        done: Dict[str, dict] = {}
        skipped = invalid = 0
        if resume:
            build = (blobs or {}).get("fmu_build") or fmus      # journal rows before fmu_build: pythonfmu
            done, skipped, invalid = _reusable_rows(jobs, jpath, build)
        todo = [j for j in jobs if j.key not in done]
        rows: Dict[str, dict] = dict(done)
        if not any(j.kind == "cosim" for j in todo):
            blobs = None
        total = len(jobs)
        n_done = len(rows)

        def accept(row: dict) -> None:
            nonlocal n_done
            rows[row["key"]] = row
            jr.write(row)
            n_done += 1
            if on_row is not None:
                on_row(row)
            if progress is not None:
                progress(n_done, total, row)

        n_used, sched_name, startup, wall = _run_jobs(todo, blobs, scheduler, n_workers, accept)
    finally:
        jr.close()
    ordered = [rows[k] for k in keys]
    failures = [r for r in ordered if r.get("status") != "ok"]
    todo_keys = {j.key for j in todo}
    job_s = float(sum((r.get("elapsed_s") or 0.0) for r in ordered if r["key"] in todo_keys))
    counts = (f"{len(todo)} computed, {len(done)} from the journal"
              + (f", {skipped} journal line(s) skipped" if skipped else "")
              + (f", {invalid} invalid journal row(s) computed again" if invalid else ""))
    where = f"{wall:.2f} s on {n_used} worker(s) ({sched_name})"
    msg = (f"{failure_summary(failures, total)} ({counts}; {where})" if failures
           else f"{total} jobs: {counts}, 0 failed; {where}")
    return SweepResult(rows=ordered, n_jobs=total, n_computed=len(todo), n_reused=len(done),
                       n_failed=len(failures), wall_s=wall, startup_s=startup, workers=n_used,
                       scheduler=sched_name, job_seconds=job_s, success=not failures, message=msg,
                       journal=None if jpath is None else str(jpath), failures=failures,
                       fmu_build=None if blobs is None else blobs.get("fmu_build"),
                       journal_skipped=skipped, journal_invalid=invalid)


def _run_jobs(todo, blobs, scheduler, n_workers, accept) -> tuple:
    """Run ``todo`` (none, serially, or on Dask), each row to ``accept``: ``(workers,
    scheduler name, startup [s], wall [s])``."""
    if not todo:
        return 0, "serial" if scheduler == "serial" else "none", 0.0, 0.0
    if scheduler != "serial":
        return _run_dask(todo, blobs, scheduler, n_workers, accept)
    t0 = time.perf_counter()
    try:
        for j in todo:
            accept(run_job(j, blobs))
    finally:
        release_worker_fmus()
    return 1, "serial", 0.0, time.perf_counter() - t0


def _check_jobs(jobs: List[SweepJob]) -> List[str]:
    """The keys of ``jobs``, checked: at most MAX_JOBS distinct :class:`SweepJob` or :class:`MHBJob`."""
    check_job_count(len(jobs))
    for j in jobs:
        if not isinstance(j, (SweepJob, MHBJob)):
            raise FrictionInputError(f"`jobs` must hold SweepJob or MHBJob objects, got {type(j).__name__}")
    keys = [j.key for j in jobs]
    if len(set(keys)) != len(keys):
        seen: set = set()
        dup = next(k for k in keys if k in seen or seen.add(k))
        raise FrictionInputError(f"`jobs` must be distinct, got {dup!r} twice")
    return keys


def _reusable_rows(jobs: List[SweepJob], jpath: Path, build: str) -> tuple:
    """``(rows, skipped, invalid)``: the journal's valid successful rows of ``jobs`` by key
    (a ``cosim`` row of another FMU build is neither reused nor invalid: it is run again)."""
    contents = load_journal(jpath)
    done: Dict[str, dict] = {}
    invalid = 0
    for j in jobs:
        r = contents.rows.get(j.key)
        if r is None or r.get("status") != "ok":
            continue                                   # missing, or failed: run (again)
        if j.kind == "cosim" and (r.get("fmu_build") or "pythonfmu") != build:
            continue
        clean = validate_row(r, j, build)
        if clean is None:
            invalid += 1
        else:
            done[j.key] = clean
    return done, contents.n_skipped, invalid


def _reason(error: Optional[str]) -> str:
    text = " ".join(str(error or "no error text").split())
    return text if len(text) <= 120 else text[:117] + "..."


def failure_summary(failures: Sequence[dict], total: int) -> str:
    """"3 of 12 jobs failed: 2 x <error>; 1 x <error>": the rows' ``error`` texts grouped, the
    most frequent first (at most 3 shown, each cut at 120 characters)."""
    groups = Counter(_reason(r.get("error")) for r in failures)
    parts = [f"{n} x {why}" for why, n in groups.most_common(3)]
    if len(groups) > 3:
        parts.append(f"{len(groups) - 3} other error(s)")
    return f"{len(failures)} of {total} jobs failed: " + "; ".join(parts)


#: Dask priority of a job by kind (the longest first).
_PRIORITY = {"mhb": 3, "cosim": 2, "timeint": 1}


def _run_dask(todo, blobs, scheduler, n_workers, accept):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover - dask is a dependency
        raise FrictionInputError("the sweep needs dask.distributed (`pip install \"dask[distributed]\"`)") from None
    t0 = time.perf_counter()
    cluster = None
    if scheduler is None:
        nw = default_workers() if n_workers is None else int(n_workers)
        cluster = LocalCluster(n_workers=nw, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR,
                               env=_worker_env())
        client = Client(cluster)
        name = "local"
    else:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise FrictionInputError(f"`scheduler` {scheduler!r} could not be reached: {exc}") from None
        name = scheduler
    try:
        nw = len(client.scheduler_info().get("workers", {}))
        if todo:
            _warm_workers(client, warm_up)
            first = next((j for j in todo if isinstance(j, MHBJob)), None)
            if first is not None:      # the balance kernels too, so that job times are the jobs'
                _warm_workers(client, warm_up_mhb, first.to_dict(), {first.model.sha256: first.model.text})
        startup = time.perf_counter() - t0
        t1 = time.perf_counter()
        if not todo:
            return nw, name, startup, 0.0
        fb = client.scatter(blobs, broadcast=True) if blobs is not None else None
        texts = {j.model.sha256: j.model.text for j in todo if isinstance(j, MHBJob)}
        mf = client.scatter(texts, broadcast=True) if texts else None      # each model once, not per job
        futs = {}

        def submit(j):
            tag = hashlib.sha1(j.key.encode()).hexdigest()[:16]
            fut = client.submit(run_job, j.to_dict(), fb, models=mf, key=f"frictionfmu-{tag}-{uuid.uuid4().hex[:8]}",
                                pure=False, retries=0, priority=_PRIORITY[j.kind])
            futs[fut] = j
            return fut

        # the expensive jobs first (FRFs, co-simulation, then time integration): the short ones
        # fill the gaps at the end, so that the workers finish together
        for j in sorted(todo, key=lambda j: -_PRIORITY[j.kind]):
            submit(j)
        again = set()
        pending = as_completed(list(futs))
        for fut in pending:
            j = futs.pop(fut)
            try:
                row = fut.result()
            except Exception as exc:  # the worker died, or the job could not be run at all
                if isinstance(exc, CancelledError) and j.key not in again:
                    # the scheduler dropped the job (its worker died while it ran, and the scheduler
                    # "already forgot" it: distributed 2026.11, a worker killed mid-sweep): once more
                    again.add(j.key)
                    pending.add(submit(j))
                    continue
                row = _error_row(j, exc)
            accept(row)
        wall = time.perf_counter() - t1
        return nw, name, startup, wall
    finally:
        if blobs is not None:
            try:   # free the FMUs and remove their private directories on every worker
                client.run(release_worker_fmus)
            except Exception:  # noqa: BLE001 - a dead worker; its process exit cleans up
                pass
        _close_cluster(client, cluster)


def _error_row(j, exc: BaseException) -> dict:
    """The row of a job that returned no row: ``status`` "error", the exception as ``error``."""
    row = empty_row(j)
    row["worker"] = None
    row.update(status="error", error=f"{type(exc).__name__}: {exc}", finished_at=time.strftime("%Y-%m-%dT%H:%M:%S"))
    return row


def _warm_workers(client, fn, *args) -> None:
    """Run ``fn(*args)`` (a warm-up: the kernels compiled or loaded) on one worker, then on all others.

    With a cold Numba cache the first worker compiles the kernels and writes them to the on-disk
    cache, and the others then load them from it (about a second each).  Run on every worker at
    once, each would compile the same kernels: n times the CPU time for the same wall time on n
    free cores, and longer than that when the workers outnumber the cores.  With a warm cache
    the order costs one load (about a second); workers on other machines, with a cache of
    their own, compile once more each.
    """
    workers = sorted(client.scheduler_info().get("workers", {}))
    if not workers:
        return
    client.run(fn, *args, workers=workers[:1])
    if len(workers) > 1:
        client.run(fn, *args, workers=workers[1:])


#: Loggers whose messages while a local cluster shuts down are the shutdown's own noise.
_SHUTDOWN_LOGGERS = ("distributed", "tornado", "asyncio")


def _quiet_shutdown_logs() -> dict:
    """Raise every Dask/Tornado/asyncio logger of this process to CRITICAL; returns the old levels.

    A worker's heartbeat that meets the scheduler closing its connections logs
    "Failed to communicate with scheduler during heartbeat" with a 30-line ``CommClosedError``
    traceback (a known race of ``distributed``, harmless: the cluster is going away).  Called on
    the workers (``Client.run``) and in this process only once every result is in, so that a
    real error while the jobs run is still logged.
    """
    old = {}
    names = [n for n in list(logging.root.manager.loggerDict)
             if n.split(".")[0] in _SHUTDOWN_LOGGERS] + list(_SHUTDOWN_LOGGERS)
    for n in names:
        lg = logging.getLogger(n)
        old.setdefault(n, lg.level)
        lg.setLevel(logging.CRITICAL)
    return old


def _close_cluster(client, cluster) -> None:
    """Close the client, then (a local cluster) the cluster, its workers first and waited for;
    the shutdown noise of ``distributed`` is silenced on the workers and here meanwhile
    (:func:`_quiet_shutdown_logs`), the levels restored after.  An existing scheduler's
    cluster is left running (only this client is closed)."""
    if cluster is None:
        client.close()
        return
    try:
        client.run(_quiet_shutdown_logs)
    except Exception:  # noqa: BLE001 - a dead worker: nothing of it left to silence
        pass
    old = _quiet_shutdown_logs()
    try:
        client.close()
        cluster.close()
    finally:
        for n, level in old.items():
            logging.getLogger(n).setLevel(level)
