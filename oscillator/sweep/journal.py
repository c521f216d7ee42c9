"""The sweep's journal (JSON lines, one row per job as it arrives) and its result tables.

A journal is untrusted input: ``resume`` may read a file that a killed run cut
mid-line, an older version wrote, or anybody edited.

* :func:`load_journal` reads one back, bounded: at most
  :data:`JOURNAL_MAX_BYTES` in all (a larger file is refused) and
  :data:`JOURNAL_MAX_LINE` a line.  A line that is not UTF-8, not JSON, too
  deeply nested, too long, or not an object with a string ``"key"`` is skipped
  and counted (``n_skipped``); the last row of a key wins.
  :func:`read_journal` is its rows alone.
* :func:`validate_row` checks a row against the job it claims to be (the
  schema of :data:`oscillator.sweep.COLUMNS`: every column present, the job's
  identity, types, finite numbers, the FMU build): a row that fails counts as
  missing, and :func:`oscillator.sweep.run_sweep` computes the job again.
* :class:`Journal` appends rows (flushed and fsync'ed) to a journal it holds
  locked (exclusive, non-blocking: a second sweep on it is refused, "journal
  in use"); :func:`write_table` writes rows as CSV or Parquet (by the file
  suffix), atomically (:func:`atomic_write`): CSV text cells a spreadsheet
  would run as a formula get a leading ``'``; Parquet columns are typed, the
  stuck limit's ``normal_load`` being ``inf``.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import re
import secrets
import stat
from pathlib import Path
from typing import Any, Dict, Iterable, Iterator, NamedTuple, Optional, Union

from contact.validation import FrictionInputError
from contact.cli_common import atomic_write, try_lock

from ..cosim.fmus import FMU_BUILDS
from ..model.contacts import STUCK
from .jobs import COLUMNS, SweepJob, job_system
from .mhb import MAX_FRF_POINTS, MAX_PEAKS, MHB_COLUMNS, MHB_LIST_COLUMNS, MHBJob, mhb_identity

__all__ = ["JOURNAL_MAX_BYTES", "JOURNAL_MAX_LINE", "Journal", "JournalContents",
           "check_output_path", "load_journal", "read_journal", "table_columns", "validate_row", "write_table"]

#: Largest journal :func:`load_journal` reads [bytes] (a row is about 1.5 kB: some 170,000 rows).
JOURNAL_MAX_BYTES = 256 * 2**20
#: Longest journal line :func:`load_journal` parses [bytes]; a longer one is skipped.
JOURNAL_MAX_LINE = 2**20
#: Longest text a reused row may hold in one column [characters].
_MAX_TEXT = 4096


# ------------------------------------------------------------------ files
def _kind_of(mode: int) -> str:
    return "a directory" if stat.S_ISDIR(mode) else "not a regular file"


def check_output_path(path: Union[str, Path], name: str) -> Path:
    """``path`` as a file this process can write: missing or a regular file, in a folder that
    exists (created) and accepts a new file (probed with a temporary file, removed at once).

    Raises
    ------
    FrictionInputError
        "`name` must be a regular file, got a directory: 'p'", or "`name` 'p' cannot be
        written: <reason>" (a read-only or missing folder, a parent that is a file).
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise FrictionInputError(f"`{name}` {str(p)!r} cannot be written: {exc.strerror or exc}") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise FrictionInputError(f"`{name}` must be a regular file, got {_kind_of(st.st_mode)}: {str(p)!r}")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        probe = p.with_name(f".{p.name}.{os.getpid()}.{secrets.token_hex(4)}.probe")
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        os.unlink(probe)
    except OSError as exc:
        raise FrictionInputError(f"`{name}` {str(p)!r} cannot be written: {exc.strerror or exc}") from None
    return p

# ------------------------------------------------------------------ reading
class JournalContents(NamedTuple):
    """What :func:`load_journal` read: ``rows`` by job key (the last row of a key), the
    non-empty lines, and the lines skipped as unreadable."""

    rows: Dict[str, dict]
    n_lines: int
    n_skipped: int


