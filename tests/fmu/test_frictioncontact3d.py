"""FrictionContact3D.fmu (pythonfmu build) driven by fmpy, checked against the contact library.

Reference values: ``contact.Contact3D.simulate_path`` on the same sampled
path from the state the FMU starts in (the library's whole-path kernels
``path3d_iso``/``path3d_aniso``, a code path independent of the FMU's
one-segment step kernels except for the segment update itself).  Tolerance
1e-12 of each output's largest magnitude: both evaluate the same closed
forms, the library through its continuing-slip shortcut (a different
arrangement of the same Moebius map), measured differences are 1e-16-1e-15.
``in_contact`` and ``slipping`` must be identical.
"""

from __future__ import annotations

import math
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _support.contact3d_fmu import (ANISO3, ISO3, drive3d, fmu3d, max_dev, open3d,  # noqa: F401
                                    outputs3d, paths3d, reference3d, restore, run3d, serialize)
from _support.fmu import refuse_initialization, refuse_step, shipped_library_imports

fmpy = pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")
from fmpy.fmi1 import FMICallException  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
RTOL = 1e-12


def _check(out, ref):
    reals, bools = out
    rr, rb, _ = ref
    assert max_dev(reals, rr) <= RTOL
    assert np.array_equal(bools, rb)


@pytest.mark.parametrize("params", [ISO3, ANISO3], ids=["isotropic", "anisotropic"])
@pytest.mark.parametrize("kind", ["open", "pressed", "stick", "normal", "walk"])
@pytest.mark.parametrize("n", [40, 301])
def test_paths_match_library(fmu3d, params, kind, n):
    """Stick, slip, open and close: outputs = the library's on the sampled path, any sampling."""
    u = paths3d(kind, n)
    out = run3d(fmu3d, u, params)
    ref = reference3d(params, u)
    _check(out, ref)
    phases = set(ref[2].phase)
    if kind == "open":
        assert phases == {"stick", "slip", "open"}
    if kind == "normal":                                  # slip by unloading, then open
        assert {"slip", "open"} <= phases


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(0.2, 3.0), aniso=st.booleans())
def test_random_walks_and_step_sizes_match_library(fmu3d, seed, scale, aniso):
    rng = np.random.default_rng(seed)
    params = ANISO3 if aniso else ISO3
    u = np.cumsum(rng.normal(size=(40, 3)) * scale * np.array([0.02, 0.02, 0.01]), axis=0)
    _check(run3d(fmu3d, u, params, rng=rng), reference3d(params, u))


def test_step_size_does_not_matter(fmu3d):
    u = paths3d("open", 60)
    a = run3d(fmu3d, u, ISO3, h=1e-6)
    b = run3d(fmu3d, u, ISO3, h=123.0)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


@pytest.mark.parametrize("ratio", [0.0, 0.4, 1.0])
@pytest.mark.parametrize("params", [ISO3, ANISO3], ids=["isotropic", "anisotropic"])
def test_initial_force_matches_library(fmu3d, ratio, params):
    """f0 (force on the body) inside the slip disk: = simulate_path from the state (u[0], -f0)."""
    u = paths3d("pressed", 80) + np.array([0.0, 0.0, 0.01])
    R = params["mu"] * (params["n0"] + params["kn"] * u[0, 2])
    f0 = ratio * R * np.array([math.cos(2.0), math.sin(2.0)])
    out = run3d(fmu3d, u, params, f0=f0)
    _check(out, reference3d(params, u, f0))
    assert np.array_equal(out[0][0, :2], f0)


def test_direct_feedthrough_and_commit(fmu3d):
    s = open3d(fmu3d, ISO3)
    f = s.fmu
    vu = s.refs("u_x", "u_y", "u_z")
    try:
        f.setReal(vu, [0.01, 0.0, 0.0])
        a = outputs3d(s)
        assert a[0][:4] == pytest.approx([-0.2, 0.0, -1.0, 1.0], rel=1e-14)   # stuck: -kt u; n = n0
        f.setReal(vu, [0.0, 0.0, -0.03])                  # replaces the trial: open
        b = outputs3d(s)
        assert b[0][:4] == [0.0, 0.0, 0.0, 0.0] and b[1] == [False, False]
        f.setReal(vu, [0.01, 0.0, 0.0])
        assert outputs3d(s) == a                          # nothing was committed
        f.doStep(0.0, 0.1)
        assert outputs3d(s) == a                          # unchanged input: the committed outputs
    finally:
        s.close()


def test_frictionless(fmu3d):
    """mu = 0: no tangential force, the slip point follows u_t (Contact3D's frictionless path)."""
    params = dict(ISO3, mu=0.0)
    u = paths3d("open", 50)
    _check(run3d(fmu3d, u, params), reference3d(params, u))


@pytest.mark.parametrize("param, value, word", [
    ("mu", -0.1, "`mu`"), ("n0", -1.0, "`n0`"), ("kn", 0.0, "`kn`"), ("kt_xx", 0.0, "`kt_xx`"),
    ("kt_xy", 30.0, "`kt_xy`"), ("kt_yy", math.inf, "`kt_yy`"), ("kn", math.nan, "`kn`"),
    ("f0_x", math.nan, "`f0_x`"), ("f0_y", 0.6, "`f0_x`, `f0_y`"), ("u_z", math.inf, "`u_z`")])
