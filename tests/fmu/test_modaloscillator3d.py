"""ModalOscillator3D.fmu (pythonfmu): Table 1's 2DOF with a normal direction, checked against the 2D FMU.

Reference: ``ModalOscillator2DOF.fmu`` of the same build (the same exact
propagator, but in physical directions instead of modal coordinates), on the
same force history: with ``phi_rz = 0`` and ``f_z = 0`` the x, y motion must
agree, and with the 2D model's ``y`` direction moved to ``z`` (``phi_ry ->
phi_rz``, ``f_y -> f_z``) the z motion must equal the 2D model's y motion.
Tolerance 1e-12 of the largest value: the two evaluate the same exact maps
in a different order (round-off).  ``ModalPropagator`` itself is tested
against scipy and mpmath in ``tests/oscillator/model/``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from _support.fmu import Slave, load_state, session_build, state_bytes

pytest.importorskip("pythonfmu")
fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402

from oscillator.model.examples import EXAMPLES_DIR

TOL = 1e-12


@pytest.fixture(scope="module")
def osc(tmp_path_factory):
    """The two oscillators of the session's pythonfmu build (one build)."""
    build = session_build(tmp_path_factory)
    return {"3d": build["oscillator3d"], "2d": build["oscillator"]}


def _run(path, params, forces, h, inputs, outputs, hold=1, log=None):
    s = Slave(Path(path), "osc", log)
    f = s.fmu
    try:
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        if params:
            f.setReal(s.refs(*params), [float(v) for v in params.values()])
        f.setInteger(s.refs("input_hold"), [hold])
        f.exitInitializationMode()
        out = [f.getReal(s.refs(*outputs))]
        t = 0.0
        for i in range(len(h)):
            f.setReal(s.refs(*inputs), [float(x) for x in forces[i]])
            f.doStep(t, float(h[i]))
            t += float(h[i])
            out.append(f.getReal(s.refs(*outputs)))
        return np.array(out)
    finally:
        s.close()


def _dev(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("hold", [1, 0])
def test_matches_the_2d_oscillator(osc, hold):
    rng = np.random.default_rng(5)
    n = 300
    h = np.where(rng.random(n) < 0.7, 1.0 / (1.3 * 400), rng.uniform(1e-3, 0.05, n))
    f2 = np.column_stack([np.sin(np.arange(n) * 0.05), 0.5 * np.cos(np.arange(n) * 0.07)]) * 0.4
    init = dict(q0_1=0.01, qd0_2=-0.02, frequency=1.05, alpha_2=30.0)
    ref = _run(osc["2d"], init, f2, h, ("f_x", "f_y"), ("x", "y", "v_x", "v_y"), hold)
    # the 2D model in x, y (no normal direction)
    out = _run(osc["3d"], dict(init, phi_1z=0.0, phi_2z=0.0), np.column_stack([f2, np.zeros(n)]), h,
               ("f_x", "f_y", "f_z"), ("x", "y", "z", "v_x", "v_y", "v_z"), hold)
    assert _dev(out[:, [0, 1, 3, 4]], ref) <= TOL
    assert np.all(out[:, [2, 5]] == 0.0)
    # its y direction moved to z
    out = _run(osc["3d"], dict(init, phi_1y=0.0, phi_2y=0.0, phi_1z=1.0, phi_2z=-1.0),
               np.column_stack([f2[:, 0], np.zeros(n), f2[:, 1]]), h, ("f_x", "f_y", "f_z"),
               ("x", "z", "v_x", "v_z", "y", "v_y"), hold)
    assert _dev(out[:, :4], ref) <= TOL
    assert np.all(out[:, 4:] == 0.0)


def test_defaults_are_the_benchmark_model(osc):
    """Mode shapes of the example table1_3d_modes.csv: (1, 1, 0.4) and (1, -1, -0.3)."""
    s = Slave(Path(osc["3d"]), "osc")
    try:
        assert s.fmu.getReal(s.refs("phi_1x", "phi_1y", "phi_1z", "phi_2x", "phi_2y", "phi_2z")) == \
            [1.0, 1.0, 0.4, 1.0, -1.0, -0.3]
    finally:
        s.close()
    text = (EXAMPLES_DIR / "table1_3d_modes.csv").read_text().splitlines()
    rows = [r.split(",") for r in text if r and not r.startswith("#")][1:]
    assert [[float(v) for v in r[-3:]] for r in rows] == [[1.0, 1.0, 0.4], [1.0, -1.0, -0.3]]


def test_state_round_trip_and_invalid_parameter(osc):
    n = 120
    h = np.full(n, 0.01)
    f = np.column_stack([np.sin(np.arange(n) * 0.1), np.zeros(n), 0.3 * np.cos(np.arange(n) * 0.1)])
    outs = ("x", "y", "z", "v_x", "v_y", "v_z")
    ref = _run(osc["3d"], None, f, h, ("f_x", "f_y", "f_z"), outs)
    a, b = Slave(Path(osc["3d"]), "a"), Slave(Path(osc["3d"]), "b")
    try:
        for s in (a, b):
            s.fmu.setupExperiment(startTime=0.0)
            s.fmu.enterInitializationMode()
            s.fmu.exitInitializationMode()
        t = 0.0
        for i in range(60):
            a.fmu.setReal(a.refs("f_x", "f_y", "f_z"), list(map(float, f[i])))
            a.fmu.doStep(t, 0.01)
            t += 0.01
        load_state(b.fmu, state_bytes(a.fmu))
        # the restored motion at once (up to e02c0aa this oscillator, unlike the 2D one, kept
        # showing its outputs from before fmi2SetFMUstate until the next step)
        assert np.array_equal(np.array(b.fmu.getReal(b.refs(*outs))), ref[60])
        got = []
        for i in range(60, n):
            b.fmu.setReal(b.refs("f_x", "f_y", "f_z"), list(map(float, f[i])))
            b.fmu.doStep(t, 0.01)
            t += 0.01
            got.append(b.fmu.getReal(b.refs(*outs)))
        assert np.array_equal(np.array(got), ref[61:])
    finally:
        a.close()
        b.close()
    log = []
    with pytest.raises(FMICallException):
        _run(osc["3d"], {"phi_2z": math.nan}, f[:1], h[:1], ("f_x", "f_y", "f_z"), outs, log=log)
    assert any("`phi_2z`" in m for _, m in log), log
