"""What docs/fmu.md shows and states: its ``simulate_fmu`` example, fmpy's time stamps and
``step_size``, and the symptoms of a host without Python that misses a piece of the recipe.

The example is taken from docs/fmu.md (the code block after the marker
``<!-- test_docs_fmu: simulate_fmu -->``) and run as it stands in a folder
holding ``dist/FrictionContact2D.fmu``; its own assertions compare with
``contact.Contact2D.simulate`` shifted by one sample (1e-12 of max |f|: the
FMU runs the library's kernels on the same segments, measured 9e-15).  The
symptoms (the table "What each missing piece does") are reproduced with the
C host ``tests/fmu/c_host/host.c`` and with ``ecos``.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import contact
from _support import ssp_hosts as S
from _support.fmu import ROOT, ellipse, fmus  # noqa: F401 (session fixture)

DOC = ROOT / "docs" / "fmu.md"


def doc_block(marker: str) -> str:
    """The first fenced code block after ``<!-- test_docs_fmu: marker -->`` in docs/fmu.md."""
    text = DOC.read_text(encoding="utf-8")
    m = re.search(rf"<!-- test_docs_fmu: {re.escape(marker)} -->\s*```python\n(.*?)```", text, re.S)
    assert m, f"docs/fmu.md has no python block marked {marker!r}"
    return m.group(1)


@pytest.fixture()
def in_dist(fmus, tmp_path, monkeypatch):
    """A working folder with ``dist/FrictionContact2D.fmu`` (the session build)."""
    (tmp_path / "dist").mkdir()
    shutil.copy2(fmus["contact"], tmp_path / "dist" / "FrictionContact2D.fmu")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_simulate_fmu_example_runs_and_its_shift_is_the_one_stated(in_dist):
    scope: dict = {}
    exec(compile(doc_block("simulate_fmu"), str(DOC), "exec"), scope)
    f, f_lib, t = scope["f"], scope["f_lib"], scope["t"]
    scale = np.abs(f_lib).max()
    assert np.array_equal(f[0], f[1])                     # t_0 and t_1: both the response to u(t_0)
    assert np.abs(f[1:] - f_lib[:-1]).max() <= 1e-12 * scale
    unshifted = np.abs(f - f_lib).max() / scale           # the lag the docs quote: 1.2 % at 1 ms
    assert 0.005 < unshifted < 0.03
    assert t[1] - t[0] == pytest.approx(1e-3)


def test_simulate_fmu_ignores_step_size_for_co_simulation(in_dist):
    """``step_size=0.001`` leaves fmpy at the FMU's DefaultExperiment stepSize (0.01 s); the rows
    t_{k+1} still hold the response to u(t_k) (12 % of max |f| off unshifted on this path)."""
    import fmpy

    t = np.arange(0.0, 2.0 + 5e-4, 1e-3)
    u = np.column_stack([0.3 * np.cos(2 * np.pi * t), 0.1 * np.sin(2 * np.pi * t)])
    signal = np.array(list(zip(t, u[:, 0], u[:, 1])), dtype=[("time", float), ("u_x", float), ("u_y", float)])
    res = fmpy.simulate_fmu("dist/FrictionContact2D.fmu", stop_time=2.0, step_size=0.001, input=signal,
                            output=["f_x", "f_y"])
    assert len(res) == 201 and np.allclose(np.diff(res["time"]), 0.01, rtol=0, atol=1e-12)
    f = np.column_stack([res["f_x"], res["f_y"]])
    f_lib = -contact.Contact2D(20.0, 0.5, 5.0).simulate(u[::10])   # the input at the 0.01 s points
    scale = np.abs(f_lib).max()
    assert np.abs(f[1:] - f_lib[:-1]).max() <= 1e-12 * scale
    assert 0.08 < np.abs(f - f_lib).max() / scale < 0.16


# ------------------------------------------------------------ the recipe's missing pieces
@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    if S.libpython() is None:
        pytest.skip("this Python has no shared libpython")
    exe = tmp_path_factory.mktemp("c_host") / "host"
    subprocess.run([cc, "-O1", "-Wall", "-Werror", "-o", str(exe), str(ROOT / "tests" / "fmu" / "c_host" / "host.c"),
                    "-ldl", "-lm"], check=True)
    return exe


def _stdlib_without_packages(dest: Path) -> Path:
    """A PYTHONHOME with this interpreter's standard library and an empty site-packages: the
    packages are elsewhere, as a virtual environment's are for its base interpreter."""
    import sysconfig

    std = Path(sysconfig.get_paths()["stdlib"])
    lib = dest / std.relative_to(Path(sysconfig.get_config_var("installed_base")))
    lib.mkdir(parents=True)
    for p in std.iterdir():
        if p.name != "site-packages":
            (lib / p.name).symlink_to(p)
    (lib / "site-packages").mkdir()
    return dest


