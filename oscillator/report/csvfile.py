"""The report's CSV files: a header row with units, then one row per record."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

__all__ = ["write_csv"]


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
    ``True``/``False`` (or ``1``/``0`` with ``bools_as_int``).

    Returns
    -------
    str
        The file name (``path.name``), as listed in the report.
    """
    path = Path(path)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([_cell(v, bools_as_int) for v in r])
    return path.name
