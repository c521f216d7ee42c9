"""Report section "Nonlinear modes" (issue 21) on the real models in quick mode.

The check is issue 21's: the peak of a forced response lies on the backbone within 0.5 % of
frequency at its modal amplitude.  Each Table 1 mode is forced alone (its contact motion is the
straight line (1, 1) or (1, -1), which the isotropic contact does not couple): measured in quick
mode (n = 2, 5, 10 N) 0.21 % below the single-term backbone at n = 2 N, mode 1 (D = 14 %), 0.10 %
at 5 N, 0.05 % at 10 N (the peak of |X| lies slightly below the backbone, the more so the larger D).  The peaks of
Figure 8 (both modes forced) are 0.9-4 % off, since the other mode responds there with 26-85 % of
the peak's modal amplitude: drawn, not checked.
"""

from __future__ import annotations

import csv
import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from contact import FrictionInputError
from oscillator.report.nonlinear_modes import (FORCES_3D, PEAK_TOLERANCE, QUICK_LOADS, TITLE, NonlinearModesStudy,
                                               nonlinear_modes_study)
from oscillator.report.reproduce import _not_run, _Stages
from oscillator.report.sections import verdict
from _support.report_stage import progress_reached_the_end, run_stage

BASE = {"not_periodic": [], "cosim_ti_beyond_tolerance": {}, "table2_linear_rows_match_paper": True,
        "mhb_ti_beyond_tolerance": {}, "hb_ti_beyond_tolerance": {}, "not_run": []}


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return run_stage(tmp_path_factory, "nm", nonlinear_modes_study, quick=True)


def test_forced_peaks_lie_on_the_backbones(study):
    _, st, _ = study
    assert st.loads == QUICK_LOADS and st.converged
    chk = st.peak_rel_dev
    assert set(chk) == ({f"n = {n:g} N, mode {k}" for n in QUICK_LOADS for k in (1, 2)}
                        | {f"3D benchmark, F = {F:g} N, mode {k}" for F in FORCES_3D for k in (1, 2)})
    assert all(abs(v) <= PEAK_TOLERANCE for v in chk.values()), chk
    # a real test: the peaks are in the friction range (damping well above the viscous 2 %, the
    # frequency well below the stuck one), where the backbone bends
    for p in (p for p in st.peaks if p.checked and p.model == "table1"):
        m = st.backbones[(p.normal_load, p.mode)]
        assert p.backbone_damping > 0.025 and p.freq_hz < 0.995 * m.linear_freq_hz
    # mode forced alone: the other mode is not excited (no coupling on the straight lines)
    assert all(p.other_amplitude < 1e-6 * p.amplitude for p in st.peaks if p.checked and p.model == "table1")
    # located between the grid frequencies (0.0025 Hz apart), not a grid point
    assert all(p.refined for p in st.peaks if p.checked)
    # Figure 8's peaks (both modes forced) are drawn, off by more than the tolerance somewhere
    fig8 = st.figure8_peak_rel_dev
    assert fig8 and max(abs(v) for v in fig8.values()) > PEAK_TOLERANCE
    assert st.ok and st.checks()["nonlinear_modes_ok"] is True


def test_3d_backbone_opens(study):
    """The 3D benchmark's backbones open; its MHB peaks (each mode forced alone) lie on them within
    0.5 % (measured +0.29 / +0.31 % mode 1, +0.04 / +0.06 % mode 2 at F = 1 / 3 N), although the
    other mode takes part through the normal direction (13-17 % of |q_K|)."""
    _, st, _ = study
    p3 = [p for p in st.peaks if p.model == "table1_3d"]
    assert len(p3) == 2 * len(FORCES_3D) and all(p.checked and p.refined for p in p3)
    assert all(abs(p.rel_dev) <= PEAK_TOLERANCE and 0.05 < p.other_amplitude / p.amplitude < 0.5 for p in p3)
    assert [m.mode for m in st.backbones_3d] == [0, 1] and all(m.success for m in st.backbones_3d)
    for m in st.backbones_3d:
        of = np.array([p.open_fraction[0] for p in m.points])
        assert of[0] == 0.0 and m.points[0].contact_regimes == ["stuck"]
        assert 0.3 < of[-1] < 1.0 and m.points[-1].contact_regimes == ["separating"]
        assert m.freq_hz[-1] < m.freq_hz[0]                      # softening
    assert st.checks()["nonlinear_modes_3d_max_open_fraction"] == pytest.approx(
        max(p.open_fraction[0] for m in st.backbones_3d for p in m.points))


