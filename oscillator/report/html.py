"""Self-contained HTML page of the ``frictionfmu reproduce`` report.

:func:`write_index_html` renders a report (a :class:`oscillator.report.sections.Report`, or a
dictionary in the format below; sections, figures and tables may also be the dataclasses of
:mod:`oscillator.report.sections`) into one
``index.html``: figures embedded as base64 ``data:`` URIs, inline CSS, one
tiny inline script, no external resource of any kind (a
Content-Security-Policy meta tag makes the browser refuse any that slipped
in).  CSV files named by tables are linked relatively, so the page works
from the report directory as it is, opened with ``file://``.

Report dictionary
-----------------
Every key is optional (a missing key renders as empty):

``title`` : str
``generated`` : str
    Time stamp (ISO 8601).
``command`` : str
    The command line that produced the report.
``headline`` : str
    One line under the title: the verdict, with the expected disagreements named.
``success`` : bool
    The verdict of ``headline`` (colours its box; ``None``: neutral).
``summary`` : list of str
    Bullet points at the top.
``parameters`` : dict
    ``name -> value``, rendered as a table.
``versions`` : dict
    ``package -> version string``.
``stages`` : list of dict
    ``{"name": str, "seconds": float, "status": str}``: the run-time table,
    with the total.
``sections`` : list of dict
    ``{"id": str, "title": str, "text": [paragraph, ...],
    "figures": [{"file": str, "caption": str}, ...],
    "tables": [{"caption": str, "columns": [str, ...], "rows": [[cell, ...], ...],
    "csv": str (optional, file name linked relative)}, ...]}``.  ``file`` is
    read from ``out_dir / file``.  Cells: str, int, float (``{:.6g}``), bool,
    ``None`` (an en dash).
``failures`` : list of dict
    ``{"job": str, "error": str}``; rendered in the "Failed jobs" section
    ("none" when empty).

All text is escaped with :func:`html.escape`.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import math
import numbers
import pathlib
import re
import urllib.parse
from typing import Any, Iterable, Mapping

import numpy as np

from contact import FrictionInputError

from .csvfile import write_text

__all__ = ["write_index_html", "render_html", "format_cell", "EN_DASH", "FIGURE_WIDTH_PX"]

#: Rendering of a ``None`` cell (and of missing values).
EN_DASH = "\u2013"

#: Width of the page body [CSS px] and its left/right padding [CSS px]: a figure is shown at
#: most :data:`FIGURE_WIDTH_PX` wide (``max-width: 100%``), scaled down if its PNG is wider.
PAGE_MAX_WIDTH_PX = 1150
PAGE_PADDING_PX = 32
FIGURE_WIDTH_PX = PAGE_MAX_WIDTH_PX - 2 * PAGE_PADDING_PX

_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
         ".gif": "image/gif", ".svg": "image/svg+xml", ".webp": "image/webp"}

_CSS = """
:root { --fg: #1b1f23; --muted: #586069; --line: #d0d7de; --bad: #b31d28; --ok: #22863a; }
* { box-sizing: border-box; }
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; color: var(--fg);
       max-width: @PAGE@px; margin: 0 auto; padding: 1.5em @PAD@px 4em; line-height: 1.45; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; }
