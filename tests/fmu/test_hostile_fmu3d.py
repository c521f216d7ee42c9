"""Hostile input to the 3D contact FMU (issue 13, "FMU", as ``test_hostile_fmu.py`` for the 2D one).

Both builds, pythonfmu (``fmu_src/frictioncontact3d.py``) and native
(``fmu_src/native/frictioncontact3d.c``), run the same step kernels
(``contact._law3d_step_kernels``), so each check runs on both (the native one
skips without ``ziglang``).

* State bytes with a valid CRC but random physics (Hypothesis): the load is
  rejected with the instance's state unchanged, or the loaded state is
  consistent, judged by an independent oracle: the library's own validation
  (``contact.Contact3D(kt, kn, mu, n0)`` constructs; ``check_slip_limit`` on
  ``mu n0`` and on the committed ``mu n(u_z)``), the phase against
  ``n(u_z)``, the force in the slip disk, a non-negative energy.
* Huge inputs and extreme parameters: the library's answer (constant load:
  ``Contact2D.simulate_path``, scale-invariant; extreme magnitudes:
  ``Contact3D`` on the problem scaled by a power of 2, exact) or a rejection
  whose log names the variable, the state unchanged; never NaN, inf or a
  silent 0 committed.
"""

from __future__ import annotations

import math
import struct
import zlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import contact
from contact.law import check_slip_limit
from _support.contact3d_fmu import ANISO3, ISO3, drive3d, fmu3d, fmus3d, max_dev, open3d, paths3d  # noqa: F401
from _support.fmu import check_communication_points, state_bytes
from _support.native import native_fmus  # noqa: F401

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402

_OUT = ("f_x", "f_y", "f_z", "normal_load", "dissipated_energy", "w_x", "w_y")
_NAMES = ("cu_x", "cu_y", "cu_z", "cf_x", "cf_y", "energy", "phase", "u_x", "u_y", "u_z", "kt_xx", "kt_xy",
          "kt_yy", "kn", "mu", "n0", "init", "time", "f0_x", "f0_y")


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def build(request):
    """The FrictionContact3D.fmu of one build."""
    if request.param == "pythonfmu":
        return request.getfixturevalue("fmu3d")
    return request.getfixturevalue("native_fmus")["contact3d"]


def _encode(vals, version=1, tag=b"FC3D") -> bytes:
    body = b"FFMU" + tag.ljust(8, b"\0") + struct.pack("<HH", version, len(vals)) + struct.pack(
        f"<{len(vals)}d", *vals)
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


def _values(data: bytes) -> list:
    return list(struct.unpack_from("<20d", data, 16))


def _load(fmu, data: bytes) -> bool:
    """Deserialize and set ``data``; False if the FMU rejected it (at either call)."""
    try:
        s = fmu.deSerializeFMUstate(data)
    except FMICallException:
        return False
    try:
        fmu.setFMUstate(s)
        return True
    except FMICallException:
        return False
    finally:
        fmu.freeFMUstate(s)


def _slipping_contact(path, log):
    """An initialized anisotropic contact driven into slip under a varying load (a realistic base)."""
    s = open3d(path, ANISO3, log=log)
    drive3d(s, paths3d("pressed", 12))
    return s


def _consistent(vals) -> str | None:
    """Why the state ``vals`` is not physically consistent (None if it is): the oracle."""
    if not all(math.isfinite(v) for v in vals):
        return "non-finite value"
    cux, cuy, cuz, fx, fy, e, ph, ux, uy, uz, kxx, kxy, kyy, kn, mu, n0, init, t, f0x, f0y = vals
    if init not in (0.0, 1.0):
        return "flag"
    if init == 0.0:
        return None
    kt = np.array([[kxx, kxy], [kxy, kyy]])
    try:
        contact.Contact3D(kt, kn, mu, n0)            # the library's parameter rules
        check_slip_limit(kt, mu * n0, mu=mu, load=n0)  # and its range rules
        if not 1e-300 <= kn <= 1e300:
            return "kn out of range"
        n = n0 + kn * cuz
        if not math.isfinite(n):
            return "committed normal load not finite"
        if n > 0.0:
            check_slip_limit(kt, mu * n, mu=mu, load=n)
    except contact.FrictionInputError as exc:
        return f"parameters: {exc}"
    if ph not in (0.0, 1.0, 2.0) or (ph == 2.0) != (not n > 0.0):
        return "phase"
    if math.hypot(fx, fy) > mu * max(n, 0.0) * (1 + 1e-9):
        return "|f| > slip limit"
    if e < 0.0:
        return "negative energy"
    return None


