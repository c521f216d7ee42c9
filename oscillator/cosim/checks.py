"""The checks of a co-simulation run, made before any FMU is opened (:mod:`oscillator.cosim.master`).

What the FMUs would refuse is refused here, as a :class:`contact.FrictionInputError` naming the
argument: the run arguments, the system and its contact (by the contact FMUs' own setup kernels,
:func:`oscillator.cosim.fmus.check_contact_parameters`), and the communication step, which the
oscillator FMU must be able to take (:func:`step_size`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Optional

import numpy as np

from contact.validation import FrictionInputError, check_int, check_scalar

from ..model.contacts import ModalContact, resolve_contact, resolve_contacts
from ..model.discretize import ModalPropagator
from ..model.system import ModalSystem
from ..timeint.single import check_timeint_memory
from .couplings import Coupling, coupling_for
from .fmus import check_contact_parameters

__all__ = ["CosimModel", "RunSettings", "check_system", "contact3d_of", "cosim_model", "run_arguments", "step_size"]


@dataclass(frozen=True)
class RunSettings:
    """The validated run arguments of :func:`oscillator.cosim.cosimulate` (:func:`run_arguments`)."""

    freq_hz: float
    steps_per_period: int
    min_periods: int
    max_periods: int
    max_iterations: int
    tol: float
    iteration_tol: float
    coupling: Coupling


def run_arguments(freq_hz, steps_per_period, min_periods, max_periods, max_iterations, tol, iteration_tol,
                  coupling, iterate) -> RunSettings:
    """The validated run arguments of :func:`cosimulate` and the coupling scheme."""
    f0 = check_scalar("freq_hz", freq_hz, minimum=0.0, strict=True)
    nper = check_int("steps_per_period", steps_per_period, 8)
    min_p = check_int("min_periods", min_periods, 2)
    max_p = check_int("max_periods", max_periods, min_p)
    max_it = check_int("max_iterations", max_iterations, 1)
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    itol = check_scalar("iteration_tol", iteration_tol, minimum=0.0, strict=True)
    return RunSettings(f0, nper, min_p, max_p, max_it, tol, itol, coupling_for(coupling, iterate))


def step_size(system: ModalSystem, f0: float, nper: int, max_p: int, d: int) -> float:
    """The communication step ``h = 1 / (f0 nper)`` [s], checked before any FMU runs: the run's
    memory (:func:`oscillator.timeint.single.check_timeint_memory`: ``19 + 15 d`` numbers per step,
    the period's record, ``3 d + 1``, and the FMU outputs kept as Python lists), ``h`` and the end
    time ``max_p / f0`` finite and > 0, and the oscillator FMU's exact step over ``h``
    representable (its maps, :class:`oscillator.model.discretize.ModalPropagator`, the code both
    oscillator FMUs run, finite: for Table 1 at 400 steps per period they are not below about
    ``freq_hz = 3e-47`` Hz, ``h = 8.5e43`` s)."""
    check_timeint_memory(nper, max_p, 19 + 15 * d)
    h = 1.0 / (f0 * nper)
    if not (math.isfinite(h) and h > 0.0 and math.isfinite(max_p / f0)):
        raise FrictionInputError(f"`freq_hz` must give a finite communication step 1 / (freq_hz steps_per_period) > 0 "
                                 f"and end time max_periods / freq_hz, got freq_hz = {f0!r} with {nper} steps per "
                                 f"period and at most {max_p} periods")
    with np.errstate(all="ignore"):
        maps = ModalPropagator.from_system(system, f0).maps(h)
        finite = all(np.all(np.isfinite(m)) for m in (maps.Phi, maps.Gamma_e, maps.Gamma_0, maps.Gamma_1))
    if not finite:
        raise FrictionInputError(f"`freq_hz` is too small for the oscillator FMU: its exact step over h = 1 / "
                                 f"(freq_hz steps_per_period) = {h:.3g} s is not representable (got freq_hz = {f0!r}; "
                                 "raise freq_hz or steps_per_period)")
    return h


@dataclass(frozen=True)
class CosimModel:
    """What the FMU pair runs: the two-mode system, its one contact as the contact FMU takes it, and
    the start (:func:`cosim_model`; the FMU parameters: :data:`oscillator.cosim.fmus.PARAMETERS`).

    Attributes
    ----------
    system : ModalSystem
    contact : ContactSpec or ModalContact
        The 2D contact (the system's ``k``, ``mu`` at a normal load) or the 3D one.
    d : int
        Directions at the contact, 2 or 3 (the FMU pair: :data:`oscillator.cosim.fmus.PAIRS`).
    mode_shape : ndarray (2, d)
        The contact's mode shapes (``u = Phi^T q``).
    k : ndarray (2, 2); kn, mu, load : float
        Tangential [N/m] and normal [N/m] stiffness (``kn``: 3D, else ``None``), friction
        coefficient, normal load ``n`` (2D) or preload ``n0`` (3D) [N].
    label : float or str
        The normal load as the result reports it (2D: a number or ``"stuck"``; 3D: ``n0``).
    slip_limit : float
        ``mu n`` (3D: ``mu n0``) [N].
    force_scale : float
        The force scale of the periodicity test and the iteration tolerance [N]: the slip limit
        (0: the force is not in the test), 3D ``n0`` (1 if ``n0 = 0``).
    freq_hz : float; q0, qd0 : ndarray (2,); f_start : ndarray (2,)
        The run's frequency [Hz], the modal start [m], [m/s] and the contact's start force on the
        ground [N] (:meth:`started`).
    """

    system: ModalSystem
    contact: Any
    d: int
    mode_shape: np.ndarray
    k: np.ndarray
    kn: Optional[float]
    mu: float
    load: float
    label: Any
    slip_limit: float
    force_scale: float
    freq_hz: float = 0.0
    q0: Any = None
    qd0: Any = None
    f_start: Any = None

    def started(self, freq_hz: float, start: tuple) -> "CosimModel":
        """This model at ``freq_hz`` from ``start = (q0, qd0, f_start)``."""
        q0, qd0, f_start = start
        return replace(self, freq_hz=freq_hz, q0=q0, qd0=qd0, f_start=f_start)


def _wants_3d(system: Any, normal_load: Any) -> bool:
    """A 3D run: ``normal_load`` is a ModalContact (or a sequence of them), or ``None`` with a
    system whose contacts are 3D."""
    if isinstance(normal_load, ModalContact):
        return True
    if isinstance(normal_load, (list, tuple)) and any(isinstance(c, ModalContact) for c in normal_load):
        return True
    return (normal_load is None and isinstance(system, ModalSystem)
            and any(c.is_3d for c in system.contacts))


def cosim_model(system: Optional[ModalSystem], normal_load: Any) -> CosimModel:
    """The run's model: a 3D contact (``normal_load`` a ModalContact or a list of one, or ``None``
    and the system's contact is 3D: :func:`contact3d_of`), else the 2D contact at the normal load
    ``normal_load`` (:func:`check_system`), checked against the contact FMU's limits."""
    if _wants_3d(system, normal_load):
        ct = contact3d_of(system, normal_load)
        return CosimModel(system, ct, 3, np.asarray(ct.mode_shape, dtype=float), np.asarray(ct.k, dtype=float),
                          ct.kn, ct.mu, ct.n0, float(ct.n0), ct.mu * ct.n0, ct.n0 if ct.n0 > 0.0 else 1.0)
    system, spec = check_system(system, normal_load)
    return CosimModel(system, spec, 2, np.asarray(system.mode_shape, dtype=float), spec.k, None, spec.mu,
                      spec.normal_load, spec.label, spec.slip_limit, spec.slip_limit)


def check_system(system: Optional[ModalSystem], normal_load: Any) -> tuple:
    """``(system, spec)`` of :func:`cosimulate`: the default Table 1 system, 2 modes, a finite load
    that FrictionContact2D takes with the system's contact
    (:func:`oscillator.cosim.fmus.check_contact_parameters`)."""
    system = ModalSystem.yang_menq() if system is None else system
    if not isinstance(system, ModalSystem):
        raise FrictionInputError(f"`system` must be a ModalSystem, got {type(system).__name__}")
    if system.n_modes != 2:
        raise FrictionInputError(f"`system` must have 2 modes for the 2DOF FMU, got {system.n_modes}")
    if isinstance(normal_load, str) or (isinstance(normal_load, (int, float)) and math.isinf(normal_load)):
        raise FrictionInputError(f"`normal_load` must be a finite number >= 0 for co-simulation, got {normal_load!r}")
    spec = resolve_contact(system, normal_load)
    check_contact_parameters(spec.k, spec.mu, spec.normal_load)
    return system, spec


def contact3d_of(system: ModalSystem, contact: Any):
    """The one 3D contact of a two-mode ``system`` (``contact``: as ``resolve_contacts``) for
    :func:`cosimulate` (3D), which FrictionContact3D must take (``kt``, ``kn``, ``mu``, ``n0``:
    :func:`oscillator.cosim.fmus.check_contact_parameters`)."""
    if not isinstance(system, ModalSystem):
        raise FrictionInputError(f"`system` must be a ModalSystem, got {type(system).__name__}")
    if system.n_modes != 2:
        raise FrictionInputError(f"`system` must have 2 modes for the 2DOF FMU, got {system.n_modes}")
    cts = resolve_contacts(system, contact)
    if len(cts) != 1 or not cts[0].is_3d:
        raise FrictionInputError(f"`contact` must be one 3D contact (with `kn`, `n0`), got {len(cts)} "
                                 f"contact(s){'' if len(cts) != 1 else ' without kn'}")
    ct = cts[0]
    check_contact_parameters(ct.k, ct.mu, ct.n0, kn=ct.kn)
    return ct
