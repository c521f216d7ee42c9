#!/usr/bin/env python3
"""Cost of the native FMUs (fmu_src/native/) beside the pythonfmu builds, in four hosts.

Prints, medians of ``--repeat`` runs (interleaved native / pythonfmu):

1. the C host (``fmu_src/native/host/host.c``), contact FMU, per step:
   2x ``fmi2SetReal`` (u_x, u_y) + ``fmi2DoStep`` + 2x ``fmi2GetReal`` (f_x, f_y)
   on a stick-slip ellipse (0.3 m x 0.1 m, 400 samples per cycle, the FMU's
   defaults k = 20 N/m, mu n = 2.5 N): native and pythonfmu (libpython
   preloaded), and their ratio (target: native <= 0.2 us, >= 100x faster);
2. the same kernel called directly from C, no FMI in between
   (``host/bench_kernel.c`` linked with the kernel object): the FMI overhead ratio;
3. the native pair in libcosim (libcosimpy, SSP at 1.25 Hz, 400 steps per
   period) per coupled step (target <= 10 us), and the pythonfmu pair;
4. the pair in our fmpy driver (``oscillator.cosimulate``, Jacobi and
   Gauss-Seidel) per coupled step, native and pythonfmu, and the ratio; the
   same Jacobi loop in the C host;
5. native ``fmi2Instantiate`` + ``fmi2SetupExperiment`` + initialization
   (+ ``fmi2FreeInstance``) per instance (target <= 1 ms).

Usage::

    python benchmarks/bench_native.py [--repeat 5] [--steps 1000000] [--libcosim-steps 100000]

The FMUs come from the cached native build (``fmu_src/native/harness.py``:
built on first use, a few minutes with all five platforms).  The SSP binds 1.25 Hz, which is
not the FMUs' default: its native oscillator is a variant linked for this machine's platform
(``fmu_src.native.build.ssp_variant``, what ``build-fmu --native`` uses).
``FRICTIONFMU_BENCH_SMOKE=1``: tiny sizes, one repetition (``benchmarks/smoke.py``).
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fmu_src" / "native"))
sys.path.insert(0, str(ROOT))

import harness as H  # noqa: E402
import smoke  # noqa: E402
from fmu_src import ssp as fmu_ssp  # noqa: E402
from fmu_src.dist import host_platform  # noqa: E402


def libpython():
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    for d in filter(None, [sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LIBPL")]):
        for n in filter(None, [sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LDLIBRARY")]):
            if (Path(d) / n).is_file():
                return Path(d) / n
    return None


def python_env(cache: Path) -> dict:
    site = [p for p in sys.path if p.endswith("site-packages") and os.path.isdir(p)]
    return dict(os.environ, PYTHONHOME=sys.base_prefix, PYTHONPATH=os.pathsep.join(site),
                FRICTIONFMU_CACHE_DIR=os.environ.get("FRICTIONFMU_CACHE_DIR") or str(cache))


def _number(out: str) -> float:
    return float(re.match(r"\s*([0-9.eE+-]+)", out).group(1))


def run(cmd, env=None) -> float:
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, env=env if env is not None else {})
    if p.returncode != 0:
        raise RuntimeError(f"{cmd[0]} failed ({p.returncode}): {p.stderr[-2000:]}")
    return _number(p.stdout)


_LIBCOSIM = """
import os, sys, time
if sys.argv[3] != "all":
    os.sched_setaffinity(0, {int(sys.argv[3])})
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.ERROR)
ex = CosimExecution.from_ssp_file(sys.argv[1], step_size=2_000_000)
ex.step(10)
n = int(sys.argv[2])
t0 = time.perf_counter()
ex.step(n)
print(1e6 * (time.perf_counter() - t0) / n)
"""


def libcosim_step_us(ssp: Path, steps: int, cpu="all", env=None) -> float:
    """us per coupled step of libcosim's fixed-step master (a fresh process; ``cpu``: pin to one CPU)."""
    return run([sys.executable, "-c", _LIBCOSIM, ssp, steps, cpu], dict(os.environ) if env is None else env)


def fmpy_step_us(contact, osc, coupling: str, periods: int) -> float:
    import oscillator

    r = oscillator.cosimulate(5.0, 1.3, contact_fmu=contact, oscillator_fmu=osc, coupling=coupling,
                              min_periods=periods, max_periods=periods)
    return 1e6 * r.elapsed / r.steps


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def median(xs):
    return statistics.median(xs)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--steps", type=int, default=1_000_000, help="contact steps per C-host run (native)")
    p.add_argument("--periods", type=int, default=20, help="periods per fmpy-driver run")
    p.add_argument("--libcosim-steps", type=int, default=100_000,
                   help="coupled steps per libcosim run, native (pythonfmu: 1/25 of it)")
    p.add_argument("--init-runs", type=int, default=20_000, help="instances per bench-init run")
    smoke.tiny(p, repeat=1, steps=2000, periods=2, libcosim_steps=500, init_runs=20)
    args = p.parse_args(argv)
    nat = H.native_build()
    with tempfile.TemporaryDirectory(prefix="bench_native_") as tmpd:     # removed afterwards
        return _measure(args, nat, Path(tmpd))


