"""The two FMUs of the co-simulation: paths, extraction, instantiation, parameters.

The pair of each contact dimension is a row of :data:`PAIRS`: ``FrictionContact2D.fmu`` and
``ModalOscillator2DOF.fmu`` (2D), ``FrictionContact3D.fmu`` and ``ModalOscillator3D.fmu`` (3D), and
the variables the master uses; :data:`PARAMETERS` is the one table of the model's parameters
onto the FMUs' variables (:func:`fmu_parameters`).  The FMUs are built by
``frictionfmu build-fmu`` or ``python build_fmu.py``, or on first use into the user cache
(:func:`default_fmu_paths`; variables and their meaning: ``docs/fmu.md``) in two
builds with the same variables and state format (:data:`FMU_BUILDS`): the
pythonfmu build (``dist/``, the default) and, with ``--native``, the native
build (``dist/native/``: the same Numba kernels compiled into a C FMI library,
no Python at run time; ``docs/native.md``).
:class:`FMUSlave` is one instantiated FMU (fmpy ``FMU2Slave``) with its value
references by name; :class:`FMUPair` holds both FMUs of a pair (2D or 3D), instantiated once
and reset between runs; :func:`initialize_pair` sets a run's parameters and takes both
through initialization.  fmpy is imported only when an FMU is opened.
"""

from __future__ import annotations

import atexit
import itertools
import os
import shutil
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from contact._law3d_step_kernels import AUX_LEN as AUX_3D
from contact._law3d_step_kernels import SETUP_ERRORS as SETUP_ERRORS_3D
from contact._law3d_step_kernels import contact3d_setup
from contact._law_step_kernels import AUX_LEN as AUX_2D
from contact._law_step_kernels import SETUP_ERRORS as SETUP_ERRORS_2D
from contact._law_step_kernels import contact_setup
from contact.validation import FrictionInputError


__all__ = ["CONTACT_FMU", "OSCILLATOR_FMU", "FMU_BUILDS", "PAIRS", "PARAMETERS", "FMUPair", "FMUSlave",
           "PairKind", "check_contact_parameters", "check_fmu_build", "check_pair_variables", "default_fmu_paths",
           "fmu_build_of", "fmu_builds_of", "fmu_parameters", "initialize_pair", "logging_callbacks",
           "release_callbacks"]

CONTACT_FMU = "FrictionContact2D.fmu"
OSCILLATOR_FMU = "ModalOscillator2DOF.fmu"
#: The two builds of the FMUs: ``"pythonfmu"`` (``dist/``) and ``"native"`` (``dist/native/``).
FMU_BUILDS = ("pythonfmu", "native")


@dataclass(frozen=True)
class PairKind:
    """One row of :data:`PAIRS`: the FMU pair of a contact dimension.

    Attributes
    ----------
    d : int
        Directions at the contact (2: ``x, y``; 3: ``x, y, z``, the normal one last).
    models : dict
        The model name of each FMU, ``{"contact": ..., "oscillator": ...}`` (the file is
        ``<model>.fmu``).
    variables : dict
        The variables each FMU must have (the master reads and writes them), by FMU.
    """

    d: int
    models: dict
    variables: dict

    def file(self, kind: str) -> str:
        """``<model>.fmu`` of the FMU ``kind`` (``"contact"``, ``"oscillator"``)."""
        return f"{self.models[kind]}.fmu"

    def pair_text(self, sep: str = ", ") -> str:
        """``"FrictionContact2D.fmu, ModalOscillator2DOF.fmu"`` (``sep`` between the two)."""
        return f"{self.file('contact')}{sep}{self.file('oscillator')}"


