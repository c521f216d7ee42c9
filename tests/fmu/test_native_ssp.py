"""The native pair in system simulators: libcosim (libcosimpy) and ecos (ecospy's C++ CLI).

libcosim runs an SSP of the native FMUs (``build_fmu.build_ssp``, the
structure of ``dist/native/YangMenq2DOF.ssp``) with its fixed-step (Jacobi)
algorithm; its trajectory matches our driver's ``coupling="jacobi"`` with
the same FMUs and with the pythonfmu pair to 1e-9 (libcosim keeps time in
integer nanoseconds: 1.25 Hz at 400 steps per period is exactly 2 ms).
Where ecospy's ``ecos`` binary runs (Debian's libtbb12), it simulates the SSP
with an empty environment (exit 0) and writes the same trajectory (its CSV
keeps 6 decimals).  ecos applies only the parameter set named with
``--parameterSet`` (here the oscillator's); the contact's set equals the
contact FMU's defaults at 5 N, so the run is the same system.
"""

from __future__ import annotations

import csv
import importlib.util
import math
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ziglang")

import oscillator  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
FREQ, NPER, PERIODS, LOAD = 1.25, 400, 40, 5.0


def _harness():
    name = "frictionfmu_native_harness"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "fmu_src" / "native" / "harness.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


H = _harness()


@pytest.fixture(scope="module")
def nat():
    return H.native_build()


@pytest.fixture(scope="module")
def ssp(nat, tmp_path_factory):
    bf = H.load_build()._load_build_fmu()
    return bf.build_ssp(tmp_path_factory.mktemp("native_ssp"), nat["contact"], nat["oscillator"],
                        normal_load=LOAD, frequency=FREQ, steps_per_period=NPER)


@pytest.fixture(scope="module")
def jacobi(nat):
    kw = dict(coupling="jacobi", steps_per_period=NPER, min_periods=PERIODS, max_periods=PERIODS)
    native = oscillator.cosimulate(LOAD, FREQ, contact_fmu=nat["contact"], oscillator_fmu=nat["oscillator"], **kw)
    python = oscillator.cosimulate(LOAD, FREQ, contact_fmu=nat["pythonfmu_contact"],
                                   oscillator_fmu=nat["pythonfmu_oscillator"], **kw)
    return native, python


def _libcosim(ssp_path):
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    h_ns = round(1e9 / (FREQ * NPER))
    ex = CosimExecution.from_ssp_file(str(ssp_path), step_size=h_ns)
    osc = ex.slave_index_from_instance_name("oscillator")
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(osc)}
    obs = CosimObserver.create_time_series()
    ex.add_observer(obs)
    for name in ("x", "y"):
        obs.start_time_series(osc, refs[name], CosimVariableType.REAL)
    assert ex.step(PERIODS * NPER)
    first = (PERIODS - 1) * NPER
    series = [obs.time_series_real_samples(osc, refs[n], from_step=first, sample_count=NPER) for n in ("x", "y")]
    return np.array(series[0][0]) * 1e-9, np.array(series[0][2]), np.array(series[1][2])


def test_libcosim_runs_the_native_ssp_and_matches_our_jacobi_coupling(ssp, jacobi):
    native, python = jacobi
    t, x, y = _libcosim(ssp)
    h = 1.0 / (FREQ * NPER)
    assert np.allclose(t - t[0], np.arange(NPER) * h, rtol=0, atol=1e-12)
    for ref in (native, python):
        scale = np.abs(ref.x).max()
        assert np.abs(x - ref.x).max() <= 1e-9 * scale
        assert np.abs(y - ref.y).max() <= 1e-9 * scale
    om = 2 * math.pi * FREQ
    assert abs(abs(2.0 / NPER * np.sum(x * np.exp(-1j * om * t))) / native.amp_x - 1.0) <= 1e-9


def _ecos(tmp_path):
    try:
        import ecospy  # noqa: F401
    except OSError as exc:                       # its library needs libtbb.so.12 (Debian: libtbb12)
        pytest.skip(f"ecospy does not load: {exc}")
    except ImportError:
        pytest.skip("ecospy is not installed")
    src = Path(importlib.util.find_spec("ecospy").origin).parent / "binaries"
    exe = src / "ecos"
    if not exe.is_file():
        pytest.skip("ecospy ships no ecos binary for this platform")
    if not os.access(exe, os.X_OK):              # the wheel ships it without the executable bit
        shutil.copytree(src, tmp_path / "ecos-bin")
        exe = tmp_path / "ecos-bin" / "ecos"
        exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return exe


def test_ecos_runs_the_native_ssp_without_python_environment(ssp, jacobi, tmp_path):
    exe = _ecos(tmp_path)
    run = tmp_path / "run"
    run.mkdir()
    h = 1.0 / (FREQ * NPER)
    stop = PERIODS / FREQ
    # ecos applies one named parameter set (to the component that has it): the oscillator's
    # (frequency); the contact's set holds its defaults (k = 20 N/m, mu = 0.5, n = 5 N)
    proc = subprocess.run([str(exe), "simulate", "--path", str(ssp), "--stopTime", repr(stop),
                           "--stepSize", repr(h), "--noParallel", "--parameterSet", "oscillator_parameters"],
                          capture_output=True, text=True, cwd=run, env={}, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    (out,) = run.glob("*.csv")
    with out.open() as fh:
        rows = list(csv.reader(fh))
    head = [c.strip() for c in rows[0]]
    data = np.array([[float(c) for c in r] for r in rows[1:]])
    x = data[:, head.index("oscillator::x[REAL]")]
    t = data[:, head.index("time")]
    assert data[0, head.index("oscillator::frequency[REAL]")] == FREQ
    assert data[0, head.index("contact::normal_load[REAL]")] == LOAD
    native, _ = jacobi
    last = x[(PERIODS - 1) * NPER:PERIODS * NPER]
    assert np.allclose(t[(PERIODS - 1) * NPER:PERIODS * NPER], native.t + (PERIODS - 1) / FREQ, atol=1e-9)
    assert np.abs(last - native.x).max() <= 1e-6          # the CSV's 6 decimals
