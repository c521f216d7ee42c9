#!/usr/bin/env python3
"""Cost of the 3D contact FMU's step kernel alone (a script, not a test).

``contact._law3d_step_kernels.contact3d_eval`` plus the commit, in a jitted
loop (as the native FMU runs it, without the FMI and host overhead), on the
path of ``bench_fmu3d.py`` (an ellipse with 400 samples per cycle beyond the
stick range, opening about a quarter of each cycle; kt = 20 N/m isotropic or
[[20, 5], [5, 10]] N/m, kn = 40 N/m, mu = 0.5, n0 = 1 N).  Prints the minimum
over ``--repeat`` runs of ``--steps`` steps [ns/step].

A/B against another checkout (interleave the runs: the machine is shared)::

    for i in 1 2 3 4 5; do
        (cd /path/to/old && PYTHONPATH=. python /path/to/new/benchmarks/bench_fmu3d_kernel.py --label old)
        python benchmarks/bench_fmu3d_kernel.py --label new
    done
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from numba import njit

import contact._law3d_step_kernels as L
import smoke

_EVAL = L.contact3d_eval


@njit(cache=False)
def _loop(aux, st, u, out):
    acc = 0.0
    for i in range(u.shape[0]):
        _EVAL(aux, st, u[i], out)
        st[0] = u[i, 0]
        st[1] = u[i, 1]
        st[2] = u[i, 2]
        for j in range(4):
            st[3 + j] = out[9 + j]
        acc += out[0]
    return acc


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=15)
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--label", default="")
    smoke.tiny(p, repeat=1, steps=100)
    args = p.parse_args(argv)
    th = np.linspace(0.0, 2.0 * np.pi * args.steps / 400.0, args.steps + 1)
    u = np.ascontiguousarray(np.column_stack([0.08 * np.cos(th), 0.05 * np.sin(th),
                                              0.03 * np.sin(2.0 * th + 0.4)])[1:])
    res = []
    for kind, par in (("iso", [20.0, 0.0, 20.0, 40.0, 0.5, 1.0]), ("aniso", [20.0, 5.0, 10.0, 40.0, 0.5, 1.0])):
        aux = np.zeros(L.AUX_LEN)
        L.contact3d_setup(np.array(par), aux)
        best = float("inf")
        for _ in range(args.repeat):
            st, out = np.zeros(L.ST_LEN), np.zeros(L.OUT_LEN)
            t0 = time.perf_counter()
            _loop(aux, st, u, out)
            best = min(best, (time.perf_counter() - t0) / args.steps * 1e9)
        res.append(f"{kind} {best:.1f}")
    print(f"{args.label} contact3d_eval: {', '.join(res)} ns/step (min of {args.repeat})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
