"""Hostile input to the contact FMUs, 2D and 3D (issue 13, "FMU"): state bytes, huge inputs and parameters, leaks.

Both builds, pythonfmu (``fmu_src/frictioncontact2d.py``, ``frictioncontact3d.py``) and native
(``fmu_src/native/``), run the same step kernels (``contact._law_step_kernels``,
``contact._law3d_step_kernels``), so each check runs on both (the native one skips without
``ziglang``), and the checks both contacts share run on both (:data:`MODELS`).

* State bytes with a valid CRC but random physics (Hypothesis): the load is
  rejected with the instance's state unchanged, or the loaded state is
  consistent, judged by an independent oracle: the library's own
  validation (``contact.Contact2D(k, mu, n)``, ``contact.Contact3D(kt, kn, mu,
  n0)`` construct; 3D: ``check_slip_limit`` on ``mu n0`` and on the committed
  ``mu n(u_z)``, the phase against ``n(u_z)``), the slip limit ``mu n``, the
  force in the slip disk, a non-negative energy, finite outputs.
* Huge inputs and parameters (``u_x = 1e300``, ``k = 1e300``, ``mu = n =
  1e300``): the library's answer (2D: ``Contact2D.simulate_path``, the
  reference: its scale-invariant kernels; 3D at a constant load: the same 2D
  law; 3D at extreme magnitudes: ``Contact3D`` on the problem scaled by a power
  of 2, exact) or a rejection whose log names the variable, the state
  unchanged; never NaN, inf or a silent 0 committed.
* Memory: an instantiate/free cycle of a pythonfmu FMU frees its instance,
  also after rejected calls (exact reference counts), and RSS stays flat
  (a subprocess; 120 cycles here, 1000 in ``benchmarks/bench_fmu_memory.py``).
"""

from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import contact
from contact.law import check_slip_limit
from fmu_src.cycles import run_cycles
from _support.contact3d_fmu import (ANISO3, ISO3, drive3d, fmu3d, fmus3d, max_dev, open3d,  # noqa: F401
                                   outputs3d, paths3d, restore, serialize)
from _support.fmu import (K_ANISO, K_ISO, check_communication_points, fmus, open_contact,  # noqa: F401
                          state_bytes)
from _support.native import native_fmus  # noqa: F401

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def build(request):
    """The FMUs of one build: ``{"contact", "contact_load_input", "oscillator", "contact3d": path}``."""
    if request.param == "pythonfmu":
        return dict(request.getfixturevalue("fmus"), contact3d=request.getfixturevalue("fmu3d"))
    return request.getfixturevalue("native_fmus")


# ------------------------------------------------------------------ the two contacts
def _slipping2d(path, log):
    """An initialized contact driven into slip (a realistic base state)."""
    s = open_contact(path, dict(K_ANISO, mu=0.5, normal_load=10.0), log=log)
    f = s.fmu
    for i, u in enumerate(np.linspace(0.0, 1e-4, 6)):
        f.setReal(s.refs("u_x", "u_y"), [float(u), 0.3 * float(u)])
        f.doStep(0.1 * i, 0.1)
    return s


def _slipping3d(path, log):
    """An initialized anisotropic contact driven into slip under a varying load (a realistic base)."""
    s = open3d(path, ANISO3, log=log)
    drive3d(s, paths3d("pressed", 12))
    return s


def _consistent2d(vals) -> str | None:
    """Why the 2D state ``vals`` is not physically consistent (None if it is): the oracle."""
    if not all(math.isfinite(v) for v in vals):
        return "non-finite value"
    cux, cuy, fx, fy, e, slipping, F, ux, uy, n, kxx, kxy, kyy, mu, init, t, f0x, f0y = vals
    if slipping not in (0.0, 1.0) or init not in (0.0, 1.0):
        return "flag"
    if init == 0.0:
        return None
    try:
        contact.Contact2D([[kxx, kxy], [kxy, kyy]], mu, n)      # the library's parameter rules
    except contact.FrictionInputError as exc:
        return f"parameters: {exc}"
    if abs(F - mu * n) > 1e-12 * mu * n:
        return "slip limit != mu n"
    if math.hypot(fx, fy) > F * (1 + 1e-9):
        return "|f| > slip limit"
    if e < 0.0:
        return "negative energy"
    return None