def test_invalid_parameter_fails_initialization(fmu3d, param, value, word):
    log = []
    s = open3d(fmu3d, None, log=log, init=False)
    refuse_initialization(s, log, param, value, word, ("f_x", "normal_load"))


def test_initial_force_while_open_is_refused(fmu3d):
    log = []
    s = open3d(fmu3d, dict(ISO3, f0_x=0.1), u0=(0.0, 0.0, -0.05), log=log, init=False)
    try:
        with pytest.raises(FMICallException):
            s.fmu.exitInitializationMode()
    finally:
        s.close()
    assert any("mu*n(u_z) = 0.0 N" in m for _, m in log), log


@pytest.mark.parametrize("bad", ["nan", "inf", "h0", "hnan"])
def test_bad_step_is_refused_and_state_kept(fmu3d, bad):
    u = paths3d("open", 40)
    log = []
    s = open3d(fmu3d, ISO3, u0=u[0], log=log)
    try:
        drive3d(s, u[:20])
        h = {"h0": 0.0, "hnan": math.nan}.get(bad, 0.1)
        x = {"nan": math.nan, "inf": math.inf}.get(bad, float(u[20, 2]))
        words = "communicationStepSize" if bad.startswith("h") else "input `u_z` must be finite"
        # the FMU time: 19 steps of 0.01
        refuse_step(s, log, {"u_x": u[20, 0], "u_y": u[20, 1], "u_z": x}, 0.19, h, words)
        s.fmu.setReal(s.refs("u_x", "u_y", "u_z"), [float(v) for v in u[19]])
        out = drive3d(s, u[19:], t0=0.19)
    finally:
        s.close()
    ref = reference3d(ISO3, u)
    assert max_dev(out[0], ref[0][19:]) <= RTOL


# ----------------------------------------------------------------- FMU state
def _encode(values, tag=b"FC3D", version=1):
    body = struct.pack("<4s8sHH", b"FFMU", tag.ljust(8, b"\0"), version, len(values))
    body += struct.pack(f"<{len(values)}d", *values)
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


@pytest.mark.parametrize("params", [ISO3, ANISO3], ids=["isotropic", "anisotropic"])
def test_serialized_state_continues_in_a_new_instance(fmu3d, params):
    u = paths3d("open", 120)
    ref = run3d(fmu3d, u, params)
    a = open3d(fmu3d, params, u0=u[0])
    b = open3d(fmu3d, None)
    try:
        drive3d(a, u[:61])
        data = serialize(a)
        assert len(data) == 16 + 8 * 20 + 4
        restore(b, data)
        assert outputs3d(b) == outputs3d(a)
        out = drive3d(b, u[60:], t0=0.6)
    finally:
        a.close()
        b.close()
    assert np.array_equal(out[0], ref[0][60:]) and np.array_equal(out[1], ref[1][60:])


def _good_state(fmu3d):
    s = open3d(fmu3d, ISO3, u0=(0.0, 0.0, 0.0))
    try:
        drive3d(s, paths3d("pressed", 30))
        return serialize(s)
    finally:
        s.close()


@pytest.mark.parametrize("corrupt, words", [
    ("crc", "checksum"), ("truncate", "truncated"), ("tag", "FC2D"), ("version", "version 2"),
    ("force", "inconsistent"), ("phase", "inconsistent"), ("open", "inconsistent"),
    ("energy", "inconsistent"), ("param", "`kn`"), ("nonfinite", "non-finite"), ("flag", "0 or 1")])
def test_corrupt_state_bytes_are_rejected(fmu3d, corrupt, words):
    good = _good_state(fmu3d)
    vals = list(struct.unpack_from("<20d", good, 16))
    bad = {"crc": lambda: good[:-1] + bytes([good[-1] ^ 1]), "truncate": lambda: good[:-8],
           "tag": lambda: _encode(vals, tag=b"FC2D"), "version": lambda: _encode(vals, version=2)}
    edits = {"force": (3, 10.0), "phase": (6, 3.0), "open": (2, -0.05), "energy": (5, -1.0),
             "param": (13, -40.0), "nonfinite": (12, math.nan), "flag": (16, 0.5)}
    if corrupt in bad:
        data = bad[corrupt]()
    else:
        i, x = edits[corrupt]
        vals[i] = x
        data = _encode(vals)
    log = []
    s = open3d(fmu3d, None, log=log)
    try:
        before = outputs3d(s)
        with pytest.raises(FMICallException):
            s.fmu.deSerializeFMUstate(data)
        assert outputs3d(s) == before
    finally:
        s.close()
    assert any(words in m for _, m in log), (words, log)


def test_slave_runs_the_native_builds_kernels():
    """One formula, one place: the slave's physics is only the step kernels the native build
    compiles (``contact._law3d_step_kernels``, ``fmu_src/native/kernels.py``)."""
    library = shipped_library_imports("frictioncontact3d.py")     # with its base, contact_slave.py
    kernels = {a for m, a in library if m == "contact._law3d_step_kernels"}
    assert {"contact3d_setup", "contact3d_initial", "contact3d_eval", "contact3d_state_check"} <= kernels
    assert {m for m, _ in library} == {"contact._law3d_step_kernels", "contact.validation"}
    native = (ROOT / "fmu_src" / "native" / "kernels.py").read_text(encoding="utf-8")
    assert "import contact._law3d_step_kernels as L3" in native
