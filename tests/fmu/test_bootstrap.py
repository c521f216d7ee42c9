"""The slave bootstrap (fmu_src/_bootstrap.py): private packages, the per-user cache copy.

Two FMUs in one fmpy process must load only their own private packages
(never the installed ``contact``/``oscillator``/``pythonfmu``), from the
stable cache copy (where Numba's cache persists), and concurrent first starts
on an empty cache must all succeed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from _support.fmu import ROOT, fmus  # noqa: F401 (session fixture)

pytest.importorskip("fmpy")


_TWO_FMUS = textwrap.dedent("""
    import json, os, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    slaves = []
    for path in sys.argv[1:3]:
        md = read_model_description(path)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="i")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0); fmu.enterInitializationMode(); fmu.exitInitializationMode()
        slaves.append((fmu, {v.name: v.valueReference for v in md.modelVariables}))
    (a, va), (b, vb) = slaves
    a.setReal([va["u_x"]], [0.2]); f = a.getReal([va["f_x"]])[0]
    pk = sorted({m.split(".")[0] for m in sys.modules
                 if m.startswith("_frictionfmu_") and not m.endswith("_slave")})
    loaded = {p: os.path.dirname(sys.modules[p].__file__) for p in pk}
    print(json.dumps({"f": f, "packages": pk, "loaded": loaded,
                      "contact_in_modules": "contact" in sys.modules,
                      "scipy_linalg": "scipy.linalg" in sys.modules,
                      "pythonfmu": "pythonfmu" in sys.modules}))
    for fmu, _ in slaves:
        fmu.terminate(); fmu.freeInstance()
""")


def _run_two(fmus, cache, env_extra=None):
    env = dict(os.environ, FRICTIONFMU_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    env.update(env_extra or {})
    return subprocess.Popen([sys.executable, "-c", _TWO_FMUS, str(fmus["contact"]), str(fmus["oscillator"])],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=str(ROOT))


def test_unique_modules_and_cache_outside_extraction(fmus, tmp_path):
    """Both FMUs in one process: private packages only, loaded from the per-user cache copy."""
    cache = tmp_path / "cache"
    p = _run_two(fmus, cache)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    d = json.loads(out.strip().splitlines()[-1])
    assert d["f"] == pytest.approx(-0.5 * 5.0)       # slipping at mu*n (paper's k = 20 N/m)
    assert len(d["packages"]) == 2 and all("_fc2d_" in q or "_mo2d_" in q for q in d["packages"])
    assert not d["contact_in_modules"] and not d["pythonfmu"]
    for where in d["loaded"].values():
        assert Path(where).parent == cache
    nbi = list(cache.rglob("*.nbi"))
    assert nbi, "no Numba cache index in the cache folder"


def test_concurrent_first_start(fmus, tmp_path):
    """Several processes starting at once on an empty cache all succeed (atomic copy, Numba cache)."""
    cache = tmp_path / "cache"
    procs = [_run_two(fmus, cache) for _ in range(3)]
    results = [p.communicate(timeout=600) for p in procs]
    for p, (out, err) in zip(procs, results):
        assert p.returncode == 0, err
        assert json.loads(out.strip().splitlines()[-1])["f"] == pytest.approx(-2.5)
    assert not [q for q in cache.iterdir() if q.name.startswith(".")]   # no temporary leftovers
