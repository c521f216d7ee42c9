"""Tests of :mod:`contact.closed_forms` (Yang & Menq 1998, eqs. 22-29; rigid-Coulomb limit).

References, each independent of the code under test:

* the contact law itself: a time-domain run of :class:`contact.Contact2D`
  (``k = mu = n = 1``, so ``u`` is the paper's ``u_bar``) along the
  elliptical path, Fourier-projected over the last cycle as in eq. (15).  The
  path is sampled at ``N = 4096`` points per cycle and joined by straight
  chords; the isotropic segments are integrated exactly, so the error is the
  chord/quadrature error ``O((2 pi / N)^2)`` ~ 2e-6 (the force has kinks at
  the stick-slip transitions): tolerance 2e-5.  The dissipated energy of the
  run checks ``W = pi (a fc_u + b fc_v)`` to the same order;
* the paper's own formulas written out here (eqs. 22-23, 27-29) at points;
* mpmath: complete elliptic integrals and direct quadrature of the
  rigid-Coulomb integrals at 30 digits (tolerance 1e-14: the AGM and the
  series are exact to round-off);
* the general exact solver ``describing_function(..., closed_forms=False)``
  (about 1e-10, tolerance 1e-8).
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

import contact
from contact import closed_forms as cf

N_CYCLE = 4096
TOL_SIM = 2e-5


def _simulated_df(a: float, b: float, cycles: int = 3):
    """Describing functions and energy per cycle of the contact law driven along the ellipse."""
    th = np.linspace(0.0, 2.0 * math.pi * cycles, N_CYCLE * cycles + 1)
    u = np.column_stack([a * np.cos(th), b * np.sin(th)])
    res = contact.Contact2D(k=1.0, mu=1.0, normal_load=1.0).simulate_path(u)
    last = slice(N_CYCLE * (cycles - 1), N_CYCLE * cycles)  # one full cycle, periodic rectangle rule
    f, t = res.f[last], th[last]
    h = 2.0 * math.pi / N_CYCLE
    fs_u = h / math.pi * np.sum(f[:, 0] * np.cos(t))
    fc_u = -h / math.pi * np.sum(f[:, 0] * np.sin(t))
    fs_v = h / math.pi * np.sum(f[:, 1] * np.sin(t))
    fc_v = h / math.pi * np.sum(f[:, 1] * np.cos(t))
    energy = res.energy[N_CYCLE * cycles] - res.energy[N_CYCLE * (cycles - 1)]
    return np.array([fs_u, fc_u, fs_v, fc_v]), energy


@pytest.mark.parametrize("a", [1.2, 1.5, 2.0, 4.0, 10.0])
def test_circle_against_the_contact_law(a):
    # (from rest the circle settles like exp(-n 2 pi sqrt(a^2 - 1)) per cycle n:
    # slowly near a = 1, hence a >= 1.2 and 6 cycles)
    fs, fc = cf.closed_form_circle(a)
    sim, energy = _simulated_df(a, a, cycles=6)
    np.testing.assert_allclose(sim, [fs, fc, fs, fc], atol=TOL_SIM)
    res = cf.closed_form(a, a)
    assert res[5] == "slip"
    assert energy == pytest.approx(res[4], abs=10 * TOL_SIM)


@pytest.mark.parametrize("a", [1.05, 1.5, 2.0, 4.0, 10.0])
def test_one_dimensional_against_the_contact_law(a):
    fs, fc = cf.closed_form_1d(a)
    sim, energy = _simulated_df(a, 0.0)
    np.testing.assert_allclose(sim, [fs, fc, 0.0, 0.0], atol=TOL_SIM)
    res = cf.closed_form(a, 0.0)
    assert res[5] == "stick-slip"
    assert energy == pytest.approx(res[4], abs=10 * TOL_SIM)


@pytest.mark.parametrize("a", [1.5, 3.0, 30.0])
def test_against_the_paper_formulas(a):
    # eqs. 22-23: fs = 1/a, fc = sqrt(1 - 1/a^2)
    fs, fc = cf.closed_form_circle(a)
    assert fs == pytest.approx(1.0 / a, rel=1e-15) and fc == pytest.approx(math.sqrt(1 - a ** -2), rel=1e-15)
    # eq. 27: cos th1 = 1 - 2/a; eqs. 28-29
    th1 = math.acos(1.0 - 2.0 / a)
    fs, fc = cf.closed_form_1d(a)
    assert fs == pytest.approx(a / math.pi * (th1 - 0.5 * math.sin(2 * th1)), rel=1e-14)
    assert fc == pytest.approx(4.0 / math.pi * (1.0 - 1.0 / a), rel=1e-15)


@pytest.mark.parametrize("a", [1.2, 2.0, 7.0])
def test_against_the_general_solver(a):
    for b, closed in ((a, cf.closed_form_circle(a)), (0.0, cf.closed_form_1d(a))):
        g = contact.describing_function(a, b, closed_forms=False)
        fs, fc = closed
        want = [fs, fc, fs, fc] if b == a else [fs, fc, 0.0, 0.0]
        np.testing.assert_allclose([g.fs_u, g.fc_u, g.fs_v, g.fc_v], want, atol=1e-8)


def test_stuck():
    a = np.array([0.0, 0.3, 1.0])
    b = np.array([0.0, 0.2, 0.5])
    np.testing.assert_array_equal(np.column_stack(cf.closed_form_stuck(a, b)),
                                  np.column_stack([a, 0 * a, b, 0 * a]))
    # the contact law: started centred (f0 = u0) the force is u itself, no slip
    th = np.linspace(0.0, 2.0 * math.pi, 501)
    u = np.column_stack([0.9 * np.cos(th), 0.4 * np.sin(th)])
    res = contact.Contact2D(k=1.0, mu=1.0, normal_load=1.0).simulate_path(u, f0=u[0])
    np.testing.assert_allclose(res.f, u, atol=1e-15)
    assert cf.closed_form(0.9, 0.4) == (0.9, 0.0, 0.4, 0.0, 0.0, "stuck")
    # the stuck branch of the circle and 1D forms, and continuity at a = 1
    for fn in (cf.closed_form_1d, cf.closed_form_circle):
        np.testing.assert_array_equal(np.array(fn(np.array([0.0, 0.5, 1.0]))),
                                      [[0.0, 0.5, 1.0], [0.0, 0.0, 0.0]])
        lo = np.array(fn(1.0)).ravel()
        hi = np.array(fn(1.0 + 1e-12)).ravel()
        np.testing.assert_allclose(lo, hi, atol=1e-5)


def test_closed_form_applies_only_on_its_curves():
    assert cf.closed_form(2.0, 1.0) is None
    assert cf.closed_form(2.0, 1e-300) is None


def test_array_shapes():
    a = np.linspace(0.0, 5.0, 12).reshape(3, 4)
    for fn in (cf.closed_form_circle, cf.closed_form_1d):
        fs, fc = fn(a)
        assert fs.shape == fc.shape == (3, 4)


# ------------------------------------------------------------ rigid Coulomb
def _rc_mpmath(lam):
    """(fc_u, fc_v) from mpmath's elliptic integrals, and by direct quadrature of the integrals."""
    with mpmath.workdps(30):
        lam = mpmath.mpf(lam)
        m = 1 - lam ** 2
        K = mpmath.ellipk(m)
        E = mpmath.ellipe(m)
        P = (K - E) / m if m != 0 else mpmath.pi / 4
        ell = (4 / mpmath.pi * (K - P), 4 / mpmath.pi * lam * P)

        def den(t):
            return mpmath.sqrt(mpmath.sin(t) ** 2 + lam ** 2 * mpmath.cos(t) ** 2)

        quad = (4 / mpmath.pi * mpmath.quad(lambda t: mpmath.sin(t) ** 2 / den(t), [0, mpmath.pi / 2]),
                4 / mpmath.pi * mpmath.quad(lambda t: lam * mpmath.cos(t) ** 2 / den(t), [0, mpmath.pi / 2]))
        return [float(x) for x in ell], [float(x) for x in quad]


