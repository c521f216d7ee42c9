"""Structure of a ``frictionfmu reproduce`` report directory, every number masked (test pins).

:func:`report_structure` reads ``summary.json`` (its keys, the check names, the stage names, the
files), the header of every CSV and an outline of ``index.html`` (section ids, headings,
paragraphs, list items, captions, column headers and the parameter names, each number replaced by
``#``).  ``tests/oscillator/report/report_pins.json`` holds the structure of the report before the
issue-10 refactor; run as a script to print the differences between two report directories::

    python tests/_support/report_outline.py BEFORE_DIR AFTER_DIR
"""
import csv
import html
import json
import re
from pathlib import Path

NUM = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _mask(text):
    return NUM.sub("#", " ".join(html.unescape(re.sub(r"<[^>]+>", "", text)).split()))


def html_outline(text):
    text = re.sub(r'<p class="meta">.*?</p>', "", text, flags=re.S)
    text = re.sub(r"data:image/png;base64,[^\"]+", "DATA", text)
    out = []
    sec = None
    for m in re.finditer(r'<section id="([^"]+)"|<(h1|h2|p|li|caption|th|figcaption)( [^>]*)?>(.*?)</\2>'
                         r'|<tr><td>([^<]*)</td>', text, re.S):
        if m.group(1):
            sec = m.group(1)
        elif m.group(2):
            out.append([sec, m.group(2), _mask(m.group(4))])
        elif sec == "parameters":
            out.append([sec, "td", _mask(m.group(5))])       # parameter names (not their values)
    return out


def report_structure(out):
    out = Path(out)
    d = json.loads((out / "summary.json").read_text())
    heads = {}
    for p in sorted(out.glob("*.csv")):
        with open(p, newline="", encoding="utf-8") as fh:
            heads[p.name] = next(csv.reader(fh))
    return {"summary_keys": list(d), "checks_keys": sorted(d["checks"]),
            "stages": [s["name"] for s in d["stages"]], "files": d["files"],
            "scaling_keys": sorted(d["scaling"]), "sweep_keys": sorted(d["sweep"]),
            "csv_headers": heads, "html": html_outline((out / "index.html").read_text(encoding="utf-8"))}


def diff(a: dict, b: dict) -> list:
    """Human-readable differences between two :func:`report_structure` results."""
    out = []
    for k in sorted(set(a) | set(b)):
        if a.get(k) == b.get(k):
            continue
        if k == "html":
            import difflib
            la = [" | ".join(map(str, x)) for x in a.get(k, [])]
            lb = [" | ".join(map(str, x)) for x in b.get(k, [])]
            out += [ln for ln in difflib.unified_diff(la, lb, lineterm="", n=0)]
        else:
            out.append(f"{k}: {a.get(k)!r} != {b.get(k)!r}")
    return out


if __name__ == "__main__":
    import sys

    print("\n".join(diff(report_structure(sys.argv[1]), report_structure(sys.argv[2]))) or "same structure")
