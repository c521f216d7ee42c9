#!/usr/bin/env python3
"""Memory of FMU instantiate/free cycles, valgrind on the native C host, cost of the hardened step kernels.

Issue 13 ("FMU"): the pythonfmu slaves kept every instance alive (``pin``), and the
contact's step kernel gave NaN for huge anisotropic increments.  Prints:

1. for each FMU (pythonfmu and native contact and oscillator): RSS growth over
   ``--cycles`` instantiate/free cycles after ``--warm`` warm-up cycles, each in a
   fresh process (``fmu_src/cycles.py``: half the cycles with a rejected
   ``fmi2DeSerializeFMUstate``; RSS after ``gc.collect()`` and ``malloc_trim``),
   with the number of slave instances still alive and the change of the slave
   module dict's reference count;
2. ``valgrind --leak-check=full`` of the C host's ``cycles`` command
   (``fmu_src/native/host/host.c``) on the native FMUs: definitely / indirectly /
   possibly lost bytes and the error count (``--valgrind N`` cycles; 0 skips);
3. ``contact_eval`` per call through Numba's dispatcher (what the pythonfmu slave
   calls each step) and in a compiled loop (the kernel alone, as the native FMU runs
   it), the kernel of this checkout against ``git show REV`` (default HEAD),
   interleaved, isotropic and anisotropic stick-slip, median and minimum of
   ``--repeat`` (the machine is shared: the minimum is the cleaner figure).

Usage::

    python benchmarks/bench_fmu_memory.py [--cycles 1000] [--warm 100] [--valgrind 200]
        [--repeat 7] [--rev HEAD] [--skip-memory]

``FRICTIONFMU_BENCH_SMOKE=1`` (``benchmarks/smoke.py``): 4 cycles after 2, valgrind over 2,
one repetition, the pythonfmu FMUs of the user cache (``fmu_src.dist.cached_build``).
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

import numpy as np

import smoke

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

def memory(args, tmp: Path) -> None:
    from fmu_src import builder
    from fmu_src.cycles import run_cycles
    from fmu_src.dist import cached_build

    py = cached_build() if smoke.enabled() else builder.build_pythonfmu(tmp / "pythonfmu")
    fmus = {"pythonfmu contact": py["contact"], "pythonfmu oscillator": py["oscillator"]}
    try:
        nat = smoke.native_harness().native_build()
        fmus.update({"native contact": nat["contact"], "native oscillator": nat["oscillator"]})
    except Exception as exc:  # no ziglang
        print(f"(native FMUs not built: {exc})")
    print(f"1. RSS growth over {args.cycles} instantiate/free cycles after {args.warm} warm-up cycles")
    for name, path in fmus.items():
        r = run_cycles(path, args.cycles, args.warm)
        print(f"   {name:22s} {r['growth'] / 2**20:6.2f} MB ({r['growth'] / args.cycles / 1024:5.2f} kB/cycle), "
              f"RSS {r['rss_before'] / 2**20:6.1f} MB, live instances {r['live']}, dict refs {r['dict_refs']:+d}")


def valgrind(args, tmp: Path) -> None:
    vg = shutil.which("valgrind")
    if not vg or args.valgrind <= 0:
        print("2. valgrind: skipped")
        return
    h = smoke.native_harness()
    nat = h.native_build()
    exe = h.compile_host(tmp)
    print(f"2. valgrind --leak-check=full, C host `cycles` x {args.valgrind}")
    for key in ("contact", "oscillator"):
        d = h.extracted(nat[key], tmp / key)
        from fmpy import read_model_description

        md = read_model_description(str(nat[key]))
        p = subprocess.run([vg, "--leak-check=full", "--show-leak-kinds=all", str(exe), "cycles", str(d),
                            md.coSimulation.modelIdentifier, md.guid, str(args.valgrind)],
                           capture_output=True, text=True, timeout=3600)
        err = p.stderr
        kinds = {k: re.search(rf"{k} lost: ([\d,]+) bytes", err) for k in ("definitely", "indirectly", "possibly")}
        summary = re.search(r"ERROR SUMMARY: (\d+) errors", err)
        lost = ", ".join(f"{k} {m.group(1) if m else 0} B" for k, m in kinds.items())
        print(f"   native {key:10s} exit {p.returncode}, {lost}, errors {summary.group(1) if summary else '?'}"
              f"{'' if 'All heap blocks were freed' not in err else ' (all heap blocks freed)'}")


def _kernels_at(rev: str, tmp: Path):
    """``contact._law_step_kernels`` of ``rev`` as module ``contact_<rev>._law_step_kernels``
    (every private module of ``contact/`` at ``rev`` copied, so that its relative imports resolve
    whichever modules the kernels of ``rev`` are split into)."""
    pkg = f"contact_{re.sub(r'[^0-9A-Za-z]', '_', rev)}"
    d = tmp / pkg
    d.mkdir()
    ls = subprocess.run(["git", "ls-tree", "--name-only", rev, "contact/"], cwd=ROOT, capture_output=True,
                        text=True, check=True)
    for name in (Path(x).name for x in ls.stdout.split()):
        if not (name.startswith("_") and name.endswith(".py")) or name == "__init__.py":
            continue
        p = subprocess.run(["git", "show", f"{rev}:contact/{name}"], cwd=ROOT, capture_output=True, text=True)
        if p.returncode == 0:
            (d / name).write_text(p.stdout)
    mod = types.ModuleType(pkg)
    mod.__path__ = [str(d)]
    sys.modules[pkg] = mod
    import importlib

    return importlib.import_module(f"{pkg}._law_step_kernels")


def kernels(args, tmp: Path) -> None:
    import contact._law_step_kernels as new

    old = _kernels_at(args.rev, tmp)
    rng = np.random.default_rng(1)
    th = np.linspace(0.0, 2 * np.pi * 5, 2001)
    cases = {"isotropic": (20.0, 0.0, 20.0), "anisotropic": (20.0, 5.0, 10.0)}
    print(f"3. contact_eval + commit per call through the dispatcher [us], median of {args.repeat} "
          f"(ellipse 0.3 x 0.1 m, 400 samples per cycle, mu n = 2.5 N); {args.rev} vs this checkout")
    for name, k in cases.items():
        u = np.column_stack([0.3 * np.cos(th), 0.1 * np.sin(th), np.full(th.size, 5.0)]) + 1e-9 * rng.random((
            th.size, 3))
        res = {"old": [], "new": []}
        final = {}
        for _ in range(args.repeat):
            for tag, K in (("old", old), ("new", new)):
                aux = np.zeros(K.AUX_LEN)
                K.contact_setup(np.array([*k, 0.5, 5.0]), aux)
                st = np.zeros(K.ST_LEN)
                st[6] = 2.5
                out = np.zeros(K.OUT_LEN)
                ev = K.contact_eval
                ev(aux, st, u[0], out)
                t0 = time.perf_counter()
                for row in u:
                    ev(aux, st, row, out)
                    st[0] = row[0]
                    st[1] = row[1]
                    st[2:] = out[6:]
                res[tag].append((time.perf_counter() - t0) / len(u) * 1e6)
                final[tag] = out[:6].copy()
        mo, mn = statistics.median(res["old"]), statistics.median(res["new"])
        assert np.array_equal(final["old"], final["new"]), final       # the same path, the same result
        print(f"   {name:12s} dispatcher  {args.rev}: median {mo:6.3f} min {min(res['old']):6.3f}   now: median "
              f"{mn:6.3f} min {min(res['new']):6.3f}   (ratio of minima {min(res['new']) / min(res['old']):5.3f})")
        # the kernel alone, as the native FMU's cfunc runs it: a compiled loop over the samples
        loops = {tag: _loop(K) for tag, K in (("old", old), ("new", new))}
        kres = {"old": [], "new": []}
        for _ in range(args.repeat):
            for tag, K in (("old", old), ("new", new)):
                aux = np.zeros(K.AUX_LEN)
                K.contact_setup(np.array([*k, 0.5, 5.0]), aux)
                loops[tag](aux, u, K.ST_LEN, K.OUT_LEN)
                t0 = time.perf_counter()
                for _ in range(20):
                    loops[tag](aux, u, K.ST_LEN, K.OUT_LEN)
                kres[tag].append((time.perf_counter() - t0) / (20 * len(u)) * 1e9)
        print(f"   {name:12s} kernel [ns] {args.rev}: median {statistics.median(kres['old']):6.1f} min "
              f"{min(kres['old']):6.1f}   now: median {statistics.median(kres['new']):6.1f} min "
              f"{min(kres['new']):6.1f}   (ratio of minima {min(kres['new']) / min(kres['old']):5.3f})")


def _loop(K):
    import numba

    ev = K.contact_eval

    @numba.njit
    def loop(aux, u, st_len, out_len):
        st = np.zeros(st_len)
        st[6] = 2.5
        out = np.zeros(out_len)
        for i in range(u.shape[0]):
            ev(aux, st, u[i], out)
            st[0] = u[i, 0]
            st[1] = u[i, 1]
            st[2:] = out[6:]
        return out[0]
    return loop


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--cycles", type=int, default=1000)
    p.add_argument("--warm", type=int, default=100)
    p.add_argument("--valgrind", type=int, default=200)
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--rev", default="HEAD")
    p.add_argument("--skip-memory", action="store_true")
    smoke.tiny(p, cycles=4, warm=2, valgrind=2, repeat=1)
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-fmu-memory-") as t:
        tmp = Path(t)
        if not args.skip_memory:
            memory(args, tmp)
            valgrind(args, tmp)
        kernels(args, tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
