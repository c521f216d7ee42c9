"""FMU state of both FMUs (fmi_common's state format and SlaveBase's get/set/serialize).

Reference values: the FMU's own outputs without the rollback (a rollback
followed by the same step must give identical outputs),
``contact.Contact2D.simulate`` for the continued path, and states serialized
by the pre-refactor build (commit d77521b, ``data/states.json``, made by
``data/make_reference.py``) with the outputs that build gave after them.
"""

from __future__ import annotations

import json
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

import contact
from _support.fmu import (K_ANISO, K_ISO, ROOT, drive, ellipse, fmus, load_state, open_contact,  # noqa: F401
                          open_oscillator, state_bytes)

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402

DATA = Path(__file__).resolve().parent / "data"


def _mid_path(path, params, u, k):
    """A fresh contact with ``params`` driven along ``u[:k]``: its state bytes there and its
    outputs as it continues along ``u[k - 1:]``."""
    a = open_contact(path, params, u0=u[0])
    try:
        drive(a, u[:k], h=0.1)
        data = state_bytes(a.fmu)
        rest, _ = drive(a, u[k - 1:], h=0.1)
    finally:
        a.close()
    return data, rest


def _continued(path, params, data, u, read=()):
    """A fresh contact with ``params`` that loads ``data`` and continues along ``u``: its outputs
    and then the values of ``read``."""
    b = open_contact(path, params)
    try:
        load_state(b.fmu, data)
        rest, _ = drive(b, u, h=0.1)
        return rest, b.fmu.getReal(b.refs(*read)) if read else []
    finally:
        b.close()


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
            f.doStep((i - 1) * 0.1, 0.1)          # 29 steps of 0.1 before
        f.setFMUstate(state)
        again = []
        for i in range(30, 40):
            f.setReal(vu, list(u[i]))
            again.append(f.getReal(vo))
            f.doStep((i - 1) * 0.1, 0.1)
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
    data, rest_a = _mid_path(fmus["contact"], dict(K_ANISO, mu=0.5, normal_load=10.0), u, 33)
    assert len(data) == 16 + 8 * 18 + 4 and data[:4] == b"FFMU"     # format version 2: 18 values
    assert struct.unpack_from("<HH", data, 12) == (2, 18)
    rest_b, _ = _continued(fmus["contact"], dict(K_ANISO, mu=0.1, normal_load=1.0), data, u[32:])  # other parameters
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
        data = state_bytes(f)
        for name, bad in _bad_variants(data):
            if which == "oscillator" and name in ("inconsistent", "wrong model", "old version, wrong count"):
                continue
            del log[:]
            with pytest.raises(FMICallException):
                f.deSerializeFMUstate(bad)
            assert any("rejected" in m for _, m in log), (name, log)
        load_state(f, data)                 # the intact bytes still load
    finally:
        s.close()


def test_contact_state_keeps_the_initial_force(fmus):
    """A state taken in initialization mode carries f0: restored elsewhere, the same start."""
    u = ellipse(6e-5, 3e-5, 30)
    kp = dict(K_ANISO, mu=0.5, normal_load=10.0, f0_x=4.0, f0_y=-2.5)
    a = open_contact(fmus["contact"], kp, u0=u[0], init=False)
    b = open_contact(fmus["contact"], dict(K_ANISO, mu=0.1, normal_load=1.0), u0=u[0], init=False)
    try:
        load_state(b.fmu, state_bytes(a.fmu))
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
    data, rest_a = _mid_path(fmus["contact"], dict(K_ISO, mu=0.5, normal_load=10.0), u, 21)
    vals = struct.unpack_from("<18d", data, 16)
    assert vals[16:] == (0.0, 0.0)
    body = data[:12] + struct.pack("<HH", 1, 16) + struct.pack("<16d", *vals[:16])
    v1 = body + struct.pack("<I", zlib.crc32(body))
    rest_b, f0 = _continued(fmus["contact"], dict(K_ISO, mu=0.1, normal_load=1.0, f0_x=0.3), v1, u[20:],
                            read=("f0_x", "f0_y"))
    assert f0 == [0.0, 0.0]
    assert np.array_equal(rest_a, rest_b)


def test_oscillator_rollback_and_serialization(fmus):
    s = open_oscillator(fmus["oscillator"], {"frequency": 1.2, "q0_1": 0.01})
    f = s.fmu
    vin, vout = s.refs("f_x", "f_y"), s.refs("x", "y", "v_x", "v_y")
    try:
        for i in range(20):
            f.setReal(vin, [np.sin(0.3 * i), np.cos(0.2 * i)])
            f.doStep(i * 0.02, 0.02)
        data = state_bytes(f)
        seq = [(np.sin(0.3 * i), np.cos(0.2 * i)) for i in range(20, 40)]

        def run():
            out = []
            for i, v in enumerate(seq):
                f.setReal(vin, list(v))
                f.doStep((20 + i) * 0.02, 0.02)
                out.append(f.getReal(vout))
            return out

        a = run()
        load_state(f, data)
        assert run() == a
    finally:
        s.close()


