"""FRFs of the 3D-contact benchmark (the example model table1_3d.json) for several preloads, by MHB and TI.

``frfs()`` returns, per preload ``n0``, the MHB frequency response (amplitude of
contact 0's ``x`` fundamental, the fraction of the cycle the contact is open,
the peak) and time-integration checks at selected frequencies (the same
model integrated to its periodic state, started at rest or from the MHB
point).  The report section "variable normal load and separation" can call it;
run as a script to print the table::

    PYTHONPATH=. python docs/examples/table1_3d_frf.py [--harmonics 9] [--ti-points 5]

The model is the package's own (``oscillator.model.example_path``), so the script runs with an
installed package too (the script itself is in the source checkout only).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from oscillator.balance.multi import multi_harmonic_balance
from oscillator.model.system import ModalSystem
from oscillator.timeint.contacts import time_integrate_contacts
from oscillator.model.examples import example_path

MODEL = str(example_path("table1_3d.json"))
PRELOADS = (0.5, 1.0, 2.0, 4.0)


def open_fraction(harmonics: np.ndarray, kn: float, n0: float, column: int = 2, samples: int = 4096) -> float:
    """Fraction of the period with ``n0 + kn u_z(theta) <= 0`` from the harmonics of ``u_z`` [1]."""
    th = 2.0 * math.pi * np.arange(samples) / samples
    Z = harmonics[:, column]
    uz = Z[0].real + sum((Z[h] * np.exp(1j * h * th)).real for h in range(1, Z.shape[0]))
    return float(np.mean(n0 + kn * uz <= 0.0))


def frfs(model: str = MODEL, preloads=PRELOADS, freqs_hz=None, harmonics: int = 9, samples: int = 512,
         ti_points: int = 5, steps_per_period: int = 2048) -> dict:
    """MHB FRFs and TI checks per preload.

    Returns ``{n0: {"freq_hz", "amp_x", "open_fraction", "peak_hz", "peak_amp_x", "mhb_seconds",
    "ti": [(f, amp_mhb, amp_ti, deviation, open_fraction_ti), ...]}}``.
    """
    system = ModalSystem.from_file(model)
    base = system.contacts[0]
    f = np.linspace(0.8, 1.6, 81) if freqs_hz is None else np.asarray(freqs_hz, float)
    out = {}
    for n0 in preloads:
        ct = base.with_preload(n0)
        t0 = time.perf_counter()
        r = multi_harmonic_balance(system, [ct], f, harmonics=harmonics, samples=samples)
        el = time.perf_counter() - t0
        pts = [p for p in r.points if p.success]
        amp = np.array([p.amp_x for p in pts])
        fr = np.array([p.freq_hz for p in pts])
        of = np.array([open_fraction(p.harmonics, ct.kn, n0) for p in pts])
        i = int(np.argmax(amp))
        checks = []
        for j in np.linspace(0, len(pts) - 1, ti_points).round().astype(int) if ti_points else []:
            p = pts[j]
            ti = time_integrate_contacts(system, [ct], p.freq_hz, steps_per_period=steps_per_period, initial=p)
            checks.append((p.freq_hz, p.amp_x, ti.amp_x, p.amp_x / ti.amp_x - 1.0,
                           float(np.mean(ti.f[:, 0, 2] <= 0.0))))
        out[n0] = {"freq_hz": fr, "amp_x": amp, "open_fraction": of, "peak_hz": float(fr[i]),
                   "peak_amp_x": float(amp[i]), "mhb_seconds": el, "mhb_points": len(r.points), "ti": checks}
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--harmonics", type=int, default=9)
    ap.add_argument("--samples", type=int, default=512)
    ap.add_argument("--ti-points", type=int, default=5)
    a = ap.parse_args(argv)
    res = frfs(harmonics=a.harmonics, samples=a.samples, ti_points=a.ti_points)
    for n0, r in res.items():
        print(f"n0 = {n0:g} N: peak |X1| = {r['peak_amp_x']:.5f} m at {r['peak_hz']:.4f} Hz, open up to "
              f"{100 * r['open_fraction'].max():.1f} % of the cycle; MHB {r['mhb_points']} points "
              f"in {r['mhb_seconds']:.2f} s")
        for f, am, at, dev, of in r["ti"]:
            print(f"    f = {f:.4f} Hz: MHB {am:.6f}, TI {at:.6f}, deviation {100 * dev:+.4f} %, open {100 * of:.1f} %")


if __name__ == "__main__":
    main()
