"""The installed package, as a new user has it: the wheel in a fresh virtual environment.

The wheel is built from this checkout and installed (not editable) into a new virtual
environment; the dependencies come from the environment running the tests (a ``.pth`` file
appends its site-packages *after* the new environment's own, so the installed ``frictionfmu``
wins and the checkout is never on ``sys.path``). Everything runs from an empty folder, with a
private FMU build cache, the session's private cache of the FMUs' package copies (see ``venv``)
and no ``$FRICTIONFMU_DIST``.

The environment and the long commands (the native build, the co-simulation with no paths, the
README's sweep example) are background jobs (``_support.background``): they start before the
first test, one after the other on the core pytest leaves idle, and each test checks its
command's result.

Reference: issue 12's user path: ``frictionfmu build-fmu``; ``frictionfmu cosim --json`` with
no FMU paths; the README's sweep example with no failed job; a sweep with a failing job exits 1.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from _support import background

ROOT = Path(__file__).resolve().parents[1]


def _run(cmd, cwd, env, timeout=900):
    return subprocess.run(cmd, cwd=str(cwd), env=env, capture_output=True, text=True, timeout=timeout)


def make_venv(base: Path, environ: dict, run=_run) -> dict:
    """The wheel of this checkout installed into a new virtual environment in ``base`` (the
    environment of its commands made from ``environ``); ``run(cmd, cwd, env)`` runs a command."""
    wheels = base / "wheels"
    env = {k: v for k, v in environ.items() if not k.startswith(("FRICTIONFMU_", "PYTHONPATH"))}
    env.update(PIP_NO_INPUT="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
    r = run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(ROOT)], base, env)
    if r.returncode != 0:       # no network for the isolated build: the installed setuptools
        r = run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                 str(wheels), str(ROOT)], base, env)
    assert r.returncode == 0, r.stderr[-3000:]
    (wheel,) = wheels.glob("frictionfmu-*.whl")
    v = base / "venv"
    r = run([sys.executable, "-m", "venv", "--without-pip", str(v)], base, env)
    assert r.returncode == 0, r.stderr[-2000:]
    py = v / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    site = Path(run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], base, env)
                .stdout.strip())
    parent = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "zz_parent_env.pth").write_text("\n".join(sorted(parent)) + "\n")
    # --ignore-installed: the parent environment's frictionfmu (visible through the .pth) must
    # not count as "already satisfied"
    r = run([str(py), "-m", "pip", "install", "--no-deps", "--ignore-installed", "-q", str(wheel)], base, env)
    assert r.returncode == 0, r.stderr[-3000:]
    work = base / "empty"
    work.mkdir()
    # both caches private (never ~/.cache/frictionfmu): the FMU builds of this environment's own, the
    # FMUs' package copies the session's (tests/conftest.py).  A copy is named by the hash of the
    # sources it ships, so the FMUs this package builds from the same sources use the copies (and
    # their Numba caches) the session's FMUs made, instead of compiling the same kernels cold again
    pkg_cache = environ.get("FRICTIONFMU_CACHE_DIR") or str(base / "pkg-cache")
    env = dict(env, FRICTIONFMU_FMU_CACHE=str(base / "cache"), FRICTIONFMU_CACHE_DIR=pkg_cache,
               MPLBACKEND="Agg",
               PATH=str(py.parent) + os.pathsep + env.get("PATH", ""))
    env.pop("VIRTUAL_ENV", None)
    return {"python": py, "bin": py.parent, "cwd": work, "env": env, "site": site, "cache": base / "cache"}


def _background_run(ctx):
    """:func:`_run` through a background job's killable ``ctx.run``."""
    return lambda cmd, cwd, env, timeout=900: ctx.run(cmd, cwd=cwd, env=env, timeout=timeout)


# the environment and the long commands run in it start before the first test, one after the
# other on the core pytest leaves idle (_support.background); each test checks its command's result.
# Rank 2: last, as their tests are the last of the suite
@background.job("venv", __file__, fixture="venv", rank=2)
def _venv_job(ctx):
    return make_venv(ctx.mktemp("install"), ctx.environ, _background_run(ctx))


@pytest.fixture(scope="module")
def venv():
    return background.result("venv")


