"""Benchmarks of the oscillator package (prints figures; no assertions).

* The full Figure 8 sweep by harmonic balance: 9 curves (n = 0, 0.5, 1, 2, 5,
  10, 15, 20, stuck) x 361 frequencies (0.8-1.7 Hz by 0.0025 Hz), with
  continuation and refined peaks, after a warm-up sweep.  Target <= 2 s with
  the describing-function table.
* Time integration of the 2DOF oscillator with the contact: steps per second
  on one core, for the bare stepping kernel and for the full integrator
  (trajectory recording, periodicity checks).  Target >= 1e7 steps/s.

Run: ``python benchmarks/bench_oscillator.py [--provider auto|table|exact] [--steps N]``
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

import numpy as np

import smoke


def bench_sweep(provider: str, repeat: int, step: float) -> None:
    import oscillator as o

    s = o.ModalSystem.yang_menq()
    f = o.frequency_grid(0.8, 1.7, step)
    prov = o.default_provider(None if provider == "auto" else provider)
    print(f"Figure 8 sweep: {len(o.FIG8_LOADS)} curves x {f.size} frequencies, provider = {prov.name}")
    t = time.perf_counter()
    o.frequency_sweep(s, o.FIG8_LOADS, f, provider=prov)  # warm-up (JIT caches, regime table)
    print(f"  warm-up sweep          {time.perf_counter() - t:8.3f} s")
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        res = o.frequency_sweep(s, o.FIG8_LOADS, f, provider=prov)
        times.append(time.perf_counter() - t)
    pts = sum(len(r.points) for r in res)
    print(f"  sweep (best of {repeat})      {min(times):8.3f} s   ({pts} branch points, "
          f"{1e3 * min(times) / pts:.3f} ms/point)")
    for r in res:
        nl = r.normal_load if isinstance(r.normal_load, str) else f"{r.normal_load:g}"
        pk = ", ".join(f"{p.freq_hz:.4f} Hz {p.amp_x:.4f} m b/a={p.aspect_ratio:.3f}" for p in r.peaks)
        print(f"    n = {nl:>5}: {r.elapsed:6.3f} s  {'ok ' if r.success else 'FAIL'} {pk}")


def bench_timeint(nsteps: int) -> None:
    import oscillator as o
    from oscillator.timeint import timeint_coefficients
    from oscillator.timeint._kernels import timeint_steps

    s = o.ModalSystem.yang_menq()
    print(f"Time integration, one core ({smoke.cpu_name()}):")
    for load, freq, label in [(5.0, 1.3, "stick-slip"), (0.5, 1.1, "gross slip"),
                              ("stuck", 1.35, "stuck")]:
        spec = s.contact(load)
        A, B, C, ch, h = timeint_coefficients(s, freq, 1024)
        phx = np.ascontiguousarray(s.mode_shape[:, 0])
        phy = np.ascontiguousarray(s.mode_shape[:, 1])
        qc = np.ascontiguousarray(s.modal_force.real)
        qs = np.ascontiguousarray(s.modal_force.imag)
        w = 2 * math.pi * freq
        st = np.zeros(8)
        # warm up, and settle into the periodic regime
        timeint_steps(A, B, C, phx, phy, qc, qs, math.cos(w * h), math.sin(w * h),
                      20.0, spec.slip_limit, 1024 * 200, st)
        t = time.perf_counter()
        timeint_steps(A, B, C, phx, phy, qc, qs, math.cos(w * h), math.sin(w * h),
                      20.0, spec.slip_limit, nsteps, st)
        dt = time.perf_counter() - t
        # the full integrator: from rest until periodic (tol 1e-9)
        o.time_integrate(s, load, freq, max_periods=3, min_periods=2)
        t = time.perf_counter()
        r = o.time_integrate(s, load, freq)
        dt2 = time.perf_counter() - t
        print(f"  {label:>10} (n = {load}, {freq} Hz): kernel {nsteps / dt / 1e6:6.1f} M steps/s;"
              f" time_integrate {r.steps / dt2 / 1e6:6.1f} M steps/s "
              f"({r.cycles} periods to periodic, {1e3 * dt2:.1f} ms)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--provider", default="auto", choices=("auto", "table", "exact"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--steps", type=int, default=20_000_000)
    ap.add_argument("--skip-sweep", action="store_true")
    ap.add_argument("--step", type=float, default=0.0025,
                    help="frequency step of the sweep [Hz] (default 0.0025: 361 frequencies)")
    smoke.tiny(ap, repeat=1, steps=20_000, step=0.15)
    a = ap.parse_args()
    print(f"python {platform.python_version()}, {os.cpu_count()} CPUs")
    bench_timeint(a.steps)
    if not a.skip_sweep:
        bench_sweep(a.provider, a.repeat, a.step)


if __name__ == "__main__":
    main()
