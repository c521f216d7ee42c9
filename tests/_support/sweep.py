"""Shared helpers of the sweep tests (tests/oscillator/sweep/, tests/oscillator/cli/test_sweep.py).

``failing_job``: a valid job that fails when it runs, for a numerical reason that does not depend
on the FMUs: the time step is beyond the stability limit of :func:`oscillator.time_integrate`
(``omega_max h <= 1``; with the contact stiffness 1e6 N/m the limit is 188 steps per period at
1.2 Hz and 161 at 1.4 Hz, far above the 8 or 64 asked for).  It fails in milliseconds.
"""

from __future__ import annotations

from oscillator.sweep import SweepJob

#: The error text the failing job reports (a prefix).
FAILING_ERROR = "FrictionInputError: `steps_per_period` must be >="


def failing_job(normal_load: float = 1.0, freq_hz: float = 1.2, steps_per_period: int = 8) -> SweepJob:
    """A time-integration job that fails at run time (see the module docstring)."""
    return SweepJob("timeint", normal_load, freq_hz, k=1e6, steps_per_period=steps_per_period)


#: Result columns that differ between two runs of the same job (time, process, clock).
VOLATILE = ("elapsed_s", "worker", "finished_at")
