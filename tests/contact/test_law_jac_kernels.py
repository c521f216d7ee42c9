"""Tests of contact._law_jac_kernels: the differentiated segment updates and the kind dispatch."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import contact._law_jac_kernels as K
from contact._law_kernels import segment_aniso, segment_iso
from oscillator.model.contacts import kernel_stiffness

KISO = kernel_stiffness(np.diag([20.0, 20.0]))
KANI = kernel_stiffness(np.array([[20.0, 5.0], [5.0, 10.0]]))
F = 1.3


def _seg(kind, kp, sub, z, Fl=F):
    J = np.empty((2, 4))
    fx, fy, code = K.seg_d(kind, kp, sub, z[0], z[1], z[2], z[3], Fl, J, np.empty((2, 4)))
    return np.array([fx, fy]), J, code


def _fd(kind, kp, sub, z, h):
    """Central, left and right differences of the segment update."""
    f0 = _seg(kind, kp, sub, z)[0]
    c = np.empty((2, 4))
    lft = np.empty((2, 4))
    rgt = np.empty((2, 4))
    for j in range(4):
        zp = z.copy()
        zm = z.copy()
        zp[j] += h
        zm[j] -= h
        fp = _seg(kind, kp, sub, zp)[0]
        fm = _seg(kind, kp, sub, zm)[0]
        c[:, j] = (fp - fm) / (2 * h)
        lft[:, j] = (f0 - fm) / h
        rgt[:, j] = (fp - f0) / h
    return c, lft, rgt


state = st.tuples(
    st.floats(0.0, 1.0),                     # |f| / F (1.0: on the slip circle)
    st.floats(0.0, 2 * math.pi),             # direction of f
    st.floats(0.005, 0.25),                  # |du| [m] (k |du| / F = 0.08 .. 3.8)
    st.floats(0.0, 2 * math.pi),             # direction of du
)


def _z(s):
    r, a, d, b = s
    return np.array([F * r * math.cos(a), F * r * math.sin(a), d * math.cos(b), d * math.sin(b)])


@settings(deadline=None, max_examples=300)
@given(state)
def test_values_equal_contact_library(s):
    """Same branches and closed forms as contact._law_kernels (round-off only)."""
    z = _z(s)
    f, _, _ = _seg(K.ISO, KISO, 1, z)
    ref = segment_iso(z[0], z[1], z[2], z[3], 20.0, F)
    np.testing.assert_allclose(f, ref[:2], rtol=0, atol=1e-13 * F)
    f, _, _ = _seg(K.ANISO, KANI, 1, z)
    ref = segment_aniso(z[0], z[1], z[2], z[3], *KANI[1:], F)
    np.testing.assert_allclose(f, ref[:2], rtol=0, atol=1e-13 * F)


@settings(deadline=None, max_examples=300)
@given(state, st.sampled_from([(K.ISO, 1), (K.ANISO, 1), (K.ANISO, 3)]))
def test_jacobian_vs_finite_differences(s, ks):
    """d f1 / d (f0, du) against central differences, away from the branch kinks.

    A kink (stick/slip switch inside the difference stencil: the left and right
    differences disagree) is skipped.  Central differences with h = 1e-6 have
    a truncation error ~h^2 |f'''| and a round-off error ~1e-16 / h: 1e-6
    relative to max |J| is a safe bound for the smooth cases.
    """
    kind, sub = ks
    kp = KISO if kind == K.ISO else KANI
    z = _z(s)
    if abs(math.hypot(z[0], z[1]) - F) < 1e-4 * F:
        return  # f0 on the slip circle: a perturbation of f0 switches to the load-drop branch (kink)
    _, J, _ = _seg(kind, kp, sub, z)
    h = 1e-6
    c, lft, rgt = _fd(kind, kp, sub, z, h)
    scale = max(1.0, np.abs(J).max())
    if np.abs(lft - rgt).max() > 1e-3 * scale:
        return  # a kink: one-sided derivatives differ
    np.testing.assert_allclose(J, c, rtol=0, atol=2e-5 * scale)


@pytest.mark.parametrize("kind,kp", [(K.ISO, KISO), (K.ANISO, KANI)])
def test_branches(kind, kp):
    # stick: f1 = f0 + k du, J = [I, k]
    z = np.array([0.1, 0.2, 0.001, -0.002])
    f, J, code = _seg(kind, kp, 1, z)
    k = np.array([[kp[1], kp[2]], [kp[2], kp[3]]])
    np.testing.assert_allclose(f, z[:2] + k @ z[2:], atol=1e-15)
    np.testing.assert_allclose(J, np.hstack([np.eye(2), k]), atol=1e-15)
    assert code == 0
    # slip: on the circle afterwards
    z = np.array([1.2, 0.3, 0.2, 0.1])
    f, J, code = _seg(kind, kp, 1, z)
    assert code == 1 and np.hypot(*f) == pytest.approx(F, rel=1e-14)
    # separation (F = 0): zero force, zero derivative
    f, J, code = _seg(kind, kp, 1, z, 0.0)
    assert code == 2 and np.all(f == 0) and np.all(J == 0)
    # load drop (|f0| > F): radial return / return map, then the segment
    z = np.array([2.0, 1.0, 0.0, 0.0])
    f, J, code = _seg(kind, kp, 1, z)
    assert code == 1 and np.hypot(*f) == pytest.approx(F, rel=1e-14)
    c, _, _ = _fd(kind, kp, 1, z, 1e-7)
    # d/d f0 (d/d du at du = 0 is one-sided: stick inward, slip outward)
    np.testing.assert_allclose(J[:, :2], c[:, :2], atol=1e-6)


def test_substeps_chain():
    """``substeps`` m: the Jacobian chains m return mappings (vs differences)."""
    z = np.array([0.9, -0.6, 0.12, 0.05])
    _, J, _ = _seg(K.ANISO, KANI, 5, z)
    c, _, _ = _fd(K.ANISO, KANI, 5, z, 1e-6)
    np.testing.assert_allclose(J, c, atol=1e-6 * np.abs(J).max())
