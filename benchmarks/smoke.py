"""Smoke mode of the benchmark scripts: tiny sizes and one repetition, so that none can rot.

With ``FRICTIONFMU_BENCH_SMOKE=1`` in the environment every ``benchmarks/bench_*.py`` runs
its whole code path on tiny sizes (one repetition) and prints its figures as usual, which
then measure nothing: ``tests/test_benchmarks.py`` runs each script so.  Without it nothing
changes.  A script calls :func:`tiny` on its argument parser before parsing: the tiny sizes
become the defaults, and options given on the command line still win.

Usage::

    FRICTIONFMU_BENCH_SMOKE=1 PYTHONPATH=. python benchmarks/bench_contact.py

Also the two helpers several scripts share: :func:`cpu_name` (the machine, for the printed
figures) and :func:`native_harness` (the native FMUs' build and load harness).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import sys
from pathlib import Path
from types import ModuleType

__all__ = ["ENV", "cpu_name", "enabled", "native_harness", "tiny"]

#: The environment variable that switches the smoke mode on (any value but "" and "0").
ENV = "FRICTIONFMU_BENCH_SMOKE"


def enabled() -> bool:
    """True in smoke mode (``$FRICTIONFMU_BENCH_SMOKE`` set, not ``0``)."""
    return os.environ.get(ENV, "") not in ("", "0")


def tiny(parser: argparse.ArgumentParser, **defaults) -> argparse.ArgumentParser:
    """In smoke mode, make ``defaults`` (option dest -> tiny value) the parser's defaults;
    otherwise leave it alone.  Returns ``parser``."""
    if enabled():
        unknown = set(defaults) - set(vars(parser.parse_known_args([])[0]))
        if unknown:
            raise ValueError(f"smoke defaults for options the parser does not have: {sorted(unknown)}")
        parser.set_defaults(**defaults)
    return parser


def cpu_name() -> str:
    """The CPU's model name (``/proc/cpuinfo``; else ``platform.processor()``)."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def native_harness() -> ModuleType:
    """``fmu_src/native/harness.py`` loaded as a module (builds and loads the native FMUs)."""
    path = Path(__file__).resolve().parents[1] / "fmu_src" / "native" / "harness.py"
    spec = importlib.util.spec_from_file_location("frictionfmu_native_harness", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod
