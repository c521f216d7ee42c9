"""3D contacts in the model layer: ModalContact(kn, n0), model files with a normal column."""

import json

import numpy as np
import pytest

from contact import FrictionInputError
from oscillator.model.contacts import ModalContact
from oscillator.model.system import ModalSystem
from oscillator.model.examples import example_path

SHAPE3 = [[1.0, 1.0, 0.4], [1.0, -1.0, -0.3]]


def test_3d_contact_fields():
    c = ModalContact(SHAPE3, 20.0, 0.5, kn=40.0, n0=1.0, name="a")
    assert c.is_3d and c.kn == 40.0 and c.n0 == 1.0
    assert c.mode_shape.shape == (2, 3) and c.mean_load == 1.0 and c.label == 1.0
    d = c.to_dict()
    assert d["kn"] == 40.0 and d["n0"] == 1.0 and "normal_load" not in d
    assert ModalContact(**{**d, "mode_shape": d["mode_shape"]}).mode_shape.tolist() == SHAPE3
    assert c.with_preload(2.0).n0 == 2.0 and c.with_normal_load(3.0).n0 == 3.0


def test_2d_shape_means_zero_normal_column():
    c = ModalContact([[1.0, 1.0], [1.0, -1.0]], 20.0, 0.5, kn=40.0, n0=0.0)
    assert c.mode_shape[:, 2].tolist() == [0.0, 0.0]
    assert not ModalContact([[1.0, 1.0], [1.0, -1.0]], 20.0, 0.5, 2.0).is_3d


@pytest.mark.parametrize("kw, field", [
    (dict(kn=0.0, n0=1.0), "kn"), (dict(kn=-1.0, n0=1.0), "kn"), (dict(kn=float("nan"), n0=1.0), "kn"),
    (dict(kn=1.0, n0=-0.1), "n0"), (dict(kn=1.0, n0=float("inf")), "n0"), (dict(kn=1.0), "n0"),
    (dict(n0=1.0), "kn"), (dict(kn=1.0, n0=1.0, normal_load=2.0), "normal_load"),
    (dict(kn="1", n0=1.0), "kn"),
    # issue 20: an object or a complex normal load raised TypeError from float()
    (dict(kn=1.0, n0=1.0, normal_load=object()), "normal_load"),
    (dict(kn=1.0, n0=1.0, normal_load=1j), "normal_load"),
])
def test_3d_validation_names_field(kw, field):
    with pytest.raises(FrictionInputError, match=rf"`contacts\[c\]\.{field}`"):
        ModalContact(SHAPE3, 20.0, 0.5, name="c", **kw)


def test_normal_load_none_means_not_given():
    """Issue 20: ``normal_load=None`` for a 3D contact raised TypeError; it means "not given"."""
    c = ModalContact(SHAPE3, 20.0, 0.5, None, kn=40.0, n0=1.5)
    assert c.n0 == 1.5 and complex(c.normal_load[0]) == 1.5


def test_normal_column_needs_a_3d_contact():
    with pytest.raises(FrictionInputError, match=r"mode_shape` must have shape \(N, 2\) for a 2D contact"):
        ModalContact(SHAPE3, 20.0, 0.5, 2.0)
    with pytest.raises(FrictionInputError, match=r"mode_shape"):
        ModalContact([[1.0, 1.0, 0.4, 0.0]], 20.0, 0.5, kn=1.0, n0=1.0)


def _write(tmp_path, model, csv=None):
    if csv is not None:
        (tmp_path / "modes.csv").write_text(csv)
    p = tmp_path / "m.json"
    p.write_text(json.dumps(model))
    return p


BASE = {"freq_hz": [0.9, 1.1], "damping_ratio": [0.02, 0.02], "force_amplitude": [1.0, 1.0]}


def test_json_model_with_3d_and_2d_contacts(tmp_path):
    p = _write(tmp_path, {**BASE, "contacts": [
        {"name": "a", "mode_shape": SHAPE3, "k": 20.0, "mu": 0.5, "kn": 40.0, "n0": 1.0},
        {"name": "b", "mode_shape": [[0.5, 0.2], [0.3, -0.6]], "k": 15.0, "mu": 0.4, "normal_load": 1.0}]})
    s = ModalSystem.from_file(p)
    a, b = s.contacts
    assert a.is_3d and not b.is_3d and s.mode_shape.shape == (2, 2)
    np.testing.assert_array_equal(a.mode_shape, SHAPE3)


def test_csv_modes_with_z_column(tmp_path):
    csv = ("freq_hz,damping_ratio,force_amplitude,a.x,a.y,a.z\n"
           "0.9,0.02,1.0,1.0,1.0,0.4\n1.1,0.02,1.0,1.0,-1.0,-0.3\n")
    p = _write(tmp_path, {"modes": "modes.csv", "contacts": [{"name": "a", "k": 20.0, "mu": 0.5, "kn": 40.0,
                                                              "n0": 1.0}]}, csv)
    np.testing.assert_array_equal(ModalSystem.from_file(p).contacts[0].mode_shape, SHAPE3)
    p = _write(tmp_path, {"modes": "modes.csv", "contacts": [{"name": "a", "k": 20.0, "mu": 0.5,
                                                              "normal_load": 1.0}]}, csv)
    with pytest.raises(FrictionInputError, match=r"`a\.z`"):
        ModalSystem.from_file(p)


def test_csv_modes_without_z_column(tmp_path):
    csv = "freq_hz,damping_ratio,force_amplitude,a.x,a.y\n0.9,0.02,1.0,1.0,1.0\n1.1,0.02,1.0,1.0,-1.0\n"
    p = _write(tmp_path, {"modes": "modes.csv", "contacts": [{"name": "a", "k": 20.0, "mu": 0.5, "kn": 40.0,
                                                              "n0": 1.0}]}, csv)
    assert ModalSystem.from_file(p).contacts[0].mode_shape[:, 2].tolist() == [0.0, 0.0]


@pytest.mark.parametrize("contact, msg", [
    ({"k": 20.0, "mu": 0.5, "kn": 40.0}, r"`contacts\[0\]\.n0` is missing"),
    ({"k": 20.0, "mu": 0.5, "n0": 1.0}, r"`contacts\[0\]\.kn` is missing"),
    ({"k": 20.0, "mu": 0.5, "kn": 40.0, "n0": 1.0, "normal_load": 1.0}, r"`contacts\[0\]\.normal_load`"),
    ({"k": 20.0, "mu": 0.5, "kn": -4.0, "n0": 1.0}, r"`contacts\[0\]\.kn` must be > 0"),
    ({"k": 20.0, "mu": 0.5, "kn": 4.0, "n0": -1.0}, r"`contacts\[0\]\.n0` must be >= 0"),
])
def test_json_3d_errors_name_the_field(tmp_path, contact, msg):
    p = _write(tmp_path, {**BASE, "contacts": [{"name": "a", "mode_shape": SHAPE3, **contact}]})
    with pytest.raises(FrictionInputError, match=msg):
        ModalSystem.from_file(p)


def test_bare_csv_rejects_phi_z(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("freq_hz,damping_ratio,force_amplitude,phi_x,phi_y,phi_z\n0.9,0.02,1,1,1,0.4\n")
    with pytest.raises(FrictionInputError, match=r"`phi_z`"):
        ModalSystem.from_file(p)


def test_benchmark_model_file():
    s = ModalSystem.from_file(example_path("table1_3d.json"))
    c = s.contacts[0]
    assert c.is_3d and c.kn == 40.0 and c.n0 == 1.0
    np.testing.assert_array_equal(c.mode_shape, SHAPE3)
