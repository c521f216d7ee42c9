"""The report's files: every one written atomically; CSV with a header row with units.

Each file of the report (CSV, PNG, ``index.html``, ``summary.json``) is written through
:func:`atomic_write` (the one implementation, :func:`contact.cli_common.atomic_write`, which
the sweep's journal and tables use too): into a temporary file in the same folder, then moved
onto its name with :func:`os.replace`.  A full disk, a read-only folder or a crash mid-write
leaves either the old file or the complete new one, never a file cut mid-row, and no temporary
file behind.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from contact import FrictionInputError
from contact.cli_common import atomic_write

__all__ = ["atomic_write", "check_folder_name", "write_csv", "write_json", "write_text", "save_png"]


def check_folder_name(path: Any, name: str, why: str = "") -> None:
    """The folder name ``path`` (as given and absolute) must be encodable in the file system's
    encoding and in UTF-8: a name such as ``b"x\\xff"`` (``'x\\udcff'`` once Python decoded it)
    opens as a folder but fails where it is written into a UTF-8 file (``index.html``,
    ``summary.json``, a JSON answer), after the work.

    Raises
    ------
    contact.FrictionInputError
        "`name` must be a folder name that UTF-8 can encode (why), got ..."
    """
    for text in (os.fspath(path), os.path.abspath(os.fspath(path))):
        try:
            os.fsencode(text)
            text.encode("utf-8")
        except UnicodeError:
            raise FrictionInputError(f"`{name}` must be a folder name that UTF-8 can encode"
                                     f"{f' ({why})' if why else ''}, got {text!r}") from None


def _cell(v: Any, bools_as_int: bool) -> Any:
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return int(v) if bools_as_int else bool(v)
    if isinstance(v, (float, np.floating)):
        return repr(float(v))  # shortest text that round-trips
    if isinstance(v, np.integer):
        return int(v)
    return v


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]], *,
              bools_as_int: bool = False) -> str:
    """Write ``rows`` under ``header`` to ``path`` (UTF-8, ``\\r\\n`` line ends as :mod:`csv`).

    ``None`` is written as an empty cell, floats as their shortest round-trip text, booleans as
    ``True``/``False`` (or ``1``/``0`` with ``bools_as_int``).  Atomic (:func:`atomic_write`).

    Returns
    -------
    str
        The file name (``path.name``), as listed in the report.
    """
    path = Path(path)
    with atomic_write(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([_cell(v, bools_as_int) for v in r])
    return path.name


def write_text(path: Path, text: str) -> str:
    """Write ``text`` to ``path`` (UTF-8, atomic); return the file name."""
    path = Path(path)
    with atomic_write(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return path.name


def write_json(path: Path, obj: Any) -> str:
    """Write the JSON-ready ``obj`` to ``path`` (indent 1, UTF-8, atomic); return the file name."""
    return write_text(path, json.dumps(obj, indent=1))


def save_png(fig, path: Path, *, dpi: int = 120) -> str:
    """Save the matplotlib figure ``fig`` as PNG at ``path`` (tight box, white, atomic).

    Returns
    -------
    str
        The file name (``path.name``).
    """
    path = Path(path)
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=dpi, bbox_inches="tight", facecolor="white")
    return path.name
