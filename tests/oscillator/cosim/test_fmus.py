"""The FMU files of the co-simulation (oscillator.cosim.fmus): default paths of either build,
the build read from the model descriptions, the ``fmus`` argument.

Reference: the layout ``python build_fmu.py --native`` writes (the pythonfmu pair in ``dist/``,
the native pair in ``dist/native/``) and the builds' model descriptions (``needsExecutionTool``
``"true"`` for pythonfmu, ``"false"`` for native; docs/native.md).
"""

from __future__ import annotations

import gc
from pathlib import Path

import pytest

from _support.fmu import fmus  # noqa: F401 (session fixture)
from _support.native import native_dist, native_fmus  # noqa: F401 (session fixtures)
from contact import FrictionInputError
from oscillator.cosim import CONTACT_FMU, FMU_BUILDS, OSCILLATOR_FMU, FMUPair, FMUSlave, default_fmu_paths
from oscillator.cosim.fmus import check_fmu_build, fmu_build_of


def test_default_paths_of_either_build(tmp_path, monkeypatch):
    for d in (tmp_path / "dist", tmp_path / "dist" / "native"):
        d.mkdir(parents=True, exist_ok=True)
        (d / CONTACT_FMU).write_bytes(b"")
        (d / OSCILLATOR_FMU).write_bytes(b"")
    monkeypatch.setenv("FRICTIONFMU_DIST", str(tmp_path / "dist"))
    assert default_fmu_paths() == (tmp_path / "dist" / CONTACT_FMU, tmp_path / "dist" / OSCILLATOR_FMU)
    nat = tmp_path / "dist" / "native"
    assert default_fmu_paths(native=True) == (nat / CONTACT_FMU, nat / OSCILLATOR_FMU)
    assert default_fmu_paths(tmp_path / "dist", native=True) == (nat / CONTACT_FMU, nat / OSCILLATOR_FMU)
    assert default_fmu_paths(tmp_path / "other", native=True)[0] == tmp_path / "other" / "native" / CONTACT_FMU


@pytest.mark.parametrize("bad", ["Native", "fmpy", "", 1, ("native",)])
def test_fmus_argument_is_checked(bad):
    with pytest.raises(FrictionInputError) as exc:
        check_fmu_build(bad)
    msg = str(exc.value)
    assert "`fmus`" in msg and all(repr(b) in msg for b in FMU_BUILDS) and repr(bad) in msg
    with pytest.raises(FrictionInputError, match="`fmus`"):
        FMUPair(fmus=bad)
    assert check_fmu_build(None) == "pythonfmu"


def test_missing_native_fmus_say_how_to_build_them(tmp_path, monkeypatch):
    monkeypatch.setenv("FRICTIONFMU_DIST", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FrictionInputError, match="not found.*frictionfmu build-fmu --native"):
        FMUPair(fmus="native")


def test_pythonfmu_build_is_reported(fmus):  # noqa: F811
    assert fmu_build_of(fmus["contact"], fmus["oscillator"]) == "pythonfmu"
    with FMUPair(fmus["contact"], fmus["oscillator"]) as p:
        assert p.fmu_build == "pythonfmu"


def test_native_pair_from_the_default_dist(native_dist, monkeypatch):  # noqa: F811
    monkeypatch.setenv("FRICTIONFMU_DIST", str(native_dist))
    with FMUPair(fmus="native") as p:
        assert p.contact_path == native_dist / "native" / CONTACT_FMU and p.fmu_build == "native"
    with FMUPair() as p:
        assert p.contact_path == native_dist / CONTACT_FMU and p.fmu_build == "pythonfmu"
    # explicit paths win over the build's default folder, and the build is read from the files
    with FMUPair(native_dist / CONTACT_FMU, native_dist / OSCILLATOR_FMU, fmus="native") as p:
        assert p.fmu_build == "pythonfmu"
    # a mixed pair is not native
    assert fmu_build_of(native_dist / "native" / CONTACT_FMU, native_dist / OSCILLATOR_FMU) == "pythonfmu"
    assert fmu_build_of(Path(native_dist / "native" / CONTACT_FMU)) == "native"


def _rejected_step(slave: FMUSlave) -> None:
    """Initialize ``slave`` (a contact, default parameters) and have it log an error (step 0)."""
    f = slave.fmu
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    with pytest.raises(Exception):
        f.doStep(0.0, 0.0)


@pytest.mark.parametrize("build", FMU_BUILDS)
def test_log_messages_reach_their_own_instance_only(build, request, capsys):
    """fmpy's logger proxy has one process-wide logger: a logger per instance got every FMU's
    messages while it lived and dangled after (the next message of any FMU crashed the process)."""
    path = request.getfixturevalue("fmus" if build == "pythonfmu" else "native_fmus")["contact"]
    la, lb = [], []
    a, b = FMUSlave(path, "a", log=la), FMUSlave(path, "b", log=lb)
    try:
        _rejected_step(a)
        assert la and not lb
        assert la[-1][0] == 3 and "`communicationStepSize` must be > 0" in la[-1][1]
    finally:
        a.close()
        b.close()
    n = (len(la), len(lb))
    del a, b
    gc.collect()
    c = FMUSlave(path, "c")            # fmpy's default callbacks, logging off
    try:
        _rejected_step(c)
    finally:
        c.close()
    assert (len(la), len(lb)) == n
    if build == "native":              # logs errors with logging off too: printed by fmpy
        assert "communicationStepSize" in capsys.readouterr().out


def test_a_pair_that_never_ran_is_freed_without_fmi2_terminate(native_fmus, capsys):  # noqa: F811
    """FMI 2.0 allows only fmi2FreeInstance before initialization: no fmi2Terminate (which the
    native FMUs reject with an error message)."""
    with FMUPair(native_fmus["contact"], native_fmus["oscillator"]) as p:
        assert p.fmu_build == "native"
    assert "illegal call sequence" not in capsys.readouterr().out