def _consistent3d(vals) -> str | None:
    """Why the 3D state ``vals`` is not physically consistent (None if it is): the oracle."""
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


@dataclass(frozen=True)
class Model:
    """What the shared checks need of one contact FMU."""

    key: str                    #: its key in :func:`build`
    tag: bytes
    version: int                #: the state format version it writes
    names: tuple                #: the values of its state
    inputs: tuple               #: u_x, u_y (, u_z)
    out: tuple                  #: the Real outputs the checks read
    energy: int                 #: index of dissipated_energy in ``out``
    special: tuple              #: special values the state mutations draw from
    slipping: Callable          #: (path, log) -> an initialized slave after some slip
    consistent: Callable        #: the oracle: why a state is inconsistent, or None
    open: Callable              #: (path, params, log=, init=) -> slave

    @property
    def time(self) -> int:
        return self.names.index("time")

    @property
    def init(self) -> int:
        return self.names.index("init")


_SPECIAL = (math.nan, math.inf, -math.inf, 0.0, -0.0, 1e-300, 5e-324, 1e300, 1.7e308, -1.0, -1e-300, 1e6, 1e5,
            5.0, 2.0)
MODELS = {
    "2d": Model("contact", b"FC2D", 2,
                ("cu_x", "cu_y", "cf_x", "cf_y", "energy", "slipping", "F", "u_x", "u_y", "normal_load", "k_xx",
                 "k_xy", "k_yy", "mu", "init", "time", "f0_x", "f0_y"),
                ("u_x", "u_y"), ("f_x", "f_y", "dissipated_energy", "w_x", "w_y"), 2, _SPECIAL,
                _slipping2d, _consistent2d, open_contact),
    "3d": Model("contact3d", b"FC3D", 1,
                ("cu_x", "cu_y", "cu_z", "cf_x", "cf_y", "energy", "phase", "u_x", "u_y", "u_z", "kt_xx", "kt_xy",
                 "kt_yy", "kn", "mu", "n0", "init", "time", "f0_x", "f0_y"),
                ("u_x", "u_y", "u_z"), ("f_x", "f_y", "f_z", "normal_load", "dissipated_energy", "w_x", "w_y"), 4,
                _SPECIAL + (1.0, 3.0, -0.05), _slipping3d, _consistent3d, open3d),
}


@pytest.fixture(scope="module", params=sorted(MODELS))
def model(request) -> Model:
    return MODELS[request.param]


def _encode(model: Model, vals) -> bytes:
    body = b"FFMU" + model.tag.ljust(8, b"\0") + struct.pack("<HH", model.version, len(vals)) + struct.pack(
        f"<{len(vals)}d", *vals)
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


def _values(model: Model, data: bytes) -> list:
    return list(struct.unpack_from(f"<{len(model.names)}d", data, 16))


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


# ----------------------------------------------------------------- state bytes
@st.composite
def _mutations(draw, model: Model):
    """``{index: how}`` for 1-4 values of the state: a special value, any float, or a scaling."""
    idx = draw(st.lists(st.integers(0, len(model.names) - 1), min_size=1, max_size=4, unique=True))
    return {i: draw(st.one_of(st.tuples(st.just("set"), st.sampled_from(model.special)),
                              st.tuples(st.just("set"), st.floats(allow_nan=True, allow_infinity=True)),
                              st.tuples(st.just("scale"), st.floats(-3.0, 3.0))))
            for i in idx}


def _mutate(vals, mut):
    out = list(vals)
    for i, (how, x) in mut.items():
        out[i] = x if how == "set" else out[i] * (1.0 + x) if out[i] != 0.0 else x
    return out


