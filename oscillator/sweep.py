"""Validation sweeps on Dask: time integration and FMU co-simulation points as independent jobs.

A *job* is one steady-state computation of the 2DOF oscillator of Table 1 at
one ``(normal load, frequency, mu, contact stiffness)`` point, by the library's
direct time integration (:func:`oscillator.time_integrate`, ``kind="timeint"``)
or by co-simulation of the two FMUs (:func:`oscillator.cosim.cosimulate`,
``kind="cosim"``).  Each job also records the single-term harmonic-balance
amplitude at the same point (:func:`oscillator.hb_point`), which is also the
initial state of the run (``start="hb"``; ``start="rest"`` starts at rest as
the paper's arbiter would).

:func:`run_sweep` runs a list of jobs on ``dask.distributed``: a
``LocalCluster`` sized to the machine (one single-threaded worker process
per core) by default, or an existing cluster (``scheduler="tcp://HOST:PORT"``).
``scheduler="serial"`` runs the same job function in this process, one job
after the other (for debugging and as the reference of the tests).

* Every job returns a *row* (a flat dict of plain numbers and strings, see
  :data:`COLUMNS`); a job that raises is caught and returned as a row with
  ``status = "error"`` and the error text, a worker that dies is reported the
  same way: no failure loses the other jobs' results.
* Rows are appended to a JSON-lines *journal* as they arrive (one line per
  job, flushed and fsync'ed), so an interrupted run keeps what it finished;
  ``resume=True`` reads the journal and runs only the jobs without a
  successful row (failed jobs are retried).  A truncated last line (a run
  killed while writing) is ignored.
* FMU jobs: the FMU files are read once by the client and shipped to the
  workers as bytes (``Client.scatter``); each worker process writes and
  extracts its own copy and instantiates its own pair of FMUs, reused for all
  its jobs (``fmi2Reset`` between runs).  A remote worker therefore needs
  ``frictionfmu`` installed, not the client's files.

:func:`write_table` writes the rows as CSV or Parquet (by the file suffix).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import socket
import tempfile
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Union

import numpy as np

from contact import FrictionInputError

__all__ = ["COLUMNS", "SweepJob", "SweepResult", "check_cluster_args", "make_grid", "read_journal",
           "run_job", "run_sweep", "write_table", "default_workers"]

KINDS = ("timeint", "cosim")
#: How long to try to reach an existing scheduler (``scheduler="tcp://..."``).
CONNECT_TIMEOUT = "20s"
STARTS = ("hb", "rest")

#: Columns of a result row, in table order.
COLUMNS = (
    "key", "kind", "tag", "normal_load", "freq_hz", "mu", "k_xx", "k_xy", "k_yy",
    "steps_per_period", "start", "status", "error",
    "amp_x", "amp_y", "phase_x_deg", "phase_y_deg", "aspect_ratio", "a", "b",
    "energy_per_cycle", "cycles", "steps", "periodicity_residual", "success", "message",
    "hb_amp_x", "hb_amp_y", "hb_aspect_ratio", "hb_regime", "hb_success", "rel_dev_hb",
    "elapsed_s", "worker", "finished_at",
)


def default_workers() -> int:
    """Worker processes of the default ``LocalCluster``: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _fmt_float(v: float) -> str:
    return repr(float(v))


