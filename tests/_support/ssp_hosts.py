"""Run ``YangMenq2DOF.ssp`` in the hosts users have (tests/fmu/test_ssp.py, test_native_ssp.py;
:func:`libcosim_samples` also ``YangMenq2DOF3D.ssp``, test_ssp3d.py).

Each runner returns a :class:`HostRun`: the oscillator's ``x`` over the last
period at the communication points ``t_j = j h`` (the samples our driver's
``CosimResult.x`` holds) and the largest contact force ``|f|`` over the whole
run.  The hosts:

* fmpy's ``fmpy.ssp.simulation.simulate_ssp`` (a Jacobi loop; it ignores the
  SSD's parameter bindings and records, in the row of time ``t_k``, the
  outputs after the step to ``t_{k+1}``);
* libcosimpy's ``CosimExecution.from_ssp_file`` (fixed-step Jacobi, time in
  integer nanoseconds: choose ``h`` so);
* ecospy's ``ecos`` CLI (a C++ process: the pythonfmu FMUs need the
  libpython/PYTHONHOME/PYTHONPATH recipe of docs/fmu.md, the native ones
  nothing); its CSV keeps 6 decimals;
* fmu-manipulation-toolbox's container FMU made from the SSP (its SSD reader
  takes the structure only), run by ``fmpy.simulate_fmu``.

:func:`check_ssd` is what OMSimulator (not installed here) needs of every SSP
file: fmpy's SSP 1.0 schema validation, and OMSimulator's vendor annotation.

The system is the SSP's: ``FREQ`` 1.25 Hz at ``NPER`` 400 steps per period
(``h`` = 2 ms, an integer number of nanoseconds), ``PERIODS`` periods from
rest, and the bound load ``LOAD`` = 2 N, not the FMUs' default 5 N: the contact
slips within the first period (the stuck force amplitude k |u| reaches about
1.8 N there, the slip limit is mu n = 1 N), so max |f| over the run is mu n.
"""

from __future__ import annotations

import csv
import importlib.util
import math
import os
import shutil
import stat
import subprocess
import sys
import sysconfig
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
import pytest

from oscillator.timeint.periodicity import fundamental_fields

FREQ, NPER, PERIODS, LOAD, MU = 1.25, 400, 8, 2.0, 0.5
H = 1.0 / (FREQ * NPER)
OMEGA = 2.0 * math.pi * FREQ
FIRST = (PERIODS - 1) * NPER          # index of the first sample of the last period


@dataclass
class HostRun:
    """``x`` [m] at ``t = (FIRST + j) h``, ``j = 0 .. NPER - 1``, and max ``|f|`` [N] over the run."""

    x: np.ndarray
    max_force: float

    @property
    def amp_x(self) -> float:
        """``|X|`` of the last period (``oscillator.timeint.periodicity.fundamental_fields``, as
        ``CosimResult.amp_x``)."""
        return fundamental_fields(self.x, self.x, OMEGA, H)["amp_x"]


def jacobi_reference(contact_fmu, oscillator_fmu):
    """Our driver's ``coupling="jacobi"`` with the given (default) FMUs, ``LOAD`` and ``FREQ`` set
    through FMI, ``PERIODS`` periods at ``NPER`` steps: the reference of every host."""
    import oscillator

    return oscillator.cosimulate(LOAD, FREQ, contact_fmu=contact_fmu, oscillator_fmu=oscillator_fmu,
                                 coupling="jacobi", steps_per_period=NPER, min_periods=PERIODS,
                                 max_periods=PERIODS)


def check(run: HostRun, ref, *, atol_x: float, atol_f: float = 1e-12 * MU * LOAD) -> None:
    """The host ran the bound system: max |f| = mu n of the bound load (default: relative 1e-12, a
    slipping isotropic contact is returned radially onto |f| = mu n, round-off 2e-15 measured), and
    the trajectory (absolute ``atol_x`` [m]) and amp_x (absolute ``atol_x`` plus 1e-12 relative) of
    our driver's Jacobi run."""
    assert abs(run.max_force - MU * LOAD) <= atol_f, run.max_force
    assert run.x.shape == ref.x.shape
    assert np.abs(run.x - ref.x).max() <= atol_x
    assert abs(run.amp_x - ref.amp_x) <= atol_x + 1e-12 * ref.amp_x


