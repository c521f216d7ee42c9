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


# ------------------------------------------------------------------ issue 19: checked before an FMU runs
from _support.contact3d_fmu import fmu3d, open3d  # noqa: E402,F401 (session fixture)
from _support.fmu import open_contact  # noqa: E402
from oscillator.cosim.fmus import check_contact_parameters, fmu_builds_of  # noqa: E402

# (k, mu, load, kn): kn None is FrictionContact2D; each within or just outside docs/fmu.md's limits
CONTACTS = [
    (20.0, 0.5, 5.0, None), (20.0, 0.5, 1e-320, None), (20.0, 0.5, 0.0, None), (20.0, 0.0, 5.0, None),
    (1e-301, 0.5, 5.0, None), (20.0, 1e300, 1e300, None), (1e300, 0.5, 1e-290, None),
    (20.0, 0.5, 1.0, 40.0), (20.0, 0.5, 5e-324, 40.0), (20.0, 0.5, 1.0, 5e-324), (20.0, 0.5, 0.0, 40.0),
    (20.0, 0.5, 1.0, 1e301), (1e300, 0.5, 1e-290, 40.0), (20.0, 1e300, 1e300, 40.0),
]


def _fmu_takes(path, k, mu, load, kn) -> bool:
    """Does the FMU itself pass fmi2ExitInitializationMode with these parameters?"""
    if kn is None:
        params = {"k_xx": k, "k_xy": 0.0, "k_yy": k, "mu": mu, "normal_load": load}
        s = open_contact(path, params, init=False)
    else:
        params = {"kt_xx": k, "kt_xy": 0.0, "kt_yy": k, "kn": kn, "mu": mu, "n0": load}
        s = open3d(path, params, init=False)
    try:
        s.fmu.exitInitializationMode()
        return True
    except Exception:
        return False
    finally:
        s.close()


@pytest.mark.parametrize("k, mu, load, kn", CONTACTS)
def test_contact_parameters_are_checked_as_the_fmu_checks_them(fmus, fmu3d, k, mu, load, kn):  # noqa: F811
    """Issue 19: `cosim --normal-load 1e-320` and a model with n0 or kn of 5e-324 reached the FMU,
    whose fmi2ExitInitializationMode failed (an FMICallException traceback). The driver now checks the
    contact before any FMU runs with the FMU's own setup kernel: it refuses exactly what the FMU
    refuses (reference: the pythonfmu FMU's fmi2ExitInitializationMode on the same parameters)."""
    takes = _fmu_takes(fmus["contact"] if kn is None else fmu3d, k, mu, load, kn)
    kk = [[k, 0.0], [0.0, k]]
    if takes:
        check_contact_parameters(kk, mu, load, kn=kn)
    else:
        name = "FrictionContact2D" if kn is None else "FrictionContact3D"
        with pytest.raises(FrictionInputError, match=f"the {name} FMU does not take this contact"):
            check_contact_parameters(kk, mu, load, kn=kn)


def test_each_fmu_build_is_reported(fmus, native_fmus):  # noqa: F811
    """Issue 19: a mixed pair was reported as one build ("pythonfmu"); `fmu_builds` gives each."""
    assert fmu_builds_of(native_fmus["contact"], fmus["oscillator"]) == {"contact": "native",
                                                                         "oscillator": "pythonfmu"}
    with FMUPair(native_fmus["contact"], fmus["oscillator"]) as p:
        assert p.fmu_build == "pythonfmu" and p.fmu_builds == {"contact": "native", "oscillator": "pythonfmu"}
    with FMUPair(native_fmus["contact"], native_fmus["oscillator"]) as p:
        assert p.fmu_build == "native" and p.fmu_builds == {"contact": "native", "oscillator": "native"}


def test_a_3d_fmu_in_the_2d_pair_is_refused(fmus, fmu3d):  # noqa: F811
    """Issue 19: `cosim --contact-fmu FrictionContact3D.fmu` on Table 1 was `KeyError: 'k_xx'`."""
    with pytest.raises(FrictionInputError, match="`contact_fmu` .* is a FrictionContact3D FMU .* the contact is 2D"):
        FMUPair(fmu3d, fmus["oscillator"])


@pytest.mark.parametrize("d", [2, 3])
def test_the_parameter_table_names_variables_of_the_pair(fmus, d):  # noqa: F811
    """``PARAMETERS`` (the model onto the FMUs' variables) names only parameters the FMUs of the pair
    of dimension ``d`` have (their model descriptions, causality "parameter"), with the start force
    ``f0_x, f0_y`` only when it is not zero; ``PAIRS[d]`` lists only variables they have."""
    from types import SimpleNamespace

    import numpy as np
    from fmpy import read_model_description

    from oscillator import ModalSystem
    from oscillator.cosim.fmus import PAIRS, fmu_parameters

    keys = {2: ("contact", "oscillator"), 3: ("contact3d", "oscillator3d")}[d]
    model = SimpleNamespace(d=d, system=ModalSystem.yang_menq(), mode_shape=np.ones((2, d)), k=np.eye(2),
                            kn=1.0, mu=0.5, load=1.0, freq_hz=1.0, q0=np.zeros(2), qd0=np.zeros(2),
                            f_start=np.zeros(2))
    for kind, key in zip(("contact", "oscillator"), keys):
        md = read_model_description(str(fmus[key]))
        params = {v.name for v in md.modelVariables if v.causality == "parameter"}
        names = {v.name for v in md.modelVariables}
        assert set(PAIRS[d].variables[kind]) <= names, kind
        at_rest = set(fmu_parameters(kind, model))
        assert at_rest <= params and not {"f0_x", "f0_y"} & at_rest, kind
        started = set(fmu_parameters(kind, SimpleNamespace(**{**vars(model), "f_start": np.array([1.0, 0.0])})))
        assert started <= params and started - at_rest == ({"f0_x", "f0_y"} if kind == "contact" else set())
    with FMUPair(fmus[keys[0]], fmus[keys[1]], three_d=d == 3) as p:
        assert p.d == d
    with pytest.raises(FrictionInputError, match=f"the contact is {d}D"):
        FMUPair(fmus[keys[0]], fmus[{2: "oscillator3d", 3: "oscillator"}[d]], three_d=d == 3)
