"""``frictionfmu cosim`` (oscillator/cli/cosim.py): ``--native`` (the native FMUs of
``dist/native/``) and ``--model`` (a two-mode model with one 2D or 3D contact).

Reference: the same command on the pythonfmu FMUs of ``dist/`` (the same kernels, so the same
amplitudes to round-off, 1e-9 relative) and the JSON keys of the pythonfmu run plus ``fmu_build``;
for ``--model`` see the section below.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from _support.contact3d_fmu import fmu3d, fmus3d  # noqa: F401 (session fixtures)
from _support.fmu import fmus  # noqa: F401 (session fixture)
from _support.native import native_dist, native_fmus  # noqa: F401 (session fixtures)
from oscillator.cli import main
from oscillator.cosim.master import cosimulate3d
from oscillator.model.system import load_modal_model
from oscillator.model.examples import EXAMPLES_DIR

ARGS = ["cosim", "--normal-load", "5", "--freq", "1.3", "--tol", "1e-4", "--json"]


def _run(capsys, argv):
    rc = main(argv)
    cap = capsys.readouterr()
    lines = cap.out.strip().splitlines()
    assert len(lines) == 1, cap.out
    return rc, json.loads(lines[0])


def test_native_flag(native_dist, monkeypatch, capsys):  # noqa: F811
    monkeypatch.setenv("FRICTIONFMU_DIST", str(native_dist))
    rc, nat = _run(capsys, ARGS + ["--native"])
    assert rc == 0 and nat["fmu_build"] == "native"
    assert nat["fmu_builds"] == {"contact": "native", "oscillator": "native"}
    assert nat["contact_fmu"] == str(native_dist / "native" / "FrictionContact2D.fmu")
    assert nat["oscillator_fmu"] == str(native_dist / "native" / "ModalOscillator2DOF.fmu")
    rc, py = _run(capsys, ARGS)
    assert rc == 0 and py["fmu_build"] == "pythonfmu"
    assert py["fmu_builds"] == {"contact": "pythonfmu", "oscillator": "pythonfmu"}
    assert py["contact_fmu"] == str(native_dist / "FrictionContact2D.fmu")
    assert set(nat) == set(py)
    for key in ("amp_x", "amp_y", "aspect_ratio", "energy_per_cycle"):
        assert nat[key] == pytest.approx(py[key], rel=1e-9, abs=0.0), key
    assert nat["steps"] == py["steps"]
    main(ARGS[:-1] + ["--native"])                       # the text output names the build
    assert "native FMUs" in capsys.readouterr().out.splitlines()[0]


def test_explicit_paths_win(native_dist, native_fmus, monkeypatch, capsys):  # noqa: F811
    monkeypatch.setenv("FRICTIONFMU_DIST", str(native_dist))
    rc, d = _run(capsys, ARGS + ["--native", "--contact-fmu", str(native_dist / "FrictionContact2D.fmu")])
    assert rc == 0 and d["fmu_build"] == "pythonfmu"               # a pythonfmu contact in the pair
    assert d["fmu_builds"] == {"contact": "pythonfmu", "oscillator": "native"}
    assert d["oscillator_fmu"] == str(native_dist / "native" / "ModalOscillator2DOF.fmu")


def test_missing_native_fmus_exit_2(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("FRICTIONFMU_DIST", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    rc, d = _run(capsys, ARGS + ["--native"])
    assert rc == 2 and "not found" in d["error"] and "frictionfmu build-fmu --native" in d["error"]


def test_bad_usage_exits_2(capsys):
    assert main(["cosim", "--normal-load", "5", "--freq", "1.3", "--native=yes"]) == 2
    assert "--native" in capsys.readouterr().err


def test_cosim_without_paths_builds_into_the_user_cache(tmp_path, monkeypatch, capsys):
    """No paths, no $FRICTIONFMU_DIST, no dist/: the pair is built once into the user cache."""
    monkeypatch.delenv("FRICTIONFMU_DIST", raising=False)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("FRICTIONFMU_FMU_CACHE", str(tmp_path / "cache"))
    rc, d = _run(capsys, ARGS)
    assert rc == 0 and d["success"] and d["amp_x"] > 0, d
    assert d["contact_fmu"].startswith(str(tmp_path / "cache"))
    assert not (tmp_path / "dist").exists()


def test_a_file_that_is_not_an_fmu_exits_2(tmp_path, monkeypatch, capsys, fmus):  # noqa: F811
    """`--contact-fmu /etc/passwd` (any non-FMU file): exit 2, one JSON object, no traceback."""
    bad_zip = tmp_path / "empty.zip.fmu"
    import zipfile

    with zipfile.ZipFile(bad_zip, "w") as zf:
        zf.writestr("hello.txt", "no modelDescription.xml")
    text = tmp_path / "passwd"
    text.write_text("root:x:0:0:root:/root:/bin/bash\n")
    for bad in (text, bad_zip, tmp_path):
        rc, d = _run(capsys, ARGS + ["--contact-fmu", str(bad), "--oscillator-fmu", str(fmus["oscillator"])])
        assert rc == 2 and ("FMU" in d["error"] or "contact_fmu" in d["error"]), d
        assert "root:x" not in d["error"]


# --------------------------------------------------------------------------- cosim --model
# References: a 2D model equal to Table 1 (the example table1.json) must give the default Table 1
# run bit for bit (the same FMU parameters); a 3D model runs the 3D pair (oscillator.cosimulate3d), whose result
# the command must pass through unchanged, and --compare is time_integrate_contacts on the same model
# (agreement 2e-5 to 1e-4 at these settings, tests/oscillator/cosim/test_master3d.py: tolerance 1e-3).
EXAMPLES = EXAMPLES_DIR   # the package data (oscillator.model.example_path)
MODEL3D = EXAMPLES / "table1_3d.json"


def test_model_2d_equals_table_1(fmus, monkeypatch, capsys):  # noqa: F811
    pair = ["--contact-fmu", str(fmus["contact"]), "--oscillator-fmu", str(fmus["oscillator"])]
    rc, table = _run(capsys, ["cosim", "--normal-load", "2", "--freq", "1.3", "--tol", "1e-4", "--json"] + pair)
    rc2, model = _run(capsys, ["cosim", "--model", str(EXAMPLES / "table1.json"), "--freq", "1.3", "--tol", "1e-4",
                               "--json"] + pair)
    assert rc == rc2 == 0 and model["normal_load"] == 2.0
    for key in ("amp_x", "amp_y", "energy_per_cycle", "steps"):
        assert model[key] == table[key], key
    rc, five = _run(capsys, ["cosim", "--model", str(EXAMPLES / "table1.json"), "--normal-load", "5", "--freq",
                             "1.3", "--tol", "1e-4", "--json"] + pair)
    assert rc == 0 and five["normal_load"] == 5.0 and five["amp_x"] != model["amp_x"]


def test_model_3d_runs_the_3d_pair(fmus3d, capsys):  # noqa: F811
    pair = ["--contact-fmu", str(fmus3d["contact"]), "--oscillator-fmu", str(fmus3d["oscillator"])]
    rc, d = _run(capsys, ["cosim", "--model", str(MODEL3D), "--freq", "1.0", "--normal-load", "0.5",
                          "--tol", "1e-7", "--max-periods", "400", "--compare", "--json"] + pair)
    assert rc == 0 and d["success"] and d["contact"] == "3d" and d["n0"] == 0.5, d
    system = load_modal_model(MODEL3D)
    ref = cosimulate3d(1.0, system=system, contact=[system.contacts[0].with_preload(0.5)],
                       contact_fmu=fmus3d["contact"], oscillator_fmu=fmus3d["oscillator"], tol=1e-7,
                       max_periods=400)
    for key in ("amp_x", "amp_y", "amp_z", "open_fraction", "max_normal_load", "cycles"):
        assert d[key] == getattr(ref, key), key
    assert 0.3 < d["open_fraction"] < 0.7                       # the contact opens (n0 = 0.5 N)
    assert abs(d["rel_dev_amp_x"]) <= 1e-3 and d["timeint_amp_x"] > 0
    main(["cosim", "--model", str(MODEL3D), "--freq", "1.0", "--tol", "1e-4"] + pair)
    out = capsys.readouterr().out
    assert "3D pair" in out and "n0 = 1 N" in out and "open" in out


def test_model_3d_native_contact(fmus3d, native_fmus, tmp_path, monkeypatch, capsys):  # noqa: F811
    """--native with a 3D model and a native folder without ModalOscillator3D.fmu (one built before the
    native 3D oscillator existed): the native FrictionContact3D.fmu (beside the native 2D contact) with
    the pythonfmu ModalOscillator3D.fmu; same kernels, same amplitudes."""
    dist = tmp_path / "dist"
    (dist / "native").mkdir(parents=True)
    for src, dest in ((fmus3d["contact"], dist), (fmus3d["oscillator"], dist),
                      (native_fmus["contact"], dist / "native"), (native_fmus["contact3d"], dist / "native")):
        shutil.copy2(src, dest / Path(src).name)
    monkeypatch.setenv("FRICTIONFMU_DIST", str(dist))
    args = ["cosim", "--model", str(MODEL3D), "--freq", "1.1", "--tol", "1e-5", "--json"]
    rc, nat = _run(capsys, args + ["--native"])
    rc2, py = _run(capsys, args)
    assert rc == rc2 == 0, (nat, py)
    assert nat["contact_fmu"] == str(dist / "native" / "FrictionContact3D.fmu")
    assert py["contact_fmu"] == str(dist / "FrictionContact3D.fmu")
    assert nat["oscillator_fmu"] == py["oscillator_fmu"] == str(dist / "ModalOscillator3D.fmu")
    for key in ("amp_x", "amp_y", "amp_z", "open_fraction"):
        assert nat[key] == pytest.approx(py[key], rel=1e-12, abs=0.0), key
    # issue 19: it said "fmu_build": "pythonfmu" although the contact is native; each FMU's build now
    assert nat["fmu_build"] == "pythonfmu" and nat["fmu_builds"] == {"contact": "native", "oscillator": "pythonfmu"}
    assert py["fmu_builds"] == {"contact": "pythonfmu", "oscillator": "pythonfmu"}
    main(args[:-1] + ["--native"])
    assert "native contact FMU, pythonfmu oscillator FMU" in capsys.readouterr().out.splitlines()[0]
    (dist / "native" / "FrictionContact3D.fmu").unlink()
    rc, d = _run(capsys, args + ["--native"])
    assert rc == 2 and "no native FrictionContact3D.fmu" in d["error"]


@pytest.mark.parametrize("argv, match", [
    (["--model", str(EXAMPLES / "two_contacts.json")], "2 modes and one contact"),
    (["--model", str(EXAMPLES / "varying_load.json")], "time-varying normal load"),
    ([], "`--normal-load` must be given"),
    (["--model", str(MODEL3D), "--iterate"], "2D pair only"),
])
def test_model_bad_input_exits_2(argv, match, capsys):
    rc, d = _run(capsys, ["cosim", "--freq", "1.1", "--json"] + argv)
    assert rc == 2 and match in d["error"], d


# --------------------------------------------------------------------------- issue 19: hostile input
def _model(tmp_path, **contact) -> str:
    """The packaged example table1_3d.json with its contact's fields replaced (its CSV copied beside it)."""
    d = json.loads(MODEL3D.read_text())
    d["contacts"][0].update(contact)
    shutil.copy2(EXAMPLES / d["modes"], tmp_path / d["modes"])
    (tmp_path / "m.json").write_text(json.dumps(d))
    return str(tmp_path / "m.json")


