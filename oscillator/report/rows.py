"""The rows of the validation sweep (:data:`oscillator.sweep.COLUMNS`) as the report reads them."""

from __future__ import annotations

from typing import Any, Dict, Iterable, List, Tuple

__all__ = ["load_label", "index_rows", "ok_rows", "percent", "percent_columns"]


def load_label(n: Any) -> str:
    """The report's label of a normal load: ``"stuck"`` or the number as ``{:g}`` (``"0.5"``)."""
    return "stuck" if n == "stuck" else f"{float(n):g}"


def percent(v: Any) -> Any:
    """A fraction [1] as percent [%] for the report's tables (``None`` stays ``None``, NaN NaN):
    every deviation and fraction of ``index.html`` is in percent, as its summary is."""
    return None if v is None or isinstance(v, bool) else 100.0 * float(v)


def percent_columns(rows: Iterable[list], columns: Iterable[int]) -> List[list]:
    """``rows`` with the cells of ``columns`` (indices) converted by :func:`percent`."""
    cols = set(columns)
    return [[percent(c) if j in cols else c for j, c in enumerate(r)] for r in rows]


def index_rows(rows: Iterable[dict]) -> Dict[Tuple[str, Any, float], dict]:
    """``(kind, normal_load, freq_hz rounded to 1e-9) -> row``."""
    return {(r["kind"], r["normal_load"], round(float(r["freq_hz"]), 9)): r for r in rows}


def ok_rows(rows: Iterable[dict], kind: str, normal_load: Any) -> List[dict]:
    """The successful rows of one kind and load, by increasing frequency."""
    return sorted((r for r in rows if r["kind"] == kind and r["normal_load"] == normal_load
                   and r["status"] == "ok"), key=lambda r: r["freq_hz"])
