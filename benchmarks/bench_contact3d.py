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

Two regimes (the target of issue 14 is 3D <= 1.5x the 2D figure in both):

* streaming: one path of ``--n`` samples (default 1e7: 240 MB in and 240 MB
  out for 3D, 160 and 160 MB for 2D), far beyond the caches, so the stick
  and open loops are bound by memory bandwidth, and 3D moves 1.5x the bytes;
* in cache: a path of ``--n-cache`` samples (default 2e4, 0.96 MB in and out
  for 3D: inside a 2 MB L2) run ``--cache-reps`` times per timing (the
  regime of the harmonic-balance AFT and of short paths): compute bound.
  Timed on the kernels behind ``simulate(out=)`` (``path_iso_force``,
  ``path3d_iso_force``), without the wrappers' validation (about 15 us per
  call for either).

Reported: ns per sample, ``time / samples``, best of ``--repeat`` rounds (each
round runs every case once, 2D and 3D interleaved, so both see the same load),
after a JIT warm-up, with a reused output (``simulate(out=)``) and in cache;
the ratio 3D / 2D for the matching 2D path in both regimes, and the verdict
against the target; for information ``simulate`` with a fresh output
(measured apart: each case ``--repeat`` times in a row, so that the freed
pages of the last result are reused; the rest is page faults) and
``simulate_path`` (energy, phases, ``w``).  The clock is
the process CPU time by default (``--clock wall``: ``time.perf_counter`` as
``bench_contact.py``): on a machine shared with other jobs the wall time
also counts their time slices.

Usage::

    PYTHONPATH=. python benchmarks/bench_contact3d.py [--n 10000000] [--n-cache 20000]
        [--cache-reps 100] [--repeat 5] [--clock cpu|wall] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numba
import numpy as np

from contact import Contact2D
from contact import _law3d_path_kernels as _k3
from contact import _law_kernels as _k2
from contact.law3d import Contact3D

import smoke

PER_CYCLE = 1000
TARGET = 1.5  # issue 14: 3D per sample <= 1.5x the 2D figure


def theta(n: int) -> np.ndarray:
    return np.arange(n) * (2.0 * np.pi / PER_CYCLE)


def ellipse(a: float, b: float, n: int) -> np.ndarray:
    th = theta(n)
    return np.ascontiguousarray(np.c_[a * np.cos(th), b * np.sin(th)])


def with_z(uxy: np.ndarray, uz: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.c_[uxy, uz])


def make_paths(n: int):
    """The 2D stick and slip paths and the 3D cases ``{name: (u, 2D reference name)}``."""
    th = theta(n)
    stick2, slip2 = ellipse(0.5, 0.25, n), ellipse(10.0, 5.0, n)
    paths3 = {
        "stick": (with_z(stick2, 0.2 * np.sin(th)), "stick"),
        "slip": (with_z(slip2, 0.3 * np.cos(th)), "slip"),
        "open": (with_z(slip2, -2.0 - 0.3 * np.cos(th)), "stick"),
        "mixed": (with_z(slip2, 1.5 * np.cos(th)), "slip"),
        "stick-2col": (stick2, "stick"),
        "slip-2col": (slip2, "slip"),
    }
    return stick2, slip2, paths3


