"""The FE benchmark structure (issue 20): the FE model against closed forms, the reduced model's
linear limits against the full FE model, the interface, the input checks.

Reference values and tolerances:

* cantilever bending frequencies ``f_n = (beta_n L)^2 / (2 pi L^2) sqrt(EI / (rho A))`` with
  ``beta_n L`` the roots of ``1 + cos cosh = 0`` (closed form, :data:`CANTILEVER_BETA_L`); the
  Euler-Bernoulli element with consistent mass converges as ``le^4``: measured 1.0e-8, 4.1e-7,
  3.0e-6, 1.0e-5 (lateral, modes 1-4) on the default mesh, bound 3e-5, and halving the element
  size divides the error by more than 8 (``le^4``: 16);
* the axial and torsional quarter-wave frequencies ``sqrt(E / rho) / (4 L)`` and
  ``sqrt(G J / (rho I_p)) / (4 L)`` (closed form); the linear rod element with consistent mass
  converges as ``le^2`` (about ``(k le)^2 / 24`` with ``k = pi / (2 L)``): measured 1.1e-4 on the
  free span's 10 mm elements, bound 3e-4;
* the static tip deflection ``F L^3 / (3 E I)`` (closed form; the element is exact for nodal
  loads: bound 1e-9);
* linear limits: the reduced model is a Ritz projection of the FE model, so its frequencies are
  upper bounds of the FE model's with the same springs (exact; 1e-9 for round-off); the free
  limit is exact (1e-9); the stuck limit's modal-truncation error, measured on the default model
  (N = 20): 0.201 %, 0.115 %, 0.179 %, 0.033 %, 0.194 % (first five), bound 0.3 %; at N = 40 it
  is 0.011 % on the first (bound 0.03 %): the discarded modes' residual flexibility at the
  interface decays fast (about N^-4).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from contact import FrictionInputError
from oscillator import friction_beam, friction_beam_model
from oscillator.model import FrictionBeam, ModalSystem
from oscillator.model.fe_structure import CANTILEVER_BETA_L, torsion_constant


@pytest.fixture(scope="module")
def beam() -> FrictionBeam:
    return friction_beam_model()


def _props(fb):
    p = fb.parameters
    E, rho, b, h, L, nu = (p[k] for k in ("youngs_modulus", "density", "width", "height", "length", "poisson"))
    return E, rho, b, h, L, E / (2 * (1 + nu))


def _closed_bending(fb, plane):
    E, rho, b, h, L, _ = _props(fb)
    inertia = h * b ** 3 / 12 if plane == "y" else b * h ** 3 / 12
    return np.array([bl ** 2 / (2 * math.pi * L ** 2) * math.sqrt(E * inertia / (rho * b * h))
                     for bl in CANTILEVER_BETA_L[:4]])


def _nearest_errors(freqs, ref):
    return np.array([np.min(np.abs(freqs / r - 1.0)) for r in ref])


@pytest.mark.parametrize("plane", ["y", "z"])
def test_cantilever_bending_frequencies(beam, plane):
    err = _nearest_errors(beam.system.freq_hz, _closed_bending(beam, plane))
    assert np.all(err < 3e-5), err
    fine = friction_beam_model(n_free_elements=48, n_modes=20)      # half the free span's elements
    err_fine = _nearest_errors(fine.system.freq_hz, _closed_bending(fine, plane))
    assert err_fine[3] < err[3] / 8, (err, err_fine)


def test_axial_and_torsion_quarter_wave(beam):
    E, rho, b, h, L, G = _props(beam)
    f = beam.system.freq_hz
    axial = math.sqrt(E / rho) / (4 * L)
    torsion = math.sqrt(G * torsion_constant(b, h) / (rho * b * h * (b * b + h * h) / 12)) / (4 * L)
    assert np.min(np.abs(f / axial - 1)) < 3e-4
    assert np.min(np.abs(f / torsion - 1)) < 3e-4


def test_static_tip_deflection(beam):
    E, rho, b, h, L, _ = _props(beam)
    u = np.linalg.solve(beam.stiffness, beam.force_vector)
    F = beam.parameters["force"][1]
    assert u[-6 + 1] == pytest.approx(F * L ** 3 / (3 * E * h * b ** 3 / 12), rel=1e-9)


def test_torsion_constant_of_a_square():
    # Roark: J = 0.1406 a^4 for a square (the series gives 0.1408)
    assert torsion_constant(1.0, 1.0) == pytest.approx(0.1406, rel=2e-3)


def test_free_limit_is_exact_and_limits_are_ritz_upper_bounds(beam):
    for limit in ("free", "slipping", "stuck"):
        red = beam.natural_frequencies(limit)
        fe = beam.natural_frequencies(limit, reduced=False)
        assert np.all(red >= fe * (1 - 1e-9)), limit
        if limit == "free":
            np.testing.assert_allclose(red, fe, rtol=1e-9)
            np.testing.assert_allclose(red, beam.system.freq_hz, rtol=1e-12)


def test_stuck_limit_truncation_error(beam):
    err = beam.natural_frequencies("stuck", count=5) / beam.natural_frequencies("stuck", reduced=False, count=5) - 1
    assert np.all(err < 3e-3), err
    assert np.max(err) > 1e-3           # a real truncation error (measured 0.20 %), not a copy
    b40 = friction_beam_model(n_modes=40)
    e40 = b40.natural_frequencies("stuck", count=1) / b40.natural_frequencies("stuck", reduced=False, count=1) - 1
    assert e40[0] < 3e-4
    # the interface matters: stuck raises the first (lateral) mode by about 20 %, slipping not at all
    f1 = [beam.natural_frequencies(lim, reduced=False, count=1)[0] for lim in ("free", "slipping", "stuck")]
    assert f1[1] == pytest.approx(f1[0], rel=1e-4) and f1[2] > 1.15 * f1[0]


@pytest.mark.parametrize("n", [50, 300])
def test_benchmark_sizes(n):
    """The issue's range of contact nodes: the stuck-limit truncation stays at 0.2 % with 20 modes
    (measured 0.210 % at 50, 0.196 % at 300), the preload sums to its total."""
    fb = friction_beam_model(n)
    assert len(fb.system.contacts) == n and fb.preloads.sum() == pytest.approx(200.0, rel=1e-12)
    err = fb.natural_frequencies("stuck", count=3) / fb.natural_frequencies("stuck", reduced=False, count=3) - 1
    assert np.all((err > 0) & (err < 3e-3)), err


def test_reduced_model_matches_the_modal_system(beam):
    """The stuck limit of the reduced model is what the solvers see: the modal stiffness plus each
    contact's ``Phi_c^T diag(k, k, kn) Phi_c``, built from the ``ModalContact`` objects."""
    s = beam.system
    K = np.diag(s.mass * s.omega ** 2)
    for c in s.contacts:
        kd = np.diag([c.k[0, 0], c.k[1, 1], c.kn])
        K = K + c.mode_shape @ kd @ c.mode_shape.T
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(np.diag(s.mass), K)).real)
    np.testing.assert_allclose(np.sqrt(lam) / (2 * math.pi), beam.natural_frequencies("stuck"), rtol=1e-9)


