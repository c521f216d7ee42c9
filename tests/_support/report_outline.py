"""What a ``frictionfmu reproduce`` report directory offers to scripts, and its HTML by section.

:func:`report_structure` reads ``summary.json`` (its keys, the check names, the stage names, the
files, the keys of ``scaling`` and ``sweep``) and the header of every CSV: what a user's script
reads.  ``tests/oscillator/report/report_pins.json`` holds it at e02c0aa; :func:`missing` lists
what of it is gone (a new key, file or column needs no update).  :func:`sections` splits
``index.html`` into its sections.  Run as a script to print what a report directory lacks::

    python tests/_support/report_outline.py REPORT_DIR
"""
import csv
import json
import re
from pathlib import Path

PINS = Path(__file__).resolve().parents[1] / "oscillator" / "report" / "report_pins.json"


def report_structure(out):
    out = Path(out)
    d = json.loads((out / "summary.json").read_text())
    heads = {}
    for p in sorted(out.glob("*.csv")):
        with open(p, newline="", encoding="utf-8") as fh:
            heads[p.name] = next(csv.reader(fh))
    return {"summary_keys": list(d), "checks_keys": sorted(d["checks"]),
            "stages": [s["name"] for s in d["stages"]], "files": d["files"],
            "scaling_keys": sorted(d["scaling"]), "sweep_keys": sorted(d["sweep"]), "csv_headers": heads}


def missing(pin: dict, got: dict) -> list:
    """What of ``pin`` (a :func:`report_structure`) is not in ``got``: keys, names, files, columns."""
    out = []
    for k, v in pin.items():
        if isinstance(v, dict):
            out += [f"{k}: {name} ({'file' if name not in got[k] else 'columns'} "
                    f"{sorted(set(cols) - set(got[k].get(name, [])))})"
                    for name, cols in v.items() if not set(cols) <= set(got[k].get(name, ()))]
        else:
            out += [f"{k}: {x}" for x in v if x not in got[k]]
    return out


def sections(page: str) -> dict:
    """``{section id: its HTML}`` of an ``index.html``, in page order."""
    parts = re.split(r'(?=<section id=")', page)
    return {re.match(r'<section id="([^"]+)"', p).group(1): p for p in parts if p.startswith("<section id=")}


if __name__ == "__main__":
    import sys

    print("\n".join(missing(json.loads(PINS.read_text()), report_structure(sys.argv[1]))) or "nothing missing")
