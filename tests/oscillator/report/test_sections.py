"""Tests of the report's verdict (``oscillator/report/sections.py``: :func:`verdict`).

Issue 12: ``success: true`` appeared while the n = 2 N row of HB vs TI read "no", explained only
further down.  The headline (top of ``index.html``, and ``summary.json``'s message) now names the
expected disagreement; the reference is the report's own tolerances.
"""

from __future__ import annotations

import pytest

from oscillator.report.compare import HB_TI_TOLERANCE
from oscillator.report.sections import verdict


def _checks(**kw):
    base = {"not_periodic": [], "cosim_ti_beyond_tolerance": {}, "table2_linear_rows_match_paper": True,
            "contact_beyond_tolerance": {}, "hb_ti_beyond_tolerance": {}, "mhb_ti_beyond_tolerance": {},
            "mhb_ti_max_rel_dev": {}}
    base.update(kw)
    return base


def test_all_passed():
    ok, head = verdict(_checks(), [], 204)
    assert ok and head == "All checks passed (204 validation jobs, none failed)."


def test_expected_disagreement_is_in_the_headline():
    ok, head = verdict(_checks(hb_ti_beyond_tolerance={"2": 0.0345}, mhb_ti_max_rel_dev={"2": 0.00024}),
                       [], 204)
    assert ok
    assert head.startswith("All checks passed (204 validation jobs, none failed); expected disagreement: "
                           f"single-term harmonic balance differs from time integration by more than "
                           f"{HB_TI_TOLERANCE:.0%} (n = 2 N: 3.450 %, H = 5: 0.024 %)")
    assert "multi-harmonic balance on the same points agrees" in head
    assert "\n" not in head


@pytest.mark.parametrize("kw, words", [
    ({"cosim_ti_beyond_tolerance": {"20": 0.01}}, "co-simulation beyond 0.5% of time integration at n = 20 N"),
    ({"table2_linear_rows_match_paper": False}, "Table 2's linear rows differ"),
    ({"not_periodic": [{"job": "x", "message": "m"}]}, "1 jobs not periodic"),
    ({"contact_beyond_tolerance": {"fig5_regime_flips": 1.0}}, "contact-figure checks beyond their limits: "
                                                               "fig5_regime_flips"),
    ({"hb_ti_beyond_tolerance": {"2": 0.03}, "mhb_ti_beyond_tolerance": {"2": 0.03},
      "mhb_ti_max_rel_dev": {"2": 0.03}}, "multi-harmonic balance beyond 2% of time integration at n = 2 N"),
])
def test_failures_are_named(kw, words):
    ok, head = verdict(_checks(**kw), [], 10)
    assert not ok and head.startswith("FAILED: ") and words in head


def test_failed_jobs_and_disagreement_together():
    ok, head = verdict(_checks(hb_ti_beyond_tolerance={"2": 0.04, "stuck": 0.03},
                               mhb_ti_max_rel_dev={"2": 0.001, "stuck": 0.002}),
                       [{"job": "a", "error": "e"}] * 6, 204)
    assert not ok
    assert head.startswith("FAILED: 6 of 204 validation jobs failed; expected disagreement: ")
    assert "n = 2 N: 4.000 %, H = 5: 0.100 %; n = stuck: 3.000 %, H = 5: 0.200 %" in head


def test_tables_give_deviations_in_percent_as_the_summary_does():
    """Issue 19, item 7: the HB-vs-TI table gave 0.0345 while the summary said 3.450 %.  Every
    deviation and open fraction in the report's tables is in percent (headers say [%]); the CSV
    files keep the fractions (reference: the same numbers times 100)."""
    from oscillator.report.compare import ComparisonTables, MHBCheck
    from oscillator.report.normal_load_cosim import cosim_table
    from oscillator.report.sections import _summary, comparison_section

    summary = [["2", 19, 0.0345, 1.04, False, 4, 0.0012, 1.15, True]]
    rows = [["2", 1.15, 0.21, 0.2, 0.2002, 0.05, 0.001, "fig8"], ["2", 1.2, 0.21, 0.2, None, 0.05, None, "fig8"]]
    comp = ComparisonTables(rows, summary, {"2": 0.0345}, {"2": 0.0012}, ["comparison.csv"])
    mhb = MHBCheck({"2": 0.00024}, [["2", 5, 19, 0.00024, 1.04, True]], "mhb_check.csv", 5)
    sec = comparison_section(comp, mhb, "pythonfmu")
    by_caption = {t.caption.split(" (")[0]: t for t in sec.tables}
    t = by_caption["Largest deviations per normal load"]
    assert t.columns[2] == "max |HB/TI-1| [%]" and t.rows[0][2] == pytest.approx(3.45)
    assert t.columns[6] == "max |cosim/TI-1| [%]" and t.rows[0][6] == pytest.approx(0.12)
    assert summary[0][2] == 0.0345                     # the CSV rows are not changed
    t = [x for x in sec.tables if x.csv == "mhb_check.csv"][0]
    assert t.columns[3] == "max |MHB/TI-1| [%]" and t.rows[0][3] == pytest.approx(0.024)
    t = [x for x in sec.tables if x.csv == "comparison.csv"][0]
    assert t.columns[5:7] == ["HB/TI-1 [%]", "cosim/TI-1 [%]"] and len(t.rows) == 1
    assert t.rows[0][5:7] == [pytest.approx(5.0), pytest.approx(0.1)]
    # the summary line says the same number in the same unit
    line = _summary(type("S", (), {"message": "m"})(), _checks(hb_ti_max_rel_dev={"2": 0.0345},
                    cosim_ti_max_rel_dev={"2": 0.0012}), type("T", (), {"linear_rows_match_paper": True})(),
                    None, None, [], "pythonfmu")[1]
    assert "n = 2: 3.450 %" in line
    c = cosim_table([[0.5, 1.0, 0.2, 0.20002, 1e-4, 0.46, 0.45, 20, True]])
    assert c.columns[4:7] == ["cosim/TI-1 [%]", "open (MHB) [%]", "open (cosim) [%]"]
    assert c.rows[0][4:7] == [pytest.approx(0.01), pytest.approx(46.0), pytest.approx(45.0)]
    assert "tolerance on |cosim/TI-1|: 0.5 %" in c.caption
