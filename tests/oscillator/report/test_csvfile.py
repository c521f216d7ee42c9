"""Tests of the report's file writers (``oscillator/report/csvfile.py``): every file atomic.

Reference: the contract of :func:`os.replace` (atomic within a folder): after a failed write the
old file is whole and no temporary file is left; after a good one the file holds exactly the
new content, with the permissions :func:`open` would give (``0o666`` under the umask).
"""

from __future__ import annotations

import csv
import json
import os
import stat

import pytest

from oscillator.report.csvfile import atomic_write, save_png, write_csv, write_json, write_text


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


def test_write_replaces_whole_file_with_umask_permissions(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("old\n")
    assert write_csv(p, ["x [-]", "ok"], [[1.5, True], [None, False]]) == "a.csv"
    with open(p, newline="", encoding="utf-8") as fh:
        assert list(csv.reader(fh)) == [["x [-]", "ok"], ["1.5", "True"], ["", "False"]]
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask
    assert _names(tmp_path) == ["a.csv"]


def test_failure_mid_file_keeps_the_old_file(tmp_path):
    """The issue-13 reproducer: a failure after some rows (a full disk) left figure3.csv cut
    mid-row.  Now the old file stays as it was and nothing else is left in the folder."""
    p = tmp_path / "figure3.csv"
    write_csv(p, ["k"], [[1], [2]])
    before = p.read_bytes()

    def rows():
        yield [3]
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space"):
        write_csv(p, ["k"], rows())
    assert p.read_bytes() == before
    assert _names(tmp_path) == ["figure3.csv"]


def test_full_disk_at_flush(tmp_path, monkeypatch):
    """ENOSPC reported only when the data reach the disk (delayed allocation): still atomic."""
    p = tmp_path / "summary.json"

    def full(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError):
        write_json(p, {"a": 1})
    assert not p.exists() and _names(tmp_path) == []


def test_target_is_a_folder(tmp_path):
    (tmp_path / "x.png").mkdir()
    with pytest.raises(OSError):
        write_text(tmp_path / "x.png", "data")
    assert _names(tmp_path) == ["x.png"] and (tmp_path / "x.png").is_dir()


def test_read_only_folder(tmp_path, monkeypatch):
    """A folder that refuses new files (simulated: the suite may run as root, which ignores
    permission bits): the error propagates, nothing is written."""
    real_open = os.open

    def refuse(path, flags, mode=0o777, **kw):
        if str(path).startswith(str(tmp_path)):
            raise OSError(30, "Read-only file system", str(path))
        return real_open(path, flags, mode, **kw)

    monkeypatch.setattr(os, "open", refuse)
    with pytest.raises(OSError, match="Read-only"):
        write_text(tmp_path / "index.html", "x")
    monkeypatch.undo()
    assert _names(tmp_path) == []


def test_json_text_and_png(tmp_path):
    assert write_json(tmp_path / "s.json", {"a": [1, None]}) == "s.json"
    assert json.loads((tmp_path / "s.json").read_text(encoding="utf-8")) == {"a": [1, None]}
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1, 1))
    fig.add_subplot(1, 1, 1).plot([0, 1])
    assert save_png(fig, tmp_path / "f.png", dpi=50) == "f.png"
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with atomic_write(tmp_path / "b.bin", "wb") as fh:
        fh.write(b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert _names(tmp_path) == ["b.bin", "f.png", "s.json"]
