"""Tests of ``frictionfmu nlmode --model FILE --mode K --amplitude A0 A1``."""

import json

import pytest

from oscillator.cli import main
from oscillator.model.examples import EXAMPLES_DIR


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_nlmode_json_points_at_the_requested_amplitudes(capsys, tmp_path):
    png = tmp_path / "bb.png"
    rc, out, err = run(capsys, "nlmode", "--model", EXAMPLES_DIR / "table1.json", "--mode", "0",
                       "--amplitude", "0.001", "10", "--points", "9", "--harmonics", "3", "--samples", "64",
                       "--plot", png, "--json")
    assert rc == 0, err
    d = json.loads(out)
    # --json: stdout the one object, stderr the progress lines (plain off a terminal), ending done
    assert err.splitlines()[-1].startswith("nonlinear mode 0 (amplitudes): 9/9 done")
    assert d["success"] is True and d["harmonics"] == 3 and len(d["points"]) == 9
    p = d["points"]
    assert p[0]["modal_amplitude"] == 0.001 and p[-1]["modal_amplitude"] == 10.0
    assert {"modal_amplitude", "freq_hz", "damping_ratio", "energy_per_cycle", "contact_regimes",
            "open_fraction", "harmonic_content", "residual", "success"} <= set(p[0])
    # stuck linear mode of Table 1 at small amplitude: sqrt(0.9^2 + 40 / (2 pi)^2) Hz
    assert p[0]["freq_hz"] == pytest.approx(1.3502636173812, rel=1e-12)
    assert p[0]["contact_regimes"] == ["stuck"] and p[-1]["contact_regimes"] == ["stick-slip"]
    assert p[-1]["freq_hz"] < p[0]["freq_hz"]
    assert png.exists() and d["file"] == str(png)


def test_nlmode_text(capsys):
    rc, out, err = run(capsys, "nlmode", "--model", EXAMPLES_DIR / "table1_3d.json", "--mode", "1",
                       "--amplitude", "0.01", "1", "--points", "3", "--harmonics", "3", "--samples", "64")
    assert rc == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("nonlinear mode 1 (EPMC, H = 3, S = 64)") and len(lines) == 5


@pytest.mark.parametrize("argv, msg", [
    (["--mode", "2", "--amplitude", "0.01", "1"], "`mode` must be < the number of modes 2"),
    (["--mode", "0", "--amplitude", "1", "0.01"], "`--amplitude` must be two modal amplitudes 0 < A0 < A1"),
    (["--mode", "0", "--amplitude", "0.01", "1", "--points", "1"], "`--points` must be an integer >= 2"),
    (["--mode", "0", "--amplitude", "0.01", "1", "--harmonics", "0"], "harmonics"),
])
def test_nlmode_bad_input_exits_2(capsys, argv, msg):
    rc, out, err = run(capsys, "nlmode", "--model", EXAMPLES_DIR / "table1.json", *argv, "--json")
    assert rc == 2 and msg in err and "Traceback" not in err


def test_nlmode_not_converged_exits_1(capsys):
    # a Newton tolerance below the rounding of the residual (5e-17): the continuation stops
    rc, out, err = run(capsys, "nlmode", "--model", EXAMPLES_DIR / "table1.json", "--mode", "0",
                       "--amplitude", "0.001", "10", "--points", "5", "--tol", "1e-17", "--json")
    d = json.loads(out)
    assert rc == 1 and d["success"] is False and "ds_min" in d["message"]
    assert 1 <= len(d["points"]) < 5
