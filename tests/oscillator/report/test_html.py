"""Tests of the self-contained report page (``oscillator/report/html.py``).

Unit tests of the builder (escaping, missing keys, number formatting, failed
jobs, CSV links, embedded images and no external references), and a real
render in headless Chromium (``tests/_support/_chromium.py``), skipped only when no
Chromium-family browser is installed.
"""

from __future__ import annotations

import base64
import html.parser
import math
import re

import numpy as np
import pytest

import contact
from oscillator.report.html import EN_DASH, format_cell, render_html, write_index_html
from oscillator.report.sections import Figure, Report, Section, Table

from _support._chromium import dump_dom, find_chromium, screenshot

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
EVIL = "<script>alert('x')</script> & \"quoted\""


# ------------------------------------------------------------------ helpers
class _Collector(html.parser.HTMLParser):
    """Tags with attributes, and the text of headings / table cells / list items."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict]] = []
        self.text: dict[str, list[str]] = {}
        self._open: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag in ("h1", "h2", "td", "th", "li", "caption", "p", "figcaption", "pre", "title"):
            self._open.append(tag)
            self.text.setdefault(tag, []).append("")

    def handle_endtag(self, tag):
        if self._open and self._open[-1] == tag:
            self._open.pop()

    def handle_data(self, data):
        if self._open:
            tag = self._open[-1]
            self.text[tag][-1] += data


def parse(text: str) -> _Collector:
    p = _Collector()
    p.feed(text)
    p.close()
    return p


def make_png(path, seed: int, size=(3.0, 2.0)) -> bytes:
    """A small matplotlib PNG (Agg canvas, no pyplot)."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=size)
    ax = fig.add_subplot(1, 1, 1)
    rng = np.random.default_rng(seed)
    ax.plot(np.cumsum(rng.standard_normal(50)), color="tab:red" if seed % 2 else "tab:blue")
    ax.set_title(f"test figure {seed}")
    fig.savefig(path, dpi=60)
    data = path.read_bytes()
    assert data.startswith(PNG_MAGIC)
    return data


def full_report(tmp_path) -> dict:
    make_png(tmp_path / "one.png", 1)
    make_png(tmp_path / "two.png", 2)
    (tmp_path / "values.csv").write_text("a [-],b [-]\n1,2\n")
    return {
        "title": "Reproduction of Yang & Menq (1998)",
        "generated": "2024-01-02T03:04:05+00:00",
        "command": "frictionfmu reproduce --quick --out report/",
        "headline": "All checks passed; expected disagreement: n = 2 N.",
        "success": True,
        "summary": ["all figures written", "2 checks passed"],
        "parameters": {"quick": True, "amax": 4.0, "n": 41, "loads": [0.0, 2.0, 5.0]},
        "versions": {"numpy": "2.4.0", "frictionfmu": "0.1.0"},
        "stages": [{"name": "contact figures", "seconds": 6.25, "status": "ok"},
                   {"name": "Figure 8 sweep", "seconds": 12.5, "status": "failed"}],
        "sections": [
            {"id": "figure5", "title": "Figure 5 - stick-slip diagram",
             "text": ["First paragraph.", "Second paragraph."],
             "figures": [{"file": "one.png", "caption": "First figure"},
                         {"file": "two.png", "caption": "Second figure"}],
             "tables": [{"caption": "Boundary values", "columns": ["a [-]", "b_crit [-]", "ok"],
                         "rows": [[2.0, 0.8104318726108083, True], [4, None, False]],
                         "csv": "values.csv"}]},
        ],
        "failures": [],
    }


# -------------------------------------------------------------- formatting
@pytest.mark.parametrize("value, text", [
    (0.8104318726108083, "0.810432"),   # {:.6g}: 6 significant digits
    (1.0, "1"),
    (123456789.0, "1.23457e+08"),
    (-4.2e-6, "-4.2e-06"),
    (np.float64(math.pi), "3.14159"),
    (np.float32(0.1), "0.1"),
    (float("nan"), "nan"),
    (float("inf"), "inf"),
    (12345678, "12345678"),             # integers in full
    (np.int64(-3), "-3"),
    (True, "yes"),
    (np.bool_(False), "no"),
    (None, EN_DASH),
    ("text", "text"),
    ([1, 2.5, None], f"1, 2.5, {EN_DASH}"),
])
def test_format_cell(value, text):
    assert format_cell(value) == text


def test_floats_in_rendered_table(tmp_path):
    report = {"sections": [{"id": "s", "title": "S", "tables": [
        {"caption": "c", "columns": ["x"], "rows": [[0.8104318726108083], [None], [7]]}]}]}
    tds = parse(render_html(tmp_path, report)).text["td"]
    assert tds == ["0.810432", EN_DASH, "7"]


