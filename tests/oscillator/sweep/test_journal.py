"""oscillator.sweep.journal: the JSON-lines journal (untrusted input on resume) and the tables.

Reference values: the rows of a fresh serial sweep of cheap points (time integration at 64 steps
per period, one failing job), written and read back; a resumed sweep must return exactly these
rows whatever the journal holds, apart from the columns that differ between any two runs
(``_support.sweep.VOLATILE``: run time, process, clock).
"""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from _support.sweep import VOLATILE, failing_job
from contact import FrictionInputError
from oscillator.sweep import (COLUMNS, SweepJob, load_journal, make_grid, read_journal, run_sweep,
                              validate_row, write_table)
from oscillator.sweep import journal as journal_mod
from oscillator.sweep.mhb import MHB_COLUMNS

#: Cheap jobs (milliseconds each once compiled): stuck, free and slipping contact, and a failure.
JOBS = (make_grid(["stuck", 0.0, 1.0], [1.2], steps_per_period=64)
        + [SweepJob("timeint", 1.0, 1.25, mu=0.3, k=(20.0, 2.0, 15.0), steps_per_period=64),
           failing_job()])
STABLE = [c for c in COLUMNS if c not in VOLATILE]


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """A fresh run of JOBS: its rows and the text of its journal."""
    jr = tmp_path_factory.mktemp("fresh") / "j.jsonl"
    res = run_sweep(JOBS, scheduler="serial", journal=jr)
    assert [r["status"] for r in res.rows] == ["ok"] * 4 + ["error"]
    return res.rows, jr.read_text()


def _same(a: dict, b: dict) -> bool:
    return all(a[c] == b[c] for c in STABLE)


def test_journal_written_as_rows_arrive(tmp_path):
    jr = tmp_path / "j.jsonl"
    counts = []
    jobs = make_grid([1.0], [1.2, 1.3, 1.4], steps_per_period=64)
    run_sweep(jobs, scheduler="serial", journal=jr,
              progress=lambda i, n, row: counts.append(len(jr.read_text().splitlines())))
    assert counts == [1, 2, 3]


def test_write_table_csv_and_parquet(fresh, tmp_path):
    rows = fresh[0]
    p = write_table(rows, tmp_path / "t.csv")
    with open(p, newline="") as fh:
        back = list(csv.DictReader(fh))
    # a table of points: the columns it had before the mhb kind (none of its columns)
    assert len(back) == len(rows) and list(back[0]) == [c for c in COLUMNS if c not in MHB_COLUMNS]
    assert float(back[1]["amp_x"]) == rows[1]["amp_x"]      # repr round trip
    import pyarrow.parquet as pq
    t = pq.read_table(write_table(rows, tmp_path / "t.parquet"))
    assert t.num_rows == len(rows)
    assert t.column("amp_x").to_pylist()[1] == rows[1]["amp_x"]
    # numeric columns are numeric; the stuck limit is the infinite normal load
    assert str(t.schema.field("normal_load").type) == "double"
    assert t.column("normal_load").to_pylist()[:3] == [math.inf, 0.0, 1.0]
    for c in ("freq_hz", "mu", "k_xy", "amp_x", "hb_amp_x", "rel_dev_hb", "elapsed_s"):
        assert str(t.schema.field(c).type) == "double", c
    assert str(t.schema.field("cycles").type) == "int64" and str(t.schema.field("success").type) == "bool"
    assert str(t.schema.field("error").type) == "string" and t.column("error").to_pylist()[-1] == rows[-1]["error"]
    with pytest.raises(FrictionInputError, match="`out`"):
        write_table(rows, tmp_path / "t.xlsx")
    assert sorted(os.listdir(tmp_path)) == ["t.csv", "t.parquet"]     # no temporary file left


def test_write_table_is_atomic_on_a_full_disk(fresh, tmp_path, monkeypatch):
    """A failing write (here ENOSPC when the data is flushed to disk) leaves the old table."""
    p = tmp_path / "t.csv"
    p.write_text("old,table\n")

    def full(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    for name in ("t.csv", "t.parquet"):
        with pytest.raises(FrictionInputError, match="`out` .* cannot be written: No space left"):
            write_table(fresh[0], tmp_path / name)
    assert p.read_text() == "old,table\n" and os.listdir(tmp_path) == ["t.csv"]


def test_unwritable_places_are_bad_input(fresh, tmp_path):
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(FrictionInputError, match="`out` must be a regular file, got a directory"):
        write_table(fresh[0], tmp_path / "d.csv")
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(FrictionInputError, match="`out` .* cannot be written"):
        write_table(fresh[0], blocker / "t.csv")                      # the "folder" is a file
    with pytest.raises(FrictionInputError, match="`journal` must be a regular file, got a directory"):
        run_sweep(JOBS[:1], scheduler="serial", journal=tmp_path)
    with pytest.raises(FrictionInputError, match="`journal` must be a regular file, got a directory"):
        run_sweep(JOBS[:1], scheduler="serial", journal=tmp_path, resume=True)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)                                                    # opening it would block
    with pytest.raises(FrictionInputError, match="`journal` must be a regular file, got not a regular"):
        run_sweep(JOBS[:1], scheduler="serial", journal=fifo, resume=True)