@dataclass(frozen=True)
class SweepJob:
    """One steady-state point of the Table 1 oscillator.

    Parameters
    ----------
    kind : {"timeint", "cosim"}
        Library time integration or FMU co-simulation.
    normal_load : float or "stuck"
        Normal load ``n`` [N] (``"stuck"``: the fully stuck limit, time
        integration only).
    freq_hz : float
        Excitation frequency [Hz], ``> 0``.
    mu : float, optional
        Friction coefficient [1] (default: Table 1, 0.5).
    k : float or (k_xx, k_xy, k_yy), optional
        Contact stiffness [N/m], isotropic or the three entries of the
        symmetric matrix (default: Table 1, 20 N/m isotropic).
    steps_per_period : int, optional
        Default 1024 for ``timeint`` and 400 for ``cosim`` (the functions'
        defaults).
    start : {"hb", "rest"}
        Initial state: the harmonic-balance solution at the point (default),
        or rest.
    tag : str
        Free label carried into the row (e.g. the report stage).
    """

    kind: str
    normal_load: Union[float, str]
    freq_hz: float
    mu: Optional[float] = None
    k: Optional[Union[float, tuple]] = None
    steps_per_period: Optional[int] = None
    start: str = "hb"
    tag: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise FrictionInputError(f"`kind` must be one of {KINDS}, got {self.kind!r}")
        if self.start not in STARTS:
            raise FrictionInputError(f"`start` must be one of {STARTS}, got {self.start!r}")
        nl = self.normal_load
        if isinstance(nl, str):
            if nl != "stuck":
                raise FrictionInputError(f"`normal_load` must be a number >= 0 or 'stuck', got {nl!r}")
            if self.kind == "cosim":
                raise FrictionInputError("`normal_load` 'stuck' has no FMU co-simulation (kind='cosim')")
        else:
            object.__setattr__(self, "normal_load", float(nl))
        object.__setattr__(self, "freq_hz", float(self.freq_hz))
        if self.mu is not None:
            object.__setattr__(self, "mu", float(self.mu))
        if self.k is not None:
            k = self.k
            if np.ndim(k) == 0:
                k = float(k)
            else:
                k = tuple(float(v) for v in np.asarray(k, dtype=float).ravel())
                if len(k) != 3:
                    raise FrictionInputError(
                        f"`k` must be a number or (k_xx, k_xy, k_yy), got {self.k!r}")
            object.__setattr__(self, "k", k)
        if self.steps_per_period is not None:
            object.__setattr__(self, "steps_per_period", int(self.steps_per_period))

    @property
    def stiffness(self) -> tuple:
        """``(k_xx, k_xy, k_yy)`` [N/m] or ``None`` for the default."""
        if self.k is None:
            return None
        if isinstance(self.k, float):
            return (self.k, 0.0, self.k)
        return self.k

    @property
    def spp(self) -> int:
        if self.steps_per_period is not None:
            return self.steps_per_period
        return 1024 if self.kind == "timeint" else 400

    @property
    def key(self) -> str:
        """Identity of the job (exact floats): the journal and ``resume`` match on it."""
        nl = self.normal_load if isinstance(self.normal_load, str) else _fmt_float(self.normal_load)
        mu = "default" if self.mu is None else _fmt_float(self.mu)
        k = "default" if self.k is None else ",".join(_fmt_float(v) for v in self.stiffness)
        return (f"{self.kind}|n={nl}|f={_fmt_float(self.freq_hz)}|mu={mu}|k={k}"
                f"|spp={self.spp}|start={self.start}")

    def to_dict(self) -> dict:
        return {"kind": self.kind, "normal_load": self.normal_load, "freq_hz": self.freq_hz,
                "mu": self.mu, "k": self.k, "steps_per_period": self.steps_per_period,
                "start": self.start, "tag": self.tag}

    @classmethod
    def from_dict(cls, d: dict) -> "SweepJob":
        return cls(**{f.name: d[f.name] for f in dataclasses.fields(cls) if f.name in d})


def make_grid(normal_loads: Sequence, freqs_hz: Sequence, *, kinds: Sequence[str] = ("timeint",),
              mus: Sequence = (None,), ks: Sequence = (None,), steps_per_period: Optional[int] = None,
              start: str = "hb", tag: str = "") -> List[SweepJob]:
    """The full product of the given values as a list of :class:`SweepJob`.

    Order: kind, mu, k, normal load, frequency (the last varies fastest).
    ``"stuck"`` loads are skipped for ``cosim``.
    """
    jobs = []
    for kind in kinds:
        for mu in mus:
            for k in ks:
                for n in normal_loads:
                    if kind == "cosim" and isinstance(n, str):
                        continue
                    for f in freqs_hz:
                        jobs.append(SweepJob(kind, n, f, mu=mu, k=k,
                                             steps_per_period=steps_per_period, start=start, tag=tag))
    return jobs


