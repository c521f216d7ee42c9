"""Tests of oscillator.model.io and oscillator.model.contacts: modal model files (JSON with a CSV option) and ModalContact."""

import json
import math

import numpy as np
import pytest

from contact import FrictionInputError
from oscillator.model import ModalContact, ModalSystem, load_modal_model
from oscillator.model.examples import EXAMPLES_DIR

EXAMPLES = EXAMPLES_DIR   # the package data (oscillator.model.example_path)

TABLE1 = {
    "freq_hz": [0.9, 1.1], "damping_ratio": [0.02, 0.02], "mass": [1.0, 1.0],
    "force_amplitude": [1.0, 1.0], "force_phase_deg": [0.0, 0.0],
    "contacts": [{"name": "c", "mode_shape": [[1.0, 1.0], [1.0, -1.0]], "k": 20.0, "mu": 0.5,
                  "normal_load": 2.0}],
}


def _write(tmp_path, d, name="m.json"):
    p = tmp_path / name
    p.write_text(json.dumps(d) if not isinstance(d, str) else d)
    return p


def test_table1_file_equals_yang_menq():
    s = ModalSystem.from_file(EXAMPLES / "table1.json")
    ref = ModalSystem.yang_menq()
    for f in ("mass", "freq_hz", "damping_ratio", "mode_shape", "force_amplitude", "force_phase_deg",
              "contact_stiffness"):
        np.testing.assert_array_equal(getattr(s, f), getattr(ref, f))
    assert s.mu == ref.mu and len(s.contacts) == 1
    c = s.contacts[0]
    assert c.name == "contact" and c.label == 2.0 and c.isotropic and c.constant_load


@pytest.mark.parametrize("name", ["two_contacts.json", "varying_load.json", "fe_model.json",
                                  "table1_modes.csv"])
def test_examples_load(name):
    s = load_modal_model(EXAMPLES / name)
    assert s.n_modes >= 2
    if name == "fe_model.json":
        assert s.n_modes == 3 and [c.name for c in s.contacts] == ["root", "tip"]
        np.testing.assert_array_equal(s.contacts[1].mode_shape, [[0.5, 0.2], [0.3, -0.6], [-0.4, 0.3]])
        assert not s.contacts[0].isotropic
    if name == "varying_load.json":
        c = s.contacts[0]
        assert not c.constant_load and c.label == [1.0, [1.3, 0.0]]
        th = np.array([0.0, math.pi])
        np.testing.assert_allclose(c.slip_limit(th), [0.5 * 2.3, 0.0])
    if name == "table1_modes.csv":
        assert s.contacts == ()
        np.testing.assert_array_equal(s.mode_shape, ModalSystem.yang_menq().mode_shape)


def test_round_trip(tmp_path):
    s = ModalSystem.from_file(EXAMPLES / "two_contacts.json")
    d = {"freq_hz": s.freq_hz.tolist(), "damping_ratio": s.damping_ratio.tolist(),
         "force_amplitude": s.force_amplitude.tolist(), "contacts": [c.to_dict() for c in s.contacts]}
    s2 = ModalSystem.from_file(_write(tmp_path, d))
    for c1, c2 in zip(s.contacts, s2.contacts):
        np.testing.assert_array_equal(c1.k, c2.k)
        np.testing.assert_array_equal(c1.mode_shape, c2.mode_shape)
        assert c1.label == c2.label and c1.substeps == c2.substeps


def _bad(d, **changes):
    d = json.loads(json.dumps(d))
    for k, v in changes.items():
        path = k.split("__")
        tgt = d
        for p in path[:-1]:
            tgt = tgt[int(p)] if p.isdigit() else tgt[p]
        if v is None:
            del tgt[path[-1]]
        else:
            tgt[path[-1]] = v
    return d