# ---------------------------------------------------------------- escaping
def test_all_text_is_escaped(tmp_path):
    make_png(tmp_path / "f.png", 3)
    report = {
        "title": EVIL, "generated": EVIL, "command": EVIL, "headline": EVIL, "summary": [EVIL],
        "parameters": {EVIL: EVIL}, "versions": {EVIL: EVIL},
        "stages": [{"name": EVIL, "seconds": 1.0, "status": EVIL}],
        "sections": [{"id": EVIL, "title": EVIL, "text": [EVIL],
                      "figures": [{"file": "f.png", "caption": EVIL}],
                      "tables": [{"caption": EVIL, "columns": [EVIL], "rows": [[EVIL]],
                                  "csv": "a b&<c>.csv"}]}],
        "failures": [{"job": EVIL, "error": EVIL}],
    }
    text = render_html(tmp_path, report)
    assert "<script>alert" not in text
    assert "alert('x')</script>" not in text
    assert text.count("<script>") == 1  # only the builder's own inline script
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt; &amp; &quot;quoted&quot;" in text
    doc = parse(text)
    # the parsed text gives back the original strings
    assert doc.text["title"] == [EVIL]
    assert EVIL in doc.text["h1"] and EVIL in doc.text["h2"]
    assert EVIL in doc.text["td"] and EVIL in doc.text["th"]
    assert EVIL in doc.text["pre"]
    # ids are sanitized ([A-Za-z0-9_-]) and the TOC links to them
    ids = {a["id"] for _, a in doc.tags if "id" in a}
    assert all(re.fullmatch(r"[A-Za-z][A-Za-z0-9_-]*", i) for i in ids)
    links = [a["href"] for t, a in doc.tags if t == "a"]
    assert all(h[1:] in ids for h in links if h.startswith("#"))
    # the CSV link is percent-encoded and relative
    assert "a%20b%26%3Cc%3E.csv" in links


# -------------------------------------------------------------- missing keys
@pytest.mark.parametrize("report", [
    {},
    {"title": None, "summary": None, "parameters": None, "stages": None, "sections": None,
     "failures": None, "versions": None},
    {"sections": [{}]},
    {"sections": [{"id": "x", "figures": [{}], "tables": [{}]}]},
    {"sections": [{"id": "x", "text": "a single paragraph, not a list",
                   "tables": [{"columns": ["a"], "rows": [[1.5]]}]}]},
    {"stages": [{"name": "no seconds"}, {"seconds": 2.0}, {}]},
    {"failures": [{}]},
])
def test_missing_optional_keys(tmp_path, report):
    path = write_index_html(tmp_path, report)
    assert path == tmp_path / "index.html"
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    assert "Failed jobs" in text
    assert 'id="failures"' in text


def test_missing_figure_file_is_reported_not_fatal(tmp_path):
    report = {"sections": [{"id": "s", "title": "S",
                            "figures": [{"file": "absent.png", "caption": "gone"}]}]}
    text = render_html(tmp_path, report)
    assert "missing figure absent.png" in text
    assert "<img" not in text


def test_invalid_arguments(tmp_path):
    with pytest.raises(contact.FrictionInputError, match="`out_dir`"):
        write_index_html(tmp_path / "does-not-exist", {})
    with pytest.raises(contact.FrictionInputError, match="`report`"):
        write_index_html(tmp_path, ["not", "a", "dict"])


# ------------------------------------------------------------- the sections
def test_failures_section(tmp_path):
    empty = parse(render_html(tmp_path, {"failures": []}))
    assert "Failed jobs" in empty.text["h2"]
    assert "none" in empty.text["p"]
    assert "Failed jobs (none)" in empty.text["li"]  # table of contents

    fails = [{"job": "frf N=5", "error": "Traceback ...\nRuntimeError: no convergence"},
             {"job": "timeint N=2", "error": "timeout"}]
    text = render_html(tmp_path, {"failures": fails})
    doc = parse(text)
    assert "Failed jobs (2)" in doc.text["h2"]
    assert 'class="failures has-failures"' in text
    assert doc.text["pre"] == [f["error"] for f in fails]
    assert "none" not in doc.text.get("p", [])


def test_tables_toc_stages_and_csv_links(tmp_path):
    report = full_report(tmp_path)
    text = render_html(tmp_path, report)
    doc = parse(text)
    assert doc.text["h1"] == [report["title"]]
    h2 = doc.text["h2"]
    for title in ("Summary", "Parameters", "Run time", "Figure 5 - stick-slip diagram",
                  "Failed jobs", "Versions"):
        assert title in h2
    # table of contents: one link per h2, each to an existing id
    ids = {a["id"] for _, a in doc.tags if "id" in a}
    toc = [a["href"] for t, a in doc.tags if t == "a" and a.get("href", "").startswith("#")]
    assert len(toc) == len(h2) and all(h[1:] in ids for h in toc)
    assert "#figure5" in toc
    # the section table: columns, formatted cells, the CSV linked relatively
    tds = doc.text["td"]
    for cell in ("0.810432", "2", "yes", "4", EN_DASH, "no"):
        assert cell in tds
    assert ("a", {"class": "csv", "href": "values.csv"}) in doc.tags
    # run-time table with its total, 6.25 + 12.5
    assert "18.75" in tds and "total" in tds
    # parameters and versions
    assert "0, 2, 5" in tds and "2.4.0" in tds
    assert report["command"] in text