#: The FMU pair of each contact dimension (``d``).  A native ModalOscillator3D, once built, is
#: found by the same row (:func:`default_fmu_paths`: its ``native/`` folder first).
PAIRS = {
    2: PairKind(2, {"contact": "FrictionContact2D", "oscillator": "ModalOscillator2DOF"},
                {"contact": ("u_x", "u_y", "f_x", "f_y", "dissipated_energy", "k_xx", "k_xy", "k_yy", "mu",
                             "normal_load"),
                 "oscillator": ("f_x", "f_y", "x", "y", "v_x", "v_y", "frequency", "input_hold")}),
    3: PairKind(3, {"contact": "FrictionContact3D", "oscillator": "ModalOscillator3D"},
                {"contact": ("u_x", "u_y", "u_z", "f_x", "f_y", "f_z", "dissipated_energy", "kt_xx", "kt_xy",
                             "kt_yy", "kn", "mu", "n0", "f0_x", "f0_y"),
                 "oscillator": ("f_x", "f_y", "f_z", "x", "y", "z", "v_x", "v_y", "v_z", "phi_1z", "phi_2z",
                                "f_static_z", "frequency", "input_hold")}),
}
#: Variables a contact FMU of the 2D pair must have (``PAIRS[2]``).
CONTACT_VARIABLES = PAIRS[2].variables["contact"]
#: Variables an oscillator FMU of the 2D pair must have.
OSCILLATOR_VARIABLES = PAIRS[2].variables["oscillator"]
#: A variable that only the 3D FMU of each kind has (``FrictionContact3D``, ``ModalOscillator3D``).
VARIABLE_3D = {"contact": "u_z", "oscillator": "f_z"}

#: The FMU parameters a run sets, from the model: ``(FMU, variable, dimensions, value)``.  In a
#: variable's name ``{r}`` is the mode (1, 2) and ``{c}`` the direction (``x, y``, 3D: ``z`` too;
#: ``{t}``: the tangential ``x, y`` only); ``value(m, r, c)`` reads the run's model ``m``
#: (:class:`oscillator.cosim.checks.CosimModel`: ``system``, ``mode_shape`` (2, d), ``k``, ``kn``,
#: ``mu``, ``load``, and the start ``q0``, ``qd0``, ``f_start``, the frequency ``freq_hz``) at
#: mode ``r`` and direction ``c`` (0-based).  The start force ``f0_*`` (force on the body) is set
#: only when it is not zero (older 2D builds have no ``f0_*``: :func:`fmu_parameters`).
PARAMETERS = (
    ("oscillator", "m_{r}", (2, 3), lambda m, r, c: m.system.mass[r]),
    ("oscillator", "f_{r}", (2, 3), lambda m, r, c: m.system.freq_hz[r]),
    ("oscillator", "zeta_{r}", (2, 3), lambda m, r, c: m.system.damping_ratio[r]),
    ("oscillator", "phi_{r}{c}", (2, 3), lambda m, r, c: m.mode_shape[r, c]),
    ("oscillator", "Q_{r}", (2, 3), lambda m, r, c: m.system.force_amplitude[r]),
    ("oscillator", "alpha_{r}", (2, 3), lambda m, r, c: m.system.force_phase_deg[r]),
    ("oscillator", "frequency", (2, 3), lambda m, r, c: m.freq_hz),
    ("oscillator", "q0_{r}", (2, 3), lambda m, r, c: m.q0[r]),
    ("oscillator", "qd0_{r}", (2, 3), lambda m, r, c: m.qd0[r]),
    ("oscillator", "f_static_z", (3,), lambda m, r, c: m.load),  # the preload balanced at u = 0
    ("contact", "k_xx", (2,), lambda m, r, c: m.k[0, 0]),
    ("contact", "k_xy", (2,), lambda m, r, c: m.k[0, 1]),
    ("contact", "k_yy", (2,), lambda m, r, c: m.k[1, 1]),
    ("contact", "kt_xx", (3,), lambda m, r, c: m.k[0, 0]),
    ("contact", "kt_xy", (3,), lambda m, r, c: m.k[0, 1]),
    ("contact", "kt_yy", (3,), lambda m, r, c: m.k[1, 1]),
    ("contact", "kn", (3,), lambda m, r, c: m.kn),
    ("contact", "mu", (2, 3), lambda m, r, c: m.mu),
    ("contact", "normal_load", (2,), lambda m, r, c: m.load),
    ("contact", "n0", (3,), lambda m, r, c: m.load),
    ("contact", "f0_{t}", (2, 3), lambda m, r, c: -m.f_start[c]),
)