# ------------------------------------------------------------------ worker side
_WORKER: Dict[str, Any] = {}


def _worker_fmus(blobs: Optional[dict]):
    """This process's FMU pair, built from the shipped bytes (or paths) once."""
    from .cosim import FMUPair, default_fmu_paths

    if blobs is None:
        dc, do = default_fmu_paths()
        ident = ("paths", str(dc), str(do))
        paths = (dc, do)
    else:
        ident = ("blobs", blobs["sha256"])
        paths = None
    pair = _WORKER.get("pair")
    if pair is not None and _WORKER.get("ident") == ident:
        return pair
    if pair is not None:
        pair.close()
        _WORKER.pop("pair", None)
    if paths is None:
        if "error" in blobs:
            raise FrictionInputError(blobs["error"])
        d = Path(tempfile.gettempdir()) / f"frictionfmu-worker-{os.getpid()}-{blobs['sha256'][:12]}"
        d.mkdir(parents=True, exist_ok=True)
        paths = []
        for name in ("contact", "oscillator"):
            p = d / blobs[name + "_name"]
            if not p.is_file():
                tmp = p.with_suffix(".part")
                tmp.write_bytes(blobs[name])
                os.replace(tmp, p)
            paths.append(p)
    pair = FMUPair(*paths)
    _WORKER["pair"] = pair
    _WORKER["ident"] = ident
    return pair


def _system_for(job: SweepJob):
    from .modal import ModalSystem

    system = ModalSystem.yang_menq()
    changes = {}
    if job.mu is not None:
        changes["mu"] = job.mu
    if job.k is not None:
        kxx, kxy, kyy = job.stiffness
        changes["contact_stiffness"] = np.array([[kxx, kxy], [kxy, kyy]])
    return dataclasses.replace(system, **changes) if changes else system


def _empty_row(job: SweepJob) -> dict:
    row = {c: None for c in COLUMNS}
    row.update(key=job.key, kind=job.kind, tag=job.tag, normal_load=job.normal_load,
               freq_hz=job.freq_hz, mu=job.mu, steps_per_period=job.spp, start=job.start)
    if job.stiffness is not None:
        row.update(zip(("k_xx", "k_xy", "k_yy"), job.stiffness))
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


