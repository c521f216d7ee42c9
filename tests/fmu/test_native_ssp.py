"""The native SSP (``build_native``'s ``YangMenq2DOF.ssp``) with non-default bindings in every host.

The SSP binds 2 N and 1.25 Hz (the FMUs' defaults: 5 N, 1.3 Hz); its FMUs are
native variants with those defaults (``fmu_src.native.build.ssp_variant``:
the pythonfmu variant's model description, the generated variable header's
start values).  In fmpy's ``simulate_ssp``, libcosim, ``ecos`` (no Python, an
empty environment) and fmu-manipulation-toolbox's container, max |f| over the
run must be mu n = 1 N and the trajectory and amp_x those of our driver's
``coupling="jacobi"`` with the default native FMUs and the load and frequency
set through FMI (tolerances as in test_ssp.py: 1e-9 of max |x| in double
precision, 1e-6 from ecos's 6-decimal CSV).  The driver with the native pair
equals the driver with the pythonfmu pair to 1e-9 (same kernels).

What each host does with the bindings themselves is measured on an SSP whose
FMUs keep their defaults and whose SSD binds 2 N, 1.25 Hz: libcosim applies
each component's first set, ecos the set named with ``--parameterSet`` (the
one name covers both components) and nothing without it, fmpy nothing.
"""

from __future__ import annotations

import io
import re
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest

pytest.importorskip("ziglang")

from fmu_src import ssp as fmu_ssp  # noqa: E402
from fmu_src.dist import host_platform  # noqa: E402
from _support import ssp_hosts as S  # noqa: E402
from _support.native import harness  # noqa: E402

H = harness()


@pytest.fixture(scope="module")
def nat():
    if host_platform() is None:
        pytest.skip("no native build for this platform")
    return H.native_build()


@pytest.fixture(scope="module")
def ssp(nat, tmp_path_factory):
    variant = H.load_build().ssp_variant(nat["kernels"], targets=(host_platform(),))
    return fmu_ssp.build_ssp(tmp_path_factory.mktemp("native_ssp"), nat["contact"], nat["oscillator"],
                             normal_load=S.LOAD, frequency=S.FREQ, steps_per_period=S.NPER,
                             periods=S.PERIODS, variant=variant)


@pytest.fixture(scope="module")
def ref(nat):
    return S.jacobi_reference(nat["contact"], nat["oscillator"])


@pytest.fixture(scope="module")
def unbound_defaults(nat, tmp_path_factory):
    """An SSP of the default native FMUs whose SSD binds ``LOAD``, ``FREQ`` (FMUs and bindings disagree)."""
    d = tmp_path_factory.mktemp("native_ssp_defaults")
    path = fmu_ssp.build_ssp(d, nat["contact"], nat["oscillator"], steps_per_period=S.NPER, periods=S.PERIODS)
    with zipfile.ZipFile(path) as zf:
        files = {n: zf.read(n) for n in zf.namelist()}
    ssd = files["SystemStructure.ssd"].decode()
    for name, old, new in (("normal_load", 5.0, S.LOAD), ("frequency", 1.3, S.FREQ)):
        pat = rf'(<ssv:Parameter name="{name}">\s*<ssv:Real value=")[^"]*(")'
        ssd, n = re.subn(pat, rf"\g<1>{new!r}\g<2>", ssd)
        assert n == 1
    files["SystemStructure.ssd"] = ssd.encode()
    out = d / "edited" / path.name
    out.parent.mkdir()
    with zipfile.ZipFile(out, "w") as zf:
        for n, data in files.items():
            zf.writestr(n, data)
    return out


def _guid(fmu) -> str:
    with zipfile.ZipFile(fmu) as zf:
        return ET.fromstring(zf.read("modelDescription.xml")).get("guid")