@pytest.fixture(scope="module")
def hostile_contact(build, model):
    log = []
    s = model.slipping(build[model.key], log)
    base = state_bytes(s.fmu)
    yield model, s, base, log
    s.close()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_state_bytes_with_random_physics(hostile_contact, data):
    """Valid CRC, random physics: rejected with the state unchanged, or loaded and consistent."""
    model, s, base, log = hostile_contact
    mut = data.draw(_mutations(model), label="mut")
    f = s.fmu
    assert _load(f, base)
    vals = _mutate(_values(model, base), mut)
    del log[:]
    if not _load(f, _encode(model, vals)):
        assert state_bytes(f) == base, "a rejected load changed the state"
        assert any("rejected" in m for _, m in log), log
        return
    why = model.consistent(vals)
    assert why is None, f"an inconsistent state was loaded ({why}): {dict(zip(model.names, vals))}"
    if vals[model.init] == 1.0:
        # the outputs at the loaded current input: finite, or NaN for an input whose step cannot be
        # represented (say u_x = 1.7e308: the energy overflows; u_z = 1e300: the load is out of
        # range), which doStep then refuses
        out = f.getReal(s.refs(*model.out))
        if not all(math.isfinite(x) for x in out):
            loaded = state_bytes(f)
            with pytest.raises(FMICallException):
                f.doStep(vals[model.time], 0.1)
            assert state_bytes(f) == loaded


#: the reproducers of issue 13: (contact, what, {state index: value}); the 3D base state is
#: closed (n(u_z) about 1-1.8 N, mu = 0.5)
_INCONSISTENT = [
    ("2d", "slip limit 1e6 with mu n = 5 and |f| = 1e5", {6: 1e6, 2: 1e5, 3: 0.0, 9: 10.0, 13: 0.5}),
    ("2d", "current input u_x NaN", {7: math.nan}),
    ("2d", "current input u_y inf", {8: math.inf}),
    ("2d", "normal_load 1e-300 with F = 5", {9: 1e-300, 6: 5.0}),
    ("2d", "normal_load 1e-300 with F = mu n", {9: 1e-300, 6: 5e-301, 2: 0.0, 3: 0.0}),
    ("2d", "negative dissipated energy", {4: -1e-3}),
    ("2d", "|f| just above the slip limit", {2: 5.0 * (1 + 1e-6), 3: 0.0}),
    ("2d", "k = 1e301", {10: 1e301, 12: 1e301, 11: 0.0}),
    ("2d", "mu = n = 1e300", {13: 1e300, 9: 1e300, 6: 1e300}),
    ("3d", "|f| = 1e5 while mu n is about 0.5 N", {3: 1e5, 4: 0.0}),
    ("3d", "current input u_x NaN", {7: math.nan}),
    ("3d", "current input u_z inf", {9: math.inf}),
    ("3d", "n0 = 1e-300 (mu n0 underflows the range)", {15: 1e-300, 13: 1e-300, 3: 0.0, 4: 0.0}),
    ("3d", "negative dissipated energy", {5: -1e-3}),
    ("3d", "|f| just above the slip limit", {3: 10.0, 4: 0.0}),
    ("3d", "phase 3", {6: 3.0}),
    ("3d", "phase open while n > 0", {6: 2.0}),
    ("3d", "committed u_z opening the contact, phase stick", {2: -1.0, 6: 0.0}),
    ("3d", "committed u_z with n = 4e301", {2: 1e300, 6: 0.0}),
    ("3d", "kt = 1e301", {10: 1e301, 12: 1e301, 11: 0.0}),
    ("3d", "kn = 1e301", {13: 1e301}),
    ("3d", "mu = n0 = 1e300", {14: 1e300, 15: 1e300}),
]


@pytest.mark.parametrize("dim, what, change", _INCONSISTENT, ids=[f"{d}-{w}" for d, w, _ in _INCONSISTENT])
def test_inconsistent_state_bytes_are_rejected(build, dim, what, change):
    model = MODELS[dim]
    log = []
    s = model.slipping(build[model.key], log)
    try:
        base = state_bytes(s.fmu)
        vals = _values(model, base)
        for i, x in change.items():
            vals[i] = x
        if dim == "3d":     # the oracle agrees it is inconsistent (2D: the FMU's range rules are its own)
            assert model.consistent(vals) is not None, what
        del log[:]
        assert not _load(s.fmu, _encode(model, vals)), what
        assert state_bytes(s.fmu) == base
        assert any("rejected" in m and ("inconsistent" in m or "invalid parameter" in m or "non-finite" in m)
                   for _, m in log), log
        assert _load(s.fmu, base)           # the instance is still usable
    finally:
        s.close()


