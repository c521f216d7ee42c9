"""Peak memory of a multi-harmonic balance point against the bound ``check_mhb_memory`` (issue 20).

For each case (modes x contacts, 2D or 3D contacts, H, S) one short sweep (3 frequencies through
the first resonance, as ``bench_mhb_scale.py``) runs under ``tracemalloc`` (numpy's arrays are
traced; Numba kernels here allocate nothing), and the script prints the measured peak of traced
memory, the model of :func:`oscillator.balance.frf.check_mhb_memory` for the formulation taken,
and their ratio.  No assertions: ``docs/mhb.md`` ("Memory") quotes the figures.

Run::

    nice python benchmarks/bench_mhb_memory.py
    nice python benchmarks/bench_mhb_memory.py --cases 100x300x2x7 --space contact
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tracemalloc

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import smoke  # noqa: E402
from bench_mhb_scale import model, stuck_frequency  # noqa: E402


def with_3d(s):
    """``s`` with every contact made 3D (normal stiffness 2 k, preload its normal load, random z shape)."""
    from oscillator.model import ModalContact

    rng = np.random.default_rng(2)
    cs = []
    for c in s.contacts:
        z = rng.normal(size=(s.n_modes, 1)) / np.sqrt(s.n_modes)
        cs.append(ModalContact(np.hstack([c.mode_shape, z]), c.k, c.mu, None, name=c.name,
                               kn=2.0 * float(c.k[0, 0]), n0=float(np.real(c.normal_load[0]))))
    return dataclasses.replace(s, contacts=tuple(cs))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="+", default=["100x100x2x5", "100x300x2x7", "100x300x3x7", "20x100x3x7"],
                    help="modes x contacts x d x H (default 100x100x2x5 100x300x2x7 100x300x3x7 20x100x3x7)")
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--space", choices=["auto", "contact", "modal"], default="auto")
    smoke.tiny(ap, cases=["3x2x2x2", "2x2x3x2"], samples=32)
    a = ap.parse_args()
    import oscillator as o
    from oscillator.balance.frf import check_mhb_memory
    from oscillator.balance.mhb_problem import make_problem

    print(f"MHB peak memory: S = {a.samples}, 3 frequencies, space {a.space}")
    print(f"  {'modes':>5} {'contacts':>8} {'d':>2} {'H':>2} {'space':>7} {'unknowns':>8} {'peak [MB]':>10} "
          f"{'bound [MB]':>10} {'peak/bound':>10}")
    for case in a.cases:
        N, C, d, H = (int(v) for v in case.lower().split("x"))
        s = model(N, C)
        if d == 3:
            s = with_3d(s)
        f = np.linspace(0.97, 1.0, 3) * stuck_frequency(s)
        prob = make_problem(s, list(s.contacts), H, 4 * H + 4, a.space)
        bound = check_mhb_memory(H, a.samples, C, d, modes=N if prob.space == "modal" else None,
                                 limit=2 ** 62)
        del prob
        tracemalloc.start()
        r = o.multi_harmonic_balance(s, None, f, harmonics=H, samples=a.samples, space=a.space,
                                     refine_peaks=False)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        n = (N if r.points and r.success and a.space != "contact" and N < d * C else d * C) * (2 * H + 1)
        print(f"  {N:>5} {C:>8} {d:>2} {H:>2} {'modal' if n == N * (2 * H + 1) else 'contact':>7} {n:>8} "
              f"{peak / 1e6:10.1f} {bound / 1e6:10.1f} {peak / bound:10.2f}  {'ok' if r.success else 'FAIL'}",
              flush=True)


if __name__ == "__main__":
    main()
