"""Every benchmark script runs, in its smoke mode, so that none can rot (issue 19, item 6).

``FRICTIONFMU_BENCH_SMOKE=1`` (``benchmarks/smoke.py``) gives each ``benchmarks/bench_*.py``
tiny sizes and one repetition; each is run here as a subprocess of this checkout (as a user
runs it: ``PYTHONPATH=. python benchmarks/bench_x.py``) and must exit 0, print no traceback
and print its figures (a line of its table with a number where the figure stands).  The
figures themselves measure nothing at these sizes and are not checked.

The FMUs come from the session's caches: the pythonfmu build from ``$FRICTIONFMU_FMU_CACHE``
(``tests/conftest.py``), the native build from the harness's cache (``_support.native``,
skipped without the ``ziglang`` toolchain).  Heavy ones (``HEAVY``: a Numba compile of a
second copy of the kernels, zig linking an SSP variant, valgrind) are marked slow: they run,
tiny, with ``--runslow`` (CI).  Each case is a background job (``_support.background``): the
scripts run one after the other before their tests, on the core pytest leaves idle.
"""

from __future__ import annotations

import importlib.util
import os
import re
import sys
from pathlib import Path

import pytest

from _support import background
from _support.native import native_fmus  # noqa: F401 (session fixture)

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"

#: "script [arguments]" -> pattern of a figure line in its stdout
CASES = {
    "bench_ab.py": r"mhb_table1_n2 +[0-9.]+ +[0-9.]+ +[0-9.]+\n",
    "bench_aft_threads.py": r"\n2d +2 +3( +[0-9.]+){10}\n",
    "bench_contact.py": r"iso\s+stick\s+[0-9.]+\s+[0-9.]+",
    "bench_contact3d.py": r"target \(issue 14\).*worst [0-9.]+x",
    "bench_cosim.py": r"\| ratio \| [0-9.]+ \|",
    "bench_ellipse.py": r"full_slip_boundary\(a\) \[ms\]: a=1\.001: [0-9.]+",
    "bench_fmu3d.py": r"native: 3D / 2D = [0-9.]+",
    "bench_fmu3d_kernel.py": r"contact3d_eval: iso [0-9.]+, aniso [0-9.]+ ns/step",
    "bench_fmu_memory.py": r"kernel \[ns\] HEAD: median +[0-9.]+",
    "bench_journal.py": r"us_per_row: [0-9.]+",
    "bench_journal.py --mhb-freqs 20": r"valid: 49\n[\s\S]*us_per_row: [0-9.]+",
    "bench_limits.py": r"slowest of all: [0-9.]+ ms",
    "bench_mhb.py": r"2\.0 +[0-9.]+ +\d+ +[0-9.]+",
    "bench_mhb.py --contact3d": r"\n +1 +[0-9.]+ +\d+ +[0-9.]+ +\d+ +[0-9.]+",
    "bench_mhb.py --table": r"\| 2 \| [0-9.]+% \(",
    "bench_mhb_scale.py": r"\n +3x2 +modal +20 +15 +[0-9.]+ +\d+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +ok"
                          r"[\s\S]*modal vs contact: max relative difference [0-9.e+-]+"
                          r"[\s\S]*FE 4x4 +modal +\d+ +\d+ +[0-9.]+ .* ok",
    "bench_mhb_memory.py": r"\n +3 +2 +2 +2 +modal +15 +[0-9.]+ +[0-9.]+ +[0-9.]+ +ok",
    "bench_nlmode.py": r"\n +1 +[0-9.]+ +\d+ +True",
    "bench_native.py": r"libcosim, native pair +[0-9.]+ us",
    "bench_oscillator.py": r"stick-slip \(n = 5.0, 1.3 Hz\): kernel +[0-9.]+ M steps/s",
    "bench_report.py": r"surfaces --plot figure6.png --n 11 +[0-9.]+ s",
    "bench_stability.py": r"\| 3 \| 2 \| \d+ \| [0-9.]+ \| [0-9.]+ \| -?\d+ % \| 0 \|",
    "bench_sweep.py": r"\n +1 +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ True",
    "bench_table.py": r"values only +[0-9.]+ M/s",
}
#: scripts that need the native FMUs (the session's native build, or skipped)
NATIVE = {"bench_fmu3d.py", "bench_native.py"}
#: Smoke runs that still cost 10-30 s on a loaded 2-core machine (see the module docstring):
#: marked slow (CI runs them: they cannot rot)
HEAVY = {"bench_fmu_memory.py", "bench_native.py", "bench_contact3d.py"}


def test_every_script_has_a_smoke_case():
    scripts = {p.name for p in BENCH.glob("bench_*.py")}
    assert scripts == {k.split()[0] for k in CASES}
    assert HEAVY <= scripts and NATIVE <= scripts


def _smoke_job(case: str):
    """The background job of one case (``_support.background``): the script's smoke run, started
    before the first test (a native case after the session's native build, or not at all
    without the toolchain)."""
    script, *extra = case.split()

    def run(ctx):
        if script in NATIVE:
            if importlib.util.find_spec("ziglang") is None:
                return None                             # the test skips
            background.result("native")
        env = dict(ctx.environ, FRICTIONFMU_BENCH_SMOKE="1", MPLBACKEND="Agg",
                   PYTHONPATH=os.pathsep.join([str(ROOT), *filter(None, [ctx.environ.get("PYTHONPATH")])]))
        return ctx.run([sys.executable, BENCH / script, *extra], cwd=ROOT, env=env, timeout=600)

    background.job(f"smoke {case}", __file__, tests=(f"test_benchmark_smoke[{case}]",))(run)


for _case in sorted(CASES):
    _smoke_job(_case)


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow) if c.split()[0] in HEAVY else c
                                  for c in sorted(CASES)])
def test_benchmark_smoke(case, request):
    if case.split()[0] in NATIVE:
        request.getfixturevalue("native_fmus")           # built once per session, or skipped
    p = background.result(f"smoke {case}")
    assert p.returncode == 0, p.stderr[-3000:]
    assert "Traceback" not in p.stderr, p.stderr[-3000:]
    assert re.search(CASES[case], p.stdout), p.stdout[-3000:]


def _smoke_module():
    spec = importlib.util.spec_from_file_location("frictionfmu_bench_smoke", BENCH / "smoke.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_smoke_defaults_only_in_smoke_mode(monkeypatch):
    import argparse

    smoke = _smoke_module()

    def parser():
        ap = argparse.ArgumentParser()
        ap.add_argument("--n", type=int, default=10_000_000)
        ap.add_argument("--repeat", type=int, default=3)
        return ap

    monkeypatch.delenv(smoke.ENV, raising=False)
    assert vars(smoke.tiny(parser(), n=5, repeat=1).parse_args([])) == {"n": 10_000_000, "repeat": 3}
    monkeypatch.setenv(smoke.ENV, "0")
    assert not smoke.enabled()
    monkeypatch.setenv(smoke.ENV, "1")
    assert vars(smoke.tiny(parser(), n=5, repeat=1).parse_args([])) == {"n": 5, "repeat": 1}
    assert smoke.tiny(parser(), n=5).parse_args(["--n", "7"]).n == 7    # the command line wins
    with pytest.raises(ValueError, match="nn"):
        smoke.tiny(parser(), nn=5)
