#!/usr/bin/env python3
"""Per-step cost of FrictionContact3D.fmu beside FrictionContact2D.fmu, both builds, in fmpy.

One step = ``fmi2SetReal`` of the inputs (2D: u_x, u_y; 3D: u_x, u_y, u_z) +
``fmi2GetReal`` of the forces (2D: f_x, f_y; 3D: f_x, f_y, f_z) +
``fmi2DoStep``, on an ellipse with 400 samples per cycle beyond the stick
range (3D: with a normal motion at twice the frequency that opens the
contact about a quarter of each cycle, the benchmark contact of
the example ``table1_3d.json``: kt = 20 N/m, kn = 40 N/m, mu = 0.5,
n0 = 1 N; 2D: k = 20 N/m, mu n = 0.5 N).  Prints the median over ``--repeat``
interleaved runs of ``--steps`` steps [us/step] and the 3D/2D ratio.

Usage::

    python benchmarks/bench_fmu3d.py [--repeat 5] [--steps 4000]

The FMUs come from the cached native build (``fmu_src/native/harness.py``,
which also keeps the pythonfmu build it was made from).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

import smoke


def _run(H, path, three: bool, steps: int) -> float:
    """Microseconds per step of one fresh instance along the path."""
    s = H.Slave(path, "bench")
    th = np.linspace(0.0, 2.0 * np.pi * steps / 400.0, steps + 1)
    u = np.column_stack([0.08 * np.cos(th), 0.05 * np.sin(th), 0.03 * np.sin(2.0 * th + 0.4)])
    f = s.fmu
    try:
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        if three:
            s.set(kt_xx=20.0, kt_yy=20.0, kn=40.0, mu=0.5, n0=1.0)
            vu, vf = s.refs("u_x", "u_y", "u_z"), s.refs("f_x", "f_y", "f_z")
        else:
            s.set(k_xx=20.0, k_yy=20.0, mu=0.5, normal_load=1.0)
            vu, vf = s.refs("u_x", "u_y"), s.refs("f_x", "f_y")
        f.exitInitializationMode()
        rows = [list(map(float, r)) for r in (u if three else u[:, :2])]
        set_real, get_real, do_step = f.setReal, f.getReal, f.doStep
        h = 0.01
        t0 = time.perf_counter()
        t = 0.0
        for i in range(1, steps + 1):
            set_real(vu, rows[i])
            get_real(vf)
            do_step(t, h)
            t += h
        return (time.perf_counter() - t0) / steps * 1e6
    finally:
        s.close()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--steps", type=int, default=4000)
    smoke.tiny(p, repeat=1, steps=50)
    args = p.parse_args(argv)
    H = smoke.native_harness()
    nat = H.native_build()
    cases = [("native 2D", nat["contact"], False), ("native 3D", nat["contact3d"], True),
             ("pythonfmu 2D", nat["pythonfmu_contact"], False), ("pythonfmu 3D", nat["pythonfmu_contact3d"], True)]
    for name, path, three in cases:          # warm-up: Numba's cache, extraction
        _run(H, path, three, 200)
    times = {name: [] for name, _, _ in cases}
    for _ in range(args.repeat):
        for name, path, three in cases:
            times[name].append(_run(H, path, three, args.steps))
    med = {k: statistics.median(v) for k, v in times.items()}
    for name in med:
        print(f"{name:>14}: {med[name]:7.2f} us/step  (runs: {', '.join(f'{x:.2f}' for x in times[name])})")
    for build in ("native", "pythonfmu"):
        print(f"{build:>14}: 3D / 2D = {med[build + ' 3D'] / med[build + ' 2D']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
