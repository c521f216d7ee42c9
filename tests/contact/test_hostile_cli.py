"""Issue 13 (hardening), contact part: the exit-code contract of contact's subcommands.

0 success, 1 a computation did not converge (one JSON object with
``"success": false``), 2 invalid input (``frictionfmu: error: ...`` naming the
parameter; with ``--json`` the one object ``{"error": ...}``); never a
traceback, and no file written for an invalid invocation.  The CLI runs
in-process (``contact.cli.main``) in an empty working directory.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import contact
from contact import cli, ellipse


def _no_nan(token):
    raise AssertionError(f"non-standard JSON constant {token!r}")


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


# -------------------------------------------------------------------------- reproducers
def test_df_one_and_one_plus_eps(run_json, cwd):
    """Issue: exit 0 with fc = -1.9e-7 and energy -1.2e-6."""
    rc, p, err = run_json("df", "1.0", "1.0000000000000002")
    assert rc == 0 and err == ""
    assert p["fc_u"] > 0 and p["fc_v"] > 0 and p["energy"] > 0
    assert p["fc_u"] == pytest.approx(math.sqrt(2.0 ** -52), rel=1e-6)  # Riccati: sqrt(a + b - 2)


def test_df_just_above_one(run_json, cwd):
    """Issue: a traceback, exit 1 and no JSON (RuntimeError "fixed-point residual")."""
    rc, p, err = run_json("df", "1.000000000001", "1.0")
    assert rc == 0 and p["regime"] == "slip" and p["fc_u"] > 0


@pytest.mark.parametrize("argv", [("boundary", "1.0000000000001"), ("boundary", "1e300"),
                                  ("boundary", "1.7e308")])
def test_boundary_near_one_and_huge(run_json, cwd, argv):
    """Issue: scipy's "f(a) and f(b) must have different signs" as a traceback."""
    rc, p, _ = run_json(*argv)
    a = float(argv[1])
    assert rc == 0 and 0 < p["b_critical"] < a
    assert p["b_critical"] == contact.full_slip_boundary(a)


def test_diagram_amax_near_one(run_json, cwd):
    """Issue: `diagram --amax 1.0000000000001` crashed; one ulp above 1 leaves too little room."""
    rc, p, _ = run_json("diagram", "--amax", "1.0000000000001", "--plot", "d.png")
    assert rc == 0 and (cwd / "d.png").is_file()
    assert all(a > 1.0 for a in p["a"]) and all(0 < b < 1 for b in p["b_critical"])
    (cwd / "d.png").unlink()
    rc, p, err = run_json("diagram", "--amax", "1.0000000000000002", "--plot", "d.png")
    assert rc == 2 and "`amax`" in p["error"] and "`amax`" in err
    assert not any(cwd.iterdir())


@pytest.mark.parametrize("plot", ["x.xyz", ".", "x", "sub", "sub/"])
def test_trajectory_bad_plot_names_the_option(run_json, cwd, plot):
    """Issue: `--plot x.xyz` gave a traceback; `--plot .` wrote `.png` while the JSON said "."."""
    (cwd / "sub").mkdir()
    rc, p, err = run_json("trajectory", "2", "1", "--plot", plot)
    assert rc == 2 and "--plot" in p["error"] and "--plot" in err
    assert sorted(x.name for x in cwd.iterdir()) == ["sub"] and not any((cwd / "sub").iterdir())


def test_trajectory_json_names_the_file_written(run_json, cwd):
    rc, p, _ = run_json("trajectory", "2", "1", "--plot", "t.PDF")
    assert rc == 0 and p["file"] == "t.PDF" and (cwd / "t.PDF").is_file()
    assert sorted(x.name for x in cwd.iterdir()) == ["t.PDF"]


@pytest.mark.parametrize("argv", [("df", "1e10", "0.5"), ("df", "1e300", "1e150"),
                                  ("trajectory", "1e10", "0.5", "--plot", "t.png")])
def test_large_a_answers(run_json, cwd, argv):
    """Issue: > 40 s (describing_function, steady_state at 1e10) or an error (1e300)."""
    rc, p, _ = run_json(*argv)
    assert rc == 0
    assert p.get("success", True) and p["energy"] > 0


@pytest.mark.parametrize("argv, name", [
    (("df", "1e301", "1"), "`a`"),
    (("df", "2", "nan"), "`b`"),
    (("trajectory", "2", "1e309", "--plot", "t.png"), "`b`"),
    (("diagram", "--plot", "d.png", "--n", "100000"), "`n`"),
    (("diagram", "--plot", "d.png", "--n", "1"), "`n`"),
    (("surfaces", "--plot", "s.png", "--method", "exact", "--n", "500"), "`n`"),
    (("surfaces", "--plot", "s.png", "--amax", "inf"), "`amax`"),
    (("boundary", "1"), "`a`"),
])
def test_invalid_input_exit_2_and_no_file(run, run_json, cwd, argv, name):
    rc, out, err = run(*argv)
    assert rc == 2 and out == "" and err.startswith("frictionfmu: error: ") and name in err
    rc, p, _ = run_json(*argv)
    assert rc == 2 and set(p) == {"error"} and name in p["error"]
    assert not any(cwd.iterdir())


