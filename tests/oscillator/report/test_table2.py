"""Tests of the one Table 2 builder (``oscillator/report/table2.py``) on made-up peaks.

The pairing rule (each of the paper's entries goes to the harmonic-balance peak nearest in
frequency), the linear-row check (peak frequency and aspect ratio at the paper's frequency
rounded to the paper's 2 printed decimals) and the counts quoted in the report are checked
against values worked out by hand from :data:`PAPER_TABLE2`.
"""

from __future__ import annotations

from types import SimpleNamespace as NS

import pytest

from oscillator.report.paper import PAPER_TABLE2
from oscillator.report.table2 import TABLE2_COLUMNS, Table2Row, build_table2


def peak(f, amp=0.5, ratio=0.1, regime="stick-slip"):
    return NS(freq_hz=f, amp_x=amp, aspect_ratio=ratio, regime=regime)


def frf(load, *peaks):
    return NS(normal_load=load, peaks=list(peaks))


HB = [frf(0.0, peak(0.8983, 0.79, 0.079), peak(1.1020, 0.54, 0.118)),
      frf(5.0, peak(1.2615, 0.134, 0.198), peak(1.4615, 0.141, 0.730)),
      frf(10.0),                                              # no peak found
      frf("stuck", peak(1.3481, 0.54, 0.115), peak(1.4937, 0.40, 0.156))]

#: our aspect ratio "at the paper's frequency": the paper's value, except at n = 5 (off by 0.02)
AT_PAPER = {(0.0, 0.90): 0.081, (0.0, 1.10): 0.118, (5.0, 1.39): 0.80, (10.0, 1.40): 0.34,
            (10.0, 1.44): 0.29, ("stuck", 1.35): 0.118, ("stuck", 1.49): 0.156}


def ti_at(n, f):
    return None if n == 5.0 else (1.001 * f, 0.5)


def test_rows_pairing_and_checks():
    t = build_table2(HB, ti_at, hb_at=lambda n, f: AT_PAPER[(n, f)])
    cells = t.cells()
    assert t.head == TABLE2_COLUMNS and all(len(c) == len(TABLE2_COLUMNS) for c in cells)
    assert [c[0] for c in cells] == ["0", "0", "5", "5", "10", "10", "stuck", "stuck"]
    # n = 5: one paper entry (0.78 at 1.39 Hz), nearest to the 1.4615 Hz peak; the other peak alone
    assert cells[2][1] == 1.2615 and cells[2][6] is None and cells[2][7] is None
    assert cells[3][1] == 1.4615 and cells[3][6:] == [1.39, 0.78, 0.80]
    # no time integration at n = 5
    assert cells[3][4] is None and cells[3][5] is None
    assert cells[0][4] == pytest.approx(1.001 * 0.8983) and cells[0][5] == 0.5
    # n = 10: no peak, both paper entries in rows of their own
    assert [c[1] for c in cells[4:6]] == [None, None] and [c[6] for c in cells[4:6]] == [1.40, 1.44]
    assert t.linear_rows_match_paper                   # 0.8983 -> 0.90, 0.081 -> 0.08, ...
    # intermediate entries with a value at the paper's frequency: n = 5 (one) and n = 10 (two);
    # within 0.01 of the paper's: the two at n = 10
    assert t.intermediate_entries == 3 and t.intermediate_match_at_paper_freq == 2
    assert [p.freq_hz for p in t.peaks[5.0]] == [1.2615, 1.4615] and t.peaks[10.0] == []


def test_linear_rows_must_round_to_the_paper():
    at = dict(AT_PAPER)
    at[("stuck", 1.35)] = 0.126                        # prints 0.13, the paper 0.12
    assert not build_table2(HB, ti_at, hb_at=lambda n, f: at[(n, f)]).linear_rows_match_paper
    # a linear load with a peak the paper does not have fails too
    extra = [frf(0.0, peak(0.8983), peak(1.1020), peak(1.3))] + HB[1:]
    assert not build_table2(extra, ti_at, hb_at=lambda n, f: AT_PAPER[(n, f)]).linear_rows_match_paper
    # without harmonic balance at the paper's frequency nothing can be matched
    t = build_table2(HB, ti_at)
    assert not t.linear_rows_match_paper and t.intermediate_entries == 0
    assert all(r.hb_aspect_at_paper is None for r in t.rows)


def test_write_csv(tmp_path):
    t = build_table2(HB[:1], ti_at, hb_at=lambda n, f: AT_PAPER[(n, f)])
    assert t.write_csv(tmp_path / "table2.csv") == "table2.csv" == t.file
    lines = (tmp_path / "table2.csv").read_text().splitlines()
    assert lines[0].split(",")[:2] == ["normal_load [N]", "HB peak [Hz]"]
    assert lines[1].startswith("0,0.8983,0.79,0.079,")


def test_paper_values():
    """Table 2 as printed: 9 rows, the n = 2 row with one entry, aspect ratios in (0, 1)."""
    assert list(PAPER_TABLE2) == [0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, "stuck"]
    assert len(PAPER_TABLE2[2.0]) == 1 and PAPER_TABLE2["stuck"] == [(0.12, 1.35), (0.16, 1.49)]
    assert all(0 < r < 1 and 0.8 < f < 1.6 for v in PAPER_TABLE2.values() for r, f in v)
    assert Table2Row(0.5, None, (0.14, 0.91)).cells() == ["0.5", None, None, None, None, None, 0.91,
                                                           0.14, None]