def _lines(fh) -> Iterator[Optional[bytes]]:
    """The lines of a binary file, each at most JOURNAL_MAX_LINE bytes (``None`` for a longer one)."""
    while True:
        line = fh.readline(JOURNAL_MAX_LINE + 1)
        if not line:
            return
        if len(line) > JOURNAL_MAX_LINE:
            while line and not line.endswith(b"\n"):      # skip to its end
                line = fh.readline(JOURNAL_MAX_LINE + 1)
            yield None
        else:
            yield line


def _parse(line: bytes) -> Optional[dict]:
    try:
        row = json.loads(line.decode("utf-8"))
    except (ValueError, RecursionError):   # not UTF-8, not JSON, nested too deep, huge integers
        return None
    if isinstance(row, dict) and isinstance(row.get("key"), str):
        return row
    return None


def load_journal(path: Union[str, Path]) -> JournalContents:
    """Read a journal (missing: empty): rows by key, the last row of a key winning; see the module
    docstring for what is skipped.

    Raises
    ------
    FrictionInputError
        If ``path`` is not a regular file (a directory, a FIFO, a device) or is larger than
        :data:`JOURNAL_MAX_BYTES`.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        return JournalContents({}, 0, 0)
    except OSError as exc:
        raise FrictionInputError(f"`journal` {str(p)!r} cannot be read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise FrictionInputError(f"`journal` must be a regular file, got {_kind_of(st.st_mode)}: {str(p)!r}")
    if st.st_size > JOURNAL_MAX_BYTES:
        raise FrictionInputError(f"`journal` must be at most {JOURNAL_MAX_BYTES} bytes to resume from, got "
                                 f"{st.st_size} ({str(p)!r}; start a new journal)")
    out: Dict[str, dict] = {}
    n_lines = n_skipped = 0
    try:
        with open(p, "rb") as fh:
            limited = _lines(_Bounded(fh, JOURNAL_MAX_BYTES))
            for line in limited:
                if line is not None and not line.strip():
                    continue
                n_lines += 1
                row = None if line is None else _parse(line)
                if row is None:
                    n_skipped += 1
                else:
                    out[row["key"]] = row
    except OSError as exc:
        raise FrictionInputError(f"`journal` {str(p)!r} cannot be read: {exc.strerror or exc}") from None
    return JournalContents(out, n_lines, n_skipped)


class _Bounded:
    """A binary file's ``readline`` that stops after ``limit`` bytes in all (a file still growing)."""

    def __init__(self, fh, limit: int) -> None:
        self.fh, self.left = fh, limit

    def readline(self, size: int) -> bytes:
        if self.left <= 0:
            return b""
        line = self.fh.readline(min(size, self.left))
        self.left -= len(line)
        return line


def read_journal(path: Union[str, Path]) -> Dict[str, dict]:
    """Rows of a journal by job key (:func:`load_journal`; broken lines are skipped)."""
    return load_journal(path).rows


# ------------------------------------------------------------------ the row schema
#: Result columns of a successful row: (type, required, minimum).  ``float`` columns hold finite
#: numbers; ``None`` is allowed where ``required`` is False (harmonic balance is not run for an
#: anisotropic stiffness, ``rel_dev_hb`` needs both amplitudes).
_RESULTS = {
    "amp_x": (float, True, 0.0), "amp_y": (float, True, 0.0),
    "phase_x_deg": (float, True, None), "phase_y_deg": (float, True, None),
    "aspect_ratio": (float, True, 0.0), "a": (float, True, 0.0), "b": (float, True, 0.0),
    "energy_per_cycle": (float, True, None), "cycles": (int, True, 0), "steps": (int, True, 0),
    "periodicity_residual": (float, True, 0.0), "success": (bool, True, None),
    "message": (str, True, None),
    "hb_amp_x": (float, False, 0.0), "hb_amp_y": (float, False, 0.0),
    "hb_aspect_ratio": (float, False, 0.0), "hb_regime": (str, False, None),
    "hb_success": (bool, False, None), "rel_dev_hb": (float, False, None),
    "elapsed_s": (float, True, 0.0), "worker": (str, False, None), "finished_at": (str, False, None),
}