def test_native_ssp_holds_native_variants_with_the_bound_defaults(ssp, nat):
    with zipfile.ZipFile(ssp) as zf:
        inner = {n: zf.read(n) for n in zf.namelist() if n.endswith(".fmu")}
    bound = fmu_ssp.bindings(S.LOAD, S.FREQ)
    for comp, name in (("contact", "FrictionContact2D"), ("oscillator", "ModalOscillator2DOF")):
        data = inner[f"resources/{name}.fmu"]
        model, starts, native = fmu_ssp.fmu_defaults(io.BytesIO(data))
        assert model == name and native
        assert {k: starts[k] for k in bound[comp]} == bound[comp]
        assert _guid(io.BytesIO(data)) != _guid(nat[comp])
        assert any(n.startswith(f"binaries/{host_platform()}/") for n in zipfile.ZipFile(io.BytesIO(data)).namelist())


def test_native_ssp_is_valid_with_omsimulators_annotation(ssp):
    """The native SSP is what OMSimulator was seen to abort on (issue 19)."""
    S.check_ssd(ssp, S.H)


def test_native_fmus_need_a_variant_builder_for_other_bindings(nat, tmp_path):
    with pytest.raises(ValueError, match="native FMU.*variant="):
        fmu_ssp.build_ssp(tmp_path, nat["contact"], nat["oscillator"], normal_load=S.LOAD, frequency=S.FREQ)


def test_native_driver_equals_the_pythonfmu_driver(nat, ref):
    py = S.jacobi_reference(nat["pythonfmu_contact"], nat["pythonfmu_oscillator"])
    assert ref.fmu_build == "native" and py.fmu_build == "pythonfmu"
    scale = np.abs(ref.x).max()
    assert np.abs(py.x - ref.x).max() <= 1e-9 * scale and np.abs(py.y - ref.y).max() <= 1e-9 * scale


def test_fmpy_simulate_ssp_runs_the_native_bound_system(ssp, ref):
    S.check(S.run_fmpy(ssp), ref, atol_x=1e-9 * np.abs(ref.x).max())


def test_libcosim_runs_the_native_bound_system(ssp, ref):
    S.check(S.run_libcosim(ssp), ref, atol_x=1e-9 * np.abs(ref.x).max())


def test_ecos_runs_the_native_ssp_without_python_environment(ssp, ref, tmp_path):
    exe = S.ecos_binary(tmp_path)
    run, first = S.run_ecos(exe, ssp, tmp_path / "run", {}, fmu_ssp.PARAMETER_SET)
    assert first["contact::normal_load[REAL]"] == S.LOAD and first["oscillator::frequency[REAL]"] == S.FREQ
    S.check(run, ref, atol_x=1e-6, atol_f=1e-6)        # the CSV's 6 decimals


def test_container_of_the_native_ssp_runs_the_bound_system(ssp, ref, tmp_path):
    S.check(S.run_container(ssp, tmp_path / "container"), ref, atol_x=1e-9 * np.abs(ref.x).max())


def test_what_each_host_does_with_the_bindings(unbound_defaults, ref, tmp_path):
    """FMUs at their defaults (5 N, 1.3 Hz), SSD binding 2 N, 1.25 Hz: libcosim applies the
    bindings; ecos applies them with ``--parameterSet system_parameters`` (both components' sets
    by the one name) and not without; fmpy's ``simulate_ssp`` does not."""
    scale = np.abs(ref.x).max()
    S.check(S.run_libcosim(unbound_defaults), ref, atol_x=1e-9 * scale)
    ignored = S.run_fmpy(unbound_defaults)
    assert abs(ignored.max_force - S.MU * S.LOAD) > 0.1 and np.abs(ignored.x - ref.x).max() > 1e-3
    exe = S.ecos_binary(tmp_path)
    run, first = S.run_ecos(exe, unbound_defaults, tmp_path / "named", {}, fmu_ssp.PARAMETER_SET)
    assert first["contact::normal_load[REAL]"] == S.LOAD and first["oscillator::frequency[REAL]"] == S.FREQ
    S.check(run, ref, atol_x=1e-6, atol_f=1e-6)
    _, first = S.run_ecos(exe, unbound_defaults, tmp_path / "unnamed", {}, None)
    assert first["contact::normal_load[REAL]"] == 5.0 and first["oscillator::frequency[REAL]"] == 1.3