def test_read_journal_last_row_wins_and_broken_lines_are_skipped(tmp_path):
    jr = tmp_path / "j.jsonl"
    lines = [json.dumps({"key": "a", "v": 1}).encode(), b"", b"not json",
             json.dumps({"key": "b", "v": 2}).encode(), json.dumps([1, 2]).encode(),
             b'{"key": "\xff\xfe"}',                     # invalid UTF-8
             b'{"key": [1, 2]}',                          # a key that is not a string
             b"[" * 100_000 + b"]" * 100_000,             # nested deeper than the parser recurses
             b'{"key": "z", "v": 1' + b"0" * 5000 + b"}", # an integer of 5000 digits
             b'{"key": "long", "pad": "' + b"x" * journal_mod.JOURNAL_MAX_LINE + b'"}',
             json.dumps({"key": "a", "v": 3}).encode(), b'{"key": "c", "v']
    jr.write_bytes(b"\n".join(lines))
    got = load_journal(jr)
    assert got.rows == {"a": {"key": "a", "v": 3}, "b": {"key": "b", "v": 2}}
    assert (got.n_lines, got.n_skipped) == (11, 8)
    assert read_journal(jr) == got.rows
    assert read_journal(tmp_path / "missing.jsonl") == {}


def test_journal_size_is_bounded(tmp_path, monkeypatch):
    jr = tmp_path / "j.jsonl"
    jr.write_text(json.dumps({"key": "a"}) + "\n")
    monkeypatch.setattr(journal_mod, "JOURNAL_MAX_BYTES", 10)
    with pytest.raises(FrictionInputError, match="`journal` must be at most 10 bytes"):
        load_journal(jr)


def _rows_of(text: str) -> list:
    return [json.loads(x) for x in text.splitlines()]


def test_validate_row_accepts_real_rows_and_refuses_the_rest(fresh):
    rows, text = fresh
    journal_rows = _rows_of(text)
    for job, row in zip(JOBS[:4], journal_rows[:4]):
        clean = validate_row(row, job)
        assert clean is not None and _same(clean, row) and list(clean) == list(COLUMNS)
        assert validate_row(row, JOBS[(JOBS.index(job) + 1) % 4]) is None      # another job's row
    row, job = journal_rows[2], JOBS[2]                                       # n = 1, slipping
    bad = {"amp_x": ["<b>garbage</b>", math.nan, math.inf, -1.0, True, None, [1.0], 10 ** 400],
           "cycles": [1.5, "3", -1], "success": [1, "true", None], "message": [3, "\ud800", "x" * 5000],
           "status": ["error"], "error": ["boom"], "kind": ["mhb", "cosim"], "key": [job.key + "!"],
           "freq_hz": [1.2000000000000002, "1.2"], "normal_load": [True, 2.0, "stuck"], "mu": [0.3],
           "k_xy": [1.0], "steps_per_period": [64.0, 65], "start": ["rest"], "fmu_build": ["native"],
           "hb_amp_x": ["0.1"], "elapsed_s": [-1.0]}
    for col, values in bad.items():
        for v in values:
            assert validate_row(dict(row, **{col: v}), job) is None, (col, v)
    for col in ("amp_x", "kind", "hb_regime"):
        assert validate_row({c: v for c, v in row.items() if c != col}, job) is None, col
    assert validate_row({k: v for k, v in row.items() if k != "fmu_build"}, job) is not None  # old rows
    assert validate_row(dict(row, tag="other", extra=1), job) == dict(validate_row(row, job))
    assert validate_row([row], job) is None


def test_resume_counts_only_this_sweeps_rows(fresh, tmp_path):
    """A 3-row journal, a 1-job sweep: one row reused (issue 13)."""
    jr = tmp_path / "j.jsonl"
    jr.write_text("".join(text + "\n" for text in fresh[1].splitlines()[:3]))
    r = run_sweep(JOBS[1:2], scheduler="serial", journal=jr, resume=True)
    assert (r.n_jobs, r.n_reused, r.n_computed, r.journal_invalid) == (1, 1, 0, 0)


