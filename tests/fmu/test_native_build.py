"""The native FMUs as files: modelDescription.xml, variable table, binaries of all five platforms.

* modelDescription.xml equals the pythonfmu build's except the GUID, the
  generation tool and the capability flags (needsExecutionTool false, ...);
* the C variable table is the pythonfmu build's (every variable answers with its
  type, every parameter with its start value);
* every platform's binary has the right format and architecture and exports
  the FMI 2.0 co-simulation functions (checked with lief: only linux64 can run
  here); the Linux binaries need only libc and libm, the Windows DLL only the
  Universal CRT functions of ``build.WIN64_IMPORTS``;
* the kernel objects reference nothing but C math functions, and the C
  files compute no physics (no math function calls);
* fmpy's validation and fmu-manipulation-toolbox's ``fmutool -check`` pass.
"""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

pytest.importorskip("ziglang")

from _support.native import harness

ROOT = Path(__file__).resolve().parents[2]
NATIVE = ROOT / "fmu_src" / "native"
H = harness()
B = H.load_build()
KEYS = ["contact", "oscillator", "contact_load_input", "contact3d", "oscillator3d"]
FMUS = [(key, f"pythonfmu_{key}") for key in KEYS]
CS_FUNCTIONS = sorted("""fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset fmi2GetReal
fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean fmi2SetString
fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize fmi2SerializeFMUstate
fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives
fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus
fmi2GetStringStatus""".split())


@pytest.fixture(scope="module")
def nat():
    return H.native_build()


def _md(path):
    with zipfile.ZipFile(path) as zf:
        return zf.read("modelDescription.xml")


def _flatten(root):
    out = {}
    for i, el in enumerate(root.iter()):
        out[(i, el.tag)] = dict(el.attrib)
    return out


@pytest.mark.parametrize("key, ref", FMUS)
def test_model_description_differs_only_in_guid_tool_and_flags(nat, key, ref):
    a = _flatten(ET.fromstring(_md(nat[ref])))
    b = _flatten(ET.fromstring(_md(nat[key])))
    assert a.keys() == b.keys()
    allowed = {"fmiModelDescription": {"guid", "generationTool"},
               "CoSimulation": {"needsExecutionTool", "canBeInstantiatedOnlyOncePerProcess",
                                "canHandleVariableCommunicationStepSize", "canGetAndSetFMUstate",
                                "canSerializeFMUstate"}}
    for k in a:
        diff = {n for n in a[k].keys() | b[k].keys() if a[k].get(n) != b[k].get(n)}
        assert diff <= allowed.get(k[1], set()), (k, diff)
    root = ET.fromstring(_md(nat[key]))
    cs = root.find("CoSimulation").attrib
    assert cs["needsExecutionTool"] == "false" and cs["canBeInstantiatedOnlyOncePerProcess"] == "false"
    assert cs["canHandleVariableCommunicationStepSize"] == cs["canGetAndSetFMUstate"] == "true"
    assert cs["canSerializeFMUstate"] == "true"
    assert root.get("guid") != ET.fromstring(_md(nat[ref])).get("guid")
    assert "native" in root.get("generationTool")
    # the rest of the file is byte for byte the pythonfmu build's
    strip = re.compile(rb'(guid|generationTool|needsExecutionTool|canBeInstantiatedOnlyOncePerProcess|'
                       rb'canHandleVariableCommunicationStepSize|canGetAndSetFMUstate|canSerializeFMUstate)="[^"]*"')
    assert strip.sub(b"", _md(nat[key])) == strip.sub(b"", _md(nat[ref]))


@pytest.mark.parametrize("key", KEYS)
def test_variable_table_is_the_pythonfmu_builds(nat, key):
    """The generated C table (``build.fmu_variables`` of the pythonfmu build) is the one in the
    native binary: each variable of the model description answers fmi2Get<its type> (glue.c refuses
    another type), each parameter with its start value, in value-reference order."""
    variables = B.fmu_variables(nat[f"pythonfmu_{key}"])
    svs = ET.fromstring(_md(nat[key])).find("ModelVariables")
    assert [v[0] for v in variables] == [sv.get("name") for sv in svs]
    s = H.Slave(nat[key])
    try:
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        get = {"Real": s.fmu.getReal, "Integer": s.fmu.getInteger, "Boolean": s.fmu.getBoolean}
        for vr, (name, kind, causality, _, _, start) in enumerate(variables):
            assert s.vr[name] == vr
            value = get[kind]([vr])[0]
            if causality == "parameter":
                assert value == start, (name, value, start)
    finally:
        s.close()


