"""The native FMUs in a C host with no Python anywhere (fmu_src/native/host/host.c).

The host (gcc, linked with libdl and libm only) runs under ``env -i``: no
libpython, no PYTHON* variable, no variable at all.  It couples both native
FMUs with the Jacobi scheme of ``oscillator.cosimulate(coupling="jacobi")``
(and of libcosim); its trajectory equals our fmpy driver's with the same
FMUs bit for bit and the pythonfmu pair's to 1e-9, and it exits 0 in 20 of
20 runs.  Under valgrind: no invalid access and no leak over 1000
instantiate/initialize/step/serialize/free cycles of each FMU.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ziglang")

import oscillator  # noqa: E402

from _support.native import harness  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
LOAD, FREQ, NPER, PERIODS = 5.0, 1.3, 400, 5
H = harness()


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    if not (shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")):
        pytest.skip("no C compiler")
    nat = H.native_build()
    d = tmp_path_factory.mktemp("native_host")
    exe = H.compile_host(d)
    fmus = {}
    for key, model in (("contact", "FrictionContact2D"), ("oscillator", "ModalOscillator2DOF")):
        fmus[key] = (str(H.extracted(nat[key], d / key)), model, H.guid(nat[key]))
    return nat, exe, fmus


def _cosim_args(fmus):
    return ["cosim", *fmus["contact"], *fmus["oscillator"], repr(LOAD), repr(FREQ), str(NPER), str(PERIODS)]


def _run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, env={}, **kw)


def test_host_uses_the_value_references_of_the_model_descriptions(setup):
    nat, _, _ = setup
    from fmpy import read_model_description

    c = {v.name: v.valueReference for v in read_model_description(str(nat["contact"])).modelVariables}
    o = {v.name: v.valueReference for v in read_model_description(str(nat["oscillator"])).modelVariables}
    text = (ROOT / "fmu_src" / "native" / "host" / "host.c").read_text()
    assert f"C_UX = {c['u_x']}, C_UY = {c['u_y']}, C_FX = {c['f_x']}, C_FY = {c['f_y']}, C_E = " \
           f"{c['dissipated_energy']}, C_KXX = {c['k_xx']}, C_KXY = {c['k_xy']}, C_KYY = {c['k_yy']}, " \
           f"C_MU = {c['mu']}, C_N = {c['normal_load']}" in text
    assert f"O_FX = {o['f_x']}, O_FY = {o['f_y']}, O_X = {o['x']}, O_Y = {o['y']}, O_VX = {o['v_x']}, " \
           f"O_VY = {o['v_y']}, O_FREQ = {o['frequency']}, O_HOLD = {o['input_hold']}" in text


def test_host_has_no_python(setup):
    _, exe, _ = setup
    out = subprocess.run(["ldd", str(exe)], capture_output=True, text=True).stdout if shutil.which("ldd") else ""
    assert "python" not in out.lower()


def test_c_host_cosimulation_matches_our_driver(setup):
    nat, exe, fmus = setup
    proc = _run([str(exe), *_cosim_args(fmus)], timeout=120)
    assert proc.returncode == 0, proc.stderr
    host = np.array([[float(x) for x in line.split()] for line in proc.stdout.splitlines()])
    assert host.shape == (NPER, 8)
    same = oscillator.cosimulate(LOAD, FREQ, contact_fmu=nat["contact"], oscillator_fmu=nat["oscillator"],
                                 coupling="jacobi", steps_per_period=NPER, min_periods=PERIODS,
                                 max_periods=PERIODS)
    assert same.cycles == PERIODS
    ours = np.column_stack([same.x, same.y, same.f])
    assert np.array_equal(host[:, [1, 2, 5, 6]], ours)                 # the same FMUs: bit for bit
    py = oscillator.cosimulate(LOAD, FREQ, contact_fmu=nat["pythonfmu_contact"],
                               oscillator_fmu=nat["pythonfmu_oscillator"], coupling="jacobi",
                               steps_per_period=NPER, min_periods=PERIODS, max_periods=PERIODS)
    ref = np.column_stack([py.x, py.y, py.f])
    assert np.abs(host[:, [1, 2, 5, 6]] - ref).max(axis=0).max() <= 1e-9 * np.abs(ref).max()
    assert np.allclose(host[:, 0], py.t + (PERIODS - 1) / FREQ, rtol=0, atol=1e-12)


def test_c_host_exits_cleanly_20_of_20(setup):
    _, exe, fmus = setup
    outs = set()
    for _ in range(20):
        proc = _run([str(exe), *_cosim_args(fmus)], timeout=120)
        assert proc.returncode == 0 and proc.stderr == "", proc.stderr
        outs.add(proc.stdout)
    assert len(outs) == 1


def test_instantiate_free_cycles_under_valgrind(setup):
    _, exe, fmus = setup
    vg = shutil.which("valgrind")
    if vg is None:
        pytest.skip("valgrind is not installed")
    for key in ("contact", "oscillator"):
        proc = subprocess.run([vg, "--error-exitcode=99", "--leak-check=full",
                               "--show-leak-kinds=definite,indirect,possible",
                               "--errors-for-leak-kinds=definite,indirect,possible", str(exe), "cycles",
                               *fmus[key], "1000"], capture_output=True, text=True, timeout=600, env={})
        assert proc.returncode == 0, proc.stderr[-3000:]
        assert "ERROR SUMMARY: 0 errors" in proc.stderr, proc.stderr[-3000:]
        assert "definitely lost" not in proc.stderr or "definitely lost: 0 bytes" in proc.stderr
        assert proc.stdout.strip() == "1000 cycles"


def test_cosimulation_under_valgrind(setup):
    _, exe, fmus = setup
    vg = shutil.which("valgrind")
    if vg is None:
        pytest.skip("valgrind is not installed")
    args = _cosim_args(fmus)
    args[-1] = "1"
    proc = subprocess.run([vg, "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite",
                           str(exe), *args], capture_output=True, text=True, timeout=600, env={})
    assert proc.returncode == 0 and "ERROR SUMMARY: 0 errors" in proc.stderr, proc.stderr[-3000:]