def run_job(job: Union[SweepJob, dict], fmu_blobs: Optional[dict] = None) -> dict:
    """Run one job and return its row (never raises for a failing computation).

    Parameters
    ----------
    job : SweepJob or dict
    fmu_blobs : dict, optional
        FMU bytes shipped by :func:`run_sweep` (``cosim`` jobs); ``None`` uses
        :func:`oscillator.cosim.default_fmu_paths` of this process.

    Returns
    -------
    dict
        A row with the keys of :data:`COLUMNS`; ``status`` is ``"ok"`` or
        ``"error"`` (then ``error`` holds ``"ExceptionType: message"``).
    """
    t0 = time.perf_counter()
    if isinstance(job, dict):
        job = SweepJob.from_dict(job)
    row = _empty_row(job)
    try:
        from .harmonic_balance import hb_point
        from .modal import resolve_contact
        from .timeint import time_integrate

        system = _system_for(job)
        spec = resolve_contact(system, job.normal_load)
        k = spec.k
        row.update(mu=float(spec.mu), k_xx=float(k[0, 0]), k_xy=float(k[0, 1]), k_yy=float(k[1, 1]))
        initial = None
        if spec.isotropic:  # what harmonic balance accepts
            hb = hb_point(system, job.normal_load, job.freq_hz)
            row.update(hb_amp_x=float(hb.amp_x), hb_amp_y=float(hb.amp_y),
                       hb_aspect_ratio=float(hb.aspect_ratio), hb_regime=str(hb.regime),
                       hb_success=bool(hb.success))
            if job.start == "hb" and hb.success:
                initial = hb
        if job.kind == "timeint":
            r = time_integrate(system, job.normal_load, job.freq_hz, steps_per_period=job.spp,
                               initial=initial)
        else:
            from .cosim import cosimulate

            r = cosimulate(job.normal_load, job.freq_hz, system=system, fmus=_worker_fmus(fmu_blobs),
                           steps_per_period=job.spp, initial=initial)
        d = r.to_dict()
        for c in ("amp_x", "amp_y", "phase_x_deg", "phase_y_deg", "aspect_ratio", "a", "b",
                  "energy_per_cycle", "cycles", "steps", "periodicity_residual", "success", "message"):
            v = d.get(c)
            row[c] = v.item() if hasattr(v, "item") else v
        if row["hb_amp_x"] is not None and r.amp_x:
            row["rel_dev_hb"] = row["hb_amp_x"] / r.amp_x - 1.0
        row["status"] = "ok"
    except Exception as exc:  # reported in the row, never lost
        row["status"] = "error"
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["elapsed_s"] = time.perf_counter() - t0
    row["finished_at"] = time.strftime("%Y-%m-%dT%H:%M:%S")
    return row


def _warm_up() -> int:
    """Compile (or load from cache) the kernels in a worker before timing."""
    from .harmonic_balance import hb_point
    from .modal import ModalSystem
    from .timeint import time_integrate

    s = ModalSystem.yang_menq()
    time_integrate(s, 1.0, 1.2, steps_per_period=64, max_periods=4, tol=1e-3)
    hb_point(s, 1.0, 1.2)
    return os.getpid()


# ------------------------------------------------------------------ journal and table
def read_journal(path: Union[str, Path]) -> Dict[str, dict]:
    """Rows of a journal by job key (the last row of a key wins; broken lines are skipped)."""
    out: Dict[str, dict] = {}
    p = Path(path)
    if not p.is_file():
        return out
    with open(p, "r", encoding="utf-8") as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict) and "key" in row:
                out[row["key"]] = row
    return out


class _Journal:
    def __init__(self, path: Optional[Path], append: bool) -> None:
        self.fh = None
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            if append and path.is_file():
                # a run killed mid-line leaves a partial line: start on a fresh one
                with open(path, "rb") as fh:
                    fh.seek(0, os.SEEK_END)
                    if fh.tell() > 0:
                        fh.seek(-1, os.SEEK_END)
                        if fh.read(1) != b"\n":
                            with open(path, "ab") as fa:
                                fa.write(b"\n")
            self.fh = open(path, "a" if append else "w", encoding="utf-8")

    def write(self, row: dict) -> None:
        if self.fh is not None:
            self.fh.write(json.dumps(row, allow_nan=True) + "\n")
            self.fh.flush()
            os.fsync(self.fh.fileno())

    def close(self) -> None:
        if self.fh is not None:
            self.fh.close()


