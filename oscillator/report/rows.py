"""The rows of the validation sweep (:data:`oscillator.sweep.COLUMNS`) as the report reads them."""

from __future__ import annotations

from typing import Any, Dict, Iterable, List, Tuple

__all__ = ["load_label", "index_rows", "ok_rows"]


def load_label(n: Any) -> str:
    """The report's label of a normal load: ``"stuck"`` or the number as ``{:g}`` (``"0.5"``)."""
    return "stuck" if n == "stuck" else f"{float(n):g}"


def index_rows(rows: Iterable[dict]) -> Dict[Tuple[str, Any, float], dict]:
    """``(kind, normal_load, freq_hz rounded to 1e-9) -> row``."""
    return {(r["kind"], r["normal_load"], round(float(r["freq_hz"]), 9)): r for r in rows}


def ok_rows(rows: Iterable[dict], kind: str, normal_load: Any) -> List[dict]:
    """The successful rows of one kind and load, by increasing frequency."""
    return sorted((r for r in rows if r["kind"] == kind and r["normal_load"] == normal_load
                   and r["status"] == "ok"), key=lambda r: r["freq_hz"])
