"""``frictionfmu cosim --native`` (oscillator/cli/cosim.py): the native FMUs of ``dist/native/``.

Reference: the same command on the pythonfmu FMUs of ``dist/`` (the same kernels, so the same
amplitudes to round-off, 1e-9 relative) and the JSON keys of the pythonfmu run plus ``fmu_build``.
"""

from __future__ import annotations

import json

import pytest

from _support.fmu import fmus  # noqa: F401 (session fixture)
from _support.native import native_dist, native_fmus  # noqa: F401 (session fixtures)
from oscillator.cli import main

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
    assert nat["contact_fmu"] == str(native_dist / "native" / "FrictionContact2D.fmu")
    assert nat["oscillator_fmu"] == str(native_dist / "native" / "ModalOscillator2DOF.fmu")
    rc, py = _run(capsys, ARGS)
    assert rc == 0 and py["fmu_build"] == "pythonfmu"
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
