"""Tests of ``frictionfmu reproduce``'s command-line side (``oscillator/cli/reproduce.py``); the
report itself: ``tests/oscillator/report/test_reproduce.py``."""

from __future__ import annotations

import io
from types import SimpleNamespace

from oscillator.cli.reproduce import _StageBars


class TTY(io.StringIO):
    def isatty(self):
        return True


def test_reproduce_draws_one_bar_per_stage(monkeypatch):
    """``frictionfmu reproduce`` on a terminal: a bar per stage, each line ended; none with --json."""
    for json_flag, expect in ((False, True), (True, False)):
        buf = TTY()
        monkeypatch.setattr("sys.stderr", buf)
        bars = _StageBars(SimpleNamespace(json=json_flag))
        for stage, n in (("contact figures", 4), ("FMUs", 1)):
            for i in range(n + 1):
                bars(i, n, stage)
        bars(1, 3, "validation sweep")          # a stage that stops early (it failed)
        bars.close()
        out = buf.getvalue()
        if expect:
            assert out.count("\n") == 3 and "contact figures" in out and "4/4" in out and "1/3" in out
        else:
            assert out == ""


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

