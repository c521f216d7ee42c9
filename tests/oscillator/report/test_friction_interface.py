"""Report section "A structure with a distributed friction interface" (issue 20) on coarse models.

The arbiter is direct time integration of the same reduced model (``time_integrate_contacts``,
exact 3D law per step, until periodic): MHB with H = 7 within 0.5 % of it on the tip's peak
amplitude (the issue's tolerance), 2 % off the peak (the oscillator issue's).  Measured on the
coarse model of these tests (10 nodes on the centre line, 16 modes, P = 100 N, S = 128):
+0.31 % at the peak (98.93 Hz, 8 of 10 nodes in stick-slip), -0.06 % and 9e-6 off it.  The model
with 4 nodes (2 sections of 2) and 6 modes is too coarse for H = 7: the slip front jumps from one
section to the next, the contact forces carry strong harmonics above 7, and MHB is 1.6 % above
time integration at its peak (at 114 Hz: 2.3 % with H = 7, 0.035 % with H = 31; measured): the
section must fail there.
"""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest

from contact import FrictionInputError
from oscillator.report.friction_interface import (FRICTION_INTERFACE_TOLERANCE, HB_TI_TOLERANCE, QUICK, TITLE,
                                                  InterfaceSettings, friction_interface_study)
from oscillator.report.sections import verdict
from _support.report_stage import coarse_interface_settings, progress_reached_the_end

COARSE = coarse_interface_settings()
TOO_COARSE = InterfaceSettings(n_contacts=4, n_across=2, n_modes=6, preloads=(100.0,), samples=128, grid_points=5)


@pytest.fixture(scope="module")
def study(interface_study):  # noqa: F811
    return interface_study


def test_mhb_agrees_with_time_integration_at_the_peak(study):
    _, st, _ = study
    r = st.responses[0]
    assert r.frf.success and r.peak.success and r.periodic
    assert abs(r.peak_rel_dev) <= FRICTION_INTERFACE_TOLERANCE
    assert np.all(np.abs(r.rel_dev[1:]) <= HB_TI_TOLERANCE)
    # a real test: at the peak most nodes stick-slip, and the peak lies between the linear limits
    assert r.regimes[0].get("stick-slip", 0) >= 5 and r.slips_at_peak
    b = st.beam
    f_slip, f_stuck = (b.natural_frequencies(lim, count=1)[0] for lim in ("slipping", "stuck"))
    assert f_slip < r.peak_freq_hz < f_stuck
    assert r.peak_amp < abs(b.linear_response(f_slip, "slipping"))
    # the peak is the tip's largest amplitude on the branch (refined: not below any branch point)
    assert r.peak_amp >= np.max(r.tip) * (1 - 1e-9)
    assert st.ok and st.checks()["friction_interface_ok"] is True


def test_linear_limits_and_closed_form(study):
    _, st, _ = study
    cf, fe = st.closed_form
    assert fe == pytest.approx(cf, rel=3e-5)            # beta_1 L = 1.8751 (tests/oscillator/model)
    by = {(r[0], r[1]): r for r in st.limits}
    assert set(by) == {(lim, m) for lim in ("free", "slipping", "stuck") for m in (1, 2, 3)}
    assert all(abs(by[("free", m)][4]) < 1e-9 for m in (1, 2, 3))
    # Ritz upper bounds; truncation at 16 modes measured 0.32 % on the stuck first mode
    assert all(r[4] > -1e-9 and r[4] < 5e-3 for r in st.limits)


def test_files_section_checks(study):
    out, st, calls = study
    assert st.files == ["friction_interface_frf.csv", "friction_interface_ti.csv", "friction_interface_limits.csv",
                        "friction_interface.png"]
    for f in st.files:
        assert (out / f).is_file()
    assert (out / "friction_interface.png").read_bytes()[:4] == b"\x89PNG"
    with open(out / "friction_interface_ti.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3 and rows[0]["peak"] == "True"
    assert float(rows[0]["mhb/ti-1 [-]"]) == pytest.approx(st.responses[0].peak_rel_dev)
    sec = st.section()
    assert sec.title == TITLE and sec.id == "friction-interface" and len(sec.tables) == 2
    assert sec.figures[0].file == "friction_interface.png"
    assert set(st.checks()) == {"friction_interface_mhb_ti_peak_rel_dev", "friction_interface_mhb_ti_max_rel_dev",
                                "friction_interface_beyond_tolerance", "friction_interface_linear_limits_max_rel_err",
                                "friction_interface_ok"}
    assert "passed" in st.summary_line()
    assert progress_reached_the_end(calls)


def test_too_coarse_a_model_fails_the_section_and_the_report(tmp_path):
    st = friction_interface_study(tmp_path, settings=TOO_COARSE)
    r = st.responses[0]
    assert r.periodic and r.peak.success and r.slips_at_peak
    assert abs(r.peak_rel_dev) > FRICTION_INTERFACE_TOLERANCE        # measured +1.6 %
    assert not st.ok and set(st.beyond_tolerance) == {"100"}
    assert "FAILED" in st.summary_line()
    checks = {"not_periodic": [], "cosim_ti_beyond_tolerance": {}, "table2_linear_rows_match_paper": True,
              "mhb_ti_beyond_tolerance": {}, "hb_ti_beyond_tolerance": {}, "not_run": [], **st.checks()}
    ok, head = verdict(checks, [], 10)
    assert not ok and "the FE structure with a friction interface (MHB vs TI beyond tolerance at P = 100 N" in head


def test_a_time_integration_not_periodic_fails(study):
    """Never "passed" over something not done: a time integration that did not become periodic (or an
    MHB point that failed: NaN) fails the preload even with the deviations in tolerance."""
    _, st, _ = study
    r = st.responses[0]
    assert r.ok
    bad_ti = dataclasses.replace(r.ti[1], success=False)
    r2 = dataclasses.replace(r, ti=[r.ti[0], bad_ti, r.ti[2]])
    assert not r2.ok
    r3 = dataclasses.replace(r, rel_dev=np.array([r.rel_dev[0], np.nan, r.rel_dev[2]]))
    assert not r3.ok and np.isnan(r3.max_abs_rel_dev)
    r4 = dataclasses.replace(r, regimes=[{"stuck": 10}] + r.regimes[1:])     # nothing slips at the peak
    assert not r4.ok
    st2 = dataclasses.replace(st, responses=[r2])
    assert not st2.ok and st2.checks()["friction_interface_ok"] is False


def test_quick_is_the_coarse_model():
    assert QUICK.n_contacts < 20 and QUICK.harmonics >= 7 and len(QUICK.preloads) >= 2


@pytest.mark.parametrize("settings, match", [
    (dataclasses.replace(COARSE, preloads=()), "`settings.preloads` must be finite numbers > 0"),
    (dataclasses.replace(COARSE, preloads=(-1.0,)), "`settings.preloads` must be finite numbers > 0"),
    ("quick", "`settings` must be an InterfaceSettings"),
])
def test_bad_settings(tmp_path, settings, match):
    with pytest.raises(FrictionInputError, match=match):
        friction_interface_study(tmp_path, settings=settings)
