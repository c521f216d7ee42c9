"""The pythonfmu build of the FMUs: staging, ``modelDescription.xml``, GUIDs, digests.

Each FMU is a pythonfmu 0.7 slave (pythonfmu's export binary, renamed to the
model identifier) with its Python code in ``resources/``:

* ``<package>_slave.py`` (named in ``slavemodule.txt``): the slave module,
  i.e. the ``fmu_src`` adapter with the bootstrap of ``fmu_src/_bootstrap.py``
  inlined;
* ``<package>/``: a private package holding pythonfmu's Python part,
  ``fmi_common`` (the slave base class and state format), the library
  modules the slave imports and, transitively, the ``contact``/``oscillator``
  modules those import (derived with ``ast`` by ``fmu_src/shipping.py``,
  their absolute imports rewritten into the package; minimal ``__init__.py``
  files for the packages on the way) and a ``MANIFEST`` of hashes.
  ``<package>`` is ``_frictionfmu_<version>_<model>_<hash>``, the hash
  covering every shipped source, so no two different FMUs (or builds) share
  a ``sys.modules`` entry, and the GUID changes exactly when the FMU's code
  does (editing a library module the FMU does not ship leaves it alone).

``modelDescription.xml`` starts from pythonfmu's ``Fmi2Slave.to_xml()`` of an
instance of the slave (made in a subprocess, so the build process imports
nothing of the FMU) and is completed here: units and ``UnitDefinitions``,
``min``/``max``, descriptions, ``DefaultExperiment``, exact ``Outputs`` and
``InitialUnknowns`` dependencies (declared by the slave modules), a GUID
derived from the content hash and honest capability flags.

``ROOT`` is the folder holding ``contact/``, ``oscillator/`` and ``fmu_src/``:
a source checkout or, for an installed wheel, ``site-packages`` (the wheel
carries ``fmu_src`` with its C sources), so an installed package builds the
same FMUs (``frictionfmu build-fmu``, :mod:`fmu_src.dist`).  The SSP file is
:mod:`fmu_src.ssp`'s, the native build :mod:`fmu_src.native.build`'s.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import uuid
import zipfile
from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

from contact.cli_common import atomic_write

ROOT = Path(__file__).resolve().parents[1]
FMU_SRC = ROOT / "fmu_src"

CONTACT_MODEL = "FrictionContact2D"
OSCILLATOR_MODEL = "ModalOscillator2DOF"
CONTACT3D_MODEL = "FrictionContact3D"
OSCILLATOR3D_MODEL = "ModalOscillator3D"

#: Base-unit exponents (FMI 2.0 ``BaseUnit``) of the units the FMUs use.
UNITS = {
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "kg": {"kg": 1},
    "Hz": {"s": -1},
    "deg": {"rad": 1, "factor": 0.017453292519943295},
    "1": {},
}

SLAVES = {CONTACT_MODEL: "frictioncontact2d.py", OSCILLATOR_MODEL: "modaloscillator2dof.py",
          CONTACT3D_MODEL: "frictioncontact3d.py", OSCILLATOR3D_MODEL: "modaloscillator3d.py"}
#: short model name in the private package name
_SHORT = {CONTACT_MODEL: "fc2d", OSCILLATOR_MODEL: "mo2d", CONTACT3D_MODEL: "fc3d", OSCILLATOR3D_MODEL: "mo3d"}
#: top-level names the slave module imports from the private package (besides the libraries)
_INFRASTRUCTURE = ("fmi_common", "contact_slave", "modal_slave", "pythonfmu")


# ----------------------------------------------------------------- helpers
def _fmu_src_module(name: str, root: Path = ROOT):
    """A build-time helper module of ``fmu_src/`` (``elfpatch``, ``shipping``), loaded by path."""
    key = f"_frictionfmu_build_{name}_{hashlib.sha256(str(root).encode()).hexdigest()[:8]}"
    mod = sys.modules.get(key)
    if mod is None:
        spec = importlib.util.spec_from_file_location(key, root / "fmu_src" / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[key] = mod
        spec.loader.exec_module(mod)
    return mod


def with_starts(variables, start: dict | None) -> list:
    """A slave's ``VARIABLES`` with the defaults ``start``: ``fmi_common.with_starts``, the rule the
    slave applies to its own table, for the build tools (the native build's variable header)."""
    return _fmu_src_module("fmi_common").with_starts(variables, start)


def project_version(root: Path = ROOT) -> str:
    """The project version: ``pyproject.toml``'s in a checkout, else the installed package's."""
    pp = root / "pyproject.toml"
    if pp.is_file():
        m = re.search(r'^version\s*=\s*"([^"]+)"', pp.read_text(encoding="utf-8"), re.M)
        if m:
            return m.group(1)
    try:
        from importlib.metadata import PackageNotFoundError, version
    except ImportError:  # pragma: no cover - Python < 3.8
        return "0"
    try:
        return version("frictionfmu")
    except PackageNotFoundError:
        return "0"


def _pythonfmu_dir() -> Path:
    import pythonfmu

    return Path(pythonfmu.__file__).resolve().parent


def _slave_template(model: str, root: Path = ROOT) -> Path:
    if model not in SLAVES:
        raise ValueError(f"unknown model {model!r}")
    return root / "fmu_src" / SLAVES[model]


def library_modules(model: str, root: Path = ROOT) -> dict:
    """``{module: source file}`` of the library modules the FMU ``model`` ships.

    The closure of the slave's imports of ``contact``/``oscillator`` modules
    (see ``fmu_src/shipping.py``).
    """
    return _fmu_src_module("shipping", root).library_closure(root, _slave_template(model, root))


def _model_files(model: str, root: Path = ROOT) -> dict:
    """Relative path in the private package -> source text (before import rewriting)."""
    files = {}
    for f in sorted(_pythonfmu_dir().glob("*.py")):
        files[f"pythonfmu/{f.name}"] = f.read_text(encoding="utf-8")
    infrastructure = _fmu_src_module("shipping", root).infrastructure(root, _slave_template(model, root))
    for name, path in infrastructure.items():       # fmi_common, pythonfmu_refs, the slave base
        files[f"{name}.py"] = path.read_text(encoding="utf-8")
    modules = library_modules(model, root)
    files.update(_fmu_src_module("shipping", root).package_inits(modules))
    for name, path in modules.items():
        files[path.relative_to(root).as_posix()] = path.read_text(encoding="utf-8")
    return files


def _config(model: str, normal_load_input: bool, start: dict | None = None) -> tuple:
    """``(config, DefaultExperiment)`` of ``model``; ``start`` (parameter -> value) goes into
    ``_CONFIG["start"]``: the slave's table takes those defaults (``fmi_common.with_starts``)."""
    config, experiment = _base_config(model, normal_load_input)
    if start:
        config = dict(config, start={k: start[k] for k in sorted(start)})
    return config, experiment


def _base_config(model: str, normal_load_input: bool) -> tuple:
    if model == CONTACT_MODEL:
        return ({"normal_load_input": bool(normal_load_input), "tag": "FC2D"},
                {"startTime": 0.0, "stopTime": 10.0, "stepSize": 0.01})
    if model == CONTACT3D_MODEL:   # its normal load follows u_z: no load-input variant
        if normal_load_input:
            raise ValueError("`normal_load_input` applies to FrictionContact2D only")
        return {"tag": "FC3D"}, {"startTime": 0.0, "stopTime": 10.0, "stepSize": 0.01}
    if model not in (OSCILLATOR_MODEL, OSCILLATOR3D_MODEL):
        raise ValueError(f"unknown model {model!r}")
    if normal_load_input:
        raise ValueError("`normal_load_input` applies to the contact FMU only")
    return ({"tag": "MO2D" if model == OSCILLATOR_MODEL else "MO3D"},
            {"startTime": 0.0, "stopTime": 60.0, "stepSize": 1.0 / (1.3 * 400)})


def _sources(model: str, config: dict, root: Path = ROOT) -> dict:
    """Everything that goes into the FMU's code, with its content digest.

    ``package_digest`` leaves out ``config["start"]``: a variant with other defaults ships the
    same private package as the default build (one Numba cache), under a slave module of its own.
    """
    files = _model_files(model, root)
    template = _slave_template(model, root).read_text(encoding="utf-8")
    bootstrap = (root / "fmu_src" / "_bootstrap.py").read_text(encoding="utf-8")
    version = project_version(root)

    def digest(cfg):
        h = hashlib.sha256()
        for key in sorted(files):
            h.update(key.encode() + b"\0" + files[key].encode() + b"\0")
        h.update(template.encode() + bootstrap.encode() + json.dumps(cfg, sort_keys=True).encode())
        h.update(model.encode() + version.encode())
        return h.hexdigest()

    return {"files": files, "template": template, "bootstrap": bootstrap, "version": version,
            "digest": digest(config),
            "package_digest": digest({k: v for k, v in config.items() if k != "start"})}


def _guid(model: str, digest: str) -> str:
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"frictionfmu:{model}:{digest}")) + "}"


