"""Co-simulation of the modal oscillator and the friction contact FMUs (fmpy master).

A fixed-step master over :class:`fmpy.fmi2.FMU2Slave` that couples
``ModalOscillator2DOF.fmu`` (no direct feedthrough) and
``FrictionContact2D.fmu`` (direct feedthrough), both built by
``build_fmu.py`` (:mod:`oscillator.cosim.fmus`).  Each communication step
``t_k -> t_k + h`` is by default a Gauss-Seidel sweep
(:mod:`oscillator.cosim.couplings` lists the schemes):

1. the oscillator steps with the contact force ``f_k`` (force on the body)
   as input: its first-order hold ramps through ``f_k`` with the slope of the
   last two forces, and the modal equations are propagated exactly;
2. the contact commits its input ``u_k`` (``doStep``), gets the new
   displacement ``u_{k+1} = (x, y)(t_{k+1})`` and returns the force for it
   at once (direct feedthrough): the exact response to the straight segment
   ``u_k -> u_{k+1}``, as in :func:`oscillator.time_integrate`.

With ``iterate=True`` each step is instead iterated to a fixed point with FMU
state rollback (``fmi2GetFMUstate`` / ``fmi2SetFMUstate``): the oscillator
(zero-order hold) is fed the mean ``(f_k + f_{k+1})/2`` of the force over
the step, ``f_{k+1}`` being the contact's answer to the oscillator's
previous try; both FMUs are rolled back until ``f_{k+1}`` changes by less
than ``iteration_tol`` (relative to the slip limit).  This is the implicit
trapezoidal coupling; both variants are second order in ``h``.

Started on a harmonic-balance point (``initial=hb``), the oscillator starts
on ``q(t) = Re(q_hat exp(i omega t))`` at ``t = 0`` and the contact with the
force :func:`oscillator.time_integrate` starts with at the same step ``h``
(the contact FMU's ``f0_x``, ``f0_y``; see :func:`cosimulate`), not relaxed:
a relaxed contact leaves an offset of the slip position that friction
removes only slowly (0.1 % per period at ``n = 20`` N, 1.5 Hz).

The run goes period by period until the response is periodic, with the
same criterion as :func:`oscillator.time_integrate` (Poincare residual and
its geometric extrapolation below ``tol``, :mod:`oscillator.timeint.periodicity`),
and returns a
:class:`CosimResult`: the fields of :class:`oscillator.TimeIntResult` plus
the step data.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np

from contact.validation import FrictionInputError
from contact.law import Contact2D, ContactState
from contact.law3d import Contact3D, ContactState3D

from ..model.contacts import ContactSpec
from ..model.system import ModalSystem
from ..timeint.periodicity import (fundamental_fields, periodicity_fields, poincare_update,
                                   scaled_change)
from ..timeint.contacts import contacts_initial_state
from ..timeint.single import TimeIntResult, initial_state
from .checks import check_system, contact3d_of, run_arguments, step_size
from .couplings import Coupling, Exchange
from .fmus import (FMU_BUILDS, FMUPair, FMUSlave, check_fmu_build, contact_parameters, default_fmu_paths,
                   fmu_build_of, fmu_builds_of, initialize_pair, oscillator_parameters)

__all__ = ["Cosim3DResult", "CosimResult", "cosimulate", "cosimulate3d", "initial_contact3d",
           "initial_contact_force", "initial_modal"]


@dataclass
class CosimResult(TimeIntResult):
    """Result of :func:`cosimulate`: :class:`oscillator.TimeIntResult` plus the step data.

    Additional attributes
    ---------------------
    step_size : float
        Communication step ``h`` [s].
    steps_per_period : int
    coupling : str
        ``"gauss-seidel"``, ``"jacobi"`` or ``"gauss-seidel-iterative"``.
    iterations : int
        Oscillator steps taken in total (``steps`` without iteration).
    max_iterations_used : int
        Largest number of sweeps of one step (1 without iteration).
    fmu_build : str
        ``"native"`` or ``"pythonfmu"``: the build of the FMUs that ran, ``"native"`` only if
        both are (:attr:`oscillator.cosim.FMUPair.fmu_build`, read from their model descriptions).
    fmu_builds : dict
        The build of each FMU, ``{"contact": ..., "oscillator": ...}`` (a pair given by paths may
        mix them).

    ``q`` are the modal displacements recovered from the contact motion
    (``q = Phi^-T (x, y)``), ``f`` the force on the ground (``-`` the contact
    FMU's outputs), ``slip`` the cumulative slip length ``W / (mu n)``;
    ``work_in`` and ``energy_damping`` use the trapezoidal rule on the
    contact point velocities.  ``state`` holds ``(x, y, v_x, v_y, f_x, f_y)``
    at the end (force on the ground).
    """

    step_size: float = 0.0
    steps_per_period: int = 0
    coupling: str = "gauss-seidel"
    iterations: int = 0
    max_iterations_used: int = 1
    fmu_build: str = "pythonfmu"
    fmu_builds: dict = field(default_factory=lambda: {"contact": "pythonfmu", "oscillator": "pythonfmu"})

    def to_dict(self) -> dict:
        d = super().to_dict()
        d.update(step_size=self.step_size, steps_per_period=self.steps_per_period,
                 coupling=self.coupling, iterations=self.iterations,
                 max_iterations_used=self.max_iterations_used, elapsed_s=self.elapsed,
                 fmu_build=self.fmu_build, fmu_builds=dict(self.fmu_builds))
        return d


def _is_rest(initial: Any) -> bool:
    return initial is None or (isinstance(initial, str) and initial == "rest")


def initial_modal(system: ModalSystem, initial: Any, omega: float):
    """``(q0, qd0)`` [m], [m/s] at ``t = 0`` from ``initial`` (see :func:`cosimulate`).

    ``None`` or ``"rest"``: zeros; complex modal amplitudes ``q_hat`` (N,) or
    an object with ``modal_amplitudes``: ``Re(q_hat)``, ``Re(i omega q_hat)``.
    """
    n = system.n_modes
    if _is_rest(initial):
        return np.zeros(n), np.zeros(n)
    if hasattr(initial, "modal_amplitudes"):
        initial = initial.modal_amplitudes
    qh = np.asarray(initial)
    if qh.shape != (n,) or not np.all(np.isfinite(qh)):
        raise FrictionInputError(
            f"`initial` must be None, 'rest', finite complex modal amplitudes of shape ({n},) or an "
            f"object with `modal_amplitudes`, got {initial!r:.80}")
    qh = qh.astype(complex)
    return qh.real.copy(), (1j * omega * qh).real.copy()


def initial_contact_force(system: ModalSystem, spec: ContactSpec, initial: Any, omega: float,
                          h: float) -> np.ndarray:
    """Force on the ground [N] at ``t = 0`` with which :func:`oscillator.time_integrate` starts.

    ``time_integrate`` (:func:`oscillator.timeint.initial_state`) puts the
    contact at ``t = -h`` at ``u(-h) = Phi^T Re(q_hat exp(-i omega h))`` with
    the force ``Re(F_hat exp(-i omega h))`` (``F_hat`` = ``initial.contact_force``)
    or, without one, ``k u(-h)``, scaled onto the slip disk if it is outside;
    its force at ``t = 0`` is the exact response of the contact to the
    straight segment ``u(-h) -> u(0)``.  Zero at rest.
    """
    if _is_rest(initial):
        return np.zeros(2)
    n = system.n_modes
    st = initial_state(system, spec, initial, omega, h)
    u0 = system.mode_shape.T @ st[:n]
    c = Contact2D(spec.k, spec.mu, spec.normal_load)
    prev = ContactState(st[2 * n + 2:2 * n + 4].copy(), st[2 * n:2 * n + 2].copy(), 0.0)
    return c.simulate_path(u0[None, :], prev).f[0].copy()


class _Periods:
    """The record of the current period and the periodicity test (one per run); ``d``
    directions at the contact (3: the 3D pair, the force scale ``slip_limit`` then ``n0``)."""

    def __init__(self, nper: int, max_periods: int, slip_limit: float, d: int = 2) -> None:
        self.d = d
        self.xs = np.empty((nper, 2 * d))  # x, y (z), v_x, v_y (v_z) at the nodes
        self.fs = np.empty((nper, d))      # force on the ground
        self.es = np.empty(nper)           # dissipated energy
        self.hist = np.zeros(max_periods)
        self.F = slip_limit
        self.fscale = slip_limit if slip_limit > 0.0 else 1.0
        self.p = 0
        self.res = self.est = math.inf
        self.periodic = False

    def record(self, motions: list, outputs: list) -> None:
        """The period's nodes: oscillator outputs ``[x, y, v_x, v_y]`` and contact outputs
        ``[f_x, f_y, dissipated_energy]`` (force on the body) at each node (3D: with z)."""
        d = self.d
        self.xs[:] = motions
        out = np.array(outputs)
        np.negative(out[:, :d], out=self.fs)
        self.es[:] = out[:, d]

    def residual(self, s0: np.ndarray, s1: np.ndarray) -> float:
        """Poincare residual: ``x, y`` over their largest value in the period, the velocities
        likewise, the force (if the contact can carry one) over the slip limit."""
        xs, n = self.xs, self.d
        dscale = max(np.max(np.abs(xs[:, :n])), 1e-300)
        vscale = max(np.max(np.abs(xs[:, n:])), 1e-300)
        d = scaled_change(s1, s0, 0, n, dscale, 0.0)
        d = scaled_change(s1, s0, n, 2 * n, vscale, d)
        if self.F > 0.0:
            d = scaled_change(s1, s0, 2 * n, 3 * n, self.fscale, d)
        return float(d)

    def close(self, s0: np.ndarray, s1: np.ndarray, min_periods: int, tol: float) -> bool:
        """End of a period: residual, extrapolation, test; ``True`` when periodic."""
        self.p += 1
        self.res = self.residual(s0, s1)
        _, est, periodic = poincare_update(self.hist, self.p, self.res, min_periods, tol)
        self.est = float(est)
        self.periodic = bool(periodic)
        return self.periodic


def _state(x: Exchange) -> np.ndarray:
    """``(x, y, v_x, v_y, f_x, f_y)``: the motion and the force on the ground (3D: with z)."""
    return np.array(list(x.motion) + [-x.fb[i] for i in range(x.d)])


def _run(x: Exchange, coupling: Coupling, rec: _Periods, nper: int, h: float, min_periods: int,
         tol: float, max_periods: int, progress) -> int:
    """Run period by period until periodic or ``max_periods``; return the steps taken.

    The outputs at the nodes are kept as the lists fmpy returns and copied
    into the period's record once per period (cheaper than per step).
    """
    motions = [None] * nper
    outputs = [None] * nper
    step_fn = coupling.step
    t = 0.0
    step = 0
    while rec.p < max_periods:
        s0 = _state(x)
        for j in range(nper):
            motions[j] = x.motion
            outputs[j] = x.fb
            step_fn(x, t, h)
            step += 1
            t = step * h
        rec.record(motions, outputs)
        done = rec.close(s0, _state(x), min_periods, tol)
        if progress is not None:
            progress(rec.p, rec.res)
        if done:
            break
    return step


def _result(system: ModalSystem, spec: ContactSpec, f0: float, nper: int, h: float,
            x: Exchange, rec: _Periods, tol: float, steps: int, elapsed: float,
            coupling: Coupling, pair) -> CosimResult:
    """Post-processing of the last period (:mod:`oscillator.timeint.periodicity`)."""
    omega = 2.0 * math.pi * f0
    xs, es, F = rec.xs, rec.es, rec.F
    es_end = x.fb[2]
    phiT_inv = np.linalg.inv(np.asarray(system.mode_shape, dtype=float).T)   # (x, y) -> q
    q = xs[:, :2] @ phiT_inv.T
    qd = xs[:, 2:] @ phiT_inv.T
    tt = np.arange(nper) * h
    # excitation work and modal damping energy over the last period (periodic trapezoid)
    ex = np.real(system.modal_force[None, :] * np.exp(1j * omega * tt)[:, None])
    c = 2.0 * system.damping_ratio * system.omega * system.mass
    slip = np.zeros(nper) if F == 0.0 else np.maximum(es - es[0], 0.0) / F
    slip = np.append(slip[1:], max(es_end - es[0], 0.0) / F if F > 0.0 else 0.0)
    return CosimResult(
        freq_hz=f0, normal_load=spec.label, **fundamental_fields(xs[:, 0], xs[:, 1], omega, h),
        energy_per_cycle=float(es_end - es[0]), work_in=float(h * np.sum(ex * qd)),
        energy_damping=float(h * np.sum(c[None, :] * qd * qd)),
        **periodicity_fields(rec.periodic, rec.p, rec.res, rec.est, tol, rec.hist),
        t=tt, q=q, x=xs[:, 0].copy(), y=xs[:, 1].copy(), f=rec.fs.copy(), slip=slip,
        state=_state(x), steps=steps, elapsed=elapsed, step_size=h, steps_per_period=nper,
        coupling=coupling.name, iterations=x.sweeps, max_iterations_used=x.max_used,
        fmu_build=pair.fmu_build, fmu_builds=dict(pair.fmu_builds))


def cosimulate(normal_load: Any, freq_hz: float, *, system: Optional[ModalSystem] = None,
               contact_fmu=None, oscillator_fmu=None, fmus: Union[str, FMUPair, None] = "pythonfmu",
               steps_per_period: int = 400, tol: float = 1e-6, min_periods: int = 3,
               max_periods: int = 5000, coupling: str = "gauss-seidel", iterate: bool = False,
               max_iterations: int = 50,
               iteration_tol: float = 1e-12, initial: Any = None, progress=None) -> CosimResult:
    """Co-simulate the oscillator and the contact FMUs at one frequency until periodic.

    Parameters
    ----------
    normal_load : float
        Normal load ``n`` [N] (``>= 0``; the fully stuck limit is not an FMU).
    freq_hz : float
        Excitation frequency [Hz] (``> 0``).
    system : ModalSystem, optional
        Two-mode structure and its default contact (``k``, ``mu``); default
        Table 1 (``ModalSystem.yang_menq()``).  Its data are set as FMU parameters.
    contact_fmu, oscillator_fmu : path, optional
        The FMUs (default :func:`oscillator.cosim.default_fmu_paths` of the
        build ``fmus``; a path given wins).
    fmus : {"pythonfmu", "native"} or FMUPair, optional
        Which build to run: ``"pythonfmu"`` (default, ``dist/``) or
        ``"native"`` (``dist/native/``, built by ``python build_fmu.py
        --native``: the same kernels without Python at run time, the same
        results to round-off); or already instantiated FMUs to reuse (reset
        before the run).  ``None`` is ``"pythonfmu"``.
    steps_per_period : int, optional
        Communication steps per excitation period (default 400), ``h = 1 / (f N)``.
    tol : float, optional
        Periodicity tolerance (relative, default 1e-6; see
        :func:`oscillator.time_integrate`).
    min_periods, max_periods : int, optional
    coupling : {"gauss-seidel", "jacobi"}, optional
        ``"gauss-seidel"`` (default, module docstring) or ``"jacobi"``: both
        FMUs step with the inputs of the previous communication point and
        exchange outputs after the step, as Open Simulation Platform's fixed
        step algorithm (libcosim) does; the oscillator then sees the force one
        step late, a first-order error (0.4-2 % in amplitude at 400 steps
        per period near the resonances of Table 1), kept to reproduce such
        masters exactly.  The schemes: :mod:`oscillator.cosim.couplings`.
    iterate : bool, optional
        Gauss-Seidel only: iterate each step to a fixed point with FMU state
        rollback (module docstring).
    max_iterations : int, optional
        Sweeps per step at most when iterating (default 50).
    iteration_tol : float, optional
        Fixed-point tolerance on the force, relative to ``mu n`` (default 1e-12).
    initial : None, complex array_like (N,), or object with ``modal_amplitudes``
        Start at rest (default: contact relaxed) or on
        ``q(t) = Re(q_hat exp(i omega t))`` at ``t = 0`` (the oscillator's
        ``q0``, ``qd0``) with the contact force that
        :func:`oscillator.time_integrate` starts with at the same step ``h``,
        set as the contact FMU's ``f0_x``, ``f0_y`` (minus: force on the
        body): time integration puts the contact at ``t = -h`` at
        ``u(-h) = Phi^T Re(q_hat exp(-i omega h))`` with the force on the
        ground ``Re(F_hat exp(-i omega h))`` for an object with
        ``contact_force`` ``F_hat`` (a harmonic-balance point), else
        ``k u(-h)`` (stuck around ``w = 0``), scaled onto the slip disk
        ``mu n`` if it lies outside; the start force is the contact's exact
        response to the segment ``u(-h) -> u(0)`` (:func:`initial_contact_force`).
    progress : callable, optional
        ``progress(period, residual)`` after each period.

    Returns
    -------
    CosimResult
        ``fmu_build`` says which build ran (``fmu_builds``: of each FMU).

    Raises
    ------
    FrictionInputError
        Before any FMU runs: a load or contact the contact FMU refuses
        (:func:`oscillator.cosim.fmus.check_contact_parameters`: ``mu n`` 0 or in
        [1e-300, 1e300] N, ...), a frequency whose step the oscillator FMU cannot take
        (``h = 1 / (freq_hz steps_per_period)`` so large that its exact step overflows, or not
        finite), sizes beyond the memory limit, or FMUs of the 3D pair.
    """
    own = not isinstance(fmus, FMUPair)
    if own and not (fmus is None or (isinstance(fmus, str) and fmus in FMU_BUILDS)):
        raise FrictionInputError(f"`fmus` must be one of {', '.join(map(repr, FMU_BUILDS))} or an "
                                 f"FMUPair, got {fmus!r}")
    system, spec = check_system(system, normal_load)          # also what the contact FMU takes
    f0, nper, min_p, max_p, max_it, tol, itol, scheme = run_arguments(
        freq_hz, steps_per_period, min_periods, max_periods, max_iterations, tol, iteration_tol, coupling,
        iterate)
    h = step_size(system, f0, nper, max_p, 2)
    omega = 2.0 * math.pi * f0
    q0, qd0 = initial_modal(system, initial, omega)
    f_start = initial_contact_force(system, spec, initial, omega, h)   # on the ground
    F = spec.slip_limit
    pair = FMUPair(contact_fmu, oscillator_fmu, fmus=check_fmu_build(fmus)) if own else fmus
    t_start = time.perf_counter()
    try:
        motion, fb = initialize_pair(pair, oscillator_parameters(system, f0, q0, qd0),
                                     contact_parameters(pair, spec, f_start), scheme.input_hold)
        x = Exchange(pair, motion, fb, max_it, itol * (F if F > 0.0 else 1.0))
        rec = _Periods(nper, max_p, F)
        steps = _run(x, scheme, rec, nper, h, min_p, tol, max_p, progress)
    finally:
        elapsed = time.perf_counter() - t_start
        if own:
            pair.close()
    return _result(system, spec, f0, nper, h, x, rec, tol, steps, elapsed, scheme, pair)


# ------------------------------------------------------------------ the 3D pair
@dataclass
class Cosim3DResult:
    """Result of :func:`cosimulate3d` (the last, periodic period).

    Attributes
    ----------
    freq_hz, n0 : float
        Excitation frequency [Hz] and the contact's preload [N].
    X, Y, Z : complex
        Fundamental harmonic of the contact motion [m], ``x ~ Re(X exp(i omega t))``.
    amp_x, amp_y, amp_z : float
        ``|X|``, ``|Y|``, ``|Z|`` [m].
    open_fraction : float
        Fraction of the period's nodes at which the contact is open (``n = 0``).
    max_normal_load, energy_per_cycle : float
        Largest normal load [N]; friction work over the period [J].
    t : ndarray (M,); x : ndarray (M, 3); f : ndarray (M, 3)
        Nodes [s], contact motion ``(x, y, z)`` [m] and the force on the ground
        ``(f_x, f_y, n)`` [N].
    cycles, periodicity_residual, residual_estimate, success, message
        As :class:`oscillator.TimeIntResult`.
    steps, step_size, steps_per_period, coupling, fmu_build, elapsed
        As :class:`CosimResult`.
    fmu_builds : dict
        The build of each FMU (``cosim --native``: ``{"contact": "native", "oscillator":
        "pythonfmu"}``, there being no native ModalOscillator3D).
    """

    freq_hz: float
    n0: float
    X: complex
    Y: complex
    Z: complex
    amp_x: float
    amp_y: float
    amp_z: float
    open_fraction: float
    max_normal_load: float
    energy_per_cycle: float
    t: np.ndarray
    x: np.ndarray
    f: np.ndarray
    cycles: int
    periodicity_residual: float
    residual_estimate: float
    success: bool
    message: str
    steps: int
    step_size: float
    steps_per_period: int
    coupling: str
    fmu_build: str
    elapsed: float
    fmu_builds: dict = field(default_factory=lambda: {"contact": "pythonfmu", "oscillator": "pythonfmu"})


class _Pair3D:
    """The 3D pair as :class:`Exchange` takes it (``oscillator``, ``contact``: FMUSlave)."""

    def __init__(self, contact_fmu, oscillator_fmu) -> None:
        self.oscillator = FMUSlave(Path(oscillator_fmu), "oscillator")
        try:
            self.contact = FMUSlave(Path(contact_fmu), "contact")
        except BaseException:
            self.oscillator.close(terminate=False)
            raise
        for slave, names, what, path, kind in (
                (self.contact, ("u_z", "f_z", "kn", "n0"), "FrictionContact3D", contact_fmu, "contact"),
                (self.oscillator, ("f_z", "z", "phi_1z"), "ModalOscillator3D", oscillator_fmu, "oscillator")):
            missing = [n for n in names if n not in slave.vr]
            if missing:
                self.close()
                raise FrictionInputError(
                    f"the contact is 3D (kn, n0): `{kind}_fmu` must be a {what} FMU, but {str(path)!r} has no "
                    f"variable {missing[0]!r} (the 3D pair is FrictionContact3D.fmu and ModalOscillator3D.fmu)")
        self.fmu_build = fmu_build_of(self.contact.md, self.oscillator.md)
        self.fmu_builds = fmu_builds_of(self.contact.md, self.oscillator.md)

    def close(self) -> None:
        self.contact.close()
        self.oscillator.close()


def initial_contact3d(system: ModalSystem, ct, initial: Any, omega: float, h: float) -> tuple:
    """``(q0, qd0, f0)`` at ``t = 0`` [m], [m/s], [N] from ``initial`` (see :func:`cosimulate3d`).

    At rest: zeros.  From an MHB point (``modal_harmonics``, ``force_harmonics``): its modal
    harmonics and their derivative at ``t = 0``, and the tangential force on the ground with which
    :func:`oscillator.time_integrate_contacts` starts at the same step ``h``: its state at ``t = -h``
    (:func:`oscillator.timeint.contacts.contacts_initial_state`: the MHB force there projected onto
    the slip disk ``mu n(u_z)``), carried by the exact ``Contact3D`` over ``u(-h) -> u(0)``.
    """
    n = system.n_modes
    if _is_rest(initial):
        return np.zeros(n), np.zeros(n), np.zeros(2)
    if not (hasattr(initial, "modal_harmonics") and hasattr(initial, "force_harmonics")):
        raise FrictionInputError(f"`initial` must be None, 'rest' or an MHB point (modal_harmonics, "
                                 f"force_harmonics), got {type(initial).__name__}")
    st = contacts_initial_state(system, [ct], initial, omega, h)
    qh = np.asarray(initial.modal_harmonics)
    qd0 = np.real(np.sum(1j * omega * np.arange(qh.shape[0])[:, None] * qh, axis=0))
    u0 = st[:n] @ np.asarray(ct.mode_shape, dtype=float)
    prev = ContactState3D(np.array([st[2 * n + 2], st[2 * n + 3], st[2 * n + 4]]), st[2 * n:2 * n + 2].copy(), 0.0)
    f = Contact3D(ct.k, ct.kn, ct.mu, ct.n0).simulate_path(u0[None, :], prev).f[0, :2]
    return st[:n].copy(), qd0, f.copy()


def _initialize3d(pair: _Pair3D, system: ModalSystem, ct, f0: float, input_hold: int, start: tuple):
    """Parameters of ``system`` and ``ct`` into the pair, initialized at ``start`` (``q0, qd0`` and
    the contact's tangential force on the ground, :func:`initial_contact3d`); ``(motion, force)``."""
    phi = np.asarray(ct.mode_shape, dtype=float)
    q0, qd0, f_start = start
    opar = {"q0_1": q0[0], "q0_2": q0[1], "qd0_1": qd0[0], "qd0_2": qd0[1], "m_1": system.mass[0], "m_2": system.mass[1], "f_1": system.freq_hz[0], "f_2": system.freq_hz[1],
            "zeta_1": system.damping_ratio[0], "zeta_2": system.damping_ratio[1],
            "Q_1": system.force_amplitude[0], "Q_2": system.force_amplitude[1],
            "alpha_1": system.force_phase_deg[0], "alpha_2": system.force_phase_deg[1], "frequency": f0,
            "f_static_z": ct.n0}           # the preload balanced at u = 0, as time_integrate_contacts
    opar.update({f"phi_{r + 1}{c}": phi[r, i] for r in range(2) for i, c in enumerate("xyz")})
    k = np.asarray(ct.k, dtype=float)
    cpar = {"kt_xx": k[0, 0], "kt_xy": k[0, 1], "kt_yy": k[1, 1], "kn": ct.kn, "mu": ct.mu, "n0": ct.n0,
            "f0_x": -f_start[0], "f0_y": -f_start[1]}        # f0: on the body
    osc, con = pair.oscillator, pair.contact
    of, cf = osc.fmu, con.fmu
    for fmu in (of, cf):
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    of.setReal(osc.refs(*opar), [float(v) for v in opar.values()])
    of.setInteger(osc.refs("input_hold"), [input_hold])
    cf.setReal(con.refs(*cpar), [float(v) for v in cpar.values()])
    of.exitInitializationMode()
    motion = of.getReal(osc.refs("x", "y", "z", "v_x", "v_y", "v_z"))
    cf.setReal(con.refs("u_x", "u_y", "u_z"), motion[:3])
    cf.exitInitializationMode()
    return motion, cf.getReal(con.refs("f_x", "f_y", "f_z", "dissipated_energy"))


def cosimulate3d(freq_hz: float, *, system: ModalSystem, contact_fmu=None, oscillator_fmu=None, contact: Any = None,
                 steps_per_period: int = 400, tol: float = 1e-6, min_periods: int = 3,
                 max_periods: int = 5000, coupling: str = "gauss-seidel", iterate: bool = False,
                 max_iterations: int = 50, iteration_tol: float = 1e-12, initial: Any = None,
                 progress=None) -> Cosim3DResult:
    """Co-simulate ``ModalOscillator3D.fmu`` and ``FrictionContact3D.fmu`` at one frequency until periodic.

    The two-mode ``system`` with one 3D contact (``kn``, ``n0``: e.g.
    ``oscillator.load_modal_model(oscillator.model.example_path("table1_3d.json"))``), from
    rest or an MHB point, with the coupling schemes of :func:`cosimulate` in three directions
    (:mod:`oscillator.cosim.couplings`); the periodicity test of
    :func:`cosimulate` with ``n0`` as the force scale.  The same model as
    :func:`oscillator.time_integrate_contacts` (which it is tested against).

    Parameters
    ----------
    freq_hz : float
        Excitation frequency [Hz] (> 0).
    system : ModalSystem
        Two modes; its contact (or ``contact``, as ``time_integrate_contacts``'s
        ``contacts``) must be one 3D contact.
    contact_fmu, oscillator_fmu : path, optional
        ``FrictionContact3D.fmu`` and ``ModalOscillator3D.fmu`` (the contact also native);
        default :func:`oscillator.cosim.default_fmu_paths` with ``three_d=True`` (built once
        into the user cache if nobody built them).
    steps_per_period, tol, min_periods, max_periods, coupling, iterate, max_iterations, iteration_tol, progress
        As :func:`cosimulate`.
    initial : None, "rest" or an MHB point
        Start at rest (default) or on the MHB point's motion at ``t = 0`` with the contact force
        :func:`oscillator.time_integrate_contacts` starts with (:func:`initial_contact3d`).

    Returns
    -------
    Cosim3DResult

    Raises
    ------
    FrictionInputError
        As :func:`cosimulate`, before any FMU runs: the contact's ``kt``, ``kn``, ``mu``, ``n0``
        outside FrictionContact3D's limits (``kn`` and ``mu n0`` in [1e-300, 1e300], ...), a
        frequency the oscillator cannot step, sizes beyond the memory limit.
    """
    ct = contact3d_of(system, contact)                        # also what FrictionContact3D takes
    f0, nper, min_p, max_p, max_it, tol, itol, scheme = run_arguments(
        freq_hz, steps_per_period, min_periods, max_periods, max_iterations, tol, iteration_tol, coupling,
        iterate)
    h = step_size(system, f0, nper, max_p, 3)
    scale = ct.n0 if ct.n0 > 0.0 else 1.0
    start = initial_contact3d(system, ct, initial, 2.0 * math.pi * f0, h)
    if contact_fmu is None or oscillator_fmu is None:
        dc, do = default_fmu_paths(three_d=True)
        contact_fmu = dc if contact_fmu is None else contact_fmu
        oscillator_fmu = do if oscillator_fmu is None else oscillator_fmu
    pair = _Pair3D(contact_fmu, oscillator_fmu)
    t_start = time.perf_counter()
    try:
        motion, fb = _initialize3d(pair, system, ct, f0, scheme.input_hold, start)
        x = Exchange(pair, motion, fb, max_it, itol * scale)
        rec = _Periods(nper, max_p, scale, d=3)
        steps = _run(x, scheme, rec, nper, h, min_p, tol, max_p, progress)
    finally:
        elapsed = time.perf_counter() - t_start
        pair.close()
    xs = rec.xs[:, :3].copy()
    ff = fundamental_fields(xs[:, 0], xs[:, 1], 2.0 * math.pi * f0, h)
    Z = fundamental_fields(xs[:, 2], xs[:, 2], 2.0 * math.pi * f0, h)["X"]
    n = rec.fs[:, 2]
    return Cosim3DResult(
        freq_hz=f0, n0=float(ct.n0), X=ff["X"], Y=ff["Y"], Z=Z, amp_x=ff["amp_x"], amp_y=ff["amp_y"],
        amp_z=abs(Z), open_fraction=float(np.mean(n == 0.0)), max_normal_load=float(n.max()),
        energy_per_cycle=float(x.fb[3] - rec.es[0]), t=np.arange(nper) * h, x=xs, f=rec.fs.copy(),
        cycles=rec.p, periodicity_residual=rec.res, residual_estimate=rec.est, success=rec.periodic,
        message=periodicity_fields(rec.periodic, rec.p, rec.res, rec.est, tol, rec.hist)["message"],
        steps=steps, step_size=h, steps_per_period=nper, coupling=scheme.name, fmu_build=pair.fmu_build,
        elapsed=elapsed, fmu_builds=dict(pair.fmu_builds))
