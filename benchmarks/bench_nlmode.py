"""Benchmark of the nonlinear modes (prints figures; no assertions).

Speed: a 60-point backbone (``nonlinear_mode``, EPMC by AFT, ``--harmonics`` 7, S = 256) of each
Table 1 mode from 1e-3 to 20 (deep stick to full slip), after a warm-up; one core.  Target
(issue 21): under 3 s warm.  ``--model table1_3d.json`` for the 3D model.

Run::

    python benchmarks/bench_nlmode.py
    python benchmarks/bench_nlmode.py --model table1_3d.json
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as bench_mhb_memory: BLAS threads contend (docs/mhb.md)

import smoke  # noqa: E402
from oscillator import ModalSystem, nonlinear_mode  # noqa: E402
from oscillator.model.examples import example_path  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="table1.json", help="example model (default table1.json)")
    ap.add_argument("--points", type=int, default=60)
    ap.add_argument("--harmonics", type=int, default=7)
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=3)
    args = smoke.tiny(ap, points=5, harmonics=2, samples=16, repeat=1).parse_args()
    system = ModalSystem.from_file(example_path(args.model))
    nonlinear_mode(system, 0, [1e-3, 20.0], points=3, harmonics=args.harmonics, samples=args.samples)  # warm-up
    print(f"{args.model}: {args.points}-point backbone, H = {args.harmonics}, S = {args.samples}")
    print(f"{'mode':>4} {'best s':>8} {'points':>6} {'success':>7}")
    for mode in range(system.n_modes):
        best = float("inf")
        r = None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            r = nonlinear_mode(system, mode, [1e-3, 20.0], points=args.points, harmonics=args.harmonics,
                               samples=args.samples)
            best = min(best, time.perf_counter() - t0)
        print(f"{mode:>4} {best:8.3f} {len(r.points):>6} {str(r.success):>7}")


if __name__ == "__main__":
    main()
