"""build_fmu.py: modelDescription.xml, the library files each FMU ships, the GUID.

Reference values: the ``modelDescription.xml`` of the pre-refactor build
(commit d77521b, ``data/*.modelDescription.xml``, made by
``data/make_reference.py``), equal in everything but the GUID and the
generation time; the import closure of each slave
(``build_fmu.library_modules``), checked by importing exactly the shipped
package in a process where the real ``contact``, ``oscillator`` and
``pythonfmu`` cannot be imported.
"""

from __future__ import annotations

import ast
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

from _support.fmu import ROOT, fmus, load_build_fmu  # noqa: F401 (session fixture)

pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")

DATA = Path(__file__).resolve().parent / "data"
#: fixture key -> (model, file name of the reference)
FMUS = {"contact": ("FrictionContact2D", "FrictionContact2D"),
        "contact_load_input": ("FrictionContact2D", "FrictionContact2D_load_input"),
        "oscillator": ("ModalOscillator2DOF", "ModalOscillator2DOF")}


def _shipped(path) -> dict:
    """``{relative path in the private package: text}`` of an FMU, and the package name."""
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        manifest = [n for n in names if n.endswith("/MANIFEST")][0]
        pkg = manifest.split("/")[1]
        prefix = f"resources/{pkg}/"
        files = {n[len(prefix):]: zf.read(n).decode("utf-8") for n in names
                 if n.startswith(prefix) and n.endswith(".py")}
    return pkg, files


@pytest.mark.parametrize("key", sorted(FMUS))
def test_model_description_equals_the_pre_refactor_build(fmus, key):
    """Variables, value references, causality/variability/initial/start/units, ModelStructure,
    capabilities, units, default experiment: all as the old build wrote them."""
    with zipfile.ZipFile(fmus[key]) as zf:
        new = zf.read("modelDescription.xml").decode("utf-8")
    ref = (DATA / f"{FMUS[key][1]}.modelDescription.xml").read_text(encoding="utf-8")

    def strip(text):
        return re.sub(r' (guid|generationDateAndTime)="[^"]*"', "", text)

    assert re.search(r' guid="\{[0-9a-f-]{36}\}"', new)
    assert strip(new) == strip(ref)


@pytest.mark.parametrize("key", ["contact", "oscillator", "contact_load_input"])
def test_validate_fmu_reports_no_problem(fmus, key):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[key])) == []


def test_model_description_is_complete(fmus):
    with zipfile.ZipFile(fmus["contact"]) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    cs = root.find("CoSimulation").attrib
    assert cs["canGetAndSetFMUstate"] == "true" and cs["canSerializeFMUstate"] == "true"
    assert cs["canInterpolateInputs"] == "false" and cs["canHandleVariableCommunicationStepSize"] == "true"
    assert root.find("DefaultExperiment") is not None
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    assert {"m", "N", "N/m", "J", "1"} <= units
    sv = {v.get("name"): v for v in root.find("ModelVariables")}
    assert all(v.get("description") for v in sv.values())
    assert sv["mu"][0].get("min") == "0" and sv["k_xx"][0].get("unit") == "N/m"
    index = {name: str(i + 1) for i, name in enumerate(sv)}
    outs = {u.get("index"): u.get("dependencies").split() for u in root.find("ModelStructure/Outputs")}
    assert outs[index["f_x"]] == [index["u_x"], index["u_y"]]
    init = {u.get("index"): u.get("dependencies").split() for u in root.find("ModelStructure/InitialUnknowns")}
    # FMI 2.0: the knowns of InitialUnknowns are the inputs and the variables with initial="exact"
    knowns = sorted(int(index[p]) for p in ("k_xx", "k_xy", "k_yy", "mu", "normal_load", "f0_x", "f0_y"))
    assert [int(i) for i in init[index["f_x"]]] == knowns
    assert [int(i) for i in init[index["w_x"]]] == sorted(knowns + [int(index["u_x"])])
    assert sv["f0_x"].get("causality") == "parameter" and sv["f0_y"][0].get("unit") == "N"
    assert sv["f0_x"].get("variability") == "fixed" and sv["f0_x"][0].get("start") == "0"
    with zipfile.ZipFile(fmus["oscillator"]) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    sv = [v.get("name") for v in root.find("ModelVariables")]
    for u in root.find("ModelStructure/Outputs"):
        assert u.get("dependencies") == ""       # no direct feedthrough
    assert {"x", "y", "v_x", "v_y"} <= set(sv)


