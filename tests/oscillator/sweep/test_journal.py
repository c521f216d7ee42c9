"""oscillator.sweep.journal: the JSON-lines journal and the CSV/Parquet tables.

Reference values: the rows of a serial sweep of cheap points (time integration,
one failing job), written and read back.
"""

from __future__ import annotations

import csv
import json

import pytest

from contact import FrictionInputError
from oscillator.sweep import COLUMNS, SweepJob, make_grid, read_journal, run_sweep, write_table


@pytest.fixture(scope="module")
def rows():
    jobs = make_grid([1.0, "stuck"], [1.2]) + [SweepJob("timeint", 2.0, 1.2, mu=-1.0)]
    return run_sweep(jobs, scheduler="serial").rows


def test_journal_written_as_rows_arrive(tmp_path):
    jr = tmp_path / "j.jsonl"
    counts = []
    jobs = make_grid([1.0], [1.2, 1.3, 1.4])
    run_sweep(jobs, scheduler="serial", journal=jr,
              progress=lambda i, n, row: counts.append(len(jr.read_text().splitlines())))
    assert counts == [1, 2, 3]


def test_write_table_csv_and_parquet(rows, tmp_path):
    p = write_table(rows, tmp_path / "t.csv")
    with open(p, newline="") as fh:
        back = list(csv.DictReader(fh))
    assert len(back) == len(rows) and list(back[0]) == list(COLUMNS)
    assert float(back[0]["amp_x"]) == rows[0]["amp_x"]      # repr round trip
    import pyarrow.parquet as pq
    t = pq.read_table(write_table(rows, tmp_path / "t.parquet"))
    assert t.num_rows == len(rows)
    assert t.column("amp_x").to_pylist()[0] == rows[0]["amp_x"]
    assert "stuck" in t.column("normal_load").to_pylist()
    with pytest.raises(FrictionInputError, match="`out`"):
        write_table(rows, tmp_path / "t.xlsx")


def test_read_journal_last_row_wins_and_broken_lines_are_skipped(tmp_path):
    jr = tmp_path / "j.jsonl"
    jr.write_text("\n".join([json.dumps({"key": "a", "v": 1}), "", "not json",
                              json.dumps({"key": "b", "v": 2}), json.dumps([1, 2]),
                              json.dumps({"key": "a", "v": 3}), '{"key": "c", "v']))
    assert read_journal(jr) == {"a": {"key": "a", "v": 3}, "b": {"key": "b", "v": 2}}
    assert read_journal(tmp_path / "missing.jsonl") == {}