def fmu_guid(model: str, *, normal_load_input: bool = False, root: Path = ROOT, start: dict | None = None) -> str:
    """The GUID ``build_fmu`` gives ``model`` (from the shipped content only), without building."""
    config, _ = _config(model, normal_load_input, start)
    return _guid(model, _sources(model, config, root)["digest"])


def _render_slave(model: str, template: str, bootstrap: str, cfg: dict) -> str:
    """The slave module: ``_CONFIG`` set, the bootstrap inlined, its imports into the package."""
    where = _slave_template(model)
    slave = re.sub(r"^_CONFIG = dict\(.*\)  # set by build_fmu.py$", f"_CONFIG = {cfg!r}", template,
                   count=1, flags=re.M)
    if slave == template:
        raise RuntimeError(f"{where}: no `_CONFIG = dict(...)  # set by build_fmu.py` line")
    head, marker, tail = slave.partition("# @BOOTSTRAP@")
    if not marker:
        raise RuntimeError(f"{where}: no `# @BOOTSTRAP@` marker")
    tops = "|".join(_INFRASTRUCTURE + ("contact", "oscillator"))
    if re.search(rf"^\s*(from|import) ({tops})\b", head, re.M):
        raise RuntimeError(f"{where}: imports of the private package must follow the bootstrap marker")
    shipping = _fmu_src_module("shipping")
    tail = shipping.rewrite_imports(tail, cfg["package"], str(where),
                                    shipping.LIBRARIES + _INFRASTRUCTURE)
    return head + bootstrap + tail


