"""``oscillator.cosim.cosimulate3d``: the 3D benchmark model co-simulated with the 3D FMU pair.

Reference: ``oscillator.time_integrate_contacts`` on the same model
(the example ``table1_3d.json``), an independent integrator (central
differences on the modal equations, the contact updated by the library's
``Contact3D`` kernels).  Both are converged in the step at these settings
(measured: co-simulation 400 -> 1600 steps per period changes amp_x by 2e-5,
time integration 1024 -> 4096 by 2e-5), and they agree to 2e-5 (amp_x) and
1e-4 (amp_y) at 1 Hz; the tolerance 1e-3 leaves room for the different
periodicity tests.  At 1 Hz with n0 = 1 N the contact is open about 46 % of
the cycle.
"""

from __future__ import annotations

import pytest

from _support.contact3d_fmu import fmu3d, fmus3d  # noqa: F401 (session fixtures)
from contact import FrictionInputError
from oscillator import ModalSystem, time_integrate_contacts
from oscillator.cosim.master import cosimulate3d
from oscillator.model.system import load_modal_model
from oscillator.model.examples import example_path

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

MODEL = example_path("table1_3d.json")


def test_matches_time_integration_with_the_contact_opening(fmus3d):
    """Gauss-Seidel (second order); the first-order Jacobi scheme is 4.7 % off in amp_y here at 400
    steps per period (measured) and is checked against libcosim in tests/fmu/test_ssp3d.py."""
    system = load_modal_model(MODEL)
    r = cosimulate3d(1.0, system=system, contact_fmu=fmus3d["contact"], oscillator_fmu=fmus3d["oscillator"],
                     steps_per_period=400, tol=1e-7, max_periods=400)
    ti = time_integrate_contacts(system, None, 1.0, steps_per_period=1024, tol=1e-9)
    assert r.success and ti.success and r.coupling == "gauss-seidel"
    assert 0.3 < r.open_fraction < 0.6
    assert abs(r.amp_x - ti.amp_x) <= 1e-3 * ti.amp_x
    assert abs(r.amp_y - ti.amp_y) <= 1e-3 * ti.amp_y
    assert (abs(r.f[:, :2]).max(axis=0) <= 0.5 * r.f[:, 2].max() * (1 + 1e-12)).all()


def test_refuses_a_2d_system(fmus3d):
    with pytest.raises(FrictionInputError, match="one 3D contact"):
        cosimulate3d(1.0, system=ModalSystem.yang_menq(), contact=5.0, contact_fmu=fmus3d["contact"],
                     oscillator_fmu=fmus3d["oscillator"])