# ----------------------------------------------------------------------------- hosts
def check_ssd(ssp, step: float) -> None:
    """``ssp`` is valid SSP 1.0 (fmpy's ``read_ssd(validate=True)``: the schema, element order
    included) and its ``ssd:System`` ends with exactly one OMSimulator annotation
    (``org.openmodelica``, ``oms:FixedStepMaster`` "oms-ma" with tolerances 1e-4, in the
    namespace OMSimulator's own exports declare) whose ``stepSize`` is ``step`` [s], the step of
    the default experiment's OSP annotation too."""
    import zipfile
    from xml.etree import ElementTree as ET

    from fmpy.ssp.ssd import read_ssd

    read_ssd(str(ssp), validate=True)
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
          "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
          "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
    with zipfile.ZipFile(ssp) as zf:
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
    system = root.find("ssd:System", ns)
    assert system[-1].tag == f"{{{ns['ssd']}}}Annotations"
    (ann,) = system.findall("ssd:Annotations/ssc:Annotation", ns)
    assert ann.get("type") == "org.openmodelica"
    (master,) = ann.findall("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", ns)
    assert master.attrib == {"description": "oms-ma", "stepSize": master.get("stepSize"),
                             "absoluteTolerance": "0.0001", "relativeTolerance": "0.0001"}
    (osp,) = root.findall("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/"
                          "osp:FixedStepAlgorithm", ns)
    assert float(master.get("stepSize")) == float(osp.get("baseStepSize")) == step


def run_fmpy(ssp) -> HostRun:
    from fmpy.ssp.simulation import simulate_ssp

    # time advances by repeated addition: stop half a step early for exactly PERIODS * NPER steps
    res = simulate_ssp(str(ssp), stop_time=(PERIODS * NPER - 0.5) * H, step_size=H)
    assert len(res) == PERIODS * NPER
    x = res["oscillator.x"][FIRST - 1:FIRST - 1 + NPER]      # row k: the outputs at t_{k+1}
    return HostRun(x, float(np.hypot(res["contact.f_x"], res["contact.f_y"]).max()))


def libcosim_samples(ssp, series, h: float, steps: int, samples: int) -> dict:
    """``steps`` fixed steps of ``h`` [s] of ``ssp`` in libcosim (libcosimpy, time in integer
    nanoseconds: ``h`` must be one); ``{variable: (times [ns], steps, values)}`` of the ``series``
    ``((component, variable), ...)``, ``samples`` samples from step 0 (tests/fmu/test_ssp3d.py too)."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    h_ns = round(1e9 * h)
    assert h_ns == 1e9 * h
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=h_ns)
    idx = {n: ex.slave_index_from_instance_name(n) for n in ("oscillator", "contact")}
    refs = {n: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for n, i in idx.items()}
    obs = CosimObserver.create_time_series()
    ex.add_observer(obs)
    for comp, name in series:
        obs.start_time_series(idx[comp], refs[comp][name], CosimVariableType.REAL)
    assert ex.step(steps)
    return {name: obs.time_series_real_samples(idx[comp], refs[comp][name], from_step=0, sample_count=samples)
            for comp, name in series}


def run_libcosim(ssp) -> HostRun:
    # (time [ns], step, value) of the steps 0 .. PERIODS NPER - 1 (one more asked: from step 0
    # libcosimpy returns one sample fewer than asked)
    data = libcosim_samples(ssp, (("oscillator", "x"), ("contact", "f_x"), ("contact", "f_y")), H,
                            PERIODS * NPER, PERIODS * NPER + 1)
    steps, t = np.array(data["x"][1]), np.array(data["x"][0]) * 1e-9
    assert np.array_equal(steps[:PERIODS * NPER], np.arange(PERIODS * NPER))
    assert np.allclose(t[:PERIODS * NPER], steps[:PERIODS * NPER] * H, rtol=0, atol=1e-12)
    x = np.array(data["x"][2])[FIRST:FIRST + NPER]
    return HostRun(x, float(np.hypot(data["f_x"][2], data["f_y"][2]).max()))


def ecos_binary(tmp_path: Path) -> Path:
    """ecospy's ``ecos`` CLI made executable, or skip (no ecospy, no libtbb12, no binary)."""
    try:
        import ecospy  # noqa: F401
    except OSError as exc:                       # its library needs libtbb.so.12 (Debian: libtbb12)
        pytest.skip(f"ecospy does not load: {exc}")
    except ImportError:
        pytest.skip("ecospy is not installed")
    src = Path(importlib.util.find_spec("ecospy").origin).parent / "binaries"
    exe = src / "ecos"
    if not exe.is_file():
        pytest.skip("ecospy ships no ecos binary for this platform")
    if not os.access(exe, os.X_OK):              # the wheel may ship it without the executable bit
        shutil.copytree(src, tmp_path / "ecos-bin")
        exe = tmp_path / "ecos-bin" / "ecos"
        exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    probe = subprocess.run([str(exe), "--version"], capture_output=True, text=True, timeout=60)
    if probe.returncode != 0:
        pytest.skip(f"ecos does not run here: {probe.stderr.strip()[-300:]}")
    return exe