@pytest.mark.parametrize("changes,match", [
    ({"freq_hz": None}, r"`freq_hz` is missing"),
    ({"contacts": None}, r"`contacts` is missing"),
    ({"contacts__0__k": None}, r"`contacts\[0\]\.k` is missing"),
    ({"contacts__0__normal_load": None}, r"`contacts\[0\]\.normal_load` is missing"),
    ({"contacts__0__mode_shape": None}, r"`contacts\[0\]\.mode_shape` is missing"),
    ({"contacts__0__k": [[20.0, 30.0], [30.0, 10.0]]}, r"`contacts\[0\]\.k` must be symmetric positive definite"),
    ({"contacts__0__k": [[20.0, 1.0], [2.0, 10.0]]}, r"`contacts\[0\]\.k` must be symmetric"),
    ({"contacts__0__k": [1.0, 2.0, 3.0]}, r"`contacts\[0\]\.k` must be a scalar or have shape \(2, 2\)"),
    ({"contacts__0__mode_shape": [[1.0, 1.0], [1.0, -1.0], [0.0, 1.0]]},
     r"`contacts\[0\]\.mode_shape` must have one row per mode \(2\)"),
    ({"contacts__0__mode_shape": [[1.0, 1.0, 0.0], [1.0, -1.0, 0.0]]},
     r"`contacts\[0\]\.mode_shape` must have shape \(N, 2\)"),
    ({"damping_ratio": [0.02]}, r"`damping_ratio` must have one entry per mode \(2\)"),
    ({"mass": [1.0, -1.0]}, r"`mass` must be > 0"),
    ({"freq_hz": [0.9, "x"]}, r"`freq_hz`"),
    ({"contacts__0__mu": -0.1}, r"`contacts\[0\]\.mu` must be >= 0, got -0.1"),
    ({"contacts__0__normal_load": -2.0}, r"`contacts\[0\]\.normal_load` must be >= 0"),
    ({"contacts__0__normal_load": "loose"}, r"`contacts\[0\]\.normal_load` must be a number"),
    ({"contacts__0__normal_load": {"mean": 1.0, "harmonics": [[1.0]]}},
     r"`contacts\[0\]\.normal_load\.harmonics` must be a list of \[re, im\] pairs"),
    ({"contacts__0__normal_load": {"harmonics": []}}, r"`contacts\[0\]\.normal_load\.mean` is missing"),
    ({"contacts__0__substeps": 0}, r"`contacts\[0\]\.substeps` must be an integer >= 1"),
    ({"contacts__0__damping": 1.0}, r"`contacts\[0\]\.damping` is not a contact field"),
    ({"frequencies": [1.0]}, r"`frequencies` is not a field of the model format"),
    ({"contacts": []}, r"`contacts` must be a non-empty list"),
])
def test_bad_files_name_the_field(tmp_path, changes, match):
    with pytest.raises(FrictionInputError, match=match):
        ModalSystem.from_file(_write(tmp_path, _bad(TABLE1, **changes)))


def test_bad_file_content(tmp_path):
    with pytest.raises(FrictionInputError, match="not valid JSON"):
        load_modal_model(_write(tmp_path, "{ nope"))
    with pytest.raises(FrictionInputError, match="could not be read"):
        load_modal_model(tmp_path / "missing.json")
    d = _bad(TABLE1)
    d["contacts"].append(dict(d["contacts"][0]))
    with pytest.raises(FrictionInputError, match=r"`contacts\[1\]\.name` 'c' is used twice"):
        load_modal_model(_write(tmp_path, d))
    # CSV: ragged row, a non-number, a missing column
    (tmp_path / "modes.csv").write_text("freq_hz,damping_ratio,force_amplitude,c.x,c.y\n0.9,0.02,1,1,1\n1.1,0.02\n")
    d = {"modes": "modes.csv", "contacts": [{"name": "c", "k": 20.0, "mu": 0.5, "normal_load": 1.0}]}
    with pytest.raises(FrictionInputError, match="CSV row 3 has 2 values"):
        load_modal_model(_write(tmp_path, d))
    (tmp_path / "modes.csv").write_text("freq_hz,damping_ratio,force_amplitude,c.x,c.y\n0.9,0.02,one,1,1\n")
    with pytest.raises(FrictionInputError, match=r"`force_amplitude` \(CSV row 2\) must be a number"):
        load_modal_model(_write(tmp_path, d))
    (tmp_path / "modes.csv").write_text("freq_hz,damping_ratio,force_amplitude,c.x\n0.9,0.02,1,1\n")
    with pytest.raises(FrictionInputError, match=r"`contacts\[0\]\.mode_shape` is missing"):
        load_modal_model(_write(tmp_path, d))
    (tmp_path / "t.csv").write_text("freq_hz,damping_ratio,force_amplitude,phi_x\n0.9,0.02,1,1\n")
    with pytest.raises(FrictionInputError, match="`phi_y` column is missing"):
        load_modal_model(tmp_path / "t.csv")


def test_modal_contact_validation():
    with pytest.raises(FrictionInputError, match=r"\.k` must be symmetric positive definite"):
        ModalContact(np.ones((2, 2)), [[1.0, 0.0], [0.0, -1.0]], 0.5, 1.0)
    with pytest.raises(FrictionInputError, match="mean \\(entry 0\\) must be real"):
        ModalContact(np.ones((2, 2)), 1.0, 0.5, [1j, 0.5])
    c = ModalContact(np.ones((2, 2)), 1.0, 0.5, "stuck")
    assert c.stuck and c.label == "stuck" and c.mean_load == math.inf
    with pytest.raises(FrictionInputError, match="`contacts` must be a sequence"):
        ModalSystem(mass=[1.0], freq_hz=[1.0], damping_ratio=[0.0], mode_shape=[1.0, 0.0],
                    force_amplitude=[1.0], contacts=5)
