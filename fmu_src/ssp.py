"""The SSP 1.0 files of the co-simulation: ``YangMenq2DOF.ssp`` (SSD + both FMUs) and
``YangMenq2DOF3D.ssp`` (:func:`build_ssp3d`: the 3D benchmark model, the example model ``table1_3d.json`` (``frictionfmu examples``)).

The system connects the oscillator's displacements to the contact's inputs
and the contact's forces back; the paper's parameters (Table 1) and the
normal load and frequency chosen at build time are its parameter bindings.

The bound values reach every host, whatever it does with the bindings:

* the FMUs in ``resources/`` carry them as their defaults: where a bound
  value differs from the given FMU's start value, the file holds a variant
  built with the bound values as its defaults (``modelDescription.xml``
  start values and the values the FMU starts with, a GUID of its own:
  ``fmu_src.builder.build_fmu(start=)``, the native build's
  ``ssp_variant``), so a host that ignores the bindings (fmpy's
  ``simulate_ssp``, fmu-manipulation-toolbox's containers) runs the bound
  system;
* the system carries OMSimulator's vendor annotation (``org.openmodelica``:
  a fixed-step master with the experiment's step), without which OMSimulator
  cannot tell the system type and aborts;
* both components' sets share one name, :data:`PARAMETER_SET`: ecos merges
  the sets of one name across components and applies the one named with
  ``--parameterSet``; libcosim applies each component's first set (its
  default set ``""``) and also knows the merged named set.
"""

from __future__ import annotations

import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import Callable, Optional
from xml.dom import minidom
from xml.etree import ElementTree as ET

from contact.validation import FrictionInputError, check_int, check_scalar
from fmu_src.builder import UNITS, build_fmu, xml_number, zip_dir

__all__ = ["PAPER_CONTACT", "PAPER_OSCILLATOR", "PARAMETER_SET", "SYSTEM_NAME", "bindings", "build_ssp",
           "fmu_defaults", "SYSTEM3D_NAME", "BENCHMARK_CONTACT3D", "BENCHMARK_OSCILLATOR3D", "bindings3d",
           "build_ssp3d", "OMS_NAMESPACE", "EXPERIMENT_LIMIT", "experiment"]

SYSTEM_NAME = "YangMenq2DOF"
#: OMSimulator's namespace of its vendor annotation (as in the SSP files OMSimulator itself exports)
OMS_NAMESPACE = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
#: the default experiment's step and stop time must lie in [1/EXPERIMENT_LIMIT, EXPERIMENT_LIMIT] [s]
EXPERIMENT_LIMIT = 1e300
#: the name of both components' parameter sets (``ecos --parameterSet system_parameters``)
PARAMETER_SET = "system_parameters"

#: Paper's parameters (Yang & Menq 1998, Table 1) bound in the SSP file.
PAPER_CONTACT = {"k_xx": 20.0, "k_xy": 0.0, "k_yy": 20.0, "mu": 0.5}
PAPER_OSCILLATOR = {"m_1": 1.0, "m_2": 1.0, "f_1": 0.9, "f_2": 1.1, "zeta_1": 0.02, "zeta_2": 0.02,
                    "phi_1x": 1.0, "phi_1y": 1.0, "phi_2x": 1.0, "phi_2y": -1.0,
                    "Q_1": 1.0, "Q_2": 1.0, "alpha_1": 0.0, "alpha_2": 0.0}


SYSTEM3D_NAME = "YangMenq2DOF3D"
#: the 3D benchmark model (the example model table1_3d.json with table1_3d_modes.csv, ``frictionfmu examples``) bound in its SSP file
BENCHMARK_CONTACT3D = {"kt_xx": 20.0, "kt_xy": 0.0, "kt_yy": 20.0, "kn": 40.0, "mu": 0.5}
BENCHMARK_OSCILLATOR3D = dict(PAPER_OSCILLATOR, phi_1z=0.4, phi_2z=-0.3)

