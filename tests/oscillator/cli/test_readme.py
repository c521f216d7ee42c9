"""The README's Quick start: exactly two commands, and CI runs the second one verbatim."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def _quick_start_commands():
    text = (ROOT / "README.md").read_text()
    qs = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return [b.strip() for b in re.findall(r"```sh\n(.*?)```", qs, flags=re.S)]


def test_two_commands():
    cmds = _quick_start_commands()
    assert len(cmds) == 2 and all("\n" not in c for c in cmds)
    assert cmds[0].startswith("python3 -m pip install . && frictionfmu reproduce")
    assert cmds[1].endswith("python3 -m pytest -q --runslow")    # CI runs the slow tests too


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    m = re.search(r"^TEST_CMD='(.*)'$", ci, flags=re.M)
    assert m and m.group(1) == _quick_start_commands()[1]
    assert 'eval "$TEST_CMD"' in ci or "$TEST_CMD" in ci.split("TEST_CMD=", 1)[1]