_CONTACTS: Dict[tuple, tuple] = {}


def _job_contact(job: SweepJob) -> tuple:
    """``(mu, k_xx, k_xy, k_yy)`` a row of ``job`` records (those of :func:`job_system`)."""
    ident = (job.mu, job.k)
    if ident not in _CONTACTS:
        s = job_system(job)
        k = s.contact_stiffness
        _CONTACTS[ident] = (float(s.mu), float(k[0, 0]), float(k[0, 1]), float(k[1, 1]))
    return _CONTACTS[ident]


def _value(v: Any, typ: type, required: bool, minimum) -> tuple:
    """``(ok, value)``: ``v`` checked against one column's type (numbers as float/int)."""
    if v is None:
        return not required, None
    if typ is bool:
        return isinstance(v, bool), v
    if typ is str:
        if not isinstance(v, str) or len(v) > _MAX_TEXT:
            return False, None
        try:
            v.encode("utf-8")                 # no lone surrogates: the CSV must be UTF-8
        except UnicodeEncodeError:
            return False, None
        return True, v
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (typ is int and not isinstance(v, int)):
        return False, None
    if typ is float:
        try:
            v = float(v)
        except OverflowError:                 # an integer beyond the float range
            return False, None
    return math.isfinite(v) and (minimum is None or v >= minimum), v


def _same_number(v: Any, want: float) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and v == want


def validate_row(row: Any, job: SweepJob, fmu_build: Optional[str] = None) -> Optional[dict]:
    """A successful journal row of ``job`` as a clean row, or ``None`` if it is not one.

    The row must be a mapping with every column of :data:`COLUMNS` (``fmu_build`` may be
    missing: rows written before it existed were pythonfmu), ``status = "ok"`` and no
    ``error``, the identity of ``job`` (key, kind, normal load, frequency, steps per period,
    start, and the ``mu`` and stiffness of :func:`oscillator.sweep.jobs.job_system`), and
    results of the right type: finite numbers (amplitudes, counts and times ``>= 0``), booleans,
    UTF-8 text of at most 4096 characters.  A ``cosim`` row must be of the build ``fmu_build``
    (default ``"pythonfmu"``), a ``timeint`` row of none.

    Returns
    -------
    dict or None
        The row with exactly the columns :data:`COLUMNS`, numbers as ``float``/``int``, the
        ``tag`` of ``job`` (a free label, not part of the identity); ``None`` for a row to
        compute again.
    """
    if isinstance(job, MHBJob):
        return _validate_mhb_row(row, job)
    if not isinstance(row, dict) or any(c not in row for c in COLUMNS if c not in _OPTIONAL):
        return None
    if any(row.get(c) is not None for c in MHB_COLUMNS):
        return None
    if (row["key"] != job.key or row["kind"] != job.kind or row["start"] != job.start
            or row["status"] != "ok" or row["error"] is not None):
        return None
    nl = row["normal_load"]
    if not (nl == job.normal_load if isinstance(job.normal_load, str) else _same_number(nl, job.normal_load)):
        return None
    sp = row["steps_per_period"]
    if not (isinstance(sp, int) and not isinstance(sp, bool) and sp == job.spp):
        return None
    want = (job.freq_hz,) + _job_contact(job)
    if not all(_same_number(row[c], w) for c, w in zip(("freq_hz", "mu", "k_xx", "k_xy", "k_yy"), want)):
        return None
    build = row.get("fmu_build")
    if job.kind == "cosim":
        build = build or "pythonfmu"
        if build not in FMU_BUILDS or build != (fmu_build or "pythonfmu"):
            return None
    elif build is not None:
        return None
    clean = {c: row.get(c) for c in COLUMNS}
    for c, (typ, required, minimum) in _RESULTS.items():
        ok, clean[c] = _value(row[c], typ, required, minimum)
        if not ok:
            return None
    clean.update(normal_load=job.normal_load, freq_hz=job.freq_hz, mu=want[1], k_xx=want[2],
                 k_xy=want[3], k_yy=want[4], tag=job.tag, fmu_build=build)
    return {c: clean[c] for c in COLUMNS}