# ------------------------------------------------------- huge inputs, parameters
def _steps(model: Model, s, us, loads=None):
    """Set each input, read the outputs, doStep (steps of 0.1 s); ``(outputs, committed)`` per sample."""
    f = s.fmu
    res = []
    t = _values(model, state_bytes(f))[model.time]     # the FMU's time: a refused step does not advance it
    for i, u in enumerate(us):
        f.setReal(s.refs(*model.inputs), [float(x) for x in u])
        if loads is not None:
            f.setReal(s.refs("normal_load"), [float(loads[i])])
        out = f.getReal(s.refs(*model.out))
        try:
            f.doStep(t, 0.1)
            ok = True
            t += 0.1
        except FMICallException:
            ok = False
        res.append((out, ok))
    return res


@pytest.mark.parametrize("k", [K_ISO, K_ANISO, {"k_xx": 2.0, "k_xy": 1.0, "k_yy": 2.0}],
                         ids=["iso", "aniso", "aniso-small"])
@pytest.mark.parametrize("amp", [1e155, 1e300])
def test_huge_input_gives_the_library_answer(build, k, amp):
    """2D: ``u_x = 1e300`` and friends: the scale-invariant library answer, finite energy committed.

    Reference: ``Contact2D.simulate_path`` (its isotropic kernel takes the exact limit of a huge
    segment, the anisotropic path re-runs through ``_law_safe_kernels``); the same kernels, so to
    1e-12 relative.
    """
    log = []
    s = open_contact(build["contact"], dict(k, mu=0.5, normal_load=5.0), log=log)
    us = np.array([[amp, 0.0], [amp, 0.3 * amp], [-amp, 0.1], [0.0, 0.0]])
    try:
        res = _steps(MODELS["2d"], s, us)
    finally:
        s.close()
    kmat = np.array([[k["k_xx"], k["k_xy"]], [k["k_xy"], k["k_yy"]]])
    ref = contact.Contact2D(kmat, 0.5, 5.0).simulate_path(np.vstack([[0.0, 0.0], us]))
    for i, (out, ok) in enumerate(res):
        assert ok, (i, log)
        assert all(math.isfinite(x) for x in out), (i, out)
        assert np.allclose(out[:2], -ref.f[i + 1], rtol=1e-12, atol=1e-12 * 2.5), (i, out, ref.f[i + 1])
        assert out[2] == pytest.approx(ref.energy[i + 1], rel=1e-12)
        assert np.hypot(*out[:2]) == pytest.approx(2.5, rel=1e-9)     # every segment slips


@pytest.mark.parametrize("params", [ISO3, ANISO3], ids=["iso", "aniso"])
@pytest.mark.parametrize("amp", [1e100, 1e155, 1e300])
def test_huge_input_gives_the_library_answer3d(build, params, amp):
    """3D: ``u_x = 1e300`` and friends at a constant load (``u_z = 0``): every step gives the
    library's answer (beyond about 1e150 times the elastic range the 3D kernels overflow and the
    step runs through the 2D law's overflow-safe kernels, the same law at a constant load).

    Reference: ``Contact2D(kt, mu, n0).simulate_path`` on the committed samples (at a constant
    load the 3D law is the 2D one; scale-invariant kernels): force to 1e-9 of the slip limit,
    energy to 1e-9 relative (1e-12 measured for the isotropic closed form; the anisotropic
    return maps differ in round-off).
    """
    log = []
    s = open3d(build["contact3d"], params, log=log)
    us = np.array([[amp, 0.0, 0.0], [amp, 0.3 * amp, 0.0], [-amp, 0.1, 0.0], [0.0, 0.0, 0.0]])
    try:
        res = _steps(MODELS["3d"], s, us)
        after = s.fmu.getReal(s.refs(*MODELS["3d"].out))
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


