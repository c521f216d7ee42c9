"""Tests of oscillator.model.contacts: one stuck encoding, resolution, the stiffness eigendecomposition."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contact import Contact2D, FrictionInputError
from oscillator.model import (STUCK, ContactSpec, ModalContact, ModalSystem, is_stuck,
                              kernel_stiffness, normal_load_harmonics, resolve_contact,
                              resolve_contacts, stiffness_eig)
from oscillator.model.examples import example_path

SYS = ModalSystem.yang_menq()


@pytest.mark.parametrize("value", ["stuck", " Stuck ", "inf", "INFINITY", math.inf, np.float64(np.inf)])
def test_every_spelling_of_stuck_is_one_encoding(value):
    """Both contact types store the stuck limit as an infinite normal load."""
    assert is_stuck(value)
    spec = resolve_contact(SYS, value)
    assert spec.stuck and spec.normal_load == math.inf and spec.label == STUCK
    mc = ModalContact(SYS.mode_shape, 20.0, 0.5, value)
    assert mc.stuck and mc.normal_load.shape == (1,) and mc.normal_load[0] == math.inf
    assert mc.label == STUCK and mc.mean_load == math.inf and mc.constant_load
    np.testing.assert_array_equal(normal_load_harmonics("n", value), [math.inf])


@pytest.mark.parametrize("value", [0.0, 2.0, "2.5", -math.inf, True, [1.0, 0.5], {"mean": 1.0}, "loose", None])
def test_is_stuck_rejects_the_rest(value):
    assert not is_stuck(value)


def test_contact_spec_and_modal_contact_agree_on_stuck():
    """A stuck ContactSpec becomes a stuck ModalContact (and a stuck mu = 0 contact stays bonded)."""
    spec = ContactSpec(np.diag([20.0, 20.0]), 0.0, math.inf)
    [mc] = resolve_contacts(SYS, spec)
    assert mc.stuck and mc.label == spec.label == "stuck"
    assert spec.slip_limit == math.inf
    assert np.all(mc.slip_limit(np.linspace(0.0, 6.0, 5)) == math.inf)
    assert mc.to_dict()["normal_load"] == "stuck"


def test_resolve_contacts_forms():
    two = ModalSystem.from_file(example_path("two_contacts.json"))
    assert resolve_contacts(two, None) == list(two.contacts)
    [c] = resolve_contacts(SYS, Contact2D(k=20.0, mu=0.5, normal_load=2.0))
    assert c.label == 2.0 and c.isotropic
    [c] = resolve_contacts(SYS, {"mean": 1.0, "harmonics": [[1.3, 0.0]]})
    assert not c.constant_load and c.label == [1.0, [1.3, 0.0]]
    with pytest.raises(FrictionInputError, match=r"`system` must be a ModalSystem, got str"):
        resolve_contacts("table1", 2.0)
    with pytest.raises(FrictionInputError, match=r"`contacts` must be given"):
        resolve_contacts(SYS, None)
    with pytest.raises(FrictionInputError, match=r"`contacts\[1\]` must be a ModalContact, got float"):
        resolve_contacts(SYS, [two.contacts[0], 2.0])


@settings(deadline=None, max_examples=60)
@given(st.floats(0.1, 100.0), st.floats(-30.0, 30.0), st.floats(0.1, 100.0))
def test_stiffness_eig_is_the_eigendecomposition(kxx, kxy, kyy):
    """``k = R diag(k1, k2) R^T`` with ``R = [[c, -s], [s, c]]`` (numpy's eigvalsh as reference)."""
    k = np.array([[kxx, kxy], [kxy, kyy]])
    a, b, d, c, s, k1, k2 = stiffness_eig(k)
    assert (a, b, d) == (kxx, kxy, kyy)
    R = np.array([[c, -s], [s, c]])
    np.testing.assert_allclose(R @ np.diag([k1, k2]) @ R.T, k, rtol=0, atol=1e-12 * np.abs(k).max())
    np.testing.assert_allclose(sorted([k1, k2]), np.linalg.eigvalsh(k), rtol=1e-12, atol=1e-12 * np.abs(k).max())
    kp = kernel_stiffness(k)
    assert kp.shape == (8,) and kp[0] == kxx and tuple(kp[1:]) == (a, b, d, c, s, k1, k2)
