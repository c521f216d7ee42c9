"""fmu_src/dist.py: where the co-simulation finds FMUs, and the user cache that builds them once.

Reference: the rules of the module docstrings of ``fmu_src.dist`` and
``oscillator.cosim.fmus.default_fmu_paths`` (explicit folder, ``$FRICTIONFMU_DIST``, a
``./dist`` built from the current sources, else one build per version and source digest,
atomic and shared by concurrent processes).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

from _support.fmu import ROOT, fmus  # noqa: F401 (session fixture)
from contact import FrictionInputError
from fmu_src import builder, dist
from oscillator.cosim import default_fmu_paths

NAMES = ("FrictionContact2D.fmu", "ModalOscillator2DOF.fmu")


def copy_build(src: dict):
    """``builder.build_pythonfmu`` as a copy of the session's build ``src`` (the ``fmus`` fixture:
    ``dist.cached_build`` of the session's cache, a real build), file for file: for the tests of
    the cache's logic, where what the build writes does not matter (the build itself:
    tests/fmu/test_build_fmu.py); the SSP files are still written by ``build_all``."""
    def build(out_dir, *, normal_load_input: bool = False, stage=None) -> dict:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {}
        for key, (_, name, _) in builder.pythonfmu_files(normal_load_input).items():
            if stage is not None:
                stage(name)
            paths[key] = Path(shutil.copy2(src[key], out / name))
        return paths

    return build


@pytest.fixture
def copying(monkeypatch, fmus):  # noqa: F811
    """The pythonfmu builds of this test are copies of the session's (:func:`copy_build`)."""
    monkeypatch.setattr(builder, "build_pythonfmu", copy_build(fmus))


@pytest.fixture
def counting(monkeypatch, copying):
    """Count the pythonfmu builds (each a copy of the session's, :func:`copy_build`)."""
    calls = []
    real = builder.build_pythonfmu

    def wrapped(*a, **k):
        calls.append(a)
        return real(*a, **k)

    monkeypatch.setattr(builder, "build_pythonfmu", wrapped)
    return calls


def test_cache_builds_once_and_reuses(tmp_path, counting):
    first = dist.cached_build(cache=tmp_path)
    again = dist.cached_build(cache=tmp_path)
    assert len(counting) == 1 and first == again
    folder = first["contact"].parent
    assert folder.name == f"fmus-{builder.project_version()}-{builder.source_digest()}"
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.endswith(".lock")) == [folder.name]
    assert set(first) == {"contact", "oscillator", "contact_load_input", "ssp", "contact3d", "oscillator3d",
                          "ssp3d"}
    assert all(p.is_file() and p.parent == folder for p in first.values())
    rel = json.loads((folder / "paths.json").read_text())
    assert all(not Path(v).is_absolute() for v in rel.values())       # the folder may move


def test_key_follows_the_source_digest(tmp_path, counting, monkeypatch):
    a = dist.cached_build(cache=tmp_path)
    monkeypatch.setattr(builder, "source_digest", lambda root=builder.ROOT: "0123456789abcdef")
    b = dist.cached_build(cache=tmp_path)
    assert len(counting) == 2 and b["contact"].parent.name.endswith("-0123456789abcdef")
    assert a["contact"].is_file()                                      # the other build is kept


def test_broken_build_is_rebuilt(tmp_path, counting):
    paths = dist.cached_build(cache=tmp_path)
    paths["oscillator"].unlink()                       # e.g. a cleaned-up file
    again = dist.cached_build(cache=tmp_path)
    assert len(counting) == 2 and again["oscillator"].is_file()
    (again["contact"].parent / "paths.json").write_text('{"contact": "../../etc/passwd"}')
    third = dist.cached_build(cache=tmp_path)
    assert len(counting) == 3 and third["contact"].parent == again["contact"].parent


