"""The native FMUs in a C host with no Python anywhere (fmu_src/native/host/host.c).

The host (gcc, linked with libdl and libm only) runs under ``env -i``: no
libpython, no PYTHON* variable, no variable at all.  It couples both native
FMUs with the Jacobi scheme of ``oscillator.cosimulate(coupling="jacobi")``
(and of libcosim); its trajectory equals our fmpy driver's with the same
FMUs bit for bit and the pythonfmu pair's to 1e-9, and it exits 0 in 20 of
20 runs.  Under valgrind: no invalid access and no leak over 1000
instantiate/initialize/step/serialize/free cycles of each FMU.  ``host drive``
steps any one of the four FMUs as fmpy does; with Wine, the same host built
for Windows runs the win64 DLLs to 1e-12 of the linux64 libraries.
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


# ------------------------------------------------------------------ host drive: one FMU alone
DRIVE_KEYS = ["contact", "contact3d", "oscillator", "oscillator3d"]
DRIVE_H = 1.0 / 520.0                   # host.c's step


def _wine_env() -> dict:
    """Wine's environment: its prefix (``HOME``, ``WINEPREFIX``), and no debug output."""
    return {"WINEDEBUG": "-all", "HOME": os.environ.get("HOME", "/"),
            **{k: v for k, v in os.environ.items() if k == "WINEPREFIX"}}


def _drive(exe, fmu, d, steps, *, wine=None):
    """``host drive`` of ``fmu`` (unpacked into ``d``): t and its Real outputs after each step, as an
    array; its model description, the value references of its inputs and its Real output variables."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    ins = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    cmd = [str(exe), "drive", str(H.extracted(fmu, d)), md.coSimulation.modelIdentifier, md.guid, str(steps),
           ",".join(map(str, ins)), ",".join(str(v.valueReference) for v in outs)]
    proc = subprocess.run(([wine] if wine else []) + cmd, capture_output=True, text=True, timeout=600,
                          env=_wine_env() if wine else {})
    assert proc.returncode == 0, proc.stderr[-2000:]
    return np.array([[float(x) for x in line.split()] for line in proc.stdout.splitlines()]), md, ins, outs


@pytest.mark.parametrize("key", DRIVE_KEYS)
def test_drive_equals_the_same_calls_from_python(setup, key, tmp_path):
    """``host drive`` makes the calls its usage names: fmpy making them on the same FMU gets the same
    outputs bit for bit (the inputs are the same doubles: ``0.3 cos(2 pi 1.3 t + k)`` of glibc's cos)."""
    nat, exe, _ = setup
    steps = 600
    got, _, ins, outs = _drive(exe, nat[key], tmp_path / key, steps)
    outs = [v.valueReference for v in outs]
    s = H.Slave(nat[key], "drive")
    try:
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.exitInitializationMode()
        ref = []
        for i in range(steps):
            t = i * DRIVE_H
            s.fmu.setReal(ins, [0.3 * np.cos(6.283185307179586 * 1.3 * t + k) for k in range(len(ins))])
            s.fmu.doStep(t, DRIVE_H)
            ref.append([t + DRIVE_H, *s.fmu.getReal(outs)])
    finally:
        s.close()
    assert got.shape == (steps, 1 + len(outs))
    assert np.array_equal(got, np.array(ref))


@pytest.mark.slow
def test_win64_library_runs_in_wine(setup, tmp_path_factory):
    """The win64 DLLs (linked without MinGW's runtime: fmu_src/native/win64.c) in Wine, in the same
    C host built for Windows: the four FMUs step 5200 times (10 s; the 3D contact separates, sticks
    and slips) as the linux64 libraries do, and save/restore their state 200 times.

    Tolerance: the two libraries run the same kernel code and differ only in the C library's
    ``atan2``, ``hypot``, ``expm1``, ``log1p`` and ``pow`` (the Universal CRT's, Wine's, against
    glibc's; each within an ulp or two): 1e-12 of each output's largest value (measured: 2.8e-14
    absolute at most, on values up to 47).  Skipped without Wine (``apt-get install wine64``)."""
    wine = shutil.which("wine64") or shutil.which("wine")
    if wine is None:
        pytest.skip("Wine is not installed (apt-get install wine64)")
    nat, exe, _ = setup
    d = tmp_path_factory.mktemp("wine")
    win_exe = H.compile_host(d, target="x86_64-windows-gnu")
    for key in DRIVE_KEYS:
        linux, md, _, outs = _drive(exe, nat[key], d / key, 5200)
        win, _, _, _ = _drive(win_exe, nat[key], d / key, 5200, wine=wine)
        assert win.shape == linux.shape
        scale = np.abs(linux).max(axis=0)
        assert (np.abs(win - linux) <= 1e-12 * scale).all(), (key, np.abs(win - linux).max(axis=0))
        if key == "contact3d":                   # the path separates and closes the contact, and slips
            reals = [v.name for v in outs]
            load = linux[:, 1 + reals.index("normal_load")]
            assert (load == 0).any() and (load > 0).any() and linux[-1, 1 + reals.index("dissipated_energy")] > 0
        proc = subprocess.run([wine, str(win_exe), "cycles", str(d / key), md.coSimulation.modelIdentifier, md.guid,
                               "200"], capture_output=True, text=True, timeout=600, env=_wine_env())
        assert proc.returncode == 0 and proc.stdout.strip() == "200 cycles", proc.stderr[-2000:]