#: Columns a row may lack: ``fmu_build`` (rows before it existed were pythonfmu) and the ``mhb``
#: columns in a point's row (rows before the ``mhb`` kind); both are ``None`` then.
_OPTIONAL = ("fmu_build",) + MHB_COLUMNS

#: Result columns of a successful ``mhb`` row: (type, required, minimum) (the largest response is
#: ``None`` only for an FRF without a converged grid point); lists of floats: (max length, minimum).
_MHB_RESULTS = {
    "peak_freq_hz": (float, False, 0.0), "peak_amp_x": (float, False, 0.0), "peak_amp_y": (float, False, 0.0),
    "n_peaks": (int, True, 0), "residual": (float, False, 0.0), "n_contacts": (int, True, 1),
    "success": (bool, True, None), "message": (str, True, None),
    "elapsed_s": (float, True, 0.0), "worker": (str, False, None), "finished_at": (str, False, None),
}
_MHB_LISTS = {"peaks_freq_hz": (MAX_PEAKS, 0.0), "peaks_amp_x": (MAX_PEAKS, 0.0),
              "frf_freq_hz": (MAX_FRF_POINTS, 0.0), "frf_amp_x": (MAX_FRF_POINTS, 0.0),
              "frf_amp_y": (MAX_FRF_POINTS, 0.0)}
#: The result columns of an ``mhb`` row that must be ``None`` (a point's results).
_POINT_ONLY = tuple(c for c in _RESULTS if c not in _MHB_RESULTS) + (
    "freq_hz", "steps_per_period", "start", "fmu_build")


def _floats(v: Any, most: int, minimum: float) -> Optional[list]:
    """``v`` as a list of at most ``most`` finite floats ``>= minimum``, or ``None``."""
    if not isinstance(v, list) or len(v) > most:
        return None
    out = []
    for x in v:
        ok, x = _value(x, float, True, minimum)
        if not ok:
            return None
        out.append(x)
    return out


def _same_value(v: Any, want: Any) -> bool:
    """``v`` (from a journal) is the identity value ``want``: ``None``, a text, an int, a float."""
    if want is None or isinstance(want, str):
        return v == want if isinstance(v, (str, type(None))) else False
    if isinstance(want, int):
        return type(v) is int and v == want
    return _same_number(v, want)


def _validate_mhb_row(row: Any, job: MHBJob) -> Optional[dict]:
    """:func:`validate_row` of an ``mhb`` row: its identity (key, model SHA-256, load set, ``mu``,
    ``k``, H, S, the frequency range and count), typed results, consistent lists (as many FRF
    amplitudes as frequencies, frequencies inside the grid, as many peak amplitudes as peaks)."""
    if not isinstance(row, dict) or any(c not in row for c in COLUMNS if c != "fmu_build"):
        return None
    if row["status"] != "ok" or row["error"] is not None or any(row[c] is not None for c in _POINT_ONLY):
        return None
    ident = mhb_identity(job)
    if not all(_same_value(row[c], want) for c, want in ident.items() if c not in ("tag", "n_contacts")):
        return None
    if job.k is None and any(row[c] is not None for c in ("k_xx", "k_xy", "k_yy")):
        return None
    clean = {c: row[c] for c in COLUMNS if c != "fmu_build"}
    for c, (typ, required, minimum) in _MHB_RESULTS.items():
        ok, clean[c] = _value(row[c], typ, required, minimum)
        if not ok:
            return None
    for c, (most, minimum) in _MHB_LISTS.items():
        clean[c] = _floats(row[c], most, minimum)
        if clean[c] is None:
            return None
    f, lo, hi = clean["frf_freq_hz"], job.freqs_hz[0], job.freqs_hz[-1]
    if not (len(f) == len(clean["frf_amp_x"]) == len(clean["frf_amp_y"])
            and len(clean["peaks_freq_hz"]) == len(clean["peaks_amp_x"]) == clean["n_peaks"]
            and (clean["peak_freq_hz"] is None) == (clean["peak_amp_x"] is None) == (not f)
            and all(lo <= x <= hi for x in f + clean["peaks_freq_hz"] + [clean["peak_freq_hz"] or lo])):
        return None
    clean.update(ident, tag=job.tag, n_contacts=clean["n_contacts"], fmu_build=None)
    return {c: clean[c] for c in COLUMNS}


