"""Hostile input to the contact FMUs (issue 13, "FMU"): state bytes, huge inputs and parameters, leaks.

Both builds, pythonfmu (``fmu_src/frictioncontact2d.py``) and native
(``fmu_src/native/``), run the same step kernels (``contact._law_step_kernels``),
so each check runs on both (the native one skips without ``ziglang``).

* State bytes with a valid CRC but random physics (Hypothesis): the load is
  rejected with the instance's state unchanged, or the loaded state is
  consistent, judged by an independent oracle: the library's own
  validation (``contact.Contact2D(k, mu, n)`` constructs), the slip limit
  ``mu n``, the force in the slip disk, a non-negative energy, finite outputs.
* Huge inputs and parameters (``u_x = 1e300``, ``k = 1e300``, ``mu = n =
  1e300``): the library's answer (``Contact2D.simulate_path``, the reference:
  its scale-invariant kernels) or a rejection whose log names the variable;
  never NaN, inf or a silent 0 committed.
* Memory: an instantiate/free cycle of a pythonfmu FMU frees its instance,
  also after rejected calls (exact reference counts), and RSS stays flat
  (a subprocess; 120 cycles here, 1000 in ``benchmarks/bench_fmu_memory.py``).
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
from fmu_src.cycles import run_cycles
from _support.fmu import (K_ANISO, K_ISO, check_communication_points, fmus, open_contact,  # noqa: F401
                          state_bytes)
from _support.native import native_fmus  # noqa: F401

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402

_OUT = ("f_x", "f_y", "dissipated_energy", "w_x", "w_y")
_NAMES = ("cu_x", "cu_y", "cf_x", "cf_y", "energy", "slipping", "F", "u_x", "u_y", "normal_load", "k_xx",
          "k_xy", "k_yy", "mu", "init", "time", "f0_x", "f0_y")


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def build(request):
    """``{"contact": path, "contact_load_input": path}`` of one build."""
    if request.param == "pythonfmu":
        return request.getfixturevalue("fmus")
    return request.getfixturevalue("native_fmus")


def _encode(vals, version=2, tag=b"FC2D") -> bytes:
    body = b"FFMU" + tag.ljust(8, b"\0") + struct.pack("<HH", version, len(vals)) + struct.pack(
        f"<{len(vals)}d", *vals)
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


def _values(data: bytes) -> list:
    return list(struct.unpack_from("<18d", data, 16))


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
    """An initialized contact driven into slip (a realistic base state)."""
    s = open_contact(path, dict(K_ANISO, mu=0.5, normal_load=10.0), log=log)
    f = s.fmu
    for i, u in enumerate(np.linspace(0.0, 1e-4, 6)):
        f.setReal(s.refs("u_x", "u_y"), [float(u), 0.3 * float(u)])
        f.doStep(0.1 * i, 0.1)
    return s


def _consistent(vals) -> str | None:
    """Why the state ``vals`` is not physically consistent (None if it is): the oracle."""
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


# ----------------------------------------------------------------- state bytes
_SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e-300, 5e-324, 1e300, 1.7e308, -1.0,
                            -1e-300, 1e6, 1e5, 5.0, 2.0])


@st.composite
def _mutations(draw):
    """``{index: how}`` for 1-4 values of the state: a special value, any float, or a scaling."""
    idx = draw(st.lists(st.integers(0, 17), min_size=1, max_size=4, unique=True))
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
    s = _slipping_contact(build["contact"], log)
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
    if vals[14] == 1.0:
        # the outputs at the loaded current input: finite, or NaN for an input whose step cannot be
        # represented (say u_x = 1.7e308: the energy overflows), which doStep then refuses
        out = f.getReal(s.refs(*_OUT))
        if not all(math.isfinite(x) for x in out):
            loaded = state_bytes(f)
            with pytest.raises(FMICallException):
                f.doStep(vals[15], 0.1)
            assert state_bytes(f) == loaded


#: the reproducers of issue 13: (what, {state index: value})
_INCONSISTENT = [
    ("slip limit 1e6 with mu n = 5 and |f| = 1e5", {6: 1e6, 2: 1e5, 3: 0.0, 9: 10.0, 13: 0.5}),
    ("current input u_x NaN", {7: math.nan}),
    ("current input u_y inf", {8: math.inf}),
    ("normal_load 1e-300 with F = 5", {9: 1e-300, 6: 5.0}),
    ("normal_load 1e-300 with F = mu n", {9: 1e-300, 6: 5e-301, 2: 0.0, 3: 0.0}),
    ("negative dissipated energy", {4: -1e-3}),
    ("|f| just above the slip limit", {2: 5.0 * (1 + 1e-6), 3: 0.0}),
    ("k = 1e301", {10: 1e301, 12: 1e301, 11: 0.0}),
    ("mu = n = 1e300", {13: 1e300, 9: 1e300, 6: 1e300}),
]


@pytest.mark.parametrize("what, change", _INCONSISTENT, ids=[w for w, _ in _INCONSISTENT])
def test_inconsistent_state_bytes_are_rejected(build, what, change):
    log = []
    s = _slipping_contact(build["contact"], log)
    try:
        base = state_bytes(s.fmu)
        vals = _values(base)
        for i, x in change.items():
            vals[i] = x
        del log[:]
        assert not _load(s.fmu, _encode(vals)), what
        assert state_bytes(s.fmu) == base
        assert any("rejected" in m and ("inconsistent" in m or "invalid parameter" in m or "non-finite" in m)
                   for _, m in log), log
        assert _load(s.fmu, base)           # the instance is still usable
    finally:
        s.close()


# ------------------------------------------------------- huge inputs, parameters
def _steps(s, us, loads=None):
    """Set each input, read the outputs, doStep (steps of 0.1 s); ``(outputs, committed)`` per sample."""
    f = s.fmu
    res = []
    t = _values(state_bytes(f))[15]         # the FMU's time: a refused step does not advance it
    for i, u in enumerate(us):
        f.setReal(s.refs("u_x", "u_y"), [float(u[0]), float(u[1])])
        if loads is not None:
            f.setReal(s.refs("normal_load"), [float(loads[i])])
        out = f.getReal(s.refs(*_OUT))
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
    """``u_x = 1e300`` and friends: the scale-invariant library answer, finite energy committed.

    Reference: ``Contact2D.simulate_path`` (its isotropic kernel takes the exact limit of a huge
    segment, the anisotropic path re-runs through ``_law_safe_kernels``); the same kernels, so to
    1e-12 relative.
    """
    log = []
    s = open_contact(build["contact"], dict(k, mu=0.5, normal_load=5.0), log=log)
    us = np.array([[amp, 0.0], [amp, 0.3 * amp], [-amp, 0.1], [0.0, 0.0]])
    try:
        res = _steps(s, us)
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


def test_energy_overflow_is_rejected_and_nothing_committed(build):
    """A path whose friction work passes 1.8e308 J: doStep refuses it, names the energy, commits nothing."""
    log = []
    k = dict(k_xx=1e300, k_xy=0.0, k_yy=1e300)        # F = 5e299 N, elastic range F / k = 0.5 m
    s = open_contact(build["contact"], dict(k, mu=0.5, normal_load=1e300), log=log)
    f = s.fmu
    try:
        res = _steps(s, [[1e8, 0.0], [-1e8, 0.0]])      # 5e307 J, then 1.5e308 J: representable
        assert [ok for _, ok in res] == [True, True]
        ref = contact.Contact2D(1e300, 0.5, 1e300).simulate_path([[0.0, 0.0], [1e8, 0.0], [-1e8, 0.0]])
        assert [out[2] for out, _ in res] == pytest.approx(ref.energy[1:].tolist(), rel=1e-12)
        before = f.getReal(s.refs(*_OUT))
        del log[:]
        out, ok = _steps(s, [[1e8, 0.0]])[0]           # another 1e308 J: beyond the float range
        assert not ok
        assert all(math.isnan(x) for x in out)          # the outputs of the refused input: NaN
        assert any("dissipated_energy" in m and "rejected" in m for _, m in log), log
        f.setReal(s.refs("u_x", "u_y"), [-1e8, 0.0])    # back at the committed input
        assert f.getReal(s.refs(*_OUT)) == before
    finally:
        s.close()


@pytest.mark.parametrize("params, var", [
    (dict(mu=1e300, normal_load=1e300), "normal_load"),
    (dict(mu=0.5, normal_load=1e-300), "normal_load"),
    (dict(k_xx=1e301, k_yy=1e301), "k_xx"),
    (dict(k_xx=1e300, k_xy=9e299, k_yy=1e300), "k_xx"),
    (dict(k_xx=1e-10, k_yy=1e-10, mu=0.5, normal_load=1e295), "normal_load"),
], ids=["mu-n-1e300", "n-1e-300", "k-1e301", "k-eig-1.9e300", "k-over-F"])
def test_unrepresentable_parameters_fail_initialization(build, params, var):
    log = []
    s = open_contact(build["contact"], dict(K_ISO, **params), log=log, init=False)
    try:
        with pytest.raises(FMICallException):
            s.fmu.exitInitializationMode()
        assert any(f"`{var}`" in m for _, m in log), log
    finally:
        s.close()


@pytest.mark.parametrize("k", [dict(k_xx=1e300, k_xy=0.0, k_yy=1e300), dict(k_xx=8e299, k_xy=3e299, k_yy=4e299),
                               dict(k_xx=1e-200, k_xy=0.0, k_yy=1e-200)], ids=["iso-1e300", "aniso-1e300", "1e-200"])
def test_extreme_stiffness_gives_the_library_answer(build, k):
    """``k = 1e300`` (and 1e-200): ``k_xx k_yy`` overflows (underflows) in the determinant; the
    scaled one gives the library's force, energy and slip position (1e-12 relative)."""
    s = open_contact(build["contact"], dict(k, mu=0.5, normal_load=5.0))
    scale = 1e-300 if k["k_xx"] > 1 else 1e200
    us = np.array([[3.0, 1.0], [10.0, -20.0], [-5.0, 0.0], [-5.1, 0.0]]) * scale   # slip, then stick
    try:
        res = _steps(s, us)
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