def libpython() -> Optional[Path]:
    """The shared libpython of this interpreter, or None (statically linked Python)."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    names = [sysconfig.get_config_var(k) for k in ("INSTSONAME", "LDLIBRARY")]
    dirs = [sysconfig.get_config_var(k) for k in ("LIBDIR", "LIBPL")]
    multiarch = sysconfig.get_config_var("MULTIARCH")
    if dirs[0] and multiarch:
        dirs.append(os.path.join(dirs[0], multiarch))
    for d in filter(None, dirs):
        for n in filter(None, names):
            if (Path(d) / n).is_file():
                return Path(d) / n
    return None


def python_host_environment() -> dict:
    """The environment docs/fmu.md prescribes for a host that is not a Python process, to run the
    pythonfmu FMUs: libpython preloaded (LD_PRELOAD: loaded globally before the FMU), PYTHONHOME
    and PYTHONPATH; nothing else of this process's environment but the FMU code cache."""
    lib = libpython()
    if lib is None:
        pytest.skip("this Python has no shared libpython (a host without Python cannot load it)")
    site = [p for p in sys.path if p.endswith("site-packages") and os.path.isdir(p)]
    env = {"LD_PRELOAD": str(lib), "PYTHONHOME": sys.base_prefix, "PYTHONPATH": os.pathsep.join(site)}
    for key in ("FRICTIONFMU_CACHE_DIR", "HOME"):
        if key in os.environ:
            env[key] = os.environ[key]
    return env


def run_ecos(exe: Path, ssp, run_dir: Path, env: dict, parameter_set: Optional[str]) -> tuple:
    """``ecos simulate`` of ``PERIODS`` periods: ``(HostRun, {column: first row value})``."""
    run_dir.mkdir(parents=True)
    cmd = [str(exe), "simulate", "--path", str(ssp), "--stopTime", repr(PERIODS / FREQ),
           "--stepSize", repr(H), "--noParallel"]
    if parameter_set is not None:
        cmd += ["--parameterSet", parameter_set]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=run_dir, env=env, timeout=600)
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}"
    (out,) = run_dir.glob("*.csv")
    with out.open() as fh:
        rows = list(csv.reader(fh))
    head = [c.strip() for c in rows[0]]
    data = np.array([[float(c) for c in r] for r in rows[1:]])
    t = data[:, head.index("time")]
    assert np.allclose(t, np.arange(len(t)) * H, rtol=0, atol=1e-9)       # row i: t = i h
    col = {name: data[:, i] for i, name in enumerate(head)}
    x = col["oscillator::x[REAL]"][FIRST:FIRST + NPER]
    force = np.hypot(col["contact::f_x[REAL]"], col["contact::f_y[REAL]"])
    return HostRun(x, float(force.max())), {name: v[0] for name, v in col.items()}


def run_container(ssp, work: Path) -> HostRun:
    """fmu-manipulation-toolbox's container FMU of the SSP, simulated by ``fmpy.simulate_fmu``."""
    pytest.importorskip("fmu_manipulation_toolbox")
    import fmpy
    from fmu_manipulation_toolbox.assembly import Assembly

    work.mkdir(parents=True)
    shutil.copy2(ssp, work / Path(ssp).name)
    Assembly(Path(Path(ssp).name), default_step_size=H, fmu_directory=work).make_fmu()
    fmu = work / Path(ssp).with_suffix(".fmu").name
    names = ("modaloscillator2dof.x", "frictioncontact2d.f_x", "frictioncontact2d.f_y")
    res = fmpy.simulate_fmu(str(fmu), stop_time=PERIODS / FREQ, step_size=H, output_interval=H,
                            output=list(names))
    assert len(res) == PERIODS * NPER + 1 and np.allclose(res["time"], np.arange(len(res)) * H, atol=1e-9)
    x = res[names[0]][FIRST:FIRST + NPER]                   # row j: t = j h
    return HostRun(x, float(np.hypot(res[names[1]], res[names[2]]).max()))