# ------------------------------------------------------------------ writing
class Journal:
    """The JSON-lines journal :func:`oscillator.sweep.run_sweep` appends rows to, locked while open.

    ``path=None``: no journal (writes are ignored).  The file is opened without truncating
    it and locked (exclusive, non-blocking, :func:`contact.cli_common.try_lock`) before anything is read
    or written: a second run on the same journal, with or without ``resume``, is refused
    while this one holds it, and the lock goes with the open file (:meth:`close`, or the
    process's end, also after a crash).  ``append=True`` keeps the rows (``resume``); a
    partial last line (a run killed mid-line) is ended first, so that the next row starts on
    a line of its own.  ``append=False`` empties the file, which must then be empty or
    ``overwrite`` true.  Each row is flushed and fsync'ed as it is written.

    Raises
    ------
    FrictionInputError
        If ``path`` is not a regular file or cannot be written; "journal in use: <path>"
        (another run holds its lock); a journal with rows, ``append`` and ``overwrite``
        false ("use --resume ... or --overwrite"); also a write that fails later (a full disk).
    """

    def __init__(self, path: Optional[Path], append: bool, overwrite: bool = True) -> None:
        self.fh = None
        self.path = path
        if path is None:
            return
        check_output_path(path, "journal")
        flags = os.O_RDWR | os.O_CREAT | os.O_APPEND | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
        try:
            fd = os.open(path, flags, 0o666)
        except OSError as exc:
            raise FrictionInputError(f"`journal` {str(path)!r} cannot be written: "
                                     f"{exc.strerror or exc}") from None
        try:
            if not try_lock(fd):
                raise FrictionInputError(f"journal in use: {str(path)!r} (another sweep is writing it; "
                                         "wait for it to end or choose another `--journal`)")
            size = os.fstat(fd).st_size
            if not append and size > 0 and not overwrite:
                raise FrictionInputError(f"the journal {str(path)!r} already holds rows: use --resume "
                                         "to continue it or --overwrite to replace it")
            if not append:
                os.ftruncate(fd, 0)
            elif size > 0:
                # a run killed mid-line leaves a partial line: start on a fresh one
                with open(path, "rb") as fh:
                    fh.seek(size - 1)
                    if fh.read(1) != b"\n":
                        os.write(fd, b"\n")
            self.fh = os.fdopen(fd, "a", encoding="utf-8")
        except OSError as exc:
            os.close(fd)
            raise FrictionInputError(f"`journal` {str(path)!r} cannot be written: "
                                     f"{exc.strerror or exc}") from None
        except BaseException:      # refused above, or interrupted: the lock goes with the file
            os.close(fd)
            raise

    def write(self, row: dict) -> None:
        if self.fh is not None:
            try:
                self.fh.write(json.dumps(row, allow_nan=True) + "\n")
                self.fh.flush()
                os.fsync(self.fh.fileno())
            except OSError as exc:
                raise FrictionInputError(f"`journal` {str(self.path)!r} could not be written: "
                                         f"{exc.strerror or exc}") from None

    def close(self) -> None:
        """Close the file and so release its lock (idempotent)."""
        if self.fh is not None:
            fh, self.fh = self.fh, None
            with contextlib.suppress(OSError):
                fh.close()

    def __enter__(self) -> "Journal":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def write_table(rows: Iterable[dict], path: Union[str, Path]) -> Path:
    """Write rows as ``.csv`` or ``.parquet``, atomically (:func:`atomic_write`).

    The columns are those of :data:`COLUMNS` the rows' kinds have (:func:`table_columns`): a
    table of points has no ``mhb`` columns, a table of FRFs none of the points' results.

    Raises
    ------
    FrictionInputError
        "`out` must end in .csv or .parquet", "`out` ... cannot be written: <reason>" (a
        read-only or full folder: an existing file keeps its old content).
    """
    p = Path(path)
    rows = list(rows)
    suffix = p.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise FrictionInputError(f"`out` must end in .csv or .parquet, got {str(p)!r}")
    check_output_path(p, "out")
    try:
        if suffix == ".csv":
            with atomic_write(p, "w", newline="", encoding="utf-8") as fh:
                cols = table_columns(rows)
                w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
                w.writeheader()
                for r in rows:
                    w.writerow({c: _csv_cell(r.get(c)) for c in cols})
        else:
            table = _parquet_table(rows)
            import pyarrow.parquet as pq  # lazy: pyarrow only for Parquet output
            with atomic_write(p, "wb") as fh:
                pq.write_table(table, fh)
    except OSError as exc:
        raise FrictionInputError(f"`out` {str(p)!r} cannot be written: {exc.strerror or exc}") from None
    return p