def test_images_embedded_no_external_references(tmp_path):
    report = full_report(tmp_path)
    text = write_index_html(tmp_path, report).read_text(encoding="utf-8")
    doc = parse(text)
    imgs = [a for t, a in doc.tags if t == "img"]
    assert len(imgs) == 2
    for a, name in zip(imgs, ("one.png", "two.png")):
        src = a["src"]
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]) == (tmp_path / name).read_bytes()
    # nothing is loaded from anywhere: no http(s) URLs, no src/href to files
    # other than the relative CSV link, no <link>, no CSS url(), no @import
    assert not re.search(r"https?://", text)
    assert not re.search(r"""src\s*=\s*(?!["']?data:)""", text)
    hrefs = [a["href"] for t, a in doc.tags if "href" in a]
    assert all(h.startswith("#") or h == "values.csv" for h in hrefs)
    assert not any(t in ("link", "iframe", "object", "embed") for t, _ in doc.tags)
    assert "url(" not in text and "@import" not in text
    # the Content-Security-Policy forbids any other source
    csp = [a["content"] for t, a in doc.tags
           if t == "meta" and a.get("http-equiv") == "Content-Security-Policy"]
    assert csp and "default-src 'none'" in csp[0] and "img-src data:" in csp[0]


def test_dataclasses_render_as_their_dictionary(tmp_path):
    """A Report of Section/Figure/Table dataclasses renders exactly as the equivalent dictionary,
    also with dataclass sections inside a plain dictionary."""
    d = full_report(tmp_path)
    secs = [Section(s["id"], s["title"], list(s["text"]), [Figure(**f) for f in s["figures"]],
                    [Table(**t) for t in s["tables"]]) for s in d["sections"]]
    rep = Report(**{**d, "sections": secs})
    assert rep.to_dict() == d
    text = render_html(tmp_path, d)
    assert render_html(tmp_path, rep) == text
    assert render_html(tmp_path, {**d, "sections": secs}) == text


def test_section_ids_unique(tmp_path):
    report = {"sections": [{"id": "fig", "title": "A"}, {"id": "fig", "title": "B"},
                           {"id": "summary", "title": "C"}]}
    doc = parse(render_html(tmp_path, report))
    ids = [a["id"] for _, a in doc.tags if "id" in a]
    assert len(ids) == len(set(ids))


# ------------------------------------------------------ real browser render
@pytest.mark.skipif(find_chromium() is None,
                    reason="no Chromium-family browser (chromium, google-chrome, headless_shell) "
                           "on PATH or at /usr/bin/chromium")
def test_headless_chromium_render(tmp_path):
    report = full_report(tmp_path)
    page = write_index_html(tmp_path, report)

    dom = dump_dom(page, timeout=90)
    doc = parse(dom)
    body = [a for t, a in doc.tags if t == "body"]
    assert len(body) == 1
    # set by the page's load handler: both embedded images decoded
    assert body[0].get("data-images-total") == "2", body[0]
    assert body[0].get("data-images-loaded") == "2", body[0]
    assert doc.text["h1"] == [report["title"]]
    assert "Figure 5 - stick-slip diagram" in doc.text["h2"]
    assert "Boundary values" in " ".join(doc.text["caption"])
    assert {"0.810432", "yes", EN_DASH}.issubset(doc.text["td"])
    assert sum(t == "table" for t, _ in doc.tags) >= 4  # parameters, run time, section, versions

    png = screenshot(page, tmp_path / "shot.png", width=1200, height=2000, timeout=90)
    assert png.read_bytes().startswith(PNG_MAGIC)
    import matplotlib.image
    img = matplotlib.image.imread(png)
    assert img.shape[:2] == (2000, 1200)
    gray = img[..., :3].mean(axis=-1)
    # not blank: text, table rules and the two plots give real contrast
    assert gray.std() > 0.05, gray.std()
    assert (gray < 0.5).mean() > 0.002  # dark pixels (text, lines) present


def test_headline_under_the_title(tmp_path):
    """The verdict line sits right under the title, before the contents, coloured by ``success``."""
    for success, cls in ((True, "headline status-ok"), (False, "headline status-bad"), (None, "headline")):
        text = render_html(tmp_path, {"title": "T", "headline": "All checks passed; expected: n = 2 N.",
                                      "success": success, "summary": ["s"]})
        i_h1, i_head, i_nav = (text.index("<h1>"), text.index('id="headline"'),
                               text.index('<nav class="toc"'))
        assert i_h1 < i_head < i_nav
        assert f'<p class="{cls}" id="headline">All checks passed; expected: n = 2 N.</p>' in text
    assert 'id="headline"' not in render_html(tmp_path, {"title": "T"})


def test_index_html_is_written_atomically(tmp_path, monkeypatch):
    """A failing write (here: the disk full at the flush) keeps the old index.html whole and
    leaves no temporary file."""
    import os as _os

    write_index_html(tmp_path, {"title": "old"})
    old = (tmp_path / "index.html").read_text(encoding="utf-8")

    def full(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_os, "fsync", full)
    with pytest.raises(OSError, match="No space"):
        write_index_html(tmp_path, {"title": "new"})
    assert (tmp_path / "index.html").read_text(encoding="utf-8") == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["index.html"]