def start_force(name: str, u: np.ndarray):
    """``f0`` of a path: ``k u[0]`` on the stick paths (so every step sticks), else ``None`` (zero)."""
    return u[0, :2] if name.startswith("stick") else None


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
    ap.add_argument("--n-cache", type=int, default=20_000,
                    help="samples of the in-cache paths (default 2e4)")
    ap.add_argument("--cache-reps", type=int, default=100,
                    help="runs of the in-cache path per timing (default 100)")
    ap.add_argument("--repeat", type=int, default=5, help="best of this many rounds (default 5)")
    ap.add_argument("--clock", choices=sorted(CLOCKS), default="cpu",
                    help="cpu: process CPU time (default; robust on a shared machine), wall: perf_counter")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--evict-mb", type=int, default=512,
                    help="size of the array read to evict a path from the caches [MB] (default 512)")
    smoke.tiny(ap, n=2000, n_cache=200, cache_reps=2, repeat=1, evict_mb=1)
    args = ap.parse_args(argv)
    n = args.n
    stick2, slip2, paths3 = make_paths(n)
    paths2 = {"stick": stick2, "slip": slip2}
    c2 = Contact2D(1.0, 1.0, 1.0)
    c3 = Contact3D(1.0, 1.0, 1.0, 1.0)
    for u in [stick2, paths3["slip"][0], paths3["mixed"][0]]:  # JIT warm-up
        c2.simulate(u[:100, :2])
        c3.simulate(u[:100])
        c3.simulate_path(u[:100])

    # every case once per round, rounds interleaved (2D and 3D see the same machine load).
    # The streaming cases all run on the same memory: each copies its path into one input
    # arena and writes into one output arena.  In a VM the host decides where guest pages
    # live (the same kernel on the same path took 3.6 to 5.0 ns per sample in different
    # processes); on one arena every case at least runs on the same pages.  After the copy a
    # pass over a 512 MB array evicts the path from the caches, so that every case starts
    # from memory.
    arena_in, arena_out = np.ones(3 * n), np.ones(3 * n)
    evict = np.ones(args.evict_mb * 2 ** 20 // 8)
    cases = {}
    # measured apart, after the rounds, each case --repeat times in a row: the cases that
    # allocate their results.  Run inside the rounds, a simulate_path call made the next
    # streaming case about 40 ms slower (3D stick: 7.4-8.2 instead of 3.6-3.8 ns per sample,
    # in every round).  simulate with a fresh output costs mostly page faults, which depend
    # on whether the pages were touched before (in a VM the first touch of guest memory also
    # faults on the host: about 25 ns per sample here); in a row, the previous result's freed
    # pages are the ones reused.
    apart = {}

    def streaming(u, cols_out, run):
        """(timed function, samples, setup): ``run(u_view, out_view)`` on the arenas."""
        uin = arena_in[:u.size].reshape(u.shape)
        out = arena_out[:n * cols_out].reshape(n, cols_out)

        def setup():
            np.copyto(uin, u)
            evict.sum()
        return (lambda: run(uin, out)), n, setup

    m = min(n, 1_000_000)
    for dim, c, cols, paths in (("2d", c2, 2, paths2), ("3d", c3, 3, {k: v[0] for k, v in paths3.items()})):
        for name, u in paths.items():
            f0 = start_force(name, u)
            cases[(dim, name, "out")] = streaming(u, cols, lambda v, o, c=c, f0=f0: c.simulate(v, f0, out=o))
            apart[(dim, name, "simulate")] = (lambda u=u, c=c, f0=f0: c.simulate(u, f0), n)
            apart[(dim, name, "path")] = (lambda u=u, c=c, f0=f0: c.simulate_path(u[:m], f0=f0), m)
    # in cache: the same paths, short, each timing runs them --cache-reps times
    nc, reps = args.n_cache, args.cache_reps
    cstick2, cslip2, cpaths3 = make_paths(nc)

    def repeated(fn):
        def run():
            for _ in range(reps):
                fn()
        return run

    # the kernels behind simulate(out=) themselves: the wrappers' validation costs about
    # 15 us per call (2D and 3D alike), which would be a third of a 2e4-sample call
    one = np.ones(1)
    for name, u in {"stick": cstick2, "slip": cslip2}.items():
        f0 = start_force(name, u)
        f0 = np.zeros(2) if f0 is None else f0
        buf = np.zeros_like(u)
        cases[("2d", name, "cache")] = (repeated(lambda u=u, f0=f0, buf=buf: _k2.path_iso_force(
            u, 1.0, one, np.array([u[0, 0], u[0, 1], f0[0], f0[1], 0.0]), buf)), nc * reps, None)
    for name, (u, _) in cpaths3.items():
        f0 = start_force(name, u)
        f0 = np.zeros(2) if f0 is None else f0
        z = u[0, 2] if u.shape[1] == 3 else 0.0
        buf = np.zeros((nc, 3))
        cases[("3d", name, "cache")] = (repeated(lambda u=u, f0=f0, z=z, buf=buf: _k3.path3d_iso_force(
            u, 1.0, 1.0, 1.0, 1.0, np.array([u[0, 0], u[0, 1], z, f0[0], f0[1], 0.0]), buf)), nc * reps,
            None)
    best = {key: np.inf for key in cases}
    for _ in range(args.repeat):
        for key, (fn, count, setup) in cases.items():
            if setup is not None:
                setup()
            best[key] = min(best[key], CLOCKS[args.clock](fn) / count)
    for key, (fn, count) in apart.items():
        best[key] = min(CLOCKS[args.clock](fn) for _ in range(args.repeat)) / count
    ref = {name: dict(simulate=1e9 * best[("2d", name, "simulate")], out=1e9 * best[("2d", name, "out")],
                      simulate_path=1e9 * best[("2d", name, "path")],
                      cache=1e9 * best[("2d", name, "cache")]) for name in paths2}
    rows = []
    for name, (u, ref_name) in paths3.items():
        f0 = start_force(name, u)
        out_ns = 1e9 * best[("3d", name, "out")]
        cache_ns = 1e9 * best[("3d", name, "cache")]
        rows.append(dict(path=name, phases=phase_fractions(c3, u, f0),
                         simulate_ns=1e9 * best[("3d", name, "simulate")], simulate_out_ns=out_ns,
                         ref2d=ref_name, ref2d_out_ns=ref[ref_name]["out"],
                         ratio=out_ns / ref[ref_name]["out"],
                         cache_ns=cache_ns, ref2d_cache_ns=ref[ref_name]["cache"],
                         cache_ratio=cache_ns / ref[ref_name]["cache"],
                         simulate_path_ns=1e9 * best[("3d", name, "path")]))
    target = [r for r in rows if r["path"] in ("stick", "slip", "open")]
    worst = max(max(r["ratio"], r["cache_ratio"]) for r in target)
    verdict = dict(target=TARGET, worst_ratio=worst, met=bool(worst <= TARGET))

    info = dict(samples=n, cache_samples=nc, cache_reps=reps, repeat=args.repeat, clock=args.clock,
                numba=numba.__version__, numpy=np.__version__,
                python=platform.python_version(), machine=platform.machine(),
                load_average=list(os.getloadavg()) if hasattr(os, "getloadavg") else None)
    if args.json:
        print(json.dumps(dict(info, reference_2d=ref, results=rows, verdict=verdict)))
        return 0
    print(f"contact throughput, 3D vs 2D: {n:.0e} samples/path (in cache: {nc:.0e} x {reps}), "
          f"best of {args.repeat}, {args.clock} clock, numba {numba.__version__}")
    print("2D Contact2D.simulate (bench_contact.py method), ns/sample:")
    for name, r in ref.items():
        print(f"  {name:<6} simulate {r['simulate']:6.1f}   simulate(out=) {r['out']:6.1f}   "
              f"in cache {r['cache']:6.2f}   simulate_path {r['simulate_path']:6.1f}")
    print(f"{'3D path':<11} {'stick/slip/open':>17} {'simulate':>9} {'out=':>7} {'2D out=':>8} "
          f"{'ratio':>6} {'cache':>7} {'2D':>6} {'ratio':>6} {'simulate_path':>14}")
    for r in rows:
        ph = r["phases"]
        fr = f"{ph['stick']:.2f}/{ph['slip']:.2f}/{ph['open']:.2f}"
        print(f"{r['path']:<11} {fr:>17} {r['simulate_ns']:9.1f} {r['simulate_out_ns']:7.1f} "
              f"{r['ref2d_out_ns']:8.1f} {r['ratio']:6.2f} {r['cache_ns']:7.2f} {r['ref2d_cache_ns']:6.2f} "
              f"{r['cache_ratio']:6.2f} {r['simulate_path_ns']:14.1f}")
    print("ns/sample = time / samples; ratio = 3D simulate(out=) / 2D simulate(out=) on the")
    print("matching 2D path, streaming (out=) and in cache; simulate = fresh output (page faults,")
    print("measured apart); simulate_path on the first 1e6 samples (energy, phases, w)")
    print(f"target (issue 14): stick, slip, open <= {TARGET}x the 2D figure in both regimes: "
          f"worst {worst:.2f}x, {'met' if verdict['met'] else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
