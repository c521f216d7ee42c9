"""The fmpy co-simulation driver (oscillator/cosim.py) and ``frictionfmu cosim``.

Reference values: the library's direct time integration
(``oscillator.time_integrate``, central differences with the exact contact,
1024 steps per period, amplitude error about 1e-5): at 400 steps per period
the co-simulation's x amplitude must agree within 0.5 % (measured: below
0.12 % across 0.8-1.7 Hz for n = 1, 5 and 15 N, see docs/fmu.md).  The
periodicity tolerance 1e-4 bounds the transient's contribution to about
1e-4 relative.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from oscillator import ModalSystem, TimeIntResult, time_integrate
from oscillator.cosim import CosimResult, FMUPair, cosimulate
from test_fmu_contact import fmus  # noqa: F401 (session fixture)

SYSTEM = ModalSystem.yang_menq()


@pytest.fixture(scope="module")
def pair(fmus):
    with FMUPair(fmus["contact"], fmus["oscillator"]) as p:
        yield p


@pytest.mark.parametrize("freq", [0.8, 1.1, 1.3, 1.45, 1.7])
def test_agrees_with_library_time_integration(pair, freq):
    ti = time_integrate(SYSTEM, 5.0, freq)
    r = cosimulate(5.0, freq, fmus=pair, steps_per_period=400, tol=1e-4)
    assert r.success, r.message
    assert abs(r.amp_x / ti.amp_x - 1.0) < 5e-3
    assert abs(r.amp_y / ti.amp_y - 1.0) < 5e-3
    assert abs(r.energy_per_cycle - ti.energy_per_cycle) <= 1e-2 * max(ti.energy_per_cycle, 1e-3)


def test_result_mirrors_time_integration_fields(pair):
    r = cosimulate(1.0, 1.3, fmus=pair, steps_per_period=200, tol=1e-4)
    assert isinstance(r, CosimResult) and isinstance(r, TimeIntResult)
    ti = time_integrate(SYSTEM, 1.0, 1.3, steps_per_period=200, tol=1e-4)
    assert set(ti.to_dict()) <= set(r.to_dict())
    assert r.x.shape == ti.x.shape and r.f.shape == ti.f.shape and r.q.shape == ti.q.shape
    assert r.steps == r.cycles * 200 and r.step_size == pytest.approx(1 / (1.3 * 200))
    # energy balance of the periodic state: excitation work = damping + friction (O(h^2))
    assert r.work_in == pytest.approx(r.energy_damping + r.energy_per_cycle, rel=2e-3)
    # q recovered from (x, y) reproduces the contact motion
    assert np.allclose(r.q @ SYSTEM.mode_shape[:, 0], r.x, rtol=0, atol=1e-12)


def test_iterative_coupling_with_rollback(pair):
    ti = time_integrate(SYSTEM, 5.0, 1.3)
    r = cosimulate(5.0, 1.3, fmus=pair, steps_per_period=400, tol=1e-4, iterate=True)
    assert r.success and r.coupling == "gauss-seidel-iterative"
    assert r.max_iterations_used >= 2 and r.iterations > r.steps    # rollbacks happened
    assert abs(r.amp_x / ti.amp_x - 1.0) < 5e-3


def test_jacobi_is_first_order(pair):
    """Jacobi (libcosim's scheme) sees the force one step late: O(h), error halves with h."""
    ti = time_integrate(SYSTEM, 5.0, 1.3)
    e = []
    for n in (200, 400):
        r = cosimulate(5.0, 1.3, fmus=pair, steps_per_period=n, tol=1e-4, coupling="jacobi")
        e.append(r.amp_x / ti.amp_x - 1.0)
    assert 1.5 < e[0] / e[1] < 3.0         # first order: 2 (measured 2.35, transients included)
    assert abs(e[1]) < 1e-2


def test_bad_arguments(pair):
    from contact import FrictionInputError

    with pytest.raises(FrictionInputError, match="normal_load"):
        cosimulate("stuck", 1.3, fmus=pair)
    with pytest.raises(FrictionInputError, match="freq_hz"):
        cosimulate(5.0, 0.0, fmus=pair)
    with pytest.raises(FrictionInputError, match="coupling"):
        cosimulate(5.0, 1.3, fmus=pair, coupling="magic")
    with pytest.raises(FrictionInputError, match="not found"):
        cosimulate(5.0, 1.3, contact_fmu="/nonexistent/FrictionContact2D.fmu")


def _cli(monkeypatch, capsys, argv):
    import contact.cli as cli

    if "oscillator._cli_cosim" not in cli.EXTENSIONS:
        monkeypatch.setattr(cli, "EXTENSIONS", tuple(cli.EXTENSIONS) + ("oscillator._cli_cosim",))
    rc = cli.main(argv)
    return rc, capsys.readouterr()


def test_cli_json(fmus, monkeypatch, capsys):
    rc, cap = _cli(monkeypatch, capsys, ["cosim", "--normal-load", "5", "--freq", "1.3", "--json",
                                         "--tol", "1e-4", "--contact-fmu", str(fmus["contact"]),
                                         "--oscillator-fmu", str(fmus["oscillator"])])
    assert rc == 0, cap.err
    lines = cap.out.strip().splitlines()
    assert len(lines) == 1
    d = json.loads(lines[0])
    for key in ("amp_x", "amp_y", "aspect_ratio", "steps", "step_size", "success", "cycles"):
        assert key in d
    assert d["step_size"] == pytest.approx(1 / (1.3 * 400))
    assert d["amp_x"] == pytest.approx(time_integrate(SYSTEM, 5.0, 1.3).amp_x, rel=5e-3)


def test_cli_errors(fmus, monkeypatch, capsys, tmp_path):
    rc, cap = _cli(monkeypatch, capsys, ["cosim", "--normal-load", "-1", "--freq", "1.3", "--json",
                                         "--contact-fmu", str(fmus["contact"]),
                                         "--oscillator-fmu", str(fmus["oscillator"])])
    assert rc == 2 and "normal_load" in json.loads(cap.out)["error"]
    rc, cap = _cli(monkeypatch, capsys, ["cosim", "--normal-load", "5", "--freq", "1.3", "--json",
                                         "--contact-fmu", str(tmp_path / "missing.fmu"),
                                         "--oscillator-fmu", str(fmus["oscillator"])])
    assert rc == 2 and "build_fmu.py" in json.loads(cap.out)["error"]
