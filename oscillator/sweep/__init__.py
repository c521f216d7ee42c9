"""Sweeps on Dask: time-integration and FMU co-simulation points, and MHB frequency responses, as independent jobs.

Modules (each imports only the ones above it in this list and the layers
below: :mod:`oscillator.cosim`, :mod:`oscillator.timeint`,
:mod:`oscillator.balance`, :mod:`oscillator.model`, :mod:`contact`):

* :mod:`~oscillator.sweep.mhb`: :class:`MHBJob`, one frequency response by
  multi-harmonic balance of a model per job (``kind="mhb"``), :func:`make_mhb_grid`,
  :func:`pack_model` (the model's canonical text and SHA-256, shipped to the workers).
* :mod:`~oscillator.sweep.jobs`: :class:`SweepJob` (validated when made),
  :func:`make_grid`, :data:`MAX_JOBS`, :func:`run_job` (one job, one row
  with the keys :data:`COLUMNS`), the FMU files shipped to the workers.
* :mod:`~oscillator.sweep.journal`: the JSON-lines journal, read as untrusted
  input (:func:`load_journal`, :func:`read_journal`, :func:`validate_row`),
  and :func:`write_table` (CSV or Parquet, atomic).
* :mod:`~oscillator.sweep.runner`: :func:`run_sweep` on a Dask cluster (or
  serially), :class:`SweepResult`, :func:`check_cluster_args`,
  :func:`default_workers`.
"""

from .jobs import COLUMNS, KINDS, MAX_JOBS, STARTS, SweepJob, make_grid, run_job
from .mhb import MHBJob, ModelSource, make_mhb_grid, pack_model
from .journal import load_journal, read_journal, table_columns, validate_row, write_table
from .runner import CONNECT_TIMEOUT, MAX_LOCAL_WORKERS, SweepResult, check_cluster_args, default_workers, run_sweep

__all__ = ["COLUMNS", "MAX_LOCAL_WORKERS", "SweepJob", "SweepResult", "check_cluster_args", "make_grid", "read_journal",
           "run_job", "run_sweep", "write_table", "default_workers", "KINDS", "STARTS",
           "CONNECT_TIMEOUT", "MAX_JOBS", "load_journal", "validate_row", "MHBJob", "ModelSource", "make_mhb_grid",
           "pack_model", "table_columns"]
