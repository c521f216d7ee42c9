"""Tests of :mod:`contact.cli_common`, the shared CLI toolkit.

No numerics here: the references are the output contract of the module
docstring (exit codes 0/1/2, one strict JSON object with ``--json``, errors on
stderr), the JSON encoding rules of :func:`to_jsonable` and the rule that the
progress bar draws only on a terminal and never with ``--json``.
"""

from __future__ import annotations

import argparse
import sys
import io
import json

import numpy as np
import pytest

from contact import FrictionInputError
from contact import cli_common as cc


# ------------------------------------------------------------------ parsing
@pytest.mark.parametrize("text, value", [("2", 2.0), ("-1.5e3", -1500.0), (" 0.25 ", 0.25)])
def test_parse_real(text, value):
    assert cc.parse_real(text) == value


def test_parse_real_passes_nonfinite_to_the_library():
    assert np.isnan(cc.parse_real("nan")) and cc.parse_real("inf") == float("inf")


@pytest.mark.parametrize("text", ["", "x", "1,5", "2 3", "0x10"])
def test_parse_real_errors(text):
    with pytest.raises(argparse.ArgumentTypeError, match="invalid number"):
        cc.parse_real(text)


def test_plot_path():
    assert cc.plot_path("a.png") == "a.png"
    with pytest.raises(argparse.ArgumentTypeError, match="must not be empty"):
        cc.plot_path("")


# ------------------------------------------------------------------- output
def test_to_jsonable():
    obj = {1: np.float64(0.5), "a": (np.int64(3), np.bool_(True)), "nan": float("nan"),
           "inf": -np.inf, "arr": np.array([[1.0, np.nan]]), "none": None, "s": "x",
           "f32": np.float32(0.25), "obj": object}
    out = cc.to_jsonable(obj)
    assert out == {"1": 0.5, "a": [3, True], "nan": None, "inf": None, "arr": [[1.0, None]],
                   "none": None, "s": "x", "f32": 0.25, "obj": str(object)}
    assert type(out["a"][0]) is int and type(out["a"][1]) is bool
    json.dumps(out, allow_nan=False)  # strict JSON


def test_dumps_is_strict_json():
    text = cc.dumps({"x": float("nan"), "y": [np.inf, 1]})
    assert text == '{"x": null, "y": [null, 1]}'


def test_format_text():
    text = cc.format_text({"a": 1.0 / 3.0, "l": [0.5, "s"], "e": []})
    assert text.splitlines() == [f"{'a':>16}: 0.3333333333", f"{'l':>16}: 0.5, s", f"{'e':>16}: -"]


