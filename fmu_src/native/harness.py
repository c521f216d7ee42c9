"""Helpers shared by the native FMU tests (tests/fmu/test_native_*.py) and benchmarks/bench_native.py.

* :func:`native_build`: the native FMUs (all platforms, with the load-input
  variant), the pythonfmu build they were derived from and the kernel
  objects, built once per source digest into a persistent cache folder
  (``$FRICTIONFMU_NATIVE_CACHE``, default ``~/.cache/frictionfmu/native-build``),
  so reruns take no build time.
* :class:`Slave`: an fmpy ``FMU2Slave`` with value references by name and
  the log captured (:func:`initialized`: one set up and initialized;
  :func:`status`: the status code of a call); :func:`run_contact`, :func:`run_oscillator`: a path
  through one FMU, outputs at every communication point.
* :func:`compile_host`, :func:`extracted`: the C host of ``host/host.c`` and
  FMUs unpacked for it.

Nothing here is shipped inside an FMU.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def load_build():
    """``fmu_src/native/build.py`` as a module (``frictionfmu_native_build``)."""
    name = "frictionfmu_native_build"
    mod = sys.modules.get(name)
    if mod is None:
        spec = importlib.util.spec_from_file_location(name, HERE / "build.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return mod


def cache_dir() -> Path:
    d = os.environ.get("FRICTIONFMU_NATIVE_CACHE")
    return Path(d) if d else Path.home() / ".cache" / "frictionfmu" / "native-build"


def native_build(targets=None) -> dict:
    """The cached native build (``build.build_native_cached``), built if missing."""
    b = load_build()
    return b.build_native_cached(cache_dir(), targets=tuple(targets or b.ALL))


def guid(fmu) -> str:
    from fmpy import read_model_description

    return read_model_description(str(fmu)).guid


def extracted(fmu, dest) -> Path:
    """``fmu`` unpacked into ``dest`` (once)."""
    dest = Path(dest)
    if not (dest / "modelDescription.xml").is_file():
        dest.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(dest)
        for p in (dest / "binaries").rglob("*"):
            if p.is_file():
                p.chmod(0o755)
    return dest


def compile_host(out_dir, name: str = "host", *, target: str | None = None) -> Path:
    """Compile ``host/host.c`` with the system C compiler (gcc/cc), linked with libdl and libm only;
    with ``target`` (``"x86_64-windows-gnu"``), with ``python -m ziglang cc -target`` into ``name.exe``."""
    flags = ["-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter",
             "-I", str(load_build().fmi2_headers())]
    if target is not None:
        exe = Path(out_dir) / f"{name}.exe"
        load_build().zig_cc(target, [*flags, "-o", str(exe), str(HERE / "host" / "host.c")], Path(out_dir))
        return exe
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        raise FileNotFoundError("no C compiler (gcc/cc)")
    exe = Path(out_dir) / name
    subprocess.run([cc, *flags, "-o", str(exe), str(HERE / "host" / "host.c"), "-ldl", "-lm"], check=True)
    return exe


def compile_kernel_bench(out_dir, kernels: Path) -> Path:
    """``host/bench_kernel.c`` linked with the linux64 contact kernel object."""
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    exe = Path(out_dir) / "bench_kernel"
    subprocess.run([cc, "-O2", "-std=c99", "-Wall", "-I", str(kernels), "-o", str(exe),
                    str(HERE / "host" / "bench_kernel.c"), str(kernels / "fc2d-x86_64-unknown-linux-gnu.o"),
                    "-lm"], check=True)
    return exe


class Slave:
    """An instantiated FMU (fmpy) with value references by name; ``log``: ``(status, message)``."""

    def __init__(self, path, name: str = "slave", unzipdir=None) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        from oscillator.cosim.fmus import logging_callbacks  # lazy: fmpy

        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzipdir = unzipdir or extract(str(path))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.log = []
        # the project's log router: fmpy's logger proxy keeps ONE process-wide logger, so a
        # logger per instance would dangle once the instance is gone (oscillator/cosim/fmus.py)
        self._keep = logging_callbacks(self.log)
        self.fmu.instantiate(callbacks=self._keep, loggingOn=True)

    def refs(self, *names):
        return [self.vr[n] for n in names]

    def set(self, **values):
        reals = {k: v for k, v in values.items() if k != "input_hold"}
        if reals:
            self.fmu.setReal(self.refs(*reals), [float(v) for v in reals.values()])
        if "input_hold" in values:
            self.fmu.setInteger(self.refs("input_hold"), [int(values["input_hold"])])

    def get(self, *names):
        return self.fmu.getReal(self.refs(*names))

    def close(self) -> None:
        from oscillator.cosim.fmus import release_callbacks  # lazy: fmpy

        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        release_callbacks(self._keep)


def status(call, *args) -> int:
    """The status of ``call(*args)`` (an fmpy FMU call): 0, or that of the ``FMICallException`` it raised."""
    from fmpy.fmi1 import FMICallException  # lazy: fmpy

    try:
        call(*args)
    except FMICallException as exc:
        return exc.status
    return 0


def initialized(path, **params) -> Slave:
    """A :class:`Slave` of ``path`` set up at time 0 with ``params`` and initialized."""
    s = Slave(path)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**params)
    s.fmu.exitInitializationMode()
    return s


CONTACT_OUT = ("f_x", "f_y", "dissipated_energy", "w_x", "w_y")
OSC_OUT = ("x", "y", "v_x", "v_y")


def contact_outputs(s: Slave) -> list:
    return list(s.get(*CONTACT_OUT)) + [float(s.fmu.getBoolean(s.refs("slipping"))[0])]


def run_contact(path, u, h, params=None, normal_load=None, slave=None) -> np.ndarray:
    """Outputs (f_x, f_y, energy, w_x, w_y, slipping) at ``u[0]`` (end of initialization), ``u[1]``, ...

    ``h[i]``: the step from ``u[i]`` to ``u[i+1]``; ``normal_load`` (N,): the
    load input at each sample (load-input variant).
    """
    s = slave or Slave(path, "contact")
    try:
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        if params:
            s.set(**params)
        s.set(u_x=u[0][0], u_y=u[0][1], **({} if normal_load is None else {"normal_load": normal_load[0]}))
        s.fmu.exitInitializationMode()
        out = [contact_outputs(s)]
        t = 0.0
        for i in range(1, len(u)):
            s.fmu.doStep(t, h[i - 1])
            t += h[i - 1]
            s.set(u_x=u[i][0], u_y=u[i][1], **({} if normal_load is None else {"normal_load": normal_load[i]}))
            out.append(contact_outputs(s))
    finally:
        if slave is None:
            s.close()
    return np.array(out, dtype=float)


def oscillator_io(s: Slave) -> tuple:
    """``(inputs, outputs)`` of an oscillator FMU: ``(f_x, f_y[, f_z])``, ``(x, y[, z], v_x, v_y[, v_z])``."""
    return tuple(tuple(v.name for v in s.md.modelVariables if v.causality == c) for c in ("input", "output"))


def run_oscillator(path, f, h, params=None, hold: int = 1, slave=None) -> np.ndarray:
    """Outputs (x, y[, z], v_x, v_y[, v_z]) at the end of initialization and after each step ``h[i]``
    with input ``f[i]`` (``(f_x, f_y[, f_z])``: ModalOscillator2DOF or ModalOscillator3D)."""
    s = slave or Slave(path, "oscillator")
    inputs, outputs = oscillator_io(s)
    try:
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.set(**dict(params or {}, input_hold=hold))
        s.fmu.exitInitializationMode()
        out = [s.get(*outputs)]
        t = 0.0
        for i in range(len(h)):
            s.set(**dict(zip(inputs, f[i])))
            s.fmu.doStep(t, h[i])
            t += h[i]
            out.append(s.get(*outputs))
    finally:
        if slave is None:
            s.close()
    return np.array(out, dtype=float)


def ellipse(a: float, b: float, n: int, cycles: float = 2.0, phase: float = 0.0) -> np.ndarray:
    """``n`` samples of ``(a cos, b sin)`` over ``cycles`` cycles [m]."""
    th = np.linspace(0.0, 2.0 * np.pi * cycles, n) + phase
    return np.column_stack([a * np.cos(th), b * np.sin(th)])


def max_rel(a, b, floor: float = 0.0) -> float:
    """Largest deviation of ``b`` from ``a`` relative to ``a``'s largest magnitude, per column."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    scale = np.maximum(np.abs(a).max(axis=0), floor)
    scale[scale == 0.0] = 1.0
    return float((np.abs(a - b).max(axis=0) / scale).max())
