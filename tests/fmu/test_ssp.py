"""YangMenq2DOF.ssp run by Open Simulation Platform's C++ master (libcosimpy).

libcosim loads the SSP file, instantiates both FMUs itself and runs its
fixed-step algorithm: every FMU steps with the inputs of the previous
communication point, then outputs are transferred (Jacobi).  Our driver's
``coupling="jacobi"`` is the same scheme, so the two must produce the same
trajectory (reference: our driver, tolerance 1e-9 relative: libcosim keeps
time in integer nanoseconds, so ``t`` differs by round-off).  The scheme is
first order, so its amplitude differs from the second-order Gauss-Seidel
driver and the library time integration by O(h): 0.4-2 % at 400 steps per
period near the resonances of Table 1 (checked to be within 3 %).
"""

from __future__ import annotations

import math
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from oscillator import ModalSystem, time_integrate
from oscillator.cosim import FMUPair, cosimulate
from _support.fmu import fmus, load_build_fmu  # noqa: F401 (session fixture)

libcosimpy = pytest.importorskip("libcosimpy")

FREQ = 1.25            # h = 1 / (1.25 * 400) = 2 ms: an integer number of nanoseconds
NPER = 400
PERIODS = 40
LOAD = 5.0


@pytest.fixture(scope="module")
def ssp(fmus, tmp_path_factory):
    return load_build_fmu().build_ssp(tmp_path_factory.mktemp("ssp"), fmus["contact"], fmus["oscillator"],
                               normal_load=LOAD, frequency=FREQ, steps_per_period=NPER)


def test_ssp_file_structure(ssp):
    with zipfile.ZipFile(ssp) as zf:
        names = zf.namelist()
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
    assert "resources/FrictionContact2D.fmu" in names and "resources/ModalOscillator2DOF.fmu" in names
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in root.iterfind(".//ssd:Connection", ns)}
    assert conns == {("oscillator", "x", "contact", "u_x"), ("oscillator", "y", "contact", "u_y"),
                     ("contact", "f_x", "oscillator", "f_x"), ("contact", "f_y", "oscillator", "f_y")}


def _libcosim_x(ssp_path):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    h_ns = round(1e9 / (FREQ * NPER))
    assert h_ns == 1e9 / (FREQ * NPER)
    ex = CosimExecution.from_ssp_file(str(ssp_path), step_size=h_ns)
    osc = ex.slave_index_from_instance_name("oscillator")
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(osc)}
    obs = CosimObserver.create_time_series()
    ex.add_observer(obs)
    obs.start_time_series(osc, refs["x"], CosimVariableType.REAL)
    obs.start_time_series(osc, refs["y"], CosimVariableType.REAL)
    n = PERIODS * NPER
    assert ex.step(n)
    first = (PERIODS - 1) * NPER
    tx = obs.time_series_real_samples(osc, refs["x"], from_step=first, sample_count=NPER)
    ty = obs.time_series_real_samples(osc, refs["y"], from_step=first, sample_count=NPER)
    t = np.array(tx[0]) * 1e-9
    return t, np.array(tx[2]), np.array(ty[2])


def test_libcosim_runs_the_ssp_and_matches_our_driver(fmus, ssp):
    t, x, y = _libcosim_x(ssp)
    h = 1.0 / (FREQ * NPER)
    assert np.allclose(t - t[0], np.arange(NPER) * h, rtol=0, atol=1e-12)
    om = 2 * math.pi * FREQ
    X = 2.0 / NPER * np.sum(x * np.exp(-1j * om * t))
    with FMUPair(fmus["contact"], fmus["oscillator"]) as pair:
        r = cosimulate(LOAD, FREQ, fmus=pair, steps_per_period=NPER, coupling="jacobi",
                       min_periods=PERIODS, max_periods=PERIODS)
        jac = cosimulate(LOAD, FREQ, fmus=pair, steps_per_period=NPER, coupling="jacobi", tol=1e-5)
        gs = cosimulate(LOAD, FREQ, fmus=pair, steps_per_period=NPER, tol=1e-5)
    assert r.cycles == PERIODS
    scale = np.max(np.abs(r.x))
    assert np.max(np.abs(x - r.x)) <= 1e-9 * scale          # the same trajectory
    assert np.max(np.abs(y - r.y)) <= 1e-9 * scale
    assert abs(abs(X) / r.amp_x - 1.0) <= 1e-9
    # the scheme, run until periodic, vs the second-order references: O(h), here 1.9 %
    # (the force lags one step: a negative damping ~ k h / 2 against the modal damping
    # 2 zeta omega m, largest near a resonance; 0.4 % at 1.3 Hz)
    ti = time_integrate(ModalSystem.yang_menq(), LOAD, FREQ)
    assert jac.success and gs.success
    assert abs(jac.amp_x / gs.amp_x - 1.0) < 3e-2
    assert abs(gs.amp_x / ti.amp_x - 1.0) < 5e-3
