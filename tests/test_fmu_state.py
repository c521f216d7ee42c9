"""FMU state (get/set/serialize) and bad input of both FMUs.

Reference values: the FMU's own outputs without the rollback (a rollback
followed by the same step must give identical outputs) and
``contact.Contact2D.simulate`` for the continued path.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

import contact
from test_fmu_contact import K_ANISO, K_ISO, drive, ellipse, fmus, open_contact  # noqa: F401 (fixture)

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402


def open_oscillator(path, params=None, log=None, init=True):
    from pathlib import Path

    from oscillator.cosim import _Slave

    s = _Slave(Path(path), "oscillator", log)
    f = s.fmu
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    if params:
        ints = {k: v for k, v in params.items() if k == "input_hold"}
        reals = {k: v for k, v in params.items() if k != "input_hold"}
        if reals:
            f.setReal(s.refs(*reals), [float(v) for v in reals.values()])
        if ints:
            f.setInteger(s.refs(*ints), [int(v) for v in ints.values()])
    if init:
        f.exitInitializationMode()
    return s


def _serialize(fmu, state) -> bytes:
    return bytes(fmu.serializeFMUstate(state))


def _deserialize(fmu, data: bytes):
    return fmu.deSerializeFMUstate(bytes(data))


def test_contact_rollback_gives_identical_outputs(fmus):
    u = ellipse(6e-5, 3e-5, 40)
    kp = dict(K_ANISO, mu=0.5, normal_load=10.0)
    s = open_contact(fmus["contact"], kp, u0=u[0])
    f = s.fmu
    vu, vo = s.refs("u_x", "u_y"), s.refs("f_x", "f_y", "dissipated_energy", "w_x", "w_y")
    try:
        drive(s, u[:30], h=0.1)
        state = f.getFMUstate()
        first = []
        for i in range(30, 40):
            f.setReal(vu, list(u[i]))
            first.append(f.getReal(vo))
            f.doStep(i * 0.1, 0.1)
        f.setFMUstate(state)
        again = []
        for i in range(30, 40):
            f.setReal(vu, list(u[i]))
            again.append(f.getReal(vo))
            f.doStep(i * 0.1, 0.1)
        f.freeFMUstate(state)
    finally:
        s.close()
    assert first == again
    k = np.array([[K_ANISO["k_xx"], K_ANISO["k_xy"]], [K_ANISO["k_xy"], K_ANISO["k_yy"]]])
    ref = -contact.Contact2D(k, 0.5, 10.0).simulate(u)
    assert np.max(np.abs(np.array(again)[:, :2] - ref[30:40])) <= 1e-12 * np.max(np.abs(ref))


def test_contact_serialized_state_continues_in_a_new_instance(fmus):
    """Serialize mid-path (slipping, slip position away from zero), restore elsewhere, continue."""
    u = ellipse(8e-5, 2e-5, 50)
    kp = dict(K_ANISO, mu=0.5, normal_load=10.0)
    a = open_contact(fmus["contact"], kp, u0=u[0])
    try:
        drive(a, u[:33], h=0.1)
        st = a.fmu.getFMUstate()
        data = _serialize(a.fmu, st)
        a.fmu.freeFMUstate(st)
        rest_a, _ = drive(a, u[32:], h=0.1)
    finally:
        a.close()
    assert len(data) == 16 + 8 * 18 + 4 and data[:4] == b"FFMU"     # format version 2: 18 values
    assert struct.unpack_from("<HH", data, 12) == (2, 18)
    b = open_contact(fmus["contact"], dict(K_ANISO, mu=0.1, normal_load=1.0))   # other parameters
    try:
        st = _deserialize(b.fmu, data)
        b.fmu.setFMUstate(st)
        b.fmu.freeFMUstate(st)
        rest_b, _ = drive(b, u[32:], h=0.1)
    finally:
        b.close()
    assert np.array_equal(rest_a, rest_b)
    w = rest_b[0, 3:]
    assert np.hypot(*w) > 1e-6            # the slip position was restored, not reset


def _bad_variants(data: bytes):
    body = data[:-4]
    yield "truncated", data[:-1]
    yield "truncated header", data[:10]
    yield "empty", b""
    yield "padded", data + b"\0"
    flipped = bytearray(data)
    flipped[40] ^= 0x01
    yield "bit flip", bytes(flipped)
    yield "wrong magic", b"XXXX" + data[4:]
    yield "wrong model", body[:4] + b"MO2D\0\0\0\0" + body[12:] + struct.pack("<I", zlib.crc32(
        body[:4] + b"MO2D\0\0\0\0" + body[12:]))
    v99 = body[:12] + struct.pack("<H", 99) + body[14:]
    yield "unknown version", v99 + struct.pack("<I", zlib.crc32(v99))
    version, n = struct.unpack_from("<HH", data, 12)
    if version > 1:     # a known older version with the current number of values
        v1 = body[:12] + struct.pack("<H", 1) + body[14:]
        yield "old version, wrong count", v1 + struct.pack("<I", zlib.crc32(v1))
    # valid checksum, physically impossible force (|f| > mu n)
    vals = list(struct.unpack_from(f"<{n}d", data, 16))
    vals[2] = 1e6
    bad = body[:16] + struct.pack(f"<{n}d", *vals)
    yield "inconsistent", bad + struct.pack("<I", zlib.crc32(bad))
    vals[2] = float("nan")
    bad = body[:16] + struct.pack(f"<{n}d", *vals)
    yield "nan", bad + struct.pack("<I", zlib.crc32(bad))


@pytest.mark.parametrize("which", ["contact", "oscillator"])
def test_corrupt_state_bytes_are_rejected(fmus, which):
    log = []
    s = (open_contact(fmus["contact"], dict(mu=0.5, normal_load=10.0), log=log) if which == "contact"
         else open_oscillator(fmus["oscillator"], log=log))
    f = s.fmu
    try:
        st = f.getFMUstate()
        data = _serialize(f, st)
        f.freeFMUstate(st)
        for name, bad in _bad_variants(data):
            if which == "oscillator" and name in ("inconsistent", "wrong model", "old version, wrong count"):
                continue
            del log[:]
            with pytest.raises(FMICallException):
                _deserialize(f, bad)
            assert any("rejected" in m for _, m in log), (name, log)
        st = _deserialize(f, data)          # the intact bytes still load
        f.setFMUstate(st)
        f.freeFMUstate(st)
    finally:
        s.close()


@pytest.mark.parametrize("param, value, word", [
    ("mu", -0.1, "`mu`"), ("normal_load", -1.0, "`normal_load`"), ("k_xx", 0.0, "`k_xx`"),
    ("k_xy", 30.0, "`k_xy`"), ("mu", float("nan"), "`mu`"), ("k_yy", float("inf"), "`k_yy`"),
    ("f0_x", float("nan"), "`f0_x`"), ("f0_y", float("inf"), "`f0_y`"), ("f0_x", -1e308, "`f0_x`")])
def test_contact_invalid_parameter_fails_initialization(fmus, param, value, word):
    log = []
    s = open_contact(fmus["contact"], {param: value}, log=log, init=False)
    try:
        if param.startswith("f0"):      # no state to show in initialization mode either
            assert all(np.isnan(s.fmu.getReal(s.refs("f_x", "f_y", "w_x"))))
        with pytest.raises(FMICallException):
            s.fmu.exitInitializationMode()
    finally:
        s.close()
    assert any(word in m and "invalid parameter" in m for st, m in log if st >= 3), log


def test_contact_initial_force_is_fixed_after_initialization(fmus):
    log = []
    s = open_contact(fmus["contact"], dict(mu=0.5, normal_load=10.0, f0_x=1.0), log=log)
    try:
        with pytest.raises(FMICallException):
            s.fmu.setReal(s.refs("f0_x"), [2.0])
        assert s.fmu.getReal(s.refs("f0_x", "f_x")) == [1.0, 1.0]
    finally:
        s.close()
    assert any("`f0_x` is a fixed parameter" in m for _, m in log), log


def test_contact_state_keeps_the_initial_force(fmus):
    """A state taken in initialization mode carries f0: restored elsewhere, the same start."""
    u = ellipse(6e-5, 3e-5, 30)
    kp = dict(K_ANISO, mu=0.5, normal_load=10.0, f0_x=4.0, f0_y=-2.5)
    a = open_contact(fmus["contact"], kp, u0=u[0], init=False)
    b = open_contact(fmus["contact"], dict(K_ANISO, mu=0.1, normal_load=1.0), u0=u[0], init=False)
    try:
        st = a.fmu.getFMUstate()
        data = _serialize(a.fmu, st)
        a.fmu.freeFMUstate(st)
        st = _deserialize(b.fmu, data)
        b.fmu.setFMUstate(st)
        b.fmu.freeFMUstate(st)
        assert b.fmu.getReal(b.refs("f0_x", "f0_y", "mu")) == [4.0, -2.5, 0.5]
        outs = []
        for s in (a, b):
            s.fmu.exitInitializationMode()
            outs.append(drive(s, u, h=0.1)[0])
    finally:
        a.close()
        b.close()
    assert np.array_equal(outs[0], outs[1])
    assert outs[0][0, :2].tolist() == [4.0, -2.5]


def test_contact_reads_version_1_states(fmus):
    """Format version 1 (16 values, builds without f0) still loads, as a relaxed start (f0 = 0)."""
    u = ellipse(8e-5, 2e-5, 40)
    kp = dict(K_ISO, mu=0.5, normal_load=10.0)
    a = open_contact(fmus["contact"], kp, u0=u[0])
    try:
        drive(a, u[:21], h=0.1)
        st = a.fmu.getFMUstate()
        data = _serialize(a.fmu, st)
        a.fmu.freeFMUstate(st)
        rest_a, _ = drive(a, u[20:], h=0.1)
    finally:
        a.close()
    vals = struct.unpack_from("<18d", data, 16)
    assert vals[16:] == (0.0, 0.0)
    body = data[:12] + struct.pack("<HH", 1, 16) + struct.pack("<16d", *vals[:16])
    v1 = body + struct.pack("<I", zlib.crc32(body))
    b = open_contact(fmus["contact"], dict(K_ISO, mu=0.1, normal_load=1.0, f0_x=0.3))
    try:
        st = _deserialize(b.fmu, v1)
        b.fmu.setFMUstate(st)
        b.fmu.freeFMUstate(st)
        rest_b, _ = drive(b, u[20:], h=0.1)
        assert b.fmu.getReal(b.refs("f0_x", "f0_y")) == [0.0, 0.0]
    finally:
        b.close()
    assert np.array_equal(rest_a, rest_b)


@pytest.mark.parametrize("param, value", [("m_1", 0.0), ("f_2", -1.0), ("zeta_1", -0.01),
                                          ("Q_2", float("nan")), ("frequency", -1.0), ("input_hold", 2)])
def test_oscillator_invalid_parameter_fails_initialization(fmus, param, value):
    log = []
    s = open_oscillator(fmus["oscillator"], {param: value}, log=log, init=False)
    try:
        with pytest.raises(FMICallException):
            s.fmu.exitInitializationMode()
    finally:
        s.close()
    assert any(f"`{param}" in m for st, m in log if st >= 3), log


@pytest.mark.parametrize("bad", ["nan", "inf", "h0", "hneg", "hnan"])
def test_contact_bad_step_is_refused_and_state_kept(fmus, bad):
    u = ellipse(6e-5, 3e-5, 30)
    log = []
    s = open_contact(fmus["contact"], dict(mu=0.5, normal_load=10.0, k_xx=2e5, k_yy=2e5), u0=u[0], log=log)
    f = s.fmu
    vu, vf = s.refs("u_x", "u_y"), s.refs("f_x", "f_y")
    try:
        drive(s, u[:15], h=0.1)
        h = {"h0": 0.0, "hneg": -0.1, "hnan": float("nan")}.get(bad, 0.1)
        x = {"nan": float("nan"), "inf": float("inf")}.get(bad, float(u[15, 0]))
        f.setReal(vu, [x, float(u[15, 1])])
        if bad in ("nan", "inf"):
            assert all(np.isnan(f.getReal(vf)))          # no force for a non-finite input
        del log[:]
        with pytest.raises(FMICallException) as exc:
            f.doStep(1.5, h)
        assert "status 2" in str(exc.value) or "status 3" in str(exc.value)
        assert any("doStep rejected" in m for st, m in log if st >= 3), log
        f.setReal(vu, list(map(float, u[14])))           # back to the last committed input
        out, _ = drive(s, u[14:], h=0.1)                  # continue from the last good commit
    finally:
        s.close()
    ref = -contact.Contact2D(2e5, 0.5, 10.0).simulate(u)
    assert np.max(np.abs(out[:, :2] - ref[14:])) <= 1e-12 * np.max(np.abs(ref))


@pytest.mark.parametrize("bad", ["nan", "h0"])
def test_oscillator_bad_step_is_refused_and_state_kept(fmus, bad):
    log = []
    s = open_oscillator(fmus["oscillator"], log=log)
    f = s.fmu
    vin, vout = s.refs("f_x", "f_y"), s.refs("x", "y", "v_x", "v_y")
    try:
        for i in range(10):
            f.setReal(vin, [0.1 * i, 0.0])
            f.doStep(i * 0.01, 0.01)
        before = f.getReal(vout)
        state = f.getFMUstate()
        f.setReal(vin, [float("nan") if bad == "nan" else 1.0, 0.0])
        del log[:]
        with pytest.raises(FMICallException):
            f.doStep(0.1, 0.0 if bad == "h0" else 0.01)
        assert any("doStep rejected" in m for st, m in log if st >= 3), log
        assert f.getReal(vout) == before
        # same continuation as from the saved state
        f.setReal(vin, [1.0, 0.0])
        f.doStep(0.1, 0.01)
        a = f.getReal(vout)
        f.setFMUstate(state)
        f.freeFMUstate(state)
        f.setReal(vin, [1.0, 0.0])
        f.doStep(0.1, 0.01)
        assert f.getReal(vout) == a
    finally:
        s.close()


def test_oscillator_rollback_and_serialization(fmus):
    s = open_oscillator(fmus["oscillator"], {"frequency": 1.2, "q0_1": 0.01})
    f = s.fmu
    vin, vout = s.refs("f_x", "f_y"), s.refs("x", "y", "v_x", "v_y")
    try:
        for i in range(20):
            f.setReal(vin, [np.sin(0.3 * i), np.cos(0.2 * i)])
            f.doStep(i * 0.02, 0.02)
        st = f.getFMUstate()
        data = _serialize(f, st)
        f.freeFMUstate(st)
        seq = [(np.sin(0.3 * i), np.cos(0.2 * i)) for i in range(20, 40)]

        def run():
            out = []
            for i, v in enumerate(seq):
                f.setReal(vin, list(v))
                f.doStep((20 + i) * 0.02, 0.02)
                out.append(f.getReal(vout))
            return out

        a = run()
        st = _deserialize(f, data)
        f.setFMUstate(st)
        f.freeFMUstate(st)
        assert run() == a
    finally:
        s.close()