def fmu_parameters(kind: str, model: Any, variables=None) -> dict:
    """The real parameters of the FMU ``kind`` (``"contact"``, ``"oscillator"``) for the run's
    ``model`` (:data:`PARAMETERS`), ``{variable: value}`` in the table's order.

    ``variables``: the FMU's variables; without ``f0_x``, ``f0_y`` a start force that is not zero
    is refused (an older build).
    """
    d = model.d
    out = {}
    for fmu, name, dims, value in PARAMETERS:
        if fmu != kind or d not in dims:
            continue
        if "{t}" in name and model.f_start[0] == 0.0 and model.f_start[1] == 0.0:
            continue                        # at rest: the FMU's own start (relaxed)
        for r in range(2) if "{r}" in name else (0,):
            cs = range(d) if "{c}" in name else range(2) if "{t}" in name else (0,)
            for c in cs:
                out[name.format(r=r + 1, c="xyz"[c], t="xyz"[c])] = value(model, r, c)
    if kind == "contact" and variables is not None and not all(v in variables for v in out):
        raise FrictionInputError(
            "`contact_fmu` has no parameters f0_x, f0_y (an older build): it cannot start "
            "with the contact force of `initial`; rebuild it with `frictionfmu build-fmu`")
    return out


def check_fmu_build(fmus: Any, name: str = "fmus") -> str:
    """``fmus`` validated as one of :data:`FMU_BUILDS` (``None``: ``"pythonfmu"``)."""
    if fmus is None:
        return "pythonfmu"
    if not (isinstance(fmus, str) and fmus in FMU_BUILDS):
        raise FrictionInputError(f"`{name}` must be one of {', '.join(map(repr, FMU_BUILDS))}, got {fmus!r}")
    return fmus


def _build_hint(native: bool) -> str:
    return "`frictionfmu build-fmu --native`" if native else "`frictionfmu build-fmu`"


def default_fmu_paths(directory=None, *, native: bool = False, build: bool = True,
                      three_d: bool = False) -> tuple[Path, Path]:
    """``(contact, oscillator)`` FMU paths: the pair a co-simulation runs when none is given.

    ``directory`` if given, else ``$FRICTIONFMU_DIST`` if set, else ``./dist`` if it holds a pair
    built from the current sources, else the user cache, where the pair is built once (keyed by
    version and source digest; :func:`fmu_src.dist.find_fmus`, :func:`fmu_src.dist.cached_build`).
    ``native=True``: the ``native/`` folder of each (where ``frictionfmu build-fmu --native`` writes
    the native FMUs), or the cache's native build for this platform.  ``build=False`` never builds.
    ``three_d=True``: the 3D pair ``FrictionContact3D.fmu`` and ``ModalOscillator3D.fmu``
    (:data:`PAIRS`); with ``native=True`` and a native folder without ModalOscillator3D.fmu (built
    before it existed), the native FrictionContact3D.fmu beside the native 2D contact with the
    pythonfmu ModalOscillator3D.fmu.
    """
    from fmu_src.dist import find_fmus  # lazy: the build code is needed only when no path is given

    try:
        try:
            contact, oscillator, _ = find_fmus(directory, native=native, build=build, three_d=three_d)
            if native and three_d and not Path(oscillator).is_file():
                raise ValueError("no native ModalOscillator3D.fmu")
        except ValueError:                  # an older native folder: the native contact beside the 2D one
            native2d = find_fmus(directory, native=True, build=build)[0]
            oscillator = find_fmus(directory, build=build, three_d=True)[1]
            contact = Path(native2d).parent / PAIRS[3].file("contact")
            if not contact.is_file():
                raise FrictionInputError(f"no native {PAIRS[3].file('contact')} beside the native 2D contact "
                                         f"({contact})") from None
    except RuntimeError as exc:             # the build failed (e.g. no toolchain for native)
        raise FrictionInputError(f"no {'native ' if native else ''}FMUs found and building them "
                                 f"failed: {str(exc).strip().splitlines()[-1][:300]}") from exc
    return Path(contact), Path(oscillator)