@pytest.fixture
def no_fmu_runs(monkeypatch):
    """Any FMU opened by the co-simulation fails the test: the input must be refused before."""
    from oscillator.cosim import master

    def opened(*a, **k):
        raise AssertionError("an FMU was opened")

    monkeypatch.setattr(master.FMUPair, "__init__", opened)      # the one pair class, 2D and 3D


@pytest.mark.parametrize("argv, words", [
    (["--normal-load", "1e-320", "--freq", "1.3"],
     ["FrictionContact2D FMU does not take this contact", "`normal_load`", "[1e-300, 1e300] N", "1e-320"]),
    (["--normal-load", "5", "--freq", "1e-320"], ["`freq_hz` must give a finite communication step", "1e-320"]),
    (["--normal-load", "5", "--freq", "1e-100"], ["`freq_hz` is too small for the oscillator FMU", "2.5e+97 s"]),
    (["--normal-load", "5", "--freq", "1.3", "--max-periods", "100000000000"], ["`max_periods` must be <= "]),
    (["--model", "n0=5e-324", "--freq", "1"],
     ["FrictionContact3D FMU does not take this contact", "`n0` the slip limit mu*n0", "n0=5e-324"]),
    (["--model", "kn=5e-324", "--freq", "1"],
     ["FrictionContact3D FMU does not take this contact", "`kn` must be in [1e-300, 1e300] N/m", "kn=5e-324"]),
])
def test_inputs_the_fmus_refuse_exit_2_before_any_fmu_runs(tmp_path, capsys, no_fmu_runs, argv, words):
    """Issue 19: each was an FMICallException traceback from inside the run (fmi2ExitInitializationMode
    fatal, fmi2DoStep discard). `frf` accepts the n0/kn models; `cosim` refuses them with the FMU's
    limits (docs/fmu.md), before any FMU is opened."""
    if argv[0] == "--model":
        name, value = argv[1].split("=")
        argv = ["--model", _model(tmp_path, **{name: float(value)})] + argv[2:]
    rc, d = _run(capsys, ["cosim", "--json"] + argv)
    assert rc == 2 and all(w in d["error"] for w in words), d