# ----------------------------------------------------------------- state bytes
_SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e-300, 5e-324, 1e300, 1.7e308, -1.0,
                            -1e-300, 1e6, 1e5, 5.0, 2.0, 1.0, 3.0, -0.05])


@st.composite
def _mutations(draw):
    """``{index: how}`` for 1-4 values of the state: a special value, any float, or a scaling."""
    idx = draw(st.lists(st.integers(0, 19), min_size=1, max_size=4, unique=True))
    return {i: draw(st.one_of(st.tuples(st.just("set"), _SPECIAL),
                              st.tuples(st.just("set"), st.floats(allow_nan=True, allow_infinity=True)),
                              st.tuples(st.just("scale"), st.floats(-3.0, 3.0))))
            for i in idx}


def _mutate(vals, mut):
    out = list(vals)
    for i, (how, x) in mut.items():
        out[i] = x if how == "set" else out[i] * (1.0 + x) if out[i] != 0.0 else x
    return out


@pytest.fixture(scope="module")
def hostile_contact(build):
    log = []
    s = _slipping_contact(build, log)
    base = state_bytes(s.fmu)
    yield s, base, log
    s.close()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mut=_mutations())
def test_state_bytes_with_random_physics(hostile_contact, mut):
    """Valid CRC, random physics: rejected with the state unchanged, or loaded and consistent."""
    s, base, log = hostile_contact
    f = s.fmu
    assert _load(f, base)
    vals = _mutate(_values(base), mut)
    data = _encode(vals)
    del log[:]
    if not _load(f, data):
        assert state_bytes(f) == base, "a rejected load changed the state"
        assert any("rejected" in m for _, m in log), log
        return
    why = _consistent(vals)
    assert why is None, f"an inconsistent state was loaded ({why}): {dict(zip(_NAMES, vals))}"
    if vals[16] == 1.0:
        # the outputs at the loaded current input: finite, or NaN for an input whose step cannot be
        # represented (say u_z = 1e300: the load is out of range), which doStep then refuses
        out = f.getReal(s.refs(*_OUT))
        if not all(math.isfinite(x) for x in out):
            loaded = state_bytes(f)
            with pytest.raises(FMICallException):
                f.doStep(vals[17], 0.1)
            assert state_bytes(f) == loaded


#: the reproducers of issue 13, for 3D: (what, {state index: value}); the base state is closed
#: (n(u_z) about 1-1.8 N, mu = 0.5)
_INCONSISTENT = [
    ("|f| = 1e5 while mu n is about 0.5 N", {3: 1e5, 4: 0.0}),
    ("current input u_x NaN", {7: math.nan}),
    ("current input u_z inf", {9: math.inf}),
    ("n0 = 1e-300 (mu n0 underflows the range)", {15: 1e-300, 13: 1e-300, 3: 0.0, 4: 0.0}),
    ("negative dissipated energy", {5: -1e-3}),
    ("|f| just above the slip limit", {3: 10.0, 4: 0.0}),
    ("phase 3", {6: 3.0}),
    ("phase open while n > 0", {6: 2.0}),
    ("committed u_z opening the contact, phase stick", {2: -1.0, 6: 0.0}),
    ("committed u_z with n = 4e301", {2: 1e300, 6: 0.0}),
    ("kt = 1e301", {10: 1e301, 12: 1e301, 11: 0.0}),
    ("kn = 1e301", {13: 1e301}),
    ("mu = n0 = 1e300", {14: 1e300, 15: 1e300}),
]


@pytest.mark.parametrize("what, change", _INCONSISTENT, ids=[w for w, _ in _INCONSISTENT])
def test_inconsistent_state_bytes_are_rejected(build, what, change):
    log = []
    s = _slipping_contact(build, log)
    try:
        base = state_bytes(s.fmu)
        vals = _values(base)
        for i, x in change.items():
            vals[i] = x
        assert _consistent(vals) is not None, what      # the oracle agrees it is inconsistent
        del log[:]
        assert not _load(s.fmu, _encode(vals)), what
        assert state_bytes(s.fmu) == base
        assert any("rejected" in m and ("inconsistent" in m or "invalid parameter" in m or "non-finite" in m)
                   for _, m in log), log
        assert _load(s.fmu, base)           # the instance is still usable
    finally:
        s.close()


