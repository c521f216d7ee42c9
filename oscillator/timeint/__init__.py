"""Direct time integration: the arbiter of the harmonic-balance results.

Modules (each imports only the ones above it in this list, the model layer
:mod:`oscillator.model` and :mod:`contact`):

* :mod:`~oscillator.timeint.periodicity`: the Poincare periodicity criterion
  (Numba kernels, also called from Python by the co-simulation master) and
  the post-processing of the last period (fundamental, ellipse, message), and
  :class:`PeriodicResponse`, the fields both integrators' results report.
* :mod:`~oscillator.timeint._kernels`: the integrator kernels.
* :mod:`~oscillator.timeint.single`: :func:`time_integrate` (one contact,
  :class:`TimeIntResult`), :func:`timeint_coefficients`, :func:`initial_state`,
  :func:`stable_scheme` (the step check and scheme of both integrators).
* :mod:`~oscillator.timeint.contacts`: :func:`time_integrate_contacts`
  (several contacts, general ``k``, time-varying normal load,
  :class:`ContactsTimeIntResult`).
"""

from .contacts import ContactsTimeIntResult, contacts_initial_state, time_integrate_contacts
from .single import TimeIntResult, initial_state, time_integrate, timeint_coefficients

__all__ = ["TimeIntResult", "time_integrate", "timeint_coefficients", "initial_state",
           "ContactsTimeIntResult", "time_integrate_contacts", "contacts_initial_state"]