def test_the_3d_contact_fmu_without_a_3d_model_exits_2(fmus, fmus3d, capsys):  # noqa: F811
    """Issue 19: `cosim --contact-fmu FrictionContact3D.fmu` on Table 1 was `KeyError: 'k_xx'`; a 2D
    FMU given for a 3D model names the mismatch too."""
    rc, d = _run(capsys, ARGS + ["--contact-fmu", str(fmus3d["contact"])])
    assert rc == 2 and "is a FrictionContact3D FMU" in d["error"] and "the contact is 2D" in d["error"], d
    rc, d = _run(capsys, ARGS + ["--oscillator-fmu", str(fmus3d["oscillator"]), "--contact-fmu", str(fmus["contact"])])
    assert rc == 2 and "is a ModalOscillator3D FMU" in d["error"], d
    rc, d = _run(capsys, ["cosim", "--model", str(MODEL3D), "--freq", "1", "--json", "--contact-fmu",
                          str(fmus["contact"]), "--oscillator-fmu", str(fmus3d["oscillator"])])
    assert rc == 2 and "the contact is 3D" in d["error"] and "must be a FrictionContact3D FMU" in d["error"], d


def test_a_mistyped_option_shows_the_cosim_usage(capsys):
    """Issue 19: `cosim --normal-lod 5` showed the top-level usage and no suggestion."""
    rc = main(["cosim", "--normal-lod", "5", "--freq", "1.3", "--json"])
    cap = capsys.readouterr()
    assert rc == 2 and cap.err.startswith("usage: frictionfmu cosim ")
    assert json.loads(cap.out) == {"error": "unrecognized arguments: --normal-lod 5 (did you mean --normal-load?)"}
    assert main(["cosim", "--normal-lod", "5"]) == 2            # --freq missing too: still the suggestion
    err = capsys.readouterr().err
    assert err.startswith("usage: frictionfmu cosim ") and "did you mean --normal-load?" in err