def test_failed_build_leaves_nothing(tmp_path, monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("the build failed on purpose")

    monkeypatch.setattr(builder, "build_pythonfmu", boom)
    with pytest.raises(RuntimeError, match="on purpose"):
        dist.cached_build(cache=tmp_path)
    assert [p.name for p in tmp_path.iterdir() if not p.name.endswith(".lock")] == []


_CONCURRENT = textwrap.dedent("""
    import json, shutil, sys, time
    from pathlib import Path
    sys.path.insert(0, sys.argv[1])
    from fmu_src import builder, dist
    src = json.loads(sys.argv[5])
    def real(out_dir, *, normal_load_input=False, stage=None):   # copy_build of the test module
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        return {k: Path(shutil.copy2(src[k], out / name))
                for k, (_, name, _) in builder.pythonfmu_files(normal_load_input).items()}
    def logged(*a, **k):
        with open(sys.argv[3], "a") as f:
            f.write("build\\n")
        return real(*a, **k)
    builder.build_pythonfmu = logged
    t_start = float(sys.argv[4])
    while time.time() < t_start:
        time.sleep(0.005)
    paths = dist.cached_build(cache=sys.argv[2])
    print(json.dumps({k: str(v) for k, v in paths.items()}))
""")


def test_concurrent_processes_build_once(tmp_path, fmus):  # noqa: F811
    """Three processes released at the same instant: one builds (a copy of the session's build,
    :func:`copy_build`), all get the same complete build."""
    import time

    log = tmp_path / "builds.log"
    src = json.dumps({k: str(v) for k, v in fmus.items()})
    start = time.time() + 4.0            # after the interpreters have started
    procs = [subprocess.Popen([sys.executable, "-c", _CONCURRENT, str(ROOT), str(tmp_path / "cache"), str(log),
                               str(start), src], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(3)]
    outs = [p.communicate(timeout=600) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1][-2000:] for o in outs]
    results = [json.loads(o[0].strip().splitlines()[-1]) for o in outs]
    assert results[0] == results[1] == results[2]
    assert log.read_text().count("build") == 1
    left = [p.name for p in (tmp_path / "cache").iterdir() if ".tmp-" in p.name]
    assert left == []


def _copy_pair(src: dict, dest: Path) -> Path:
    dest.mkdir(parents=True, exist_ok=True)
    for key, name in (("contact", NAMES[0]), ("oscillator", NAMES[1])):
        shutil.copy2(src[key], dest / name)
    return dest


def _with_guid(fmu: Path, guid: str) -> None:
    """Rewrite the GUID in ``fmu``'s model description (a build of other sources)."""
    with zipfile.ZipFile(fmu) as zf:
        items = {n: zf.read(n) for n in zf.namelist()}
    md = items["modelDescription.xml"].decode()
    old = md.split('guid="', 1)[1].split('"', 1)[0]
    items["modelDescription.xml"] = md.replace(old, guid).encode()
    with zipfile.ZipFile(fmu, "w") as zf:
        for n, data in items.items():
            zf.writestr(n, data)


def test_lookup_order(fmus, tmp_path, monkeypatch):  # noqa: F811
    """Explicit folder > $FRICTIONFMU_DIST > ./dist of the current sources > the user cache."""
    monkeypatch.delenv("FRICTIONFMU_DIST", raising=False)
    monkeypatch.chdir(tmp_path)
    cache = Path(os.environ["FRICTIONFMU_FMU_CACHE"])
    c, o = default_fmu_paths()                                   # no dist/: the session's cache
    assert c.parent.parent == cache and c.is_file() and o.is_file()
    here = _copy_pair(fmus, tmp_path / "dist")
    assert default_fmu_paths() == (here / NAMES[0], here / NAMES[1])
    _with_guid(here / NAMES[0], "{00000000-0000-0000-0000-000000000000}")   # stale: passed over
    c2, _ = default_fmu_paths()
    assert c2 == c
    monkeypatch.setenv("FRICTIONFMU_DIST", str(tmp_path / "elsewhere"))
    assert default_fmu_paths()[0] == tmp_path / "elsewhere" / NAMES[0]      # as is, even if missing
    assert default_fmu_paths(tmp_path / "given")[0] == tmp_path / "given" / NAMES[0]
    assert default_fmu_paths(tmp_path / "given", native=True)[0] == tmp_path / "given" / "native" / NAMES[0]


def test_failed_build_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.delenv("FRICTIONFMU_DIST", raising=False)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("FRICTIONFMU_FMU_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(builder, "build_pythonfmu", lambda *a, **k: (_ for _ in ()).throw(
        RuntimeError("zig: no such target")))
    with pytest.raises(FrictionInputError, match="building them failed: zig: no such target"):
        default_fmu_paths()


def test_cache_dir_follows_the_platform_conventions(monkeypatch, tmp_path):
    monkeypatch.setenv("FRICTIONFMU_FMU_CACHE", str(tmp_path / "x"))
    assert dist.cache_dir() == tmp_path / "x"
    monkeypatch.delenv("FRICTIONFMU_FMU_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    if sys.platform.startswith("linux"):
        assert dist.cache_dir() == tmp_path / "xdg" / "frictionfmu"


def test_cache_folders_are_private_and_others_refused(tmp_path, monkeypatch, copying):
    """Issue 19, 5.8: the cache root is made 0700; a root or build folder that another user could
    write (mode 0755/0777) or that another uid owns is refused, naming folder, owner, mode and fix,
    by ``cached_build`` and so by ``find_fmus``."""
    monkeypatch.delenv("FRICTIONFMU_DIST", raising=False)
    monkeypatch.chdir(tmp_path)
    root = tmp_path / "new" / "cache"
    monkeypatch.setenv("FRICTIONFMU_FMU_CACHE", str(root))
    c, _, _ = dist.find_fmus()                                        # the normal path
    build = c.parent
    assert (root.stat().st_mode & 0o777) == 0o700 == (build.stat().st_mode & 0o777)
    assert (root.parent.stat().st_mode & 0o777) == 0o700              # a missing parent too
    for folder in (root, build):
        for mode in (0o755, 0o777):
            folder.chmod(mode)
            with pytest.raises(PermissionError, match=rf"{folder}: a folder owned by uid {os.getuid()} with "
                                                      rf"mode 0{mode:o}.*chmod 700 {folder}"):
                dist.find_fmus()
            folder.chmod(0o700)
    assert dist.find_fmus()[0] == c
    if os.geteuid() == 0:                                             # CI runs as root: a real other owner
        os.chown(build, 4242, -1)
        with pytest.raises(PermissionError, match=rf"{build}: a folder owned by uid 4242 with mode 0700"):
            dist.find_fmus()
        os.chown(build, 0, -1)
    other = os.getuid() + 4242                                        # the folders now belong to another uid
    monkeypatch.setattr(os, "getuid", lambda: other)
    with pytest.raises(PermissionError, match=rf"{root}: a folder owned by uid {other - 4242} with mode 0700, "
                                              rf"but it must be a folder owned by you \(uid {other}\)"):
        dist.find_fmus()
