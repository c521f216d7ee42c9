"""Table 2 of the paper (aspect ratio at the resonance peaks) beside ours: the one builder.

:func:`build_table2` pairs every harmonic-balance peak of Figure 8 with the time-integration
result at its frequency and with the paper's printed entry nearest in frequency
(:data:`oscillator.report.paper.PAPER_TABLE2`); the report (``table2.csv``) and the script below
both use it, and differ only in where the time integration comes from (the report's validation
sweep, or a direct :func:`oscillator.time_integrate`).

``python -m oscillator.report.table2 [--provider exact|table|auto] [--validate]`` prints a
Markdown table: for each normal load of Figure 8 the refined harmonic-balance peaks (frequency,
x amplitude, aspect ratio ``b/a``), the time-integration result at those peaks (the
fundamental's amplitude and aspect ratio, and the TI peak located by a parabola through three TI
points 0.005 Hz apart), and the paper's printed values.  ``--validate`` adds the largest
HB-vs-TI deviation over the Figure 8 band on the 0.0025 Hz grid (slow: 361 time integrations per
load).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..balance.describing import default_provider
from ..balance.single import FIG8_LOADS, frequency_grid, harmonic_balance
from ..model.system import ModalSystem
from ..timeint.single import time_integrate
from .compare import HB_TI_TOLERANCE, compare_hb_ti
from .csvfile import write_csv
from .paper import PAPER_TABLE2
from .rows import load_label

__all__ = ["PAPER_TABLE2", "TABLE2_COLUMNS", "PeakCheck", "Table2Row", "Table2", "build_table2",
           "table2_rows", "main"]

#: Columns of ``table2.csv`` and of the report's Table 2.
TABLE2_COLUMNS = ["normal_load [N]", "HB peak [Hz]", "HB amp_x [m]", "HB b/a", "TI amp_x at peak [m]",
                  "TI b/a", "paper peak [Hz]", "paper b/a", "HB b/a at paper's peak frequency"]

#: ``ti_at(normal_load, freq_hz) -> (amp_x [m], aspect_ratio [-])`` of the time integration at a
#: peak, or ``None`` if there is none.
TIAt = Callable[[Any, float], Optional[Tuple[float, float]]]


@dataclass(frozen=True)
class PeakCheck:
    """One harmonic-balance peak and the time integration at its frequency.

    Attributes
    ----------
    freq_hz : float
        Peak frequency [Hz] (refined along the branch).
    amp_x : float
        Harmonic-balance x amplitude at the peak [m].
    aspect_ratio : float
        Harmonic-balance aspect ratio ``b/a`` of the contact motion [-].
    regime : str
    ti_amp_x, ti_aspect_ratio : float or None
        The same from time integration at ``freq_hz`` (``None``: not available).
    """

    freq_hz: float
    amp_x: float
    aspect_ratio: float
    regime: str
    ti_amp_x: Optional[float] = None
    ti_aspect_ratio: Optional[float] = None


@dataclass(frozen=True)
class Table2Row:
    """A row of Table 2: a peak (or ``None``), the paper's entry paired with it (or ``None``) and
    our aspect ratio at the paper's printed frequency (or ``None``)."""

    normal_load: Any
    peak: Optional[PeakCheck]
    paper: Optional[Tuple[float, float]]
    hb_aspect_at_paper: Optional[float] = None

    def cells(self) -> list:
        """The row in :data:`TABLE2_COLUMNS` order."""
        pk, pp = self.peak, self.paper
        return [load_label(self.normal_load), pk.freq_hz if pk else None, pk.amp_x if pk else None,
                pk.aspect_ratio if pk else None, pk.ti_amp_x if pk else None,
                pk.ti_aspect_ratio if pk else None, pp[1] if pp else None, pp[0] if pp else None,
                self.hb_aspect_at_paper]