def table_columns(rows: list) -> list:
    """The columns of :data:`COLUMNS` a table of ``rows`` has: the ``mhb`` columns only if a row
    is of kind ``mhb``, the points' result columns only if a row is a point (or there is none)."""
    has_mhb = any(r.get("kind") == "mhb" for r in rows)
    has_points = not rows or any(r.get("kind") != "mhb" for r in rows)
    return [c for c in COLUMNS if not (c in MHB_COLUMNS and not has_mhb)
            and not (c in _POINT_ONLY and not has_points)]


#: First characters that make a spreadsheet read a text cell as a formula (OWASP, "CSV Injection").
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
#: A text cell that is a plain decimal number ("-1.5", "+2e-3"): a value, not a formula.
_PLAIN_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


def _csv_cell(v: Any) -> Any:
    """A value as a CSV cell: ``None`` empty; a text that a spreadsheet would run as a formula
    (starting with ``= + - @``, a tab or CR) prefixed with ``'`` (OWASP's neutralisation) unless it
    is a plain number; numbers as they are (``-1.5`` stays a number)."""
    if v is None:
        return ""
    if isinstance(v, list):            # an FRF or the peaks (mhb rows): JSON text, starts with '['
        return json.dumps(v)
    if isinstance(v, str) and v.startswith(_FORMULA_START) and not _PLAIN_NUMBER.fullmatch(v):
        return "'" + v
    return v


def _parquet_table(rows: list):
    try:
        import pyarrow as pa  # lazy: pyarrow only for Parquet output
    except ImportError:  # pragma: no cover - pyarrow is a dependency
        raise FrictionInputError("writing Parquet needs pyarrow (`pip install pyarrow`)") from None
    cols = {c: [r.get(c) for r in rows] for c in table_columns(rows)}
    # normal_load mixes numbers and "stuck": the stuck limit is the infinite normal load
    # (oscillator.model.contacts spells it so too), so that the column stays numeric
    cols["normal_load"] = [None if v is None else math.inf if v == STUCK else v for v in cols["normal_load"]]
    types = {c: _ARROW[t] for c, (t, _, _) in _RESULTS.items()}
    types.update({c: "float64" for c in ("normal_load", "freq_hz", "mu", "k_xx", "k_xy", "k_yy")},
                 steps_per_period="int64")
    types.update({c: _ARROW[t] for c, (t, _, _) in _MHB_RESULTS.items()})
    types.update({c: "float64" for c in ("load_scale", "freq_min_hz", "freq_max_hz")},
                 harmonics="int64", samples="int64", n_freqs="int64")
    types.update({c: pa.list_(pa.float64()) for c in MHB_LIST_COLUMNS})
    schema = pa.schema([(c, types.get(c, "string")) for c in cols])
    return pa.table(cols, schema=schema)


#: Arrow type of each Python column type of a row.
_ARROW = {float: "float64", int: "int64", bool: "bool", str: "string"}
