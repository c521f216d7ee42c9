"""Benchmarks of the multi-harmonic balance (prints figures; no assertions).

* Speed: ``multi_harmonic_balance`` with H = 5, S = 256 on Table 1 with one
  contact, a 361-frequency sweep (0.8-1.7 Hz by 0.0025 Hz) with continuation
  and refined peaks, after a warm-up; one core.  Target <= 10 s per sweep.
* ``--table``: the error-vs-H table of ``docs/mhb.md``: for each normal load
  of Figure 8, the largest ``|amp_x / amp_x_TI - 1|`` (fundamental of x) over
  the grid, for the single-term describing-function path and for the MHB
  with H = 1, 3, 5, 7, 9 (S = 256), against direct time integration from
  rest (``--ti-steps`` steps per period, default 4096, until periodic to
  1e-9).  A few minutes.

Run::

    python benchmarks/bench_mhb.py                 # speed
    python benchmarks/bench_mhb.py --table         # + error-vs-H table (markdown)
    python benchmarks/bench_mhb.py --contact3d --harmonics 7   # 3D model vs 2D, ms per point
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

import smoke
from oscillator.model.examples import example_path


def bench_speed(H: int, S: int, repeat: int, loads, step: float) -> None:
    import oscillator as o

    s = o.ModalSystem.yang_menq()
    f = o.frequency_grid(0.8, 1.7, step)
    print(f"MHB sweep: Table 1, one contact, H = {H}, S = {S}, {f.size} frequencies, "
          f"one core ({smoke.cpu_name()}, {os.cpu_count()} logical CPUs)")
    t = time.perf_counter()
    o.multi_harmonic_balance(s, 2.0, f[:40], harmonics=H, samples=S)  # JIT / cache load
    print(f"  warm-up (40 frequencies)  {time.perf_counter() - t:8.3f} s")
    print(f"  {'n [N]':>6} {'best [s]':>9} {'points':>7} {'ms/point':>9}  peaks")
    for n in loads:
        times = []
        for _ in range(repeat):
            t = time.perf_counter()
            r = o.multi_harmonic_balance(s, n, f, harmonics=H, samples=S)
            times.append(time.perf_counter() - t)
        pk = ", ".join(f"{p.freq_hz:.4f} Hz {p.amp_x:.4f} m" for p in r.peaks)
        print(f"  {str(n):>6} {min(times):9.3f} {len(r.points):7d} {1e3 * min(times) / len(r.points):9.3f}"
              f"  {'ok ' if r.success else 'FAIL'} {pk}")


def bench_3d(H: int, S: int, repeat: int, preloads, step: float) -> None:
    """MHB per point on the 3D benchmark model (the example table1_3d.json) against the 2D
    Table 1 model (n = n0) at the same H, S and frequency grid."""
    import oscillator as o
    from oscillator.model.system import ModalSystem

    s2 = o.ModalSystem.yang_menq()
    s3 = ModalSystem.from_file(example_path("table1_3d.json"))
    f = o.frequency_grid(0.8, 1.7, step)
    o.multi_harmonic_balance(s3, s3.contacts[0], f[:40], harmonics=H, samples=S)  # JIT / cache load
    print(f"\n3D benchmark model vs 2D Table 1, H = {H}, S = {S}, {f.size} frequencies")
    print(f"  {'n0 [N]':>6} {'3D ms/point':>12} {'points':>7} {'2D ms/point':>12} {'points':>7} {'ratio':>6}")
    for n0 in preloads:
        per = []
        for sysm, ct in ((s3, s3.contacts[0].with_preload(n0)), (s2, n0)):
            best, npts = math.inf, 0
            for _ in range(repeat):
                t = time.perf_counter()
                r = o.multi_harmonic_balance(sysm, ct, f, harmonics=H, samples=S)
                el = time.perf_counter() - t
                if el / len(r.points) < best:
                    best, npts = el / len(r.points), len(r.points)
            per.append((1e3 * best, npts))
        print(f"  {n0:6g} {per[0][0]:12.3f} {per[0][1]:7d} {per[1][0]:12.3f} {per[1][1]:7d} "
              f"{per[0][0] / per[1][0]:6.2f}", flush=True)


def _nearest(res, fr, target):
    c = res.at(float(fr))
    if not c:
        return math.nan
    return min(c, key=lambda p: abs(p.amp_x - target)).amp_x


def error_table(loads, Hs, S: int, ti_steps: int, step: float) -> None:
    import oscillator as o

    s = o.ModalSystem.yang_menq()
    f = o.frequency_grid(0.8, 1.7, step)
    print(f"\nError vs H: max |amp_x / amp_x_TI - 1| over {f.size} frequencies 0.8-1.7 Hz, "
          f"MHB S = {S}, TI {ti_steps} steps/period from rest (tol 1e-9)\n")
    head = "| n [N] | single-term (DF) | " + " | ".join(f"H = {h}" for h in Hs) + " |"
    print(head)
    print("|---" * (2 + len(Hs)) + "|")
    t_all = time.perf_counter()
    for n in loads:
        t0 = time.perf_counter()
        ti = np.array([o.time_integrate(s, n, float(fr), steps_per_period=ti_steps).amp_x for fr in f])
        t_ti = time.perf_counter() - t0
        cells = []
        st = o.harmonic_balance(s, n, f)
        dev = np.array([_nearest(st, fr, a) for fr, a in zip(f, ti)]) / ti - 1
        j = int(np.nanargmax(np.abs(dev)))
        cells.append(f"{100 * abs(dev[j]):.3f}% ({f[j]:.4f})")
        for H in Hs:
            r = o.multi_harmonic_balance(s, n, f, harmonics=H, samples=S)
            dev = np.array([_nearest(r, fr, a) for fr, a in zip(f, ti)]) / ti - 1
            j = int(np.nanargmax(np.abs(dev)))
            cells.append(f"{100 * abs(dev[j]):.3f}% ({f[j]:.4f})" + ("" if r.success else " FAIL"))
        print(f"| {n:g} | " + " | ".join(cells) + f" |   <!-- TI {t_ti:.0f} s -->", flush=True)
    print(f"\n(entries: largest deviation and its frequency [Hz]; total {time.perf_counter() - t_all:.0f} s)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--harmonics", type=int, default=5)
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--table", action="store_true", help="also the error-vs-H table (minutes)")
    ap.add_argument("--ti-steps", type=int, default=4096)
    ap.add_argument("--step", type=float, default=0.0025,
                    help="frequency step of the sweeps and the table [Hz] (default 0.0025: 361 frequencies)")
    ap.add_argument("--loads", type=float, nargs="+", default=[0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0])
    ap.add_argument("--contact3d", action="store_true",
                    help="only the 3D benchmark model vs the 2D model (ms per point)")
    ap.add_argument("--preloads", type=float, nargs="+", default=[0.5, 1.0, 2.0, 4.0])
    smoke.tiny(ap, harmonics=3, samples=64, repeat=1, ti_steps=256, step=0.15, loads=[2.0], preloads=[1.0])
    a = ap.parse_args()
    if a.contact3d:
        bench_3d(a.harmonics, a.samples, a.repeat, a.preloads, a.step)
        return
    bench_speed(a.harmonics, a.samples, a.repeat, a.loads, a.step)
    if a.table:
        error_table(a.loads, [1, 3, 5, 7, 9], a.samples, a.ti_steps, a.step)


if __name__ == "__main__":
    main()