p.headline { font-size: 1.1em; font-weight: 600; padding: 0.5em 0.8em; border-radius: 6px;
             border: 1px solid var(--line); background: #f6f8fa; }
p.headline.status-ok { border-color: var(--ok); }
p.headline.status-bad { border-color: var(--bad); }
h2 { font-size: 1.35em; border-bottom: 1px solid var(--line); padding-bottom: 0.2em; margin-top: 2em; }
.meta { color: var(--muted); font-size: 0.92em; }
.meta code { white-space: pre-wrap; word-break: break-all; }
nav.toc { background: #f6f8fa; border: 1px solid var(--line); border-radius: 6px;
          padding: 0.6em 1.2em; margin: 1em 0; }
nav.toc ol { margin: 0.3em 0; padding-left: 1.4em; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 0.9em; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: 0.3em 0; }
th, td { border: 1px solid var(--line); padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f6f8fa; }
td.num { text-align: right; font-variant-numeric: tabular-nums; font-family: ui-monospace, monospace;
         white-space: nowrap; }
tr.total td { font-weight: 600; border-top: 2px solid var(--fg); }
figure { margin: 1em 0 1.6em; }
figure img { max-width: 100%; height: auto; border: 1px solid var(--line); }
figcaption { color: var(--muted); font-size: 0.92em; margin-top: 0.3em; }
.missing { color: var(--bad); font-style: italic; }
.csv { font-size: 0.85em; font-weight: normal; margin-left: 0.6em; }
section.failures.has-failures { border: 2px solid var(--bad); border-radius: 6px; padding: 0 1em 1em; }
section.failures.has-failures h2 { color: var(--bad); }
section.failures pre { background: #fff5f5; border: 1px solid #f3c5c5; padding: 0.5em; overflow-x: auto;
                       white-space: pre-wrap; }
.status-ok { color: var(--ok); }
.status-bad { color: var(--bad); font-weight: 600; }
""".replace("@PAGE@", str(PAGE_MAX_WIDTH_PX)).replace("@PAD@", str(PAGE_PADDING_PX))

# Sets data-images-loaded / data-images-total on <body> after the load event
# (all embedded images decoded); read by the headless-browser test.
_SCRIPT = """
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.body.dataset.imagesLoaded = String(ok);
  document.body.dataset.imagesTotal = String(imgs.length);
});
"""

# Only inline styles/scripts and data: images may load; nothing else.
_CSP = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; "
        "script-src 'unsafe-inline'; base-uri 'none'; form-action 'none'")

_OK_STATUS = {"ok", "done", "success", "passed", "cached"}   # "not run", "skipped", "failed: ...": bad


# ----------------------------------------------------------------- helpers
def _e(text: Any) -> str:
    """Escaped text of any value (``None`` as the empty string)."""
    return html.escape("" if text is None else str(text), quote=True)


def format_cell(value: Any) -> str:
    """Text of one table cell (not escaped).

    ``None`` -> en dash; ``bool`` -> ``"yes"``/``"no"``; integers as they
    are; other real numbers (Python and numpy floats) with 6 significant
    digits, ``{:.6g}`` (``nan``, ``inf`` as such); sequences joined by
    ``", "``; anything else ``str(value)``.
    """
    if value is None:
        return EN_DASH
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return f"{float(value):.6g}"
    if isinstance(value, (list, tuple)):
        return ", ".join(format_cell(v) for v in value)
    return str(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _seq(value: Any) -> list:
    """``value`` as a list: ``None`` -> ``[]``, a str or mapping -> ``[value]``."""
    if value is None:
        return []
    if isinstance(value, (str, bytes, Mapping)):
        return [value]
    try:
        return list(value)
    except TypeError:
        return [value]


def _map(value: Any) -> Mapping:
    """``value`` as a mapping: a dataclass instance by its fields, anything else but a mapping as ``{}``."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    return value if isinstance(value, Mapping) else {}


def _anchor(raw: Any, used: set, fallback: str) -> str:
    """An HTML id from ``raw``: ``[A-Za-z0-9_-]`` only, unique within the page."""
    base = re.sub(r"[^A-Za-z0-9_-]+", "-", str(raw or "")).strip("-") or fallback
    if not base[0].isalpha():
        base = "s-" + base
    anchor, k = base, 2
    while anchor in used:
        anchor, k = f"{base}-{k}", k + 1
    used.add(anchor)
    return anchor


def _href(name: Any) -> str:
    """Relative link to a file in the report directory (percent-encoded)."""
    return _e(urllib.parse.quote(str(name), safe="/._-"))


