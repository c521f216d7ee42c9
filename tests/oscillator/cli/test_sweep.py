"""``frictionfmu sweep --native`` (oscillator/cli/sweep.py): co-simulation jobs on the native FMUs.

Reference: the pythonfmu run of the same two jobs (the same kernels: 1e-9 relative) and the row
keys of the sweep's JSON plus ``fmu_build``.
"""

from __future__ import annotations

import json

import pytest

from _support.native import native_dist, native_fmus  # noqa: F401 (session fixtures)
from oscillator.cli import main
from oscillator.sweep import read_journal

ARGS = ["sweep", "--normal-load", "2", "20", "--freq", "1.3", "--kind", "cosim", "--steps-per-period", "128",
        "--serial", "--json"]


def _run(capsys, argv):
    rc = main(argv)
    return rc, json.loads(capsys.readouterr().out)


def test_native_flag(native_dist, monkeypatch, capsys, tmp_path):  # noqa: F811
    monkeypatch.setenv("FRICTIONFMU_DIST", str(native_dist))
    rc, nat = _run(capsys, ARGS + ["--native", "--out", str(tmp_path / "n.csv")])
    assert rc == 0 and nat["n_jobs"] == 2 and nat["n_failed"] == 0
    assert nat["fmu_build"] == "native" and [r["fmu_build"] for r in nat["rows"]] == ["native"] * 2
    assert {r["fmu_build"] for r in read_journal(tmp_path / "n.csv.jsonl").values()} == {"native"}
    assert "fmu_build" in (tmp_path / "n.csv").read_text().splitlines()[0].split(",")
    rc, py = _run(capsys, ARGS + ["--out", str(tmp_path / "p.csv")])
    assert rc == 0 and py["fmu_build"] == "pythonfmu"
    for a, b in zip(nat["rows"], py["rows"]):
        assert a["key"] == b["key"] and b["fmu_build"] == "pythonfmu"
        assert a["amp_x"] == pytest.approx(b["amp_x"], rel=1e-9, abs=0.0)


def test_missing_native_fmus_fail_the_jobs(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("FRICTIONFMU_DIST", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    rc, d = _run(capsys, ARGS + ["--native", "--out", str(tmp_path / "n.csv")])
    assert rc == 1 and d["n_failed"] == 2 and "build_fmu.py --native" in d["failures"][0]["error"]


def test_bad_usage_exits_2(capsys):
    assert main(["sweep", "--normal-load", "2", "--freq", "1.3", "--out", "x.csv", "--native=yes"]) == 2
    assert "--native" in capsys.readouterr().err