def test_garbage_row_is_computed_again_and_never_reaches_the_table(fresh, tmp_path):
    rows, text = fresh
    lines = text.splitlines()
    poisoned = dict(json.loads(lines[2]), amp_x="<b>garbage</b>")
    jr = tmp_path / "s.csv.jsonl"
    jr.write_bytes(("\n".join(lines[:2] + [json.dumps(poisoned)]) + "\n").encode()
                   + b"\xff\xfe\n" + b'{"key": [1, 2]}\n' + b"[" * 50_000 + b"\n")
    r = run_sweep(JOBS[:3], scheduler="serial", journal=jr, resume=True)
    assert (r.n_reused, r.n_computed, r.journal_invalid, r.journal_skipped) == (2, 1, 1, 3)
    assert "3 journal line(s) skipped, 1 invalid journal row(s) computed again" in r.message
    assert all(_same(a, b) for a, b in zip(r.rows, rows))
    out = write_table(r.rows, tmp_path / "s.csv")
    assert "garbage" not in out.read_text()


# ------------------------------------------------------------------ resume from any journal
def _mutants(row: dict):
    """Rows that must be refused: one column of a real row replaced by a value of another type,
    a non-finite number, or another identity."""
    numbers = ["amp_x", "amp_y", "aspect_ratio", "a", "energy_per_cycle", "cycles"]
    wrong = st.one_of(st.text(max_size=5), st.lists(st.integers(), max_size=2),
                      st.dictionaries(st.text(max_size=2), st.integers(), max_size=1),
                      st.sampled_from([math.nan, math.inf, -math.inf, True, None]))
    return st.one_of(
        st.tuples(st.sampled_from(numbers), wrong),
        st.tuples(st.sampled_from(["message", "hb_regime", "worker", "start", "key", "status"]),
                  st.one_of(st.integers(), st.floats(allow_nan=False), st.lists(st.text(), max_size=2))),
        st.sampled_from(["freq_hz", "normal_load", "mu", "k_xx", "steps_per_period"]).flatmap(
            lambda c: st.tuples(st.just(c), st.floats(1e-3, 1e3).filter(lambda v: v != row[c]))),
        st.tuples(st.just("error"), st.text(min_size=1, max_size=5)),
        st.tuples(st.sampled_from(["amp_x", "success", "kind", "key"]), st.just(KeyError)),
    ).map(lambda cv: ({k: v for k, v in row.items() if k != cv[0]} if cv[1] is KeyError
                      else dict(row, **{cv[0]: cv[1]})))


def _json_values():
    return st.recursive(st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=8)),
                        lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                st.dictionaries(st.text(max_size=4), inner, max_size=3)),
                        max_leaves=10)


@st.composite
def _journals(draw, journal_rows):
    """A journal's lines: random bytes, random JSON, the real rows and refused mutants of them, in
    any order; and for each job whether its last row is an unchanged real successful one."""
    lines, last = [], {}
    for _ in range(draw(st.integers(0, 12))):
        kind = draw(st.sampled_from(["bytes", "json", "real", "real", "mutant"]))
        if kind == "bytes":
            lines.append(draw(st.binary(max_size=40)).replace(b"\n", b" "))
        elif kind == "json":
            v = draw(_json_values())
            if isinstance(v, dict) and draw(st.booleans()):
                v["key"] = draw(st.sampled_from([r["key"] for r in journal_rows]))
                last[v["key"]] = False
            lines.append(json.dumps(v).encode())
        else:
            row = draw(st.sampled_from(journal_rows))
            if kind == "mutant":
                row = draw(_mutants(row))
            lines.append(json.dumps(row).encode())
            if isinstance(row.get("key"), str):
                last[row["key"]] = kind == "real" and row["status"] == "ok"
    return lines, last


