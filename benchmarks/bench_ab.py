"""A/B of the kernels in one run: this checkout against another one, interleaved (issue 22).

The kernel benchmarks of the other scripts time one checkout; a refactor of the kernels must be
compared with the code before it on the same machine load.  This script runs every case of
``--groups`` in separate worker processes of each checkout (``PYTHONPATH=<checkout>``, one
thread: ``OPENBLAS_NUM_THREADS=NUMBA_NUM_THREADS=1``), alternating the order ``base, new`` /
``new, base`` for ``--rounds`` rounds, and prints per case the best **process CPU time**
(``time.process_time``, which a loaded machine disturbs far less than the wall clock) of
``--repeat`` runs in every round, and the ratio new/base.  Each worker first runs every case once
(compile or load Numba's cache), so compilation is not timed.

The cases use only the public API that both checkouts have (the base may be an old commit):

* ``contact``: ``Contact2D.simulate_path`` (isotropic, anisotropic) and ``Contact3D.simulate_path``
  on seeded random paths (stick-slip and, in 3D, separation);
* ``table``: ``contact.table.df_table`` with and without derivatives;
* ``aft``: one ``AFT`` evaluation with its Jacobian, 2D and 3D contacts, ``H = 5``, ``S = 256``;
* ``mhb``: ``multi_harmonic_balance`` on Table 1 (the sweep of ``bench_mhb.py``, ``n = 2`` and
  ``10 N``, ``H = 5``);
* ``timeint``: ``time_integrate`` (Table 1, stick-slip) and ``time_integrate_contacts`` (the 3D
  benchmark ``table1_3d.json``).

No assertions: the figures are printed.  Make the base checkout with ``git worktree add --detach
/tmp/base <commit>``; its Numba cache is written into it.

Run::

    python benchmarks/bench_ab.py --base /tmp/base
    python benchmarks/bench_ab.py --base /tmp/base --groups contact table --rounds 6 --repeat 5
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import smoke

HERE = Path(__file__).resolve()
ROOT = HERE.parents[1]
GROUPS = ("contact", "table", "aft", "mhb", "timeint")


# --------------------------------------------------------------------------- the worker
def _cases(groups, small: bool) -> dict:
    """name -> callable, for the cases of ``groups`` (``small``: smoke sizes)."""
    import numpy as np

    rng = np.random.default_rng(22)
    cases = {}
    if "contact" in groups:
        from contact import Contact2D, Contact3D

        n = 2_000 if small else 200_000
        u2 = np.cumsum(rng.normal(scale=0.05, size=(n, 2)), axis=0)
        iso = Contact2D(20.0, 0.5, 2.0)
        aniso = Contact2D(np.array([[20.0, 5.0], [5.0, 10.0]]), 0.5, 2.0)
        u3 = np.column_stack([u2, 0.05 + 0.1 * np.sin(np.arange(n) * 0.01)])
        c3d = Contact3D(20.0, 40.0, 0.5, 1.0)
        cases["contact2d_iso_path"] = lambda: iso.simulate_path(u2)
        cases["contact2d_aniso_path"] = lambda: aniso.simulate_path(u2)
        cases["contact3d_iso_path"] = lambda: c3d.simulate_path(u3)
    if "table" in groups:
        from contact.table import df_table

        n = 10_000 if small else 1_000_000
        a = 10 ** rng.uniform(0.0, 3.0, n)
        b = a * rng.uniform(0.0, 1.0, n)
        cases["df_table_values"] = lambda: df_table(a, b)
        cases["df_table_derivatives"] = lambda: df_table(a, b, derivatives=True)
    if "aft" in groups:
        from oscillator.balance import aft as A
        from oscillator.model import ModalContact

        H, S = (2, 32) if small else (5, 256)
        M = 2 * H + 1
        for d in (2, 3):
            U = np.zeros((4, d, M))
            U[:, :2, 1:3] = rng.normal(size=(4, 2, 2))
            U[:, :2, 3:] = 0.05 * rng.normal(size=(4, 2, M - 3))
            cs = []
            for c in range(4):
                n0 = 20.0 * np.abs(U[c, :2, 1:3]).max() / 0.5 / 3.0
                if d == 2:
                    cs.append(ModalContact(np.zeros((1, 2)), 20.0, 0.5, n0))
                else:
                    U[c, 2, 1:3] = rng.normal(size=2) * (n0 / 40.0) * (1.5 if c == 0 else 0.3)
                    cs.append(ModalContact(np.zeros((1, 3)), 20.0, 0.5, kn=40.0, n0=n0))
            aft = A.AFT(cs, H, S)
            cases[f"aft{d}d_4contacts_jac"] = (lambda aft=aft, U=U: aft(U, True))
    if "mhb" in groups:
        import oscillator as o

        s = o.ModalSystem.yang_menq()
        f = o.frequency_grid(0.8, 1.7, 0.05 if small else 0.0025)
        H, S = (2, 32) if small else (5, 256)
        for n in (2.0, 10.0):
            cases[f"mhb_table1_n{n:g}"] = (lambda n=n: o.multi_harmonic_balance(s, n, f, harmonics=H, samples=S))
    if "timeint" in groups:
        import oscillator as o
        from oscillator.model.examples import example_path

        s = o.ModalSystem.yang_menq()
        per = 20 if small else 400
        cases["time_integrate_stickslip"] = lambda: o.time_integrate(s, 5.0, 1.3, min_periods=per,
                                                                    max_periods=per)
        s3 = o.ModalSystem.from_file(example_path("table1_3d.json"))
        c3 = s3.contacts[0].with_preload(1.0)
        cases["time_integrate_contacts_3d"] = lambda: o.time_integrate_contacts(
            s3, [c3], 1.05, min_periods=per // 4, max_periods=per // 4)
    return cases


def worker(groups, repeat: int, small: bool) -> None:
    """Print one JSON line: case -> best CPU time of ``repeat`` runs [s]."""
    cases = _cases(groups, small)
    for fn in cases.values():
        fn()
    best = {}
    for _ in range(repeat):
        for name, fn in cases.items():
            t = time.process_time()
            fn()
            best[name] = min(best.get(name, math.inf), time.process_time() - t)
    print(json.dumps(best))


# --------------------------------------------------------------------------- the driver
def run(checkouts: dict, groups, rounds: int, repeat: int, small: bool) -> dict:
    """name -> case -> best CPU time [s] over the rounds."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    names = list(checkouts)
    best = {n: {} for n in names}
    for r in range(rounds):
        for name in (names if r % 2 == 0 else names[::-1]):
            cmd = [sys.executable, str(HERE), "--worker", "--repeat", str(repeat), "--groups", *groups]
            p = subprocess.run(cmd, env=dict(env, PYTHONPATH=str(checkouts[name])), capture_output=True,
                               text=True, cwd=str(HERE.parent))
            if p.returncode != 0:
                raise SystemExit(f"{name} ({checkouts[name]}) failed:\n{p.stderr[-3000:]}")
            for case, v in json.loads(p.stdout.strip().splitlines()[-1]).items():
                best[name][case] = min(v, best[name].get(case, math.inf))
        print(f"round {r + 1}/{rounds} done", file=sys.stderr, flush=True)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", type=Path, help="the checkout to compare with (required, except in smoke mode)")
    ap.add_argument("--new", type=Path, default=ROOT, help="the checkout under test (default: this one)")
    ap.add_argument("--groups", nargs="+", choices=GROUPS, default=list(GROUPS))
    ap.add_argument("--rounds", type=int, default=4, help="interleaved rounds (default 4)")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per case and round (default 3)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    smoke.tiny(ap, rounds=1, repeat=1)
    args = ap.parse_args()
    if args.worker:
        worker(args.groups, args.repeat, smoke.enabled())
        return
    base = args.base if args.base is not None else (ROOT if smoke.enabled() else None)
    if base is None:
        ap.error("--base is required: the checkout to compare with")
    if not (base / "contact" / "__init__.py").is_file():
        ap.error(f"--base must be a frictionfmu checkout (contact/__init__.py), got {base}")
    print(f"A/B, process CPU time, best of {args.rounds} rounds x {args.repeat} runs, one thread "
          f"({smoke.cpu_name()}, load average {os.getloadavg()[0]:.2f})")
    print(f"base: {base}\nnew:  {args.new}")
    best = run({"base": base, "new": args.new}, args.groups, args.rounds, args.repeat, smoke.enabled())
    print(f"\n{'case':30s} {'base [ms]':>10s} {'new [ms]':>10s} {'new/base':>9s}")
    for case, b in best["base"].items():
        n = best["new"][case]
        print(f"{case:30s} {1e3 * b:10.2f} {1e3 * n:10.2f} {n / b:9.3f}")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