def fmu_build_of(*fmus) -> str:
    """The build of FMUs: ``"native"`` if every one says ``needsExecutionTool="false"`` in its
    model description, else ``"pythonfmu"`` (a pythonfmu FMU needs its Python interpreter).

    ``fmus``: fmpy model descriptions or ``.fmu`` paths.
    """
    mds = []
    for f in fmus:
        if not hasattr(f, "coSimulation"):
            from fmpy import read_model_description

            f = read_model_description(str(f))
        mds.append(f)
    native = all(md.coSimulation is not None and not md.coSimulation.needsExecutionTool for md in mds)
    return "native" if native and mds else "pythonfmu"


def fmu_builds_of(contact, oscillator) -> dict:
    """The build of each FMU of a pair: ``{"contact": ..., "oscillator": ...}``, each
    ``"native"`` or ``"pythonfmu"`` (:func:`fmu_build_of`; model descriptions or paths).

    A pair may mix the builds (``cosim --native`` with a 3D model: the native contact and the
    pythonfmu ModalOscillator3D); ``fmu_build_of(contact, oscillator)`` is ``"native"`` only when
    both are.
    """
    return {"contact": fmu_build_of(contact), "oscillator": fmu_build_of(oscillator)}


def check_contact_parameters(k, mu: float, load: float, kn: Optional[float] = None) -> None:
    """Raise unless the contact FMU takes these parameters: the rules its
    ``fmi2ExitInitializationMode`` applies, checked before any FMU runs.

    ``kn`` ``None``: FrictionContact2D (``k_xx, k_xy, k_yy, mu, normal_load``; the kernel
    ``contact._law_step_kernels.contact_setup``), else FrictionContact3D with the preload ``load``
    (``kt_xx, kt_xy, kt_yy, kn, mu, n0``; ``contact._law3d_step_kernels.contact3d_setup``): the
    kernels both builds of the FMUs run, so the ranges are exactly those of ``docs/fmu.md``
    (``k`` and ``kn`` in [1e-300, 1e300] N/m, the slip limit ``mu * load`` 0 or in [1e-300, 1e300]
    N, ``k`` over it in [1e-300, 1e300] 1/m).

    Raises
    ------
    FrictionInputError
        The FMU's message, "`kn` must be in [1e-300, 1e300] N/m, got kt_xx=20.0, ...", after
        "the FrictionContact3D FMU does not take this contact: ".
    """
    k = np.asarray(k, dtype=float)
    if kn is None:
        names = ("k_xx", "k_xy", "k_yy", "mu", "normal_load")
        par, errors, what = [k[0, 0], k[0, 1], k[1, 1], mu, load], SETUP_ERRORS_2D, "FrictionContact2D"
        code = contact_setup(np.array(par, dtype=float), np.zeros(AUX_2D))
    else:
        names = ("kt_xx", "kt_xy", "kt_yy", "kn", "mu", "n0")
        par, errors, what = [k[0, 0], k[0, 1], k[1, 1], kn, mu, load], SETUP_ERRORS_3D, "FrictionContact3D"
        code = contact3d_setup(np.array(par, dtype=float), np.zeros(AUX_3D))
    if code:
        var, rule = errors[code]
        got = ", ".join(f"{n}={float(v)!r}" for n, v in zip(names, par))
        raise FrictionInputError(f"the {what} FMU does not take this contact (its parameter limits, "
                                 f"docs/fmu.md): `{var}` {rule}, got {got}")


