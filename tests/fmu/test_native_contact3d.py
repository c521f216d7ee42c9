"""Native FrictionContact3D.fmu (fmu_src/native/contact.c with frictioncontact3d.h + the Numba step kernels).

Reference values: ``contact.Contact3D.simulate_path`` on the sampled path
(1e-12 of each output's largest magnitude, as for the pythonfmu build in
``test_frictioncontact3d.py``: the same closed forms; the native kernels are
compiled for a generic CPU without FMA, so round-off differs) and the
pythonfmu build of the same sources (the same kernels: 1e-12; the
``in_contact``/``slipping`` flags identical).  Also the status codes, the
model description shared with the pythonfmu build and the state bytes that
move between the two builds.
"""

from __future__ import annotations

import math
import re
import struct
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest

pytest.importorskip("ziglang")
from fmpy.fmi1 import FMICallException  # noqa: E402

from _support.contact3d_fmu import (ANISO3, ISO3, drive3d, max_dev, open3d, outputs3d,  # noqa: E402
                                    paths3d, reference3d, restore, run3d, serialize)
from _support.native import harness  # noqa: E402

TOL = 1e-12
H = harness()


@pytest.fixture(scope="module")
def nat():
    return H.native_build()


@pytest.mark.parametrize("params", [ISO3, ANISO3, dict(ISO3, mu=0.0)], ids=["iso", "aniso", "mu0"])
@pytest.mark.parametrize("kind", ["open", "pressed", "stick", "normal", "walk"])
def test_native_equals_library_and_pythonfmu(nat, params, kind):
    u = paths3d(kind, 121)
    f0 = (0.1, -0.05) if kind in ("pressed", "stick") and params["mu"] > 0.0 else (0.0, 0.0)
    rng = np.random.default_rng(3)
    h = 0.01 if kind != "walk" else None
    native = run3d(nat["contact3d"], u, params, h=h or 0.01, rng=None if h else rng, f0=f0)
    python = run3d(nat["pythonfmu_contact3d"], u, params, f0=f0)
    ref = reference3d(params, u, f0)
    assert max_dev(native[0], ref[0]) <= TOL
    assert np.array_equal(native[1], ref[1])
    assert max_dev(native[0], python[0]) <= TOL and np.array_equal(native[1], python[1])


def test_model_description_differs_only_in_guid_tool_and_flags(nat):
    def md(path):
        with zipfile.ZipFile(path) as zf:
            return zf.read("modelDescription.xml")

    a, b = md(nat["pythonfmu_contact3d"]), md(nat["contact3d"])
    strip = re.compile(rb'(guid|generationTool|needsExecutionTool|canBeInstantiatedOnlyOncePerProcess|'
                       rb'canHandleVariableCommunicationStepSize|canGetAndSetFMUstate|canSerializeFMUstate)="[^"]*"')
    assert strip.sub(b"", a) == strip.sub(b"", b)
    root = ET.fromstring(b)
    assert root.find("CoSimulation").get("needsExecutionTool") == "false"
    names = [sv.get("name") for sv in root.find("ModelVariables")]
    assert names[:12] == ["u_x", "u_y", "u_z", "f_x", "f_y", "f_z", "normal_load", "in_contact", "slipping",
                          "dissipated_energy", "w_x", "w_y"]
    assert {"kt_xx", "kt_xy", "kt_yy", "kn", "mu", "n0"} <= set(names)


@pytest.mark.parametrize("name, value, words", [
    ("mu", -0.1, "`mu` must be finite and >= 0, got kt_xx=20, kt_xy=0, kt_yy=20, kn=40, mu=-0.1"), ("kn", 0.0, "`kn` must be finite and > 0"),
    ("n0", math.nan, "`n0`"), ("kt_xy", 30.0, "`kt_xy` the stiffness"), ("kt_xx", -1.0, "`kt_xx`"),
    ("f0_y", 0.6, "|f0| <= mu*n(u_z) = 0.5 N, got |f0| = 0.59"), ("f0_x", math.inf, "`f0_x` must be finite"),
    ("u_y", math.nan, "`u_y` must be finite")])
