"""``frictionfmu reproduce --quick``: the report exists, holds the expected values and renders.

The run is the real command (a subprocess, as a user types it; its Dask LocalCluster spawns
worker processes), once per session (minutes on 2 cores), started before the first test on the
core pytest leaves idle (``_support.background``).

Reference values:
* linear-limit peaks: the undamped natural frequencies of the free and the
  stuck system (``ModalSystem.natural_frequencies``; with 2 % damping the
  |X| peak lies within 0.5 % of them) and Table 2 of the paper (n = 0 and
  stuck, printed to 2 decimals);
* harmonic balance vs time integration: the oscillator issue's 2 %, except at
  n = 2 where single-term harmonic balance itself is 4.5 % off near 1.04 Hz
  (docs/table2.md; bounded here by 5 %);
* co-simulation vs time integration: the FMU issue's 0.5 % at 400 steps per
  period.
"""

from __future__ import annotations

import csv
import dataclasses
import html as _html
import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from oscillator import ModalSystem
from oscillator.report.compare import COSIM_TI_TOLERANCE, HB_TI_TOLERANCE
from oscillator.report.paper import PAPER_TABLE2
from oscillator.report.scaling import VERDICTS
from _support._chromium import dump_dom, find_chromium
from _support import background
from _support.fmu import fmus, session_build_folder  # noqa: F401 (session fixture)
from _support.report_outline import missing, report_structure, sections
from _support.report_stage import reuse_interface_study

#: single-term HB at n = 2 (docs/table2.md: 4.50 % at 1.04 Hz on the 0.0025 Hz grid)
N2_BOUND = 0.05


ROOT = Path(__file__).resolve().parents[3]


# rank 1: after the benchmarks' smoke runs, whose compiles its Dask workers then find in the
# checkout's Numba cache (run right after the native build, with that cache cold, it took 162 s
# in the background: ci24; 28-41 s as a fixture after the balance and timeint tests)
@background.job("reproduce-quick", __file__, fixture="report", rank=1)
def _reproduce_quick(ctx):
    """``frictionfmu reproduce --quick --json`` into a new folder with the session's pythonfmu
    FMUs, started before the first test (``_support.background``): ``(out, fmu_dir, process)``."""
    out = ctx.mktemp("report")
    fmu_dir = session_build_folder(ctx)
    env = dict(ctx.environ, PYTHONPATH=os.pathsep.join([str(ROOT)] + sys.path))
    argv = [sys.executable, "-m", "oscillator.cli", "reproduce", "--quick", "--out", out, "--fmu-dir", fmu_dir,
            "--json"]
    return out, fmu_dir, ctx.run(argv, env=env)