# ------------------------------------------------------- huge inputs, parameters
def _steps(s, us):
    """Set each input, read the outputs, doStep (steps of 0.1 s); ``(outputs, committed)`` per sample."""
    f = s.fmu
    res = []
    t = _values(state_bytes(f))[17]         # the FMU's time: a refused step does not advance it
    for i, u in enumerate(us):
        f.setReal(s.refs("u_x", "u_y", "u_z"), [float(x) for x in u])
        out = f.getReal(s.refs(*_OUT))
        try:
            f.doStep(t, 0.1)
            ok = True
            t += 0.1
        except FMICallException:
            ok = False
        res.append((out, ok))
    return res


@pytest.mark.parametrize("params", [ISO3, ANISO3], ids=["iso", "aniso"])
@pytest.mark.parametrize("amp", [1e100, 1e155, 1e300])
def test_huge_input_gives_the_library_answer(build, params, amp):
    """``u_x = 1e300`` and friends at a constant load (``u_z = 0``): every step gives the library's
    answer (beyond about 1e150 times the elastic range the 3D kernels overflow and the step runs
    through the 2D law's overflow-safe kernels, the same law at a constant load).

    Reference: ``Contact2D(kt, mu, n0).simulate_path`` on the committed samples (at a constant
    load the 3D law is the 2D one; scale-invariant kernels): force to 1e-9 of the slip limit,
    energy to 1e-9 relative (1e-12 measured for the isotropic closed form; the anisotropic
    return maps differ in round-off).
    """
    log = []
    s = open3d(build, params, log=log)
    us = np.array([[amp, 0.0, 0.0], [amp, 0.3 * amp, 0.0], [-amp, 0.1, 0.0], [0.0, 0.0, 0.0]])
    try:
        res = _steps(s, us)
        after = s.fmu.getReal(s.refs(*_OUT))
    finally:
        s.close()
    kt = np.array([[params["kt_xx"], params["kt_xy"]], [params["kt_xy"], params["kt_yy"]]])
    c2 = contact.Contact2D(kt, params["mu"], params["n0"])
    committed = [np.zeros(2)]
    for i, (out, ok) in enumerate(res):
        assert ok, (i, log)
        assert all(math.isfinite(x) for x in out), (i, out)
        committed.append(us[i, :2])
        ref = c2.simulate_path(np.array(committed))
        assert np.allclose(out[:2], -ref.f[-1], rtol=0.0, atol=1e-9 * 0.5), (i, out, ref.f[-1])
        assert out[4] == pytest.approx(ref.energy[-1], rel=1e-9), (i, out)
    assert all(math.isfinite(x) for x in after)          # the last committed state is usable


def _scaled_reference(params, u, S):
    """``Contact3D`` on the problem with every force divided by the power of 2 ``S``, times ``S``."""
    kt = np.array([[params["kt_xx"], params["kt_xy"]], [params["kt_xy"], params["kt_yy"]]]) / S
    c = contact.Contact3D(kt, params["kn"] / S, params["mu"], params["n0"] / S)
    p = c.simulate_path(u[1:], c.initial_state(u[0]))
    f = np.vstack([[0.0, 0.0, c.normal_load(u[0][2])], p.f]) * S
    e = np.concatenate([[0.0], p.energy]) * S
    return np.column_stack([-f, f[:, 2], e])


@pytest.mark.parametrize("scale", [2.0 ** 990, 2.0 ** -960], ids=["1e298", "1e-289"])
@pytest.mark.parametrize("params", [ISO3, ANISO3], ids=["iso", "aniso"])
def test_extreme_magnitudes_give_the_library_answer(build, params, scale):
    """Every force scaled by ``2^990`` or ``2^-960`` (kt, kn, n0): the library's answer on the
    unscaled problem, times the scale (powers of 2 scale exactly: 1e-12 of each output's largest
    magnitude, as the unscaled FMU tests), on a path that slips, opens and closes."""
    p = {k: v * scale if k in ("kt_xx", "kt_xy", "kt_yy", "kn", "n0") else v for k, v in params.items()}
    u = paths3d("open", 61)
    s = open3d(build, p, u0=u[0])
    try:
        reals, _ = drive3d(s, u)
    finally:
        s.close()
    ref = _scaled_reference(p, u, scale)
    assert np.all(np.isfinite(reals[:, :5]))
    assert max_dev(reals[:, :5], ref) <= 1e-12


