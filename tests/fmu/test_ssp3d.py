"""YangMenq2DOF3D.ssp (the 3D benchmark model) run by libcosim (libcosimpy), pythonfmu and native.

The SSP binds the benchmark model (the example ``table1_3d.json``) with a
preload of 0.5 N (the FMU's default: 1 N) at 1.25 Hz (default 1.3 Hz): its
FMUs are variants starting with the bound values (the native ones from
``fmu_src.native.build.ssp_variant``).  Each test runs for both builds; the
Jacobi driver with the native pair equals the one with the pythonfmu pair to
1e-9 of max |x| (the same kernels, compiled without FMA: round-off).  libcosim's
fixed-step algorithm is the Jacobi scheme of ``oscillator.cosim.couplings``
(every FMU steps with the outputs of the previous communication point, the
contact's force read at its committed input); the reference is that scheme
driven here through fmpy in three directions, with the default FMUs and the
preload (also the oscillator's ``f_static_z``, the preload balanced at
``u = 0``) and frequency set through FMI.  Tolerance 1e-9 of max |x| (libcosim
keeps time in integer nanoseconds, 2 ms exactly, so the excitation phase
differs by round-off).  The run must open the contact (the normal load
reaches 0) and keep ``|f_t| <= mu n`` (1e-12).
"""

from __future__ import annotations

import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from _support import ssp_hosts
from _support.contact3d_fmu import fmu3d, fmus3d  # noqa: F401 (session fixtures)
from _support.fmu import Slave
from _support.native import harness

pytest.importorskip("pythonfmu")
libcosimpy = pytest.importorskip("libcosimpy")

FREQ = 1.25
NPER = 400
H = 1.0 / (FREQ * NPER)     # 2 ms: an integer number of nanoseconds
PERIODS = 3
N0 = 0.5
MU = 0.5


@pytest.fixture(scope="module")
def native3d():
    """The native 3D pair (the cached native build, fmu_src/native/harness.py) and the variant
    builder of its SSP file; skipped without the native toolchain or build for this platform."""
    pytest.importorskip("ziglang")
    from fmu_src.dist import host_platform  # lazy: fmus3d / the harness put the checkout on sys.path

    if host_platform() is None:
        pytest.skip("no native build for this platform")
    nat = harness().native_build()
    variant = harness().load_build().ssp_variant(nat["kernels"], targets=(host_platform(),))
    return {"contact": nat["contact3d"], "oscillator": nat["oscillator3d"], "variant": variant}


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def pair3d(request):
    """The 3D pair of one build (``variant``: how its SSP gets FMUs with the bound defaults)."""
    if request.param == "native":
        return request.getfixturevalue("native3d")
    return dict(request.getfixturevalue("fmus3d"), variant=None)


@pytest.fixture(scope="module")
def ssp3d(pair3d, tmp_path_factory):
    from fmu_src import ssp  # lazy: fmus3d put the checkout on sys.path

    return ssp.build_ssp3d(tmp_path_factory.mktemp("ssp3d"), pair3d["contact"], pair3d["oscillator"],
                           n0=N0, frequency=FREQ, steps_per_period=NPER, periods=PERIODS,
                           variant=pair3d["variant"])


def _jacobi(fmus3d):
    """``step_jacobi`` of oscillator/cosim/couplings.py in x, y, z.

    Returns ``x`` (steps, 3) after each step and the contact's ``f`` (steps, 3) and
    ``normal_load`` (steps,) after each step, at its committed input (what libcosim observes).
    """
    osc, con = Slave(fmus3d["oscillator"], "oscillator"), Slave(fmus3d["contact"], "contact")
    try:
        for s, params in ((osc, {"frequency": FREQ, "f_static_z": N0}), (con, {"n0": N0})):
            s.fmu.setupExperiment(startTime=0.0)
            s.fmu.enterInitializationMode()
            s.fmu.setReal(s.refs(*params), list(params.values()))
            s.fmu.exitInitializationMode()
        vfin, vx = osc.refs("f_x", "f_y", "f_z"), osc.refs("x", "y", "z")
        vu, vf, vn = con.refs("u_x", "u_y", "u_z"), con.refs("f_x", "f_y", "f_z"), con.refs("normal_load")
        fin = con.fmu.getReal(vf)
        xs, fs, ns = [], [], []
        t = 0.0
        for _ in range(PERIODS * NPER):
            osc.fmu.setReal(vfin, fin)
            osc.fmu.doStep(t, H)
            con.fmu.doStep(t, H)
            fin = con.fmu.getReal(vf)             # the force at the committed u_k
            fs.append(fin)
            ns.append(con.fmu.getReal(vn)[0])
            x = osc.fmu.getReal(vx)
            con.fmu.setReal(vu, x)
            t += H
            xs.append(x)
        return np.array(xs), np.array(fs), np.array(ns)
    finally:
        osc.close()
        con.close()


