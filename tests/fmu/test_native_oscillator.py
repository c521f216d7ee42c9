"""Native ModalOscillator2DOF.fmu and ModalOscillator3D.fmu: the exact modal step as Numba kernels
behind one C FMI wrapper (``fmu_src/native/oscillator.c``).

The kernels (``oscillator/model/_discretize_kernels.py``: Van Loan's block
matrix exponential by Pade scaling and squaring, no scipy) are recomputed when
the step size changes; the 3D oscillator composes the same two-direction kernels
in modal coordinates (``fmu_src/native/kernels.py``).  Reference: the pythonfmu
build of the same model (the same Pade kernel through ``ModalPropagator``, with
numpy's products; the 3D slave forms the modal forces and the motion in
Python), 1e-12 relative over whole runs, for fixed, alternating and random step
sizes and both input holds; the initial outputs equal (the same products in
the same order).  Each parametrised test runs for both models.
"""

from __future__ import annotations

import math
import struct
import zlib

import numpy as np
import pytest

pytest.importorskip("ziglang")

from _support.native import harness  # noqa: E402

H = harness()
TOL = 1e-12
PARAMS = {"q0_1": 0.1, "q0_2": -0.05, "qd0_2": -0.3, "frequency": 1.25, "alpha_2": 30.0, "Q_1": 1.5,
          "zeta_2": 0.05, "phi_2y": -0.8}
#: the 3D oscillator: normal mode-shape components and the static normal force too
PARAMS3D = dict(PARAMS, phi_1z=0.45, phi_2z=-0.35, f_static_z=0.7)
#: key of the native build -> (its parameters, its inputs, its state tag)
MODELS = {"oscillator": (PARAMS, ("f_x", "f_y"), b"MO2D"),
          "oscillator3d": (PARAMS3D, ("f_x", "f_y", "f_z"), b"MO3D")}


@pytest.fixture(scope="module")
def nat():
    return H.native_build()


@pytest.fixture(params=list(MODELS))
def model(request):
    """The key of one oscillator of the native build (``pythonfmu_<key>``: its pythonfmu build)."""
    return request.param


def _steps(kind, n, rng):
    if kind == "fixed":
        return np.full(n, 1.0 / (1.3 * 400))
    if kind == "alternating":
        return np.where(np.arange(n) % 2 == 0, 1e-3, 3e-3)
    return rng.uniform(1e-4, 2e-2, n)


@pytest.mark.parametrize("kind", ["fixed", "alternating", "random"])
@pytest.mark.parametrize("hold", [1, 0])
def test_native_equals_pythonfmu(nat, model, kind, hold):
    params, inputs, _ = MODELS[model]
    rng = np.random.default_rng(11 + hold)
    n = 1500 if kind == "fixed" else 600
    h = _steps(kind, n, rng)
    f = 0.05 * rng.standard_normal((n, len(inputs))).cumsum(axis=0)
    native = H.run_oscillator(nat[model], f, h, params, hold)
    python = H.run_oscillator(nat[f"pythonfmu_{model}"], f, h, params, hold)
    assert H.max_rel(python, native) <= TOL
    assert native[0].tolist() == python[0].tolist()          # initial outputs: the same products


def test_long_steps(nat, model):
    """Steps over several periods (large ``h M``: Pade 13 with squaring)."""
    params, inputs, _ = MODELS[model]
    h = np.array([0.5, 1.7, 3.3, 0.01, 2.2, 5.0])
    f = np.array([[0.1, 0.0, 0.2], [0.2, -0.1, 0.0], [0.0, 0.3, -0.1], [0.1, 0.1, 0.1], [-0.2, 0.0, 0.3],
                  [0.0, 0.0, 0.0]])[:, :len(inputs)]
    native = H.run_oscillator(nat[model], f, h, params, 1)
    python = H.run_oscillator(nat[f"pythonfmu_{model}"], f, h, params, 1)
    assert H.max_rel(python, native) <= TOL



def _rules():
    b = H.load_build()
    return ([("oscillator", name, rule) for name, rule in b.OSCILLATOR_RULES]
            + [("oscillator3d", name, rule) for name, rule in b.OSCILLATOR3D_RULES])


@pytest.mark.parametrize("key, name, rule", _rules())
def test_parameter_rules_match_the_pythonfmu_slave(nat, key, name, rule):
    """Each rule of build.OSCILLATOR_RULES (OSCILLATOR3D_RULES): both builds reject the bad value,
    naming the parameter."""
    bad = {"R_FINITE": math.nan, "R_POSITIVE": 0.0, "R_NONNEG": -1.0, "R_BINARY": 2}[rule]
    for build, expect in ((key, 3), (f"pythonfmu_{key}", None)):
        s = H.Slave(nat[build])
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.set(**{name: bad})
        status = H.status(s.fmu.exitInitializationMode)
        assert status == (expect or status) and status >= 3, (build, status)
        assert any(f"`{name}`" in m for _, m in s.log), s.log
        s.close()
    # a valid value of the same parameter passes in the native build
    s = H.Slave(nat[key])
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**{name: {"R_BINARY": 0, "R_POSITIVE": 1.0}.get(rule, 0.0)})
    s.fmu.exitInitializationMode()
    s.close()



def _drive(s, fs, t0=0.0, h=0.004):
    inputs = H.oscillator_io(s)[0]
    out = []
    for i, fx in enumerate(fs):
        s.set(**dict(zip(inputs, (fx, -0.5 * fx, 0.25 * fx))))
        s.fmu.doStep(t0 + h * i, h)
        out.append(s.get(*H.oscillator_io(s)[1]))
    return np.array(out)


