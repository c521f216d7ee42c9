"""Tests of the oscillator subcommands of the ``frictionfmu`` CLI (frf, timeint, optimum;
``oscillator/cli/frf.py``)."""

import json

import pytest

from oscillator.cli import main


#: the labels of frf's progress lines (contact.cli_common.Progress) on stderr
PROGRESS_LABELS = ("harmonic balance", "time integration", "multi-harmonic balance (H = 5)",
                   "multi-harmonic balance (H = 3)")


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
    # --json: stdout holds the one object; stderr only progress lines (no live bar off a terminal)
    assert "\r" not in err and all(": " in ln and ln.split(": ")[0] in PROGRESS_LABELS for ln in err.splitlines())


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


# ------------------------------------------------------------------ issue 13: hostile arguments
import math  # noqa: E402
import os  # noqa: E402

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def _no_nan(token):
    raise AssertionError(f"non-standard JSON constant {token!r}")


def one_json(out):
    assert out.endswith("\n") and out.count("\n") == 1, out
    return json.loads(out, parse_constant=_no_nan)


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("plot", ["x.xyz", ".", "x", "sub", "sub/", "no/such/x.png", ""])
def test_frf_bad_plot_is_refused_at_parse_time(capsys, cwd, plot):
    """Issue: `frf --plot x.xyz` gave a traceback after the computation; `--plot .` wrote
    `.png` with "file": "." in the JSON.  Now argparse refuses it (exit 2, one JSON object
    naming --plot) before any harmonic balance, and nothing is written."""
    (cwd / "sub").mkdir()
    rc, out, err = run(capsys, "frf", "--normal-load", "5", "--fmin", "1.3", "--fmax", "1.31",
                       "--step", "0.01", "--plot", plot, "--json")
    p = one_json(out)
    assert rc == 2 and set(p) == {"error"} and "--plot" in p["error"] and "Traceback" not in err
    assert sorted(x.name for x in cwd.iterdir()) == ["sub"] and not any((cwd / "sub").iterdir())


def test_frf_json_names_the_file_written(capsys, cwd):
    (cwd / "sub").mkdir()
    rc, out, _ = run(capsys, "frf", "--normal-load", "5", "--fmin", "1.3", "--fmax", "1.31",
                     "--step", "0.01", "--plot", "sub/f.SVG", "--json")
    p = one_json(out)
    assert rc == 0 and p["file"] == "sub/f.SVG"
    assert [x.name for x in (cwd / "sub").iterdir()] == ["f.SVG"]
    assert (cwd / "sub" / "f.SVG").read_bytes().startswith(b"<?xml")


def test_frf_full_disk_is_exit_2(capsys, cwd, monkeypatch):
    """The figure cannot be written (ENOSPC mid-write): exit 2, one JSON object, no file left."""
    import errno

    from matplotlib.figure import Figure

    def savefig(self, fname, *args, **kw):
        fname.write(b"\x89PNG half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", savefig)
    rc, out, err = run(capsys, "frf", "--normal-load", "5", "--fmin", "1.3", "--fmax", "1.31",
                       "--step", "0.01", "--plot", "f.png", "--json")
    p = one_json(out)
    assert rc == 2 and p == {"error": "`--plot` could not be written to 'f.png': No space left on device"}
    assert "Traceback" not in err and not any(cwd.iterdir())


@pytest.mark.parametrize("argv, name", [
    (("timeint", "--normal-load", "5", "--freq", "1.3", "--steps-per-period", "1000000000"),
     "`steps_per_period` must be <= "),
    (("timeint", "--normal-load", "5", "--freq", "1.3", "--max-periods", "1000000000000"),
     "`max_periods` must be <= "),
    (("timeint", "--normal-load", "5", "--freq", "1e-300"), "`steps_per_period` must be >= 9.37e+300 "),
])
def test_timeint_sizes_exit_2(capsys, cwd, argv, name):
    """Issue: steps_per_period = 10**9 was killed by the OS; now exit 2 naming the parameter."""
    rc, out, err = run(capsys, *argv, "--json")
    p = one_json(out)
    assert rc == 2 and set(p) == {"error"} and p["error"].startswith(name) and "Traceback" not in err


NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "1.7976931348623157e308", "1e-320",
                     "-0", "-1", "0", "", " ", "x", "1e", "stuck", "0x10", "1_000"]),
    st.text(max_size=5))
VALID_LOAD = st.one_of(st.sampled_from(["0", "5", "stuck", "STUCK", "infinity", "1e308", "1e-300"]),
                       st.floats(0, 30).map(repr))
LOAD = st.one_of(NUMBER, VALID_LOAD, VALID_LOAD)


