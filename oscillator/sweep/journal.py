"""The sweep's journal (JSON lines, one row per job as it arrives) and its result tables.

:func:`read_journal` reads a journal back (the last row of a key wins; a
truncated line of a killed run is skipped); :class:`Journal` writes one;
:func:`write_table` writes rows as CSV or Parquet (by the file suffix) with
the columns :data:`oscillator.sweep.COLUMNS`.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Dict, Iterable, Optional, Union

from contact._validation import FrictionInputError

from .jobs import COLUMNS

__all__ = ["Journal", "read_journal", "write_table"]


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


class Journal:
    """The JSON-lines journal :func:`oscillator.sweep.run_sweep` appends rows to.

    ``path=None``: no journal (writes are ignored).  ``append=True`` keeps
    the file (``resume``); a partial last line (a run killed mid-line) is
    ended first, so that the next row starts on a line of its own.  Each row
    is flushed and fsync'ed as it is written.
    """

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
