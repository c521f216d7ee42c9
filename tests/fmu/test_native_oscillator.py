"""Native ModalOscillator2DOF.fmu: the exact modal step as a Numba kernel behind the C FMI wrapper.

The kernel (``oscillator/model/_discretize_kernels.py``: Van Loan's block
matrix exponential by Pade scaling and squaring, no scipy) is recomputed when
the step size changes.  Reference: the pythonfmu build (``scipy.linalg.expm``
through ``ModalPropagator``), 1e-12 relative over whole runs, for fixed,
alternating and random step sizes and both input holds.
"""

from __future__ import annotations

import importlib.util
import math
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ziglang")
from fmpy.fmi1 import FMICallException  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def _harness():
    name = "frictionfmu_native_harness"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "fmu_src" / "native" / "harness.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


H = _harness()
TOL = 1e-12
PARAMS = {"q0_1": 0.1, "q0_2": -0.05, "qd0_2": -0.3, "frequency": 1.25, "alpha_2": 30.0, "Q_1": 1.5,
          "zeta_2": 0.05, "phi_2y": -0.8}


@pytest.fixture(scope="module")
def nat():
    return H.native_build()


def _steps(kind, n, rng):
    if kind == "fixed":
        return np.full(n, 1.0 / (1.3 * 400))
    if kind == "alternating":
        return np.where(np.arange(n) % 2 == 0, 1e-3, 3e-3)
    return rng.uniform(1e-4, 2e-2, n)


@pytest.mark.parametrize("kind", ["fixed", "alternating", "random"])
@pytest.mark.parametrize("hold", [1, 0])
def test_native_equals_pythonfmu(nat, kind, hold):
    rng = np.random.default_rng(11 + hold)
    n = 1500 if kind == "fixed" else 600
    h = _steps(kind, n, rng)
    f = 0.05 * rng.standard_normal((n, 2)).cumsum(axis=0)
    native = H.run_oscillator(nat["oscillator"], f, h, PARAMS, hold)
    python = H.run_oscillator(nat["pythonfmu_oscillator"], f, h, PARAMS, hold)
    assert H.max_rel(python, native) <= TOL
    assert native[0].tolist() == python[0].tolist()          # initial outputs: the same products


def test_long_steps(nat):
    """Steps over several periods (large ``h M``: Pade 13 with squaring)."""
    h = np.array([0.5, 1.7, 3.3, 0.01, 2.2, 5.0])
    f = np.array([[0.1, 0.0], [0.2, -0.1], [0.0, 0.3], [0.1, 0.1], [-0.2, 0.0], [0.0, 0.0]])
    native = H.run_oscillator(nat["oscillator"], f, h, PARAMS, 1)
    python = H.run_oscillator(nat["pythonfmu_oscillator"], f, h, PARAMS, 1)
    assert H.max_rel(python, native) <= TOL


def _status(call, *args):
    try:
        call(*args)
    except FMICallException as exc:
        return exc.status
    return 0


def _harness_rules():
    return H.load_build().OSCILLATOR_RULES


@pytest.mark.parametrize("name, rule", _harness_rules())
def test_parameter_rules_match_the_pythonfmu_slave(nat, name, rule):
    """Each rule of build.OSCILLATOR_RULES: both builds reject the bad value, naming the parameter."""
    bad = {"R_FINITE": math.nan, "R_POSITIVE": 0.0, "R_NONNEG": -1.0, "R_BINARY": 2}[rule]
    for key, expect in (("oscillator", 3), ("pythonfmu_oscillator", None)):
        s = H.Slave(nat[key])
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.set(**{name: bad})
        status = _status(s.fmu.exitInitializationMode)
        assert status == (expect or status) and status >= 3, (key, status)
        assert any(f"`{name}`" in m for _, m in s.log), s.log
        s.close()
    # a valid value of the same parameter passes in the native build
    s = H.Slave(nat["oscillator"])
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**{name: {"R_BINARY": 0, "R_POSITIVE": 1.0}.get(rule, 0.0)})
    s.fmu.exitInitializationMode()
    s.close()


def _initialized(path, **params):
    s = H.Slave(path)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**params)
    s.fmu.exitInitializationMode()
    return s


def _drive(s, fs, t0=0.0, h=0.004):
    out = []
    for i, fx in enumerate(fs):
        s.set(f_x=fx, f_y=-0.5 * fx)
        s.fmu.doStep(t0 + h * i, h)
        out.append(s.get(*H.OSC_OUT))
    return np.array(out)


