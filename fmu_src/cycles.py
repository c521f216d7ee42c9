"""Instantiate/free cycles of an FMU in a fresh process: memory and reference counts (never shipped).

Used by ``tests/fmu/test_hostile_fmu.py`` and ``benchmarks/bench_fmu_memory.py``
(issue 13: the pythonfmu slaves kept every instance alive).  One cycle, through
fmpy, on one loaded library: ``fmi2Instantiate``, ``fmi2SetupExperiment``,
initialization, one ``fmi2DoStep``, on every second cycle (``reject``) a
rejected ``fmi2DeSerializeFMUstate`` (a Python exception, i.e. an
``fmi2Fatal``, in the pythonfmu build), ``fmi2Terminate``,
``fmi2FreeInstance`` (the library stays loaded: fmpy's ``freeInstance``
would also unload it).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

__all__ = ["run_cycles"]

_SCRIPT = r"""
import gc, json, os, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path, n, warm, reject = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4] == "1"
md = read_model_description(path)
d = extract(path)
f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="cycles")
try:
    import ctypes
    _trim = ctypes.CDLL("libc.so.6").malloc_trim
except (OSError, AttributeError):
    _trim = None
def rss():
    gc.collect()
    if _trim is not None:
        _trim(0)        # give freed heap back: count what is kept, not malloc's free lists
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
def cycle(i):
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.doStep(0.0, 0.1)
    if reject and i % 2:
        try:
            f.deSerializeFMUstate(b"FFMU" + bytes(30))
        except Exception:
            pass
    f.terminate()
    f.fmi2FreeInstance(f.component)
for i in range(warm):
    cycle(i)
gc.collect()
slave = os.path.join(d, "resources", "slavemodule.txt")
mod = sys.modules.get(open(slave).read().strip()) if os.path.exists(slave) else None
cls = mod and next((v for v in vars(mod).values() if isinstance(v, type) and v.__module__ == mod.__name__), None)
refs0 = sys.getrefcount(mod.__dict__) if mod else 0
r0 = rss()
for i in range(n):
    cycle(i)
gc.collect()
live = sum(1 for o in gc.get_objects() if cls is not None and isinstance(o, cls))
print(json.dumps({"cycles": n, "warm_up": warm, "rss_before": r0, "growth": rss() - r0, "live": live,
                  "dict_refs": (sys.getrefcount(mod.__dict__) - refs0) if mod else 0}))
"""


def run_cycles(fmu: Path | str, n: int, warm: int = 30, *, reject: bool = True, timeout: float = 1800) -> dict:
    """Run ``warm`` then ``n`` cycles of ``fmu`` in a new Python process.

    Returns ``{"cycles", "warm_up", "rss_before", "growth", "live", "dict_refs"}``: RSS [bytes]
    after the warm-up and its growth over the ``n`` cycles (after ``gc.collect()``), the
    number of slave instances still alive at the end (pythonfmu builds; 0 for native ones),
    and the change of the reference count of the slave module's ``__dict__`` (pythonfmu 0.7's
    ``findClass`` releases one per instantiation that it never owned).
    """
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    p = subprocess.run([sys.executable, "-c", _SCRIPT, str(fmu), str(int(n)), str(int(warm)),
                        "1" if reject else "0"], capture_output=True, text=True, timeout=timeout, env=env)
    if p.returncode != 0:
        raise RuntimeError(f"the cycles of {fmu} failed (exit {p.returncode}): {p.stderr[-2000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])