def _cli(venv, *args, timeout=900):
    exe = venv["bin"] / ("frictionfmu.exe" if os.name == "nt" else "frictionfmu")
    return _run([str(exe), *args], venv["cwd"], venv["env"], timeout)


def test_the_installed_package_runs_from_the_wheel(venv):
    r = _run([str(venv["python"]), "-c", "import contact, oscillator, fmu_src; "
              "print(contact.__file__); print(oscillator.__file__); print(fmu_src.__file__)"],
             venv["cwd"], venv["env"])
    assert r.returncode == 0, r.stderr
    for line in r.stdout.split():
        assert Path(line).resolve().is_relative_to(venv["site"].resolve()), line
    for rel in ("fmu_src/native/glue.c", "fmu_src/native/contact.c", "fmu_src/native/build.py",
                "fmu_src/frictioncontact2d.py", "fmu_src/_bootstrap.py"):
        assert (venv["site"] / rel).is_file(), rel


def test_build_fmu_from_the_installed_package(venv):
    out = venv["cwd"] / "built"
    r = _cli(venv, "build-fmu", "--out", str(out), "--normal-load", "10", "--frequency", "1.2", "--json")
    assert r.returncode == 0, r.stderr[-3000:]
    d = json.loads(r.stdout)
    assert d["success"] and {"contact", "oscillator", "ssp"} <= set(d["files"])
    for p in d["files"].values():
        assert Path(p).is_file() and Path(p).parent == out
    assert not (venv["cwd"] / "dist").exists()


#: ``frictionfmu build-fmu ARGS`` run by the installed package's ``oscillator.cli.main`` (the console
#: script's entry point) with the native build's default platforms set to this machine's only
_CLI_ONE_PLATFORM = """
import sys
from fmu_src.dist import host_platform
from fmu_src.native import build
build.build_native.__kwdefaults__["targets"] = (host_platform(),)
from oscillator.cli import main
sys.exit(main(["build-fmu", *sys.argv[1:]]))
"""


@background.job("installed-native", __file__, tests=("test_build_fmu_native_from_the_installed_package",),
                rank=2)
def _installed_native_job(ctx):
    """``build-fmu --native`` in the environment, for this machine's platform: ``(out, process)``."""
    from fmu_src.dist import host_platform

    if importlib.util.find_spec("ziglang") is None or host_platform() is None:
        return None                     # the test skips
    venv = background.result("venv")
    out = venv["cwd"] / "built_native"
    return out, ctx.run([venv["python"], "-c", _CLI_ONE_PLATFORM, "--out", out, "--native", "--json"],
                        cwd=venv["cwd"], env=venv["env"])


@pytest.mark.slow     # a native build (one platform) from a cold package; the sources shipped: test above
def test_build_fmu_native_from_the_installed_package(venv):
    """``frictionfmu build-fmu --native`` of the installed package: its kernels compiled from the
    wheel's modules and linked with the wheel's C glue.  For this machine's platform only (the
    build's default platforms are set so, ``_CLI_ONE_PLATFORM``): the cross-compilation to all five
    platforms is tested on the session build (tests/fmu/test_native_build.py), the same code."""
    pytest.importorskip("ziglang")
    import zipfile
    from fmu_src.dist import host_platform

    target = host_platform()
    if target is None:
        pytest.skip("no native build for this platform")
    out, r = background.result("installed-native")
    assert r.returncode == 0, r.stderr[-3000:] + r.stdout[-3000:]
    d = json.loads(r.stdout)
    assert d["success"] and d["native"] is True
    for key in ("native_contact", "native_oscillator", "native_contact3d", "native_oscillator3d",
                "native_ssp", "native_ssp3d"):
        assert Path(d["files"][key]).is_file() and Path(d["files"][key]).parent == out / "native", key
    with zipfile.ZipFile(d["files"]["native_contact"]) as zf:
        libs = [n for n in zf.namelist() if n.startswith("binaries/")]
    suffix = {"linux64": ".so", "aarch64-linux": ".so", "win64": ".dll"}.get(target, ".dylib")
    assert libs == [f"binaries/{target}/FrictionContact2D{suffix}"]