def check_pair_variables(slave: "FMUSlave", kind: str, path, d: int) -> None:
    """Raise unless ``slave`` is the FMU ``kind`` ("contact", "oscillator") of the pair of
    dimension ``d`` (:data:`PAIRS`): a 3D FMU where the 2D pair runs (a 2D contact: Table 1, or a
    ``--model`` contact without ``kn``), or an FMU without a variable the master uses."""
    pair = PAIRS[d]
    if d == 2 and VARIABLE_3D[kind] in slave.vr:
        raise FrictionInputError(
            f"`{kind}_fmu` {str(path)!r} is a {PAIRS[3].models[kind]} FMU (it has {VARIABLE_3D[kind]!r}), but the "
            f"contact is 2D: the 2D pair ({pair.pair_text()}) runs Table 1 and a model contact without kn, n0; "
            f"the 3D pair needs a model with a 3D contact (kn, n0)")
    missing = [n for n in pair.variables[kind] if n not in slave.vr]
    if missing:
        what = "3D (kn, n0)" if d == 3 else "2D"
        raise FrictionInputError(
            f"the contact is {what}: `{kind}_fmu` must be a {pair.models[kind]} FMU, but {str(path)!r} has no "
            f"variable {missing[0]!r} (the {d}D pair is {pair.pair_text(' and ')})")


_EXTRACTED: dict = {}


def _cleanup_extracted() -> None:
    for d in list(_EXTRACTED.values()):
        shutil.rmtree(d, ignore_errors=True)
    _EXTRACTED.clear()


atexit.register(_cleanup_extracted)


def _extract(path: Path) -> str:
    """Extract an FMU once per process (removed at exit)."""
    from fmpy import extract

    key = (str(path.resolve()), path.stat().st_mtime_ns)
    d = _EXTRACTED.get(key)
    if d is None or not os.path.isdir(d):
        d = extract(str(path))
        _EXTRACTED[key] = d
    return d


# ------------------------------------------------------------- FMU log messages
# fmpy's logger proxy (``fmpy.logging.addLoggerProxy``: a native function that formats the FMU's
# printf-style messages before they reach Python) keeps ONE process-wide Python logger, the one
# of the callbacks it was last given, and every FMU whose callbacks go through the proxy calls it
# (fmpy's default callbacks included).  A logger made per instance therefore collects the
# messages of every FMU while it lives and dangles once its instance is gone: the next message
# of any FMU (e.g. a native FMU's fmi2Error) calls freed memory and crashes the process.  So all
# instances share one logger that lives as long as the process and routes each message by the
# instance's ``componentEnvironment`` (messages of other FMUs go to fmpy's default printer).
_LOG_ROUTES: dict = {}
_LOG_KEYS = itertools.count(1)
_LOG_ROUTER: list = []          # [the permanent ctypes logger], made on first use


def _route_log_message(env, instance, status, category, message) -> None:
    log = _LOG_ROUTES.get(env)
    if log is not None:
        log.append((int(status), (message or b"").decode("utf-8", "replace")))
        return
    from fmpy.fmi2 import printLogMessage  # lazy: fmpy is imported only when an FMU is opened

    printLogMessage(env, instance, status, category, message)


def _log_router():
    """The permanent logger, installed as the proxy's target (again, if something replaced it)."""
    from ctypes import byref

    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    if not _LOG_ROUTER:
        _LOG_ROUTER.append(fmi2CallbackLoggerTYPE(_route_log_message))
    try:
        from fmpy.logging import addLoggerProxy
    except Exception:  # pragma: no cover - older fmpy: no proxy, unformatted messages
        return None
    cb = fmi2CallbackFunctions()
    cb.logger = _LOG_ROUTER[0]
    addLoggerProxy(byref(cb))      # the proxy's logger is now the router; cb.logger the proxy
    return cb.logger


