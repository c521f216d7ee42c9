"""Native FrictionContact2D.fmu (fmu_src/native/): the library's kernels behind a C FMI wrapper.

Reference values: ``contact.Contact2D.simulate_path`` on the sampled path and
the pythonfmu build of the same sources (``build_fmu.py``), 1e-12 relative
(the largest deviation over a run relative to the largest magnitude of the
output); ``slipping`` identical.  Also the status codes the pythonfmu build
cannot give (fmi2Error, instance unchanged and usable), the call-sequence
checks and the state byte format shared with the pythonfmu build.
"""

from __future__ import annotations

import math
import struct
import zlib

import numpy as np
import pytest

pytest.importorskip("ziglang")

import contact  # noqa: E402
from contact import ContactState  # noqa: E402

from _support.native import harness  # noqa: E402

H = harness()
K_ISO = {"k_xx": 20.0, "k_xy": 0.0, "k_yy": 20.0}
K_ANISO = {"k_xx": 20.0, "k_xy": 5.0, "k_yy": 10.0}
TOL = 1e-12


@pytest.fixture(scope="module")
def nat():
    return H.native_build()


def _paths(kind, n, rng):
    if kind == "ellipse":
        return H.ellipse(0.4, 0.15, n, cycles=3.0)
    if kind == "walk":
        return 0.03 * rng.standard_normal((n, 2)).cumsum(axis=0)
    # a small ellipse that sticks most of the time, drifting
    return H.ellipse(0.05, 0.02, n, cycles=5.0) + np.linspace(0.0, 0.3, n)[:, None]


def _library(k, mu, n, u, f0_body, normal_load=None):
    c = contact.Contact2D([[k["k_xx"], k["k_xy"]], [k["k_xy"], k["k_yy"]]], mu, n)
    r = c.simulate_path(u, ContactState(u[0].copy(), -np.asarray(f0_body, float), 0.0), normal_load=normal_load)
    return np.column_stack([-r.f, r.energy, r.w, r.slipping.astype(float)])


@pytest.mark.parametrize("k", [K_ISO, K_ANISO], ids=["iso", "aniso"])
@pytest.mark.parametrize("kind", ["ellipse", "walk", "sticky"])
@pytest.mark.parametrize("f0", [(0.0, 0.0), (1.0, -1.5), (4.0, 3.0)], ids=["relaxed", "f0", "f0-over"])
def test_native_equals_library_and_pythonfmu(nat, k, kind, f0):
    rng = np.random.default_rng(abs(hash((kind, f0, k["k_xy"]))) % 2**32)
    u = _paths(kind, 500, rng)
    h = rng.uniform(1e-4, 2e-2, len(u))          # random step sizes (the contact ignores them)
    params = dict(k, mu=0.5, normal_load=5.0, f0_x=f0[0], f0_y=f0[1])
    native = H.run_contact(nat["contact"], u, h, params)
    python = H.run_contact(nat["pythonfmu_contact"], u, h, params)
    lib = _library(k, 0.5, 5.0, u, f0)
    assert H.max_rel(lib, native) <= TOL
    assert H.max_rel(python, native) <= TOL
    assert np.array_equal(native[:, 5], lib[:, 5]) and np.array_equal(native[:, 5], python[:, 5])
    assert native[:, 5].any() and not native[:, 5].all() or kind != "ellipse"   # stick and slip


@pytest.mark.parametrize("k", [K_ISO, K_ANISO], ids=["iso", "aniso"])
def test_normal_load_input(nat, k):
    rng = np.random.default_rng(7)
    u = _paths("ellipse", 400, rng)
    nl = 5.0 + 3.0 * np.sin(np.linspace(0.0, 9.0, len(u))) + rng.uniform(0.0, 0.5, len(u))
    nl[50:60] = 0.0                                       # a load drop to zero
    h = rng.uniform(1e-3, 1e-2, len(u))
    params = dict(k, mu=0.4, f0_x=0.5, f0_y=0.2)
    native = H.run_contact(nat["contact_load_input"], u, h, params, normal_load=nl)
    python = H.run_contact(nat["pythonfmu_contact_load_input"], u, h, params, normal_load=nl)
    lib = _library(k, 0.4, 5.0, u, (0.5, 0.2), normal_load=nl)
    assert H.max_rel(lib, native) <= TOL
    assert H.max_rel(python, native) <= TOL


