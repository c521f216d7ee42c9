"""One Dask cluster of 2 worker processes for the session, reached through its address.

Starting a ``LocalCluster`` costs 15-20 s on a loaded 2-core machine (worker processes that
import numpy, numba and dask and load the kernels).  The tests whose subject is what a worker
process computes (the same rows as a serial run, the model or the FMU bytes shipped to it) share
this one, as a remote cluster would be used (``run_sweep(..., scheduler=address)``); the tests of
``run_sweep``'s own ``LocalCluster`` (start, shutdown, a killed worker) start their own.
"""
from __future__ import annotations

import logging

import pytest


@pytest.fixture(scope="session")
def cluster_address():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster:
        yield cluster.scheduler_address