@dataclass
class Table2:
    """Table 2 built by :func:`build_table2`.

    Attributes
    ----------
    rows : list of Table2Row
        Every peak with each paper entry paired with it (nearest in frequency); a paper entry of a
        load without peaks gets a row of its own.
    peaks : dict
        ``normal_load -> [PeakCheck, ...]``, every peak once.
    linear_rows_match_paper : bool
        The linear rows (n = 0, stuck): every peak frequency and our aspect ratio at the paper's
        frequency round to the paper's printed 2 decimals.
    intermediate_entries : int
        Paper entries of the intermediate loads paired with a value at the paper's frequency.
    intermediate_match_at_paper_freq : int
        Of these, the ones where our aspect ratio at the paper's frequency is within 0.01 of the
        paper's.
    file : str or None
        ``table2.csv`` once written.
    """

    rows: List[Table2Row]
    peaks: Dict[Any, List[PeakCheck]]
    linear_rows_match_paper: bool
    intermediate_entries: int
    intermediate_match_at_paper_freq: int
    head: List[str] = field(default_factory=lambda: list(TABLE2_COLUMNS))
    file: Optional[str] = None

    def cells(self) -> List[list]:
        return [r.cells() for r in self.rows]

    def write_csv(self, path: Path) -> str:
        """Write ``table2.csv`` (:data:`TABLE2_COLUMNS`); returns and records the file name."""
        self.file = write_csv(path, self.head, self.cells())
        return self.file


def _pair_with_paper(peaks: Sequence[PeakCheck], paper) -> List[Tuple[Optional[PeakCheck], list]]:
    """Each paper entry goes to the peak nearest in frequency; ``[None]`` for a peak without one."""
    assign: Dict[int, list] = {}
    for pp in paper:
        i = int(np.argmin([abs(pk.freq_hz - pp[1]) for pk in peaks])) if peaks else -1
        assign.setdefault(i, []).append(pp)
    items = [(pk, assign.get(i, [None])) for i, pk in enumerate(peaks)]
    if -1 in assign:
        items.append((None, assign[-1]))
    return items


def build_table2(hb_results: Sequence, ti_at: TIAt,
                 hb_at: Optional[Callable[[Any, float], float]] = None) -> Table2:
    """Table 2 from the harmonic-balance results of Figure 8.

    Parameters
    ----------
    hb_results : sequence of FRFResult
        One per normal load, with refined ``peaks``.
    ti_at : callable
        ``ti_at(normal_load, freq_hz) -> (amp_x [m], aspect_ratio [-]) or None``: the time
        integration at a peak frequency.
    hb_at : callable, optional
        ``hb_at(normal_load, freq_hz) -> aspect_ratio [-]``: harmonic balance at the paper's printed
        frequency (the paper's aspect ratios look read there, docs/table2.md).  Without it the
        last column is empty and ``linear_rows_match_paper`` is ``False``.

    Returns
    -------
    Table2
    """
    rows: List[Table2Row] = []
    peaks: Dict[Any, List[PeakCheck]] = {}
    linear_ok = True
    for r in hb_results:
        n = r.normal_load
        checks = []
        for pk in r.peaks:
            ti = ti_at(n, float(pk.freq_hz))
            checks.append(PeakCheck(pk.freq_hz, pk.amp_x, pk.aspect_ratio, pk.regime,
                                    ti[0] if ti else None, ti[1] if ti else None))
        peaks[n] = checks
        for pk, pps in _pair_with_paper(checks, PAPER_TABLE2.get(n, [])):
            for pp in pps:
                at_paper = hb_at(n, pp[1]) if (pp is not None and hb_at is not None) else None
                rows.append(Table2Row(n, pk, pp, at_paper))
                if n in (0.0, "stuck"):
                    linear_ok &= (pk is not None and pp is not None and at_paper is not None
                                  and round(pk.freq_hz, 2) == round(pp[1], 2)
                                  and round(at_paper, 2) == round(pp[0], 2))
    paired = [r for r in rows if r.paper is not None and r.hb_aspect_at_paper is not None
              and load_label(r.normal_load) not in ("0", "stuck")]
    near = sum(1 for r in paired if abs(r.hb_aspect_at_paper - r.paper[0]) <= 0.01 + 1e-12)
    return Table2(rows, peaks, bool(linear_ok), len(paired), near)


# ------------------------------------------------------------------ the script
def _ti_peak(system, load, f0: float, d: float = 0.005):
    """The TI peak near ``f0``: vertex of the parabola through TI at ``f0 - d, f0, f0 + d``."""
    fs = np.array([f0 - d, f0, f0 + d])
    rs = [time_integrate(system, load, float(f)) for f in fs]
    A = np.array([r.amp_x for r in rs])
    c = np.polyfit(fs - f0, A, 2)
    if c[0] < 0:
        fp = f0 - c[1] / (2 * c[0])
        if abs(fp - f0) <= d:
            rp = time_integrate(system, load, float(fp))
            return fp, rp
    return f0, rs[1]


