"""Benchmark: exact describing functions and the stick-slip boundary.

Prints the cost of ``contact.describing_function(a, b, method="exact")`` on
random points of 0 <= b <= a (general path, no closed forms), by region, and
of ``contact.full_slip_boundary(a)``.  Target (issue): <= 0.5 ms per (a, b)
typical, including near a = 1.

    PYTHONPATH=. python benchmarks/bench_ellipse.py [--n 400] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import contact

import smoke


def _time_points(points):
    out = []
    for a, b in points:
        t0 = time.perf_counter()
        contact.describing_function(a, b, closed_forms=False)
        out.append(time.perf_counter() - t0)
    return np.array(out) * 1e3


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=400, help="points per region")
    p.add_argument("--json", action="store_true")
    smoke.tiny(p, n=10)
    args = p.parse_args(argv)
    rng = np.random.default_rng(1)
    contact.describing_function(2.0, 0.5, closed_forms=False)  # JIT warm-up
    contact.describing_function(2.0, 1.5, closed_forms=False)
    contact.full_slip_boundary(2.0)
    regions = {
        "typical 1 < a <= 10": [(a, a * lam) for a, lam in zip(rng.uniform(1.0, 10.0, args.n), rng.uniform(0, 1, args.n))],
        "near a = 1 (1 < a <= 1.01)": [(a, a * lam) for a, lam in zip(1 + 10 ** rng.uniform(-6, -2, args.n), rng.uniform(0, 1, args.n))],
        "10 < a <= 100": [(a, a * lam) for a, lam in zip(10 ** rng.uniform(1, 2, args.n // 4), rng.uniform(0, 1, args.n // 4))],
        "100 < a <= 1000": [(a, a * lam) for a, lam in zip(10 ** rng.uniform(2, 3, args.n // 8), rng.uniform(0, 1, args.n // 8))],
    }
    res = {}
    for name, pts in regions.items():
        ms = _time_points(pts)
        res[name] = {"points": len(pts), "median_ms": float(np.median(ms)), "mean_ms": float(ms.mean()),
                     "p95_ms": float(np.percentile(ms, 95)), "max_ms": float(ms.max())}
    tb = []
    for a in (1.001, 1.5, 3.0, 10.0, 100.0):
        t0 = time.perf_counter()
        contact.full_slip_boundary(a)
        tb.append((a, (time.perf_counter() - t0) * 1e3))
    res["full_slip_boundary_ms"] = {str(a): t for a, t in tb}
    if args.json:
        print(json.dumps(res))
    else:
        print("describing_function(method='exact', general path) [ms per (a, b)]")
        print(f"{'region':30s} {'n':>5s} {'median':>8s} {'mean':>8s} {'p95':>8s} {'max':>8s}")
        for name, r in res.items():
            if name == "full_slip_boundary_ms":
                continue
            print(f"{name:30s} {r['points']:5d} {r['median_ms']:8.3f} {r['mean_ms']:8.3f} {r['p95_ms']:8.3f} {r['max_ms']:8.3f}")
        print("full_slip_boundary(a) [ms]: " + ", ".join(f"a={a:g}: {t:.1f}" for a, t in tb))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