@pytest.mark.parametrize("key", sorted(FMUS))
def test_ships_exactly_the_import_closure(fmus, key):
    """The library files in the FMU are the slave's import closure, with minimal package inits."""
    model = FMUS[key][0]
    modules = load_build_fmu().library_modules(model)
    pkg, files = _shipped(fmus[key])
    library = {rel for rel in files if rel.split("/")[0] in ("contact", "oscillator")}
    inits = {rel for rel in library if rel.endswith("__init__.py")}
    expected = {p.relative_to(ROOT).as_posix() for p in modules.values()}
    assert library - inits == expected
    for rel in inits:            # a one-line docstring: no code of the real package __init__
        assert ast.parse(files[rel]).body and len(ast.parse(files[rel]).body) == 1, rel
    assert {m.split(".")[0] for m in modules} <= {"contact", "oscillator"}
    assert "fmi_common.py" in files and "pythonfmu/fmi2slave.py" in files
    # the fmu_src modules it runs (shipping.infrastructure): the FMI side and the slave's base only
    base = "modal_slave.py" if model == "ModalOscillator2DOF" else "contact_slave.py"
    assert {rel for rel in files if "/" not in rel and rel != "__init__.py"} == {
        "fmi_common.py", "pythonfmu_refs.py", base}
    for rel, text in files.items():          # every shipped library import points into pkg
        assert not re.search(r"^\s*from (contact|oscillator)[. ]", text, re.M), rel
        assert not text.startswith("# TRANSITIONAL SHIM"), f"{rel} is a shim"


#: what each slave runs: the kernels the native build compiles (one source for both builds,
#: docs/native.md): the contact's step kernels, the oscillator's Pade expm
SHIPPED = {"FrictionContact2D": {"contact/_jit.py", "contact/_law_kernels.py", "contact/_law_step_kernels.py",
                                 "contact/_law_safe_kernels.py", "contact/_stiffness_kernels.py",
                                 "contact/_step_stiffness_kernels.py", "contact/_store_kernels.py", "contact/validation.py"},
           "ModalOscillator2DOF": {"contact/_jit.py", "contact/validation.py", "oscillator/model/discretize.py",
                                   "oscillator/model/_discretize_kernels.py"}}


@pytest.mark.parametrize("key", sorted(FMUS))
def test_shipped_modules(fmus, key):  # noqa: F811
    model = FMUS[key][0]
    _, files = _shipped(fmus[key])
    library = {rel for rel in files if rel.split("/")[0] in ("contact", "oscillator")
               and not rel.endswith("__init__.py")}
    assert library == SHIPPED[model]


def test_contact_fmu_ships_no_ellipse_or_table_code(fmus):
    """Only the contact law: no elliptical-motion or table kernels (they do not change its GUID)."""
    _, files = _shipped(fmus["contact"])
    for rel, text in files.items():
        if not rel.startswith("contact/"):
            continue
        assert "ellipse" not in rel and "table" not in rel, rel
        defs = {n.name for n in ast.walk(ast.parse(text)) if isinstance(n, ast.FunctionDef)}
        assert not {d for d in defs if d.startswith("ell_") or "table" in d}, rel


def _copy_tree(dest: Path) -> Path:
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "native", "data")
    for d in ("contact", "oscillator", "fmu_src"):
        shutil.copytree(ROOT / d, dest / d, ignore=ignore)
    for f in ("build_fmu.py", "pyproject.toml"):
        shutil.copy2(ROOT / f, dest / f)
    return dest


def _touch(path: Path) -> None:
    path.write_text(path.read_text(encoding="utf-8") + "\n# edited by test_build_fmu\n", encoding="utf-8")


