"""The jobs of a validation sweep: one steady-state point each, run by :func:`run_job`.

A *job* (:class:`SweepJob`) is one steady-state computation of the 2DOF
oscillator of Table 1 at one ``(normal load, frequency, mu, contact
stiffness)`` point, by the library's direct time integration
(:func:`oscillator.time_integrate`, ``kind="timeint"``) or by co-simulation
of the two FMUs (:func:`oscillator.cosim.cosimulate`, ``kind="cosim"``).
Each job also records the single-term harmonic-balance amplitude at the same
point (:func:`oscillator.hb_point`), which is also the initial state of the
run (``start="hb"``; ``start="rest"`` starts at rest as the paper's arbiter
would).  Every job returns a *row*, a flat dict of plain numbers and strings
with the keys :data:`COLUMNS`; a job that raises is returned as a row with
``status = "error"`` and the error text.

A frequency response of a model by multi-harmonic balance is a job too (``kind="mhb"``,
:class:`oscillator.sweep.mhb.MHBJob`, one load set over a frequency grid); :func:`run_job`
runs either and :data:`COLUMNS` holds the columns of both (those of the other kind ``None``).

Every job is validated when it is made (:class:`SweepJob`: finite numbers,
``mu >= 0``, a symmetric positive definite stiffness, a known kind), so a bad
point is rejected before anything runs; a sweep has at most :data:`MAX_JOBS`
jobs (:func:`check_job_count`).

FMU jobs: the FMU files are read once by the client (:func:`pack_fmus`) and
shipped to the workers as bytes with their SHA-256; each worker process writes
its own copy into a private directory (:func:`tempfile.mkdtemp`, mode 0700),
checks it against the SHA-256 before use, and instantiates its own pair of
FMUs, reused for all its jobs (``fmi2Reset`` between runs).  The directory is
removed by :func:`release_worker_fmus` (called by :func:`run_sweep` on every
worker at the end of a sweep, and at the exit of the process); the ones of
dead processes of the same user (a worker killed with SIGKILL) by the next
worker that writes its copies.  Either build of the FMUs
(``fmus="pythonfmu"`` or ``"native"``, :data:`oscillator.cosim.FMU_BUILDS`);
a ``cosim`` row records the build that ran (``fmu_build``).
"""

from __future__ import annotations

import atexit
import dataclasses
import hashlib
import math
import os
import re
import shutil
import socket
import tempfile
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from contact.validation import FrictionInputError, check_int, check_scalar

from ..balance.single import hb_point
from ..cosim.fmus import FMUPair, check_fmu_build, default_fmu_paths, fmu_build_of
from ..cosim.master import cosimulate
from ..model.contacts import resolve_contact
from ..model.system import ModalSystem
from ..timeint.single import time_integrate
from .mhb import MHB_COLUMNS, MHBJob, check_job_stiffness, mhb_identity, mhb_results

__all__ = ["COLUMNS", "KINDS", "MAX_JOBS", "STARTS", "POINT_KINDS", "SweepJob", "check_job_count", "empty_row",
           "job_system", "make_grid", "pack_fmus", "release_worker_fmus", "run_job", "warm_up"]

#: The job kinds: points of :class:`SweepJob` (``timeint``, ``cosim``) and FRFs of
#: :class:`~oscillator.sweep.mhb.MHBJob` (``mhb``).
KINDS = ("timeint", "cosim", "mhb")
POINT_KINDS = ("timeint", "cosim")
STARTS = ("hb", "rest")

#: The most jobs one sweep may have (a grid, a ``--grid`` file, :func:`run_sweep`): 1e5 jobs are
#: hours of work on a workstation (0.002-5 s a job) and about 0.2 GB of journal.
MAX_JOBS = 100_000

