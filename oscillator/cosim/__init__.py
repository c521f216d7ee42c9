"""Co-simulation of the oscillator and contact FMUs: an fmpy master with a table of couplings.

Modules (each imports only the ones above it in this list, the layers below:
:mod:`oscillator.timeint`, :mod:`oscillator.model` and :mod:`contact`):

* :mod:`~oscillator.cosim.fmus`: the FMU files (:func:`default_fmu_paths`,
  :data:`CONTACT_FMU`, :data:`OSCILLATOR_FMU`) of either build
  (:data:`FMU_BUILDS`: ``"pythonfmu"`` in ``dist/``, ``"native"`` in
  ``dist/native/``), :class:`FMUSlave` (one instantiated FMU, fmpy imported
  lazily), :class:`FMUPair`, their parameters and initialization.
* :mod:`~oscillator.cosim.couplings`: the coupling schemes as a table
  (:data:`COUPLINGS`: Gauss-Seidel, Jacobi, iterative Gauss-Seidel).
* :mod:`~oscillator.cosim.master`: :func:`cosimulate` (period by period until
  periodic, :mod:`oscillator.timeint.periodicity`), :class:`CosimResult`, the
  start from a harmonic-balance point (:func:`initial_contact_force`);
  :func:`cosimulate3d` (:class:`Cosim3DResult`): the 3D contact with the 3D oscillator FMU.
"""

from .couplings import COUPLINGS, Coupling
from .fmus import CONTACT_FMU, FMU_BUILDS, OSCILLATOR_FMU, FMUPair, FMUSlave, default_fmu_paths
from .master import Cosim3DResult, CosimResult, cosimulate, cosimulate3d, initial_contact_force, initial_modal

__all__ = ["CosimResult", "Cosim3DResult", "cosimulate", "cosimulate3d", "default_fmu_paths", "FMUPair", "FMUSlave", "CONTACT_FMU",
           "OSCILLATOR_FMU", "FMU_BUILDS", "COUPLINGS", "Coupling", "initial_contact_force", "initial_modal"]