#: (system description, {component: connectors (name, kind, unit)}, connections) of each system
_LAYOUTS = {
    SYSTEM_NAME: (
        "2DOF modal oscillator of Yang & Menq (1998, Table 1) with a 2D friction contact",
        {"oscillator": [("f_x", "input", "N"), ("f_y", "input", "N"), ("x", "output", "m"),
                        ("y", "output", "m"), ("v_x", "output", "m/s"), ("v_y", "output", "m/s")],
         "contact": [("u_x", "input", "m"), ("u_y", "input", "m"), ("f_x", "output", "N"),
                     ("f_y", "output", "N"), ("dissipated_energy", "output", "J")]},
        (("oscillator", "x", "contact", "u_x"), ("oscillator", "y", "contact", "u_y"),
         ("contact", "f_x", "oscillator", "f_x"), ("contact", "f_y", "oscillator", "f_y"))),
    SYSTEM3D_NAME: (
        "2DOF modal oscillator of Yang & Menq (1998, Table 1) with normal mode-shape components and a "
        "3D friction contact (normal stiffness, separation): the example model table1_3d.json (frictionfmu examples)",
        {"oscillator": [(f"f_{d}", "input", "N") for d in "xyz"] + [(d, "output", "m") for d in "xyz"]
                       + [(f"v_{d}", "output", "m/s") for d in "xyz"],
         "contact": [(f"u_{d}", "input", "m") for d in "xyz"] + [(f"f_{d}", "output", "N") for d in "xyz"]
                    + [("normal_load", "output", "N"), ("dissipated_energy", "output", "J")]},
        tuple(("oscillator", d, "contact", f"u_{d}") for d in "xyz")
        + tuple(("contact", f"f_{d}", "oscillator", f"f_{d}") for d in "xyz")),
}


def bindings3d(n0: float, frequency: float) -> dict:
    """``{component: {parameter: value}}`` of ``YangMenq2DOF3D.ssp``: the benchmark model, preload [N]
    (also the oscillator's ``f_static_z``: balanced at ``u = 0``), frequency [Hz]."""
    return {"oscillator": dict(BENCHMARK_OSCILLATOR3D, frequency=float(frequency), f_static_z=float(n0)),
            "contact": dict(BENCHMARK_CONTACT3D, n0=float(n0))}


def bindings(normal_load: float, frequency: float) -> dict:
    """``{component: {parameter: value}}`` the SSP file binds: Table 1 and the load [N] and frequency [Hz]."""
    return {"oscillator": dict(PAPER_OSCILLATOR, frequency=float(frequency)),
            "contact": dict(PAPER_CONTACT, normal_load=float(normal_load))}


