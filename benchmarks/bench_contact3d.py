"""Throughput of the 3D contact element beside the 2D one (a script, not a test).

Dimensionless units as ``bench_contact.py``: ``kt = 1`` (isotropic), ``mu = 1``,
``n0 = 1``, ``kn = 1``, so that the slip limit is ``1 + u_z`` and ``u`` is the
paper's ``u_bar`` at ``u_z = 0``.  1000 samples per cycle, ``th = 2 pi i / 1000``.

2D reference (the method of ``bench_contact.py``, measured in the same run):
``Contact2D(1, 1, 1).simulate`` on

* ``stick``: ellipse ``a = 0.5, b = 0.25`` started at ``f0 = k u[0]`` (every step sticks);
* ``slip``: ellipse ``a = 10, b = 5`` (every step slips after the first quarter cycle).

3D paths, ``Contact3D(1, 1, 1, 1).simulate`` with ``u`` of shape (N, 3):

* ``stick``: the 2D stick ellipse with ``u_z = 0.2 sin th`` (``n`` in [0.8, 1.2], ``|f| <= 0.5``);
* ``slip``: the 2D slip ellipse with ``u_z = 0.3 cos th`` (``n`` in [0.7, 1.3]);
* ``open``: the slip ellipse with ``u_z = -2 - 0.3 cos th`` (always open;
  compared with the cheapest 2D path, stick);
* ``mixed`` (information): the slip ellipse with ``u_z = 1.5 cos th`` (open while
  ``cos th < -2/3``, 27 % of the cycle; the closing is fast, so it slips on);
* ``stick-2col`` / ``slip-2col``: the 2D paths as (N, 2) (constant ``n = n0``).

Reported: ns per sample, ``time / samples``, best of ``--repeat`` rounds (each
round runs every case once, 2D and 3D interleaved, so both see the same load),
after a JIT warm-up, with a fresh output (``simulate``) and a reused one
(``simulate(out=)``); the ratio 3D / 2D (``out=``) for the matching 2D path;
and ``simulate_path`` (energy, phases, ``w``; information).  The clock is
the process CPU time by default (``--clock wall``: ``time.perf_counter`` as
``bench_contact.py``): on a machine shared with other jobs the wall time
also counts their time slices.

Usage::

    PYTHONPATH=. python benchmarks/bench_contact3d.py [--n 10000000] [--repeat 3] [--clock cpu|wall] [--json]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

import numba
import numpy as np

from contact import Contact2D
from contact.law3d import Contact3D

PER_CYCLE = 1000


def theta(n: int) -> np.ndarray:
    return np.arange(n) * (2.0 * np.pi / PER_CYCLE)


def ellipse(a: float, b: float, n: int) -> np.ndarray:
    th = theta(n)
    return np.ascontiguousarray(np.c_[a * np.cos(th), b * np.sin(th)])


def with_z(uxy: np.ndarray, uz: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.c_[uxy, uz])


def cpu_time(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def wall_time(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


CLOCKS = {"cpu": cpu_time, "wall": wall_time}


def phase_fractions(c: Contact3D, u: np.ndarray, f0) -> dict:
    m = min(len(u), 200_000)
    res = c.simulate_path(u[:m], f0=f0)
    return {p: float(np.mean(res.phase[1:] == p)) for p in ("stick", "slip", "open")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000_000, help="samples per path (default 1e7)")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs (default 3)")
    ap.add_argument("--clock", choices=sorted(CLOCKS), default="cpu",
                    help="cpu: process CPU time (default; robust on a shared machine), wall: perf_counter")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    n = args.n
    th = theta(n)
    stick2, slip2 = ellipse(0.5, 0.25, n), ellipse(10.0, 5.0, n)
    paths2 = {"stick": stick2, "slip": slip2}
    paths3 = {
        "stick": (with_z(stick2, 0.2 * np.sin(th)), "stick"),
        "slip": (with_z(slip2, 0.3 * np.cos(th)), "slip"),
        "open": (with_z(slip2, -2.0 - 0.3 * np.cos(th)), "stick"),
        "mixed": (with_z(slip2, 1.5 * np.cos(th)), "slip"),
        "stick-2col": (stick2, "stick"),
        "slip-2col": (slip2, "slip"),
    }
    c2 = Contact2D(1.0, 1.0, 1.0)
    c3 = Contact3D(1.0, 1.0, 1.0, 1.0)
    for u in [stick2, paths3["slip"][0], paths3["mixed"][0]]:  # JIT warm-up
        c2.simulate(u[:100, :2])
        c3.simulate(u[:100])
        c3.simulate_path(u[:100])

    # every case once per round, rounds interleaved (2D and 3D see the same machine load)
    cases = {}
    for name, u in paths2.items():
        f0 = u[0] if name == "stick" else None
        buf = np.zeros_like(u)
        cases[("2d", name, "simulate")] = (lambda u=u, f0=f0: c2.simulate(u, f0), n)
        cases[("2d", name, "out")] = (lambda u=u, f0=f0, buf=buf: c2.simulate(u, f0, out=buf), n)
    m = min(n, 1_000_000)
    for name, u in paths2.items():
        f0 = u[0] if name == "stick" else None
        cases[("2d", name, "path")] = (lambda u=u, f0=f0: c2.simulate_path(u[:m], f0=f0), m)
    for name, (u, _) in paths3.items():
        f0 = u[0, :2] if name.startswith("stick") else None
        buf = np.zeros((n, 3))
        cases[("3d", name, "simulate")] = (lambda u=u, f0=f0: c3.simulate(u, f0), n)
        cases[("3d", name, "out")] = (lambda u=u, f0=f0, buf=buf: c3.simulate(u, f0, out=buf), n)
        cases[("3d", name, "path")] = (lambda u=u, f0=f0: c3.simulate_path(u[:m], f0=f0), m)
    best = {key: np.inf for key in cases}
    for _ in range(args.repeat):
        for key, (fn, count) in cases.items():
            best[key] = min(best[key], CLOCKS[args.clock](fn) / count)
    ref = {name: dict(simulate=1e9 * best[("2d", name, "simulate")], out=1e9 * best[("2d", name, "out")],
                      simulate_path=1e9 * best[("2d", name, "path")]) for name in paths2}
    rows = []
    for name, (u, ref_name) in paths3.items():
        f0 = u[0, :2] if name.startswith("stick") else None
        out_ns = 1e9 * best[("3d", name, "out")]
        rows.append(dict(path=name, phases=phase_fractions(c3, u, f0),
                         simulate_ns=1e9 * best[("3d", name, "simulate")], simulate_out_ns=out_ns,
                         ref2d=ref_name, ref2d_out_ns=ref[ref_name]["out"],
                         ratio=out_ns / ref[ref_name]["out"],
                         simulate_path_ns=1e9 * best[("3d", name, "path")]))

    info = dict(samples=n, repeat=args.repeat, clock=args.clock, numba=numba.__version__, numpy=np.__version__,
                python=platform.python_version(), machine=platform.machine())
    if args.json:
        print(json.dumps(dict(info, reference_2d=ref, results=rows)))
        return 0
    print(f"contact throughput, 3D vs 2D: {n:.0e} samples/path, best of {args.repeat}, "
          f"{args.clock} clock, numba {numba.__version__}")
    print("2D Contact2D.simulate (bench_contact.py method), ns/sample:")
    for name, r in ref.items():
        print(f"  {name:<6} simulate {r['simulate']:6.1f}   simulate(out=) {r['out']:6.1f}   "
              f"simulate_path {r['simulate_path']:6.1f}")
    print(f"{'3D path':<11} {'stick/slip/open':>17} {'simulate':>9} {'out=':>7} {'2D out=':>8} "
          f"{'ratio':>6} {'simulate_path':>14}")
    for r in rows:
        ph = r["phases"]
        fr = f"{ph['stick']:.2f}/{ph['slip']:.2f}/{ph['open']:.2f}"
        print(f"{r['path']:<11} {fr:>17} {r['simulate_ns']:9.1f} {r['simulate_out_ns']:7.1f} "
              f"{r['ref2d_out_ns']:8.1f} {r['ratio']:6.2f} {r['simulate_path_ns']:14.1f}")
    print("ns/sample = time / samples; ratio = 3D simulate(out=) / 2D simulate(out=) on the")
    print("matching 2D path; simulate_path on the first 1e6 samples (energy, phases, w)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