def test_solver_failure_is_exit_1_with_json(run, run_json, cwd, monkeypatch):
    """A RuntimeError of a solver: exit 1, one JSON object with success false, no traceback."""
    def fail(*args, **kw):
        raise RuntimeError("fixed-point residual 1 rad above 1e-9")

    monkeypatch.setattr(ellipse, "describing_function", fail)
    rc, p, err = run_json("df", "2", "1")
    assert rc == 1 and p["success"] is False and "fixed-point residual" in p["message"]
    assert "warning" in err
    rc, out, err = run("df", "2", "1")  # text mode: the generic rendering
    assert rc == 1 and "success" in out and "Traceback" not in err


# -------------------------------------------------------------------- hostile arguments
NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                    st.sampled_from(["1", "1.0000000000000002", "0.9999999999999999", "1e308", "-0",
                                     "1e-320", "0x10", "1_000", "", " ", "nan", "-inf", "1e", "é"]),
                    st.text(max_size=6))


@settings(deadline=None, max_examples=150, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cmd=st.sampled_from(["df", "boundary"]), x=NUMBERS, y=NUMBERS, method=st.sampled_from(["exact", "table"]),
       json_flag=st.booleans())
@pytest.mark.timeout(300)
def test_df_and_boundary_any_argument(capsys, cwd, cmd, x, y, method, json_flag):
    argv = [cmd, x] + ([y, "--method", method] if cmd == "df" else [])
    if json_flag:
        argv.append("--json")
    rc = cli.main(argv, registrars=())
    out, err = capsys.readouterr()
    assert rc in (0, 1, 2)
    if json_flag:
        p = json.loads(out, parse_constant=_no_nan)
        assert ("error" in p) == (rc == 2)
        if rc == 0 and cmd == "df":
            assert p["fc_u"] >= 0 and p["fc_v"] >= 0 and p["energy"] >= 0
    if rc == 2:
        assert "error:" in err
    assert "Traceback" not in err
    assert not any(cwd.iterdir())


@settings(deadline=None, max_examples=25, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(a=NUMBERS, b=NUMBERS, plot=st.sampled_from(["t.png", "t.xyz", ".", "", "t", "t.svg", "no/such/t.png"]))
@pytest.mark.timeout(300)
def test_trajectory_any_argument(capsys, cwd, a, b, plot):
    rc = cli.main(["trajectory", a, b, "--plot", plot, "--json"], registrars=())
    out, err = capsys.readouterr()
    p = json.loads(out, parse_constant=_no_nan)
    assert rc in (0, 1, 2) and ("error" in p) == (rc == 2)
    written = sorted(x.name for x in cwd.iterdir())
    if rc == 0:
        assert written == [p["file"]]
        os.unlink(cwd / p["file"])
    else:
        assert written == []


# ------------------------------------------------------------------ the --plot file itself
def one_json(out: str) -> dict:
    """The one JSON object of a ``--json`` run (a single line, strict JSON)."""
    assert out.endswith("\n") and out.count("\n") == 1, out
    return json.loads(out, parse_constant=_no_nan)


MAGIC = {"png": b"\x89PNG", "pdf": b"%PDF", "svg": b"<?xml", "svgz": b"\x1f\x8b", "eps": b"%!PS",
         "ps": b"%!PS", "jpg": b"\xff\xd8", "jpeg": b"\xff\xd8", "tif": b"II*\x00", "tiff": b"II*\x00",
         "webp": b"RIFF", "pgf": b"%% Creator"}


@pytest.mark.parametrize("ext", sorted(MAGIC))
def test_every_format_writes_exactly_the_named_file(run_json, cwd, ext):
    """The format is the extension's (given to matplotlib explicitly): the file written is the
    one named and the JSON says so; no temporary file is left.  ``.pgf`` needs a TeX system:
    without one it is exit 2 naming --plot, and nothing is written."""
    name = f"t.{ext.upper() if ext == 'png' else ext}"
    rc, p, err = run_json("trajectory", "2", "1", "--plot", name)
    written = sorted(x.name for x in cwd.iterdir())
    if ext == "pgf" and rc == 2:
        assert "`--plot` could not be written to 't.pgf'" in p["error"] and written == []
        return
    assert rc == 0, err
    assert p["file"] == name and written == [name]
    assert (cwd / name).read_bytes()[:len(MAGIC[ext])] == MAGIC[ext]  # the extension's format


def _disk_full(monkeypatch):
    """matplotlib writes part of the figure, then the disk is full (ENOSPC)."""
    import errno

    from matplotlib.figure import Figure

    def savefig(self, fname, *args, **kw):
        fname.write(b"\x89PNG half a figure")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", savefig)


def test_full_disk_leaves_no_file_and_keeps_the_old_one(run, cwd, monkeypatch):
    """Issue: a full disk left files cut mid-write.  Now: exit 2, one JSON object naming --plot,
    no traceback, no temporary file, and an existing figure is left as it was."""
    (cwd / "t.png").write_bytes(b"the old figure")
    _disk_full(monkeypatch)
    rc, out, err = run("trajectory", "2", "1", "--plot", "t.png", "--json")
    p = one_json(out)
    assert rc == 2 and set(p) == {"error"} and "Traceback" not in err
    assert p["error"] == "`--plot` could not be written to 't.png': No space left on device"
    assert sorted(x.name for x in cwd.iterdir()) == ["t.png"]
    assert (cwd / "t.png").read_bytes() == b"the old figure"


def test_read_only_folder_is_exit_2(run, cwd, monkeypatch):
    """A read-only output folder: exit 2 with one JSON object, no traceback, nothing written.
    As root a mode-0500 folder is still writable, so there the refusal is simulated at the
    file creation (EACCES, as the kernel gives a non-root user)."""
    import errno

    ro = cwd / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        probe = ro / "probe"
        try:
            probe.touch()
            probe.unlink()
            writable = True
        except PermissionError:
            writable = False
        if writable:
            real_open = os.open

            def refuse(path, flags, *a):
                if str(path).startswith(str(ro)) or str(path).startswith("ro/"):
                    raise PermissionError(errno.EACCES, "Permission denied", path)
                return real_open(path, flags, *a)

            monkeypatch.setattr(os, "open", refuse)
        rc, out, err = run("trajectory", "2", "1", "--plot", "ro/t.png", "--json")
        monkeypatch.undo()
        p = one_json(out)
        assert rc == 2 and set(p) == {"error"} and "Traceback" not in err
        assert p["error"] == "`--plot` could not be written to 'ro/t.png': Permission denied"
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o700)


