"""FrictionContact2D.fmu driven by fmpy, checked against the contact library.

Reference values: ``contact.Contact2D.simulate`` / ``simulate_path`` on the
same sampled path (an independent code path: the library's whole-path
kernel call); the FMU must reproduce them to 1e-12 relative (both run the
same arithmetic, the tolerance allows for the energy's product form).
The FMUs are built once per session into pytest's temporary folder.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import contact

ROOT = Path(__file__).resolve().parents[1]
fmpy = pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")

RTOL = 1e-12


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """Build the FMUs once per session (shared with the other test_fmu_* modules)."""
    base = tmp_path_factory.getbasetemp()
    os.environ.setdefault("FRICTIONFMU_CACHE_DIR", str(base / "frictionfmu-cache"))
    sys.path.insert(0, str(ROOT))
    try:
        import build_fmu
    finally:
        sys.path.remove(str(ROOT))
    return build_fmu.build_cached(base)


def open_contact(path, params=None, u0=(0.0, 0.0), log=None, init=True):
    from oscillator.cosim import _Slave

    s = _Slave(Path(path), "contact", log)
    f = s.fmu
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    if params:
        f.setReal(s.refs(*params), [float(v) for v in params.values()])
    f.setReal(s.refs("u_x", "u_y"), list(map(float, u0)))
    if init:
        f.exitInitializationMode()
    return s


def drive(s, u, h=None, loads=None, rng=None):
    """Feed samples u[1:], return the outputs at every sample (feedthrough, then doStep)."""
    f = s.fmu
    vu = s.refs("u_x", "u_y")
    vo = s.refs("f_x", "f_y", "dissipated_energy", "w_x", "w_y")
    vs = s.refs("slipping")
    out = [f.getReal(vo)]
    slip = [f.getBoolean(vs)[0]]
    t = 0.0
    for i in range(1, len(u)):
        f.setReal(vu, [float(u[i, 0]), float(u[i, 1])])
        if loads is not None:
            f.setReal(s.refs("normal_load"), [float(loads[i])])
        out.append(f.getReal(vo))
        slip.append(f.getBoolean(vs)[0])
        step = h if rng is None else float(rng.uniform(1e-4, 1.0))
        f.doStep(t, step)
        t += step
    return np.array(out), np.array(slip, dtype=bool)


def ellipse(a, b, n_per, cycles=2.0, phase=0.3):
    th = np.linspace(0.0, 2 * np.pi * cycles, int(n_per * cycles) + 1) + phase
    return np.column_stack([a * np.cos(th), b * np.sin(th)])


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


K_ISO = {"k_xx": 2.0e5, "k_xy": 0.0, "k_yy": 2.0e5}
K_ANISO = {"k_xx": 2.0e5, "k_xy": 5.0e4, "k_yy": 1.0e5}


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


@pytest.mark.parametrize("key", ["contact", "oscillator", "contact_load_input"])
def test_validate_fmu_reports_no_problem(fmus, key):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[key])) == []


def test_model_description_is_complete(fmus):
    with zipfile.ZipFile(fmus["contact"]) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    cs = root.find("CoSimulation").attrib
    assert cs["canGetAndSetFMUstate"] == "true" and cs["canSerializeFMUstate"] == "true"
    assert cs["canInterpolateInputs"] == "false" and cs["canHandleVariableCommunicationStepSize"] == "true"
    assert root.find("DefaultExperiment") is not None
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    assert {"m", "N", "N/m", "J", "1"} <= units
    sv = {v.get("name"): v for v in root.find("ModelVariables")}
    assert all(v.get("description") for v in sv.values())
    assert sv["mu"][0].get("min") == "0" and sv["k_xx"][0].get("unit") == "N/m"
    index = {name: str(i + 1) for i, name in enumerate(sv)}
    outs = {u.get("index"): u.get("dependencies").split() for u in root.find("ModelStructure/Outputs")}
    assert outs[index["f_x"]] == [index["u_x"], index["u_y"]]
    init = {u.get("index"): u.get("dependencies").split() for u in root.find("ModelStructure/InitialUnknowns")}
    # FMI 2.0: the knowns of InitialUnknowns are the inputs and the variables with initial="exact"
    knowns = sorted(int(index[p]) for p in ("k_xx", "k_xy", "k_yy", "mu", "normal_load", "f0_x", "f0_y"))
    assert [int(i) for i in init[index["f_x"]]] == knowns
    assert [int(i) for i in init[index["w_x"]]] == sorted(knowns + [int(index["u_x"])])
    assert sv["f0_x"].get("causality") == "parameter" and sv["f0_y"][0].get("unit") == "N"
    assert sv["f0_x"].get("variability") == "fixed" and sv["f0_x"][0].get("start") == "0"
    with zipfile.ZipFile(fmus["oscillator"]) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    sv = [v.get("name") for v in root.find("ModelVariables")]
    for u in root.find("ModelStructure/Outputs"):
        assert u.get("dependencies") == ""       # no direct feedthrough
    assert {"x", "y", "v_x", "v_y"} <= set(sv)


_TWO_FMUS = textwrap.dedent("""
    import json, os, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    slaves = []
    for path in sys.argv[1:3]:
        md = read_model_description(path)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="i")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0); fmu.enterInitializationMode(); fmu.exitInitializationMode()
        slaves.append((fmu, {v.name: v.valueReference for v in md.modelVariables}))
    (a, va), (b, vb) = slaves
    a.setReal([va["u_x"]], [0.2]); f = a.getReal([va["f_x"]])[0]
    pk = sorted({m.split(".")[0] for m in sys.modules
                 if m.startswith("_frictionfmu_") and not m.endswith("_slave")})
    loaded = {p: os.path.dirname(sys.modules[p].__file__) for p in pk}
    print(json.dumps({"f": f, "packages": pk, "loaded": loaded,
                      "contact_in_modules": "contact" in sys.modules,
                      "scipy_linalg": "scipy.linalg" in sys.modules,
                      "pythonfmu": "pythonfmu" in sys.modules}))
    for fmu, _ in slaves:
        fmu.terminate(); fmu.freeInstance()
