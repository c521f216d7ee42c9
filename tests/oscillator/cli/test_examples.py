"""``frictionfmu examples --out DIR`` (``oscillator/cli/examples.py``): the docs' model files from an
installed package (issue 19)."""

from __future__ import annotations

import json
import os

import pytest

from oscillator.cli import main
from oscillator.model import ModalSystem, example_names, example_path


def _run(capsys, *argv):
    code = main(list(argv))
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_writes_every_example_then_refuses_to_overwrite(tmp_path, capsys):
    d = tmp_path / "examples"
    code, out, err = _run(capsys, "examples", "--out", str(d), "--json")
    assert code == 0, err
    p = json.loads(out)
    assert p["success"] and p["files"] == [str(d / n) for n in example_names()]
    for n in example_names():
        assert (d / n).read_bytes() == example_path(n).read_bytes()
    assert not [f for f in os.listdir(d) if f.startswith(".")]        # no temporary file left
    # the docs' next command: the model with its CSV mode table beside it
    assert ModalSystem.from_file(d / "table1_3d.json").contacts[0].is_3d
    (d / "table1.json").write_text("edited")
    code, out, err = _run(capsys, "examples", "--out", str(d), "--json")
    assert code == 2 and json.loads(out)["error"].startswith(f"`--out` {str(d)!r} already holds ")
    assert "--force" in err and (d / "table1.json").read_text() == "edited"
    code, out, _ = _run(capsys, "examples", "--out", str(d), "--force")
    assert code == 0 and (d / "table1.json").read_bytes() == example_path("table1.json").read_bytes()
    assert "frictionfmu frf --model " in out


@pytest.mark.parametrize("case", ["file", "inside-file", "undecodable"])
def test_bad_out_exits_2(tmp_path, capsys, case, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "f").write_text("keep")
    out = {"file": "f", "inside-file": os.path.join("f", "sub"), "undecodable": "x\udcff"}[case]
    code, stdout, err = _run(capsys, "examples", "--out", out, "--json")
    assert code == 2 and err.startswith("frictionfmu: error: `--out` ")
    assert json.loads(stdout)["error"].startswith("`--out` ")
    assert sorted(os.listdir(tmp_path)) == ["f"] and (tmp_path / "f").read_text() == "keep"