def _libcosim(ssp_path):
    series = [("oscillator", d) for d in "xyz"] + [("contact", n) for n in ("f_x", "f_y", "normal_load")]
    out = {}
    for name, (_, steps, values) in ssp_hosts.libcosim_samples(ssp_path, series, H, PERIODS * NPER,
                                                                PERIODS * NPER).items():
        assert list(steps) == list(range(len(steps))) and len(steps) >= PERIODS * NPER - 1  # s: after s steps
        out[name] = np.array(values)
    m = min(len(v) for v in out.values())
    return {k: v[:m] for k, v in out.items()}


def test_ssp3d_is_valid_with_omsimulators_annotation(ssp3d):
    ssp_hosts.check_ssd(ssp3d, 1.0 / (FREQ * NPER))


def test_ssp3d_structure(ssp3d):
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    with zipfile.ZipFile(ssp3d) as zf:
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
        assert {"resources/FrictionContact3D.fmu", "resources/ModalOscillator3D.fmu"} <= set(zf.namelist())
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in root.iterfind(".//ssd:Connection", ns)}
    assert conns == {("oscillator", d, "contact", f"u_{d}") for d in "xyz"} | {
        ("contact", f"f_{d}", "oscillator", f"f_{d}") for d in "xyz"}
    bound = {c.get("name"): {p.get("name"): float(p.find("ssv:Real", ns).get("value"))
                             for p in c.iterfind(".//ssv:Parameter", ns)} for c in root.iterfind(".//ssd:Component", ns)}
    assert bound["contact"] == {"kt_xx": 20.0, "kt_xy": 0.0, "kt_yy": 20.0, "kn": 40.0, "mu": MU, "n0": N0}
    assert bound["oscillator"]["phi_1z"] == 0.4 and bound["oscillator"]["phi_2z"] == -0.3
    assert bound["oscillator"]["frequency"] == FREQ and bound["oscillator"]["f_static_z"] == N0


def test_libcosim_runs_the_3d_benchmark(pair3d, ssp3d):
    x, f, n = _jacobi(pair3d)
    run = _libcosim(ssp3d)
    got = np.column_stack([run[d] for d in "xyz"])
    # libcosim's sample s is the state after s steps (sample 0: the start); ours k after k + 1
    m = len(got) - 1
    assert np.abs(got[1:] - x[:m]).max() <= 1e-9 * np.abs(x).max()
    assert np.abs(run["normal_load"][1:] - n[:m]).max() <= 1e-9 * n.max()
    assert np.abs(run["f_x"][1:] - f[:m, 0]).max() <= 1e-9 * np.abs(f[:, 0]).max()
    assert n.min() == 0.0 and n.max() > N0                  # the contact opens and presses
    ft = np.hypot(f[:, 0], f[:, 1])
    assert np.all(ft <= MU * n * (1 + 1e-12) + 1e-300)
    assert np.all(f[:, 2] == -n)


def test_native_pair_runs_as_the_pythonfmu_pair(fmus3d, native3d):
    """The Jacobi driver with the native 3D pair against the pythonfmu pair: 1e-9 of max |x|, |f|
    (the same kernels; the native ones compiled for a generic CPU without FMA: round-off)."""
    x, f, n = _jacobi(fmus3d)
    xn, fn, nn = _jacobi(native3d)
    assert np.abs(xn - x).max() <= 1e-9 * np.abs(x).max()
    assert np.abs(fn - f).max() <= 1e-9 * np.abs(f).max()
    assert np.abs(nn - n).max() <= 1e-9 * n.max()