def _lief(path):
    import lief

    lief.logging.disable()
    return lief.parse(str(path))


def _binary_facts(b):
    import lief

    if isinstance(b, lief.ELF.Binary):
        return ("ELF", b.header.machine_type.name, sorted(s.name for s in b.exported_functions),
                list(b.libraries), sorted(s.name for s in b.imported_functions))
    if isinstance(b, lief.PE.Binary):
        return ("PE", b.header.machine.name, sorted(e.name for e in b.get_export().entries), list(b.libraries),
                sorted(f.name for lib in b.imports for f in lib.entries))
    return ("MachO", b.header.cpu_type.name, sorted(s.name.lstrip("_") for s in b.exported_functions),
            [lib.name for lib in b.libraries], sorted(s.name for s in b.imported_functions))


EXPECT = {"linux64": ("ELF", "X86_64", ".so"), "aarch64-linux": ("ELF", "AARCH64", ".so"),
          "win64": ("PE", "AMD64", ".dll"), "darwin64": ("MachO", "X86_64", ".dylib"),
          "aarch64-darwin": ("MachO", "ARM64", ".dylib")}


@pytest.mark.parametrize("platform", list(EXPECT))
@pytest.mark.parametrize("key", ["contact", "oscillator", "contact3d", "oscillator3d"])
def test_binaries_of_every_platform(nat, tmp_path, platform, key):
    pytest.importorskip("lief")
    fmt, arch, suffix = EXPECT[platform]
    model = B.native_files()[key][0]
    with zipfile.ZipFile(nat[key]) as zf:
        names = zf.namelist()
        assert sorted(n for n in names if n.startswith("binaries/")) == sorted(
            f"binaries/{p}/{model}{EXPECT[p][2]}" for p in EXPECT)
        path = tmp_path / f"{model}{suffix}"
        path.write_bytes(zf.read(f"binaries/{platform}/{model}{suffix}"))
    got_fmt, got_arch, exports, libs, imports = _binary_facts(_lief(path))
    assert (got_fmt, got_arch) == (fmt, arch)
    assert sorted(e for e in exports if e.startswith("fmi2")) == CS_FUNCTIONS
    assert not [e for e in exports if not e.startswith("fmi2") and e not in ("mh_dylib_header", "dso_handle")]
    assert not [i for i in imports if re.match(r"_?(Py|_Py|NRT_|numba_)", i)]       # nothing of Python
    if fmt == "ELF":
        assert sorted(libs) == ["libc.so.6", "libm.so.6"]
    elif fmt == "PE":                             # the Universal CRT only, no MinGW runtime (win64.c)
        assert set(lib.lower() for lib in libs) <= {f"{dll}.dll" for dll in B.WIN64_IMPORTS}, libs
        assert set(imports) <= {name for names in B.WIN64_IMPORTS.values() for name in names}, imports
        assert _lief(path).optional_header.addressof_entrypoint != 0
    else:
        assert [lib for lib in libs if not lib.startswith("@rpath/")] == ["/usr/lib/libSystem.B.dylib"]
        b = _lief(path)
        assert b.has_build_version and list(b.build_version.minos) == [11, 0, 0]
        if arch == "ARM64":                       # Apple silicon loads only signed code (ad hoc here)
            assert b.has_code_signature


def test_linux_library_needs_only_libc_and_libm(nat, tmp_path):
    d = H.extracted(nat["contact"], tmp_path / "c")
    so = d / "binaries" / "linux64" / f"{B.CONTACT_MODEL}.so"
    if shutil.which("readelf"):
        out = subprocess.run(["readelf", "-d", str(so)], capture_output=True, text=True, check=True).stdout
        assert sorted(re.findall(r"Shared library: \[([^\]]+)\]", out)) == ["libc.so.6", "libm.so.6"]
    out = subprocess.run(["ldd", str(so)], capture_output=True, text=True).stdout if shutil.which("ldd") else ""
    assert "python" not in out


