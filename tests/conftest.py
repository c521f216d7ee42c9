"""Session setup of the whole suite: FMUs nobody built go to a private cache of this session.

``oscillator.cosim.default_fmu_paths`` builds missing FMUs once into the user cache
(``fmu_src.dist.cached_build``); the suite points that cache at pytest's base temporary folder,
and the FMUs' package copies (``$FRICTIONFMU_CACHE_DIR``) to another folder there,
so a test run never writes into ``~/.cache`` and the ``fmus`` fixture (``_support.fmu``) and the
library's own lookups share one build.

The ``slow`` marker (registered in pyproject.toml): a long test whose checks faster tests also
make.  A bare ``pytest`` skips it; ``pytest --runslow`` (the README's test command, which CI runs)
runs everything.

Long subprocess jobs some tests need (the native FMU build, ``reproduce --quick``, the installed
package's environment and its commands: ``_support.background``) start on a background thread
before the first test, one at a time, on the core pytest leaves idle; the tests take their
results.
"""

from __future__ import annotations

import os

# One BLAS thread in this process and in every process the tests start (they inherit it; numpy is
# not imported yet): the suite keeps both cores of the 2-core CI machine busy (the background jobs
# beside the tests), and OpenBLAS's threads then spin against the other core's work.  One MHB
# frequency response of the report's quick friction-interface model (240 unknowns) took 22 s
# instead of 0.5 s (docs/mhb.md: "set OPENBLAS_NUM_THREADS=1 on shared machines").  A value the
# caller set wins.  Not OMP_NUM_THREADS: the parallel Numba kernels' thread tests need their threads.
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest  # noqa: E402

from _support import background


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False,
                     help="also run the tests marked slow (CI and the README's test command do)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --runslow (CI does)")
    for item in items:
        if item.get_closest_marker("slow") is not None:
            item.add_marker(skip)


def pytest_collection_finish(session):
    # after the deselection (-k, -m) and the skips above: the background jobs a selected test needs
    background.select(session.items)


def pytest_terminal_summary(terminalreporter):
    lines = background.report()
    if lines:
        terminalreporter.write_sep("-", "background jobs (tests/_support/background.py)")
        for line in lines:
            terminalreporter.write_line(line)


@pytest.fixture(scope="session", autouse=True)
def _private_fmu_cache(tmp_path_factory):
    # the builds (fmu_src.dist) and the FMUs' package copies (fmu_src/_bootstrap.py): both must be
    # private folders of this user, which pytest's base temporary folder is
    base = tmp_path_factory.getbasetemp()
    keys = {"FRICTIONFMU_FMU_CACHE": base / "fmu-cache", "FRICTIONFMU_CACHE_DIR": base / "frictionfmu-cache"}
    old = {key: os.environ.get(key) for key in keys}
    for key, folder in keys.items():
        os.environ[key] = str(folder)
    background.start(tmp_path_factory)          # with the environment the tests see
    yield
    background.stop()
    for key, value in old.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value
