#!/usr/bin/env python3
"""Cost of resuming from a large journal: reading, parsing and validating every row (issue 13).

Writes a journal of ``N`` rows (one real time-integration row, copied with ``N`` different
frequencies, plus one line in ten that is broken: invalid UTF-8, deep nesting, a row with
``"amp_x": "<b>garbage</b>"``), then times :func:`oscillator.sweep.load_journal` and
:func:`oscillator.sweep.validate_row` of every row against its job, best of ``--repeat``.
Also prints the file size per row, which with :data:`oscillator.sweep.journal.JOURNAL_MAX_BYTES`
gives the largest journal a resume reads.  ``--mhb-freqs F``: the rows are frequency responses
(``kind="mhb"``, Table 1 at H = 3, S = 64, F frequencies, one real row copied with ``N`` different
normal loads) instead.  A script, not a test.

    PYTHONPATH=. python benchmarks/bench_journal.py [--rows 100000] [--repeat 3] [--mhb-freqs 0] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from oscillator.sweep import MHBJob, SweepJob, load_journal, pack_model, run_job, validate_row  # noqa: E402
from oscillator.sweep.journal import JOURNAL_MAX_BYTES  # noqa: E402

import smoke  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--mhb-freqs", type=int, default=0,
                    help="rows of kind mhb with this many FRF frequencies (default 0: time-integration rows)")
    ap.add_argument("--json", action="store_true")
    smoke.tiny(ap, rows=50, repeat=1)
    args = ap.parse_args()

    if args.mhb_freqs > 0:
        freqs, src = tuple(1.0 + 0.4 * i / args.mhb_freqs for i in range(args.mhb_freqs)), pack_model(None)
        base = run_job(MHBJob(src, freqs, normal_load=1.0, harmonics=3, samples=64))
        jobs = [MHBJob(src, freqs, normal_load=1.0 + i * 1e-6, harmonics=3, samples=64) for i in range(args.rows)]
        vary = "normal_load"
    else:
        base = run_job(SweepJob("timeint", 1.0, 1.2, steps_per_period=64))
        jobs = [SweepJob("timeint", 1.0, 1.0 + i * 1e-6, steps_per_period=64) for i in range(args.rows)]
        vary = "freq_hz"
    assert base["status"] == "ok", base["error"]
    broken = [b"\xff\xfe{", b"[" * 20_000, None]
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "j.jsonl"
        with open(path, "wb") as fh:
            for i, j in enumerate(jobs):
                row = dict(base, key=j.key, **{vary: getattr(j, vary)})
                fh.write(json.dumps(row).encode() + b"\n")
                if i % 10 == 0:
                    bad = broken[(i // 10) % 3]
                    fh.write((bad if bad is not None else json.dumps(dict(row, amp_x="<b>garbage</b>")).encode())
                             + b"\n")
        size = path.stat().st_size
        best_read = best_valid = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            got = load_journal(path)
            t1 = time.perf_counter()
            ok = sum(validate_row(got.rows.get(j.key), j) is not None for j in jobs)
            t2 = time.perf_counter()
            best_read, best_valid = min(best_read, t1 - t0), min(best_valid, t2 - t1)
    out = {"rows": args.rows, "lines": got.n_lines, "skipped": got.n_skipped, "valid": ok,
           "bytes": size, "bytes_per_row": size / got.n_lines,
           "max_rows_in_limit": int(JOURNAL_MAX_BYTES / (size / got.n_lines)),
           "read_s": best_read, "validate_s": best_valid,
           "us_per_row": 1e6 * (best_read + best_valid) / args.rows}
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:>18}: {v:.4g}" if isinstance(v, float) else f"{k:>18}: {v}")


if __name__ == "__main__":
    main()