def table2_rows(provider=None, validate: bool = False) -> List[dict]:
    """Table 2 by direct time integration (the ``python -m oscillator.report.table2`` rows).

    Parameters
    ----------
    provider : DFProvider or str, optional
        Describing functions of the harmonic balance (:func:`oscillator.default_provider`).
    validate : bool
        Also compare HB and TI on the whole 0.0025 Hz grid of Figure 8 (slow).

    Returns
    -------
    list of dict
        Per load: ``normal_load``, ``peaks`` (``freq_hz, amp_x, aspect_ratio, regime, ti_amp_x,
        ti_aspect_ratio, ti_peak_hz, ti_peak_amp_x, ti_peak_aspect_ratio``), ``paper``,
        ``hb_success`` (and ``max_abs_rel_dev, freq_at_max, n_over_2pct`` with ``validate``).
    """
    system = ModalSystem.yang_menq()
    f = frequency_grid()
    prov = default_provider(provider)
    hbs = [harmonic_balance(system, load, f, provider=prov) for load in FIG8_LOADS]

    def ti_at(load, freq):
        ti = time_integrate(system, load, freq)
        return ti.amp_x, ti.aspect_ratio

    table = build_table2(hbs, ti_at)
    rows = []
    for load, hb in zip(FIG8_LOADS, hbs):
        row = {"normal_load": load, "peaks": [], "paper": PAPER_TABLE2[load], "hb_success": hb.success}
        for pk in table.peaks[load]:
            fp, tp = _ti_peak(system, load, pk.freq_hz)
            row["peaks"].append({"freq_hz": pk.freq_hz, "amp_x": pk.amp_x, "aspect_ratio": pk.aspect_ratio,
                                 "regime": pk.regime, "ti_amp_x": pk.ti_amp_x,
                                 "ti_aspect_ratio": pk.ti_aspect_ratio, "ti_peak_hz": fp,
                                 "ti_peak_amp_x": tp.amp_x, "ti_peak_aspect_ratio": tp.aspect_ratio})
        if validate:
            c = compare_hb_ti(system, load, f, hb=hb, provider=prov)
            row["max_abs_rel_dev"] = c.max_abs_rel_dev
            row["freq_at_max"] = c.freq_at_max
            row["n_over_2pct"] = int(np.sum(np.abs(c.rel_dev) > HB_TI_TOLERANCE))
        rows.append(row)
    return rows


def _markdown(rows: List[dict], provider_name: str) -> str:
    out = ["| n [N] | HB peak [Hz] | HB amp_x [m] | HB b/a | TI amp_x at HB peak | TI b/a | "
           "TI peak [Hz] | paper b/a (Hz) |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        nl = r["normal_load"]
        name = "stuck (> 30)" if nl == "stuck" else f"{nl:g}"
        paper = ", ".join(f"{lam:.2f} ({fr:.2f})" for lam, fr in r["paper"])
        if not r["peaks"]:
            out.append(f"| {name} | - | - | - | - | - | - | {paper} |")
        for k, p in enumerate(r["peaks"]):
            out.append(f"| {name if k == 0 else ''} | {p['freq_hz']:.4f} | {p['amp_x']:.4f} | "
                       f"{p['aspect_ratio']:.3f} | {p['ti_amp_x']:.4f} | {p['ti_aspect_ratio']:.3f} | "
                       f"{p['ti_peak_hz']:.4f} | {paper if k == 0 else ''} |")
    if "max_abs_rel_dev" in rows[0]:
        out += ["", "| n [N] | max abs(HB/TI - 1) over 0.8-1.7 Hz | at [Hz] | grid points > 2% (of 361) |",
                "|---|---|---|---|"]
        for r in rows:
            out.append(f"| {load_label(r['normal_load'])} | {100 * r['max_abs_rel_dev']:.2f}% | "
                       f"{r['freq_at_max']:.4f} | {r['n_over_2pct']} |")
    out.append("")
    out.append(f"(describing functions: {provider_name})")
    return "\n".join(out)


def main(argv=None) -> None:
    """``python -m oscillator.report.table2``: print Table 2 as Markdown."""
    ap = argparse.ArgumentParser(description="Table 2: ours beside the paper's")
    ap.add_argument("--provider", default="auto", choices=("auto", "table", "exact"))
    ap.add_argument("--validate", action="store_true")
    a = ap.parse_args(argv)
    prov = default_provider(None if a.provider == "auto" else a.provider)
    rows = table2_rows(prov, a.validate)
    print(_markdown(rows, prov.name))


if __name__ == "__main__":
    main()
