"""FrictionContact2D.fmu in a C host with no Python interpreter of its own (tests/fmu/c_host/host.c).

The host (compiled here with the system C compiler, linked with libdl only)
dlopens libpython with RTLD_GLOBAL, then the FMU's binary; the FMU starts
the interpreter.  Reference values: ``contact.Contact2D.simulate`` on the
same path (force on the body), relative 1e-12.  The host must also exit
with status 0: pythonfmu 0.7's library aborted at exit with heap corruption
("free(): corrupted unsorted chunks" in scipy's libgfortran finalizer) until
``build_fmu.py`` patched its exit-time use-after-free (fmu_src/elfpatch.py);
the run is repeated because the unpatched failure was intermittent.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest

import contact
from _support.fmu import ROOT, ellipse, fmus  # noqa: F401 (session fixture)

HERE = Path(__file__).resolve().parent


def libpython() -> Path | None:
    """The shared libpython of this interpreter, or None (statically linked Python)."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    names = [sysconfig.get_config_var(k) for k in ("INSTSONAME", "LDLIBRARY")]
    dirs = [sysconfig.get_config_var(k) for k in ("LIBDIR", "LIBPL")]
    multiarch = sysconfig.get_config_var("MULTIARCH")
    if sysconfig.get_config_var("LIBDIR") and multiarch:
        dirs.append(os.path.join(sysconfig.get_config_var("LIBDIR"), multiarch))
    for d in filter(None, dirs):
        for n in filter(None, names):
            p = Path(d) / n
            if p.is_file():
                return p
    return None


def host_environment() -> dict:
    """What a Python-less host needs: the interpreter's home and the packages' folders."""
    env = dict(os.environ)
    env["PYTHONHOME"] = sys.base_prefix
    site = [p for p in sys.path if p.endswith("site-packages") and os.path.isdir(p)]
    env["PYTHONPATH"] = os.pathsep.join(site)
    return env


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    if libpython() is None:
        pytest.skip("this Python has no shared libpython (a C host cannot load it)")
    exe = tmp_path_factory.mktemp("c_host") / "host"
    subprocess.run([cc, "-O1", "-Wall", "-Werror", "-o", str(exe), str(HERE / "c_host" / "host.c"),
                    "-ldl", "-lm"], check=True)
    return exe


def test_c_host_steps_the_fmu_and_exits_cleanly(host, fmus, tmp_path):
    from fmpy import extract, read_model_description

    path = fmus["contact"]
    md = read_model_description(str(path))
    d = Path(extract(str(path), unzipdir=str(tmp_path / "fmu")))
    binary = d / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    # the paper's contact (FMU defaults: k = 20 N/m, mu = 0.5, n = 5 N): stick-slip ellipse
    u = ellipse(0.3, 0.1, 80, cycles=2)
    f_body = -contact.Contact2D(20.0, 0.5, 5.0).simulate(u)
    data = tmp_path / "path.txt"
    np.savetxt(data, np.column_stack([u, f_body]), fmt="%.17g")
    env = host_environment()
    for _ in range(3):
        p = subprocess.run([str(host), str(libpython()), str(binary), md.guid,
                            (d / "resources").as_uri(), str(data)],
                           capture_output=True, text=True, env=env, timeout=300)
        assert p.returncode == 0, f"exit status {p.returncode}\n{p.stdout}\n{p.stderr}"
        assert p.stdout.startswith(f"OK {len(u) - 1} steps"), p.stdout


def test_host_has_no_python_of_its_own(host):
    ldd = shutil.which("ldd")
    if ldd is None:
        pytest.skip("no ldd")
    out = subprocess.run([ldd, str(host)], capture_output=True, text=True).stdout
    assert "libpython" not in out


def test_shipped_library_has_the_exit_fix(fmus):
    """The FMU's Linux binary no longer runs finalizePythonInterpreter from .fini_array.

    fmu_src/elfpatch.py finds exactly one such destructor in pythonfmu's
    library; in the shipped binary it finds none (the slot points at _fini).
    """
    import zipfile

    sys.path.insert(0, str(ROOT / "fmu_src"))
    try:
        import elfpatch
    finally:
        sys.path.remove(str(ROOT / "fmu_src"))
    import pythonfmu

    original = (Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64" /
                "libpythonfmu-export.so").read_bytes()
    patched, _ = elfpatch.patch(original)          # applicable to pythonfmu's library
    for key in ("contact", "oscillator"):
        with zipfile.ZipFile(fmus[key]) as zf:
            name = [n for n in zf.namelist() if n.startswith("binaries/linux64/")][0]
            shipped = zf.read(name)
        assert shipped == patched
        with pytest.raises(elfpatch.PatchError, match="found 0"):
            elfpatch.patch(shipped)
