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