def logging_callbacks(log: list):
    """fmpy ``fmi2CallbackFunctions`` that collect one FMU instance's log messages in ``log``.

    ``log`` receives ``(status, message)`` tuples (message formatted by fmpy's
    proxy when available).  Pass the callbacks to ``FMU2Slave.instantiate``, keep
    them as long as the instance lives and hand them to :func:`release_callbacks`
    after ``fmi2FreeInstance``.  Safe with any number of instances (see the
    comment above: never one logger per instance).
    """
    from fmpy import calloc, free
    from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions

    key = next(_LOG_KEYS)
    _LOG_ROUTES[key] = log
    cb = fmi2CallbackFunctions()
    proxy = _log_router()
    cb.logger = proxy if proxy is not None else _LOG_ROUTER[0]
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = key
    return cb


def release_callbacks(callbacks) -> None:
    """Stop routing the messages of :func:`logging_callbacks`' ``callbacks`` (idempotent)."""
    if callbacks is not None:
        _LOG_ROUTES.pop(callbacks.componentEnvironment, None)


class FMUSlave:
    """An instantiated FMU with its value references by name.

    Parameters
    ----------
    path : path
        The ``.fmu`` file (extracted once per process, removed at exit).
    instance_name : str
    log : list, optional
        Collects ``(status, message)`` of the FMU's log messages (then all
        categories are logged).

    Attributes
    ----------
    md : fmpy model description
    vr : dict
        Value reference of each variable by name.
    fmu : fmpy.fmi2.FMU2Slave
    """

    def __init__(self, path: Path, instance_name: str, log: Optional[list] = None) -> None:
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        if not Path(path).is_file():
            raise FrictionInputError(
                f"FMU not found: {str(path)!r} (build it with `frictionfmu build-fmu`, or pass its path)")
        try:
            self.md = read_model_description(str(path))
        except Exception as exc:            # not a zip, no/invalid modelDescription.xml, ...
            raise FrictionInputError(f"not an FMU: {str(path)!r} ({type(exc).__name__}: "
                                     f"{str(exc)[:120]!r})") from None
        if self.md.coSimulation is None:
            raise FrictionInputError(f"not a co-simulation FMU: {str(path)!r}")
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=_extract(Path(path)),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self._callbacks = None
        if log is None:
            _log_router()                 # fmpy's default callbacks go through the proxy too
            self.fmu.instantiate(loggingOn=False)
        else:
            self._instantiate_logging(log)

    def _instantiate_logging(self, log: list) -> None:
        self._callbacks = logging_callbacks(log)
        weakref.finalize(self, _LOG_ROUTES.pop, self._callbacks.componentEnvironment, None)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)

    def refs(self, *names) -> list:
        """Value references of the variables ``names``."""
        return [self.vr[n] for n in names]

    def close(self, terminate: bool = True) -> None:
        """``fmi2Terminate`` (unless ``terminate`` is false: an FMU never initialized, where
        FMI 2.0 allows only ``fmi2FreeInstance``) and ``fmi2FreeInstance`` (errors ignored)."""
        calls = (self.fmu.terminate, self.fmu.freeInstance) if terminate else (self.fmu.freeInstance,)
        for call in calls:
            try:
                call()
            except Exception:
                pass
        release_callbacks(self._callbacks)