def test_invalid_parameter_is_an_error_naming_it(nat, name, value, words):
    log = []
    s = open3d(nat["contact3d"], None, log=log, init=False)
    try:
        s.fmu.setReal(s.refs(name), [value])
        assert all(math.isnan(x) for x in s.fmu.getReal(s.refs("f_x", "normal_load", "w_x")))
        with pytest.raises(FMICallException) as exc:
            s.fmu.exitInitializationMode()
        assert "status 3" in str(exc.value)                  # fmi2Error: fix and call again
        s.fmu.setReal(s.refs(name), [dict(ISO3, f0_x=0.0, f0_y=0.0, u_y=0.0)[name]])
        s.fmu.exitInitializationMode()
        assert s.fmu.getReal(s.refs("normal_load")) == [1.0]
    finally:
        s.close()
    assert any(words in m and "invalid parameter" in m for st, m in log if st == 3), log


@pytest.mark.parametrize("bad", ["nan", "h0"])
def test_bad_step_is_an_error_and_leaves_the_state(nat, bad):
    u = paths3d("open", 60)
    ref = run3d(nat["contact3d"], u, ISO3)
    log = []
    s = open3d(nat["contact3d"], ISO3, u0=u[0], log=log)
    try:
        drive3d(s, u[:31])
        s.fmu.setReal(s.refs("u_x", "u_y", "u_z"), [math.nan if bad == "nan" else 0.0, 0.0, 0.0])
        with pytest.raises(FMICallException) as exc:
            s.fmu.doStep(0.3, 0.01 if bad == "nan" else 0.0)
        assert "status 3" in str(exc.value)
        words = "input `u_x` must be finite" if bad == "nan" else "communicationStepSize"
        assert any("fmi2DoStep rejected" in m and words in m and "state is unchanged" in m for _, m in log), log
        s.fmu.setReal(s.refs("u_x", "u_y", "u_z"), [float(x) for x in u[30]])
        out = drive3d(s, u[30:], t0=0.3)
    finally:
        s.close()
    assert np.array_equal(out[0], ref[0][30:]) and np.array_equal(out[1], ref[1][30:])


@pytest.mark.parametrize("src, dst", [("contact3d", "pythonfmu_contact3d"), ("pythonfmu_contact3d", "contact3d"),
                                      ("contact3d", "contact3d")])
@pytest.mark.parametrize("params", [ISO3, ANISO3], ids=["iso", "aniso"])
def test_state_bytes_cross_builds(nat, src, dst, params):
    u = paths3d("open", 90)
    a = open3d(nat[src], dict(params, f0_x=0.2), u0=u[0])
    b = open3d(nat[dst], None)
    try:
        drive3d(a, u[:46])
        a.fmu.setReal(a.refs("u_x", "u_y", "u_z"), [0.01, 0.02, -0.01])   # current inputs are state
        data = serialize(a)
        restore(b, data)
        assert outputs3d(b) == outputs3d(a)          # the same kernels, no FMA in either: bit for bit
        assert b.fmu.getReal(b.refs("kt_xy", "f0_x", "u_z")) == [params["kt_xy"], 0.2, -0.01]
        a.fmu.setReal(a.refs("u_x", "u_y", "u_z"), [float(x) for x in u[45]])
        b.fmu.setReal(b.refs("u_x", "u_y", "u_z"), [float(x) for x in u[45]])
        oa, ob = drive3d(a, u[45:], t0=0.45), drive3d(b, u[45:], t0=0.45)
        assert np.array_equal(ob[0], oa[0]) and np.array_equal(ob[1], oa[1])
        assert len(serialize(a)) == len(data) == 16 + 8 * 20 + 4
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("corrupt, words", [
    ("crc", "checksum"), ("force", "inconsistent"), ("phase", "inconsistent"), ("param", "`kn`"),
    ("tag", "FC2D"), ("count", "must hold 20 values")])
def test_corrupt_state_bytes_are_rejected(nat, corrupt, words):
    import zlib

    log = []
    s = open3d(nat["contact3d"], ISO3, log=log)
    try:
        drive3d(s, paths3d("pressed", 20))
        good = serialize(s)
        before = outputs3d(s)
        vals = list(struct.unpack_from("<20d", good, 16))
        tag, n = b"FC3D", 20
        if corrupt == "force":
            vals[3] = 10.0
        elif corrupt == "phase":
            vals[6] = 2.0
        elif corrupt == "param":
            vals[13] = -1.0
        elif corrupt == "tag":
            tag = b"FC2D"
        elif corrupt == "count":
            vals, n = vals[:19], 19
        body = struct.pack("<4s8sHH", b"FFMU", tag.ljust(8, b"\0"), 1, n) + struct.pack(f"<{n}d", *vals)
        data = body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)
        if corrupt == "crc":
            data = good[:-1] + bytes([good[-1] ^ 0x80])
        with pytest.raises(FMICallException):
            s.fmu.deSerializeFMUstate(data)
        assert outputs3d(s) == before
    finally:
        s.close()
    assert any(words in m and "rejected" in m for _, m in log), (words, log)


