"""The balance layer: single-term and multi-harmonic balance, and their frequency responses.

Modules (each imports only the ones above it in this list, the model layer
:mod:`oscillator.model` and ``contact``):

* :mod:`~oscillator.balance.continuation`: Newton's method and pseudo-arclength
  continuation for ``R(y, lam) = 0`` (generic).
* :mod:`~oscillator.balance.describing`: describing-function providers (eqs. 15-16).
* :mod:`~oscillator.balance.results`: :class:`HBPoint`, :class:`Peak`,
  :class:`FRFResult`, :class:`MHBPoint`, :class:`MHBResult`.
* :mod:`~oscillator.balance.frf`: the one FRF driver (start, trace, folds,
  refined peaks), parametrised by the problem.
* :mod:`~oscillator.balance.aft`: alternating frequency-time evaluation of the
  exact contact law (:func:`aft_forces`).
* :mod:`~oscillator.balance.single`: single-term harmonic balance (Section 5.2:
  :func:`hb_point`, :func:`harmonic_balance`, :func:`frequency_sweep`,
  :func:`optimal_normal_load`).
* :mod:`~oscillator.balance.multi`: multi-harmonic balance (:func:`mhb_point`,
  :func:`multi_harmonic_balance`; ``docs/mhb.md``).
* :mod:`~oscillator.balance.nlmode`: nonlinear modes by EPMC (:func:`nonlinear_mode`;
  ``docs/nlmode.md``).

Numba kernels: ``_describing_kernels``,
``_hb_kernels``, ``_aft_kernels``, ``_mhb_kernels`` (and the differentiated
contact law, :mod:`contact._law_jac_kernels`).
"""

from .aft import AFT, aft_forces
from .continuation import Branch, BranchPoint, NewtonResult, StepControl, newton, tangent, trace_branch
from .describing import (REGIMES, DFProvider, ExactProvider, FunctionProvider, PathProvider,
                         TableProvider, default_provider, regime_of)
from .frf import FRFProblem, FRFTrace, trace_frf
from .multi import MHBProblem, mhb_point, multi_harmonic_balance
from .nlmode import EPMCProblem, NonlinearMode, NonlinearModePoint, nonlinear_mode
from .results import FRFResult, HBPoint, MHBPoint, MHBResult, Peak
from .single import (FIG8_LOADS, HBProblem, OptimumResult, frequency_grid, frequency_sweep,
                     harmonic_balance, hb_point, optimal_normal_load)

__all__ = [
    "AFT",
    "FIG8_LOADS",
    "REGIMES",
    "Branch",
    "BranchPoint",
    "DFProvider",
    "EPMCProblem",
    "ExactProvider",
    "FRFProblem",
    "FRFResult",
    "FRFTrace",
    "FunctionProvider",
    "HBPoint",
    "HBProblem",
    "MHBPoint",
    "MHBProblem",
    "MHBResult",
    "NewtonResult",
    "NonlinearMode",
    "NonlinearModePoint",
    "OptimumResult",
    "PathProvider",
    "Peak",
    "StepControl",
    "TableProvider",
    "aft_forces",
    "default_provider",
    "frequency_grid",
    "frequency_sweep",
    "harmonic_balance",
    "hb_point",
    "mhb_point",
    "multi_harmonic_balance",
    "newton",
    "nonlinear_mode",
    "optimal_normal_load",
    "regime_of",
    "tangent",
    "trace_branch",
    "trace_frf",
]
