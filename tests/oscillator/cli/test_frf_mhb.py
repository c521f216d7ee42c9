"""Tests of ``frictionfmu frf --harmonics H --samples S --model FILE``."""

import json

import pytest

from oscillator.cli import main
from oscillator.model.examples import EXAMPLES_DIR

EXAMPLES = EXAMPLES_DIR   # the package data (oscillator.model.example_path)


#: the labels of frf's progress lines (contact.cli_common.Progress) on stderr
PROGRESS_LABELS = ("harmonic balance", "time integration", "multi-harmonic balance (H = 5)",
                   "multi-harmonic balance (H = 3)")


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_frf_harmonics_json_has_the_single_term_fields_plus_harmonics(capsys):
    common = ("frf", "--normal-load", "2", "stuck", "--fmin", "1.0", "--fmax", "1.2", "--step", "0.01",
              "--json")
    rc, out, err = run(capsys, *common, "--provider", "exact")
    assert rc == 0, err
    st = json.loads(out)
    rc, out, err = run(capsys, *common, "--harmonics", "5", "--samples", "128")
    assert rc == 0, err
    d = json.loads(out)
    # --json: stdout holds the one object; stderr only progress lines (no live bar off a terminal)
    assert "\r" not in err and all(": " in ln and ln.split(": ")[0] in PROGRESS_LABELS for ln in err.splitlines())
    assert set(st) <= set(d) and d["harmonics"] == 5 and d["samples"] == 128
    for c_st, c in zip(st["curves"], d["curves"]):
        assert set(c_st) <= set(c) and c["harmonics"] == 5
        assert c["normal_load"] == c_st["normal_load"]
        assert len(c["freq_hz"]) == 21 and len(c["harmonic_amp_x"][0]) == 6
    # the stuck curve is linear: identical to the single-term path
    assert d["curves"][1]["amp_x"] == pytest.approx(st["curves"][1]["amp_x"], rel=1e-10)


def test_frf_without_new_flags_is_unchanged(capsys):
    rc, out, _ = run(capsys, "frf", "--normal-load", "5", "--fmin", "1.3", "--fmax", "1.32", "--step",
                     "0.01", "--provider", "exact", "--json")
    d = json.loads(out)
    assert rc == 0 and "harmonics" not in d and d["provider"] == "exact"


def test_frf_model_file_and_validation(capsys, tmp_path):
    png = tmp_path / "f.png"
    rc, out, err = run(capsys, "frf", "--model", EXAMPLES / "two_contacts.json", "--harmonics", "3",
                       "--samples", "64", "--fmin", "1.2", "--fmax", "1.3", "--step", "0.01",
                       "--validate", "--validate-step", "0.05", "--plot", png, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["n_contacts"] == 2 and d["curves"][0]["normal_load"] == [2.0, 1.0]
    assert len(d["validation"][0]["freq_hz"]) == 3 and d["max_abs_rel_dev"] < 0.02
    assert png.exists()
    # --normal-load with --model: every contact at that load
    rc, out, err = run(capsys, "frf", "--model", EXAMPLES / "two_contacts.json", "--harmonics", "3",
                       "--samples", "64", "--normal-load", "1", "5", "--fmin", "1.2", "--fmax", "1.22",
                       "--step", "0.01", "--json")
    assert rc == 0, err
    assert [c["normal_load"] for c in json.loads(out)["curves"]] == [[1.0, 1.0], [5.0, 5.0]]


def test_frf_model_single_term(capsys):
    """A model with one isotropic contact at a constant load runs the single-term path."""
    rc, out, err = run(capsys, "frf", "--model", EXAMPLES / "table1.json", "--fmin", "1.0", "--fmax",
                       "1.02", "--step", "0.01", "--provider", "exact", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["curves"][0]["normal_load"] == 2.0 and "harmonics" not in d


@pytest.mark.parametrize("argv,match", [
    (("--harmonics", "0"), "`--harmonics` must be an integer >= 1"),
    (("--harmonics", "5", "--samples", "8"), "`samples` must be an integer >= 24"),
    (("--model", "nope.json", "--harmonics", "3"), "could not be read"),
    (("--model", str(EXAMPLES / "two_contacts.json")), "use `--harmonics H`"),
    (("--model", str(EXAMPLES / "table1_modes.csv")), "`--normal-load` must be given"),
])
def test_frf_bad_input_exit_2(capsys, argv, match):
    rc, out, err = run(capsys, "frf", "--fmin", "1.0", "--fmax", "1.1", "--step", "0.05", *argv, "--json")
    assert rc == 2
    assert match in json.loads(out)["error"]
