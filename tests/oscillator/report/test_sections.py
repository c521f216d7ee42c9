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