#: the energy overflow: (open parameters, each slip force 5e299 N over an elastic range of 0.5 m)
_OVERFLOW = {"2d": dict(k_xx=1e300, k_xy=0.0, k_yy=1e300, mu=0.5, normal_load=1e300),
             "3d": dict(ISO3, kt_xx=1e300, kt_yy=1e300, kn=1e300, n0=1e300)}


@pytest.mark.parametrize("dim", sorted(MODELS))
def test_energy_overflow_is_rejected_and_nothing_committed(build, dim):
    """A path whose friction work passes 1.8e308 J: doStep refuses it, names the energy, commits nothing."""
    model = MODELS[dim]
    pad = [0.0] * (len(model.inputs) - 2)
    log = []
    s = model.open(build[model.key], _OVERFLOW[dim], log=log)
    f = s.fmu
    try:
        res = _steps(model, s, [[1e8, 0.0, *pad], [-1e8, 0.0, *pad]])      # 5e307 J, then 1.5e308 J
        assert [ok for _, ok in res] == [True, True], log
        # (3D: a constant load) the 2D library: slip 1e8 - 0.5 m, then 2e8 - 1 m at 5e299 N
        ref = contact.Contact2D(1e300, 0.5, 1e300).simulate_path([[0.0, 0.0], [1e8, 0.0], [-1e8, 0.0]])
        assert [out[model.energy] for out, _ in res] == pytest.approx(ref.energy[1:].tolist(), rel=1e-12)
        before = f.getReal(s.refs(*model.out))
        del log[:]
        out, ok = _steps(model, s, [[1e8, 0.0, *pad]])[0]           # another 1e308 J: beyond the float range
        assert not ok
        assert all(math.isnan(x) for x in out)          # the outputs of the refused input: NaN
        assert any("`dissipated_energy`" in m and "rejected" in m for _, m in log), log
        f.setReal(s.refs(*model.inputs), [-1e8, 0.0, *pad])    # back at the committed input
        assert f.getReal(s.refs(*model.out)) == before
    finally:
        s.close()


_UNREPRESENTABLE = [
    ("2d", dict(mu=1e300, normal_load=1e300), "normal_load", "mu-n-1e300"),
    ("2d", dict(mu=0.5, normal_load=1e-300), "normal_load", "n-1e-300"),
    ("2d", dict(k_xx=1e301, k_yy=1e301), "k_xx", "k-1e301"),
    ("2d", dict(k_xx=1e300, k_xy=9e299, k_yy=1e300), "k_xx", "k-eig-1.9e300"),
    ("2d", dict(k_xx=1e-10, k_yy=1e-10, mu=0.5, normal_load=1e295), "normal_load", "k-over-F"),
    ("3d", dict(mu=1e300, n0=1e300), "n0", "mu-n0-1e300"),
    ("3d", dict(mu=0.5, n0=1e-300), "n0", "n0-1e-300"),
    ("3d", dict(kt_xx=1e301, kt_yy=1e301), "kt_xx", "kt-1e301"),
    ("3d", dict(kt_xx=1e300, kt_xy=9e299, kt_yy=1e300), "kt_xx", "kt-eig-1.9e300"),
    ("3d", dict(kt_xx=1e-10, kt_yy=1e-10, mu=0.5, n0=1e295), "n0", "kt-over-F"),
    ("3d", dict(kn=1e301), "kn", "kn-1e301"),
    ("3d", dict(u_z=1e300), "u_z", "u_z-1e300"),
]


@pytest.mark.parametrize("dim, params, var", [c[:3] for c in _UNREPRESENTABLE],
                         ids=[f"{c[0]}-{c[3]}" for c in _UNREPRESENTABLE])
def test_unrepresentable_parameters_fail_initialization(build, dim, params, var):
    model = MODELS[dim]
    log = []
    params = dict(K_ISO if dim == "2d" else ISO3, **params)
    u0 = (0.0, 0.0, params.pop("u_z", 0.0))[:len(model.inputs)]
    s = model.open(build[model.key], params, u0=u0, log=log, init=False)
    try:
        with pytest.raises(FMICallException):
            s.fmu.exitInitializationMode()
        assert any(f"`{var}`" in m and "invalid parameter" in m for _, m in log), log
    finally:
        s.close()


