"""Tests of the oscillator subcommands of the ``frictionfmu`` CLI (frf, timeint, optimum;
``oscillator/cli/frf.py``)."""

import json

import pytest

from oscillator.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_frf_json(capsys):
    rc, out, err = run(capsys, "frf", "--normal-load", "0", "5", "stuck", "--fmin", "1.2",
                       "--fmax", "1.5", "--step", "0.01", "--provider", "exact", "--json")
    assert rc == 0, err
    d = json.loads(out)  # exactly one JSON object
    assert [c["normal_load"] for c in d["curves"]] == [0.0, 5.0, "stuck"]
    c = d["curves"][1]
    assert len(c["freq_hz"]) == 31 == len(c["amp_x"]) == len(c["amp_y"]) == len(c["aspect_ratio"])
    pk = c["peaks"][0]
    assert {"freq_hz", "amp_x", "aspect_ratio"} <= set(pk)
    assert 1.2 < pk["freq_hz"] < 1.5
    assert err == ""  # no progress bar with --json


def test_frf_validate_and_plot(capsys, tmp_path):
    png = tmp_path / "fig8.png"
    rc, out, err = run(capsys, "frf", "--normal-load", "5", "--fmin", "1.3", "--fmax", "1.4",
                       "--step", "0.01", "--provider", "exact", "--validate", "--validate-step",
                       "0.05", "--plot", str(png), "--json")
    assert rc == 0, err
    d = json.loads(out)
    v = d["validation"][0]
    assert len(v["freq_hz"]) == 3 and v["max_abs_rel_dev"] < 0.02
    assert png.exists() and png.stat().st_size > 1000


def test_frf_text(capsys):
    rc, out, _ = run(capsys, "frf", "--normal-load", "stuck", "--fmin", "1.3", "--fmax", "1.4",
                     "--step", "0.005")
    assert rc == 0 and "1.348" in out


def test_timeint_json(capsys):
    rc, out, err = run(capsys, "timeint", "--normal-load", "5", "--freq", "1.3", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert {"amp_x", "amp_y", "aspect_ratio", "cycles", "periodicity_residual"} <= set(d)
    assert d["success"] and d["periodicity_residual"] < 1e-9
    assert d["amp_x"] == pytest.approx(0.12629, rel=1e-3)  # HB gives 0.1264 here (test_harmonic_balance)


def test_timeint_not_periodic_exit_1(capsys):
    rc, out, _ = run(capsys, "timeint", "--normal-load", "5", "--freq", "1.3", "--max-periods",
                     "3", "--json")
    assert rc == 1 and json.loads(out)["success"] is False


def test_optimum_json(capsys):
    rc, out, err = run(capsys, "optimum", "--fmin", "0.9", "--fmax", "1.5", "--step", "0.02",
                       "--bounds", "1", "4", "--n-scan", "3", "--xtol", "0.1", "--provider",
                       "exact", "--json")
    assert rc in (0, 1), err
    d = json.loads(out)
    assert 1.0 <= d["normal_load"] <= 4.0 and d["peak_amp_x"] > 0


@pytest.mark.parametrize("argv", [
    ("timeint", "--normal-load", "loose", "--freq", "1.0", "--json"),
    ("timeint", "--normal-load", "-1", "--freq", "1.0", "--json"),
    ("frf", "--normal-load", "5", "--fmin", "1.5", "--fmax", "1.0", "--json"),
    ("frf", "--normal-load", "5", "--step", "0", "--json"),
])
def test_bad_input_exit_2(capsys, argv):
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    assert "error" in json.loads(out) and "error" in err
