"""One report stage or section study run into a fresh folder, its progress calls recorded.

The report's stages share one signature, ``study(out, *, ..., progress=None)`` with
``progress(i, n)``; the tests run each once per module (a ``scope="module"`` fixture) and check the
files, the result and the progress::

    @pytest.fixture(scope="module")
    def study(tmp_path_factory):
        return run_stage(tmp_path_factory, "fi", friction_interface_study, settings=COARSE)
"""
from __future__ import annotations


def run_stage(tmp_path_factory, name: str, study, **kwargs) -> tuple:
    """``(out, study(out, progress=..., **kwargs), [(i, n), ...])`` with ``out`` a new folder."""
    out = tmp_path_factory.mktemp(name)
    calls = []
    return out, study(out, progress=lambda i, n: calls.append((i, n)), **kwargs), calls


def progress_reached_the_end(calls) -> bool:
    """Every call has ``i <= n`` and the last one ``i == n`` (the stage says it is done)."""
    return bool(calls) and calls[-1][0] == calls[-1][1] and all(i <= n for i, n in calls)