def _stage(model: str, config: dict, dest: Path) -> dict:
    """Write the ``resources`` folder of ``model`` into ``dest``; return build info."""
    src = _sources(model, config)
    files, version, digest = src["files"], src["version"], src["digest"]
    short = _SHORT[model]
    pkg = f"_frictionfmu_{version.replace('.', '_')}_{short}_{src['package_digest'][:12]}"
    cfg = dict(config, package=pkg)
    slave = _render_slave(model, src["template"], src["bootstrap"], cfg)
    rewrite = _fmu_src_module("shipping").rewrite_imports
    res = dest / "resources"
    pdir = res / pkg
    manifest = []
    for rel, text in sorted(files.items()):
        text = rewrite(text, pkg, rel)
        p = pdir / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(text.encode("utf-8"))            # the bytes the MANIFEST hashes (no newline translation)
        manifest.append(f"{hashlib.sha256(text.encode()).hexdigest()}  {rel}")
    init = (f'"""Private package of the {model} FMU (frictionfmu {version})."""\n\n'
            f"VERSION = {version!r}\nMODEL = {model!r}\nPACKAGE = {pkg!r}\n")
    (pdir / "__init__.py").write_bytes(init.encode("utf-8"))
    manifest.append(f"{hashlib.sha256(init.encode()).hexdigest()}  __init__.py")
    # every file of the package with its SHA-256: the bootstrap checks them all before importing
    (pdir / "MANIFEST").write_bytes((f"{pkg}\n" + "\n".join(manifest) + "\n").encode("utf-8"))
    stem = f"{pkg}_slave" if digest == src["package_digest"] else f"{pkg}_slave_{digest[:12]}"
    (res / f"{stem}.py").write_text(slave, encoding="utf-8")
    (res / "slavemodule.txt").write_text(stem, encoding="utf-8")
    return {"package": pkg, "stem": stem, "digest": digest, "version": version}


