"""Tests of oscillator.model.ellipse: decomposition of single-harmonic 2D motion."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contact import FrictionInputError
from oscillator.model import compose_ellipse, decompose_ellipse

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False, allow_subnormal=False)


def trajectory(z, n=4096):
    """u(t) = Re(z exp(i w t)) sampled over one period (independent reference)."""
    th = 2 * np.pi * np.arange(n) / n
    return np.real(np.asarray(z)[None, :] * np.exp(1j * th)[:, None])


@settings(deadline=None, max_examples=300)
@given(st.tuples(finite, finite, finite, finite))
def test_round_trip_from_z(v):
    z = np.array([v[0] + 1j * v[1], v[2] + 1j * v[3]])
    e = decompose_ellipse(z)
    back = compose_ellipse(e.a, e.b, e.phase, e.angle, e.sense)
    scale = max(np.abs(z).max(), 1e-300)
    # exact to round-off, near-degenerate cases included (module docstring)
    assert np.abs(back - z).max() <= 1e-13 * scale
    assert e.a >= e.b >= 0
    assert -np.pi / 2 < e.angle <= np.pi / 2 or e.a == 0
    assert e.sense in (-1.0, 1.0)


@settings(deadline=None, max_examples=300)
@given(a=st.floats(1e-6, 1e3), lam=st.floats(0.0, 1.0), phase=st.floats(-3.1, 3.1),
       angle=st.floats(-1.55, 1.55), sense=st.sampled_from([-1.0, 1.0]))
def test_round_trip_from_axes(a, lam, phase, angle, sense):
    b = lam * a
    z = compose_ellipse(a, b, phase, angle, sense)
    e = decompose_ellipse(z)
    assert e.a == pytest.approx(a, rel=1e-12)
    assert e.b == pytest.approx(b, rel=1e-9, abs=1e-12 * a)
    if lam > 1e-12:  # below round-off the sense is undefined
        assert e.sense == sense
    # the parameters themselves are unique when the ellipse is not degenerate
    if 1e-3 < lam < 1 - 1e-3:
        assert math.cos(2 * (e.angle - angle)) == pytest.approx(1.0, abs=1e-9)
        back = compose_ellipse(e.a, e.b, e.phase, e.angle, e.sense)
        np.testing.assert_allclose(back, z, atol=1e-12 * a)


@settings(deadline=None, max_examples=100)
@given(st.tuples(finite, finite, finite, finite))
def test_axes_match_sampled_trajectory(v):
    """a, b = largest/smallest radius of the sampled orbit; sense = sign of the swept area."""
    z = np.array([v[0] + 1j * v[1], v[2] + 1j * v[3]])
    if np.abs(z).max() < 1e-6:
        return
    e = decompose_ellipse(z)
    u = trajectory(z)
    r = np.hypot(u[:, 0], u[:, 1])
    # sampling 4096 points: radius extrema within (2 pi / 4096)^2 / 2 relative
    assert r.max() == pytest.approx(e.a, rel=2e-6)
    if e.b > 0.05 * e.a:
        # near the minor axis r ~ sqrt(b^2 + (a dth)^2 / 4): error (a/b)^2 dth^2 / 8
        assert r.min() == pytest.approx(e.b, rel=(e.a / e.b) ** 2 * (2 * np.pi / 4096) ** 2 / 4 + 1e-12)
        area = 0.5 * np.sum(u[:, 0] * np.roll(u[:, 1], -1) - np.roll(u[:, 0], -1) * u[:, 1])
        assert np.sign(area) == e.sense
        assert abs(area) == pytest.approx(np.pi * e.a * e.b, rel=1e-5)


def test_principal_axis_form():
    """In principal axes the motion is (a cos th, b sin th) with th = w t + phase (eq. 11)."""
    z = np.array([0.3 - 1.2j, -0.7 + 0.4j])
    e = decompose_ellipse(z)
    u = trajectory(z, 64)
    th = 2 * np.pi * np.arange(64) / 64 + e.phase
    c, s = math.cos(e.angle), math.sin(e.angle)
    local = u @ np.array([[c, -s], [s, c]])  # R^T u
    local[:, 1] *= e.sense
    np.testing.assert_allclose(local[:, 0], e.a * np.cos(th), atol=1e-14)
    np.testing.assert_allclose(local[:, 1], e.b * np.sin(th), atol=1e-14)


@pytest.mark.parametrize("z,a,b,sense", [
    ((1.0, -1j), 1.0, 1.0, 1.0),     # x = cos, y = sin: counter-clockwise circle
    ((1.0, 1j), 1.0, 1.0, -1.0),     # x = cos, y = -sin: clockwise circle
    ((2.0, 0.0), 2.0, 0.0, 1.0),     # straight line along x
    ((1 + 1j, 1 + 1j), 2.0, 0.0, 1.0),  # straight line at 45 deg (in phase)
    ((0.0, 0.0), 0.0, 0.0, 1.0),     # no motion
    ((3.0, -0.5j), 3.0, 0.5, 1.0),
    ((3.0, 0.5j), 3.0, 0.5, -1.0),
])
def test_degenerate_and_sense(z, a, b, sense):
    e = decompose_ellipse(np.array(z))
    assert e.a == pytest.approx(a, abs=1e-15)
    assert e.b == pytest.approx(b, abs=1e-15)
    assert e.sense == sense
    np.testing.assert_allclose(compose_ellipse(e.a, e.b, e.phase, e.angle, e.sense), z, atol=1e-15)


def test_line_angle_and_phase():
    # x = y = sqrt(2) cos(w t + pi/4)
    z = np.array([1 + 1j, 1 + 1j])
    e = decompose_ellipse(z)
    assert e.angle == pytest.approx(np.pi / 4)
    assert e.phase == pytest.approx(np.pi / 4)
    assert e.aspect_ratio == 0.0


def test_vectorized_shapes():
    z = np.random.default_rng(0).normal(size=(3, 5, 2)) + 1j * np.random.default_rng(1).normal(size=(3, 5, 2))
    e = decompose_ellipse(z)
    assert e.a.shape == (3, 5)
    np.testing.assert_allclose(compose_ellipse(*e[:5]), z, atol=1e-13)


@pytest.mark.parametrize("z", [np.zeros(3), np.array([np.nan, 1.0]), np.zeros((2, 3))])
def test_bad_input(z):
    with pytest.raises(FrictionInputError):
        decompose_ellipse(z)