def fmu_defaults(fmu) -> tuple:
    """``(model identifier, {variable: start value}, native)`` from an FMU's ``modelDescription.xml``
    (Real and Integer start values; ``native``: ``needsExecutionTool="false"``)."""
    with zipfile.ZipFile(fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    cs = root.find("CoSimulation")
    starts = {}
    for sv in root.iterfind("ModelVariables/ScalarVariable"):
        for kind, convert in (("Real", float), ("Integer", int)):
            t = sv.find(kind)
            if t is not None and t.get("start") is not None:
                starts[sv.get("name")] = convert(t.get("start"))
    return cs.get("modelIdentifier"), starts, cs.get("needsExecutionTool") == "false"


def _pythonfmu_variant(model: str, start: dict, folder) -> Path:
    return build_fmu(model, folder, start=start)


def _with_defaults(fmu: Path, bound: dict, folder: Path, variant: Optional[Callable]) -> Path:
    """``fmu`` if its start values are the values ``bound``, else the variant with those defaults."""
    model, starts, native = fmu_defaults(fmu)
    start = {k: v for k, v in bound.items() if starts.get(k) != v}
    if not start:
        return fmu
    if variant is None:
        if native:
            raise ValueError(f"{fmu} is a native FMU: bound values other than its defaults need "
                             f"`variant=` (fmu_src.native.build.ssp_variant), got {start!r}")
        variant = _pythonfmu_variant
    folder.mkdir(parents=True)
    made = Path(variant(model, start, folder))
    got = fmu_defaults(made)[1]
    wrong = {k: got.get(k) for k, v in bound.items() if got.get(k) != v}
    if wrong:
        raise RuntimeError(f"the variant {made} of {model} was to start with {bound!r}, it starts with {wrong!r}")
    return made


def experiment(frequency: float, steps_per_period: int = 400, periods: int = 120) -> tuple:
    """``(step, stop_time)`` [s] of an SSP file's default experiment, validated.

    The step is ``1 / (frequency steps_per_period)``, the stop time ``periods / frequency``;
    both must lie in ``[1e-300, 1e300]`` s (:data:`EXPERIMENT_LIMIT`), which bounds
    ``frequency`` [Hz] to ``[periods 1e-300, 1e300 / steps_per_period]`` (a subnormal
    frequency gave an infinite stop time, a huge one a zero step).

    Raises
    ------
    FrictionInputError
        naming ``frequency`` (or the count) and the bound.
    """
    f = check_scalar("frequency", frequency, strict=True)
    steps_per_period, periods = check_int("steps_per_period", steps_per_period, 1), check_int("periods", periods, 1)
    lo, hi = periods / EXPERIMENT_LIMIT, EXPERIMENT_LIMIT / steps_per_period
    if not lo <= f <= hi:
        raise FrictionInputError(
            f"`frequency` must be in [{lo:.3g}, {hi:.3g}] [Hz] (the SSP's step 1/(frequency "
            f"{steps_per_period}) and stop time {periods}/frequency within [1e-300, 1e300] s), got {f!r}")
    return 1.0 / (f * steps_per_period), periods / f


def _ssd(system_name: str, fmus: dict, bound: dict, step_size: float, stop_time: float) -> bytes:
    """The SSD of the system ``system_name`` (:data:`_LAYOUTS`): ``fmus`` and ``bound`` by component."""
    SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
    SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
    SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
    ET.register_namespace("ssd", SSD)
    ET.register_namespace("ssc", SSC)
    ET.register_namespace("ssv", SSV)
    ET.register_namespace("osp", OSP)
    ET.register_namespace("oms", OMS_NAMESPACE)

    def q(ns, tag):
        return f"{{{ns}}}{tag}"

    description, connectors, connections = _LAYOUTS[system_name]
    root = ET.Element(q(SSD, "SystemStructureDescription"), {"version": "1.0", "name": system_name})
    system = ET.SubElement(root, q(SSD, "System"), {"name": system_name, "description": description})
    elements = ET.SubElement(system, q(SSD, "Elements"))

    def component(name, source, connectors, params):
        c = ET.SubElement(elements, q(SSD, "Component"),
                          {"name": name, "source": source, "type": "application/x-fmu-sharedlibrary"})
        conns = ET.SubElement(c, q(SSD, "Connectors"))
        for cname, kind, unit in connectors:
            cc = ET.SubElement(conns, q(SSD, "Connector"), {"name": cname, "kind": kind})
            ET.SubElement(cc, q(SSC, "Real"), {"unit": unit})
        pb = ET.SubElement(ET.SubElement(c, q(SSD, "ParameterBindings")), q(SSD, "ParameterBinding"))
        pset = ET.SubElement(ET.SubElement(pb, q(SSD, "ParameterValues")), q(SSV, "ParameterSet"),
                             {"version": "1.0", "name": PARAMETER_SET})
        plist = ET.SubElement(pset, q(SSV, "Parameters"))
        for pname, val in params.items():
            p = ET.SubElement(plist, q(SSV, "Parameter"), {"name": pname})
            ET.SubElement(p, q(SSV, "Real"), {"value": xml_number(val)})

    for key in ("oscillator", "contact"):
        component(key, f"resources/{fmus[key]}", connectors[key], bound[key])
    conns = ET.SubElement(system, q(SSD, "Connections"))
    for a, ac, b, bc in connections:
        ET.SubElement(conns, q(SSD, "Connection"),
                      {"startElement": a, "startConnector": ac, "endElement": b, "endConnector": bc})
    # OMSimulator needs its vendor annotation to know the system type (it aborts without);
    # Annotations is the last child of ssd:System in the SSP 1.0 schema
    oms = ET.SubElement(ET.SubElement(system, q(SSD, "Annotations")), q(SSC, "Annotation"),
                        {"type": "org.openmodelica"})
    info = ET.SubElement(ET.SubElement(oms, q(OMS_NAMESPACE, "Annotations")), q(OMS_NAMESPACE, "SimulationInformation"))
    ET.SubElement(info, q(OMS_NAMESPACE, "FixedStepMaster"),
                  {"description": "oms-ma", "stepSize": xml_number(step_size),
                   "absoluteTolerance": "0.0001", "relativeTolerance": "0.0001"})
    units = ET.SubElement(root, q(SSD, "Units"))
    for name in ("m", "m/s", "N", "J"):
        u = ET.SubElement(units, q(SSC, "Unit"), {"name": name})
        ET.SubElement(u, q(SSC, "BaseUnit"), {k: str(v) for k, v in UNITS[name].items()})
    de = ET.SubElement(root, q(SSD, "DefaultExperiment"), {"startTime": "0", "stopTime": xml_number(stop_time)})
    ann = ET.SubElement(ET.SubElement(de, q(SSD, "Annotations")), q(SSC, "Annotation"),
                        {"type": "com.opensimulationplatform"})
    ET.SubElement(ET.SubElement(ann, q(OSP, "Algorithm")), q(OSP, "FixedStepAlgorithm"),
                  {"baseStepSize": xml_number(step_size)})
    return minidom.parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="  ", encoding="UTF-8")