@pytest.mark.parametrize("k", [dict(k_xx=1e300, k_xy=0.0, k_yy=1e300), dict(k_xx=8e299, k_xy=3e299, k_yy=4e299),
                               dict(k_xx=1e-200, k_xy=0.0, k_yy=1e-200)], ids=["iso-1e300", "aniso-1e300", "1e-200"])
def test_extreme_stiffness_gives_the_library_answer(build, k):
    """2D, ``k = 1e300`` (and 1e-200): ``k_xx k_yy`` overflows (underflows) in the determinant; the
    scaled one gives the library's force, energy and slip position (1e-12 relative)."""
    s = open_contact(build["contact"], dict(k, mu=0.5, normal_load=5.0))
    scale = 1e-300 if k["k_xx"] > 1 else 1e200
    us = np.array([[3.0, 1.0], [10.0, -20.0], [-5.0, 0.0], [-5.1, 0.0]]) * scale   # slip, then stick
    try:
        res = _steps(MODELS["2d"], s, us)
    finally:
        s.close()
    kmat = np.array([[k["k_xx"], k["k_xy"]], [k["k_xy"], k["k_yy"]]])
    c = contact.Contact2D(kmat, 0.5, 5.0)
    ref = c.simulate_path(np.vstack([[0.0, 0.0], us]))
    for i, (out, ok) in enumerate(res):
        assert ok
        assert np.allclose(out[:2], -ref.f[i + 1], rtol=1e-12, atol=1e-12 * 2.5)
        assert out[2] == pytest.approx(ref.energy[i + 1], rel=1e-12, abs=1e-300)
        assert np.allclose(out[3:], ref.w[i + 1], rtol=1e-12, atol=1e-12 * scale)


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
def test_extreme_magnitudes_give_the_library_answer3d(build, params, scale):
    """3D, every force scaled by ``2^990`` or ``2^-960`` (kt, kn, n0): the library's answer on the
    unscaled problem, times the scale (powers of 2 scale exactly: 1e-12 of each output's largest
    magnitude, as the unscaled FMU tests), on a path that slips, opens and closes."""
    p = {k: v * scale if k in ("kt_xx", "kt_xy", "kt_yy", "kn", "n0") else v for k, v in params.items()}
    u = paths3d("open", 61)
    s = open3d(build["contact3d"], p, u0=u[0])
    try:
        reals, _ = drive3d(s, u)
    finally:
        s.close()
    ref = _scaled_reference(p, u, scale)
    assert np.all(np.isfinite(reals[:, :5]))
    assert max_dev(reals[:, :5], ref) <= 1e-12


def test_load_input_out_of_range_is_rejected(build):
    """2D, normal load as an input: a slip limit beyond 1e300 N at a step is refused, naming the load."""
    log = []
    s = open_contact(build["contact_load_input"], dict(K_ISO, mu=2.0, normal_load=5.0), log=log)
    try:
        res = _steps(MODELS["2d"], s, [[1e-5, 0.0], [2e-5, 0.0], [3e-5, 0.0]], loads=[5.0, 1e300, 5.0])
        assert [ok for _, ok in res] == [True, False, True]
        assert all(math.isnan(x) for x in res[1][0])
        assert any("`normal_load`" in m and "rejected" in m for _, m in log), log
    finally:
        s.close()


def test_normal_load_out_of_range_is_rejected(build):
    """3D, a step to ``u_z = 1e300`` (``n = 4e301`` N): refused naming ``u_z``; the next step runs."""
    log = []
    s = open3d(build["contact3d"], ISO3, log=log)
    try:
        res = _steps(MODELS["3d"], s, [[1e-3, 0.0, 0.0], [2e-3, 0.0, 1e300], [3e-3, 0.0, 0.0]])
        assert [ok for _, ok in res] == [True, False, True]
        assert all(math.isnan(x) for x in res[1][0])
        assert any("`u_z`" in m and "rejected" in m for _, m in log), log
        ref = contact.Contact3D(np.eye(2) * 20.0, 40.0, 0.5, 1.0).simulate_path([[0, 0, 0], [1e-3, 0, 0], [3e-3, 0, 0]])
        assert res[2][0][:2] == pytest.approx((-ref.f[-1, :2]).tolist(), rel=1e-12)
    finally:
        s.close()