def test_interface(beam):
    s = beam.system
    assert isinstance(s, ModalSystem) and len(s.contacts) == 100 and all(c.is_3d for c in s.contacts)
    assert sum(c.n0 for c in s.contacts) == pytest.approx(200.0, rel=1e-12)
    p = beam.parameters
    area = p["clamp_length"] * p["width"] / 100
    c0 = s.contacts[0]
    assert c0.k[0, 0] == pytest.approx(p["kt_area"] * area) and c0.kn == pytest.approx(p["kn_area"] * area)
    # contact 0 at the clamp's edge, lower face; t1 = lateral y: its mode-1 shape is the lateral
    # displacement of its section (the first mode bends in x-y, no torsion)
    assert tuple(beam.contact_positions[0]) == pytest.approx((p["clamp_length"], -p["width"] / 2, -p["height"] / 2))
    i = int(np.argmin(np.abs(beam.x_nodes - p["clamp_length"])))
    assert c0.mode_shape[0, 0] == pytest.approx(beam.modes[6 * (i - 1) + 1, 0], rel=1e-9)
    # the tip response per mode: 1 for the first mode (its largest displacement, at the tip)
    assert beam.response_shape[0] == pytest.approx(1.0)
    assert s.force_amplitude[0] == pytest.approx(1.0)


def test_bolt_pressure_peaks_at_the_bolt():
    fb = friction_beam_model(20, n_across=2, pressure="bolt", preload=500.0)
    n0 = fb.preloads
    assert n0.sum() == pytest.approx(500.0) and np.all(n0 > 0)
    r = np.hypot(fb.contact_positions[:, 0] - 0.03, fb.contact_positions[:, 1])
    assert n0[np.argmin(r)] == n0.max() and n0[np.argmax(r)] == n0.min()


def test_friction_beam_is_the_models_system():
    s = friction_beam(10, n_across=1, n_modes=6)
    assert s.n_modes == 6 and len(s.contacts) == 10


@pytest.mark.parametrize("kw, match", [
    (dict(n_contacts=7, n_across=2), "`n_contacts` must be a multiple of `n_across`"),
    (dict(n_contacts=0), "`n_contacts` must be"),
    (dict(clamp_length=0.4), "`clamp_length` must be < `length`"),
    (dict(pressure="cone"), "`pressure` must be one of uniform, bolt, got 'cone'"),
    (dict(force=(0, 0, 0)), "`force` must be finite and not zero"),
    (dict(force=(1, 2)), "`force` must be 3 components"),
    (dict(damping_ratio=-0.1), "`damping_ratio` must be finite and >= 0, got -0.1"),
    (dict(damping_ratio=[0.01, 0.02]), "`damping_ratio` must be a number or one per mode"),
    (dict(n_modes=10000), "`n_modes` must be <= "),
    (dict(preload=-1.0), "`preload` must be >= 0"),
    (dict(mu=-0.1), "`mu` must be >= 0"),
    (dict(youngs_modulus=0.0), "`youngs_modulus` must be > 0"),
    (dict(poisson=0.7), "`poisson` must be <= 0.5"),
    (dict(kt_area=float("nan")), "`kt_area`"),
    (dict(n_contacts=2000, n_across=1), "`n_contacts` / `n_across` + `n_free_elements` must be <= 666"),
])
def test_bad_input_is_named(kw, match):
    with pytest.raises(FrictionInputError, match=re.escape(match)):
        friction_beam_model(**kw)


def test_limit_and_count_are_checked(beam):
    with pytest.raises(FrictionInputError, match="`limit` must be one of free, slipping, stuck"):
        beam.natural_frequencies("open")
    with pytest.raises(FrictionInputError, match="`count` must be <= n_modes"):
        beam.natural_frequencies(count=21)