@pytest.mark.parametrize("lam", [1e-6, 1e-3, 0.05, 0.3, 0.7, 0.95, 0.999, 1.0])
def test_rigid_coulomb_against_mpmath(lam):
    ell, quad = _rc_mpmath(lam)
    np.testing.assert_allclose(ell, quad, rtol=1e-20, atol=1e-20)  # the identity used by the kernel
    got = cf.rigid_coulomb_df(lam)
    np.testing.assert_allclose(got, ell, rtol=1e-14, atol=1e-15)


def test_rigid_coulomb_kernel_derivatives():
    """``d/dlam`` written by the kernel against central differences of mpmath (h = 1e-6)."""
    out = np.empty(4)
    for lam in (0.05, 0.3, 0.8, 0.97):
        cf.rigid_coulomb_kernel(lam, out)
        h = 1e-6
        hi, _ = _rc_mpmath(lam + h)
        lo, _ = _rc_mpmath(lam - h)
        fd = [(x - y) / (2 * h) for x, y in zip(hi, lo)]
        # truncation error h^2 f''' / 6, about 1e-11 here; the differences themselves 1e-16 / h
        np.testing.assert_allclose(out[2:], fd, rtol=1e-8, atol=1e-8)


def test_rigid_coulomb_special_values_and_symmetries():
    fcu, fcv = cf.rigid_coulomb_df(np.array([0.0, 1.0]))
    np.testing.assert_allclose(fcu, [4.0 / math.pi, 1.0], rtol=1e-15)  # line: f = sign(v); circle
    np.testing.assert_allclose(fcv, [0.0, 1.0], atol=1e-15)
    lam = np.array([0.2, 0.6])
    u, v = cf.rigid_coulomb_df(lam)
    u2, v2 = cf.rigid_coulomb_df(1.0 / lam)  # b > a: the axes swap
    np.testing.assert_allclose(u2, v, rtol=1e-15)
    np.testing.assert_allclose(v2, u, rtol=1e-15)
    assert cf.rigid_coulomb_df(np.zeros((2, 3)))[0].shape == (2, 3)
    # issue 13: lam = b/a of semi-axes >= 0; NaN, None or a negative lam (which
    # gave fc_v = -1, a negative damping) are errors naming `lam`
    for bad in (-lam, float("nan"), None, -1.0, math.inf, np.complex128(0.3)):
        with pytest.raises(contact.FrictionInputError, match="`lam`"):
            cf.rigid_coulomb_df(bad)
    assert contact.rigid_coulomb_df is cf.rigid_coulomb_df