#: Columns of a result row, in table order.
COLUMNS = (
    "key", "kind", "tag", "normal_load", "freq_hz", "mu", "k_xx", "k_xy", "k_yy",
    "steps_per_period", "start", "status", "error",
    "amp_x", "amp_y", "phase_x_deg", "phase_y_deg", "aspect_ratio", "a", "b",
    "energy_per_cycle", "cycles", "steps", "periodicity_residual", "success", "message",
    "hb_amp_x", "hb_amp_y", "hb_aspect_ratio", "hb_regime", "hb_success", "rel_dev_hb",
    "elapsed_s", "worker", "finished_at", "fmu_build",
) + MHB_COLUMNS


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
        if not (isinstance(self.kind, str) and self.kind in POINT_KINDS):
            raise FrictionInputError(f"`kind` must be one of {POINT_KINDS} (a point; an FRF of kind 'mhb' is "
                                     f"an MHBJob), got {self.kind!r}")
        if not (isinstance(self.start, str) and self.start in STARTS):
            raise FrictionInputError(f"`start` must be one of {STARTS}, got {self.start!r}")
        if not isinstance(self.tag, str):
            raise FrictionInputError(f"`tag` must be a string, got {self.tag!r:.80}")
        nl = self.normal_load
        if isinstance(nl, str):
            if nl != "stuck":
                raise FrictionInputError(f"`normal_load` must be a number >= 0 or 'stuck', got {nl!r:.80}")
            if self.kind == "cosim":
                raise FrictionInputError("`normal_load` 'stuck' has no FMU co-simulation (kind='cosim')")
        else:
            object.__setattr__(self, "normal_load", check_scalar("normal_load", nl, minimum=0.0))
        object.__setattr__(self, "freq_hz", check_scalar("freq_hz", self.freq_hz, minimum=0.0, strict=True))
        if self.mu is not None:
            object.__setattr__(self, "mu", check_scalar("mu", self.mu, minimum=0.0))
        if self.k is not None:
            object.__setattr__(self, "k", check_job_stiffness(self.k))
        if self.steps_per_period is not None:
            object.__setattr__(self, "steps_per_period",
                               check_int("steps_per_period", self.steps_per_period, 8))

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


def check_job_count(n: int, what: str = "`jobs`") -> int:
    """Return ``n``; raise unless ``n <= MAX_JOBS`` (``what`` names the input in the message)."""
    if n > MAX_JOBS:
        raise FrictionInputError(f"{what} must give at most {MAX_JOBS} jobs (MAX_JOBS), got {n:.6g}")
    return n


def make_grid(normal_loads: Sequence, freqs_hz: Sequence, *, kinds: Sequence[str] = ("timeint",),
              mus: Sequence = (None,), ks: Sequence = (None,), steps_per_period: Optional[int] = None,
              start: str = "hb", tag: str = "") -> List[SweepJob]:
    """The full product of the given values as a list of :class:`SweepJob`.

    Order: kind, mu, k, normal load, frequency (the last varies fastest).
    ``"stuck"`` loads are skipped for ``cosim``.  At most :data:`MAX_JOBS`
    jobs (checked before the grid is built).
    """
    normal_loads, freqs_hz, kinds, mus, ks = (list(v) for v in (normal_loads, freqs_hz, kinds, mus, ks))
    check_job_count(math.prod(map(len, (normal_loads, freqs_hz, kinds, mus, ks))), "the grid")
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


# ------------------------------------------------------------------ FMUs on the workers
def _fmu_file_name(name: str, default: str) -> str:
    """A plain file name for a shipped FMU (never a path: the client's name is untrusted here)."""
    base = os.path.basename(str(name))
    return base if base not in ("", ".", "..") and base.endswith(".fmu") else default


