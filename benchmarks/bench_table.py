"""Benchmark: tabulated describing functions (``contact.table.df_table``).

Prints the evaluation rate for ``--n`` random points (default 10^6, log-uniform
``1 <= a <= 1000``, uniform ``0 <= b <= a``), values only and with the
partial derivatives, in one process and one thread; and the measured maximum
error against the exact solver (``describing_function``) on a random
validation sample, plus the errors recorded in the table.  Target (issue):
>= 5 million evaluations per second.

The rate is the best of ``--repeat`` runs (the median is shown too), and the
rate per CPU second of this process (``time.process_time``), which is what a
busy shared machine does not distort: other processes can halve the
wall-clock rate of a run.

    PYTHONPATH=. python benchmarks/bench_table.py [--n 1000000] [--validate 300] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

import contact
from contact import table

import smoke


def _rate(fn, n, repeat):
    """(best wall-clock rate, median wall-clock rate, best CPU-time rate) [1/s]."""
    ts, cs = [], []
    for _ in range(repeat):
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    ts = np.array(ts)
    return float(n / ts.min()), float(n / np.median(ts)), float(n / max(min(cs), 1e-9))


def _validation(m, seed):
    rng = np.random.default_rng(seed)
    a = 10 ** rng.uniform(0.0, 3.0, m)
    b = a * rng.uniform(0.0, 1.0, m)
    exact = np.array([contact.describing_function(x, y)[2:6] for x, y in zip(a, b)])
    err = np.abs(table.df_table(a, b) - exact).max(axis=1)
    k = int(np.argmax(err))
    return {"points": m, "max_abs": float(err[k]), "at": [float(a[k]), float(b[k])],
            "rms": float(np.sqrt(np.mean(err ** 2)))}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=10 ** 6, help="points per evaluation")
    p.add_argument("--repeat", type=int, default=20, help="timed runs (best and median reported)")
    p.add_argument("--validate", type=int, default=300, help="random points checked against the exact solver")
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--json", action="store_true")
    smoke.tiny(p, n=1000, repeat=1, validate=5)
    args = p.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    a = 10 ** rng.uniform(0.0, 3.0, args.n)
    b = a * rng.uniform(0.0, 1.0, args.n)
    t0 = time.perf_counter()
    table.df_table(2.0, 0.5, derivatives=True)  # load the table, JIT (or cache) warm-up
    t_first = time.perf_counter() - t0
    values = _rate(lambda: table.df_table(a, b), args.n, args.repeat)
    derivs = _rate(lambda: table.df_table(a, b, derivatives=True), args.n, args.repeat)
    far_a = 10 ** rng.uniform(3.0, 6.0, args.n // 10)
    far_b = far_a * rng.uniform(0.0, 1.0, far_a.size)
    far = _rate(lambda: table.df_table(far_a, far_b, derivatives=True), far_a.size, max(3, args.repeat // 4))
    res = {
        "points": args.n,
        "values_per_s": values[0], "values_per_s_median": values[1], "values_per_cpu_s": values[2],
        "with_derivatives_per_s": derivs[0], "with_derivatives_per_s_median": derivs[1],
        "with_derivatives_per_cpu_s": derivs[2],
        "far_field_a_gt_1000_with_derivatives_per_s": far[0],
        "first_call_s": t_first,
        "validation": _validation(args.validate, args.seed + 1) if args.validate > 0 else None,
        "table_errors": {k: v["max_abs"] for k, v in table.TABLE_INFO["errors"].items()},
        "table_far_errors": {k: v["max_abs"] for k, v in table.TABLE_INFO["far_errors"].items()},
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "processor": platform.processor() or platform.machine()},
    }
    if args.json:
        print(json.dumps(res))
        return 0
    print(f"df_table on {args.n} random points (1 <= a <= 1000), one thread, best (median) of {args.repeat}"
          " [per CPU second]:")
    print(f"  values only       {values[0] / 1e6:7.2f} M/s ({values[1] / 1e6:.2f}) [{values[2] / 1e6:.2f}]")
    print(f"  with derivatives  {derivs[0] / 1e6:7.2f} M/s ({derivs[1] / 1e6:.2f}) [{derivs[2] / 1e6:.2f}]")
    print(f"  a > 1000 (rigid-Coulomb continuation), with derivatives: {far[0] / 1e6:.2f} M/s")
    print(f"  first call (load + JIT or cache): {t_first:.2f} s")
    if res["validation"]:
        v = res["validation"]
        print(f"max |table - exact| on {v['points']} random points: {v['max_abs']:.2e} "
              f"at (a, b) = ({v['at'][0]:.6g}, {v['at'][1]:.6g}), rms {v['rms']:.1e}")
    print("errors recorded in the table (generator's validation sample):")
    for k, e in res["table_errors"].items():
        print(f"  {k:58s} {e:.2e}")
    for k, e in res["table_far_errors"].items():
        print(f"  a = {k:54s} {e:.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
