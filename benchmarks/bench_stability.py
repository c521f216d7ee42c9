"""Cost of the Hill stability of the multi-harmonic balance (prints figures; no assertions).

The Table 1 sweep of ``bench_mhb.py`` (one contact, 361 frequencies 0.8-1.7 Hz by 0.0025 Hz,
continuation and refined peaks, S = 256) with ``stability=False`` and ``stability=True``, run
interleaved after a warm-up, best of ``--repeat``: ms per branch point and the overhead
(issue 21: at most 30 %).  ``docs/mhb.md``, "Stability".

Times are this process's CPU time (``time.process_time``): the sweep runs in one thread (one
contact: the AFT stays serial; run with ``OPENBLAS_NUM_THREADS=1``), so on an idle machine it is
the wall time, and on a shared one it is not inflated by the other jobs' turns on the cores.

Run::

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_stability.py
    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_stability.py --harmonics 5 7 --loads 0.5 2 10
"""

from __future__ import annotations

import argparse
import time

import smoke
import oscillator as o


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--harmonics", type=int, nargs="+", default=[5])
    ap.add_argument("--loads", type=float, nargs="+", default=[0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0])
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--step", type=float, default=0.0025)
    ap.add_argument("--repeat", type=int, default=5)
    smoke.tiny(ap, harmonics=[3], loads=[2.0], samples=64, step=0.15, repeat=1)
    a = ap.parse_args()
    s = o.ModalSystem.yang_menq()
    f = o.frequency_grid(0.8, 1.7, a.step)
    print("| H | n [N] | branch points | ms per point | with stability | overhead | unstable points |")
    print("|---|---|---|---|---|---|---|")
    for H in a.harmonics:
        for n in a.loads:
            o.multi_harmonic_balance(s, n, f, harmonics=H, samples=a.samples, stability=True)  # warm-up
            best = {}
            for _ in range(a.repeat):
                for st in (False, True):
                    t = time.process_time()
                    r = o.multi_harmonic_balance(s, n, f, harmonics=H, samples=a.samples, stability=st)
                    best[st] = min(best.get(st, float("inf")), time.process_time() - t)
            P = len(r.points)
            print(f"| {H} | {n:g} | {P} | {1e3 * best[False] / P:.3f} | {1e3 * best[True] / P:.3f} | "
                  f"{100 * (best[True] / best[False] - 1):.0f} % | {int((~r.stable).sum())} |", flush=True)


if __name__ == "__main__":
    main()
