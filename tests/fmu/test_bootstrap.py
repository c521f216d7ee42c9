"""The slave bootstrap (fmu_src/_bootstrap.py): private packages, the per-user cache copy.

Two FMUs in one fmpy process must load only their own private packages
(never the installed ``contact``/``oscillator``/``pythonfmu``), from the
stable cache copy (where Numba's cache persists), and concurrent first starts
on an empty cache must all succeed.
"""

from __future__ import annotations

import json
import os
import shutil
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


@pytest.fixture(scope="module")
def first_start(fmus, tmp_path_factory):  # noqa: F811
    """Both FMUs started in each of two processes at once on an empty cache (the first start, and
    two of them racing for the cache copy and Numba's cache): ``(cache, [their JSON lines])``."""
    cache = tmp_path_factory.mktemp("first-start") / "cache"
    procs = [_run_two(fmus, cache) for _ in range(2)]
    results = [p.communicate(timeout=600) for p in procs]
    for p, (_, err) in zip(procs, results):
        assert p.returncode == 0, err
    return cache, [json.loads(out.strip().splitlines()[-1]) for out, _ in results]


def test_unique_modules_and_cache_outside_extraction(first_start):
    """Both FMUs in one process: private packages only, loaded from the per-user cache copy."""
    cache, lines = first_start
    for d in lines:
        assert d["f"] == pytest.approx(-0.5 * 5.0)       # slipping at mu*n (paper's k = 20 N/m)
        assert len(d["packages"]) == 2 and all("_fc2d_" in q or "_mo2d_" in q for q in d["packages"])
        assert not d["contact_in_modules"] and not d["pythonfmu"]
        for where in d["loaded"].values():
            assert Path(where).parent == cache
    assert lines[0]["loaded"] == lines[1]["loaded"]          # the one copy, not one per process
    nbi = list(cache.rglob("*.nbi"))
    assert nbi, "no Numba cache index in the cache folder"


def test_concurrent_first_start(first_start):
    """Two processes starting at once on an empty cache both succeed (atomic copy, Numba cache), and
    leave no temporary folder behind."""
    cache, lines = first_start
    assert [d["f"] for d in lines] == [pytest.approx(-2.5)] * 2
    assert not [q for q in cache.iterdir() if q.name.startswith(".")]   # no temporary leftovers


# ---------------------------------------------------------------- issue 19, 5.8: planted code
_PLANT = "open(__import__('os').environ['PLANT_MARK'], 'w').write('ran')\n"


@pytest.fixture
def boot(fmus, tmp_path, monkeypatch):
    """The bootstrap as a module, set to the contact FMU's package (extracted to ``tmp_path/fmu``),
    its cache in ``tmp_path/cache``; returns ``(module, src, target)``."""
    import zipfile

    import fmu_src._bootstrap as mod

    with zipfile.ZipFile(fmus["contact"]) as zf:
        zf.extractall(tmp_path / "fmu")
    (manifest,) = (tmp_path / "fmu" / "resources").glob("*/MANIFEST")
    monkeypatch.setattr(mod, "_PKG", manifest.parent.name, raising=False)
    monkeypatch.setenv("FRICTIONFMU_CACHE_DIR", str(tmp_path / "cache"))
    return mod, str(manifest.parent), tmp_path / "cache" / manifest.parent.name


def test_copy_is_private_and_every_file_is_hashed(boot):
    mod, src, target = boot
    assert mod._stable_copy(src) == str(target)                      # the normal path
    assert (target.parent.stat().st_mode & 0o777) == 0o700 == (target.stat().st_mode & 0o777)
    listed = Path(src, "MANIFEST").read_text().splitlines()[1:]
    shipped = {str(p.relative_to(src)) for p in Path(src).rglob("*.py")}
    assert {line.split("  ", 1)[1] for line in listed} == shipped and "__init__.py" in shipped


@pytest.mark.parametrize("planted", ["__init__.py", "contact/_law_kernels.py", "evil.py"])
def test_planted_edit_beside_the_genuine_manifest_is_replaced(boot, planted):
    """An edited (or an extra) module beside the real MANIFEST: the copy fails its hashes and is
    replaced by a fresh one, so the planted code is never what gets imported."""
    mod, src, target = boot
    mod._stable_copy(src)
    p = target / planted
    p.write_text((p.read_text() if p.exists() else "") + _PLANT)
    assert Path(src, "MANIFEST").read_bytes() == (target / "MANIFEST").read_bytes()
    assert mod._stable_copy(src) == str(target)
    assert not (target / "evil.py").exists()
    for rel in ("__init__.py", "contact/_law_kernels.py"):
        assert (target / rel).read_bytes() == Path(src, rel).read_bytes()


def test_planted_init_never_runs_in_an_fmu(fmus, first_start, tmp_path):  # noqa: F811
    """End to end (the issue's report): an edited ``__init__.py`` in the cache copy beside its real
    MANIFEST, then the FMUs are instantiated: the edit does not run, the FMUs work.  The cache is a
    copy of the one :func:`first_start` made (the FMUs' first start, checked there)."""
    cache = tmp_path / "cache"
    shutil.copytree(first_start[0], cache, symlinks=True)
    assert len(list(cache.glob("_frictionfmu_*/__init__.py"))) == 2
    for init in cache.glob("_frictionfmu_*/__init__.py"):
        init.write_text(init.read_text() + _PLANT)
    mark = tmp_path / "ran"
    p = _run_two(fmus, cache, {"PLANT_MARK": str(mark)})
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert json.loads(out.strip().splitlines()[-1])["f"] == pytest.approx(-2.5) and not mark.exists()


@pytest.mark.parametrize("mode", [0o755, 0o777, 0o700])
@pytest.mark.parametrize("which", ["root", "copy"])
def test_folder_another_user_could_write_or_owns_is_refused(boot, monkeypatch, mode, which):
    mod, src, target = boot
    mod._stable_copy(src)
    folder = target.parent if which == "root" else target
    folder.chmod(mode)
    if mode == 0o700 and which == "root":                             # right mode, another owner
        monkeypatch.setattr(mod._os, "getuid", lambda: os.stat(folder).st_uid + 1)
    elif mode == 0o700:                                               # the copy inside: a real chown
        if os.geteuid() != 0:
            pytest.skip("chown to another uid needs root (CI runs as root)")
        os.chown(folder, 4242, -1)
    with pytest.raises(PermissionError, match=rf"refusing the FMU .* {folder}: a folder owned by uid "
                                              rf"{os.stat(folder).st_uid} with mode 0{mode:o}.*chmod 700"):
        mod._stable_copy(src)
    folder.chmod(0o700)
    if os.geteuid() == 0:
        os.chown(folder, 0, -1)