def build_ssp(out_dir, contact_fmu, oscillator_fmu, *, normal_load: float = 5.0,
              frequency: float = 1.3, steps_per_period: int = 400, periods: int = 120,
              variant: Optional[Callable] = None) -> Path:
    """Write ``YangMenq2DOF.ssp`` (SSD + both FMUs in ``resources/``).

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    contact_fmu, oscillator_fmu : path
        The FMUs of the system (the pythonfmu or the native build, default variants).
    normal_load, frequency : float
        Normal load [N] and excitation frequency [Hz] bound in the file.
    steps_per_period, periods : int
        The default experiment: base step ``1 / (frequency steps_per_period)`` [s] (the OSP
        annotation of ``DefaultExperiment`` and OMSimulator's ``FixedStepMaster`` annotation of
        ``System``), stop time ``periods / frequency`` [s]; both within ``[1e-300, 1e300]`` s
        (:func:`experiment`).
    variant : callable, optional
        ``variant(model, start, folder) -> FMU path``: the FMU ``model`` built into ``folder``
        with the defaults ``start`` (parameter -> value), for a bound value that differs from
        the given FMU's default (module docstring).  Default: the pythonfmu build
        (:func:`fmu_src.builder.build_fmu`); native FMUs need
        ``fmu_src.native.build.ssp_variant(kernels_dir, targets)``.

    Returns
    -------
    Path
        ``out_dir / "YangMenq2DOF.ssp"``, written atomically.
    """
    return _write_ssp(out_dir, SYSTEM_NAME, contact_fmu, oscillator_fmu, bindings(normal_load, frequency),
                      frequency, steps_per_period, periods, variant)


def build_ssp3d(out_dir, contact3d_fmu, oscillator3d_fmu, *, n0: float = 1.0, frequency: float = 1.3,
                steps_per_period: int = 400, periods: int = 120, variant: Optional[Callable] = None) -> Path:
    """Write ``YangMenq2DOF3D.ssp``: the 3D benchmark model (the example model ``table1_3d.json`` (``frictionfmu examples``)).

    ``ModalOscillator3D`` (``x, y, z`` to the contact's ``u_x, u_y, u_z``) and
    ``FrictionContact3D`` (``f_x, f_y, f_z`` back), with the benchmark's
    parameters, the preload ``n0`` [N] and the frequency [Hz] bound
    (:func:`bindings3d`); other arguments as :func:`build_ssp`.
    """
    return _write_ssp(out_dir, SYSTEM3D_NAME, contact3d_fmu, oscillator3d_fmu, bindings3d(n0, frequency),
                      frequency, steps_per_period, periods, variant)


def _write_ssp(out_dir, system_name: str, contact_fmu, oscillator_fmu, bound: dict, frequency: float,
               steps_per_period: int, periods: int, variant: Optional[Callable]) -> Path:
    h, stop = experiment(frequency, steps_per_period, periods)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{system_name}.ssp"
    with tempfile.TemporaryDirectory(prefix="frictionfmu_ssp_") as tmpd:
        stage = Path(tmpd) / "ssp"
        (stage / "resources").mkdir(parents=True)
        names = {}
        for key, fmu in (("contact", Path(contact_fmu)), ("oscillator", Path(oscillator_fmu))):
            made = _with_defaults(fmu, bound[key], Path(tmpd) / f"variant-{key}", variant)
            shutil.copy2(made, stage / "resources" / fmu.name)
            names[key] = fmu.name
        ssd = _ssd(system_name, names, bound, h, stop)
        zip_dir(stage, path, {"SystemStructure.ssd": ssd})
    return path