def test_host_without_each_piece_of_the_recipe(c_host, fmus, tmp_path):
    from fmpy import extract, read_model_description

    md = read_model_description(str(fmus["contact"]))
    d = Path(extract(str(fmus["contact"]), unzipdir=str(tmp_path / "fmu")))
    binary = d / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    u = ellipse(0.3, 0.1, 20, cycles=1)
    data = tmp_path / "path.txt"
    np.savetxt(data, np.column_stack([u, -contact.Contact2D(20.0, 0.5, 5.0).simulate(u)]), fmt="%.17g")
    recipe = S.python_host_environment()
    recipe.pop("LD_PRELOAD")                       # the host dlopens libpython itself

    def run(lib, env):
        return subprocess.run([str(c_host), str(lib), str(binary), md.guid, (d / "resources").as_uri(), str(data)],
                              capture_output=True, text=True, env=env, timeout=300)

    ok = run(S.libpython(), recipe)
    assert ok.returncode == 0 and ok.stdout.startswith(f"OK {len(u) - 1} steps"), ok.stderr
    libm = next((p for p in ("/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6",
                             "/lib64/libm.so.6") if os.path.isfile(p)), None)
    if libm is not None:                           # something else in libpython's place: nothing of Python
        p = run(libm, recipe)
        assert p.returncode == 3 and "undefined symbol: _Py" in p.stderr
    p = run(S.libpython(), dict(recipe, PYTHONHOME=str(tmp_path / "nowhere")))
    assert p.returncode == 1 and "No module named 'encodings'" in p.stderr
    assert "Fatal Python error: init_fs_encoding" in p.stderr
    home = _stdlib_without_packages(tmp_path / "home")
    p = run(S.libpython(), {k: v for k, v in dict(recipe, PYTHONHOME=str(home)).items() if k != "PYTHONPATH"})
    assert p.returncode == 4 and p.stderr.strip() == "host: fmi2Instantiate failed"
    p = run(S.libpython(), dict(recipe, PYTHONHOME=str(home)))       # PYTHONPATH puts them back
    assert p.returncode == 0, p.stderr


def test_ecos_without_the_recipe_crashes(fmus, tmp_path):
    """``ecos`` on the pythonfmu SSP: a segmentation fault without libpython or without the
    packages, nothing printed; the run with the whole recipe is tests/fmu/test_ssp.py's."""
    exe = S.ecos_binary(tmp_path)
    cmd = [str(exe), "simulate", "--path", str(fmus["ssp"]), "--stopTime", "0.01", "--stepSize", "0.002",
           "--noParallel", "--noCsv"]
    p = subprocess.run(cmd, capture_output=True, text=True, env={}, timeout=300, cwd=tmp_path)
    assert p.returncode == -11, (p.returncode, p.stdout[-500:], p.stderr[-500:])      # SIGSEGV
    recipe = S.python_host_environment()
    env = {k: v for k, v in dict(recipe, PYTHONHOME=str(_stdlib_without_packages(tmp_path / "home"))).items()
           if k != "PYTHONPATH"}
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300, cwd=tmp_path)
    assert p.returncode == -11, (p.returncode, p.stdout[-500:], p.stderr[-500:])