def test_files_section_progress(study):
    out, st, calls = study
    assert st.files == ["nonlinear_modes_backbones.csv", "nonlinear_modes_peaks.csv", "nonlinear_modes.png"]
    assert (out / "nonlinear_modes.png").read_bytes()[:4] == b"\x89PNG"
    with open(out / "nonlinear_modes_peaks.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(st.peaks)
    assert float(rows[0]["peak/backbone-1 [-]"]) == pytest.approx(st.peaks[0].rel_dev)
    with open(out / "nonlinear_modes_backbones.csv", newline="") as fh:
        models = {r["model"] for r in csv.DictReader(fh)}
    assert models == {"table1", "table1_3d"}
    sec = st.section()
    assert sec.title == TITLE and sec.id == "nonlinear-modes" and len(sec.tables) == 2
    assert sec.figures[0].file == "nonlinear_modes.png"
    assert "passed" in st.summary_line()
    assert progress_reached_the_end(calls)
    assert not list(out.glob("*.part"))


def test_a_peak_off_its_backbone_fails_the_check(study):
    """Forced failure: one checked peak moved 1 % off: the study, its check and the report fail,
    named; a backbone that did not converge fails it too."""
    _, st, _ = study
    bad = NonlinearModesStudy(st.loads, st.backbones, st.backbones_df, st.backbones_3d, list(st.peaks))
    i = next(j for j, p in enumerate(bad.peaks) if p.checked)
    bad.peaks[i] = dataclasses.replace(bad.peaks[i], freq_hz=bad.peaks[i].freq_hz * 1.01)
    assert not bad.ok and set(bad.beyond_tolerance) == {bad.peaks[i].label}
    ok, head = verdict(dict(BASE, **bad.checks()), [], 10)
    assert not ok and head.startswith("FAILED: the nonlinear modes") and bad.peaks[i].label in head
    assert "FAILED" in bad.summary_line()
    m = st.backbones_3d[0]
    unconverged = NonlinearModesStudy(st.loads, st.backbones, st.backbones_df,
                                      [dataclasses.replace(m, success=False)] + st.backbones_3d[1:], st.peaks)
    assert not unconverged.ok and verdict(dict(BASE, **unconverged.checks()), [], 10)[0] is False


def test_missing_model_is_a_section_not_run(tmp_path):
    missing = tmp_path / "nope" / "table1_3d.json"
    st = nonlinear_modes_study(tmp_path, quick=True, model=missing)
    assert st.skipped == f"benchmark model {missing} not found" and not st.ok and st.files == []
    assert st.checks() == {"nonlinear_modes_skipped": st.skipped}
    assert st.section().text == [f"Not run: {st.skipped}."]
    assert st.summary_line() == f"{TITLE}: not run ({st.skipped})."
    stages = _Stages(None)
    stages.run("nonlinear modes", lambda p: None)
    items = _not_run(stages, SimpleNamespace(skipped="", cosim_skipped=""), None, st)
    assert items == [{"section": TITLE, "reason": st.skipped}]
    assert stages.items[0]["status"] == f"not run: {st.skipped}"
    ok, head = verdict(dict(BASE, not_run=items), [], 10)
    assert not ok and head.startswith(f"FAILED: 1 section not run: {TITLE} (benchmark model ")


@pytest.mark.parametrize("loads", [(), (0.0,), (float("nan"),), (-1.0, 2.0)])
def test_bad_loads(tmp_path, loads):
    with pytest.raises(FrictionInputError, match=r"`loads` must be finite normal loads > 0"):
        nonlinear_modes_study(tmp_path, loads=loads)