def test_save_figure(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure()
    out = cc.save_figure(fig, str(tmp_path / "f.png"))
    assert (tmp_path / "f.png").read_bytes().startswith(b"\x89PNG")
    assert out == str(tmp_path / "f.png")
    with pytest.raises(FrictionInputError, match="`--out` must be in an existing folder"):
        cc.save_figure(plt.figure(), str(tmp_path / "missing" / "f.png"), option="--out")
    assert not (tmp_path / "missing").exists()


# ----------------------------------------------------------------- progress
class _Stream(io.StringIO):
    def __init__(self, tty: bool):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


class _Clock:
    """A fake clock [s] (no timed assertion: the test sets the time)."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_progress_writes_plain_lines_without_a_terminal():
    """Issue 19: a report run was silent for 204 s with stderr not a terminal.  Now: a line at
    the start, one per 10 % or 10 s, one at the end; no carriage return, no bar."""
    s, clock = _Stream(tty=False), _Clock()
    bar = cc.Progress("sweep", stream=s, clock=clock)
    assert bar.enabled and not bar.live
    bar(0, 0)                                   # started, total not known yet
    for i in range(1, 201):                     # 200 quick steps: 10 % lines, not 200 lines
        clock.t = 0.01 * i
        bar(i, 200, {"row": i})                 # run_sweep's row is ignored
    lines = s.getvalue().splitlines()
    assert lines[0] == "sweep: started" and lines[-1] == "sweep: 200/200 done, 2.0 s"
    assert lines[1] == "sweep: 1/200 (0 %), 0.0 s" and "sweep: 20/200 (10 %), 0.2 s" in lines
    assert len(lines) == 12 and "\r" not in s.getvalue() and "#" not in s.getvalue()
    bar(200, 200)                               # the end is written once
    bar.close()
    assert s.getvalue().count("done") == 1


def test_progress_plain_lines_every_interval_for_slow_work():
    s, clock = _Stream(tty=False), _Clock()
    bar = cc.Progress("slow", stream=s, clock=clock, interval=10.0)
    for i in range(1, 6):                       # 1 % steps, 4 s apart: a line per 10 s
        clock.t = 4.0 * i
        bar(i, 100)
    assert s.getvalue().splitlines() == ["slow: 1/100 (1 %), 4.0 s", "slow: 4/100 (4 %), 16.0 s"]
    for k in range(5):                          # a status without a total: once per interval too
        clock.t = 30.0 + 4.0 * k
        bar.status(f"period {k}")
    assert s.getvalue().splitlines()[2:] == ["slow: period 0, 30.0 s", "slow: period 3, 42.0 s"]
    bar.note("compiling")                       # a note is written at once
    assert s.getvalue().endswith("slow: compiling\n")


def test_progress_with_json_still_reports_on_stderr():
    """``--json`` keeps stdout to its one object; progress on stderr goes on.  Only a bar drawn
    on stdout itself is silent with ``json``."""
    s = _Stream(tty=False)
    bar = cc.Progress.for_args(argparse.Namespace(json=True), "work", stream=s)
    bar(1, 2)
    bar(2, 2)
    assert s.getvalue().startswith("work: 1/2 (50 %), ")
    assert s.getvalue().splitlines()[-1].startswith("work: 2/2 done, ")
    assert not cc.Progress("x", json=True, stream=sys.stdout).enabled
    assert cc.Progress("x", json=False, stream=sys.stdout).enabled
    quiet = _Stream(tty=True)
    off = cc.Progress("x", stream=quiet, enabled=False)
    off(1, 2)
    off.status("y")
    off.note("z")
    off.close()
    assert quiet.getvalue() == ""


def test_progress_draws_on_a_terminal():
    s = _Stream(tty=True)
    bar = cc.Progress("work", stream=s, width=10)
    bar(1, 4)
    assert s.getvalue().startswith("\rwork [##........] 1/4 ")
    bar(2, 4, "other label", {"row": 1})  # a str third argument relabels, more are ignored
    assert "\rother label [#####.....] 2/4 " in s.getvalue()
    bar(3, 4, {"row": 2})  # a non-str third argument (run_sweep's row) is ignored
    assert "\rother label [#######...] 3/4 " in s.getvalue()
    assert not s.getvalue().endswith("\n")
    bar(4, 4)  # complete: the line ends
    assert s.getvalue().endswith("s\n")
    bar.close()  # nothing more to end
    assert s.getvalue().count("\n") == 1


def test_progress_close_ends_an_open_line_once():
    s = _Stream(tty=True)
    with cc.Progress("p", stream=s) as bar:
        bar(1, 3)
        bar.status("period 3, residual 1e-3")
        assert "\rp: period 3, residual 1e-3, " in s.getvalue()
    bar.close()
    assert s.getvalue().endswith("\n") and s.getvalue().count("\n") == 1


def test_progress_clamps_and_survives_zero_total():
    s = _Stream(tty=True)
    bar = cc.Progress("z", stream=s, width=4)
    bar(0, 0)
    bar(7, 3)
    assert "[####]" in s.getvalue() and "[....]" in s.getvalue()


def test_progress_live_override():
    s = _Stream(tty=False)
    bar = cc.Progress("f", stream=s, live=True)
    bar(1, 1)
    assert s.getvalue().startswith("\rf [") and " 1/1 " in s.getvalue() and s.getvalue().endswith("\n")


# --------------------------------------------------------------------- main
def _parser():
    def register(sub):
        p = sub.add_parser("ok")
        p.add_argument("x", type=cc.parse_real)
        cc.add_json_flag(p)
        p.set_defaults(handler=lambda a: {"x": a.x, "arr": np.array([a.x, np.nan])})
        p = sub.add_parser("bad")
        cc.add_json_flag(p)
        p.set_defaults(handler=lambda a: (_ for _ in ()).throw(FrictionInputError("`y` must be > 0, got -1")))
        p = sub.add_parser("fail")
        cc.add_json_flag(p)
        p.set_defaults(handler=lambda a: {"success": False, "message": "no convergence"},
                       format_text=lambda d: "custom text")

    return cc.make_parser("prog", "test program", (register,))


def test_run_main_success_json(capsys):
    assert cc.run_main(_parser(), ["ok", "2", "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out) == {"x": 2.0, "arr": [2.0, None]} and out.count("\n") == 1 and err == ""


def test_run_main_text(capsys):
    assert cc.run_main(_parser(), ["ok", "2"]) == 0
    out, _ = capsys.readouterr()
    assert out.splitlines()[0] == f"{'x':>16}: 2"


@pytest.mark.parametrize("argv", [["ok", "x", "--json"], ["nope", "--json"]])
def test_run_main_usage_error_exit_2(capsys, argv):
    assert cc.run_main(_parser(), argv) == 2
    out, err = capsys.readouterr()
    assert "prog" in err and "error:" in err and "usage:" in err
    assert set(json.loads(out)) == {"error"}


@pytest.mark.parametrize("argv, usage, hint", [
    (["ok", "2", "--jsn"], "usage: prog ok", "unrecognized arguments: --jsn (did you mean --json?)"),
    (["ok", "--jsn"], "usage: prog ok",        # also when a required argument is missing
     "unrecognized arguments: --jsn (did you mean --json?); the following arguments are required: x"),
    (["ok", "2", "--jsn=1", "--zzz"], "usage: prog ok", "unrecognized arguments: --jsn=1 --zzz "
     "(did you mean --json?)"),
    (["ok", "-2", "--json"], None, None),      # a negative number is a value, not an option
    (["okk", "2"], "usage: prog [-h]", "invalid choice: 'okk'"),
])
def test_mistyped_option_names_the_subcommand_and_the_closest_option(capsys, argv, usage, hint):
    """Issue 19: `cosim --normal-lod 5` showed the top-level usage and no suggestion."""
    rc = cc.run_main(_parser(), argv + ["--json"] if "--json" not in argv else argv)
    out, err = capsys.readouterr()
    if usage is None:
        assert rc == 0 and json.loads(out)["x"] == -2.0
        return
    assert rc == 2 and err.startswith(usage) and hint in err
    assert out.count("\n") == 1 and hint in json.loads(out)["error"]
    if argv[0] == "okk":
        assert "(did you mean ok?)" in err


def test_run_main_input_error_exit_2(capsys):
    assert cc.run_main(_parser(), ["bad", "--json"]) == 2
    out, err = capsys.readouterr()
    assert json.loads(out) == {"error": "`y` must be > 0, got -1"}
    assert err == "prog: error: `y` must be > 0, got -1\n"


def test_run_main_unsuccessful_exit_1(capsys):
    assert cc.run_main(_parser(), ["fail"]) == 1
    out, err = capsys.readouterr()
    assert out == "custom text\n" and "prog: warning: no convergence" in err


def test_run_main_help_and_version_exit_0(capsys):
    assert cc.run_main(_parser(), ["--help"]) == 0
    assert cc.run_main(_parser(), ["--version"]) == 0
    out, _ = capsys.readouterr()
    assert "test program" in out and "prog " in out
