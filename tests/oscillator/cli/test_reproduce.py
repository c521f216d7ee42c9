"""Tests of ``frictionfmu reproduce``'s command-line side (``oscillator/cli/reproduce.py``); the
report itself: ``tests/oscillator/report/test_reproduce.py``."""

from __future__ import annotations

import io
from types import SimpleNamespace

import pytest

from oscillator.cli.reproduce import _StageBars


class TTY(io.StringIO):
    def isatty(self):
        return True


def _bars(json_flag, stream):
    bars = _StageBars(SimpleNamespace(json=json_flag, out="rep", quick=True), stream=stream)
    for stage, n in (("contact figures", 4), ("FMUs", 1)):
        bars(0, 0, stage)                       # the stage starts (reproduce's first call)
        for i in range(n + 1):
            bars(i, n, stage)
    bars(0, 0, "validation sweep")
    bars(1, 3, "validation sweep")              # a stage that stops early (it failed)
    bars.close()
    return stream.getvalue()


def test_reproduce_draws_one_bar_per_stage():
    """``frictionfmu reproduce`` on a terminal: a first line, then a live bar per stage, each
    line ended (with --json too: the bars are on stderr)."""
    for json_flag in (False, True):
        out = _bars(json_flag, TTY())
        assert out.startswith("reproduce: writing the report into rep (quick); a first run compiles")
        assert out.count("\n") == 4 and "contact figures" in out and "4/4" in out and "1/3" in out
        assert "\r" in out and "[####" in out


def test_reproduce_progress_without_a_terminal():
    """Issue 19: 204 s without a line when stderr is not a terminal.  Now plain lines, per stage
    its name, done/total and elapsed time, a line at its start (before its first step, which may
    compile Numba kernels for minutes) and at its end, with --json too."""
    for json_flag in (False, True):
        lines = _bars(json_flag, io.StringIO()).splitlines()
        assert lines[0].startswith("reproduce: writing the report into rep")
        assert lines[1] == "contact figures: started" and lines[2].startswith("contact figures: 0/4 (0 %), ")
        assert [ln for ln in lines if "done" in ln] == [
            ln for ln in lines if ln.startswith(("contact figures: 4/4 done, ", "FMUs: 1/1 done, "))]
        assert "validation sweep: started" in lines and lines[-1].startswith("validation sweep: 1/3 (33 %), ")
        assert not any("\r" in ln or "#" in ln for ln in lines)


# ------------------------------------------------------------------ --out (issue 13)
def _main_json(argv, capsys):
    from oscillator.cli import main

    code = main(argv)
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert len(lines) == 1, out                      # one JSON object on stdout
    import json

    return code, json.loads(lines[0])


def test_out_is_an_existing_file(tmp_path, capsys):
    """``reproduce --out FILE``: exit 2 and one JSON object naming ``out``, before any work; the
    file is left as it was."""
    f = tmp_path / "report.txt"
    f.write_text("keep me")
    code, d = _main_json(["reproduce", "--quick", "--out", str(f), "--json"], capsys)
    assert code == 2
    assert d["error"].startswith("`out` must be a folder, got the existing file")
    assert f.read_text() == "keep me" and sorted(p.name for p in tmp_path.iterdir()) == ["report.txt"]


def test_out_inside_a_file(tmp_path, capsys):
    (tmp_path / "f").write_text("")
    code, d = _main_json(["reproduce", "--out", str(tmp_path / "f" / "rep"), "--json"], capsys)
    assert code == 2 and d["error"].startswith("`out` must be a writable folder")


def test_out_read_only_folder(tmp_path, capsys, monkeypatch):
    """A read-only folder (simulated: the suite may run as root, which ignores permission bits;
    the file system refuses every new file under it): exit 2, one JSON object, nothing written."""
    import os

    ro = tmp_path / "ro"
    ro.mkdir()
    real_open = os.open

    def refuse(path, flags, mode=0o777, **kw):
        if str(path).startswith(str(ro)) and flags & os.O_CREAT:
            raise OSError(30, "Read-only file system", str(path))
        return real_open(path, flags, mode, **kw)

    monkeypatch.setattr(os, "open", refuse)
    code, d = _main_json(["reproduce", "--quick", "--out", str(ro), "--json"], capsys)
    monkeypatch.undo()
    assert code == 2
    assert d["error"] == f"`out` must be a writable folder, got {str(ro)!r}: Read-only file system"
    assert list(ro.iterdir()) == []