_DESCRIBE = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
import importlib
mod = importlib.import_module(sys.argv[2])
cls = getattr(mod, sys.argv[3])
inst = cls(instance_name="build_fmu", resources=sys.argv[1])
from xml.etree.ElementTree import tostring
print(json.dumps({"xml": tostring(inst.to_xml(), encoding="unicode"),
                  "variables": mod.VARIABLES,
                  "outputs": mod.OUTPUT_DEPENDENCIES,
                  "initial": mod.INITIAL_DEPENDENCIES,
                  "class": {k: getattr(cls, k) for k in ("description", "author", "version", "license")}}))
"""


def _describe(res: Path, stem: str, model: str) -> dict:
    env = dict(os.environ, FRICTIONFMU_CACHE_DIR=str(res.parent / "cache"))
    proc = subprocess.run([sys.executable, "-c", _DESCRIBE, str(res), stem, model],
                          capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"could not instantiate the {model} slave:\n{proc.stderr}")
    shutil.rmtree(res.parent / "cache", ignore_errors=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def xml_number(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    return f"{float(x):.17g}"


def _model_description(model: str, info: dict, desc: dict, experiment: dict) -> bytes:
    """pythonfmu's XML, completed (see module docstring)."""
    src = ET.fromstring(desc["xml"])
    specs = {v[0]: v for v in desc["variables"]}
    root = ET.Element("fmiModelDescription")
    root.set("fmiVersion", "2.0")
    root.set("modelName", model)
    root.set("guid", _guid(model, info["digest"]))
    cls = desc["class"]
    root.set("description", cls["description"])
    root.set("author", cls["author"])
    root.set("version", info["version"])
    root.set("license", cls["license"])
    root.set("generationTool", f"frictionfmu build_fmu.py (PythonFMU {src.get('generationTool', '').split()[-1]})")
    root.set("generationDateAndTime", time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(
        int(os.environ.get("SOURCE_DATE_EPOCH", time.time())))))
    root.set("variableNamingConvention", "structured")
    cs = ET.SubElement(root, "CoSimulation")
    for key, val in (("modelIdentifier", model),
                     ("needsExecutionTool", "true"),   # a Python interpreter with numpy/numba
                     ("canHandleVariableCommunicationStepSize", "true"),
                     ("canInterpolateInputs", "false"),
                     ("maxOutputDerivativeOrder", "0"),
                     ("canRunAsynchronuously", "false"),
                     ("canBeInstantiatedOnlyOncePerProcess", "false"),
                     ("canNotUseMemoryManagementFunctions", "true"),
                     ("canGetAndSetFMUstate", "true"),
                     ("canSerializeFMUstate", "true"),
                     ("providesDirectionalDerivative", "false")):
        cs.set(key, val)
    used = []
    for v in desc["variables"]:
        if v[6] is not None and v[6] not in used:
            used.append(v[6])
    units = ET.SubElement(root, "UnitDefinitions")
    for name in used:
        u = ET.SubElement(units, "Unit", name=name)
        exps = dict(UNITS[name])
        base = ET.SubElement(u, "BaseUnit")
        factor = exps.pop("factor", None)
        for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
            if k in exps:
                base.set(k, str(exps[k]))
        if factor is not None:
            base.set("factor", xml_number(factor))
    cats = src.find("LogCategories")
    if cats is not None:
        root.append(cats)
    ET.SubElement(root, "DefaultExperiment", {k: xml_number(v) for k, v in experiment.items()})
    mv = ET.SubElement(root, "ModelVariables")
    index = {}
    for i, sv in enumerate(src.find("ModelVariables")):
        name = sv.get("name")
        spec = specs[name]
        _, vtype, causality, variability, initial, start, unit, vmin, vmax, text = spec
        if int(sv.get("valueReference")) != i or sv.get("causality") != causality:
            raise RuntimeError(f"{model}: variable {name} does not match its declaration")
        index[name] = i + 1
        attrs = {"name": name, "valueReference": str(i), "description": text,
                 "causality": causality, "variability": variability}
        if initial is not None:
            attrs["initial"] = initial
        out = ET.SubElement(mv, "ScalarVariable", attrs)
        t = ET.SubElement(out, vtype)
        if start is not None:
            t.set("start", xml_number(start))
        if unit is not None:
            t.set("unit", unit)
        if vmin is not None:
            t.set("min", xml_number(vmin))
        if vmax is not None:
            t.set("max", xml_number(vmax))
    ms = ET.SubElement(root, "ModelStructure")

    def unknowns(parent_tag, deps):
        parent = ET.SubElement(ms, parent_tag)
        for name, on in deps.items():
            on = sorted({index[d] for d in on})     # FMI 2.0: ascending indices, no duplicates
            ET.SubElement(parent, "Unknown", {
                "index": str(index[name]),
                "dependencies": " ".join(str(i) for i in on),
                "dependenciesKind": " ".join("dependent" for _ in on)})

    outputs = [v[0] for v in desc["variables"] if v[2] == "output"]
    if sorted(outputs) != sorted(desc["outputs"]) or sorted(outputs) != sorted(desc["initial"]):
        raise RuntimeError(f"{model}: dependencies must be declared for every output")
    unknowns("Outputs", {o: desc["outputs"][o] for o in outputs})
    unknowns("InitialUnknowns", {o: desc["initial"][o] for o in outputs})
    text = minidom.parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="  ", encoding="UTF-8")
    return text