@background.job("cosim-no-paths", __file__, tests=("test_cosim_without_fmu_paths",), rank=2)
def _cosim_job(ctx):
    """``frictionfmu cosim --json`` with no FMU paths, twice (the second finds the first's build)."""
    venv = background.result("venv")
    argv = [venv["bin"] / ("frictionfmu.exe" if os.name == "nt" else "frictionfmu"), "cosim", "--normal-load",
            "5", "--freq", "1.3", "--json"]
    return [ctx.run(argv, cwd=venv["cwd"], env=venv["env"]) for _ in range(2)]


def test_cosim_without_fmu_paths(venv):
    """No dist/, no paths: the FMUs are built once into the user cache, then run."""
    r, r2 = background.result("cosim-no-paths")
    assert r.returncode == 0, r.stderr[-3000:] + r.stdout[-2000:]
    d = json.loads(r.stdout)
    assert d["success"] is True and d["amp_x"] > 0
    assert Path(d["contact_fmu"]).resolve().is_relative_to(venv["cache"].resolve())
    assert json.loads(r2.stdout)["contact_fmu"] == d["contact_fmu"]          # reused


def _readme_sweep_example() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    (code,) = [b for b in blocks if "run_sweep" in b]
    return "\n".join(line[2:] if line.startswith("  ") else line for line in code.splitlines())


@background.job("readme-sweep", __file__, tests=("test_readme_sweep_example_has_no_failed_job",),
                rank=2)
def _readme_sweep_job(ctx):
    """The README's sweep example as a script in an empty folder of its own: ``(folder, process)``."""
    venv = background.result("venv")
    folder = venv["cwd"] / "readme"
    folder.mkdir()
    script = folder / "readme_sweep.py"
    script.write_text(_readme_sweep_example() + "\n    print('SUCCESS', res.success, res.n_failed)\n")
    return folder, ctx.run([venv["python"], script], cwd=folder, env=venv["env"])


def test_readme_sweep_example_has_no_failed_job(venv):
    folder, r = background.result("readme-sweep")
    assert r.returncode == 0, r.stderr[-3000:]
    assert "SUCCESS True 0" in r.stdout, r.stdout[-2000:]
    assert (folder / "sweep.parquet").is_file()


def test_sweep_with_a_failing_job_exits_1(venv):
    """One job fails at run time (time step beyond the integrator's stability limit with
    k = 1e6 N/m: tests/_support/sweep.py); the run keeps the other row, exits 1 and says why."""
    out = venv["cwd"] / "s.csv"
    r = _cli(venv, "sweep", "--normal-load", "5", "--freq", "1.2", "--kind", "timeint", "--k", "20", "1e6",
             "--steps-per-period", "64", "--out", str(out), "--serial", "--json")
    d = json.loads(r.stdout)
    assert r.returncode == 1, (r.returncode, r.stderr[-2000:])
    assert d["success"] is False and d["n_failed"] == 1 and d["message"].startswith("1 of 2 jobs failed")
    assert "steps_per_period" in d["message"] and "\n" not in d["message"]
    assert out.is_file()


def test_the_packaged_example_models_outside_the_source_tree(venv):
    """Issue 19: the report's section "Variable normal load and separation" was not run from an
    installed package (its model was looked up in the checkout's docs/examples/) while the report
    said "All checks passed".  The model files are package data: the installed package holds them,
    the report's benchmark model resolves inside it, and `frictionfmu examples` writes them."""
    for name in ("table1_3d.json", "table1_3d_modes.csv", "table1.json", "two_contacts.json"):
        assert (venv["site"] / "oscillator" / "model" / "example_files" / name).is_file(), name
    r = _run([str(venv["python"]), "-c", "from oscillator.report.normal_load import MODEL; "
              "from oscillator.model import ModalSystem; s = ModalSystem.from_file(MODEL); "
              "print(MODEL); print(s.contacts[0].is_3d)"], venv["cwd"], venv["env"])
    assert r.returncode == 0, r.stderr[-3000:]
    model, is3d = r.stdout.split()
    assert Path(model).resolve().is_relative_to(venv["site"].resolve()) and is3d == "True"
    r = _cli(venv, "examples", "--out", "examples", "--json")
    assert r.returncode == 0, r.stderr[-3000:]
    assert (venv["cwd"] / "examples" / "table1_3d.json").is_file()
