"""``frictionfmu sweep`` (oscillator/cli/sweep.py): the native FMUs, bad input, the exit codes.

Reference: the pythonfmu run of the same two jobs (the same kernels: 1e-9 relative) and the row
keys of the sweep's JSON plus ``fmu_build``; the CLI contract (exit 0 / 1 a job failed / 2 bad
input, checked before any job runs, one JSON object with ``--json``).
"""

from __future__ import annotations

import json
import os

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


def test_a_file_that_is_not_an_fmu_exits_2(tmp_path, capsys):
    bad = tmp_path / "passwd.fmu"
    bad.write_text("root:x:0:0:root:/root:/bin/bash\n")
    rc = main(ARGS + ["--contact-fmu", str(bad), "--oscillator-fmu", str(bad), "--out", str(tmp_path / "n.csv")])
    out = capsys.readouterr().out
    assert rc == 2 and "`contact_fmu` must be an FMU" in json.loads(out)["error"] and "root:x" not in out
    assert os.listdir(tmp_path) == ["passwd.fmu"]


def test_bad_usage_exits_2(capsys):
    assert main(["sweep", "--normal-load", "2", "--freq", "1.3", "--out", "x.csv", "--native=yes"]) == 2
    assert "--native" in capsys.readouterr().err


BASE = ["sweep", "--normal-load", "1", "--serial", "--json"]


def _grid(tmp_path, data: bytes) -> str:
    p = tmp_path / "grid.csv"
    p.write_bytes(data)
    return str(p)


