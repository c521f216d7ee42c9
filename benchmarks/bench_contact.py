"""Throughput of the contact element (a script, not a test).

Dimensionless units: ``k = 1`` (isotropic) and ``mu = n = 1``, so the slip
load is 1 and ``u`` is the paper's ``u_bar``.  The anisotropic cases use
``k = [[20, 5], [5, 10]] / 15`` (eigenvalues 1.39 and 0.61).

Paths (``--n`` samples, 1000 samples per cycle):

* ``stick``: ellipse ``a = 0.5, b = 0.25`` started at ``f0 = k u[0]``, so
  ``f = k u`` and ``|f| <= 0.7``: every step sticks;
* ``slip``: ellipse ``a = 10, b = 5``: after the first quarter cycle every
  step slips (fraction printed).

Methods: ``Contact2D.simulate`` (one path, validation included) and
``simulate_batch`` on 2 threads for 2 such paths.  Reported: ns per step,
``wall time / (paths * samples)``, best of ``--repeat`` runs
(``time.perf_counter``), after a JIT warm-up.

Usage::

    PYTHONPATH=. python benchmarks/bench_contact.py [--n 10000000] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

import numba
import numpy as np

from contact import Contact2D, simulate_batch

import smoke

K_ISO = 1.0
K_ANISO = np.array([[20.0, 5.0], [5.0, 10.0]]) / 15.0
PER_CYCLE = 1000


def ellipse(a: float, b: float, n: int) -> np.ndarray:
    th = np.arange(n) * (2.0 * np.pi / PER_CYCLE)
    return np.ascontiguousarray(np.c_[a * np.cos(th), b * np.sin(th)])


def best_of(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def slip_fraction(k, u: np.ndarray, f0) -> float:
    m = min(len(u), 200_000)
    res = Contact2D(k, 1.0, 1.0).simulate_path(u[:m], f0=f0)
    return float(res.slipping[1:].mean())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000_000, help="samples per path (default 1e7)")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs (default 3)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    smoke.tiny(ap, n=2000, repeat=1)
    args = ap.parse_args(argv)
    n = args.n
    threads = min(2, numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(threads)

    paths = {"stick": ellipse(0.5, 0.25, n), "slip": ellipse(10.0, 5.0, n)}
    kinds = {"iso": K_ISO, "aniso": K_ANISO}

    # JIT warm-up (compiles or loads the cache of every kernel used below)
    for k in kinds.values():
        w = paths["slip"][:100]
        Contact2D(k, 1.0, 1.0).simulate(w)
        simulate_batch(k, 1.0, 1.0, np.stack([w, w]))

    rows = []
    for kind, k in kinds.items():
        km = k * np.eye(2) if np.ndim(k) == 0 else k
        for pname, u in paths.items():
            f0 = km @ u[0] if pname == "stick" else None
            frac = slip_fraction(k, u, f0)
            c = Contact2D(k, 1.0, 1.0)
            t1 = best_of(lambda: c.simulate(u, f0), args.repeat)
            buf = np.zeros_like(u)  # reused output: no page faults in the timing
            t1o = best_of(lambda: c.simulate(u, f0, out=buf), args.repeat)
            u2 = np.stack([u, u])
            f02 = None if f0 is None else np.stack([f0, f0])
            t2 = best_of(lambda: simulate_batch(k, 1.0, 1.0, u2, f02), args.repeat)
            rows.append(dict(k=kind, path=pname, slip_fraction=frac,
                             simulate_ns_per_step=1e9 * t1 / n,
                             simulate_out_ns_per_step=1e9 * t1o / n,
                             batch2_ns_per_step=1e9 * t2 / (2 * n)))

    info = dict(samples=n, repeat=args.repeat, threads=threads, numba=numba.__version__,
                numpy=np.__version__, python=platform.python_version(), machine=platform.machine())
    if args.json:
        print(json.dumps(dict(info, results=rows)))
    else:
        print(f"contact throughput: {n:.0e} samples/path, best of {args.repeat}, "
              f"numba {numba.__version__}, {threads} threads for the batch")
        print(f"{'k':<6} {'path':<6} {'slip frac':>9} {'simulate ns/step':>17} {'simulate(out=) ns/step':>23} "
              f"{'batch(2 paths) ns/step':>23}")
        for r in rows:
            print(f"{r['k']:<6} {r['path']:<6} {r['slip_fraction']:>9.3f} "
                  f"{r['simulate_ns_per_step']:>17.1f} {r['simulate_out_ns_per_step']:>23.1f} "
                  f"{r['batch2_ns_per_step']:>23.1f}")
        print("ns/step = wall time / (paths * samples); simulate allocates its output (first-touch page")
        print("faults, ~2.5 ns/step here), simulate(out=) reuses one; batch: 2 paths on 2 threads")
    return 0


if __name__ == "__main__":
    sys.exit(main())