def test_kernel_objects_reference_only_c_math(nat):
    import json

    manifest = json.loads((nat["kernels"] / "kernels.json").read_text())
    kern = importlib.util.spec_from_file_location("frictionfmu_native_kernels", NATIVE / "kernels.py")
    mod = importlib.util.module_from_spec(kern)
    kern.loader.exec_module(mod)
    assert len(manifest["externals"]) == 4 * len(B.PLATFORMS)       # fc2d, fc3d, mo2d, mo3d
    for key, ext in manifest["externals"].items():
        assert set(ext) <= mod.ALLOWED_EXTERNALS, (key, ext)


def test_c_files_compute_no_physics():
    """The glue and model files call no math function: the formulas are the kernels'."""
    calls = re.compile(r"\b(exp|log|log1p|sqrt|pow|hypot|atan2|a?sin|a?cos|a?tan|expm1|fma)\s*\(")
    for name in ("glue.c", "contact.c", "frictioncontact2d.h", "frictioncontact3d.h", "oscillator.c", "win64.c", "glue.h"):
        text = re.sub(r"/\*.*?\*/", "", (NATIVE / name).read_text(), flags=re.S)
        assert not calls.findall(text), (name, calls.findall(text))


def test_communication_point_tolerance_is_the_pythonfmu_builds():
    """One rule in two builds: glue.c's ``TIME_RTOL`` is ``fmi_common.TIME_RTOL`` (docs/fmu.md)."""
    c = re.search(r"#define TIME_RTOL (\S+)", (NATIVE / "glue.c").read_text())
    py = re.search(r"^TIME_RTOL = (\S+)$", (ROOT / "fmu_src" / "fmi_common.py").read_text(), re.M)
    assert c and py and float(c.group(1)) == float(py.group(1))


@pytest.mark.parametrize("key", KEYS)
def test_fmpy_validation_is_clean(nat, key):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(nat[key])) == []


@pytest.mark.parametrize("key", KEYS)
def test_fmutool_check(nat, key):
    exe = shutil.which("fmutool")
    if exe is None:
        pytest.skip("fmu-manipulation-toolbox is not installed")
    proc = subprocess.run([exe, "-input", str(nat[key]), "-check"], capture_output=True, text=True)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert "compliant with FMI-2.0" in out and "No semantic error" in out, out
    assert "ERROR" not in out, out


@pytest.mark.parametrize("key, pair", [("ssp", ("contact", "oscillator")),
                                       ("ssp3d", ("contact3d", "oscillator3d"))])
def test_ssp_is_build_fmus_with_the_native_fmus(nat, tmp_path, key, pair):
    """The native SSP files are fmu_src.ssp's systems with the native FMUs in them (same SSD as the
    pythonfmu SSP built from the reference FMUs, apart from the time stamp)."""
    from fmu_src import ssp as fmu_ssp

    contact = B.native_files()[pair[0]][1]
    with zipfile.ZipFile(nat[key]) as zf:
        names = sorted(zf.namelist())
        ssd = zf.read("SystemStructure.ssd")
        inner = zf.read(f"resources/{contact}")
    build = fmu_ssp.build_ssp if key == "ssp" else fmu_ssp.build_ssp3d
    python_ssp = build(tmp_path, nat[f"pythonfmu_{pair[0]}"], nat[f"pythonfmu_{pair[1]}"])
    with zipfile.ZipFile(python_ssp) as zf:
        assert sorted(zf.namelist()) == names
        strip = re.compile(rb'generationDateAndTime="[^"]*"')
        assert strip.sub(b"", zf.read("SystemStructure.ssd")) == strip.sub(b"", ssd)
    if key == "ssp":                  # the 3D contact is bound to a preload other than its default
        assert inner == nat[pair[0]].read_bytes()


def test_native_build_cache_is_created_private(tmp_path, monkeypatch):
    """The test harness's persistent native cache (default under ``~/.cache/frictionfmu``) is created
    0700 with its missing parents, the FMU caches' rule: a 0755 parent made by the harness would be
    refused by the pythonfmu bootstrap and ``find_fmus`` afterwards (issue 19, 5.8)."""
    class Stop(Exception):
        pass

    def stop(*args, **kwargs):
        raise Stop

    monkeypatch.setattr(B, "pythonfmu_reference", stop)   # stop right after the folders are made
    base = tmp_path / "cache" / "frictionfmu" / "native-build"
    with pytest.raises(Stop):
        B.build_native_cached(base, targets=("x86_64-linux",))
    for p in (base, base.parent, base.parent.parent):
        assert p.stat().st_mode & 0o777 == 0o700, p
