"""AFT evaluation time vs number of contacts: one thread vs Numba's threads, with and without the Jacobian.

``oscillator.balance.aft.AFT`` evaluates its contacts independently; from
``PARALLEL_MIN_SAMPLES`` (contacts x samples) on it shares them among Numba's threads (``prange``,
``docs/mhb.md``, "Threads in the AFT").  Per case (2D or 3D contacts, ``H``, ``S``, ``C``
contacts) this prints the time of one evaluation ``AFT(U, want_jac)`` [ms] with

* ``serial``: the one-thread kernel (``AFT(..., parallel=False)``, ``aft_eval``);
* ``par1``, ``par2``: the parallel kernel (``parallel=True``, ``aft_eval_parallel``) with 1 and 2
  Numba threads (``numba.set_num_threads``);
* ``auto``: what ``AFT.__call__`` chooses (``parallel=None``: the threshold) with 2 threads;

each with the Jacobian and without (``-nj``, the forces only), the best of ``--repeat`` runs of
``--evals`` evaluations, the modes interleaved in every repetition.  ``x2thr``: serial / par2 (with
the Jacobian); ``jac/nojac``: serial with / without the Jacobian.  The contacts are in stick-slip (2D: isotropic
``k = 20``, ``mu n`` a third of the stuck force amplitude; 3D: ``kn = 40``, a preload that lets a
quarter of them open during part of the cycle), with random harmonics (seeded).  Before the
table it checks that all the kernels give bit for bit the same forces (and, with the Jacobian, the
same ``dF`` and ``info``).  No assertions on time.

Threads: at most ``min(2, NUMBA_NUM_THREADS)``.  Machine load: the load average is printed.

Run::

    nice python benchmarks/bench_aft_threads.py
    nice python benchmarks/bench_aft_threads.py --contacts 1 2 4 8 16 --harmonics 5 --kinds 2d
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numba
import numpy as np

import smoke


def contacts_and_motion(C: int, d: int, H: int, seed: int = 0):
    """``C`` contacts (2D or 3D) in stick-slip and their displacement coefficients ``U`` (C, d, 2H + 1)."""
    from oscillator.model import ModalContact

    rng = np.random.default_rng(seed)
    k, mu = 20.0, 0.5
    M = 2 * H + 1
    U = np.zeros((C, d, M))
    U[:, :2, 1:3] = rng.normal(size=(C, 2, 2))                     # fundamental
    U[:, :2, 3:] = 0.05 * rng.normal(size=(C, 2, M - 3))           # higher harmonics
    amp = np.abs(U[:, :2, 1:3]).max(axis=(1, 2))
    cs = []
    for c in range(C):
        n = k * amp[c] / mu / 3.0
        if d == 2:
            cs.append(ModalContact(np.zeros((1, 2)), k, mu, n))
        else:
            kn = 40.0
            U[c, 2, 1:3] = rng.normal(size=2) * (n / kn) * (1.5 if c % 4 == 0 else 0.3)
            cs.append(ModalContact(np.zeros((1, 3)), k, mu, kn=kn, n0=n))
    return cs, U


def time_modes(aft, U, runs: dict, evals: int, repeat: int) -> dict:
    """Best time of one evaluation [ms] per ``(mode, want_jac)`` of ``runs`` (mode -> (``AFT.parallel``,
    threads)), the modes interleaved in every repetition (so that they see the same machine load)."""
    best = {}
    for _ in range(repeat):
        for mode, (parallel, nt) in runs.items():
            aft.parallel = parallel
            numba.set_num_threads(nt)
            for jac in (True, False):
                t = time.perf_counter()
                for _ in range(evals):
                    aft(U, jac)
                best[mode, jac] = min(best.get((mode, jac), np.inf), (time.perf_counter() - t) / evals * 1e3)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--contacts", type=int, nargs="+", default=[1, 4, 8, 16, 100, 300])
    ap.add_argument("--harmonics", type=int, nargs="+", default=[5, 7])
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--kinds", nargs="+", choices=["2d", "3d"], default=["2d", "3d"])
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--evals", type=int, default=0, help="evaluations per run (default: about 30 ms)")
    smoke.tiny(ap, contacts=[1, 3], harmonics=[2], samples=32, repeat=1, evals=1)
    args = ap.parse_args()

    from oscillator.balance import aft as A

    threads = min(2, numba.config.NUMBA_NUM_THREADS)
    print(f"load average {os.getloadavg()[0]:.2f} (2 cores); Numba threads up to {threads}; "
          f"PARALLEL_MIN_SAMPLES = {A.PARALLEL_MIN_SAMPLES} (contacts x S); S = {args.samples}")
    rows = []
    try:
        for kind in args.kinds:
            d = 2 if kind == "2d" else 3
            for H in args.harmonics:
                for C in args.contacts:
                    cs, U = contacts_and_motion(C, d, H)
                    aft = A.AFT(cs, H, args.samples)
                    runs = {"serial": (False, 1), "par1": (True, 1), "par2": (True, threads), "auto": (None, threads)}
                    ref = None
                    for mode, (parallel, nt) in runs.items():
                        aft.parallel = parallel
                        numba.set_num_threads(nt)
                        for jac in (True, False):
                            fhat, dF = aft(U, jac)                  # also compiles / loads the cache
                            out = {"fhat": fhat.copy(), "info": aft.info.copy()}
                            if jac:
                                out["dF"] = dF.copy()
                            ref = ref or out
                            if not all(np.array_equal(out[k], ref[k]) for k in out):
                                raise SystemExit(f"{kind} H={H} C={C}: {mode} jac={jac} differs from serial")
                    t0 = time.perf_counter()
                    aft(U)
                    ev = args.evals or max(1, int(0.03 / max(time.perf_counter() - t0, 1e-6)))
                    t = time_modes(aft, U, runs, ev, args.repeat)
                    rows.append((kind, H, C, t))
                    print(f"{kind} H={H} C={C:4d} done", flush=True, file=sys.stderr)
    finally:
        numba.set_num_threads(threads)
    cols = [(m, j) for j in (True, False) for m in ("serial", "par1", "par2", "auto")]
    print("\nms per AFT evaluation (bit for bit equal forces in every column)")
    print(f"{'kind':4} {'H':>2} {'C':>4} " + " ".join(f"{m + ('' if j else '-nj'):>9}" for m, j in cols)
          + f" {'x2thr':>6} {'jac/nojac':>9}")
    for kind, H, C, t in rows:
        sp = t["serial", True] / t["par2", True]
        jr = t["serial", True] / t["serial", False]
        print(f"{kind:4} {H:2d} {C:4d} " + " ".join(f"{t[c]:9.3f}" for c in cols) + f" {sp:6.2f} {jr:9.2f}")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