class FMUPair:
    """The two FMUs of the 2D or the 3D pair, instantiated once and reused for several runs
    (``fmi2Reset``).

    Parameters
    ----------
    contact_fmu, oscillator_fmu : path, optional
        Default :func:`default_fmu_paths` of the build ``fmus`` (a path given wins; a pair
        nobody built is built once into the user cache).
    fmus : {"pythonfmu", "native"}, optional
        Which build the default paths point to (default ``"pythonfmu"``).
    three_d : bool, optional
        The 3D pair (``FrictionContact3D.fmu``, ``ModalOscillator3D.fmu``; :data:`PAIRS`) instead
        of the 2D one (default).

    Attributes
    ----------
    d : int
        Directions at the contact: 2 or 3 (:data:`PAIRS`).
    fmu_build : str
        The build that runs: ``"native"`` if both model descriptions say
        ``needsExecutionTool="false"``, else ``"pythonfmu"`` (read from the
        FMUs, so it is right for paths given too).
    fmu_builds : dict
        The build of each, ``{"contact": ..., "oscillator": ...}`` (:func:`fmu_builds_of`).

    Raises
    ------
    FrictionInputError
        An FMU not found, not an FMU, or not the FMU of its kind of the pair
        (:func:`check_pair_variables`).
    """

    def __init__(self, contact_fmu=None, oscillator_fmu=None, *, fmus: str = "pythonfmu",
                 three_d: bool = False) -> None:
        native = check_fmu_build(fmus) == "native"
        self.d = 3 if three_d else 2
        if contact_fmu is None or oscillator_fmu is None:
            dc, do = default_fmu_paths(native=native, three_d=three_d)
        self.contact_path = Path(contact_fmu) if contact_fmu is not None else dc
        self.oscillator_path = Path(oscillator_fmu) if oscillator_fmu is not None else do
        for name, p in (("contact_fmu", self.contact_path), ("oscillator_fmu", self.oscillator_path)):
            if not p.is_file():
                raise FrictionInputError(f"`{name}` not found: {str(p)!r} (build the FMUs with "
                                         f"{_build_hint(native)}, or pass the path)")
        self.oscillator = FMUSlave(self.oscillator_path, "oscillator")
        try:
            self.contact = FMUSlave(self.contact_path, "contact")
        except BaseException:
            self.oscillator.close(terminate=False)
            raise
        try:
            for kind, slave, path in (("contact", self.contact, self.contact_path),
                                      ("oscillator", self.oscillator, self.oscillator_path)):
                check_pair_variables(slave, kind, path, self.d)
        except FrictionInputError:
            self.contact.close(terminate=False)
            self.oscillator.close(terminate=False)
            raise
        self.fmu_build = fmu_build_of(self.contact.md, self.oscillator.md)
        self.fmu_builds = fmu_builds_of(self.contact.md, self.oscillator.md)
        self._used = False

    def reset(self) -> None:
        """``fmi2Reset`` both FMUs, unless this is their first run."""
        if self._used:
            self.oscillator.fmu.reset()
            self.contact.fmu.reset()
        self._used = True

    def close(self) -> None:
        """Terminate (if they ever ran) and free both FMUs."""
        self.contact.close(terminate=self._used)
        self.oscillator.close(terminate=self._used)

    def __enter__(self) -> "FMUPair":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def initialize_pair(pair: FMUPair, model: Any, input_hold: int):
    """Reset both FMUs, set the run's parameters (:func:`fmu_parameters` of ``model``), initialize;
    return ``(motion, force)`` at ``t = 0``.

    The oscillator leaves initialization first; its displacement ``(x, y)`` (3D: ``z`` too)
    is the contact's input when the contact leaves initialization.  Returns
    the oscillator's outputs ``[x, y, v_x, v_y]`` (3D: ``[x, y, z, v_x, v_y, v_z]``) and the
    contact's ``[f_x, f_y, dissipated_energy]`` (3D: ``[f_x, f_y, f_z, ...]``; force on the body)
    as lists.
    """
    dirs = "xyz"[:pair.d]
    oparams = fmu_parameters("oscillator", model)
    cparams = fmu_parameters("contact", model, pair.contact.vr)
    pair.reset()
    osc, con = pair.oscillator, pair.contact
    of, cf = osc.fmu, con.fmu
    of.setupExperiment(startTime=0.0)
    cf.setupExperiment(startTime=0.0)
    of.enterInitializationMode()
    cf.enterInitializationMode()
    of.setReal(osc.refs(*oparams), [float(v) for v in oparams.values()])
    of.setInteger(osc.refs("input_hold"), [input_hold])
    cf.setReal(con.refs(*cparams), [float(v) for v in cparams.values()])
    of.exitInitializationMode()
    motion = of.getReal(osc.refs(*dirs, *(f"v_{c}" for c in dirs)))
    cf.setReal(con.refs(*(f"u_{c}" for c in dirs)), motion[:pair.d])
    cf.exitInitializationMode()
    return motion, cf.getReal(con.refs(*(f"f_{c}" for c in dirs), "dissipated_energy"))