@st.composite
def frf_argv(draw):
    """``frf`` arguments: hostile numbers anywhere, or a small valid grid (so that the harmonic
    balance runs: at most 13 frequencies, bounded time) with hostile loads and options."""
    loads = draw(st.lists(LOAD, min_size=1, max_size=2))
    argv = ["frf"] + (["--normal-load"] + loads if draw(st.integers(0, 5)) else [])  # else Fig. 8's
    if draw(st.integers(0, 3)) > 0:
        fmin = draw(st.one_of(st.floats(0.5, 2.0), st.sampled_from([1e-308, 1e5, 1e300])))
        n = draw(st.integers(1, 12))
        step = draw(st.sampled_from([1e-3, 1e-2, 0.05])) * (fmin if fmin > 2 else 1.0)
        argv += ["--fmin", repr(fmin), "--fmax", repr(fmin + n * step), "--step", repr(step)]
    else:
        grid = {"--fmin": "0.8", "--fmax": "1.7", "--step": "0.0025"}  # the defaults
        for opt in grid:
            if draw(st.booleans()):
                grid[opt] = draw(NUMBER)
        try:
            n = (float(grid["--fmax"]) - float(grid["--fmin"])) / float(grid["--step"])
        except (ValueError, ZeroDivisionError):
            n = 0.0
        if n > 12:  # a valid grid of many frequencies: keep the run short
            grid["--step"] = repr(float(grid["--fmax"]) - float(grid["--fmin"]))
        argv += [t for kv in grid.items() for t in kv]
    argv += ["--provider", draw(st.sampled_from(["auto", "table", "exact", "path", "auto", "bogus"]))]
    if draw(st.integers(0, 5)) == 0:
        argv += ["--validate", "--validate-step", draw(st.one_of(NUMBER, st.just("1e300")))]
    if draw(st.booleans()):
        argv += ["--plot", draw(st.sampled_from(["f.png", "f.pdf", "f.xyz", ".", "", "f", "no/f.png"]))]
    if draw(st.integers(0, 5)) == 0:
        argv += ["--harmonics", draw(st.sampled_from(["0", "-1", "x", "1e3", "1000000000"])),
                 "--samples", draw(st.sampled_from(["-5", "1000000000000", "1e9", "x"]))]
    return argv


@settings(deadline=None, max_examples=40, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(argv=frf_argv(), json_flag=st.booleans())
@pytest.mark.timeout(300)
def test_frf_any_argument(capsys, cwd, argv, json_flag):
    """Exit 0, 1 or 2; with --json exactly one JSON object (``error`` iff exit 2); no traceback;
    no file but the --plot one, and that one only on exit 0 or 1."""
    argv = argv + (["--json"] if json_flag else [])
    rc, out, err = run(capsys, *argv)
    assert rc in (0, 1, 2) and "Traceback" not in err
    if json_flag:
        p = one_json(out)
        assert ("error" in p) == (rc == 2)
        if rc == 0:
            for c in p["curves"]:
                assert all(a is None or (a >= 0 and math.isfinite(a)) for a in c["amp_x"])
    written = sorted(x.name for x in cwd.iterdir())
    plot = argv[argv.index("--plot") + 1] if "--plot" in argv else None
    if rc in (0, 1) and plot is not None:
        assert written == [plot]
        os.unlink(cwd / plot)
    else:
        assert written == []


@pytest.mark.parametrize("argv, words", [
    (["--harmonics", "3", "--samples", "1000000000000"], ["`samples` must be <=", "GB"]),
    (["--fmin", "1e307", "--fmax", "1.1e307", "--step", "1e306"], ["`freqs_hz`", "`fmax`", "[Hz]"]),
    (["--step", "1e-300"], ["`step` must be >= 9e-08", "1e+07"]),
])
def test_frf_hostile_sizes_issue13(capsys, argv, words):
    """Issue 13: each is exit 2 with one JSON object naming the user's parameter and its bound, no
    warnings on stderr, no internal names ("`z`") and no 300-digit numbers."""
    rc, out, err = run(capsys, "frf", *argv, "--json")
    p = one_json(out)
    assert rc == 2 and all(w in p["error"] for w in words), p
    assert "`z`" not in p["error"] and len(p["error"]) < 300
    assert "Warning" not in err and "Traceback" not in err


# ------------------------------------------------------------------ issue 19: hostile arguments
BIG = "9" * 400


@pytest.mark.parametrize("argv, option", [
    (("timeint", "--normal-load", "5", "--freq", "1.3", "--max-periods", BIG), "--max-periods"),
    (("timeint", "--normal-load", "5", "--freq", "1.3", "--steps-per-period", BIG), "--steps-per-period"),
    (("frf", "--harmonics", "3", "--samples", BIG), "--samples"),
    (("frf", "--harmonics", "-" + BIG), "--harmonics"),
    (("optimum", "--n-scan", BIG), "--n-scan"),
])
def test_a_400_digit_count_is_exit_2(capsys, cwd, argv, option):
    """Issue 19: `timeint --max-periods` (or `--steps-per-period`) with 400 digits was an
    OverflowError traceback (the memory message divided the count by 1e9); every count is now an
    integer of at most 18 digits, refused when the arguments are parsed."""
    rc, out, err = run(capsys, *argv, "--json")
    p = one_json(out)
    assert rc == 2 and p["error"] == f"argument {option}: invalid integer: {argv[-1][:12]}... (400 digits; at most 18)"
    assert "Traceback" not in err and len(err) < 1000


def test_optimum_scan_is_bounded(capsys, cwd, monkeypatch):
    """Issue 19: `optimum --n-scan 100000000` ran without bound (1e8 harmonic-balance sweeps); the
    scan is bounded like every other grid (MAX_SCAN_LOADS), refused before any sweep."""
    from oscillator.balance import single
    from oscillator.balance.single import MAX_SCAN_LOADS

    def no_sweep(*a, **k):
        raise AssertionError("a harmonic-balance sweep ran")

    monkeypatch.setattr(single, "harmonic_balance", no_sweep)
    rc, out, err = run(capsys, "optimum", "--n-scan", "100000000", "--json")
    p = one_json(out)
    assert rc == 2 and p["error"].startswith(f"`n_scan` must be an integer in [3, {MAX_SCAN_LOADS}]")
    assert "got 100000000" in p["error"] and "Traceback" not in err
    assert f"at most {MAX_SCAN_LOADS}" in " ".join(run(capsys, "optimum", "--help")[1].split())
