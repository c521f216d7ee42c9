"""Which FMUs the report's co-simulation points run (oscillator/report/fmus.py).

Reference: the rules of the module docstring (native whenever it is built or can be built,
pythonfmu as the fallback where the toolchain is missing, the reason stated) and the builds'
model descriptions (``needsExecutionTool``).
"""

from __future__ import annotations

import shutil

import pytest

from _support.fmu import fmus  # noqa: F401 (session fixture)
from _support.native import native_dist, native_fmus, reuse_session_kernels  # noqa: F401 (session fixtures)
from contact import FrictionInputError
from oscillator.report import fmus as RF
from oscillator.report.reproduce import reproduce
from oscillator.report.sections import comparison_section


def test_given_directory_prefers_its_native_folder(native_dist):  # noqa: F811
    s = RF.stage_fmus(native_dist.parent, native_dist)
    assert s.build == "native" and s.contact == str(native_dist / "native" / "FrictionContact2D.fmu")
    assert "native/" in s.source
    s = RF.stage_fmus(native_dist.parent, native_dist, fmus="pythonfmu")
    assert s.build == "pythonfmu" and s.contact == str(native_dist / "FrictionContact2D.fmu")
    s = RF.stage_fmus(native_dist.parent, native_dist / "native")          # the native folder itself
    assert s.build == "native"


def test_given_pythonfmu_directory(fmus, tmp_path):  # noqa: F811
    d = fmus["contact"].parent
    s = RF.stage_fmus(tmp_path, d)
    assert s.build == "pythonfmu" and s.source == f"given directory {d}"
    with pytest.raises(FrictionInputError, match="`fmus` 'native'.*not native"):
        RF.stage_fmus(tmp_path, d, fmus="native")
    with pytest.raises(FrictionInputError, match=r"`fmus` must be one of 'auto', 'native', 'pythonfmu', got 'c'"):
        RF.stage_fmus(tmp_path, d, fmus="c")


def test_fallback_without_the_toolchain(tmp_path, monkeypatch, fmus):  # noqa: F811
    """No ziglang: the pythonfmu pair (found or built), copied into out/fmu/, and the report says why."""
    real = RF.importlib.util.find_spec
    monkeypatch.setattr(RF.importlib.util, "find_spec", lambda name, *a: None if name == "ziglang" else real(name, *a))
    monkeypatch.setenv("FRICTIONFMU_DIST", str(fmus["contact"].parent))
    s = RF.stage_fmus(tmp_path, None)
    assert s.build == "pythonfmu" and s.contact == str(tmp_path / "fmu" / "FrictionContact2D.fmu")
    assert (tmp_path / "fmu" / "FrictionContact2D.fmu").read_bytes() == fmus["contact"].read_bytes()
    assert "ziglang" in s.source and "not installed" in s.source
    with pytest.raises(FrictionInputError, match="`fmus` 'native'.*ziglang"):
        RF.stage_fmus(tmp_path, None, fmus="native")


@pytest.mark.slow     # a native build of its own (cache logic: tests/fmu/test_dist.py)
def test_native_from_the_user_cache(tmp_path, monkeypatch, fmus, native_fmus):  # noqa: F811
    """With the toolchain and no dist/: the native pair for this platform is built once into the
    user cache and copied into out/fmu/native/.  The build links its FMUs from the session
    build's kernel objects (``reuse_session_kernels``: where the FMUs come from is tested here,
    not the kernel compile), into a user cache of its own that holds a copy of the session's
    pythonfmu build (so the native build is made here whatever ran before, and nothing else is)."""
    if RF.host_platform() is None:
        pytest.skip("no native build for this platform")
    kernels = reuse_session_kernels(monkeypatch, native_fmus)
    monkeypatch.delenv("FRICTIONFMU_DIST", raising=False)
    cache = tmp_path / "user-cache"
    cache.mkdir(mode=0o700)
    build = fmus["contact"].parent                    # the session's pythonfmu build, as found there
    shutil.copytree(build, cache / build.name, symlinks=True)
    monkeypatch.setenv("FRICTIONFMU_FMU_CACHE", str(cache))
    monkeypatch.chdir(tmp_path)
    s = RF.stage_fmus(tmp_path / "out", None)
    assert s.build == "native" and s.contact == str(tmp_path / "out" / "fmu" / "native" / "FrictionContact2D.fmu")
    assert (tmp_path / "out" / "fmu" / "FrictionContact2D.fmu").is_file()          # the pythonfmu pair too
    assert "user cache" in s.source and str(tmp_path / "user-cache") in s.source
    assert [k[1] for k in kernels] == [(RF.host_platform(),)]     # built now, for this platform


def test_reproduce_checks_the_argument():
    with pytest.raises(FrictionInputError, match="`fmus` must be one of"):
        reproduce("unused-dir", fmus="fmpy")


def test_caption_states_the_build():
    class Comp:
        summary, cosim_rows = [], []

        def summary_table(self):
            return []

        def cosim_table(self):
            return []

    for build in ("native", "pythonfmu"):
        sec = comparison_section(Comp(), None, build)
        assert f"{build} FMUs" in sec.tables[-1].caption