""")


def _run_two(fmus, cache, env_extra=None):
    env = dict(os.environ, FRICTIONFMU_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    env.update(env_extra or {})
    return subprocess.Popen([sys.executable, "-c", _TWO_FMUS, str(fmus["contact"]), str(fmus["oscillator"])],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=str(ROOT))


def test_unique_modules_and_cache_outside_extraction(fmus, tmp_path):
    """Both FMUs in one process: private packages only, loaded from the per-user cache copy."""
    import json

    cache = tmp_path / "cache"
    p = _run_two(fmus, cache)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    d = json.loads(out.strip().splitlines()[-1])
    assert d["f"] == pytest.approx(-0.5 * 5.0)       # slipping at mu*n (paper's k = 20 N/m)
    assert len(d["packages"]) == 2 and all("_fc2d_" in q or "_mo2d_" in q for q in d["packages"])
    assert not d["contact_in_modules"] and not d["pythonfmu"]
    for where in d["loaded"].values():
        assert Path(where).parent == cache
    nbi = list(cache.rglob("*.nbi"))
    assert nbi, "no Numba cache index in the cache folder"


def test_concurrent_first_start(fmus, tmp_path):
    """Several processes starting at once on an empty cache all succeed (atomic copy, Numba cache)."""
    import json

    cache = tmp_path / "cache"
    procs = [_run_two(fmus, cache) for _ in range(3)]
    results = [p.communicate(timeout=600) for p in procs]
    for p, (out, err) in zip(procs, results):
        assert p.returncode == 0, err
        assert json.loads(out.strip().splitlines()[-1])["f"] == pytest.approx(-2.5)
    assert not [q for q in cache.iterdir() if q.name.startswith(".")]   # no temporary leftovers