def _measure(args, nat: dict, tmp: Path) -> int:
    """Build the hosts and the SSPs in ``tmp``, run each case ``args.repeat`` times, print the medians."""
    host = H.compile_host(tmp)
    kbench = H.compile_kernel_bench(tmp, nat["kernels"])
    ex = {k: (str(H.extracted(nat[k], tmp / k)), m, H.guid(nat[k]))
          for k, m in (("contact", "FrictionContact2D"), ("oscillator", "ModalOscillator2DOF"),
                       ("pythonfmu_contact", "FrictionContact2D"),
                       ("pythonfmu_oscillator", "ModalOscillator2DOF"))}
    lp = libpython()
    penv = python_env(tmp / "cache")
    variant = H.load_build().ssp_variant(nat["kernels"], targets=(host_platform(),))
    ssp_nat = fmu_ssp.build_ssp(tmp / "ssp-native", nat["contact"], nat["oscillator"], frequency=1.25,
                                variant=variant)
    ssp_py = fmu_ssp.build_ssp(tmp / "ssp-python", nat["pythonfmu_contact"], nat["pythonfmu_oscillator"],
                               frequency=1.25)
    py_steps = max(args.steps // 200, 2000)
    if lp is not None:      # warm the pythonfmu contact's Numba cache once
        run([host, "--preload", lp, "bench-contact", *ex["pythonfmu_contact"], 10], penv)
    res = {k: [] for k in ("nat", "py", "kern", "lc_nat", "lc_nat1", "lc_py", "fj_nat", "fj_py", "fg_nat", "fg_py",
                           "host_pair", "init_c", "init_o")}
    for _ in range(args.repeat):
        res["nat"].append(run([host, "bench-contact", *ex["contact"], args.steps]))
        res["kern"].append(run([kbench, args.steps]))
        if lp is not None:
            res["py"].append(run([host, "--preload", lp, "bench-contact", *ex["pythonfmu_contact"], py_steps], penv))
        res["host_pair"].append(run([host, "bench-pair", *ex["contact"], *ex["oscillator"], args.steps // 4]))
        res["init_c"].append(run([host, "bench-init", *ex["contact"], args.init_runs]))
        res["init_o"].append(run([host, "bench-init", *ex["oscillator"], args.init_runs]))
        res["lc_nat"].append(libcosim_step_us(ssp_nat, args.libcosim_steps))
        res["lc_nat1"].append(libcosim_step_us(ssp_nat, args.libcosim_steps, cpu=str(min(os.sched_getaffinity(0)))))
        res["lc_py"].append(libcosim_step_us(ssp_py, max(args.libcosim_steps // 25, 1), env=penv))
        res["fj_nat"].append(fmpy_step_us(nat["contact"], nat["oscillator"], "jacobi", args.periods))
        res["fj_py"].append(fmpy_step_us(nat["pythonfmu_contact"], nat["pythonfmu_oscillator"], "jacobi",
                                         args.periods))
        res["fg_nat"].append(fmpy_step_us(nat["contact"], nat["oscillator"], "gauss-seidel", args.periods))
        res["fg_py"].append(fmpy_step_us(nat["pythonfmu_contact"], nat["pythonfmu_oscillator"], "gauss-seidel",
                                         args.periods))
    m = {k: median(v) if v else float("nan") for k, v in res.items()}
    print(f"# {cpu_name()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, load average {os.getloadavg()[0]:.1f}; medians of {args.repeat}")
    print("C host, contact FMU, 2x setReal + doStep + 2x getReal:")
    print(f"  native                      {m['nat']:10.1f} ns/step   (target <= 200 ns)")
    print(f"  pythonfmu                   {m['py']:10.1f} ns/step   ratio {m['py'] / m['nat']:.0f}x")
    print(f"  kernel called from C        {m['kern']:10.1f} ns/step   FMI overhead ratio "
          f"{m['nat'] / m['kern']:.2f} ({m['nat'] - m['kern']:.0f} ns)")
    print("coupled step (Jacobi unless said):")
    print(f"  C host, native pair         {1e3 * m['host_pair']:10.1f} ns")
    print(f"  libcosim, native pair       {m['lc_nat']:10.2f} us        (target <= 10 us)")
    print(f"    the same pinned to 1 CPU  {m['lc_nat1']:10.2f} us        (libcosim's worker threads on one core)")
    print(f"  libcosim, pythonfmu pair    {m['lc_py']:10.2f} us        ratio {m['lc_py'] / m['lc_nat']:.0f}x")
    print(f"  fmpy driver, native         {m['fj_nat']:10.2f} us        pythonfmu {m['fj_py']:.2f} us, ratio "
          f"{m['fj_py'] / m['fj_nat']:.2f}")
    print(f"  fmpy driver, Gauss-Seidel   {m['fg_nat']:10.2f} us        pythonfmu {m['fg_py']:.2f} us, ratio "
          f"{m['fg_py'] / m['fg_nat']:.2f}")
    print("native fmi2Instantiate + setup + initialization + free:")
    print(f"  FrictionContact2D           {m['init_c']:10.2f} us        (target <= 1000 us)")
    print(f"  ModalOscillator2DOF         {m['init_o']:10.2f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