@pytest.fixture(scope="module")
def report(fmus):  # noqa: F811
    out, fmu_dir, p = background.result("reproduce-quick")
    assert fmu_dir == fmus["contact"].parent            # the session's FMUs
    assert p.returncode == 0, p.stderr[-3000:]
    lines = [ln for ln in p.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1                      # one JSON object on stdout
    return out, json.loads(lines[0]), p.stderr


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_outputs_exist(report):
    out, d, _ = report
    assert d["success"], d["message"]
    for name in ("index.html", "figure8.png", "figure5.png", "figure6.png", "figure8_hb.csv",
                 "validation.csv", "table2.csv", "comparison.csv", "comparison_summary.csv",
                 "scaling.csv", "jobs.jsonl", "summary.json"):
        assert (out / name).is_file(), name
    for f in d["files"]:
        assert (out / f).is_file(), f
    pngs = [f for f in d["files"] if f.endswith(".png")]
    assert len(pngs) >= 4
    for f in pngs:
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [s["status"] for s in d["stages"]] == ["ok"] * len(d["stages"])
    assert json.loads((out / "summary.json").read_text())["message"] == d["message"]
    # every file written atomically: no temporary file left behind
    assert not [p.name for p in out.rglob("*.part")]


def test_headline_names_the_expected_disagreement(report):
    """Issue 12: ``success: true`` while the n = 2 HB-TI row read "no", explained only further down.
    The message (one line) and the top of index.html say it."""
    out, d, _ = report
    assert d["success"] is True and "\n" not in d["message"]
    assert set(d["checks"]["hb_ti_beyond_tolerance"]) == {"2"}
    head = d["message"].split(" Report in ")[0]
    assert head.startswith("All checks passed (") and "expected disagreement: single-term harmonic balance" in head
    assert "(n = 2 N: " in head and "H = 5: " in head
    page = (out / "index.html").read_text(encoding="utf-8")
    assert f'<p class="headline status-ok" id="headline">{_html.escape(head, quote=True)}</p>' in page
    assert page.index('id="headline"') < page.index('<nav class="toc"')


def test_figure8_stability(report):
    """Issue 21: Figure 8's points carry Hill stability (``hb_stability``); Table 1 with friction
    has no folds, so every point is stable and determined (and nothing is drawn dashed)."""
    out, d, _ = report
    unstable, unknown = d["checks"]["figure8_unstable_points"], d["checks"]["figure8_stability_undetermined"]
    assert set(unstable) == set(unknown) and len(unstable) >= 5
    assert all(v == 0 for v in unstable.values()) and all(v == 0 for v in unknown.values())
    page = (out / "index.html").read_text(encoding="utf-8")
    assert "all stable (no segment dashed)" in page


def test_report_keeps_what_scripts_read(report):
    """summary.json's keys, check and stage names and files, and the CSV columns, of e02c0aa are
    all still there (``report_pins.json``; scripts read them): new ones need no update."""
    out, _, _ = report
    pins = json.loads((Path(__file__).with_name("report_pins.json")).read_text(encoding="utf-8"))
    assert missing(pins, report_structure(out)) == []


#: The sections of index.html, in order (the contents list links to each): one may not vanish.
SECTIONS = ["summary", "parameters", "runtime", "figure3", "figure4", "figure5", "figure6", "figure8", "table2",
            "comparison", "normal-load", "friction-interface", "nonlinear-modes", "scaling", "failures", "versions"]


def test_html_shows_what_summary_json_lists(report):
    """index.html has every section, every figure and every stage that summary.json lists, and the
    numbers it states are summary.json's: the deviations per load, the contact figures' checks
    (value, limit, pass), the sweep's message and the number of failed jobs."""
    from oscillator.report.contact_figures import TOLERANCES
    from oscillator.report.html import format_cell

    out, d, _ = report
    page = (out / "index.html").read_text(encoding="utf-8")
    secs = sections(page)
    assert [s for s in secs if s in SECTIONS] == SECTIONS
    for s in secs:
        assert f'<li><a href="#{s}">' in page and "<h2>" in secs[s], s
    for f in (f for f in d["files"] if f.endswith(".png")):
        assert page.count(f'data-file="{f}"') == 1, f            # embedded once
    assert 'class="missing"' not in page
    for f in (f for f in d["files"] if not f.endswith(".png") and f not in ("index.html", "jobs.jsonl")):
        assert f in page, f                       # each data file named where its figure or table is
    for s in d["stages"][:-1]:                                   # index.html is written after
        assert (f"<tr><td>{_html.escape(s['name'])}</td><td class=\"num\">{s['seconds']:.2f}</td>"
                f"<td class=\"status-ok\">{s['status']}</td></tr>") in secs["runtime"], s
    summary = _html.unescape(secs["summary"])
    for key in ("hb_ti_max_rel_dev", "cosim_ti_max_rel_dev", "mhb_ti_max_rel_dev"):
        assert d["checks"][key]
        for load, v in d["checks"][key].items():
            assert f"n = {load}: {100 * v:.3f} %" in summary, (key, load)
    assert f"{d['sweep']['message']}." in summary and f"Failed jobs: {len(d['failures'])}." in summary
    contact = [k for k in d["checks"] if k.startswith("contact_fig")]
    assert {k[len("contact_"):] for k in contact} == set(TOLERANCES)
    for k in contact:
        name, v = k[len("contact_"):], d["checks"][k]
        lim = TOLERANCES[name][0]
        row = (f'<tr><td>{name}</td><td class="num">{format_cell(v)}</td><td class="num">{format_cell(lim)}</td>'
               f"<td>{format_cell(v <= lim)}</td>")
        assert row in page, row


def test_progress_lines_with_json(report):
    """Issue 19: the first run printed nothing for 204 s.  With --json and stderr not a terminal:
    no live bar, but plain progress lines, a first one at once and per stage its start and end."""
    _, d, stderr = report
    assert "\r" not in stderr and "###" not in stderr           # no live bar off a terminal
    lines = stderr.splitlines()
    assert lines[0].startswith("reproduce: writing the report into ")
    for s in d["stages"][:-1]:                                  # index.html reports no progress
        assert f"{s['name']}: started" in lines, s["name"]
        assert any(ln.startswith(f"{s['name']}: ") and " done, " in ln for ln in lines), s["name"]


def test_linear_rows_of_table2(report):
    out, d, _ = report
    rows = _csv(out / "table2.csv")
    s = ModalSystem.yang_menq()
    for load, stuck in (("0", False), ("stuck", True)):
        rs = [r for r in rows if r["normal_load [N]"] == load]
        f_peaks = sorted(float(r["HB peak [Hz]"]) for r in rs)
        fn = np.sort(s.natural_frequencies(stuck=stuck))
        assert len(f_peaks) == 2
        np.testing.assert_allclose(f_peaks, fn, rtol=5e-3)
        paper = sorted(PAPER_TABLE2[0.0 if load == "0" else "stuck"], key=lambda t: t[1])
        for r, (ba, fp) in zip(sorted(rs, key=lambda r: float(r["HB peak [Hz]"])), paper):
            assert round(float(r["HB peak [Hz]"]), 2) == fp
            assert round(float(r["HB b/a at paper's peak frequency"]), 2) == ba
            # time integration at the peak: the linear limits are exact, to the integrator's O(h^2)
            assert float(r["TI amp_x at peak [m]"]) == pytest.approx(float(r["HB amp_x [m]"]), rel=1e-4)
    assert d["checks"]["table2_linear_rows_match_paper"] is True


def test_hb_vs_time_integration(report):
    out, d, _ = report
    rows = _csv(out / "comparison_summary.csv")
    assert len(rows) == 9
    for r in rows:
        dev = float(r["max |HB/TI-1|"])
        assert int(r["TI points"]) >= 19
        bound = N2_BOUND if r["normal_load [N]"] == "2" else HB_TI_TOLERANCE
        assert dev <= bound, r
    # where single-term HB is beyond 2 % (n = 2), multi-harmonic balance H = 5 on the same points is
    # within 0.5 % (docs/mhb.md: 0.055 % on the 0.0025 Hz grid; AFT polygon error ~3e-5)
    mhb = d["checks"]["mhb_ti_max_rel_dev"]
    assert set(mhb) == set(d["checks"]["hb_ti_beyond_tolerance"]) == {"2"}
    assert mhb["2"] <= 0.005
    # every point, recomputed from the columns
    for r in _csv(out / "comparison.csv"):
        hb, ti = float(r["hb_amp_x [m]"]), float(r["ti_amp_x [m]"])
        assert float(r["hb/ti-1 [-]"]) == pytest.approx(hb / ti - 1.0, rel=1e-9, abs=1e-15)


def test_cosim_vs_time_integration(report):
    out, d, _ = report
    n = 0
    for r in _csv(out / "comparison.csv"):
        if r["cosim_amp_x [m]"]:
            n += 1
            assert abs(float(r["cosim_amp_x [m]"]) / float(r["ti_amp_x [m]"]) - 1.0) <= COSIM_TI_TOLERANCE
    assert n == 16
    assert d["checks"]["cosim_ti_beyond_tolerance"] == {}
    assert d["checks"]["contact_beyond_tolerance"] == {}


def test_validation_table_and_journal(report):
    out, d, _ = report
    rows = _csv(out / "validation.csv")
    journal = [json.loads(x) for x in (out / "jobs.jsonl").read_text().splitlines()]
    assert len(rows) == d["sweep"]["n_jobs"] == len(journal)
    assert all(r["status"] == "ok" for r in rows)
    assert all(r["success"] == "True" for r in rows)           # every point met its periodicity test
    assert d["checks"]["not_periodic"] == []
    assert {r["kind"] for r in rows} == {"timeint", "cosim"}
    assert d["failures"] == []


def test_report_states_the_fmu_build(report):
    """``--fmu-dir`` of the session's pythonfmu build (no native/ folder): the pythonfmu pair ran,
    and summary.json, every cosim row, the parameters and the co-simulation table say so."""
    out, d, _ = report
    assert d["fmu_build"] == "pythonfmu" and d["sweep"]["fmu_build"] == "pythonfmu"
    rows = _csv(out / "validation.csv")
    assert {r["fmu_build"] for r in rows if r["kind"] == "cosim"} == {"pythonfmu"}
    assert {r["fmu_build"] for r in rows if r["kind"] == "timeint"} == {""}
    page = (out / "index.html").read_text(encoding="utf-8")
    assert "FMU build</td><td>pythonfmu" in page and "(x amplitude [m]; pythonfmu FMUs)" in page


def test_scaling_measured(report):
    out, d, _ = report
    sc = d["scaling"]
    assert sc["jobs"] >= 2 and sc["wall_1_s"] > 0 and sc["wall_2_s"] > 0
    assert sc["identical"] is True                # the numbers do not depend on the worker count
    assert sc["speedup"] == pytest.approx(sc["wall_1_s"] / sc["wall_2_s"])
    assert len(_csv(out / "scaling.csv")) == 2
    # issue 12: the speed-up (0.97 under load) came with no comment; now it never comes without
    assert len(sc["load_start"]) == 3 and sc["cpu_count"] >= 1 and sc["usable_cores"] >= 1
    assert 1.0 <= sc["best_speedup"] <= 2.0 and sc["slowdown_2"] > 0
    assert sc["comment"].startswith(f"Speed-up {sc['speedup']:.2f} of at most {sc['best_speedup']:.2f}")
    assert any(sc["comment"].endswith(v + ".") for v in VERDICTS.values())
    assert (VERDICTS["loaded"] in sc["comment"]) == sc["loaded"]
    page = (out / "index.html").read_text(encoding="utf-8")
    assert page.count(_html.escape(sc["comment"], quote=True)) == 2       # summary and its section


def test_index_html_content(report):
    out, d, _ = report
    html = (out / "index.html").read_text()
    assert "http://" not in html and "https://" not in html       # self-contained
    assert html.count("data:image/png;base64,") >= 4
    for text in ("Table 2", "Figure 8", "numba", "dask", "validation sweep", "scaling"):
        assert text.lower() in html.lower(), text


@pytest.mark.skipif(find_chromium() is None, reason="chromium is not installed")
def test_index_html_renders_in_chromium(report):
    out, d, _ = report
    dom = dump_dom(out / "index.html", timeout=120)
    import re
    loaded = re.search(r'data-images-loaded="(\d+)"', dom)
    total = re.search(r'data-images-total="(\d+)"', dom)
    assert loaded and total, dom[:500]
    assert int(total.group(1)) >= 4 and loaded.group(1) == total.group(1)
    assert "<table" in dom and "Table 2" in dom


def test_resume_does_not_recompute(report, tmp_path, fmus, monkeypatch, interface_study):  # noqa: F811
    """Resume from the finished journal: no job runs again; a removed job is recomputed (two
    co-simulations; serially, in this process, the friction-interface section reused)."""
    import importlib
    import shutil

    rep = importlib.import_module("oscillator.report.reproduce")
    reuse_interface_study(monkeypatch, rep, interface_study)
    out, d, _ = report
    dst = tmp_path / "rep"
    shutil.copytree(out, dst)
    lines = (dst / "jobs.jsonl").read_text().splitlines()
    cosims = [i for i, ln in enumerate(lines) if json.loads(ln)["kind"] == "cosim"]
    keep = [ln for i, ln in enumerate(lines) if i not in cosims[:2]]       # drop two co-simulations
    (dst / "jobs.jsonl").write_text("\n".join(keep) + "\n")
    r = rep.reproduce(dst, quick=True, fmu_dir=fmus["contact"].parent, resume=True, scaling=False,
                      scheduler="serial")
    assert r.sweep["n_computed"] == 2 and r.sweep["n_reused"] == len(keep)
    assert r.checks["hb_ti_max_rel_dev"] == d["checks"]["hb_ti_max_rel_dev"]
    assert r.checks["cosim_ti_max_rel_dev"] == d["checks"]["cosim_ti_max_rel_dev"]


def test_failed_jobs_and_a_section_not_run_are_reported(tmp_path, capfd, monkeypatch, interface_study):  # noqa: F811
    """FMUs that cannot be opened (they vanished after the check): every co-simulation job fails,
    is listed in the report, and the rest is there.  The benchmark model of "Variable normal load
    and separation" missing (issue 19: an installed package looked for it in the source tree, and
    the report said "All checks passed"): the section is not run, and that is a failure named
    first in the headline, with the stage "not run" in the run-time table.

    The library draws nothing: progress goes to the callback, ``(done, total, stage)`` per stage,
    starting with ``(0, 0, stage)``."""
    import importlib

    from oscillator.report.fmus import FMUSet
    from oscillator.sweep import SweepJob

    rep = importlib.import_module("oscillator.report.reproduce")
    # the report's jobs at 64 steps per period (a fifth of the cost; the integrator's O(h^2) error,
    # 0.1 %, is far inside the 2 % of the HB-TI check): what is checked here is the reporting
    real_jobs = rep.validation_jobs
    reuse_interface_study(monkeypatch, rep, interface_study)    # the section: test_friction_interface.py
    monkeypatch.setattr(rep, "validation_jobs", lambda quick, peaks: [
        dataclasses.replace(j, steps_per_period=64) if j.kind == "timeint" else j for j in real_jobs(quick, peaks)])
    gone = tmp_path / "no-fmus"
    monkeypatch.setattr(rep, "stage_fmus", lambda out, fmu_dir, p, fmus: FMUSet(
        str(gone / "FrictionContact2D.fmu"), str(gone / "ModalOscillator2DOF.fmu"), f"given directory {gone}"))
    monkeypatch.setattr(rep, "NORMAL_LOAD_MODEL", tmp_path / "missing" / "table1_3d.json")
    calls = []
    r = rep.reproduce(tmp_path / "r", quick=True, scheduler="serial", scaling=False,
                      extra_jobs=[SweepJob("timeint", 1.0, 1.2, k=1e6, steps_per_period=8)],
                      progress=lambda i, n, stage: calls.append((i, n, stage)))
    assert not r.success
    kinds = {f["job"].split("|")[0] for f in r.failures}
    assert kinds == {"cosim", "timeint"}
    assert any("`steps_per_period` must be >=" in f["error"] for f in r.failures)   # beyond the stability limit
    assert all("not found" in f["error"] for f in r.failures if f["job"].startswith("cosim"))
    html = (tmp_path / "r" / "index.html").read_text()
    assert "Failed jobs" in html and "not found" in html
    # the headline says it first, in one line (and the expected n = 2 disagreement after it)
    assert r.message.startswith("FAILED: 1 section not run: Variable normal load and separation "
                                "(benchmark model ") and "\n" not in r.message
    assert f"; {len(r.failures)} of " in r.message
    assert '<p class="headline status-bad" id="headline">FAILED: 1 section not run: ' in html
    assert r.checks["not_run"] == [{"section": "Variable normal load and separation",
                                    "reason": f"benchmark model {tmp_path / 'missing' / 'table1_3d.json'} not found"}]
    stage = {s["name"]: s["status"] for s in r.stages}["normal load and separation"]
    assert stage.startswith("not run: benchmark model ")
    assert f'<td class="status-bad">{stage}' in html.replace("&#x27;", "'")
    # the other jobs' results are in the report
    rows = _csv(tmp_path / "r" / "validation.csv")
    assert any(r["status"] == "ok" for r in rows)
    assert math.isfinite(r.checks["hb_ti_max_rel_dev"]["1"])
    # progress: every stage but index.html reported, in order, from (0, 0) to done == total
    names = [s["name"] for s in r.stages]
    assert names == ["contact figures", "harmonic balance", "FMUs", "validation sweep",
                     "figure 8 and tables", "multi-harmonic check", "normal load and separation",
                     "friction interface", "nonlinear modes", "index.html"]
    assert list(dict.fromkeys(c[2] for c in calls)) == names[:-1]
    for stage in names[:-1]:
        mine = [c for c in calls if c[2] == stage]
        assert mine[0] == (0, 0, stage)
        assert mine[-1][0] == mine[-1][1], (stage, mine[-1])
    err = capfd.readouterr().err
    assert "\r" not in err and "###" not in err


def test_a_section_not_run_fails_the_verdict():
    """Issue 19, unit level: ``checks["not_run"]`` non-empty is a failure, named first; the 3D
    co-simulation missing and the scaling not measured count as parts not run; a stage whose part
    did not run says "not run" (rendered as bad, as is "skipped")."""
    from types import SimpleNamespace

    from oscillator.report import html as H
    from oscillator.report.reproduce import _not_run, _Stages
    from oscillator.report.sections import verdict

    base = {"not_periodic": [], "cosim_ti_beyond_tolerance": {}, "table2_linear_rows_match_paper": True,
            "mhb_ti_beyond_tolerance": {}, "hb_ti_beyond_tolerance": {}}
    ok, head = verdict(dict(base, not_run=[]), [], 10)
    assert ok and head.startswith("All checks passed")
    ok, head = verdict(dict(base, not_run=[{"section": "S", "reason": "no model"}]), [], 10)
    assert not ok and head == "FAILED: 1 section not run: S (no model)."
    two = [{"section": "S", "reason": "a"}, {"section": "T", "reason": "b"}]
    assert verdict(dict(base, not_run=two), [], 10)[1] == "FAILED: 2 sections not run: S (a); T (b)."

    st = _Stages(None)
    st.run("normal load and separation", lambda p: None)
    st.run("scaling 1 vs 2 workers", lambda p: None)
    nls = SimpleNamespace(skipped="", cosim_skipped="the 3D FMU pair is not in X")
    scal = SimpleNamespace(measured=False, skipped="fewer than 2 successful co-simulation jobs")
    items = _not_run(st, nls, scal)
    assert [x["section"] for x in items] == ["Variable normal load and separation: co-simulation of the 3D FMUs",
                                             "Validation engine: 1 worker vs 2 workers"]
    assert [s["status"] for s in st.items] == ["not run: the 3D FMU pair is not in X",
                                               "not run: fewer than 2 successful co-simulation jobs"]
    assert _not_run(_Stages(None), SimpleNamespace(skipped="", cosim_skipped=""), None) == []   # switched off
    assert H._status_class("not run: x") == H._status_class("skipped") == "status-bad"
    assert H._status_class("ok") == "status-ok"


def test_fmu_dir_and_out_are_checked_before_any_work(tmp_path, fmus):  # noqa: F811
    """Issue 19: ``--fmu-dir /nonexistent`` ran 83 s and failed 105 of 585 jobs; ``--out
    $'x\\xff'`` computed 80 s, then died in UnicodeEncodeError.  Both are bad input, named, before
    anything is computed or written."""
    import shutil

    from contact import FrictionInputError
    from oscillator.report.fmus import check_fmu_dir
    from oscillator.report.reproduce import reproduce

    out = tmp_path / "r"
    with pytest.raises(FrictionInputError, match=r"`fmu_dir` must be an existing folder, got .*no such folder"):
        reproduce(out, fmu_dir=tmp_path / "nonexistent")
    (tmp_path / "f").write_text("")
    with pytest.raises(FrictionInputError, match=r"`fmu_dir` must be a folder, got the file"):
        reproduce(out, fmu_dir=tmp_path / "f")
    half = tmp_path / "half"
    half.mkdir()
    src = fmus["contact"].parent
    for name in ("FrictionContact2D.fmu", "ModalOscillator2DOF.fmu"):
        shutil.copy(src / name, half / name)
    with pytest.raises(FrictionInputError, match=r"`fmu_dir` must hold the FMUs .* without "
                                                 r"FrictionContact3D.fmu, ModalOscillator3D.fmu"):
        reproduce(out, fmu_dir=half)
    for name in ("FrictionContact3D.fmu", "ModalOscillator3D.fmu"):
        (half / name).write_bytes(b"not a zip")
    with pytest.raises(FrictionInputError, match=r"`fmu_dir`: .*FrictionContact3D.fmu' is not a readable FMU"):
        reproduce(out, fmu_dir=half)
    assert check_fmu_dir(src) == src                  # the session's build holds all four
    with pytest.raises(FrictionInputError, match=r"`fmus` 'native': the FMUs of `fmu_dir` .* are not native"):
        reproduce(out, fmu_dir=src, fmus="native")     # a pythonfmu build
    with pytest.raises(FrictionInputError, match=r"`out` must be a folder name that UTF-8 can encode"):
        reproduce(tmp_path / "x\udcff", fmu_dir=src)
    assert not out.exists() and not (tmp_path / "x\udcff").exists()


def test_stages_time_and_report_progress():
    """The stage runner: each stage's progress(i, n) reaches the callback with the stage name; a
    failing stage is recorded with its error and re-raised."""
    from oscillator.report.reproduce import _Stages

    calls = []
    st = _Stages(lambda i, n, stage: calls.append((i, n, stage)))
    assert st.run("stage one", lambda progress: [progress(i, 3) for i in (1, 2, 3)] and 7) == 7
    assert calls == [(0, 0, "stage one"), (1, 3, "stage one"), (2, 3, "stage one"), (3, 3, "stage one")]
    assert st.items[0]["name"] == "stage one" and st.items[0]["status"] == "ok"
    quiet = _Stages(None)
    quiet.run("stage two", lambda progress: progress(1, 1))
    with pytest.raises(ZeroDivisionError):
        quiet.run("broken", lambda progress: 1 / 0)
    assert quiet.items[-1]["status"].startswith("failed: ZeroDivisionError")
    assert [s["name"] for s in quiet.items] == ["stage two", "broken"]


def test_progress_argument():
    """``progress`` must be a callable (or None/False); anything else is rejected by name."""
    from contact import FrictionInputError
    from oscillator.report.reproduce import reproduce

    with pytest.raises(FrictionInputError, match="`progress`"):
        reproduce("unused-dir", progress=3)


def test_write_failing_during_the_run_names_out(tmp_path, monkeypatch):
    """A write that fails mid-run (a full disk) under ``out`` is a FrictionInputError naming the
    file, not a traceback (the CLI turns it into exit 2)."""
    import importlib

    from contact import FrictionInputError

    rep = importlib.import_module("oscillator.report.reproduce")

    def boom(*a, **k):
        raise OSError(28, "No space left on device", str(tmp_path / "r" / "figure3.csv"))

    monkeypatch.setattr(rep, "contact_figures", boom)
    with pytest.raises(FrictionInputError, match=r"`out` could not be written: .*figure3.csv.*No space"):
        rep.reproduce(tmp_path / "r", quick=True, scheduler="serial", scaling=False)

    def elsewhere(*a, **k):
        raise OSError(2, "No such file or directory", "/nonexistent/elsewhere")

    monkeypatch.setattr(rep, "contact_figures", elsewhere)
    with pytest.raises(FileNotFoundError):              # not under out: not relabelled
        rep.reproduce(tmp_path / "r", quick=True, scheduler="serial", scaling=False)