def test_load_input_out_of_range_is_rejected(build):
    """Normal load as an input: a slip limit beyond 1e300 N at a step is refused, naming the load."""
    log = []
    s = open_contact(build["contact_load_input"], dict(K_ISO, mu=2.0, normal_load=5.0), log=log)
    try:
        res = _steps(s, [[1e-5, 0.0], [2e-5, 0.0], [3e-5, 0.0]], loads=[5.0, 1e300, 5.0])
        assert [ok for _, ok in res] == [True, False, True]
        assert all(math.isnan(x) for x in res[1][0])
        assert any("`normal_load`" in m and "rejected" in m for _, m in log), log
    finally:
        s.close()


# ------------------------------------------------------------ communication points
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")   # the DBL_MAX step
@pytest.mark.parametrize("key", ["contact", "oscillator"])
def test_communication_point_must_be_the_fmu_time(build, key, request):
    """Issue 19, item 4: ``DoStep(123, 0.1)``, ``(0.1, 0.1)``, ``(-50, 0.1)`` on a fresh FMU, a
    step ending beyond ``DBL_MAX``: refused (native ``fmi2Error``; pythonfmu 0.7 cannot return it:
    ``fmi2Discard``), state unchanged, usable after (``check_communication_points``)."""
    native = request.node.callspec.params["build"] == "native"
    check_communication_points(build[key], refused=3 if native else 2)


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
