"""Co-simulation of the oscillator and contact FMUs: an fmpy master with a table of couplings.

Modules (each imports only the ones above it in this list, the layers below:
:mod:`oscillator.timeint`, :mod:`oscillator.model` and :mod:`contact`):

* :mod:`~oscillator.cosim.fmus`: the FMU pair of each contact dimension (:data:`PAIRS`: the 2D
  and the 3D pair, the variables the master uses), the files (:func:`default_fmu_paths`,
  :data:`CONTACT_FMU`, :data:`OSCILLATOR_FMU`) of either build
  (:data:`FMU_BUILDS`: ``"pythonfmu"`` in ``dist/``, ``"native"`` in
  ``dist/native/``), :class:`FMUSlave` (one instantiated FMU, fmpy imported
  lazily), :class:`FMUPair` (2D or 3D), the one table of the model's parameters onto the FMUs'
  variables (:data:`PARAMETERS`) and the initialization.
* :mod:`~oscillator.cosim.checks`: the run's checks before any FMU opens (:class:`RunSettings`,
  :class:`CosimModel`: the system and its one contact as the contact FMU takes it).
* :mod:`~oscillator.cosim.couplings`: the coupling schemes as a table
  (:data:`COUPLINGS`: Gauss-Seidel, Jacobi, iterative Gauss-Seidel).
* :mod:`~oscillator.cosim.master`: :func:`cosimulate`, the one driver of the 2D and the 3D pair
  (period by period until periodic, :mod:`oscillator.timeint.periodicity`), :class:`CosimResult`
  (3D fields ``None`` in 2D), the start from a balance point (:func:`initial_contact_force`;
  3D: ``initial_contact3d``); :func:`cosimulate3d` is its alias for a 3D contact, and
  ``Cosim3DResult`` the former name of :class:`CosimResult`.
"""

from .couplings import COUPLINGS, Coupling
from .fmus import CONTACT_FMU, FMU_BUILDS, OSCILLATOR_FMU, PAIRS, PARAMETERS, FMUPair, FMUSlave, default_fmu_paths
from .master import Cosim3DResult, CosimResult, cosimulate, cosimulate3d, initial_contact_force, initial_modal

__all__ = ["CosimResult", "Cosim3DResult", "cosimulate", "cosimulate3d", "default_fmu_paths", "FMUPair", "FMUSlave",
           "CONTACT_FMU", "OSCILLATOR_FMU", "FMU_BUILDS", "PAIRS", "PARAMETERS", "COUPLINGS", "Coupling",
           "initial_contact_force", "initial_modal"]