def test_guid_depends_only_on_what_is_shipped(tmp_path):
    """Editing a library module an FMU does not ship (e.g. an ellipse kernel) keeps its GUID;
    editing a shipped one changes it."""
    root = _copy_tree(tmp_path / "tree")
    bf = load_build_fmu()
    models = {"contact": dict(model="FrictionContact2D"),
              "contact_load_input": dict(model="FrictionContact2D", normal_load_input=True),
              "oscillator": dict(model="ModalOscillator2DOF")}

    def guids():
        return {k: bf.fmu_guid(v["model"], normal_load_input=v.get("normal_load_input", False),
                               root=root) for k, v in models.items()}

    before = guids()
    shipped = {k: set(bf.library_modules(v["model"], root).values()) for k, v in models.items()}
    every = set().union(*shipped.values())
    for p in sorted((root / "contact").rglob("*.py")) + sorted((root / "oscillator").rglob("*.py")):
        if p not in every:
            _touch(p)
    assert guids() == before
    only_contact = sorted(shipped["contact"] - shipped["oscillator"])
    assert any("ellipse" in p.name for p in (root / "contact").glob("*.py")) \
        and not any("ellipse" in p.name for p in shipped["contact"])
    _touch(only_contact[0])
    after = guids()
    assert after["contact"] != before["contact"] and after["contact_load_input"] != before["contact_load_input"]
    assert after["oscillator"] == before["oscillator"]
    _touch(sorted(shipped["oscillator"] - shipped["contact"])[0])
    assert guids()["oscillator"] != before["oscillator"]


_ISOLATED = textwrap.dedent("""
    import importlib, importlib.abc, json, os, sys

    class Blocker(importlib.abc.MetaPathFinder):
        \"\"\"The installed packages the FMU must not use: importing them fails.\"\"\"
        BLOCKED = ("contact", "oscillator", "pythonfmu", "fmi_common", "pythonfmu_refs", "contact_slave",
                   "modal_slave")

        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in self.BLOCKED:
                raise ImportError(f"blocked by the test: {name}")
            return None

    sys.meta_path.insert(0, Blocker())
    res, cls_name = sys.argv[1:3]
    stem = open(os.path.join(res, "slavemodule.txt")).read().strip()
    sys.path.insert(0, res)
    slave = importlib.import_module(stem)
    pkg = slave._PKG
    lines = open(os.path.join(res, pkg, "MANIFEST")).read().splitlines()[1:]
    shipped = [line.split("  ", 1)[1] for line in lines if line.endswith(".py")]
    names = [pkg + "." + (r[:-len("/__init__.py")] if r.endswith("/__init__.py") else r[:-3]).replace("/", ".")
             for r in shipped]
    for name in names:                       # pythonfmu's own modules include its CLI
        if not name.startswith(pkg + ".pythonfmu"):
            importlib.import_module(name)
    inst = getattr(slave, cls_name)(instance_name="isolated", resources=res)
    inst.setup_experiment(0.0)
    inst.enter_initialization_mode()
    inst.exit_initialization_mode()
    ins = [vr for vr, v in inst.vars.items() if v.causality.name == "input"]
    outs = [vr for vr, v in inst.vars.items() if v.causality.name == "output" and type(v).__name__ == "Real"]
    inst.set_real(ins, [1e-3] * len(ins))
    ok = inst.do_step(0.0, 0.01)
    loaded = sorted(m for m in sys.modules if m.startswith(pkg + "."))
    print(json.dumps({"ok": ok, "out": inst.get_real(outs), "loaded": loaded,
                      "names": names, "package": pkg,
                      "foreign": sorted(m for m in sys.modules if m.split(".")[0] in Blocker.BLOCKED)}))
""")


@pytest.mark.parametrize("key", sorted(FMUS))
def test_shipped_package_works_in_isolation(fmus, key, tmp_path):
    """Only the shipped files: the slave imports, every shipped module imports, the slave steps.

    ``python -I`` (no user site, no PYTHON* variables, no current folder on the path) with a
    meta-path finder that makes importing the real ``contact``, ``oscillator``, ``pythonfmu``
    or ``fmi_common`` fail; numpy, scipy and numba stay importable.
    """
    with zipfile.ZipFile(fmus[key]) as zf:
        zf.extractall(tmp_path / "fmu")
    cls = FMUS[key][0]
    p = subprocess.run([sys.executable, "-I", "-c", _ISOLATED, str(tmp_path / "fmu" / "resources"), cls],
                       capture_output=True, text=True, cwd=str(tmp_path), timeout=600,
                       env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout.strip().splitlines()[-1])
    assert d["ok"] is True and all(x == x for x in d["out"])
    assert d["foreign"] == []
    assert set(d["loaded"]) <= set(d["names"])
    assert {n for n in d["names"] if ".contact." in n or ".oscillator." in n} <= set(d["loaded"])