# ------------------------------------------------ states of the pre-refactor build
_CASES = json.loads((DATA / "states.json").read_text(encoding="utf-8"))
_CONTACT_OUT = ("f_x", "f_y", "dissipated_energy", "w_x", "w_y")


@pytest.mark.parametrize("case", sorted(k for k in _CASES if k.startswith("contact_")))
def test_contact_continues_states_of_the_old_build(fmus, case):
    """Old bytes load unchanged (re-serialized: the same bytes) and continue as the old build did.

    Reference: the outputs of the pre-refactor build after the same state and inputs; equal to
    1e-13 relative (the same kernels; the margin is for round-off of any kernel reordering).
    """
    c = _CASES[case]
    key = "contact_load_input" if c["loads"] is not None or case.endswith("load_input") else "contact"
    data = bytes.fromhex(c["state"])
    other = dict(K_ISO, mu=0.1) if key == "contact_load_input" else dict(K_ISO, mu=0.1, normal_load=1.0)
    s = open_contact(fmus[key], other, u0=c["u0"], init=False)
    f = s.fmu
    vu, vo, vs = s.refs("u_x", "u_y"), s.refs(*_CONTACT_OUT), s.refs("slipping")
    try:
        if not c["init_mode"]:
            f.exitInitializationMode()
        load_state(f, data)
        assert state_bytes(f) == data
        assert f.getReal(s.refs(*c["params"])) == list(c["params"].values())
        if c["init_mode"]:
            f.exitInitializationMode()
        out = []
        t0 = struct.unpack_from("<d", data, 16 + 8 * 15)[0]          # the state's time
        for i, u in enumerate(c["inputs"]):
            f.setReal(vu, u)
            if c["loads"] is not None:
                f.setReal(s.refs("normal_load"), [c["loads"][i]])
            out.append(f.getReal(vo) + [float(f.getBoolean(vs)[0])])
            f.doStep(t0 + i * c["step"], c["step"])
    finally:
        s.close()
    out, ref = np.array(out), np.array(c["outputs"])
    assert np.array_equal(out[:, 5], ref[:, 5])                         # slipping
    for j in range(5):
        scale = max(np.max(np.abs(ref[:, j])), 1e-300)
        assert np.max(np.abs(out[:, j] - ref[:, j])) <= 1e-13 * scale, _CONTACT_OUT[j]


@pytest.mark.parametrize("case", sorted(k for k in _CASES if k.startswith("oscillator_")))
def test_oscillator_continues_states_of_the_old_build(fmus, case):
    """Old oscillator bytes load unchanged and continue as the old build did (1e-13 relative)."""
    c = _CASES[case]
    data = bytes.fromhex(c["state"])
    s = open_oscillator(fmus["oscillator"], {"frequency": 0.5, "input_hold": 1})
    f = s.fmu
    vin, vout = s.refs("f_x", "f_y"), s.refs("x", "y", "v_x", "v_y")
    try:
        load_state(f, data)
        assert state_bytes(f) == data
        out = []
        for i, fk in enumerate(c["inputs"]):
            f.setReal(vin, fk)
            f.doStep((c["first_step"] + i) * c["step"], c["step"])
            out.append(f.getReal(vout))
    finally:
        s.close()
    out, ref = np.array(out), np.array(c["outputs"])
    assert np.max(np.abs(out - ref)) <= 1e-13 * np.max(np.abs(ref))


def test_state_format_module_alone():
    """fmi_common encodes the documented layout (magic, tag, version, count, float64, CRC-32)."""
    sys.path.insert(0, str(ROOT / "fmu_src"))
    try:
        import fmi_common
    finally:
        sys.path.remove(str(ROOT / "fmu_src"))
    data = fmi_common.encode_state("FC2D", 2, [1.5, -0.0, 3.0])
    body = b"FFMU" + b"FC2D\0\0\0\0" + struct.pack("<HH3d", 2, 3, 1.5, -0.0, 3.0)
    assert data == body + struct.pack("<I", zlib.crc32(body))
    assert fmi_common.decode_state("FC2D", {2: 3}, data) == (2, (1.5, -0.0, 3.0))
    with pytest.raises(fmi_common.StateFormatError, match="belongs to model 'FC2D'"):
        fmi_common.decode_state("MO2D", {2: 3}, data)

