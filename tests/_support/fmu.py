"""Shared helpers of the FMU tests: the session build, an fmpy slave wrapper, input paths.

Import as ``from _support.fmu import fmus, open_contact, ...`` (``fmus`` is a
session fixture: importing it into a test module makes it available there).
The FMUs are built once per session into pytest's base temporary folder by
``build_fmu.build_cached`` into the session's FMU cache (``tests/conftest.py``; later calls,
also from other modules and the library's default lookups, reuse the build).  :data:`Slave` is
the library's public :class:`oscillator.cosim.fmus.FMUSlave` (fmpy's ``FMU2Slave`` with value
references by name and the one log router).
"""

from __future__ import annotations

import importlib.util
import os
import struct
import sys
from pathlib import Path

import numpy as np
import pytest

from oscillator.cosim.fmus import FMUSlave

ROOT = Path(__file__).resolve().parents[2]

K_ISO = {"k_xx": 2.0e5, "k_xy": 0.0, "k_yy": 2.0e5}
K_ANISO = {"k_xx": 2.0e5, "k_xy": 5.0e4, "k_yy": 1.0e5}


def load_build_fmu(root: Path = ROOT):
    """``build_fmu.py`` of the checkout ``root`` as a module (not via ``sys.path``)."""
    name = "build_fmu" if root == ROOT else f"build_fmu_{abs(hash(str(root)))}"
    mod = sys.modules.get(name)
    if mod is not None and Path(mod.__file__).resolve() == (root / "build_fmu.py").resolve():
        return mod
    spec = importlib.util.spec_from_file_location(name, root / "build_fmu.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def session_build(tmp_path_factory) -> dict:
    """The session's pythonfmu build (built on the first call, then found in the cache): what the
    :func:`fmus` fixture returns, for fixtures that need one of its FMUs without that fixture."""
    base = tmp_path_factory.getbasetemp()
    os.environ.setdefault("FRICTIONFMU_CACHE_DIR", str(base / "frictionfmu-cache"))
    # the session's FMU cache (tests/conftest.py), which the library's default lookups use too
    return load_build_fmu().build_cached(os.environ.get("FRICTIONFMU_FMU_CACHE") or base / "fmu-cache")


#: :func:`session_build` in a process of its own: prints the folder of the build's FMUs
_SESSION_BUILD = ("import sys\n"
                  "sys.path.insert(0, sys.argv[1])\n"
                  "from fmu_src.dist import build_cached\n"
                  "print(build_cached(sys.argv[2])['contact'].parent)\n")


def session_build_folder(ctx) -> Path:
    """The folder of the session's pythonfmu build (:func:`session_build`), for a background job
    (``_support.background``: ``ctx``): built in a subprocess if nobody has built it yet (the
    build cache has a lock: a second builder waits and then finds it)."""
    r = ctx.run([sys.executable, "-c", _SESSION_BUILD, ROOT, ctx.environ["FRICTIONFMU_FMU_CACHE"]], cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(f"the session's FMU build failed:\n{r.stderr[-3000:]}")
    return Path(r.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """Build the FMUs once per session: ``{"contact", "oscillator", "contact_load_input", "ssp",
    "contact3d", "oscillator3d", "ssp3d"}``."""
    return session_build(tmp_path_factory)


#: An instantiated FMU with its value references by name (``md``, ``vr``, ``fmu``, ``refs``,
#: ``close``): the library's own wrapper, so the tests open FMUs as the co-simulation does.
Slave = FMUSlave


def state_bytes(fmu) -> bytes:
    """The serialized FMU state of the fmpy slave ``fmu`` (get, serialize, free the copy)."""
    s = fmu.getFMUstate()
    data = bytes(fmu.serializeFMUstate(s))
    fmu.freeFMUstate(s)
    return data


def check_communication_points(path, refused: int) -> None:
    """``fmi2DoStep``'s checks of the communication point (docs/fmu.md, "Communication points").

    On fresh instances of the FMU at ``path`` (any of ours; default parameters, no inputs set):
    a step at a point away from the FMU time (the sequence of issue 19, item 4: 123, 0.1, -50 at
    time 0, and 1e-9, ten times the tolerance), a non-finite point and a step whose end
    ``t + h`` overflows (``DBL_MAX``) are refused with status ``refused`` (native:
    ``fmi2Error``, 3; pythonfmu 0.7: ``fmi2Discard``, 2), an error logged naming the rule, and
    the state bytes unchanged; the instance stays usable (steps at its time are accepted and
    the time follows them, ``fmi2SetFMUstate`` and ``fmi2Reset`` + ``fmi2SetupExperiment`` set
    it), and the state bytes still round-trip.  ``fmi2SetupExperiment`` refuses a non-finite
    start time.
    """
    import math
    import sys

    from fmpy.fmi1 import FMICallException

    big = sys.float_info.max
    log: list = []
    s = Slave(Path(path), "timecheck", log)
    f = s.fmu

    def start(t0):
        f.setupExperiment(startTime=t0)
        f.enterInitializationMode()
        f.exitInitializationMode()

    def refuse(t, h, words):
        before = state_bytes(f)
        del log[:]
        with pytest.raises(FMICallException) as exc:
            f.doStep(t, h)
        assert exc.value.status == refused, (t, h, exc.value)
        assert any(st == 3 and words in msg and "unchanged" in msg for st, msg in log), (t, h, log)
        assert state_bytes(f) == before, (t, h)

    def round_trip():
        data = state_bytes(f)
        copy = f.deSerializeFMUstate(data)
        f.setFMUstate(copy)
        f.freeFMUstate(copy)
        assert state_bytes(f) == data

    try:
        start(0.0)
        for t in (123.0, 0.1, -50.0, 1e-9):
            refuse(t, 0.1, "`currentCommunicationPoint` must be the FMU time")
        for t in (math.nan, math.inf, -math.inf):
            refuse(t, 0.1, "`currentCommunicationPoint` must be finite")
        f.doStep(0.0, 0.1)                      # usable
        f.doStep(0.1, 0.1)
        f.doStep(0.2 + 1e-12, 0.1)              # within 1e-9 * 0.2 of the time 0.1 + 0.1
        t1 = 0.2 + 1e-12 + 0.1                  # the FMU's time: the master's point + h
        copy = f.getFMUstate()
        f.doStep(t1, 0.1)
        refuse(t1, 0.1, "must be the FMU time")
        f.setFMUstate(copy)                     # back at t1
        f.freeFMUstate(copy)
        refuse(t1 + 0.1, 0.1, "must be the FMU time")
        f.doStep(t1, 0.1)
        round_trip()
        # DoStep(t, DBL_MAX) twice: the second step's end t + h overflows
        before = state_bytes(f)
        try:
            f.doStep(t1 + 0.1, big)
        except FMICallException:                # the oscillator's motion overflows: refused
            assert state_bytes(f) == before
        else:                                   # the contact's time is now DBL_MAX
            refuse(t1 + 0.1 + big, big, "the end of the step")
        round_trip()
        # a start time of 1e300: its first step to DBL_MAX overflows, a small one is accepted
        f.reset()
        start(1e300)
        refuse(1e300, big, "the end of the step")
        refuse(0.0, 0.1, "must be the FMU time")
        f.doStep(1e300, 0.1)
        round_trip()
        f.reset()                               # back to time 0 until fmi2SetupExperiment
        start(2.0)
        refuse(0.0, 0.1, "must be the FMU time")
        f.doStep(2.0, 0.1)
        f.doStep(2.1, 0.1)
    finally:
        s.close()
    # a non-finite start time is refused (pythonfmu 0.7: an exception, fmi2Fatal; native: fmi2Error)
    s = Slave(Path(path), "timecheck", log)
    try:
        del log[:]
        with pytest.raises(FMICallException) as exc:
            s.fmu.setupExperiment(startTime=math.nan)
        assert exc.value.status == (3 if refused == 3 else 4)
        assert any("`startTime` must be finite" in msg for _, msg in log), log
    finally:
        s.close()


def open_fmu(path, instance: str, params=None, inputs=None, log=None, init=True) -> Slave:
    """One of our FMUs set up with the values ``params``, then ``inputs`` (name -> value; the
    Integer variables, ``input_hold``, as integers), initialized unless ``init=False``."""
    s = Slave(Path(path), instance, log)
    f = s.fmu
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    types = {v.name: v.type for v in s.md.modelVariables}
    for values in (params or {}, inputs or {}):
        reals = {k: v for k, v in values.items() if types[k] == "Real"}
        ints = {k: v for k, v in values.items() if types[k] == "Integer"}
        if reals:
            f.setReal(s.refs(*reals), [float(v) for v in reals.values()])
        if ints:
            f.setInteger(s.refs(*ints), [int(v) for v in ints.values()])
    if init:
        f.exitInitializationMode()
    return s


def open_contact(path, params=None, u0=(0.0, 0.0), log=None, init=True) -> Slave:
    """FrictionContact2D set up with ``params`` at input ``u0`` (initialized unless ``init=False``)."""
    return open_fmu(path, "contact", params, dict(zip(("u_x", "u_y"), u0)), log, init)


def open_oscillator(path, params=None, log=None, init=True) -> Slave:
    """ModalOscillator2DOF set up with ``params`` (``input_hold`` as an Integer)."""
    return open_fmu(path, "oscillator", params, None, log, init)


def refuse_initialization(s: Slave, log: list, param: str, value: float, word: str, nan_outputs=()) -> None:
    """``param = value`` in initialization mode of ``s`` (opened with ``init=False``, logging
    into ``log``): ``nan_outputs`` read NaN, ``fmi2ExitInitializationMode`` fails and an error
    names ``word`` as an invalid parameter.  Closes ``s``."""
    import math

    from fmpy.fmi1 import FMICallException

    try:
        s.fmu.setReal(s.refs(param), [value])
        if nan_outputs:
            assert all(math.isnan(x) for x in s.fmu.getReal(s.refs(*nan_outputs)))
        with pytest.raises(FMICallException):
            s.fmu.exitInitializationMode()
    finally:
        s.close()
    assert any(word in m and "invalid parameter" in m for lv, m in log if lv >= 3), log


def refuse_step(s: Slave, log: list, inputs: dict, t: float, h: float, words: str, nan_outputs=()) -> None:
    """Set ``inputs`` (name -> value) of ``s`` (logging into ``log``): ``nan_outputs`` read NaN,
    ``fmi2DoStep(t, h)`` is refused (``fmi2Discard`` or ``fmi2Error``) and an error says
    ``doStep rejected`` with ``words``."""
    import math

    from fmpy.fmi1 import FMICallException

    f = s.fmu
    f.setReal(s.refs(*inputs), [float(x) for x in inputs.values()])
    if nan_outputs:
        assert all(math.isnan(x) for x in f.getReal(s.refs(*nan_outputs)))
    del log[:]
    with pytest.raises(FMICallException) as exc:
        f.doStep(t, h)
    assert "status 2" in str(exc.value) or "status 3" in str(exc.value)
    assert any("doStep rejected" in m and words in m for lv, m in log if lv >= 3), log


def shipped_library_imports(slave: str) -> set:
    """``{(module, name)}`` of the ``from contact/oscillator... import name`` statements of the
    slave module ``fmu_src/<slave>`` and of the ``fmu_src/`` modules its FMU ships with it
    (``fmu_src/shipping.py``'s ``infrastructure``: ``fmi_common``, the slave's base): the
    library code the slave runs."""
    import ast

    spec = importlib.util.spec_from_file_location("_support_fmu_shipping", ROOT / "fmu_src" / "shipping.py")
    shipping = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(shipping)
    path = ROOT / "fmu_src" / slave
    found = set()
    for p in [path, *shipping.infrastructure(ROOT, path).values()]:
        for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(n, ast.ImportFrom) and n.module and n.module.split(".")[0] in shipping.LIBRARIES:
                found.update((n.module, a.name) for a in n.names)
    return found


def load_state(fmu, data: bytes) -> None:
    """Load serialized state bytes into the fmpy slave ``fmu`` (deserialize, set, free the copy)."""
    s = fmu.deSerializeFMUstate(bytes(data))
    fmu.setFMUstate(s)
    fmu.freeFMUstate(s)


def drive(s: Slave, u, h=None, loads=None, rng=None, t0=None):
    """Feed samples ``u[1:]``, return the outputs at every sample (feedthrough, then doStep).

    Returns ``(out, slipping)``: ``out`` of shape ``(len(u), 5)`` holds ``f_x, f_y,
    dissipated_energy, w_x, w_y``; ``slipping`` of shape ``(len(u),)``.  The step size is
    ``h``, or random in ``[1e-4, 1)`` drawn from ``rng``; ``loads`` feeds ``normal_load``.
    The first step starts at ``t0`` [s], by default the FMU's own time (``fmi2DoStep`` refuses
    any other), read from its state (value 15 of FrictionContact2D's state format).
    """
    f = s.fmu
    vu = s.refs("u_x", "u_y")
    vo = s.refs("f_x", "f_y", "dissipated_energy", "w_x", "w_y")
    vs = s.refs("slipping")
    out = [f.getReal(vo)]
    slip = [f.getBoolean(vs)[0]]
    t = struct.unpack_from("<d", state_bytes(f), 16 + 8 * 15)[0] if t0 is None else t0
    for i in range(1, len(u)):
        f.setReal(vu, [float(u[i, 0]), float(u[i, 1])])
        if loads is not None:
            f.setReal(s.refs("normal_load"), [float(loads[i])])
        out.append(f.getReal(vo))
        slip.append(f.getBoolean(vs)[0])
        step = h if rng is None else float(rng.uniform(1e-4, 1.0))
        f.doStep(t, step)
        t += step
    return np.array(out), np.array(slip, dtype=bool)


def ellipse(a, b, n_per, cycles=2.0, phase=0.3):
    """Samples of the ellipse ``(a cos th, b sin th)`` [m], ``n_per`` per cycle, shape ``(n, 2)``."""
    th = np.linspace(0.0, 2 * np.pi * cycles, int(n_per * cycles) + 1) + phase
    return np.column_stack([a * np.cos(th), b * np.sin(th)])


def rel(a, b) -> float:
    """Largest absolute difference relative to the largest ``|b|``."""
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))