@pytest.mark.parametrize("extra, match", [
    (["--freq", "nan"], "`freq_hz` must be finite, got nan"),
    (["--freq", "1.2", "--mu", "0.5", "-1"], "`mu` must be >= 0, got -1.0"),
    (["--freq", "1.2", "--k", "20,30,20"], "`k` must be symmetric positive definite"),
    (["--freq", "1.2", "--normal-load", "-2"], "`normal_load` must be >= 0, got -2.0"),
    (["--freq", "1.2", "--steps-per-period", "4"], "`steps_per_period` must be an integer >= 8"),
    (["--fmin", "1", "--fmax", "1e9", "--step", "1e-3"], "must give at most 100000 frequencies"),
    (["--fmin", "1", "--fmax", "1e300", "--step", "1e-300"], "must give at most 100000 frequencies"),
    (["--fmin", "1", "--fmax", "nan"], "`--fmax` must be finite"),
    (["--fmin", "1", "--fmax", "2", "--step", "0"], "`--step` must be > 0"),
    (["--freq", *[str(1 + i / 1000) for i in range(400)], "--normal-load", *[str(i) for i in range(300)]],
     "the grid must give at most 100000 jobs"),
    (["--grid", "GRID:normal_load,freq_hz\n1,\xff\n"], "`--grid` must be UTF-8 text, got invalid byte(s) on line 2"),
    (["--grid", "GRID:normal_load,freq_hz\n1,1.2\n1,-1\n"], "`--grid` line 3: `freq_hz` must be > 0"),
    (["--grid", "GRID:normal_load,freq_hz\n1,1\x00\n"], "`--grid` line"),
    (["--grid", "GRID:a,b\n1,2\n"], "`--grid` must have columns normal_load and freq_hz"),
    # the rule of the model's CSV tables (oscillator.model.io.csv_header / check_csv_row)
    (["--grid", "GRID:normal_load,freq_hz,freq_hz\n1,1.2,1.3\n"], "`--grid` CSV header has the column 'freq_hz' twice"),
    (["--grid", "GRID:normal_load,freq_hz\n1,1.2\n1,1.3,9\n"], "`--grid` CSV row 3 has 3 values, the header 2"),
    (["--grid", "GRID:normal_load,freq_hz,mu\n1,1.2\n"], "`--grid` CSV row 2 has 2 values, the header 3"),
    (["--freq", "1.2", "--resume", "--overwrite"], "not allowed with argument"),
    (["--grid", "/dev/zero"], "`--grid` must be a regular file"),
    (["--freq", "1.2", "--journal", "TMP"], "`--journal` must be a regular file, got a directory"),
    (["--freq", "1.2", "--journal", "TMP", "--resume"], "`--journal` must be a regular file, got a directory"),
    (["--freq", "1.2", "--journal", "OUT"], "`--journal` must not be the `--out` file"),
])
def test_bad_input_exits_2_before_anything_runs(tmp_path, capsys, extra, match):
    out = tmp_path / "s.csv"
    argv = []
    for a in extra:
        if a.startswith("GRID:"):
            a = _grid(tmp_path, a[5:].encode("latin-1"))
        argv.append({"TMP": str(tmp_path), "OUT": str(out)}.get(a, a))
    rc = main(BASE + argv + ["--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 2 and match in json.loads(cap.out)["error"], cap.out
    assert "Traceback" not in cap.err
    assert not out.exists() and not (tmp_path / "s.csv.jsonl").exists()       # nothing ran


def test_unwritable_output_folder_exits_2(tmp_path, capsys):
    """A folder this process cannot write into (/sys: EACCES even for root; else a chmod 0555 one)."""
    folder = "/sys"
    if os.access(folder, os.W_OK) and os.geteuid() != 0:
        folder = str(tmp_path / "ro")
        os.mkdir(folder, 0o555)
    try:
        open(os.path.join(folder, ".probe"), "w").close()
        pytest.skip(f"{folder} is writable here")
    except OSError:
        pass
    for json_flag in (["--json"], []):
        rc = main(["sweep", "--normal-load", "1", "--freq", "1.2", "--serial", "--out",
                   os.path.join(folder, "s.csv")] + json_flag)
        cap = capsys.readouterr()
        assert rc == 2 and "`--out`" in cap.err and "cannot be written" in cap.err and "Traceback" not in cap.err


def test_table_written_atomically_and_kept_when_the_write_fails(tmp_path, capsys, monkeypatch):
    """The table goes through a temporary file in its folder; a failing write (full disk) exits 2,
    keeps the old table and says that the rows are in the journal."""
    out = tmp_path / "s.csv"
    argv = ["sweep", "--normal-load", "1", "--freq", "1.2", "--steps-per-period", "64", "--serial",
            "--out", str(out), "--json"]
    assert main(argv) == 0
    capsys.readouterr()
    good = out.read_text()
    assert sorted(os.listdir(tmp_path)) == ["s.csv", "s.csv.jsonl"]
    from oscillator.sweep import journal as journal_mod

    def full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(journal_mod, "atomic_write", full)
    assert main(argv + ["--resume"]) == 2
    err = json.loads(capsys.readouterr().out)["error"]
    assert "No space left on device" in err and "--resume" in err
    assert out.read_text() == good and sorted(os.listdir(tmp_path)) == ["s.csv", "s.csv.jsonl"]


def test_a_missing_fmu_path_given_exits_2_before_any_job(tmp_path, capsys):
    """`--contact-fmu` naming no file is bad input (exit 2), not a failed job; nothing is written."""
    from oscillator.cli import main

    out = tmp_path / "s.csv"
    rc = main(["sweep", "--normal-load", "2", "--freq", "1.3", "--kind", "cosim", "--serial",
               "--contact-fmu", str(tmp_path / "nope.fmu"), "--out", str(out), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 2 and "`--contact-fmu` not found" in d["error"]
    assert not out.exists() and not (tmp_path / "s.csv.jsonl").exists()


def test_native_help_names_the_cli_command(capsys):
    assert main(["sweep", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "`frictionfmu build-fmu --native`" in text and "build_fmu.py" not in text


SMALL = ["sweep", "--normal-load", "1", "--freq", "1.2", "1.3", "--steps-per-period", "64", "--serial"]


def test_rerun_over_a_journal_needs_resume_or_overwrite(tmp_path, capsys):
    """A second ``sweep`` without ``--resume`` over a journal with rows exits 2 naming it, and
    leaves it alone; ``--resume`` continues it, ``--overwrite`` replaces it."""
    out = tmp_path / "s.csv"
    jr = tmp_path / "s.csv.jsonl"
    assert main(SMALL + ["--out", str(out)]) == 0
    capsys.readouterr()
    before = jr.read_text()
    assert main(SMALL + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("frictionfmu: error:") and str(jr) in err and "--resume" in err and "--overwrite" in err
    assert jr.read_text() == before
    rc, d = _run(capsys, SMALL + ["--out", str(out), "--resume", "--json"])
    assert rc == 0 and d["n_reused"] == 2
    rc, d = _run(capsys, SMALL + ["--out", str(out), "--overwrite", "--json"])
    assert rc == 0 and d["n_computed"] == 2 and len(jr.read_text().splitlines()) == 2


def test_overlapping_sweeps_on_one_journal(tmp_path, capsys):
    """A sweep started while another writes the same journal exits 2 "journal in use" (also with
    --resume or --overwrite); the first one's rows are all there."""
    from oscillator.sweep import make_grid, run_sweep

    jr = tmp_path / "j.jsonl"
    jobs = make_grid([1.0], [1.2, 1.3, 1.4], steps_per_period=64)
    codes = []

    def second(i, n, row):
        if i == 1:
            for extra in ([], ["--resume"], ["--overwrite"]):
                codes.append(main(SMALL + ["--journal", str(jr), "--out", str(tmp_path / "t.csv")] + extra))
                codes.append(capsys.readouterr().err)

    run_sweep(jobs, scheduler="serial", journal=jr, progress=second)
    assert codes[::2] == [2, 2, 2]
    assert all(f"frictionfmu: error: journal in use: {str(jr)!r}" in e and "Traceback" not in e for e in codes[1::2])
    assert set(read_journal(jr)) == {j.key for j in jobs} and len(jr.read_text().splitlines()) == 3


@pytest.mark.parametrize("option, value, match", [
    ("--steps-per-period", "1" + "0" * 400, "invalid integer"),   # was a failed job (OverflowError row)
    ("--workers", "1" + "0" * 400, "invalid integer"),
    ("--workers", "100000", "`n_workers` must be <= 256"),         # oscillator.sweep.MAX_LOCAL_WORKERS
])
def test_counts_bounded_before_any_job(option, value, match, tmp_path, capsys):
    """Counts of 400 digits and local clusters of 1e5 processes are exit 2 before any job runs."""
    argv = ["sweep", "--normal-load", "2", "--freq", "1.3", "--kind", "timeint", "--json", option, value,
            "--out", str(tmp_path / "s.csv")]
    rc, d = _run(capsys, argv)
    assert rc == 2 and match in d["error"], d
    assert not (tmp_path / "s.csv").exists() and not (tmp_path / "s.csv.jsonl").exists()


# ------------------------------------------------------------------ --kind mhb
MHB = ["sweep", "--kind", "mhb", "--fmin", "1.0", "--fmax", "1.2", "--step", "0.05", "--harmonics", "3",
       "--samples", "64", "--serial"]


@pytest.fixture(scope="module")
def model3d(tmp_path_factory):
    from oscillator.model.examples import example_path
    d = tmp_path_factory.mktemp("model")
    for name in ("table1_3d.json", "table1_3d_modes.csv"):
        (d / name).write_bytes(example_path(name).read_bytes())
    return d / "table1_3d.json"


def test_mhb_study_of_a_model_file(model3d, tmp_path, capsys):
    """A preload study: one FRF job per --load-scale, rows as a direct multi_harmonic_balance call
    (the reference) gives them; the text names each FRF's largest response; --resume reuses all."""
    import numpy as np

    from oscillator import ModalSystem, multi_harmonic_balance
    argv = MHB + ["--model", str(model3d), "--load-scale", "1", "2", "--out", str(tmp_path / "s.parquet")]
    rc, d = _run(capsys, argv + ["--json"])
    assert rc == 0 and d["n_jobs"] == 2 and d["success"], d["message"]
    s = ModalSystem.from_file(model3d)
    ref = multi_harmonic_balance(s, [s.contacts[0].with_preload(2.0)], np.arange(5) * 0.05 + 1.0,
                                 harmonics=3, samples=64)
    top = max([p.amp_x for p in ref.points if p.on_grid] + [p.amp_x for p in ref.peaks])
    assert d["rows"][1]["peak_amp_x"] == top and d["rows"][1]["n_peaks"] == len(ref.peaks)
    assert main(argv + ["--resume"]) == 0
    cap = capsys.readouterr()
    assert "2 jobs: 0 computed, 2 from the journal" in cap.out and "mhb load=scale=2.0: largest x amplitude" in cap.out


@pytest.mark.parametrize("extra, match", [
    (["--normal-load", "1", "--harmonics", "0"], "`harmonics` must be an integer >= 1, got 0"),
    (["--normal-load", "1", "--samples", "8"], "`samples` must be an integer >= 4 harmonics + 4 (16 at H = 3), got 8"),
    (["MODEL", "--load-scale", "-1"], "`load_scale` must be >= 0, got -1.0"),
    (["MODEL", "--load-scale", "nan"], "`load_scale` must be finite, got nan"),
    (["MODEL", "--normal-load", "stuck"], "`normal_load` 'stuck' is not a preload of a 3D contact"),
    (["MODEL", "--normal-load", "1", "--load-scale", "2"], "`--load-scale` and `--normal-load` must not both"),
    (["--load-scale", "2"], "`load_scale` needs a model with contacts (model 'table1' has none"),
    (["--normal-load", "1", "--mu", "-0.1"], "`mu` must be >= 0, got -0.1"),
    (["--normal-load", "1", "--k", "20,30,20"], "`k` must be symmetric positive definite"),
    (["--normal-load", "1", "--freq", "1.2", "1.1"], "`freqs_hz` must be strictly increasing, got 1.1 after 1.2"),
    (["--normal-load", "1", "--fmin", "0.1", "--fmax", "1000", "--step", "0.01"],
     "`freqs_hz` must hold 1 to 2000 frequencies (MAX_MHB_FREQS), got 99991"),
    ([], "`--normal-load` (or `--grid FILE.csv`) is required"),
    (["--model", "TMP/missing.json", "--normal-load", "1"], "`model` file"),
    (["--kind", "timeint", "MODEL", "--normal-load", "1"], "`--model` applies to `--kind mhb` only"),
    (["--kind", "timeint", "--normal-load", "1", "--harmonics", "3"], "`--harmonics` applies to `--kind mhb` only"),
    (["--kind", "timeint", "mhb", "MODEL", "--normal-load", "1"], "`--model` applies to `--kind mhb` only (the points"),
    (["--kind", "mhb", "cosim", "--load-scale", "1"], "`--load-scale` applies to `--kind mhb` only"),
])
def test_bad_mhb_input_exits_2_naming_it(model3d, tmp_path, capsys, extra, match):
    out = tmp_path / "s.csv"
    argv = [{"MODEL": "--model=" + str(model3d)}.get(a, a.replace("TMP", str(tmp_path))) for a in extra]
    rc = main(MHB + argv + ["--out", str(out), "--json"])
    cap = capsys.readouterr()
    assert rc == 2 and match in json.loads(cap.out)["error"], cap.out
    assert "Traceback" not in cap.err and not out.exists() and not (tmp_path / "s.csv.jsonl").exists()


def test_failed_mhb_job_exits_1(capsys, tmp_path):
    """A job that fails when it runs (a frequency whose modal dynamic stiffness is not a float at
    H = 3) is a failed row: exit 1 with the one-line reason; the other job's row is kept."""
    rc, d = _run(capsys, MHB[:3] + ["--freq", "1.2", "1e150", "--harmonics", "3", "--samples", "64",
                                    "--normal-load", "1", "--serial", "--out", str(tmp_path / "s.csv"), "--json"])
    assert rc == 1 and d["n_failed"] == 1 and "`freqs_hz`" in d["message"], d


def test_unconverged_frf_exits_1(capsys, tmp_path, monkeypatch):
    """A frequency response that did not converge (``success`` false in its row, here forced on the
    real result) makes the sweep exit 1 and says which, in the one-line message."""
    from oscillator.sweep import jobs as jobs_mod
    real = jobs_mod.mhb_results
    monkeypatch.setattr(jobs_mod, "mhb_results", lambda job: dict(real(job), success=False,
                                                                   message="stopped at 1.1 Hz\nstep too small"))
    argv = MHB + ["--normal-load", "1", "2", "--out", str(tmp_path / "s.csv")]
    rc, d = _run(capsys, argv + ["--json"])
    assert rc == 1 and d["n_failed"] == 0 and not d["success"] and "\n" not in d["message"]
    assert "2 frequency response(s) not converged, first mhb|" in d["message"]
    assert d["message"].endswith("stopped at 1.1 Hz step too small")
    assert main(argv + ["--resume"]) == 1 and "NOT converged" in capsys.readouterr().out


def test_points_and_frfs_in_one_sweep(capsys, tmp_path):
    """--kind timeint mhb on Table 1: a point per (load, frequency) and one FRF per load."""
    rc, d = _run(capsys, MHB[:2] + ["timeint", "mhb", "--normal-load", "1", "--freq", "1.2", "1.3",
                                    "--harmonics", "3", "--samples", "64", "--steps-per-period", "64",
                                    "--serial", "--out", str(tmp_path / "s.csv"), "--json"])
    assert rc == 0 and [r["key"].split("|")[0] for r in d["rows"]] == ["mhb", "timeint", "timeint"]
    import csv
    with open(tmp_path / "s.csv", newline="") as fh:
        head = next(csv.reader(fh))
    assert "amp_x" in head and "frf_amp_x" in head