def _patched_linux_library(data: bytes) -> bytes:
    """pythonfmu's Linux library with its exit-time use-after-free removed (fmu_src/elfpatch.py)."""
    elfpatch = _fmu_src_module("elfpatch")
    try:
        patched, _ = elfpatch.patch(data)
    except elfpatch.PatchError as exc:
        print(f"frictionfmu build: warning: pythonfmu's library could not be patched ({exc}); hosts may "
              f"abort at exit with heap corruption", file=sys.stderr)
        return data
    return patched


def write_zip(zip_path: Path, entries) -> None:
    """Write the zip ``zip_path`` atomically from ``entries`` (``(ZipInfo, bytes)`` pairs, deflated).

    Through :func:`contact.cli_common.atomic_write` (a temporary file beside it, renamed over
    ``zip_path`` when complete and removed on any failure: a full disk, an interrupt); an
    :class:`OSError` without a file name is raised again naming ``zip_path``.
    """
    zip_path = Path(zip_path)
    try:
        with atomic_write(zip_path, "wb") as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as zf:
            for info, data in entries:
                info.compress_type = zipfile.ZIP_DEFLATED
                zf.writestr(info, data)
    except OSError as exc:
        if exc.filename is None:
            raise OSError(exc.errno, exc.strerror or str(exc), str(zip_path)) from exc
        raise


def zip_dir(folder: Path, zip_path: Path, extra: dict) -> None:
    """Write ``folder`` and ``extra`` (arcname -> bytes) into a zip, deterministic order (:func:`write_zip`)."""
    def entries():
        for arc, data in sorted(extra.items()):
            yield zipfile.ZipInfo(arc, date_time=(2024, 1, 1, 0, 0, 0)), data
        for p in sorted(folder.rglob("*")):
            if p.is_file() and "__pycache__" not in p.parts:
                info = zipfile.ZipInfo(p.relative_to(folder).as_posix(), date_time=(2024, 1, 1, 0, 0, 0))
                info.external_attr = (0o755 if p.suffix in (".so", ".dll", ".dylib") else 0o644) << 16
                yield info, p.read_bytes()

    write_zip(zip_path, entries())