# ------------------------------------------------------------------ issue 19: checked before any work
def test_out_name_utf8_cannot_encode(tmp_path, capsys, monkeypatch):
    """``--out $'x\\xff'`` computed 80 s, then died in UnicodeEncodeError (no JSON, no index.html):
    exit 2 naming ``out`` at once, nothing created."""
    monkeypatch.chdir(tmp_path)
    code, d = _main_json(["reproduce", "--quick", "--out", "x\udcff", "--json"], capsys)
    assert code == 2 and d["error"].startswith("`out` must be a folder name that UTF-8 can encode")
    assert list(tmp_path.iterdir()) == []


def test_fmu_dir_missing(tmp_path, capsys):
    """``--fmu-dir /nonexistent`` ran 83 s and failed 105 of 585 jobs (exit 1): exit 2 at once."""
    code, d = _main_json(["reproduce", "--quick", "--out", str(tmp_path / "r"), "--fmu-dir",
                          str(tmp_path / "nonexistent"), "--json"], capsys)
    assert code == 2 and d["error"].startswith("`fmu_dir` must be an existing folder")
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("workers, match", [
    ("1" + "0" * 400, "invalid integer"),                  # a 400-digit count: refused by the parser
    ("100000", "`n_workers` must be <= 256"),               # 1e5 worker processes: refused, not started
])
def test_workers_bounded_before_any_work(workers, match, tmp_path, capsys):
    """``--workers`` with 400 digits started the whole run; any count above the local-cluster bound
    (``oscillator.sweep.MAX_LOCAL_WORKERS``) is exit 2 at once, nothing created."""
    code, d = _main_json(["reproduce", "--quick", "--out", str(tmp_path / "r"), "--workers", workers,
                          "--json"], capsys)
    assert code == 2 and match in d["error"], d
    assert not (tmp_path / "r").exists()


def test_a_section_not_run_exits_1(capsys, monkeypatch):
    """A report whose section could not run (``success`` false, the stage "not run"): exit 1, the
    headline on the first line and "not run" in the run-time table."""
    from oscillator.report.reproduce import ReproduceResult

    head = "FAILED: 1 section not run: Variable normal load and separation (benchmark model x not found)."
    res = ReproduceResult(out="r", index="r/index.html", files=[], checks={}, failures=[], success=False,
                          stages=[{"name": "normal load and separation", "seconds": 0.0,
                                   "status": "not run: benchmark model x not found"}],
                          message=head + " Report in r (1.0 s).")
    monkeypatch.setattr("oscillator.cli.reproduce.reproduce", lambda *a, **k: res)
    from oscillator.cli import main

    assert main(["reproduce", "--out", "r"]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(head) and "not run: benchmark model x not found" in out[-1]
    assert "0.00 s  not run" in out[-1]


def test_help_says_what_quick_and_fmu_dir_do(capsys):
    """``--quick`` promised "35-80 s ... under 1.5 min" (204 s measured on a first run), and
    ``--fmu-dir`` "build them from this checkout into OUT/fmu" (they come from the user cache)."""
    from oscillator.cli import main

    assert main(["reproduce", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "1.5 min" not in text and "35-80" not in text and "from this checkout" not in text
    assert "first run takes several minutes" in text and "user cache" in text


def test_a_cache_others_could_write_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    """A user cache of FMUs with mode 0755 (another user could have planted code there if it was
    ever group- or world-writable; issue 19, 5.8) stopped the report only at its FMU stage, after
    15 s of figures: exit 2 at once, naming the folder and the fix, nothing written."""
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o755)
    cache.chmod(0o755)
    monkeypatch.setenv("FRICTIONFMU_FMU_CACHE", str(cache))
    code, d = _main_json(["reproduce", "--quick", "--out", str(tmp_path / "r"), "--json"], capsys)
    assert code == 2 and f"refusing the FMU cache folder {cache}" in d["error"] and "chmod 700" in d["error"]
    assert not (tmp_path / "r").exists()