def pack_fmus(contact_fmu, oscillator_fmu, fmus: str = "pythonfmu") -> dict:
    """The FMU files as bytes, to ship to the workers (the ``fmu_blobs`` of :func:`run_job`).

    Default paths: :func:`oscillator.cosim.default_fmu_paths` of the build
    ``fmus`` (``"pythonfmu"`` or ``"native"``; a path given wins; a pair nobody
    built is built once into the user cache, so only a path given, or
    ``$FRICTIONFMU_DIST``, can name a missing file: that gives ``{"error": message, ...}``
    and every ``cosim`` job then fails with it; the ``sweep`` command line rejects such a
    path before it starts).  ``fmu_build`` is the build of the files
    (:func:`oscillator.cosim.fmus.fmu_build_of`); ``contact_sha256`` and
    ``oscillator_sha256`` the SHA-256 of each file, which the workers check
    their copies against.

    Raises
    ------
    FrictionInputError
        If a file is not an FMU (not a zip archive with a model description), or the FMUs
        could not be built.
    """
    native = check_fmu_build(fmus) == "native"
    if contact_fmu is None or oscillator_fmu is None:
        dc, do = default_fmu_paths(native=native)
    cp = Path(contact_fmu) if contact_fmu is not None else dc
    op = Path(oscillator_fmu) if oscillator_fmu is not None else do
    for name, p in (("contact_fmu", cp), ("oscillator_fmu", op)):
        if not p.is_file():
            hint = "`frictionfmu build-fmu --native`" if native else "`frictionfmu build-fmu`"
            return {"error": f"`{name}` not found: {str(p)!r} (build the FMUs with "
                             f"{hint}, or pass the path)", "sha256": "missing", "fmu_build": None}
        if not zipfile.is_zipfile(p):
            raise FrictionInputError(f"`{name}` must be an FMU (a zip archive), got {str(p)!r}")
    try:
        build = fmu_build_of(cp, op)
    except Exception as exc:  # an archive without a readable modelDescription.xml
        raise FrictionInputError(f"`contact_fmu` {str(cp)!r} and `oscillator_fmu` {str(op)!r} must be "
                                 f"FMUs with a model description: {type(exc).__name__}: {exc}"[:400]) from None
    cb, ob = cp.read_bytes(), op.read_bytes()
    sha = hashlib.sha256(cb + b"\0" + ob).hexdigest()
    return {"contact": cb, "oscillator": ob, "contact_name": cp.name, "oscillator_name": op.name,
            "contact_sha256": hashlib.sha256(cb).hexdigest(),
            "oscillator_sha256": hashlib.sha256(ob).hexdigest(), "sha256": sha, "fmu_build": build}


#: This process's FMU pair (``"pair"``), what it was made from (``"ident"``) and the private
#: directory holding the shipped copies (``"dir"``).
_WORKER: Dict[str, Any] = {}


def release_worker_fmus() -> int:
    """Free this process's FMU pair and remove the private directory of its shipped copies.

    Called by :func:`oscillator.sweep.run_sweep` on every worker (and in its own process) at
    the end of a sweep, and at the exit of the process.  Returns the process id (for
    ``Client.run``).
    """
    pair = _WORKER.pop("pair", None)
    _WORKER.pop("ident", None)
    d = _WORKER.pop("dir", None)
    try:
        if pair is not None:
            pair.close()
    finally:
        if d is not None:
            shutil.rmtree(d, ignore_errors=True)
    return os.getpid()


atexit.register(release_worker_fmus)


def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


#: The private directories of :func:`_write_shipped_fmus` (``tempfile.mkdtemp`` adds 8 characters).
_WORKER_DIR = re.compile(r"frictionfmu-worker-(\d+)-[a-z0-9_]{8}")


def _remove_stale_worker_dirs(base: str) -> None:
    """Remove the FMU directories that dead processes of this user left in ``base`` (a worker
    killed with SIGKILL never cleans up); those of live processes and other users stay."""
    try:
        entries = list(os.scandir(base))
    except OSError:
        return
    for e in entries:
        m = _WORKER_DIR.fullmatch(e.name)
        if m is None or int(m.group(1)) == os.getpid():
            continue
        try:
            if not e.is_dir(follow_symlinks=False) or e.stat(follow_symlinks=False).st_uid != os.getuid():
                continue
            os.kill(int(m.group(1)), 0)         # alive (or another user's): keep
        except ProcessLookupError:
            shutil.rmtree(e.path, ignore_errors=True)
        except OSError:
            continue


