"""Session setup of the whole suite: FMUs nobody built go to a private cache of this session.

``oscillator.cosim.default_fmu_paths`` builds missing FMUs once into the user cache
(``fmu_src.dist.cached_build``); the suite points that cache at pytest's base temporary folder,
so a test run never writes into ``~/.cache`` and the ``fmus`` fixture (``_support.fmu``) and the
library's own lookups share one build.
"""

from __future__ import annotations

import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def _private_fmu_cache(tmp_path_factory):
    key = "FRICTIONFMU_FMU_CACHE"
    old = os.environ.get(key)
    os.environ[key] = str(tmp_path_factory.getbasetemp() / "fmu-cache")
    yield
    if old is None:
        os.environ.pop(key, None)
    else:
        os.environ[key] = old