def test_initialization_mode_outputs(nat):
    """Outputs before exitInitializationMode show the state it would commit (pythonfmu semantics)."""
    for path in (nat["contact"], nat["pythonfmu_contact"]):
        s = H.Slave(path)
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.set(u_x=0.2, u_y=-0.1, f0_x=4.0, f0_y=3.0, **K_ANISO)
        got = H.contact_outputs(s)
        s.set(mu=-1.0)                                          # invalid: NaN outputs
        bad = H.contact_outputs(s)
        s.set(mu=0.5, f0_x=0.0, f0_y=0.0, k_xx=-1.0)            # relaxed needs no valid k
        relaxed = H.contact_outputs(s)
        s.close()
        if path == nat["contact"]:
            ref = (got, bad, relaxed)
        else:
            assert np.allclose(ref[0], got, rtol=1e-14, atol=0) and ref[0][5] == got[5] == 1.0
            assert all(math.isnan(x) for x in bad[:5]) and all(math.isnan(x) for x in ref[1][:5])
            assert ref[2] == relaxed == [0.0, 0.0, 0.0, 0.2, -0.1, 0.0]


def test_fmpy_simulate_fmu_gives_the_pythonfmu_results(nat):
    """fmpy's own master (outputs recorded after each doStep, before the next input is set)."""
    from fmpy import simulate_fmu

    t = np.linspace(0.0, 4.0, 401)
    sig = np.zeros(len(t), dtype=[("time", float), ("u_x", float), ("u_y", float)])
    sig["time"], sig["u_x"], sig["u_y"] = t, 0.3 * np.cos(3.0 * t), 0.1 * np.sin(3.0 * t)
    runs = [simulate_fmu(str(nat[k]), start_values=dict(K_ANISO, f0_x=1.0), input=sig, output_interval=0.01,
                         stop_time=4.0, output=["f_x", "f_y", "dissipated_energy", "w_x", "slipping"])
            for k in ("contact", "pythonfmu_contact")]
    for name in ("f_x", "f_y", "dissipated_energy", "w_x"):
        assert H.max_rel(runs[1][name][:, None], runs[0][name][:, None]) <= TOL
    assert np.array_equal(runs[0]["slipping"], runs[1]["slipping"]) and runs[0]["slipping"].any()


# ----------------------------------------------------------------- status codes


@pytest.mark.parametrize("name, value, words", [
    ("k_xx", -1.0, "positive definite"), ("k_xy", 30.0, "positive definite"), ("k_yy", math.nan, "finite"),
    ("mu", -0.1, ">= 0"), ("normal_load", math.inf, ">= 0"), ("f0_x", math.nan, "finite"),
    ("f0_y", 1e308, "too large"), ("u_x", math.nan, "finite")])
def test_invalid_parameter_is_an_error_naming_it(nat, name, value, words):
    s = H.Slave(nat["contact"])
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**{name: value})
    if name == "f0_y":
        s.set(f0_x=1e308)
    assert H.status(s.fmu.exitInitializationMode) == 3                      # fmi2Error, not fatal
    msg = s.log[-1][1]
    assert s.log[-1][0] == 3 and f"`{name}`" in msg and words in msg, msg
    # usable: fix it and go on
    s.set(**{name: {"k_xx": 20.0, "k_xy": 0.0, "k_yy": 20.0, "mu": 0.5, "normal_load": 5.0}.get(name, 0.0)})
    if name == "f0_y":
        s.set(f0_x=0.0)
    s.fmu.exitInitializationMode()
    s.set(u_x=0.1, u_y=0.0)
    s.fmu.doStep(0.0, 0.01)
    assert s.get("f_x") == [-2.0]
    s.close()


