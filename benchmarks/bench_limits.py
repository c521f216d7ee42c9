"""Benchmark: time bounds and accuracy of the elliptical-motion solvers over every finite a (issue 13).

Prints, for major semi-axes ``a`` from ``1 + 2.2e-16`` to ``1e300`` (minor
semi-axes ``b = beta * sqrt(a)`` and ``b = lam * a`` across the regimes,
including the full-slip boundary), the worst wall time of
``describing_function``, ``steady_state`` (721 samples) and
``full_slip_boundary``, and the accuracy of the large-``a`` asymptotics
against the exact solver where it is affordable (``a = 1e3 .. 3e4``).
Target (issue): every finite ``a`` under 50 ms.  A script, not a test.

    PYTHONPATH=. python benchmarks/bench_limits.py [--json] [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

import contact
from contact import ellipse as E
from contact.table import full_slip_boundary_table

import smoke

A_VALUES = [1 + 2.0 ** -52, 1 + 1e-12, 1 + 1e-6, 1.01, 2.0, 10.0, 100.0, 1000.0, 1000.5, 1e4, 1e6, 1e10, 1e100, 1e300]


def _b_values(a: float) -> list:
    bc = float(full_slip_boundary_table(a)) if a > 1.0 + 1e-5 else 1.0 / a
    bs = [0.0, bc * (1 - 1e-6), bc, bc * (1 + 1e-6), min(a, 0.3 * math.sqrt(a)), 0.5 * a, a]
    if a - 1.0 < 1e-3:
        e = a - 1.0
        bs += [1.0 - 2 * e, 1.0 - e, 1.0, bc + 3 * e * e]
    return [b for b in bs if 0.0 <= b <= a]


def _worst(fn, args_list, repeat: int) -> tuple[float, object]:
    worst, at = 0.0, None
    for args in args_list:
        best = math.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn(*args)
            best = min(best, time.perf_counter() - t0)
        if best > worst:
            worst, at = best, args
    return worst * 1e3, at


def _accuracy(a_values) -> dict:
    out = {}
    for a in a_values:
        err = 0.0
        for beta in (0.0, 0.1, 0.3, 0.45, 0.4766, 0.5, 1.0, 3.0, 3.6, 10.0, 30.0):
            b = beta * math.sqrt(a)
            x = contact.describing_function(a, b, closed_forms=False, large_a=False)
            ref = np.array([x.fs_u, x.fc_u, x.fs_v, x.fc_v])
            d = contact.describing_function(a, b)
            err = max(err, float(np.max(np.abs(np.array([d.fs_u, d.fc_u, d.fs_v, d.fc_v]) - ref))))
        out[str(a)] = err
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true")
    p.add_argument("--quick", action="store_true", help="fewer repeats, no accuracy table")
    p.add_argument("--repeat", type=int, default=3)
    smoke.tiny(p, repeat=1)
    args = p.parse_args(argv)
    rep = 1 if args.quick else args.repeat
    # JIT warm-up / cache load of every kernel used below
    contact.describing_function(2.0, 0.5, closed_forms=False)
    contact.describing_function(2.0, 1.5, closed_forms=False)
    contact.describing_function(1e4, 10.0)
    contact.steady_state(2.0, 0.5)
    contact.steady_state(1e4, 10.0)
    contact.full_slip_boundary(2.0)
    rows = []
    for a in A_VALUES:
        pts = [(a, b) for b in _b_values(a)]
        t_df, at_df = _worst(lambda x, y: contact.describing_function(x, y, closed_forms=False), pts, rep)
        t_ss, at_ss = _worst(contact.steady_state, pts, rep)
        t_bc, _ = _worst(contact.full_slip_boundary, [(a,)], rep)
        rows.append(dict(a=a, points=len(pts), df_ms=t_df, df_at_b=at_df[1], ss_ms=t_ss, ss_at_b=at_ss[1],
                         boundary_ms=t_bc))
    acc = {} if args.quick else _accuracy([1000.5, 1500.0, 3000.0, 1e4, 3e4])
    if args.json:
        print(json.dumps({"rows": rows, "large_a_max_abs_error": acc, "LARGE_A": E.LARGE_A}))
        return 0
    print(f"worst wall time per call [ms] (best of {rep}), b across the regimes; exact solver for a <= "
          f"{E.LARGE_A:g}, large-a methods beyond")
    print(f"{'a':>22s} {'n_b':>4s} {'describing_function':>20s} {'steady_state':>13s} {'full_slip_boundary':>19s}")
    for r in rows:
        print(f"{r['a']!r:>22} {r['points']:4d} {r['df_ms']:20.2f} {r['ss_ms']:13.2f} {r['boundary_ms']:19.2f}")
    print(f"slowest of all: {max(max(r['df_ms'], r['ss_ms'], r['boundary_ms']) for r in rows):.1f} ms (target 50 ms)")
    if acc:
        print("large-a describing functions (table asymptotics) vs the exact solver, max abs error "
              "over b = beta sqrt(a), beta in 0 .. 10:")
        print("  " + ", ".join(f"a = {float(a):g}: {e:.1e}" for a, e in acc.items()) + "  (stated: 2e-5)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