@settings(deadline=None, max_examples=40, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_resume_from_any_journal(fresh, data):
    """Resume never crashes; a job is reused only if its last row is a real successful one, and
    every returned row equals the fresh run's (the failed job fails the same way again)."""
    rows, text = fresh
    lines, last = data.draw(_journals(_rows_of(text)))
    with tempfile.TemporaryDirectory() as d:
        jr = Path(d) / "j.jsonl"
        jr.write_bytes(b"\n".join(lines))
        r = run_sweep(JOBS, scheduler="serial", journal=jr, resume=True)
    event(f"reused {r.n_reused}, invalid {r.journal_invalid}, skipped {min(r.journal_skipped, 3)}+")
    assert r.n_jobs == len(JOBS) and r.n_reused == sum(last.get(j.key, False) for j in JOBS)
    assert r.n_reused + r.n_computed == len(JOBS) and r.n_failed == 1
    for a, b in zip(r.rows, rows):
        assert _same(a, b), [(c, a[c], b[c]) for c in STABLE if a[c] != b[c]]


def test_csv_neutralises_formula_cells_and_keeps_numbers(fresh, tmp_path):
    """A text cell a spreadsheet would run (OWASP CSV injection: = + - @, tab, CR first) gets a
    leading ``'``; numbers, negative ones too, and text that is a plain number stay as they are."""
    texts = ["=HYPERLINK(\"http://x\")", "+1+cmd", "-2+3", "@SUM(A1)", "\tx", "\rx", "-1.5", "+2e-3", "a=b"]
    rows = []
    for t in texts:
        r = dict(fresh[0][1], tag=t, phase_x_deg=-1.5, message=t)
        rows.append(r)
    with open(write_table(rows, tmp_path / "t.csv"), newline="", encoding="utf-8") as fh:
        back = list(csv.DictReader(fh))
    want = ["'" + t for t in texts[:6]] + texts[6:]
    assert [b["tag"] for b in back] == want and [b["message"] for b in back] == want
    assert {b["phase_x_deg"] for b in back} == {"-1.5"}
    assert back[0]["key"] == rows[0]["key"]


def test_second_sweep_on_a_journal_in_use_is_refused(tmp_path):
    """Two overlapping sweeps on one journal: the second (with or without ``resume``) is refused
    with "journal in use" before it touches the file, and the first one's rows are all there."""
    jr = tmp_path / "j.jsonl"
    jobs = make_grid([1.0], [1.2, 1.3, 1.4], steps_per_period=64)
    refused = []

    def second(i, n, row):
        if i == 1:
            for resume in (False, True):
                with pytest.raises(FrictionInputError, match="journal in use") as exc:
                    run_sweep(jobs[:1], scheduler="serial", journal=jr, resume=resume)
                refused.append(str(exc.value))
            assert len(jr.read_text().splitlines()) == 1       # untouched by the refused runs

    res = run_sweep(jobs, scheduler="serial", journal=jr, progress=second)
    assert len(refused) == 2 and str(jr) in refused[0]
    assert set(read_journal(jr)) == {j.key for j in jobs} and res.success
    assert len(jr.read_text().splitlines()) == 3
    # the lock went with the first run: the next one may resume
    assert run_sweep(jobs, scheduler="serial", journal=jr, resume=True).n_reused == 3


def test_a_crashed_run_leaves_no_stale_lock(tmp_path):
    """A process holding the journal killed with SIGKILL: its lock goes with it."""
    import signal
    import subprocess
    import sys
    jr = tmp_path / "j.jsonl"
    code = ("import sys, time; from pathlib import Path; from oscillator.sweep.journal import Journal; "
            "j = Journal(Path(sys.argv[1]), append=False); print('locked', flush=True); time.sleep(120)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    p = subprocess.Popen([sys.executable, "-c", code, str(jr)], stdout=subprocess.PIPE, env=env, text=True)
    try:
        assert p.stdout.readline().strip() == "locked"
        jobs = make_grid([1.0], [1.2], steps_per_period=64)
        with pytest.raises(FrictionInputError, match="journal in use"):
            run_sweep(jobs, scheduler="serial", journal=jr)
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=60)
        p.stdout.close()
    assert run_sweep(jobs, scheduler="serial", journal=jr).n_computed == 1


def test_a_journal_with_rows_is_replaced_only_when_asked(fresh, tmp_path):
    """``overwrite=False`` (the CLI without ``--overwrite``) refuses a journal with rows and
    leaves it as it was; an empty or missing journal is fine; the default replaces it."""
    jr = tmp_path / "j.jsonl"
    jr.write_text(fresh[1])
    jobs = make_grid([1.0], [1.2], steps_per_period=64)
    with pytest.raises(FrictionInputError, match=r"already holds rows: use --resume .* --overwrite") as exc:
        run_sweep(jobs, scheduler="serial", journal=jr, overwrite=False)
    assert str(jr) in str(exc.value) and jr.read_text() == fresh[1]
    assert run_sweep(jobs, scheduler="serial", journal=jr, resume=True, overwrite=False).n_reused == 1
    empty = tmp_path / "e.jsonl"
    empty.write_text("")
    assert run_sweep(jobs, scheduler="serial", journal=empty, overwrite=False).n_computed == 1
    assert run_sweep(jobs, scheduler="serial", journal=jr).n_computed == 1
    assert list(read_journal(jr)) == [jobs[0].key]
