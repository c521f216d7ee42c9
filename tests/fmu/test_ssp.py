"""YangMenq2DOF.ssp (pythonfmu FMUs) with non-default bindings in every host (fmu_src/ssp.py).

The SSP binds a normal load of 2 N and 1.25 Hz (the FMUs' defaults: 5 N,
1.3 Hz).  Its FMUs are variants that start with the bound values, so hosts
that ignore the bindings (fmpy's ``simulate_ssp``, fmu-manipulation-toolbox's
container) run the bound system too, and both parameter sets have one name
for ``ecos --parameterSet``.  In each host max |f| over the run must be
mu n = 0.5 * 2 N = 1 N, and the trajectory and amp_x those of our driver's
``coupling="jacobi"`` with the default FMUs and the load and frequency set
through FMI (the same scheme: every FMU steps with the previous outputs).
Tolerances: 1e-9 of max |x| where the host keeps double precision (libcosim:
time in integer nanoseconds, 2 ms exactly; fmpy and the container: time by
repeated addition, 1e-12 s off after 3200 steps), 1e-6 m where it is read
from ecos's CSV (6 decimals).  Hosts and the reference: tests/_support/ssp_hosts.py.
"""

from __future__ import annotations

import io
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from oscillator import ModalSystem, time_integrate
from oscillator.cosim import FMUPair, cosimulate
from _support import ssp_hosts as S
from _support.fmu import fmus  # noqa: F401 (session fixture)
from fmu_src import ssp as fmu_ssp

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


@pytest.fixture(scope="module")
def ssp(fmus, tmp_path_factory):
    return fmu_ssp.build_ssp(tmp_path_factory.mktemp("ssp"), fmus["contact"], fmus["oscillator"],
                              normal_load=S.LOAD, frequency=S.FREQ, steps_per_period=S.NPER,
                              periods=S.PERIODS)


@pytest.fixture(scope="module")
def ref(fmus):
    return S.jacobi_reference(fmus["contact"], fmus["oscillator"])


def _contents(path):
    with zipfile.ZipFile(path) as zf:
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
        inner = {n: zf.read(n) for n in zf.namelist() if n.endswith(".fmu")}
    return root, inner


def test_ssp_structure_and_bound_defaults(ssp, fmus, tmp_path):
    mod = fmu_ssp
    root, inner = _contents(ssp)
    assert set(inner) == {"resources/FrictionContact2D.fmu", "resources/ModalOscillator2DOF.fmu"}
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in root.iterfind(".//ssd:Connection", NS)}
    assert conns == {("oscillator", "x", "contact", "u_x"), ("oscillator", "y", "contact", "u_y"),
                     ("contact", "f_x", "oscillator", "f_x"), ("contact", "f_y", "oscillator", "f_y")}
    bound = {}
    for comp in root.iterfind(".//ssd:Component", NS):
        (pset,) = comp.iterfind(".//ssv:ParameterSet", NS)
        assert pset.get("name") == mod.PARAMETER_SET == "system_parameters"     # one name for ecos
        bound[comp.get("name")] = {p.get("name"): float(p.find("ssv:Real", NS).get("value"))
                                   for p in pset.iterfind(".//ssv:Parameter", NS)}
    assert bound == mod.bindings(S.LOAD, S.FREQ)
    assert bound["contact"]["normal_load"] == 2.0 and bound["oscillator"]["frequency"] == 1.25
    for comp, key, name in (("contact", "contact", "FrictionContact2D"), ("oscillator", "oscillator", "ModalOscillator2DOF")):
        model, starts, native = mod.fmu_defaults(io.BytesIO(inner[f"resources/{name}.fmu"]))
        assert model == name and not native
        assert {k: starts[k] for k in bound[comp]} == bound[comp]             # the variant's defaults
        assert mod.fmu_defaults(fmus[key])[1] != starts                          # dist/ keeps the paper's
        guid = ET.fromstring(zipfile.ZipFile(io.BytesIO(inner[f"resources/{name}.fmu"])).read(
            "modelDescription.xml")).get("guid")
        assert guid != ET.fromstring(zipfile.ZipFile(fmus[key]).read("modelDescription.xml")).get("guid")
        (tmp_path / name).mkdir()
        (tmp_path / name / f"{name}.fmu").write_bytes(inner[f"resources/{name}.fmu"])
        assert validate_fmu(str(tmp_path / name / f"{name}.fmu")) == []
    # at the FMUs' defaults the file holds the given FMUs themselves
    default = mod.build_ssp(tmp_path, fmus["contact"], fmus["oscillator"])
    _, same = _contents(default)
    assert same["resources/FrictionContact2D.fmu"] == fmus["contact"].read_bytes()
    assert same["resources/ModalOscillator2DOF.fmu"] == fmus["oscillator"].read_bytes()