def _write_shipped_fmus(blobs: dict) -> tuple:
    """Write the shipped FMUs into a new private directory; check each against its SHA-256."""
    files = []
    for name, default in (("contact", "contact.fmu"), ("oscillator", "oscillator.fmu")):
        data, want = blobs[name], blobs.get(name + "_sha256")
        if not (isinstance(data, bytes) and isinstance(want, str)
                and hashlib.sha256(data).hexdigest() == want):
            raise FrictionInputError(f"the shipped `{name}_fmu` bytes do not match their SHA-256")
        files.append((_fmu_file_name(blobs.get(name + "_name", ""), default), data, want))
    if files[0][0] == files[1][0]:
        files[1] = ("oscillator-" + files[1][0],) + files[1][1:]
    _remove_stale_worker_dirs(tempfile.gettempdir())
    d = Path(tempfile.mkdtemp(prefix=f"frictionfmu-worker-{os.getpid()}-"))   # mode 0700, new
    _WORKER["dir"] = d
    paths = []
    for fname, data, want in files:
        p = d / fname
        fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        if _sha256_file(p) != want:      # what is loaded is what the client read
            raise FrictionInputError(f"the copy of `{fname}` in {str(d)!r} does not match its SHA-256")
        paths.append(p)
    return tuple(paths)


def _worker_fmus(blobs: Optional[dict], fmus: str = "pythonfmu"):
    """This process's FMU pair, built from the shipped bytes (or the default paths of the build
    ``fmus``) once."""
    if blobs is None:
        dc, do = default_fmu_paths(native=fmus == "native")
        ident = ("paths", str(dc), str(do))
        paths = (dc, do)
    else:
        ident = ("blobs", blobs["sha256"])
        paths = None
    pair = _WORKER.get("pair")
    if pair is not None and _WORKER.get("ident") == ident:
        return pair
    release_worker_fmus()
    if paths is None:
        if "error" in blobs:
            raise FrictionInputError(blobs["error"])
        paths = _write_shipped_fmus(blobs)
    pair = FMUPair(*paths)
    _WORKER["pair"] = pair
    _WORKER["ident"] = ident
    return pair


def job_system(job: SweepJob) -> ModalSystem:
    """The Table 1 system of ``job``: :meth:`ModalSystem.yang_menq` with the job's ``mu`` and ``k``."""
    system = ModalSystem.yang_menq()
    changes = {}
    if job.mu is not None:
        changes["mu"] = job.mu
    if job.k is not None:
        kxx, kxy, kyy = job.stiffness
        changes["contact_stiffness"] = np.array([[kxx, kxy], [kxy, kyy]])
    return dataclasses.replace(system, **changes) if changes else system


def empty_row(job: Union[SweepJob, MHBJob]) -> dict:
    """The row of ``job`` before it runs: its identity, every result column ``None``."""
    row = {c: None for c in COLUMNS}
    if isinstance(job, MHBJob):
        row.update(mhb_identity(job))
        row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
        return row
    row.update(key=job.key, kind=job.kind, tag=job.tag, normal_load=job.normal_load,
               freq_hz=job.freq_hz, mu=job.mu, steps_per_period=job.spp, start=job.start)
    if job.stiffness is not None:
        row.update(zip(("k_xx", "k_xy", "k_yy"), job.stiffness))
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


