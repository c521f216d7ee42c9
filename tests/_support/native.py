"""The native FMUs (fmu_src/native/) for the tests of the co-simulation, sweep, CLI and report.

Import as ``from _support.native import native_fmus, native_dist`` (session fixtures: importing
them into a test module makes them available there).  :func:`reuse_session_kernels`: a test of
the build's plumbing (its stages, the user cache) links its FMUs from the session build's kernel
objects instead of compiling the kernels once more.  The FMUs come from the cached native build
of ``fmu_src/native/harness.py`` (``build.build_native_cached``, the same cache as
``tests/fmu/test_native_*.py``: ``$FRICTIONFMU_NATIVE_CACHE``, default
``~/.cache/frictionfmu/native-build``), built once per source digest, so a session builds at
most once (57-88 s with cold Numba and zig caches on 2 cores: a background job, ``_support.background``,
starts it before the first test) and reruns take no build time.  Without the native toolchain (the
``ziglang`` package) the tests that use them are skipped.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys
from pathlib import Path

import pytest

from _support import background

ROOT = Path(__file__).resolve().parents[2]

#: the session build in a process of its own (``build_native_cached``: a second caller waits for
#: the first one's build and then finds it)
_BUILD = ("import importlib.util, sys\n"
          "spec = importlib.util.spec_from_file_location('frictionfmu_native_harness', sys.argv[1])\n"
          "mod = importlib.util.module_from_spec(spec); spec.loader.exec_module(mod)\n"
          "mod.native_build()\n")


def harness():
    """``fmu_src/native/harness.py`` as a module (the name tests/fmu/test_native_*.py use)."""
    name = "frictionfmu_native_harness"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "fmu_src" / "native" / "harness.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


@background.job("native", __file__, fixture="native_fmus", rank=-1)     # first: the longest, needed early
def _native_build_job(ctx):
    """The session build, started before the first test (57-88 s with cold Numba and zig caches)."""
    if importlib.util.find_spec("ziglang") is None:
        return None
    return ctx.run([sys.executable, "-c", _BUILD, ROOT / "fmu_src" / "native" / "harness.py"], cwd=ROOT)


@pytest.fixture(scope="session")
def native_fmus():
    """The cached native build: ``contact``, ``oscillator``, ``ssp``, and the pythonfmu build of
    the same sources they were made from (``pythonfmu_contact``, ``pythonfmu_oscillator``)."""
    pytest.importorskip("ziglang")
    background.result("native")         # then found in the cache (a failed build fails again here)
    return harness().native_build()


@pytest.fixture(scope="session")
def native_dist(tmp_path_factory, native_fmus):
    """A ``dist/`` as ``python build_fmu.py --native`` writes it: the pythonfmu pair in ``dist/``,
    the native pair in ``dist/native/`` (copies of :func:`native_fmus`)."""
    dist = tmp_path_factory.mktemp("native-dist") / "dist"
    (dist / "native").mkdir(parents=True)
    for key, dest in (("pythonfmu_contact", dist), ("pythonfmu_oscillator", dist),
                      ("contact", dist / "native"), ("oscillator", dist / "native")):
        shutil.copy2(native_fmus[key], dest / Path(native_fmus[key]).name)
    return dist


def reuse_session_kernels(monkeypatch, native_fmus) -> list:
    """Make ``fmu_src.native.build.compile_kernels`` copy the kernel objects of the session build
    (``native_fmus["kernels"]``: all five platforms, compiled from these sources) instead of
    compiling the kernels in a fresh Numba process (about 20 s); everything after the kernels
    (the C glue linked per FMU and platform, the SSP variants) is still built.  For the tests of
    the build's plumbing; the kernel compile itself is the session build's (tests/fmu/).

    Returns the list of ``(out_dir, platforms)`` of the calls (the test can check it was used).
    """
    from fmu_src.native import build

    src = Path(native_fmus["kernels"])
    calls = []

    def copied(out_dir, platforms):
        out_dir = Path(out_dir)
        calls.append((out_dir, tuple(platforms)))
        shutil.copytree(src, out_dir, dirs_exist_ok=True)
        return json.loads((out_dir / "kernels.json").read_text())

    monkeypatch.setattr(build, "compile_kernels", copied)
    return calls