@pytest.mark.parametrize("name", ["u_x", "u_y"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_input_is_an_error_and_leaves_the_state(nat, name, bad):
    ref = H.initialized(nat["contact"])
    s = H.initialized(nat["contact"])
    for t, x in enumerate((0.1, 0.3, 0.2)):
        ref.set(u_x=x, u_y=0.5 * x)
        ref.fmu.doStep(0.01 * t, 0.01)
        s.set(u_x=x, u_y=0.5 * x)
        s.fmu.doStep(0.01 * t, 0.01)
    s.set(**{name: bad})
    assert all(math.isnan(v) for v in s.get("f_x", "f_y"))      # outputs show it before the step
    assert H.status(s.fmu.doStep, 0.03, 0.01) == 3
    assert f"input `{name}` must be finite" in s.log[-1][1] and "unchanged" in s.log[-1][1]
    assert s.fmu.getRealStatus(2) == pytest.approx(0.03)    # fmi2LastSuccessfulTime: the step start
    for t, x in enumerate((0.5, -0.2)):
        ref.set(u_x=x, u_y=0.1)
        ref.fmu.doStep(0.03 + 0.01 * t, 0.01)
        s.set(u_x=x, u_y=0.1)
        s.fmu.doStep(0.03 + 0.01 * t, 0.01)
        assert H.contact_outputs(s) == H.contact_outputs(ref)
    s.close()
    ref.close()


@pytest.mark.parametrize("h", [0.0, -0.01, math.nan, math.inf])
def test_bad_step_size(nat, h):
    s = H.initialized(nat["contact"])
    s.set(u_x=0.1)
    assert H.status(s.fmu.doStep, 0.0, h) == 3
    assert "`communicationStepSize` must be > 0 and finite" in s.log[-1][1]
    s.fmu.doStep(0.0, 0.01)
    s.set(u_x=0.1)
    assert s.get("f_x") == [-2.0]
    s.close()


def test_normal_load_input_negative(nat):
    s = H.initialized(nat["contact_load_input"])
    s.set(u_x=0.01, normal_load=-1.0)
    assert H.status(s.fmu.doStep, 0.0, 0.01) == 3
    assert "`normal_load` must be finite and >= 0" in s.log[-1][1]
    s.set(normal_load=5.0)
    s.fmu.doStep(0.0, 0.01)
    assert s.get("f_x") == pytest.approx([-0.2], rel=1e-15)
    s.close()


def test_call_sequence(nat):
    s = H.Slave(nat["contact"])
    f = s.fmu
    assert H.status(f.doStep, 0.0, 0.01) == 3                      # not initialized
    assert H.status(f.getReal, s.refs("f_x")) == 3                 # not in Instantiated
    assert H.status(f.exitInitializationMode) == 3                 # before enterInitializationMode
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    assert H.status(f.enterInitializationMode) == 3
    assert H.status(f.setupExperiment, None, 0.0) == 3
    f.exitInitializationMode()
    assert H.status(f.exitInitializationMode) == 3
    assert H.status(f.setReal, s.refs("mu"), [0.3]) == 3            # fixed parameter after init
    assert "fixed parameter" in s.log[-1][1] and "`mu`" in s.log[-1][1]
    assert H.status(f.setReal, s.refs("f_x"), [1.0]) == 3           # an output
    assert H.status(f.setReal, [99], [1.0]) == 3                    # unknown value reference
    assert H.status(f.getInteger, s.refs("f_x")) == 3               # wrong type
    assert H.status(f.getDirectionalDerivative, s.refs("f_x"), s.refs("u_x"), [1.0]) == 3
    assert all(st == 3 for st, _ in s.log)                          # every failure logged as an error
    n_err = len(s.log)
    s.set(u_x=0.1)
    f.doStep(0.0, 0.01)                                              # still usable
    assert s.get("f_x", "mu") == [-2.0, 0.5]
    f.terminate()
    assert H.status(f.doStep, 0.01, 0.01) == 3
    f.reset()                                                        # back to instantiated, defaults
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    assert s.get("f_x", "u_x") == [0.0, 0.0]
    assert len(s.log) == n_err + 1
    f.freeInstance()


# ----------------------------------------------------------------- FMU state
def _encode(tag, version, values):
    body = struct.pack("<4s8sHH", b"FFMU", tag.ljust(8, b"\0"), version, len(values))
    body += struct.pack(f"<{len(values)}d", *values)
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


def _drive(s, xs, t0=0.0):
    out = []
    for i, x in enumerate(xs):
        s.set(u_x=x, u_y=0.3 * x * x)
        out.append(H.contact_outputs(s))
        s.fmu.doStep(t0 + 0.01 * i, 0.01)
    return out


@pytest.mark.parametrize("src, dst", [("contact", "pythonfmu_contact"), ("pythonfmu_contact", "contact"),
                                      ("contact", "contact")])
@pytest.mark.parametrize("k", [K_ISO, K_ANISO], ids=["iso", "aniso"])
def test_state_bytes_cross_builds(nat, src, dst, k):
    xs = 0.4 * np.sin(np.linspace(0.0, 7.0, 60))
    a = H.initialized(nat[src], f0_x=1.0, **k)
    _drive(a, xs[:30])
    a.set(u_x=0.05, u_y=0.02)                 # current inputs are part of the state
    state = a.fmu.getFMUstate()
    data = a.fmu.serializeFMUstate(state)
    a.fmu.freeFMUstate(state)
    b = H.Slave(nat[dst])
    b.fmu.setupExperiment(startTime=0.0)
    b.fmu.enterInitializationMode()
    b.fmu.exitInitializationMode()
    sb = b.fmu.deSerializeFMUstate(data)
    b.fmu.setFMUstate(sb)
    b.fmu.freeFMUstate(sb)
    assert H.contact_outputs(b) == H.contact_outputs(a)
    assert b.get("k_xy", "f0_x") == [k["k_xy"], 1.0]
    assert _drive(b, xs[30:], 0.3) == _drive(a, xs[30:], 0.3)
    # and the bytes of the two builds are the same for the same state
    sa, sb = a.fmu.getFMUstate(), b.fmu.getFMUstate()
    assert a.fmu.serializeFMUstate(sa) == b.fmu.serializeFMUstate(sb)
    a.fmu.freeFMUstate(sa)
    b.fmu.freeFMUstate(sb)
    a.close()
    b.close()


def test_state_taken_in_initialization_mode(nat):
    s = H.Slave(nat["pythonfmu_contact"])
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(f0_x=2.0, mu=0.3, k_xx=30.0, k_yy=30.0)
    st = s.fmu.getFMUstate()
    data = s.fmu.serializeFMUstate(st)
    s.fmu.freeFMUstate(st)
    s.close()
    n = H.Slave(nat["contact"])
    n.fmu.setupExperiment(startTime=0.0)
    n.fmu.enterInitializationMode()
    st = n.fmu.deSerializeFMUstate(data)
    n.fmu.setFMUstate(st)
    n.fmu.freeFMUstate(st)
    assert n.get("f0_x", "mu", "k_xx") == [2.0, 0.3, 30.0]
    n.fmu.exitInitializationMode()
    assert n.get("f_x") == pytest.approx([1.5], rel=1e-15)       # returned radially onto mu n = 1.5
    n.close()


def test_rollback_repeats_the_step(nat):
    s = H.initialized(nat["contact"], **K_ANISO)
    _drive(s, 0.3 * np.sin(np.linspace(0, 3, 20)))
    st = s.fmu.getFMUstate()
    first = _drive(s, [0.4, 0.1, -0.3], 0.2)
    s.fmu.setFMUstate(st)
    assert _drive(s, [0.4, 0.1, -0.3], 0.2) == first
    s.fmu.freeFMUstate(st)
    s.close()


def test_version_1_state_is_read_as_relaxed_start(nat):
    vals = [0.1, 0.0, 2.0, 0.0, 0.0, 0.0, 2.5, 0.1, 0.0, 5.0, 20.0, 0.0, 20.0, 0.5, 1.0, 0.3]
    s = H.initialized(nat["contact"])
    st = s.fmu.deSerializeFMUstate(_encode(b"FC2D", 1, vals))
    s.fmu.setFMUstate(st)
    s.fmu.freeFMUstate(st)
    assert s.get("f_x", "f0_x", "f0_y") == [-2.0, 0.0, 0.0]
    s.close()


def _good_bytes(s):
    st = s.fmu.getFMUstate()
    data = s.fmu.serializeFMUstate(st)
    s.fmu.freeFMUstate(st)
    return data


@pytest.mark.parametrize("corrupt, words", [
    (lambda d: d[:-1], "truncated"), (lambda d: d + b"\0", "too long"), (lambda d: d[:10], "truncated"),
    (lambda d: b"XXXX" + d[4:], "magic"), (lambda d: d[:20] + bytes([d[20] ^ 1]) + d[21:], "checksum"),
    (lambda d: _encode(b"MO2D", 2, struct.unpack("<18d", d[16:-4])), "belongs to model 'MO2D'"),
    (lambda d: _encode(b"FC2D", 3, struct.unpack("<18d", d[16:-4])), "version 3 is not supported"),
    (lambda d: _encode(b"FC2D", 2, struct.unpack("<18d", d[16:-4])[:17]), "must hold 18 values"),
    (lambda d: _encode(b"FC2D", 2, (1.0, 0.0, 99.0) + struct.unpack("<18d", d[16:-4])[3:]), "inconsistent"),
    (lambda d: _encode(b"FC2D", 2, struct.unpack("<18d", d[16:-4])[:13] + (-1.0,)
                       + struct.unpack("<18d", d[16:-4])[14:]), "invalid parameter: `mu`"),
    (lambda d: _encode(b"FC2D", 2, (math.nan,) + struct.unpack("<18d", d[16:-4])[1:]), "non-finite"),
])
def test_corrupt_state_bytes_are_rejected(nat, corrupt, words):
    s = H.initialized(nat["contact"])
    _drive(s, [0.1, 0.2, 0.3])
    before = H.contact_outputs(s)
    data = corrupt(_good_bytes(s))
    from fmpy.fmi2 import fmi2FMUstate

    st = fmi2FMUstate()
    assert H.status(s.fmu.deSerializeFMUstate, data, st) == 3
    assert s.log[-1][0] == 3 and "rejected the bytes" in s.log[-1][1] and words in s.log[-1][1], s.log[-1]
    assert H.contact_outputs(s) == before                          # nothing loaded
    s.set(u_x=0.25)
    s.fmu.doStep(0.03, 0.01)                                          # usable
    s.close()


def test_many_rejected_deserializations_in_a_row(nat):
    s = H.initialized(nat["contact"])
    from fmpy.fmi2 import fmi2FMUstate

    for _ in range(200):
        assert H.status(s.fmu.deSerializeFMUstate, b"garbage", fmi2FMUstate()) == 3
    s.set(u_x=0.01)
    s.fmu.doStep(0.0, 0.01)
    assert s.get("f_x") == [pytest.approx(-0.2, rel=1e-15)]
    s.close()