def test_corrupt_state_messages(nat):
    import zlib

    log = []
    s = open3d(nat["contact3d"], ISO3, log=log)
    try:
        good = serialize(s)
        vals = list(struct.unpack_from("<20d", good, 16))
        vals[2] = -0.05                      # open at the committed u_z, but phase stick
        body = good[:16] + struct.pack("<20d", *vals)
        with pytest.raises(FMICallException):
            s.fmu.deSerializeFMUstate(body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF))
    finally:
        s.close()
    assert any("fmi2DeSerializeFMUstate rejected the bytes: FMU state is inconsistent" in m for _, m in log), log


@pytest.mark.parametrize("key", ["contact3d", "pythonfmu_contact3d"])
def test_fmpy_validation_is_clean(nat, key):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(nat[key])) == []


def test_fmutool_check(nat):
    import shutil
    import subprocess

    exe = shutil.which("fmutool")
    if exe is None:
        pytest.skip("fmu-manipulation-toolbox is not installed")
    proc = subprocess.run([exe, "-input", str(nat["contact3d"]), "-check"], capture_output=True, text=True)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "compliant with FMI-2.0" in out and "ERROR" not in out, out


def _extreme_run(path, params, us):
    """Outputs and doStep success per sample (the hostile 3D cases of test_hostile_fmu.py)."""
    s = open3d(path, params)
    res = []
    try:
        for i, u in enumerate(us):
            s.fmu.setReal(s.refs("u_x", "u_y", "u_z"), [float(x) for x in u])
            out = s.fmu.getReal(s.refs("f_x", "f_y", "f_z", "normal_load", "dissipated_energy", "w_x", "w_y"))
            try:
                s.fmu.doStep(0.1 * i, 0.1)
                ok = 1.0
            except FMICallException:
                ok = 0.0
            res.append([*out, ok])
    finally:
        s.close()
    return np.array(res)


_EXTREME = {
    "scaled-1e298": ({k: v * 2.0 ** 990 if k not in ("mu",) else v for k, v in ANISO3.items()},
                     paths3d("open", 41)),
    "scaled-1e-289": ({k: v * 2.0 ** -960 if k not in ("mu",) else v for k, v in ISO3.items()},
                      paths3d("open", 41)),
    "huge-aniso": (ANISO3, np.array([[1e300, 0, 0], [1e300, 3e299, 0], [-1e300, 0.1, 0], [0, 0, 0.01]])),
    "huge-iso": (ISO3, np.array([[1e155, 0, 0], [1e155, 3e154, 0.01], [-1e155, 0.1, 0], [0, 0, 0]])),
    "load-range": (ISO3, np.array([[1e-3, 0, 0], [2e-3, 0, 1e300], [3e-3, 0, 0], [3e-3, 0, -1e308]])),
    "energy": (dict(ISO3, kt_xx=1e300, kt_yy=1e300, kn=1e300, n0=1e300),
               np.array([[1e8, 0, 0], [-1e8, 0, 0], [1e8, 0, 0], [-1e8, 0, 0.5]])),
}


@pytest.mark.parametrize("case", list(_EXTREME))
def test_extreme_steps_are_identical_in_both_builds(nat, case):
    """Forces scaled by powers of 2, huge inputs, a load out of range, an energy overflow: the
    same outputs (bit for bit, NaN for a refused input) and the same refusals in both builds."""
    params, us = _EXTREME[case]
    a = _extreme_run(nat["contact3d"], params, us)
    b = _extreme_run(nat["pythonfmu_contact3d"], params, us)
    assert np.array_equal(a, b, equal_nan=True), (a, b)
    assert np.all(np.isfinite(a[a[:, -1] == 1.0]))          # nothing non-finite committed