def run_job(job: Union[SweepJob, MHBJob, dict], fmu_blobs: Optional[dict] = None, fmus: str = "pythonfmu",
            models: Optional[dict] = None) -> dict:
    """Run one job and return its row (never raises for a failing computation).

    Parameters
    ----------
    job : SweepJob, MHBJob or dict
        A dict of ``kind="mhb"`` (:meth:`MHBJob.to_dict`) names its model by SHA-256: the
        model text is then in ``models``.
    fmu_blobs : dict, optional
        FMU bytes shipped by :func:`run_sweep` (``cosim`` jobs, :func:`pack_fmus`);
        ``None`` uses :func:`oscillator.cosim.default_fmu_paths` of this
        process for the build ``fmus``.
    fmus : {"pythonfmu", "native"}
        The build without ``fmu_blobs`` (the bytes decide otherwise).

    Returns
    -------
    dict
        A row with the keys of :data:`COLUMNS`; ``status`` is ``"ok"`` or
        ``"error"`` (then ``error`` holds ``"ExceptionType: message"``);
        ``fmu_build`` of a ``cosim`` row: the build that ran.
    models : dict, optional
        SHA-256 -> canonical model text (:attr:`~oscillator.sweep.mhb.ModelSource.text`), for
        ``mhb`` jobs given as dicts (what :func:`run_sweep` ships to the workers).
    """
    t0 = time.perf_counter()
    if isinstance(job, dict) and job.get("kind") == "mhb":
        try:
            job = MHBJob.from_dict(job, models)
        except FrictionInputError as exc:        # a model that did not arrive intact
            row = {c: job.get(c) if c in ("key", "kind", "tag", "normal_load", "mu") else None for c in COLUMNS}
            row.update(status="error", error=f"FrictionInputError: {exc}", elapsed_s=time.perf_counter() - t0,
                       worker=f"{socket.gethostname()}:{os.getpid()}",
                       finished_at=time.strftime("%Y-%m-%dT%H:%M:%S"))
            return row
    elif isinstance(job, dict):
        job = SweepJob.from_dict(job)
    row = empty_row(job)
    if isinstance(job, MHBJob):
        return _finish(row, t0, lambda: row.update(mhb_results(job)))
    return _finish(row, t0, lambda: _run_point(job, row, fmu_blobs, fmus))


def _run_point(job: SweepJob, row: dict, fmu_blobs: Optional[dict], fmus: str) -> None:
    """Compute the point ``job`` into ``row`` (the harmonic-balance columns first: they stay if the
    run then fails)."""
    system = job_system(job)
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
        pair = _worker_fmus(fmu_blobs, check_fmu_build(fmus))
        row["fmu_build"] = pair.fmu_build
        r = cosimulate(job.normal_load, job.freq_hz, system=system, fmus=pair,
                       steps_per_period=job.spp, initial=initial)
    d = r.to_dict()
    for c in ("amp_x", "amp_y", "phase_x_deg", "phase_y_deg", "aspect_ratio", "a", "b",
              "energy_per_cycle", "cycles", "steps", "periodicity_residual", "success", "message"):
        v = d.get(c)
        row[c] = v.item() if hasattr(v, "item") else v
    if row["hb_amp_x"] is not None and r.amp_x:
        row["rel_dev_hb"] = row["hb_amp_x"] / r.amp_x - 1.0


def _finish(row: dict, t0: float, compute) -> dict:
    """``row`` after ``compute()`` filled it (or with the error it raised), its time and clock."""
    try:
        compute()
        row["status"] = "ok"
    except Exception as exc:  # reported in the row, never lost
        row["status"] = "error"
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["elapsed_s"] = time.perf_counter() - t0
    row["finished_at"] = time.strftime("%Y-%m-%dT%H:%M:%S")
    return row


def warm_up() -> int:
    """Compile (or load from cache) the kernels in a worker before timing; returns its pid."""
    s = ModalSystem.yang_menq()
    time_integrate(s, 1.0, 1.2, steps_per_period=64, max_periods=4, tol=1e-3)
    hb_point(s, 1.0, 1.2)
    return os.getpid()
