#!/usr/bin/env python3
"""Cost of a coupled co-simulation step through fmpy, against the floor of two do-nothing FMUs.

The floor: two pythonfmu 0.7 FMUs with the same variables as
``FrictionContact2D`` and ``ModalOscillator2DOF`` whose ``do_step`` does
nothing and whose outputs are constants, driven by the very same master loop
(:func:`oscillator.cosim.cosimulate`, Gauss-Seidel, fixed number of periods).
Also prints the FMUs' instantiation times in fresh processes: cold (empty
Numba/package cache) and warm (second process).

Usage::

    python benchmarks/bench_cosim.py [--periods 20] [--repeat 3] [--dist DIR]

``--dist`` uses already built FMUs (default: build into a temporary folder).
``FRICTIONFMU_BENCH_SMOKE=1`` (``benchmarks/smoke.py``): two periods, one repetition, the
FMUs of the user cache (``fmu_src.dist.cached_build``) and the FMUs' runtime cache of the
environment, so "cold" is warm there and the figures measure nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import smoke  # noqa: E402

_DUMMY = '''
from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real, Integer, Boolean


class {name}(Fmi2Slave):
    """Does nothing: the floor of the co-simulation loop."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for v in {inputs!r}:
            setattr(self, v, 0.0)
            self.register_variable(Real(v, causality=Fmi2Causality.input))
        for v in {outputs!r}:
            setattr(self, v, 0.0)
            self.register_variable(Real(v, causality=Fmi2Causality.output))
        for v in {booleans!r}:
            setattr(self, v, False)
            self.register_variable(Boolean(v, causality=Fmi2Causality.output,
                                           variability=Fmi2Variability.discrete))
        for v in {params!r}:
            setattr(self, v, 0.0)
            self.register_variable(Real(v, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        for v in {ints!r}:
            setattr(self, v, 0)
            self.register_variable(Integer(v, causality=Fmi2Causality.parameter,
                                           variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        return True
'''


def build_dummies(out: Path) -> tuple[Path, Path]:
    from pythonfmu import FmuBuilder

    specs = {
        "NullContact": dict(inputs=["u_x", "u_y"], outputs=["f_x", "f_y", "dissipated_energy", "w_x", "w_y"],
                            booleans=["slipping"], params=["k_xx", "k_xy", "k_yy", "mu", "normal_load"], ints=[]),
        "NullOscillator": dict(inputs=["f_x", "f_y"], outputs=["x", "y", "v_x", "v_y"], booleans=[],
                               params=["m_1", "m_2", "f_1", "f_2", "zeta_1", "zeta_2", "phi_1x", "phi_1y",
                                       "phi_2x", "phi_2y", "Q_1", "Q_2", "alpha_1", "alpha_2", "frequency",
                                       "q0_1", "q0_2", "qd0_1", "qd0_2"], ints=["input_hold"]),
    }
    paths = []
    for name, spec in specs.items():
        src = out / f"{name.lower()}_null.py"
        src.write_text(_DUMMY.format(name=name, **spec))
        paths.append(Path(FmuBuilder.build_FMU(src, dest=out)))
        sys.path.remove(str(out)) if str(out) in sys.path else None
    return paths[0], paths[1]


def time_loops(pairs, periods: int, repeat: int) -> list:
    """Median wall time per coupled step [s] of cosimulate() for each (contact, oscillator) pair.

    The runs of the pairs are interleaved, so that a slow phase of the machine
    hits all of them alike.
    """
    from oscillator.cosim import FMUPair, cosimulate

    opened = [FMUPair(c, o) for c, o in pairs]
    try:
        for p in opened:
            cosimulate(5.0, 1.3, fmus=p, min_periods=2, max_periods=2)     # warm-up
        per = [[] for _ in opened]
        for _ in range(repeat):
            for i, p in enumerate(opened):
                r = cosimulate(5.0, 1.3, fmus=p, min_periods=periods, max_periods=periods)
                per[i].append(r.elapsed / r.steps)
    finally:
        for p in opened:
            p.close()
    return [statistics.median(x) for x in per]


_STARTUP = textwrap.dedent("""
    import sys, time, json
    t0 = time.perf_counter()
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    path = sys.argv[1]
    md = read_model_description(path)
    d = extract(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    t1 = time.perf_counter()
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="bench")
    fmu.instantiate()
    t2 = time.perf_counter()
    fmu.setupExperiment(startTime=0.0); fmu.enterInitializationMode(); fmu.exitInitializationMode()
    out = sys.argv[2]
    fmu.setReal([vr[sys.argv[3]]], [0.3]); fmu.doStep(0.0, 0.01); fmu.getReal([vr[out]])
    t3 = time.perf_counter()
    fmu.terminate(); fmu.freeInstance()
    print(json.dumps({"fmpy_import": t1 - t0, "instantiate": t2 - t1, "first_step": t3 - t2}))
""")


def startup(path: Path, cache: Path, inp: str, out: str) -> dict:
    env = dict(os.environ) if smoke.enabled() else dict(os.environ, FRICTIONFMU_CACHE_DIR=str(cache))
    p = subprocess.run([sys.executable, "-c", _STARTUP, str(path), out, inp], capture_output=True,
                       text=True, env=env, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--periods", type=int, default=20, help="periods per timed run (400 steps each)")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--dist", default=None, help="folder with the built FMUs (default: build them)")
    ap.add_argument("--warm-runs", type=int, default=3, help="warm start-up processes per FMU (default 3)")
    smoke.tiny(ap, periods=2, repeat=1, warm_runs=1)
    args = ap.parse_args(argv)
    import numba
    import numpy
    import pythonfmu

    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, numpy {numpy.__version__}, numba {numba.__version__}, "
          f"pythonfmu {pythonfmu.__version__}")
    with tempfile.TemporaryDirectory(prefix="bench_cosim_") as tmpd:
        tmp = Path(tmpd)
        if not smoke.enabled():
            os.environ["FRICTIONFMU_CACHE_DIR"] = str(tmp / "cache-loop")
        if args.dist:
            contact_fmu = Path(args.dist) / "FrictionContact2D.fmu"
            osc_fmu = Path(args.dist) / "ModalOscillator2DOF.fmu"
        elif smoke.enabled():
            from fmu_src.dist import cached_build

            paths = cached_build()
            contact_fmu, osc_fmu = paths["contact"], paths["oscillator"]
        else:
            import build_fmu

            paths = build_fmu.build_all(tmp / "dist")
            contact_fmu, osc_fmu = paths["contact"], paths["oscillator"]
        null_c, null_o = build_dummies(tmp)
        cold_c = startup(contact_fmu, tmp / "cache-start", "u_x", "f_x")
        warm_c = [startup(contact_fmu, tmp / "cache-start", "u_x", "f_x") for _ in range(args.warm_runs)]
        cold_o = startup(osc_fmu, tmp / "cache-start", "f_x", "x")
        warm_o = [startup(osc_fmu, tmp / "cache-start", "f_x", "x") for _ in range(args.warm_runs)]
        t_null, t_real = time_loops([(null_c, null_o), (contact_fmu, osc_fmu)], args.periods, args.repeat)

    def fmt(d):
        return (f"instantiate {d['instantiate']:.3f} s, + init and first step {d['first_step']:.3f} s "
                f"(fmpy import {d['fmpy_import']:.3f} s)")

    def med(ds):
        return {k: statistics.median(d[k] for d in ds) for k in ds[0]}

    print("| quantity | value |")
    print("|---|---|")
    print(f"| coupled step, FrictionContact2D + ModalOscillator2DOF (fmpy, Gauss-Seidel) | {1e6 * t_real:.1f} us |")
    print(f"| floor: two do-nothing pythonfmu FMUs, same loop | {1e6 * t_null:.1f} us |")
    print(f"| ratio | {t_real / t_null:.2f} |")
    print(f"| FrictionContact2D, cold (empty cache) | {fmt(cold_c)} |")
    print(f"| FrictionContact2D, warm (median of {args.warm_runs} processes) | {fmt(med(warm_c))} |")
    print(f"| ModalOscillator2DOF, cold | {fmt(cold_o)} |")
    print(f"| ModalOscillator2DOF, warm | {fmt(med(warm_o))} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