def test_missing_folder_is_refused_before_the_computation(run_json, cwd):
    rc, p, err = run_json("trajectory", "2", "1", "--plot", "no/such/t.png")
    assert rc == 2 and "argument --plot: `--plot` must be in an existing folder" in p["error"]
    assert not any(cwd.iterdir())


# --------------------------------------------------------- the argument space, token by token
POSITIONAL = {"df": 2, "boundary": 1, "trajectory": 2}
VALID_AXIS = st.floats(0, 20).map(repr)
SMALL = st.one_of(NUMBERS, VALID_AXIS, VALID_AXIS, VALID_AXIS)  # valid axes as well as hostile ones
OPTIONS = st.one_of(
    st.just(["--json"]),
    st.sampled_from(["t.png", "t.svg", ".", "t.xyz", "", "no/t.png", "t.png/"]).map(lambda f: ["--plot", f]),
    st.sampled_from(["exact", "table", "path", ""]).map(lambda m: ["--method", m]),
    st.sampled_from([["--bogus"], ["--"], ["-1"], ["--n", "3"], ["--plot"], ["--method"], ["-h"]]))


@settings(deadline=None, max_examples=120, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cmd=st.sampled_from(sorted(POSITIONAL)), extra=st.sampled_from([0, 0, 0, -1, 1]),
       data=st.data())
@pytest.mark.timeout(300)
def test_any_argument_list(capsys, cwd, cmd, extra, data):
    """Any argument list (positionals hostile or not, options in any order, repeated, unknown):
    exit 0, 1 or 2; with --json exactly one JSON object; no traceback; at most the one --plot
    file written, and only on success (`trajectory --json` without --plot: none)."""
    pos = data.draw(st.lists(SMALL, min_size=max(POSITIONAL[cmd] + extra, 0),
                             max_size=max(POSITIONAL[cmd] + extra, 0)))
    opts = data.draw(st.lists(OPTIONS, max_size=2))
    if cmd == "trajectory" and data.draw(st.booleans()):
        opts.append(["--plot", "t.png"])
    argv = [cmd] + pos + [t for o in data.draw(st.permutations(opts)) for t in o]
    rc = cli.main(argv, registrars=())
    out, err = capsys.readouterr()
    assert rc in (0, 1, 2) and "Traceback" not in err
    helped = rc == 0 and "usage:" in out  # -h: argparse's help, nothing computed
    if "--json" in argv and not helped:
        p = one_json(out)
        assert ("error" in p) == (rc == 2)
    written = sorted(x.name for x in cwd.iterdir())
    if rc in (0, 1) and cmd == "trajectory" and not helped and "--plot" in argv:  # else --json only
        assert len(written) == 1 and written[0] == argv[len(argv) - 1 - argv[::-1].index("--plot") + 1]
        os.unlink(cwd / written[0])
    else:
        assert written == []


@pytest.mark.parametrize("extra", [["--json"], []])
def test_reader_that_leaves_gets_no_traceback(extra):
    """``frictionfmu boundary 2 | head -c 0``: stdout is a pipe whose reader has gone (EPIPE when the
    answer is written). It ended in a ``BrokenPipeError`` traceback; now nothing on stderr, exit 0."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")])))
    p = subprocess.Popen([sys.executable, "-m", "oscillator.cli", "boundary", "2", *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    p.stdout.close()                                  # the reader leaves before the answer comes
    err = p.stderr.read().decode()
    assert p.wait(timeout=300) == 0 and err == "", err