# ------------------------------------------------------------ communication points
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")   # the DBL_MAX step
@pytest.mark.parametrize("key", ["contact", "oscillator", "contact3d"])
def test_communication_point_must_be_the_fmu_time(build, key, request):
    """Issue 19, item 4: ``DoStep(123, 0.1)``, ``(0.1, 0.1)``, ``(-50, 0.1)`` on a fresh FMU, a
    step ending beyond ``DBL_MAX``: refused (native ``fmi2Error``; pythonfmu 0.7 cannot return it:
    ``fmi2Discard``), state unchanged, usable after (``check_communication_points``)."""
    native = request.node.callspec.params["build"] == "native"
    check_communication_points(build[key], refused=3 if native else 2)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")   # the DBL_MAX step
def test_oscillator3d_communication_point_must_be_the_fmu_time(fmus3d):
    """The pythonfmu 3D oscillator: it integrated from whatever time it was given."""
    check_communication_points(fmus3d["oscillator"], refused=2)


# ------------------------------------------------------------------------ memory
@pytest.mark.parametrize("key", ["contact", "oscillator"])
def test_pythonfmu_instances_are_freed_and_rss_stays_flat(fmus, key):
    """120 instantiate/free cycles (half with a rejected deserialization) after 30 warm-up cycles.

    Exact: no slave instance is alive afterwards, and the module's dict has the reference count
    it had (pythonfmu's findClass releases one per instantiation, the slave adds it back).  RSS
    (after ``gc.collect()`` and ``malloc_trim``): growth below 4 MB, half of what the old leak
    (13.4 MB per 200 cycles, 8 MB per 120) gives, as the allocator's heap varies by run: a clean
    CI run measured 1.69 MB for the oscillator over 120 cycles.  Measured over 200 cycles
    after 50: 0.73-0.78 MB (oscillator, mostly an early step); over 1000: 0.26-0.27 MB (contact),
    0.25-1.73 MB (oscillator; two runs), of which pythonfmu 0.7's findClass still leaks a list
    of two and two short bytes objects per instantiation; the build with pinned
    instances grew by 13.4 MB over 200 cycles, with all 250 instances alive and the dict's
    count up by 1200.  1000 cycles: ``benchmarks/bench_fmu_memory.py``.
    """
    r = run_cycles(fmus[key], 120, 30)
    assert r["live"] == 0 and r["dict_refs"] == 0, r
    assert r["growth"] < 4 * 2**20, r


def test_contact3d_closing_under_huge_stiffness(build):
    """Issue: both FMU builds gave ``|f| = 4 mu n`` at kt = 1e170 (inside their limits, docs/limits.md:
    eigenvalues of kt <= 1e300 N/m, kt / (mu n0) = 2e170 <= 1e300 1/m) and then refused their own
    saved state.  Reference: the closing case of tests/contact/test_hostile_law3d.py (its step-kernel
    test is there), ``f = -(0.5, 0, 1)`` on the body."""
    kt = 1e170
    params = {"kt_xx": kt, "kt_xy": 0.0, "kt_yy": kt, "kn": 1e10, "mu": 0.5, "n0": 1.0}
    s = open3d(build["contact3d"], params, u0=(0.0, 0.0, -2e-10))
    try:
        f = s.fmu
        f.setReal(s.refs("u_x", "u_y", "u_z"), [4.0 / kt, 0.0, 0.0])
        reals, bools = outputs3d(s)
        f.doStep(0.0, 0.01)
        np.testing.assert_allclose(reals[:4], [-0.5, 0.0, -1.0, 1.0], rtol=1e-12, atol=0.0)   # round-off
        assert list(bools) == [True, True]
        data = serialize(s)
        restore(s, data)   # raised: the committed force outside the slip disk
        np.testing.assert_array_equal(outputs3d(s)[0], reals)
    finally:
        s.close()