def build_fmu(model: str, out_dir, *, normal_load_input: bool = False, filename: str | None = None,
              start: dict | None = None) -> Path:
    """Build one FMU (``FrictionContact2D``, ``ModalOscillator2DOF``, ``FrictionContact3D``,
    ``ModalOscillator3D``) into ``out_dir``.

    ``start`` (parameter name -> value): a variant with these defaults, in its
    ``modelDescription.xml`` and inside the slave alike (the SSP file's copies, :mod:`fmu_src.ssp`);
    it is part of the GUID.
    """
    config, experiment = _config(model, normal_load_input, start)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="frictionfmu_build_") as tmpd:
        stage = Path(tmpd) / "fmu"
        info = _stage(model, config, stage)
        desc = _describe(stage / "resources", info["stem"], model)
        md = _model_description(model, info, desc, experiment)
        bins = _pythonfmu_dir() / "resources" / "binaries"
        for lib in sorted(bins.rglob("*")):
            if lib.suffix in (".so", ".dll", ".dylib"):
                target = stage / "binaries" / lib.parent.name / f"{model}{lib.suffix}"
                target.parent.mkdir(parents=True, exist_ok=True)
                data = lib.read_bytes()
                if lib.parent.name == "linux64":
                    data = _patched_linux_library(data)
                target.write_bytes(data)
        name = filename or f"{model}.fmu"
        path = out_dir / name
        zip_dir(stage, path, {"modelDescription.xml": md})
    return path


def pythonfmu_files(normal_load_input: bool = False) -> dict:
    """``{key: (model, file name, normal_load_input)}`` of :func:`build_pythonfmu`, in build order."""
    files = {"contact": (CONTACT_MODEL, f"{CONTACT_MODEL}.fmu", False),
             "oscillator": (OSCILLATOR_MODEL, f"{OSCILLATOR_MODEL}.fmu", False),
             "contact3d": (CONTACT3D_MODEL, f"{CONTACT3D_MODEL}.fmu", False),
             "oscillator3d": (OSCILLATOR3D_MODEL, f"{OSCILLATOR3D_MODEL}.fmu", False)}
    if normal_load_input:
        files["contact_load_input"] = (CONTACT_MODEL, f"{CONTACT_MODEL}_load_input.fmu", True)
    return files


def build_pythonfmu(out_dir, *, normal_load_input: bool = False, stage=None) -> dict:
    """Build the pythonfmu FMUs into ``out_dir``: ``{"contact", "oscillator", "contact3d",
    "oscillator3d"[, "contact_load_input"]}`` (:func:`pythonfmu_files`).

    ``stage(name)``, if given, is called with each file name before that FMU is built.
    """
    out = Path(out_dir)
    paths = {}
    for key, (model, name, nl_input) in pythonfmu_files(normal_load_input).items():
        if stage is not None:
            stage(name)
        paths[key] = build_fmu(model, out, normal_load_input=nl_input, filename=name)
    return paths


def source_digest(root: Path = ROOT) -> str:
    """Hash of everything that goes into the pythonfmu FMUs (for build caches)."""
    h = hashlib.sha256()
    fmu_src = root / "fmu_src"
    shipped = {p for model in SLAVES for p in library_modules(model, root).values()}
    files = [*sorted(fmu_src.glob("*.py")), *sorted(shipped)]
    if (root / "pyproject.toml").is_file():
        files.append(root / "pyproject.toml")
    for p in files:
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes())
    h.update(project_version(root).encode() + b"\0" + str(_pythonfmu_dir()).encode())
    return h.hexdigest()[:16]