def test_energy_overflow_is_rejected_and_nothing_committed(build):
    """Friction work past 1.8e308 J: doStep refuses it, names the energy, commits nothing."""
    log = []
    p = dict(ISO3, kt_xx=1e300, kt_yy=1e300, kn=1e300, n0=1e300)   # mu n0 = 5e299 N, range 0.5 m
    s = open3d(build, p, log=log)
    f = s.fmu
    try:
        res = _steps(s, [[1e8, 0.0, 0.0], [-1e8, 0.0, 0.0]])      # 5e307 J, then 1.5e308 J
        assert [ok for _, ok in res] == [True, True], log
        # constant load: the 2D library (slip 1e8 - 0.5 m, then 2e8 - 1 m at 5e299 N)
        ref = contact.Contact2D(1e300, 0.5, 1e300).simulate_path([[0.0, 0.0], [1e8, 0.0], [-1e8, 0.0]])
        assert [out[4] for out, _ in res] == pytest.approx(ref.energy[1:].tolist(), rel=1e-12)
        before = f.getReal(s.refs(*_OUT))
        del log[:]
        out, ok = _steps(s, [[1e8, 0.0, 0.0]])[0]                # another 1e308 J
        assert not ok
        assert all(math.isnan(x) for x in out)
        assert any("`dissipated_energy`" in m and "rejected" in m for _, m in log), log
        f.setReal(s.refs("u_x", "u_y", "u_z"), [-1e8, 0.0, 0.0])   # back at the committed input
        assert f.getReal(s.refs(*_OUT)) == before
    finally:
        s.close()


@pytest.mark.parametrize("params, var", [
    (dict(mu=1e300, n0=1e300), "n0"),
    (dict(mu=0.5, n0=1e-300), "n0"),
    (dict(kt_xx=1e301, kt_yy=1e301), "kt_xx"),
    (dict(kt_xx=1e300, kt_xy=9e299, kt_yy=1e300), "kt_xx"),
    (dict(kt_xx=1e-10, kt_yy=1e-10, mu=0.5, n0=1e295), "n0"),
    (dict(kn=1e301), "kn"),
    (dict(u_z=1e300), "u_z"),
], ids=["mu-n0-1e300", "n0-1e-300", "kt-1e301", "kt-eig-1.9e300", "kt-over-F", "kn-1e301", "u_z-1e300"])
def test_unrepresentable_parameters_fail_initialization(build, params, var):
    log = []
    params = dict(ISO3, **params)
    u0 = (0.0, 0.0, params.pop("u_z", 0.0))
    s = open3d(build, params, u0=u0, log=log, init=False)
    try:
        with pytest.raises(FMICallException):
            s.fmu.exitInitializationMode()
        assert any(f"`{var}`" in m and "invalid parameter" in m for _, m in log), log
    finally:
        s.close()


def test_normal_load_out_of_range_is_rejected(build):
    """A step to ``u_z = 1e300`` (``n = 4e301`` N): refused naming ``u_z``; the next step runs."""
    log = []
    s = open3d(build, ISO3, log=log)
    try:
        res = _steps(s, [[1e-3, 0.0, 0.0], [2e-3, 0.0, 1e300], [3e-3, 0.0, 0.0]])
        assert [ok for _, ok in res] == [True, False, True]
        assert all(math.isnan(x) for x in res[1][0])
        assert any("`u_z`" in m and "rejected" in m for _, m in log), log
        ref = contact.Contact3D(np.eye(2) * 20.0, 40.0, 0.5, 1.0).simulate_path([[0, 0, 0], [1e-3, 0, 0], [3e-3, 0, 0]])
        assert res[2][0][:2] == pytest.approx((-ref.f[-1, :2]).tolist(), rel=1e-12)
    finally:
        s.close()


# ------------------------------------------------------------ communication points
def test_communication_point_must_be_the_fmu_time(build, request):
    """Issue 19, item 4, as ``test_hostile_fmu.py``: the 3D contact, both builds."""
    native = request.node.callspec.params["build"] == "native"
    check_communication_points(build, refused=3 if native else 2)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")   # the DBL_MAX step
def test_oscillator3d_communication_point_must_be_the_fmu_time(fmus3d):
    """The 3D oscillator (pythonfmu only): it integrated from whatever time it was given."""
    check_communication_points(fmus3d["oscillator"], refused=2)