@pytest.mark.parametrize("name", ["f_x", "f_y"])
def test_nonfinite_input_is_an_error_and_leaves_the_state(nat, name):
    fs = 0.3 * np.sin(np.linspace(0.0, 4.0, 30))
    ref = _initialized(nat["oscillator"], **PARAMS)
    s = _initialized(nat["oscillator"], **PARAMS)
    _drive(ref, fs[:10])
    _drive(s, fs[:10])
    s.set(**{name: math.nan})
    assert _status(s.fmu.doStep, 0.04, 0.004) == 3
    assert f"input `{name}` must be finite" in s.log[-1][1]
    assert _status(s.fmu.doStep, 0.04, -1.0) == 3
    assert np.array_equal(_drive(s, fs[10:], 0.04), _drive(ref, fs[10:], 0.04))
    s.close()
    ref.close()


@pytest.mark.parametrize("t", [123.0, 0.1, -50.0, 0.04 + 1e-9, math.nan, math.inf])
def test_step_away_from_the_fmu_time_is_an_error_and_changes_nothing(nat, t):
    """Issue 19, item 4: the oscillator integrated from whatever time it was given (its
    excitation is ``Q cos(2 pi f t + alpha)``).  Now ``fmi2Error``, ``fmi2LastSuccessfulTime``
    stays, and the run goes on bit for bit as one without the call."""
    fs = 0.3 * np.sin(np.linspace(0.0, 4.0, 30))
    ref = _initialized(nat["oscillator"], **PARAMS)
    s = _initialized(nat["oscillator"], **PARAMS)
    _drive(ref, fs[:10])
    _drive(s, fs[:10])
    assert _status(s.fmu.doStep, t, 0.004) == 3
    words = "must be finite" if not math.isfinite(t) else "must be the FMU time 0.04"
    assert "`currentCommunicationPoint` " + words in s.log[-1][1] and "unchanged" in s.log[-1][1], s.log
    assert s.fmu.getRealStatus(2) == ref.fmu.getRealStatus(2)     # fmi2LastSuccessfulTime
    assert np.array_equal(_drive(s, fs[10:], 0.04), _drive(ref, fs[10:], 0.04))
    s.close()
    ref.close()


@pytest.mark.parametrize("src, dst", [("oscillator", "pythonfmu_oscillator"),
                                      ("pythonfmu_oscillator", "oscillator"), ("oscillator", "oscillator")])
def test_state_bytes_cross_builds(nat, src, dst):
    fs = 0.3 * np.sin(np.linspace(0.0, 6.0, 80))
    a = _initialized(nat[src], **PARAMS)
    _drive(a, fs[:40])
    a.set(f_x=0.7, f_y=0.1)
    st = a.fmu.getFMUstate()
    data = a.fmu.serializeFMUstate(st)
    a.fmu.freeFMUstate(st)
    b = _initialized(nat[dst])
    st = b.fmu.deSerializeFMUstate(data)
    b.fmu.setFMUstate(st)
    b.fmu.freeFMUstate(st)
    st = b.fmu.getFMUstate()
    assert b.fmu.serializeFMUstate(st) == data                     # the same bytes back
    b.fmu.freeFMUstate(st)
    # restored outputs are C z (the step's outputs come from C [Phi, Gamma]): equal to round-off
    assert H.max_rel([a.get(*H.OSC_OUT)], [b.get(*H.OSC_OUT)]) <= 1e-14
    ya, yb = _drive(a, fs[40:], 0.16), _drive(b, fs[40:], 0.16)
    if src == dst:
        assert np.array_equal(ya, yb)
    else:
        assert H.max_rel(ya, yb) <= TOL
    a.close()
    b.close()


def _encode(tag, version, values):
    body = struct.pack("<4s8sHH", b"FFMU", tag.ljust(8, b"\0"), version, len(values))
    body += struct.pack(f"<{len(values)}d", *values)
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


@pytest.mark.parametrize("change, words", [
    (lambda v: v[:31], "must hold 32 values"), (lambda v: v[:8] + (2.0,) + v[9:], "flags"),
    (lambda v: v[:7] + (0.0,) + v[8:], "step > 0"), (lambda v: v[:12] + (-1.0,) + v[13:], "`m_1`"),
    (lambda v: v[:31] + (0.5,), "`input_hold` must be an integer")])
def test_corrupt_state_is_rejected(nat, change, words):
    s = _initialized(nat["oscillator"])
    _drive(s, [0.1, 0.2])
    st = s.fmu.getFMUstate()
    data = s.fmu.serializeFMUstate(st)
    s.fmu.freeFMUstate(st)
    vals = struct.unpack("<32d", data[16:-4])
    from fmpy.fmi2 import fmi2FMUstate

    before = s.get(*H.OSC_OUT)
    assert _status(s.fmu.deSerializeFMUstate, _encode(b"MO2D", 1, change(vals)), fmi2FMUstate()) == 3
    assert words in s.log[-1][1], s.log[-1]
    assert s.get(*H.OSC_OUT) == before
    _drive(s, [0.3], 0.008)
    s.close()
