"""Tests of the ``frictionfmu`` command line (``contact/cli.py``) and ``contact/plots.py``.

The CLI runs in-process through ``contact.cli.main([...])``; its JSON output is
compared with the library functions it wraps (exact equality: the CLI adds no
numerics of its own) and with the closed forms of the paper (Yang & Menq
1998, eqs. 22-23 circle, 26-29 one-dimensional motion).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import contact
from contact import cli

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _no_nan(token):
    raise AssertionError(f"non-standard JSON constant {token!r} in output")


def assert_png(path):
    assert path.is_file()
    data = path.read_bytes()
    assert data.startswith(PNG_MAGIC)
    assert len(data) > 5_000  # an axes with content, not an empty canvas


# ------------------------------------------------------------------------- df
DF_KEYS = {"a", "b", "fs_u", "fc_u", "fs_v", "fc_v", "energy", "regime"}


@pytest.mark.parametrize("a, b", [(2.0, 1.0), (0.5, 0.3), (3.0, 0.0), (1.5, 1.5), (1.0, 2.5)])
def test_df_json_equals_library(run_json, a, b):
    rc, p, err = run_json("df", a, b)
    assert rc == 0 and err == ""
    assert DF_KEYS <= set(p)
    ref = contact.describing_function(a, b, method="exact")
    for key in ("a", "b", "fs_u", "fc_u", "fs_v", "fc_v", "energy"):
        assert p[key] == float(getattr(ref, key)), key  # JSON floats round-trip exactly
    assert p["regime"] == ref.regime
    assert p["swapped"] == bool(ref.swapped)


def test_df_circle_closed_form(run_json):
    # circular motion a = b = 2 slips all the time: fs = 1/a (eq. 22),
    # fc = sqrt(1 - 1/a^2) (eq. 23) in both directions.  The steady state is
    # exact (eq. 19), so only the solver tolerance remains: 1e-6.
    rc, p, _ = run_json("df", 2, 2)
    assert rc == 0
    assert p["regime"] == "slip"
    assert p["fs_u"] == pytest.approx(0.5, abs=1e-6)
    assert p["fs_v"] == pytest.approx(0.5, abs=1e-6)
    assert p["fc_u"] == pytest.approx(math.sqrt(0.75), abs=1e-6)
    assert p["fc_v"] == pytest.approx(math.sqrt(0.75), abs=1e-6)


def test_df_one_dimensional_closed_form(run_json):
    # b = 0, a = 2: theta_1 = arccos(1 - 2/a) = pi/2 (eq. 27), so
    # fs_u = (a/pi)(theta_1 - sin(2 theta_1)/2) = 1 (eq. 28) and
    # fc_u = (4/pi)(1 - 1/a) = 2/pi (eq. 29); f_v = 0.  Tolerance 1e-6 as above.
    rc, p, _ = run_json("df", 2, 0)
    assert rc == 0
    assert p["regime"] == "stick-slip"
    assert p["fs_u"] == pytest.approx(1.0, abs=1e-6)
    assert p["fc_u"] == pytest.approx(2.0 / math.pi, abs=1e-6)
    assert p["fs_v"] == pytest.approx(0.0, abs=1e-6)
    assert p["fc_v"] == pytest.approx(0.0, abs=1e-6)


def test_df_stuck(run_json):
    # a < 1: stuck, f = u (eq. 2 with zero mean), so fs_u = a, fs_v = b, no damping
    rc, p, _ = run_json("df", 0.5, 0.3)
    assert rc == 0 and p["regime"] == "stuck"
    assert p["fs_u"] == pytest.approx(0.5, abs=1e-9)
    assert p["fs_v"] == pytest.approx(0.3, abs=1e-9)
    assert p["fc_u"] == pytest.approx(0.0, abs=1e-9)
    assert p["fc_v"] == pytest.approx(0.0, abs=1e-9)
    assert p["energy"] == pytest.approx(0.0, abs=1e-9)


def test_df_table_method_equals_library(run_json):
    pytest.importorskip("contact.table", reason="describing-function table not shipped yet")
    rc, p, _ = run_json("df", 2.5, 1.2, "--method", "table")
    assert rc == 0 and p["method"] == "table"
    ref = contact.describing_function(2.5, 1.2, method="table")
    for key in ("fs_u", "fc_u", "fs_v", "fc_v", "energy"):
        assert p[key] == float(np.asarray(getattr(ref, key))), key


def test_df_table_method_unavailable_is_an_error(run):
    try:
        import contact.table  # noqa: F401
    except ModuleNotFoundError:
        rc, out, err = run("df", 2, 1, "--method", "table")
        assert rc == 2 and "`method`" in err and "table" in err
    else:
        pytest.skip("the table is available")


def test_df_text_output(run):
    rc, out, err = run("df", 2, 1)
    assert rc == 0 and err == ""
    ref = contact.describing_function(2.0, 1.0)
    assert ref.regime in out
    assert f"{float(ref.fs_u):.10g}" in out
    with pytest.raises(json.JSONDecodeError):
        json.loads(out)


# ------------------------------------------------------------------- boundary
def test_boundary_json_equals_library(run_json):
    rc, p, _ = run_json("boundary", 2)
    assert rc == 0
    assert set(p) == {"a", "b_critical"}
    assert p["a"] == 2.0
    assert p["b_critical"] == contact.full_slip_boundary(2.0)
    assert 0.0 < p["b_critical"] < 2.0


# ---------------------------------------------------------------------- errors
@pytest.mark.parametrize("argv, name", [
    (("df", -1, 1), "`a`"),
    (("df", 2, "nan"), "`b`"),
    (("df", "inf", 1), "`a`"),
    (("trajectory", 2, "nan", "--plot", "x.png"), "`b`"),
    (("boundary", 1), "`a`"),
    (("boundary", -1), "`a`"),
    (("diagram", "--plot", "x.png", "--amax", 0.5), "`amax`"),
])
def test_bad_input_exit_2(run, run_json, tmp_path, monkeypatch, argv, name):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(*argv)
    assert rc == 2
    assert out == ""
    assert err.startswith("frictionfmu: error: ") and name in err
    assert not (tmp_path / "x.png").exists()
    # with --json the error is also the one JSON object on stdout
    rc, p, err = run_json(*argv)
    assert rc == 2 and set(p) == {"error"} and name in p["error"]
    assert name in err


@pytest.mark.parametrize("argv", [
    ("df", 2),                      # missing B
    ("df", "x", 1),                 # not a number
    ("df", 2, 1, "--method", "fast"),
    ("nonsense",),
    (),
])
def test_usage_errors_exit_2(run, argv):
    rc, out, err = run(*argv)
    assert rc == 2
    assert out == ""
    assert "usage:" in err and "error:" in err


def test_usage_error_with_json(run_json):
    rc, p, err = run_json("df", 2)
    assert rc == 2 and "error" in p and "usage:" in err


def test_help_exit_0(run):
    rc, out, _ = run("--help")
    assert rc == 0
    for name in ("df", "boundary", "trajectory", "diagram", "surfaces"):
        assert name in out


def test_to_jsonable_nan_is_null():
    obj = {"x": float("nan"), "y": np.array([1.0, np.inf, -np.inf]), "z": np.float64(2.5),
           "n": np.int64(3), "t": (np.bool_(True), "s"), "none": None}
    text = json.dumps(cli.to_jsonable(obj), allow_nan=False)
    assert json.loads(text) == {"x": None, "y": [1.0, None, None], "z": 2.5, "n": 3,
                                "t": [True, "s"], "none": None}


# --------------------------------------------------------------------- plots
@pytest.mark.parametrize("a, b", [(2.0, 0.5), (0.5, 0.3), (3.0, 3.0)])
def test_trajectory_plot_and_json(run_json, tmp_path, a, b):
    png = tmp_path / "traj.png"
    rc, p, _ = run_json("trajectory", a, b, "--plot", png)
    assert rc == 0
    assert {"regime", "transitions", "energy", "file"} <= set(p)
    ss = contact.steady_state(a, b)
    assert p["regime"] == ss.regime
    assert p["transitions"] == [float(t) for t in ss.transitions]
    assert p["transition_kinds"] == list(ss.transition_kinds)
    assert p["energy"] == float(ss.energy)
    assert p["file"] == str(png)
    assert_png(png)


@pytest.mark.parametrize("cmd", ["trajectory", "trajectory3d"])
def test_trajectory_json_without_plot(run, run_json, tmp_path, monkeypatch, cmd):
    """Issue 19: `trajectory`/`trajectory3d --json` without `--plot` refused to run; now the JSON
    with "file": null and no file written. Without both it is exit 2 naming --plot, before any work."""
    monkeypatch.chdir(tmp_path)
    rc, p, _ = run_json(cmd, 2.0, 0.5)
    assert rc == 0 and p["file"] is None and p["regime"] == contact.steady_state(2.0, 0.5).regime
    rc, out, err = run(cmd, 2.0, 0.5)
    assert rc == 2 and out == "" and err.startswith("frictionfmu: error: `--plot FILE` is required")
    assert not any(tmp_path.iterdir())


def test_diagram_plot_and_json(run_json, tmp_path):
    png = tmp_path / "diagram.png"
    rc, p, _ = run_json("diagram", "--plot", png, "--amax", 3, "--n", 6)
    assert rc == 0
    a = np.array(p["a"])
    assert a.shape == (6,) and np.all(a > 1.0) and a[-1] == pytest.approx(3.0, rel=1e-15)
    assert np.all(np.diff(a) > 0)
    assert p["b_critical"] == [contact.full_slip_boundary(x) for x in a]
    assert_png(png)


@pytest.mark.parametrize("method", ["exact", "auto"])
def test_surfaces_plot(run_json, tmp_path, method):
    png = tmp_path / "surfaces.png"
    rc, p, _ = run_json("surfaces", "--plot", png, "--method", method, "--n", 8)
    assert rc == 0
    assert p["method"] in ("table", "exact")
    if method == "exact":
        assert p["method"] == "exact"
    assert_png(png)


def test_surface_grid_boundaries():
    # the grid's edges are the paper's closed forms: b = a (eqs. 22-23) and b = 0 (eqs. 28-29)
    from contact import closed_forms, plots
    g = plots.surface_grid(amax=4.0, n=9, method="exact")
    a = g["a"][:, 0]
    assert np.all(g["b"][:, 0] == 0.0) and np.allclose(g["b"][:, -1], a)
    fs_c, fc_c = closed_forms.closed_form_circle(a)
    fs_1, fc_1 = closed_forms.closed_form_1d(a)
    np.testing.assert_allclose(g["fs_u"][:, -1], fs_c, atol=1e-6)
    np.testing.assert_allclose(g["fc_v"][:, -1], fc_c, atol=1e-6)
    np.testing.assert_allclose(g["fs_u"][:, 0], fs_1, atol=1e-6)
    np.testing.assert_allclose(g["fc_u"][:, 0], fc_1, atol=1e-6)


def test_plot_functions_accept_axes():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from contact import plots
    fig, (ax1, ax2) = plt.subplots(1, 2)
    try:
        assert plots.plot_trajectory(contact.steady_state(2.0, 0.5), ax=ax1) is fig
        assert plots.plot_stick_slip_diagram([1.5, 2.0, 3.0], [0.9, 0.85, 0.9], ax=ax2) is fig
    finally:
        plt.close(fig)
    with pytest.raises(contact.FrictionInputError, match="b_crit"):
        plots.plot_stick_slip_diagram([1.5, 2.0], [0.9])


def test_unwritable_plot_path_exit_2(run, tmp_path):
    rc, out, err = run("trajectory", 2, 1, "--plot", tmp_path / "no_such_dir" / "x.png")
    assert rc == 2 and "--plot" in err


# ------------------------------------------------------------- extensibility
def _subcommands(parser):
    action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return set(action.choices)


def test_contact_cli_has_only_its_own_subcommands():
    assert _subcommands(cli.build_parser()) == {"df", "boundary", "trajectory", "trajectory3d", "diagram",
                                                "surfaces"}


def test_registrars_add_subcommands(capsys):
    def register(sub):
        p = sub.add_parser("hello")
        cli.add_json_flag(p)
        p.set_defaults(handler=lambda args: {"value": float("nan"), "success": True})

    assert _subcommands(cli.build_parser((register,))) >= {"df", "hello"}
    rc = cli.main(["hello", "--json"], registrars=(register,))
    out, _ = capsys.readouterr()
    assert rc == 0 and json.loads(out) == {"value": None, "success": True}


def test_registrar_errors_are_not_hidden():
    def register(sub):
        raise ModuleNotFoundError("No module named '_frictionfmu_missing_dependency'",
                                  name="_frictionfmu_missing_dependency")

    with pytest.raises(ModuleNotFoundError, match="_frictionfmu_missing_dependency"):
        cli.main(["df", "2", "1"], registrars=(register,))


def test_unsuccessful_result_exit_1(capsys):
    def register(sub):
        sub.add_parser("fail").set_defaults(
            handler=lambda args: {"success": False, "message": "did not converge"}, json=True)

    rc = cli.main(["fail"], registrars=(register,))
    out, err = capsys.readouterr()
    assert rc == 1 and json.loads(out)["success"] is False and "did not converge" in err


# ----------------------------------------------------------------- processes
def _env():
    env = dict(os.environ, MPLBACKEND="Agg")
    return env


def test_import_contact_does_not_import_matplotlib():
    code = "import sys, contact, contact.cli, contact.plots; print('matplotlib' in sys.modules)"
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root,
                       env=_env(), timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"


@pytest.mark.skipif(shutil.which("frictionfmu") is None, reason="console script not installed")
def test_console_script(tmp_path):
    """The installed console script runs the CLI: one JSON object on stdout, exit 2 on bad input.
    Its subcommands here compile no kernel (a cold compile of the installed copy's describing
    function took 12-22 s): the CLI's numbers are checked in-process above, and the installed
    package's kernels by tests/test_install.py."""
    exe = shutil.which("frictionfmu")
    out = tmp_path / "ex"
    r = subprocess.run([exe, "examples", "--out", str(out), "--json"], capture_output=True, text=True,
                       cwd=tmp_path, env=_env(), timeout=300)
    assert r.returncode == 0, r.stderr
    p = json.loads(r.stdout)
    assert p["success"] is True and len(p["files"]) >= 4
    assert all(Path(f).is_file() and Path(f).parent == out for f in p["files"])
    r = subprocess.run([exe, "df", "-1", "1"], capture_output=True, text=True, cwd=tmp_path,
                       env=_env(), timeout=300)
    assert r.returncode == 2 and "`a`" in r.stderr and r.stdout == ""