def _table(caption: Any, columns: Iterable, rows: Iterable, csv: Any = None) -> str:
    cols = [format_cell(c) for c in _seq(columns)]
    out = ["<table>"]
    cap = _e(caption) if caption else ""
    if csv:
        cap += f' <a class="csv" href="{_href(csv)}">[{_e(csv)}]</a>'
    if cap:
        out.append(f"<caption>{cap}</caption>")
    if cols:
        out.append("<thead><tr>" + "".join(f"<th>{_e(c)}</th>" for c in cols) + "</tr></thead>")
    out.append("<tbody>")
    for row in _seq(rows):
        cells = "".join(f'<td class="num">{_e(format_cell(v))}</td>' if _is_number(v)
                        else f"<td>{_e(format_cell(v))}</td>" for v in _seq(row))
        out.append(f"<tr>{cells}</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _figure(out_dir: pathlib.Path, fig: Mapping) -> str:
    name = fig.get("file")
    caption = fig.get("caption") or ""
    cap = f"<figcaption>{_e(caption)}</figcaption>" if caption else ""
    if not name:
        return f'<figure><p class="missing">figure without a file</p>{cap}</figure>'
    path = out_dir / str(name)
    mime = _MIME.get(path.suffix.lower())
    try:
        data = path.read_bytes()
    except OSError as exc:
        return (f'<figure><p class="missing">missing figure {_e(name)}: '
                f'{_e(exc.strerror or exc)}</p>{cap}</figure>')
    if mime is None:
        return (f'<figure><p class="missing">not an image file: {_e(name)}</p>'
                f'{cap}</figure>')
    uri = f"data:{mime};base64," + base64.b64encode(data).decode("ascii")
    return (f'<figure><img src="{uri}" alt="{_e(caption or name)}" '
            f'data-file="{_e(name)}">{cap}</figure>')


def _fmt_seconds(sec: float | None) -> str:
    return EN_DASH if sec is None else f"{sec:.2f}"


def _status_class(status: Any) -> str:
    return "status-ok" if str(status).strip().lower() in _OK_STATUS else "status-bad"


def _seconds(value: Any) -> float | None:
    if _is_number(value) and math.isfinite(float(value)):
        return float(value)
    return None


def _runtime_table(stages: list) -> str:
    """The run-time table: one row per stage and the total."""
    rows, total = [], 0.0
    for s in stages:
        sec = _seconds(s.get("seconds"))
        total += sec or 0.0
        st = s.get("status")
        status = (f'<td class="{_status_class(st)}">{_e(format_cell(st))}</td>'
                  if st is not None else f"<td>{EN_DASH}</td>")
        rows.append(f"<tr><td>{_e(format_cell(s.get('name')))}</td>"
                    f'<td class="num">{_e(_fmt_seconds(sec))}</td>{status}</tr>')
    return ("<table><thead><tr><th>stage</th><th>wall time [s]</th><th>status</th></tr></thead>"
            "<tbody>" + "".join(rows)
            + f'<tr class="total"><td>total</td><td class="num">{_e(_fmt_seconds(total))}</td>'
            f"<td>{EN_DASH}</td></tr></tbody></table>")


def _section(out_dir: pathlib.Path, sec: Mapping, anchor: str, title: str) -> str:
    """One report section: heading, paragraphs, figures, tables."""
    parts = [f'<section id="{anchor}"><h2>{_e(title)}</h2>']
    parts += [f"<p>{_e(p)}</p>" for p in _seq(sec.get("text"))]
    for fig in _seq(sec.get("figures")):
        parts.append(_figure(out_dir, _map(fig)))
    for tab in _seq(sec.get("tables")):
        tab = _map(tab)
        parts.append(_table(tab.get("caption"), tab.get("columns"), tab.get("rows"), csv=tab.get("csv")))
    parts.append("</section>")
    return "\n".join(parts)


def _failures(failures: list) -> str:
    """The "Failed jobs" section ("none" when empty)."""
    if failures:
        items = "".join(f"<li><strong>{_e(f.get('job') or '(unnamed job)')}</strong>"
                        f"<pre>{_e(f.get('error'))}</pre></li>" for f in failures)
        return ('<section id="failures" class="failures has-failures">'
                f"<h2>Failed jobs ({len(failures)})</h2><ul>{items}</ul></section>")
    return '<section id="failures" class="failures"><h2>Failed jobs</h2><p>none</p></section>'


# -------------------------------------------------------------------- page
def render_html(out_dir: pathlib.Path | str, report: Mapping[str, Any]) -> str:
    """The HTML text of the report page (see the module docstring for ``report``).

    Parameters
    ----------
    out_dir : path-like
        Report directory; figure files are read from ``out_dir / file``.
    report : Report or mapping
        The report (:class:`oscillator.report.sections.Report` or the dictionary of the module
        docstring); missing keys render as empty.

    Returns
    -------
    str
        A complete, self-contained HTML5 document.
    """
    if not isinstance(report, Mapping) and not (dataclasses.is_dataclass(report)
                                                and not isinstance(report, type)):
        raise FrictionInputError("`report` must be a mapping (dict) or a Report, got "
                                 f"{type(report).__name__}")
    report = _map(report)
    out_dir = pathlib.Path(out_dir)
    title = str(report.get("title") or "frictionfmu report")
    used: set = {"summary", "parameters", "runtime", "failures", "versions", "contents", "headline"}
    toc: list[tuple[str, str]] = []
    body: list[str] = []

    # ------------------------------------------------------------ header
    head = [f"<h1>{_e(title)}</h1>", '<p class="meta">']
    if report.get("generated"):
        head.append(f"Generated {_e(report['generated'])}.")
    if report.get("command"):
        head.append(f"Command: <code>{_e(report['command'])}</code>")
    head.append("</p>")
    if report.get("headline"):
        ok = report.get("success")
        cls = "" if ok is None else (" status-ok" if ok else " status-bad")
        head.append(f'<p class="headline{cls}" id="headline">{_e(report["headline"])}</p>')

    summary = _seq(report.get("summary"))
    if summary:
        toc.append(("summary", "Summary"))
        body.append('<section id="summary"><h2>Summary</h2><ul>'
                    + "".join(f"<li>{_e(s)}</li>" for s in summary) + "</ul></section>")

    params = _map(report.get("parameters"))
    if params:
        toc.append(("parameters", "Parameters"))
        body.append('<section id="parameters"><h2>Parameters</h2>'
                    + _table(None, ["parameter", "value"], [[k, v] for k, v in params.items()])
                    + "</section>")

    stages = [_map(s) for s in _seq(report.get("stages"))]
    if stages:
        toc.append(("runtime", "Run time"))
        body.append(f'<section id="runtime"><h2>Run time</h2>{_runtime_table(stages)}</section>')

    for i, sec in enumerate(_seq(report.get("sections")), start=1):
        sec = _map(sec)
        anchor = _anchor(sec.get("id"), used, f"section-{i}")
        stitle = str(sec.get("title") or sec.get("id") or f"Section {i}")
        toc.append((anchor, stitle))
        body.append(_section(out_dir, sec, anchor, stitle))

    failures = [_map(f) for f in _seq(report.get("failures"))]
    toc.append(("failures", f"Failed jobs ({len(failures)})" if failures else "Failed jobs (none)"))
    body.append(_failures(failures))

    versions = _map(report.get("versions"))
    if versions:
        toc.append(("versions", "Versions"))
        body.append('<section id="versions"><h2>Versions</h2>'
                    + _table(None, ["package", "version"], [[k, str(v)] for k, v in versions.items()])
                    + "</section>")

    nav = ('<nav class="toc" id="contents"><strong>Contents</strong><ol>'
           + "".join(f'<li><a href="#{a}">{_e(t)}</a></li>' for a, t in toc) + "</ol></nav>")

    return "\n".join([
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_e(title)}</title>",
        f"<style>{_CSS}</style>",
        f"<script>{_SCRIPT}</script>",
        "</head>",
        "<body>",
        *head,
        nav,
        *body,
        "</body>",
        "</html>",
        "",
    ])


def write_index_html(out_dir: pathlib.Path | str, report: Mapping[str, Any]) -> pathlib.Path:
    """Write the self-contained report page ``out_dir / "index.html"``.

    Parameters
    ----------
    out_dir : path-like
        Report directory (must exist); figures are read from it and embedded.
    report : Report or mapping
        The report (:class:`oscillator.report.sections.Report`, or the dictionary of the module
        docstring; every key is optional).

    Returns
    -------
    pathlib.Path
        Path of the written ``index.html``.

    Raises
    ------
    contact.FrictionInputError
        If ``out_dir`` is not an existing directory or ``report`` not a mapping or Report.
    """
    out_dir = pathlib.Path(out_dir)
    if not out_dir.is_dir():
        raise FrictionInputError(f"`out_dir` must be an existing directory, got {str(out_dir)!r}")
    path = out_dir / "index.html"
    write_text(path, render_html(out_dir, report))  # atomic: temporary file + os.replace
    return path
