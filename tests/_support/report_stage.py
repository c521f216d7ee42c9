"""One report stage or section study run into a fresh folder, its progress calls recorded.

The report's stages share one signature, ``study(out, *, ..., progress=None)`` with
``progress(i, n)``; the tests run each once per module (a ``scope="module"`` fixture) and check the
files, the result and the progress::

    @pytest.fixture(scope="module")
    def study(tmp_path_factory):
        return run_stage(tmp_path_factory, "fi", friction_interface_study, settings=COARSE)
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest


def run_stage(tmp_path_factory, name: str, study, **kwargs) -> tuple:
    """``(out, study(out, progress=..., **kwargs), [(i, n), ...])`` with ``out`` a new folder."""
    out = tmp_path_factory.mktemp(name)
    calls = []
    return out, study(out, progress=lambda i, n: calls.append((i, n)), **kwargs), calls


def progress_reached_the_end(calls) -> bool:
    """Every call has ``i <= n`` and the last one ``i == n`` (the stage says it is done)."""
    return bool(calls) and calls[-1][0] == calls[-1][1] and all(i <= n for i, n in calls)


#: The coarse friction-interface model of the tests (10 nodes on the centre line, 16 modes, one
#: preload, 5 grid frequencies): measured in tests/oscillator/report/test_friction_interface.py.
def coarse_interface_settings():
    from oscillator.report.friction_interface import InterfaceSettings   # lazy: tests only

    return InterfaceSettings(n_contacts=10, n_across=1, n_modes=16, preloads=(100.0,), samples=128, grid_points=5)


@pytest.fixture(scope="session")
def interface_study(tmp_path_factory):
    """The friction-interface section on the coarse model, computed once per session (tens of
    seconds): ``(out, study, progress calls)``."""
    from oscillator.report.friction_interface import friction_interface_study

    return run_stage(tmp_path_factory, "fi", friction_interface_study, settings=coarse_interface_settings())


def reuse_interface_study(monkeypatch, reproduce_module, interface_study) -> None:
    """Make ``reproduce`` take the session's coarse friction-interface section (its files copied
    into the report folder, progress reported) instead of computing the quick one again: for the
    tests of the report's plumbing, not of that section."""
    src, st, _ = interface_study

    def stage(out, quick=False, progress=None):
        for f in st.files:
            shutil.copy(Path(src) / f, Path(out) / f)
        if progress is not None:
            progress(1, 1)
        return st

    monkeypatch.setattr(reproduce_module, "friction_interface_study", stage)
