"""FrictionContact2D.fmu driven by fmpy, checked against the contact library.

Reference values: ``contact.Contact2D.simulate`` / ``simulate_path`` on the
same sampled path (an independent code path: the library's whole-path
kernel call); the FMU must reproduce them to 1e-12 relative (both run the
same arithmetic, the tolerance allows for the energy's product form).
The FMUs are built once per session into pytest's temporary folder.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import contact
from _support.fmu import (K_ANISO, K_ISO, drive, ellipse, fmus, open_contact,  # noqa: F401 (fixture)
                          refuse_initialization, refuse_step, shipped_library_imports)
from _support.fmu import rel as _rel

fmpy = pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")
from fmpy.fmi1 import FMICallException  # noqa: E402

RTOL = 1e-12


@pytest.mark.parametrize("kpar", [K_ISO, K_ANISO], ids=["isotropic", "anisotropic"])
@pytest.mark.parametrize("n_per", [16, 97, 400])
@pytest.mark.parametrize("shape", [(4e-5, 2e-5), (3e-5, 0.0), (8e-5, 7.9e-5), (2e-5, 1e-5)])
def test_elliptical_paths_match_library(fmus, kpar, n_per, shape):
    """Outputs = -Contact2D.simulate (force on the body) on the sampled ellipse, any sampling."""
    mu, n = 0.5, 10.0
    u = ellipse(*shape, n_per) + np.array([1e-6, -2e-6])
    s = open_contact(fmus["contact"], dict(kpar, mu=mu, normal_load=n), u0=u[0])
    try:
        out, slipping = drive(s, u, h=1.0 / n_per)
    finally:
        s.close()
    k = np.array([[kpar["k_xx"], kpar["k_xy"]], [kpar["k_xy"], kpar["k_yy"]]])
    c = contact.Contact2D(k, mu, n)
    ref = c.simulate(u)
    assert _rel(out[:, :2], -ref) <= RTOL
    path = c.simulate_path(u[1:], c.initial_state(u[0]))
    assert _rel(out[1:, 2], path.energy) <= 1e-12 or np.max(path.energy) == 0.0
    assert np.max(np.abs(out[1:, 3:] - path.w)) <= 1e-12 * np.max(np.abs(u))
    assert np.array_equal(slipping[1:], path.slipping)
    assert not slipping[0]


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(0.05, 5.0), aniso=st.booleans())
def test_random_paths_match_library(fmus, seed, scale, aniso):
    """Random walks (dimensionless steps up to ~scale) with random communication step sizes."""
    rng = np.random.default_rng(seed)
    mu, n = 0.4, 3.0
    kpar = K_ANISO if aniso else K_ISO
    F = mu * n
    u = np.cumsum(rng.normal(size=(60, 2)) * scale * F / kpar["k_xx"], axis=0)
    s = open_contact(fmus["contact"], dict(kpar, mu=mu, normal_load=n), u0=u[0])
    try:
        out, _ = drive(s, u, rng=rng)
    finally:
        s.close()
    k = np.array([[kpar["k_xx"], kpar["k_xy"]], [kpar["k_xy"], kpar["k_yy"]]])
    ref = contact.Contact2D(k, mu, n).simulate(u)
    assert _rel(out[:, :2], -ref) <= RTOL


def test_step_size_does_not_matter(fmus):
    """Same samples, very different communication steps: identical outputs (rate independence)."""
    u = ellipse(5e-5, 2e-5, 50)
    res = []
    for h in (1e-6, 0.01, 123.0):
        s = open_contact(fmus["contact"], dict(K_ISO, mu=0.5, normal_load=10.0), u0=u[0])
        try:
            res.append(drive(s, u, h=h)[0])
        finally:
            s.close()
    assert np.array_equal(res[0], res[1]) and np.array_equal(res[0], res[2])


def test_resampling_isotropic_is_exact(fmus):
    """Isotropic k: a path refined 4x gives the same force at the common samples (exact segments)."""
    coarse = ellipse(6e-5, 1e-5, 40)
    fine = np.empty(((len(coarse) - 1) * 4 + 1, 2))
    for i in range(len(coarse) - 1):
        for j in range(4):
            fine[4 * i + j] = coarse[i] + (coarse[i + 1] - coarse[i]) * j / 4
    fine[-1] = coarse[-1]
    outs = []
    for u in (coarse, fine):
        s = open_contact(fmus["contact"], dict(K_ISO, mu=0.5, normal_load=10.0), u0=u[0])
        try:
            outs.append(drive(s, u, h=0.1)[0])
        finally:
            s.close()
    assert _rel(outs[1][::4, :2], outs[0][:, :2]) <= 1e-12


def test_direct_feedthrough_and_commit(fmus):
    """fmi2GetReal after fmi2SetReal answers for the new input; only doStep commits it."""
    s = open_contact(fmus["contact"], dict(K_ISO, mu=0.5, normal_load=10.0))
    c = contact.Contact2D(2.0e5, 0.5, 10.0)
    f = s.fmu
    vu, vf = s.refs("u_x", "u_y"), s.refs("f_x", "f_y")
    try:
        assert f.getReal(vf) == [0.0, 0.0]
        f.setReal(vu, [1e-5, 0.0])
        a = f.getReal(vf)
        assert a == pytest.approx([-2.0, 0.0], rel=1e-14)     # stuck: -k u
        f.setReal(vu, [4e-5, 0.0])                              # replaces the trial, no commit
        b = f.getReal(vf)
        assert np.allclose(b, -c.simulate([[0, 0], [4e-5, 0]])[-1], rtol=1e-14, atol=0)
        f.setReal(vu, [1e-5, 0.0])
        assert f.getReal(vf) == a                               # nothing was committed
        f.doStep(0.0, 0.1)                                      # commit u = 1e-5
        assert f.getReal(vf) == a                               # unchanged input: same outputs
        f.setReal(vu, [4e-5, 0.0])
        ref = -c.simulate([[0, 0], [1e-5, 0], [4e-5, 0]])[-1]
        assert np.allclose(f.getReal(vf), ref, rtol=1e-14, atol=0)
    finally:
        s.close()


def test_time_varying_normal_load(fmus):
    """normal_load as an input: slip limit mu*n at each segment end = simulate_path(normal_load=)."""
    u = ellipse(5e-5, 3e-5, 64, cycles=3)
    loads = 6.0 + 4.0 * np.sin(np.linspace(0, 5 * np.pi, len(u)))
    s = open_contact(fmus["contact_load_input"], dict(K_ISO, mu=0.5), u0=u[0])
    f = s.fmu
    try:
        assert s.md.modelVariables[s.vr["normal_load"]].causality == "input"
        f.setReal(s.refs("normal_load"), [float(loads[0])])
        out, slipping = drive(s, u, h=0.01, loads=loads)
    finally:
        s.close()
    c = contact.Contact2D(2.0e5, 0.5, float(loads[0]))
    path = c.simulate_path(u[1:], c.initial_state(u[0]), normal_load=loads[1:])
    assert _rel(out[1:, :2], -path.f) <= RTOL
    assert np.array_equal(slipping[1:], path.slipping)


def _ref_from_state(c, u, f0_ground):
    """Library reference for an FMU started with force ``-f0_ground`` on the body at ``u[0]``."""
    return c.simulate_path(u, contact.ContactState(u[0].copy(), np.asarray(f0_ground, float), 0.0))


@pytest.mark.parametrize("kpar", [K_ISO, K_ANISO], ids=["isotropic", "anisotropic"])
@pytest.mark.parametrize("ratio", [0.0, 0.3, 0.999, 1.0, 2.5, 1e6], ids=lambda r: f"f0={r}F")
def test_initial_force_matches_library(fmus, kpar, ratio):
    """f0_x, f0_y: the FMU starts with force -f0 on the ground (= simulate(f0=...), any step sizes).

    Reference: ``Contact2D.simulate_path`` from the state ``(u[0], -f0)``: its sample 0 is the
    zero-length segment on which the library's kernel returns a force beyond the slip limit
    (radially for isotropic k), exactly what the FMU commits at exitInitializationMode; within
    the limit also ``Contact2D.simulate(u, f0=-f0)`` (the force-only kernel, 1e-12).
    """
    mu, n = 0.5, 10.0
    F = mu * n
    rng = np.random.default_rng(int(ratio * 1000) % 2**32)
    k = np.array([[kpar["k_xx"], kpar["k_xy"]], [kpar["k_xy"], kpar["k_yy"]]])
    c = contact.Contact2D(k, mu, n)
    u = np.cumsum(rng.normal(size=(80, 2)) * 0.7 * F / kpar["k_xx"], axis=0) + np.array([3e-6, -1e-6])
    f0 = ratio * F * np.array([np.cos(2.0), np.sin(2.0)])        # on the body
    params = dict(kpar, mu=mu, normal_load=n, f0_x=f0[0], f0_y=f0[1])
    runs = []
    for h in (1e-6, 0.01, 123.0, None):
        s = open_contact(fmus["contact"], params, u0=u[0], init=False)
        try:
            vo = s.refs("f_x", "f_y", "dissipated_energy", "w_x", "w_y")
            before = s.fmu.getReal(vo)                  # initialization mode: the same state
            s.fmu.exitInitializationMode()
            out, slipping = drive(s, u, h=h, rng=None if h else np.random.default_rng(7))
        finally:
            s.close()
        assert np.array_equal(before, out[0])
        runs.append((out, slipping))
    for out, slipping in runs[1:]:                       # rate independence
        assert np.array_equal(out, runs[0][0]) and np.array_equal(slipping, runs[0][1])
    out, slipping = runs[0]
    ref = _ref_from_state(c, u, -f0)
    assert _rel(out[:, :2], -ref.f) <= RTOL
    assert np.max(np.abs(out[:, 2] - ref.energy)) <= 1e-12 * max(np.max(ref.energy), F * 1e-12)
    assert np.max(np.abs(out[:, 3:] - ref.w)) <= 1e-12 * max(np.max(np.abs(ref.w)), 1e-300)
    assert np.array_equal(slipping, ref.slipping)
    f_start = -out[0, :2]                                # force on the ground at the start
    if ratio <= 1.0:
        assert np.array_equal(f_start, -f0) and out[0, 2] == 0.0 and not slipping[0]
        assert _rel(out[:, :2], -c.simulate(u, f0=-f0)) <= RTOL
    else:
        assert np.hypot(*f_start) == pytest.approx(F, rel=1e-14) and slipping[0]
        if kpar is K_ISO:                                # radial return, its slip dissipates
            assert f_start / F == pytest.approx(-f0 / np.hypot(*f0), abs=1e-15)
            assert out[0, 2] == pytest.approx(F * (np.hypot(*f0) - F) / kpar["k_xx"], rel=1e-12)
        assert out[0, 2] > 0.0
        assert _rel(out[:, :2], -c.simulate(u, f0=f_start)) <= RTOL
    assert np.allclose(out[0, 3:], u[0] - np.linalg.solve(k, f_start), rtol=0, atol=1e-15)


def test_initial_force_relaxed_default_is_unchanged(fmus):
    """f0 = 0 (default) and explicitly 0: bit-identical to the relaxed start (= simulate(u))."""
    u = ellipse(5e-5, 2e-5, 40)
    outs = []
    for extra in ({}, {"f0_x": 0.0, "f0_y": -0.0}):
        s = open_contact(fmus["contact"], dict(K_ISO, mu=0.5, normal_load=10.0, **extra), u0=u[0])
        try:
            outs.append(drive(s, u, h=0.1)[0])
        finally:
            s.close()
    assert np.array_equal(outs[0], outs[1])
    assert _rel(outs[0][:, :2], -contact.Contact2D(2.0e5, 0.5, 10.0).simulate(u)) <= RTOL


def test_initial_force_with_load_input(fmus):
    """normal_load as an input: the return uses mu * normal_load at the end of initialization."""
    u = ellipse(5e-5, 3e-5, 32)
    loads = np.full(len(u), 4.0)
    s = open_contact(fmus["contact_load_input"], dict(K_ISO, mu=0.5, f0_x=3.0, f0_y=0.0), u0=u[0],
                     init=False)
    try:
        s.fmu.setReal(s.refs("normal_load"), [4.0])
        s.fmu.exitInitializationMode()
        out, _ = drive(s, u, h=0.01, loads=loads)
    finally:
        s.close()
    c = contact.Contact2D(2.0e5, 0.5, 4.0)
    ref = _ref_from_state(c, u, [-3.0, 0.0])
    assert out[0, :2].tolist() == [2.0, 0.0]             # returned onto mu n = 2 N
    assert _rel(out[:, :2], -ref.f) <= RTOL


def test_zero_slip_limit_transmits_nothing(fmus):
    u = ellipse(5e-5, 3e-5, 20)
    s = open_contact(fmus["contact"], dict(K_ISO, mu=0.5, normal_load=0.0), u0=u[0])
    try:
        out, slipping = drive(s, u, h=0.01)
    finally:
        s.close()
    assert np.all(out[:, :2] == 0.0) and np.all(out[:, 2] == 0.0)
    assert np.all(slipping[1:])


@pytest.mark.parametrize("param, value, word", [
    ("mu", -0.1, "`mu`"), ("normal_load", -1.0, "`normal_load`"), ("k_xx", 0.0, "`k_xx`"),
    ("k_xy", 30.0, "`k_xy`"), ("mu", float("nan"), "`mu`"), ("k_yy", float("inf"), "`k_yy`"),
    ("f0_x", float("nan"), "`f0_x`"), ("f0_y", float("inf"), "`f0_y`"), ("f0_x", -1e308, "`f0_x`")])
def test_contact_invalid_parameter_fails_initialization(fmus, param, value, word):
    log = []
    s = open_contact(fmus["contact"], None, log=log, init=False)
    # for f0: no state to show in initialization mode either
    refuse_initialization(s, log, param, value, word, ("f_x", "f_y", "w_x") if param.startswith("f0") else ())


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


@pytest.mark.parametrize("bad", ["nan", "inf", "h0", "hneg", "hnan"])
def test_contact_bad_step_is_refused_and_state_kept(fmus, bad):
    u = ellipse(6e-5, 3e-5, 30)
    log = []
    s = open_contact(fmus["contact"], dict(mu=0.5, normal_load=10.0, k_xx=2e5, k_yy=2e5), u0=u[0], log=log)
    f = s.fmu
    vu = s.refs("u_x", "u_y")
    try:
        drive(s, u[:15], h=0.1)
        h = {"h0": 0.0, "hneg": -0.1, "hnan": float("nan")}.get(bad, 0.1)
        x = {"nan": float("nan"), "inf": float("inf")}.get(bad, float(u[15, 0]))
        words = "communicationStepSize" if bad.startswith("h") else "input `u_x` must be finite"
        # the FMU time: 14 steps of 0.1; no force for a non-finite input
        refuse_step(s, log, {"u_x": x, "u_y": u[15, 1]}, 1.4, h, words,
                    ("f_x", "f_y") if bad in ("nan", "inf") else ())
        f.setReal(vu, list(map(float, u[14])))           # back to the last committed input
        out, _ = drive(s, u[14:], h=0.1)                  # continue from the last good commit
    finally:
        s.close()
    ref = -contact.Contact2D(2e5, 0.5, 10.0).simulate(u)
    assert np.max(np.abs(out[:, :2] - ref[14:])) <= 1e-12 * np.max(np.abs(ref))


def test_slave_runs_the_native_builds_kernels():
    """One formula, one place: the slave's physics comes only from the step kernels the native
    build compiles (``contact._law_step_kernels``, ``fmu_src/native/kernels.py``), not from the
    law's own kernels or ``Contact2D`` (docs/native.md)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    library = shipped_library_imports("frictioncontact2d.py")     # with its base, contact_slave.py
    kernels = {a for m, a in library if m == "contact._law_step_kernels"}
    assert {"contact_setup", "contact_initial", "contact_eval", "contact_state_check"} <= kernels
    assert {m for m, _ in library} == {"contact._law_step_kernels", "contact.validation"}
    assert {a for m, a in library if m == "contact.validation"} == {"FrictionInputError"}
    native = (root / "fmu_src" / "native" / "kernels.py").read_text(encoding="utf-8")
    assert "import contact._law_step_kernels as L" in native