def test_ssp_is_valid_with_omsimulators_annotation(ssp, fmus, tmp_path):
    """OMSimulator aborts on an SSP without its annotation (issue 19): present, with the step."""
    S.check_ssd(ssp, S.H)
    S.check_ssd(fmu_ssp.build_ssp(tmp_path, fmus["contact"], fmus["oscillator"]), 1.0 / (1.3 * 400))


def test_reference_slips_and_differs_from_the_defaults(ref):
    """The reference run is the bound system: slipping at mu n = 1 N (not the 2.5 N of the defaults)."""
    assert ref.cycles == S.PERIODS and ref.step_size == S.H
    assert abs(np.hypot(ref.f[:, 0], ref.f[:, 1]).max() - S.MU * S.LOAD) <= 1e-12 * S.MU * S.LOAD


def test_fmpy_simulate_ssp_runs_the_bound_system(ssp, ref):
    S.check(S.run_fmpy(ssp), ref, atol_x=1e-9 * np.abs(ref.x).max())


def test_libcosim_runs_the_bound_system(ssp, ref):
    S.check(S.run_libcosim(ssp), ref, atol_x=1e-9 * np.abs(ref.x).max())


def test_ecos_runs_the_pythonfmu_ssp_with_the_host_recipe(ssp, ref, tmp_path):
    """ecos (C++, no Python of its own) with libpython preloaded, PYTHONHOME and PYTHONPATH
    (docs/fmu.md), and the one parameter set name."""
    exe = S.ecos_binary(tmp_path)
    run, first = S.run_ecos(exe, ssp, tmp_path / "run", S.python_host_environment(), fmu_ssp.PARAMETER_SET)
    assert first["contact::normal_load[REAL]"] == S.LOAD and first["oscillator::frequency[REAL]"] == S.FREQ
    # the CSV's 6 decimals: x and each force component within 5e-7, |f| within sqrt(2) 5e-7
    S.check(run, ref, atol_x=1e-6, atol_f=1e-6)


def test_container_of_the_ssp_runs_the_bound_system(ssp, ref, tmp_path):
    S.check(S.run_container(ssp, tmp_path / "container"), ref, atol_x=1e-9 * np.abs(ref.x).max())


def test_jacobi_scheme_is_first_order(fmus):
    """libcosim's (and our ``coupling="jacobi"``) scheme, run until periodic, vs the second-order
    references: O(h), here 1.9 % at 1.25 Hz, 5 N, 400 steps per period (the force lags one step:
    a negative damping ~ k h / 2 against the modal damping 2 zeta omega m, largest near a
    resonance; 0.4 % at 1.3 Hz); Gauss-Seidel vs the library's time integration 0.5 %."""
    with FMUPair(fmus["contact"], fmus["oscillator"]) as pair:
        jac = cosimulate(5.0, 1.25, fmus=pair, steps_per_period=400, coupling="jacobi", tol=1e-5)
        gs = cosimulate(5.0, 1.25, fmus=pair, steps_per_period=400, tol=1e-5)
    ti = time_integrate(ModalSystem.yang_menq(), 5.0, 1.25)
    assert jac.success and gs.success
    assert abs(jac.amp_x / gs.amp_x - 1.0) < 3e-2
    assert abs(gs.amp_x / ti.amp_x - 1.0) < 5e-3


def test_with_starts_takes_only_finite_parameter_values():
    """The slaves' rule for ``_CONFIG["start"]`` (``fmi_common.with_starts``), on a small table."""
    from fmu_src.builder import with_starts

    table = [("u", "Real", "input", "continuous", None, 0.0, "m", None, None, ""),
             ("k", "Real", "parameter", "fixed", "exact", 20.0, "N/m", 0.0, None, ""),
             ("hold", "Integer", "parameter", "fixed", "exact", 1, None, 0, 1, "")]
    assert with_starts(table, None) == table and with_starts(table, {}) == table
    out = with_starts(table, {"k": 7.5, "hold": 0})
    assert [v[5] for v in out] == [0.0, 7.5, 0] and isinstance(out[2][5], int)
    assert [v[:5] + v[6:] for v in out] == [v[:5] + v[6:] for v in table]
    for bad, match in (({"u": 1.0}, "must name parameters"), ({"x": 1.0}, "must name parameters"),
                       ({"k": float("nan")}, "finite Real"), ({"k": "2"}, "finite Real"),
                       ({"hold": 0.5}, "finite Integer"), ({"k": True}, "finite Real")):
        with pytest.raises(ValueError, match=match):
            with_starts(table, bad)
