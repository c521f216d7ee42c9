"""Table 2 of the paper (aspect ratio at the resonance peaks) beside ours.

``python -m oscillator.table2 [--provider exact|table|auto] [--validate]`` prints a
Markdown table: for each normal load of Figure 8 the refined harmonic-balance
peaks (frequency, x amplitude, aspect ratio ``b/a``), the time-integration
result at those peaks (the fundamental's amplitude and aspect ratio, and the
TI peak located by a parabola through three TI points 0.005 Hz apart), and
the paper's printed values.  ``--validate`` adds the largest HB-vs-TI
deviation over the Figure 8 band on the 0.0025 Hz grid (slow: 361 time
integrations per load).
"""

from __future__ import annotations

import argparse
from typing import List

import numpy as np

from .describing import default_provider
from .harmonic_balance import FIG8_LOADS, frequency_grid, harmonic_balance
from .modal import ModalSystem
from .timeint import time_integrate
from .validation import compare_hb_ti

__all__ = ["PAPER_TABLE2", "table2_rows", "main"]

#: Table 2 of Yang & Menq (1998): normal load -> [(aspect ratio, resonance Hz), ...]
#: (n = 2: "location unclear ... the maximum over the range of the flat response";
#: the last row is "> 30", i.e. fully stuck).
PAPER_TABLE2 = {
    0.0: [(0.08, 0.90), (0.12, 1.10)],
    0.5: [(0.14, 0.91), (0.23, 1.10)],
    1.0: [(0.32, 0.93), (0.42, 1.10)],
    2.0: [(0.35, 1.26)],
    5.0: [(0.78, 1.39)],
    10.0: [(0.34, 1.40), (0.29, 1.44)],
    15.0: [(0.17, 1.38), (0.24, 1.47)],
    20.0: [(0.16, 1.37), (0.19, 1.48)],
    "stuck": [(0.12, 1.35), (0.16, 1.49)],
}


def _ti_peak(system, load, f0: float, d: float = 0.005):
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
    system = ModalSystem.yang_menq()
    f = frequency_grid()
    prov = default_provider(provider)
    rows = []
    for load in FIG8_LOADS:
        hb = harmonic_balance(system, load, f, provider=prov)
        row = {"normal_load": load, "peaks": [], "paper": PAPER_TABLE2[load], "hb_success": hb.success}
        for pk in hb.peaks:
            ti = time_integrate(system, load, pk.freq_hz)
            fp, tp = _ti_peak(system, load, pk.freq_hz)
            row["peaks"].append({"freq_hz": pk.freq_hz, "amp_x": pk.amp_x, "aspect_ratio": pk.aspect_ratio,
                                 "regime": pk.regime, "ti_amp_x": ti.amp_x,
                                 "ti_aspect_ratio": ti.aspect_ratio, "ti_peak_hz": fp,
                                 "ti_peak_amp_x": tp.amp_x, "ti_peak_aspect_ratio": tp.aspect_ratio})
        if validate:
            c = compare_hb_ti(system, load, f, hb=hb, provider=prov)
            row["max_abs_rel_dev"] = c.max_abs_rel_dev
            row["freq_at_max"] = c.freq_at_max
            row["n_over_2pct"] = int(np.sum(np.abs(c.rel_dev) > 0.02))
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
            nl = r["normal_load"]
            name = "stuck" if nl == "stuck" else f"{nl:g}"
            out.append(f"| {name} | {100 * r['max_abs_rel_dev']:.2f}% | {r['freq_at_max']:.4f} | "
                       f"{r['n_over_2pct']} |")
    out.append("")
    out.append(f"(describing functions: {provider_name})")
    return "\n".join(out)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description="Table 2: ours beside the paper's")
    ap.add_argument("--provider", default="auto", choices=("auto", "table", "exact"))
    ap.add_argument("--validate", action="store_true")
    a = ap.parse_args(argv)
    prov = default_provider(None if a.provider == "auto" else a.provider)
    rows = table2_rows(prov, a.validate)
    print(_markdown(rows, prov.name))


if __name__ == "__main__":
    main()