def write_table(rows: Iterable[dict], path: Union[str, Path]) -> Path:
    """Write rows as ``.csv`` or ``.parquet`` (columns :data:`COLUMNS`)."""
    p = Path(path)
    rows = list(rows)
    suffix = p.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise FrictionInputError(f"`out` must end in .csv or .parquet, got {str(p)!r}")
    p.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".csv":
        import csv

        with open(p, "w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=list(COLUMNS), extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({c: ("" if r.get(c) is None else r.get(c)) for c in COLUMNS})
    else:
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:  # pragma: no cover - pyarrow is a dependency
            raise FrictionInputError("writing Parquet needs pyarrow (`pip install pyarrow`)") from None
        cols = {c: [r.get(c) for r in rows] for c in COLUMNS}
        # normal_load mixes numbers and "stuck": store it as text plus a numeric column
        cols["normal_load"] = [None if v is None else str(v) for v in cols["normal_load"]]
        pq.write_table(pa.table(cols), p)
    return p


# ------------------------------------------------------------------ the sweep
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
    journal : str or None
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

    def summary(self) -> dict:
        d = {k: getattr(self, k) for k in ("n_jobs", "n_computed", "n_reused", "n_failed", "wall_s",
                                           "startup_s", "workers", "scheduler", "job_seconds",
                                           "success", "message", "journal")}
        d["failures"] = [{"key": r["key"], "error": r["error"]} for r in self.failures]
        return d


def _fmu_blobs(contact_fmu, oscillator_fmu) -> dict:
    from .cosim import default_fmu_paths

    dc, do = default_fmu_paths()
    cp = Path(contact_fmu) if contact_fmu is not None else dc
    op = Path(oscillator_fmu) if oscillator_fmu is not None else do
    for name, p in (("contact_fmu", cp), ("oscillator_fmu", op)):
        if not p.is_file():
            return {"error": f"`{name}` not found: {str(p)!r} (build the FMUs with "
                             f"`python build_fmu.py`, or pass the path)", "sha256": "missing"}
    cb, ob = cp.read_bytes(), op.read_bytes()
    sha = hashlib.sha256(cb + b"\0" + ob).hexdigest()
    return {"contact": cb, "oscillator": ob, "contact_name": cp.name, "oscillator_name": op.name,
            "sha256": sha}


def _worker_env() -> dict:
    return {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
            "NUMBA_NUM_THREADS": "1"}


def check_cluster_args(scheduler: Optional[str], n_workers: Optional[int]) -> None:
    """Validate ``scheduler`` and ``n_workers`` of :func:`run_sweep` (before any work starts)."""
    if n_workers is not None and (isinstance(n_workers, bool) or int(n_workers) != n_workers
                                  or n_workers < 1):
        raise FrictionInputError(f"`n_workers` must be an integer >= 1, got {n_workers!r}")
    if scheduler is not None and scheduler != "serial" and (not isinstance(scheduler, str)
                                                            or "://" not in scheduler):
        raise FrictionInputError(
            f"`scheduler` must be None, 'serial' or an address like 'tcp://HOST:PORT', got {scheduler!r}")


def run_sweep(jobs: Sequence[SweepJob], *, scheduler: Optional[str] = None,
              n_workers: Optional[int] = None, journal: Union[str, Path, None] = None,
              resume: bool = False, contact_fmu=None, oscillator_fmu=None,
              progress: Optional[Callable[[int, int, dict], None]] = None,
              on_row: Optional[Callable[[dict], None]] = None) -> SweepResult:
    """Run the jobs on Dask (or serially) and collect one row per job.

    Parameters
    ----------
    jobs : sequence of SweepJob
    scheduler : str, optional
        ``None`` (default): a new ``dask.distributed.LocalCluster`` with
        ``n_workers`` single-threaded worker processes; ``"tcp://HOST:PORT"``:
        an existing scheduler; ``"serial"``: this process, no Dask.
    n_workers : int, optional
        Local cluster size (default :func:`default_workers`, the cores).
    journal : path, optional
        JSON-lines file the rows are appended to as they arrive.
    resume : bool
        Keep the journal's successful rows and run only the other jobs
        (without it the journal is overwritten).
    contact_fmu, oscillator_fmu : path, optional
        FMUs for the ``cosim`` jobs (default
        :func:`oscillator.cosim.default_fmu_paths`).
    progress : callable, optional
        ``progress(done, total, row)`` after each job.
    on_row : callable, optional
        ``on_row(row)`` for each new row, as it arrives.

    Returns
    -------
    SweepResult
    """
    jobs = list(jobs)
    for j in jobs:
        if not isinstance(j, SweepJob):
            raise FrictionInputError(f"`jobs` must hold SweepJob objects, got {type(j).__name__}")
    keys = [j.key for j in jobs]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise FrictionInputError(f"`jobs` must be distinct, got {dup!r} twice")
    check_cluster_args(scheduler, n_workers)
    if resume and journal is None:
        raise FrictionInputError("`resume` needs a `journal`")
    jpath = Path(journal) if journal is not None else None
    done: Dict[str, dict] = {}
    if resume:
        done = {k: r for k, r in read_journal(jpath).items() if r.get("status") == "ok"}
    todo = [j for j in jobs if j.key not in done]
    rows: Dict[str, dict] = {j.key: done[j.key] for j in jobs if j.key in done}
    need_fmu = any(j.kind == "cosim" for j in todo)
    blobs = _fmu_blobs(contact_fmu, oscillator_fmu) if need_fmu else None
    total = len(jobs)
    n_done = len(rows)
    jr = _Journal(jpath, append=resume)

    def accept(row: dict) -> None:
        nonlocal n_done
        rows[row["key"]] = row
        jr.write(row)
        n_done += 1
        if on_row is not None:
            on_row(row)
        if progress is not None:
            progress(n_done, total, row)

    try:
        if not todo:
            n_used, sched_name, startup, wall = 0, "serial" if scheduler == "serial" else "none", 0.0, 0.0
        elif scheduler == "serial":
            n_used, sched_name = 1, "serial"
            startup = 0.0
            t0 = time.perf_counter()
            for j in todo:
                accept(run_job(j, blobs))
            wall = time.perf_counter() - t0
        else:
            n_used, sched_name, startup, wall = _run_dask(todo, blobs, scheduler, n_workers, accept)
    finally:
        jr.close()
    ordered = [rows[k] for k in keys]
    failures = [r for r in ordered if r.get("status") != "ok"]
    todo_keys = {j.key for j in todo}
    job_s = float(sum((r.get("elapsed_s") or 0.0) for r in ordered if r["key"] in todo_keys))
    n_comp = len(todo)
    msg = (f"{total} jobs: {n_comp} computed, {len(done)} from the journal, {len(failures)} failed; "
           f"{wall:.2f} s on {n_used} worker(s) ({sched_name})")
    return SweepResult(rows=ordered, n_jobs=total, n_computed=n_comp, n_reused=len(done),
                       n_failed=len(failures), wall_s=wall, startup_s=startup, workers=n_used,
                       scheduler=sched_name, job_seconds=job_s, success=not failures, message=msg,
                       journal=None if jpath is None else str(jpath), failures=failures)


def _run_dask(todo, blobs, scheduler, n_workers, accept):
    import logging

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
            client.run(_warm_up)
        startup = time.perf_counter() - t0
        t1 = time.perf_counter()
        if not todo:
            return nw, name, startup, 0.0
        fb = client.scatter(blobs, broadcast=True) if blobs is not None else None
        futs = {}
        # the expensive jobs first (co-simulation, then time integration): the short ones fill
        # the gaps at the end, so that the workers finish together
        for j in sorted(todo, key=lambda j: j.kind != "cosim"):
            tag = hashlib.sha1(j.key.encode()).hexdigest()[:16]
            fut = client.submit(run_job, j.to_dict(), fb, key=f"frictionfmu-{tag}-{uuid.uuid4().hex[:8]}",
                                pure=False, retries=0, priority=2 if j.kind == "cosim" else 1)
            futs[fut] = j
        for fut in as_completed(list(futs)):
            j = futs[fut]
            try:
                row = fut.result()
            except Exception as exc:  # the worker died, or the job could not be run at all
                row = _empty_row(j)
                row["worker"] = None
                row.update(status="error", error=f"{type(exc).__name__}: {exc}",
                           finished_at=time.strftime("%Y-%m-%dT%H:%M:%S"))
            accept(row)
        wall = time.perf_counter() - t1
        return nw, name, startup, wall
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