@pytest.mark.parametrize("key, name", [(k, n) for k, (_, inputs, _) in MODELS.items() for n in inputs])
def test_nonfinite_input_is_an_error_and_leaves_the_state(nat, key, name):
    params = MODELS[key][0]
    fs = 0.3 * np.sin(np.linspace(0.0, 4.0, 30))
    ref = H.initialized(nat[key], **params)
    s = H.initialized(nat[key], **params)
    _drive(ref, fs[:10])
    _drive(s, fs[:10])
    s.set(**{name: math.nan})
    assert H.status(s.fmu.doStep, 0.04, 0.004) == 3
    assert f"input `{name}` must be finite" in s.log[-1][1]
    assert H.status(s.fmu.doStep, 0.04, -1.0) == 3
    assert np.array_equal(_drive(s, fs[10:], 0.04), _drive(ref, fs[10:], 0.04))
    s.close()
    ref.close()


@pytest.mark.parametrize("t", [123.0, 0.1, -50.0, 0.04 + 1e-9, math.nan, math.inf])
def test_step_away_from_the_fmu_time_is_an_error_and_changes_nothing(nat, model, t):
    """Issue 19, item 4: the oscillator integrated from whatever time it was given (its
    excitation is ``Q cos(2 pi f t + alpha)``).  Now ``fmi2Error``, ``fmi2LastSuccessfulTime``
    stays, and the run goes on bit for bit as one without the call."""
    fs = 0.3 * np.sin(np.linspace(0.0, 4.0, 30))
    ref = H.initialized(nat[model], **MODELS[model][0])
    s = H.initialized(nat[model], **MODELS[model][0])
    _drive(ref, fs[:10])
    _drive(s, fs[:10])
    assert H.status(s.fmu.doStep, t, 0.004) == 3
    words = "must be finite" if not math.isfinite(t) else "must be the FMU time 0.04"
    assert "`currentCommunicationPoint` " + words in s.log[-1][1] and "unchanged" in s.log[-1][1], s.log
    assert s.fmu.getRealStatus(2) == ref.fmu.getRealStatus(2)     # fmi2LastSuccessfulTime
    assert np.array_equal(_drive(s, fs[10:], 0.04), _drive(ref, fs[10:], 0.04))
    s.close()
    ref.close()


@pytest.mark.parametrize("src, dst", [("", "pythonfmu_"), ("pythonfmu_", ""), ("", "")])
def test_state_bytes_cross_builds(nat, model, src, dst):
    src, dst = src + model, dst + model
    fs = 0.3 * np.sin(np.linspace(0.0, 6.0, 80))
    a = H.initialized(nat[src], **MODELS[model][0])
    _drive(a, fs[:40])
    a.set(f_x=0.7, f_y=0.1)
    st = a.fmu.getFMUstate()
    data = a.fmu.serializeFMUstate(st)
    a.fmu.freeFMUstate(st)
    b = H.initialized(nat[dst])
    st = b.fmu.deSerializeFMUstate(data)
    b.fmu.setFMUstate(st)
    b.fmu.freeFMUstate(st)
    st = b.fmu.getFMUstate()
    assert b.fmu.serializeFMUstate(st) == data                     # the same bytes back
    b.fmu.freeFMUstate(st)
    # restored outputs are C z (the step's outputs come from C [Phi, Gamma]): equal to round-off.
    # Not the pythonfmu ModalOscillator3D's: its _load_state keeps the outputs it had before
    # (fmu_src/modaloscillator3d.py does not recompute them; the trajectory below is right)
    out = H.oscillator_io(a)[1]
    if dst != "pythonfmu_oscillator3d":
        assert H.max_rel([a.get(*out)], [b.get(*out)]) <= 1e-14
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
    (lambda v, d: v[:-1], "must hold {n} values"), (lambda v, d: v[:6 + d] + (2.0,) + v[7 + d:], "flags"),
    (lambda v, d: v[:5 + d] + (0.0,) + v[6 + d:], "step > 0"),
    (lambda v, d: v[:8 + 2 * d] + (-1.0,) + v[9 + 2 * d:], "`m_1`"),
    (lambda v, d: v[:-1] + (0.5,), "`input_hold` must be an integer")])
def test_corrupt_state_is_rejected(nat, model, change, words):
    """The state: z (4), time, the previous input (d) and step, has_previous, initialized, the
    inputs (d), the parameters (m_1 first, input_hold last)."""
    tag, d = MODELS[model][2], len(MODELS[model][1])
    s = H.initialized(nat[model])
    _drive(s, [0.1, 0.2])
    st = s.fmu.getFMUstate()
    data = s.fmu.serializeFMUstate(st)
    s.fmu.freeFMUstate(st)
    n = (len(data) - 20) // 8
    vals = struct.unpack(f"<{n}d", data[16:-4])
    from fmpy.fmi2 import fmi2FMUstate

    out = H.oscillator_io(s)[1]
    before = s.get(*out)
    assert H.status(s.fmu.deSerializeFMUstate, _encode(tag, 1, change(vals, d)), fmi2FMUstate()) == 3
    assert words.format(n=n) in s.log[-1][1], s.log[-1]
    assert s.get(*out) == before
    _drive(s, [0.3], 0.008)
    s.close()
