"""Co-simulation of the modal oscillator and the friction contact FMUs (fmpy master).

A fixed-step master over :class:`fmpy.fmi2.FMU2Slave` that couples
``ModalOscillator2DOF.fmu`` (no direct feedthrough) and
``FrictionContact2D.fmu`` (direct feedthrough), both built by
``build_fmu.py`` (:mod:`oscillator.cosim.fmus`), or, for a 3D contact (``kn``, ``n0``), the 3D
pair ``ModalOscillator3D.fmu`` and ``FrictionContact3D.fmu`` in three directions: one driver,
:func:`cosimulate` (:func:`cosimulate3d` is its documented alias for the 3D pair), one result,
:class:`CosimResult` (the 3D fields ``z``, ``Z``, ``amp_z``, ``n0``, ``open_fraction``,
``max_normal_load`` are ``None`` in 2D).  Each communication step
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
(the contact FMU's ``f0_x``, ``f0_y``; see :func:`cosimulate`; 3D: from a multi-harmonic
balance point, :func:`initial_contact3d`), not relaxed:
a relaxed contact leaves an offset of the slip position that friction
removes only slowly (0.1 % per period at ``n = 20`` N, 1.5 Hz).

The run goes period by period until the response is periodic, with the
same criterion as :func:`oscillator.time_integrate` (Poincare residual and
its geometric extrapolation below ``tol``, :mod:`oscillator.timeint.periodicity`; the force
scale is the slip limit ``mu n``, 3D the preload ``n0``), and returns a
:class:`CosimResult`: the fields of :class:`oscillator.TimeIntResult` plus
the step data.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Optional, Union

import numpy as np

from contact.validation import FrictionInputError
from contact.law import Contact2D, ContactState
from contact.law3d import Contact3D, ContactState3D

from ..model.contacts import ContactSpec
from ..model.system import ModalSystem
from ..timeint.contacts import contacts_initial_state
from ..timeint.periodicity import (fundamental_fields, periodicity_fields, poincare_update,
                                   scaled_change)
from ..timeint.single import TimeIntResult, initial_state
from .checks import CosimModel, RunSettings, contact3d_of, cosim_model, run_arguments, step_size
from .couplings import Exchange
from .fmus import FMU_BUILDS, FMUPair, check_fmu_build, initialize_pair

__all__ = ["Cosim3DResult", "CosimResult", "cosimulate", "cosimulate3d", "initial_contact3d",
           "initial_contact_force", "initial_modal"]


@dataclass
class CosimResult(TimeIntResult):
    """Result of :func:`cosimulate` (2D or 3D pair): :class:`oscillator.TimeIntResult` plus the step data.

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
        mix them; the 3D pair with ``fmus="native"`` from a native folder without a
        ModalOscillator3D, built before it existed: ``{"contact": "native", "oscillator": "pythonfmu"}``).
    z : ndarray (M,) or None
        3D: the normal motion ``u_z`` [m] (``> 0`` presses); ``None`` in 2D.
    Z : complex or None; amp_z : float or None
        3D: fundamental harmonic of ``z`` [m] and ``|Z|``.
    n0 : float or None
        3D: the contact's preload [N] (also ``normal_load``).
    open_fraction : float or None
        3D: fraction of the period's nodes at which the contact is open (``n = 0``).
    max_normal_load : float or None
        3D: largest normal load over the period [N].

    ``q`` are the modal displacements recovered from the contact motion
    (``q = Phi^-T (x, y)``; 3D: the least-squares ``q`` of ``Phi^T q = (x, y, z)``), ``f`` the
    force on the ground (``-`` the contact FMU's outputs; 3D: ``(f_x, f_y, n)``, shape (M, 3)),
    ``slip`` the cumulative slip length ``W / (mu n)`` (3D: ``W / (mu n0)``, the friction work in
    units of the preload's slip limit); ``work_in`` and ``energy_damping`` use the trapezoidal rule
    on the modal velocities.  ``state`` holds ``(x, y, v_x, v_y, f_x, f_y)`` at the end (force on
    the ground; 3D: ``(x, y, z, v_x, v_y, v_z, f_x, f_y, n)``).
    """

    step_size: float = 0.0
    steps_per_period: int = 0
    coupling: str = "gauss-seidel"
    iterations: int = 0
    max_iterations_used: int = 1
    fmu_build: str = "pythonfmu"
    fmu_builds: dict = field(default_factory=lambda: {"contact": "pythonfmu", "oscillator": "pythonfmu"})
    z: Optional[np.ndarray] = field(default=None, repr=False)
    Z: Optional[complex] = None
    amp_z: Optional[float] = None
    n0: Optional[float] = None
    open_fraction: Optional[float] = None
    max_normal_load: Optional[float] = None

    def to_dict(self) -> dict:
        """JSON-ready summary (no trajectory); 3D also ``contact = "3d"``, ``n0``, ``amp_z``,
        ``open_fraction``, ``max_normal_load``."""
        d = super().to_dict()
        d.update(step_size=self.step_size, steps_per_period=self.steps_per_period,
                 coupling=self.coupling, iterations=self.iterations,
                 max_iterations_used=self.max_iterations_used, elapsed_s=self.elapsed,
                 fmu_build=self.fmu_build, fmu_builds=dict(self.fmu_builds))
        if self.z is not None:
            d.update(contact="3d", n0=self.n0, amp_z=self.amp_z, open_fraction=self.open_fraction,
                     max_normal_load=self.max_normal_load)
        return d


#: The former name of the 3D result, now :class:`CosimResult` (``z`` fields set).
Cosim3DResult = CosimResult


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


def _run(x: Exchange, run: RunSettings, rec: _Periods, h: float, progress) -> int:
    """Run period by period until periodic or ``max_periods``; return the steps taken.

    The outputs at the nodes are kept as the lists fmpy returns and copied
    into the period's record once per period (cheaper than per step).
    """
    nper, min_periods, tol, max_periods = run.steps_per_period, run.min_periods, run.tol, run.max_periods
    motions = [None] * nper
    outputs = [None] * nper
    step_fn = run.coupling.step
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


def _modal_inverse(mode_shape: np.ndarray) -> np.ndarray:
    """``Phi^-T`` (2, d): the modal displacements of the contact motion, ``q = Phi^-T u`` (3D: the
    least-squares inverse of ``u = Phi^T q``, exact for the oscillator's own motion)."""
    return np.linalg.inv(mode_shape.T) if mode_shape.shape[1] == 2 else np.linalg.pinv(mode_shape.T)


def _three_d_fields(rec: _Periods, omega: float, h: float) -> dict:
    """The 3D fields of :class:`CosimResult`: ``z``, its fundamental ``Z``, the contact's opening."""
    z = rec.xs[:, 2].copy()
    Z = fundamental_fields(z, z, omega, h)["X"]
    n = rec.fs[:, 2]
    return dict(z=z, Z=Z, amp_z=abs(Z), open_fraction=float(np.mean(n == 0.0)), max_normal_load=float(n.max()))


def _result(model: CosimModel, run: RunSettings, h: float, x: Exchange, rec: _Periods, steps: int,
            elapsed: float, pair: FMUPair) -> CosimResult:
    """Post-processing of the last period (:mod:`oscillator.timeint.periodicity`)."""
    system, d, f0, nper = model.system, model.d, run.freq_hz, run.steps_per_period
    omega = 2.0 * math.pi * f0
    xs, es, F = rec.xs, rec.es, model.slip_limit
    es_end = x.fb[d]
    phiT_inv = _modal_inverse(model.mode_shape)   # (x, y) -> q
    q = xs[:, :d] @ phiT_inv.T
    qd = xs[:, d:] @ phiT_inv.T
    tt = np.arange(nper) * h
    # excitation work and modal damping energy over the last period (periodic trapezoid)
    ex = np.real(system.modal_force[None, :] * np.exp(1j * omega * tt)[:, None])
    c = 2.0 * system.damping_ratio * system.omega * system.mass
    slip = np.zeros(nper) if F == 0.0 else np.maximum(es - es[0], 0.0) / F
    slip = np.append(slip[1:], max(es_end - es[0], 0.0) / F if F > 0.0 else 0.0)
    extra = _three_d_fields(rec, omega, h) if d == 3 else {}
    return CosimResult(
        freq_hz=f0, normal_load=model.label, **fundamental_fields(xs[:, 0], xs[:, 1], omega, h),
        energy_per_cycle=float(es_end - es[0]), work_in=float(h * np.sum(ex * qd)),
        energy_damping=float(h * np.sum(c[None, :] * qd * qd)),
        **periodicity_fields(rec.periodic, rec.p, rec.res, rec.est, run.tol, rec.hist),
        t=tt, q=q, x=xs[:, 0].copy(), y=xs[:, 1].copy(), f=rec.fs.copy(), slip=slip,
        state=_state(x), steps=steps, elapsed=elapsed, step_size=h, steps_per_period=nper,
        coupling=run.coupling.name, iterations=x.sweeps, max_iterations_used=x.max_used,
        fmu_build=pair.fmu_build, fmu_builds=dict(pair.fmu_builds),
        n0=float(model.load) if d == 3 else None, **extra)


def _start(model: CosimModel, initial: Any, omega: float, h: float) -> tuple:
    """``(q0, qd0, f_start)`` at ``t = 0``: :func:`initial_modal` and :func:`initial_contact_force`
    (2D), :func:`initial_contact3d` (3D)."""
    if model.d == 3:
        return initial_contact3d(model.system, model.contact, initial, omega, h)
    q0, qd0 = initial_modal(model.system, initial, omega)
    return q0, qd0, initial_contact_force(model.system, model.contact, initial, omega, h)


def _pair_of(fmus: Any, d: int, contact_fmu, oscillator_fmu) -> tuple:
    """``(pair, own)``: the ``fmus`` pair given (checked against the contact's dimension ``d``), or
    one opened now from the paths or the build ``fmus`` (``own``: to be closed after the run)."""
    if isinstance(fmus, FMUPair):
        if fmus.d != d:
            raise FrictionInputError(f"`fmus` is the {fmus.d}D pair, but the contact is {d}D")
        return fmus, False
    return FMUPair(contact_fmu, oscillator_fmu, fmus=check_fmu_build(fmus), three_d=d == 3), True


def cosimulate(normal_load: Any, freq_hz: float, *, system: Optional[ModalSystem] = None,
               contact_fmu=None, oscillator_fmu=None, fmus: Union[str, FMUPair, None] = "pythonfmu",
               steps_per_period: int = 400, tol: float = 1e-6, min_periods: int = 3,
               max_periods: int = 5000, coupling: str = "gauss-seidel", iterate: bool = False,
               max_iterations: int = 50,
               iteration_tol: float = 1e-12, initial: Any = None, progress=None) -> CosimResult:
    """Co-simulate the oscillator and the contact FMUs at one frequency until periodic.

    Parameters
    ----------
    normal_load : float, ModalContact, list of one ModalContact, or None
        Normal load ``n`` [N] (``>= 0``; the fully stuck limit is not an FMU) of the system's own
        2D contact (``k``, ``mu``), which runs the 2D pair; or one 3D contact (``kn``, ``n0``; as
        :func:`oscillator.time_integrate_contacts`'s ``contacts``; ``None``: the system's, if it
        is 3D), which runs the 3D pair ``FrictionContact3D.fmu``, ``ModalOscillator3D.fmu``.
    freq_hz : float
        Excitation frequency [Hz] (``> 0``).
    system : ModalSystem, optional
        Two-mode structure and its default contact (``k``, ``mu``); default
        Table 1 (``ModalSystem.yang_menq()``).  Its data are set as FMU parameters
        (:data:`oscillator.cosim.fmus.PARAMETERS`).
    contact_fmu, oscillator_fmu : path, optional
        The FMUs (default :func:`oscillator.cosim.default_fmu_paths` of the
        build ``fmus`` and the contact's dimension; a path given wins).
    fmus : {"pythonfmu", "native"} or FMUPair, optional
        Which build to run: ``"pythonfmu"`` (default, ``dist/``) or
        ``"native"`` (``dist/native/``, built by ``python build_fmu.py
        --native``: the same kernels without Python at run time, the same
        results to round-off; 3D: the native pair, or the native contact with the pythonfmu
        ModalOscillator3D from a native folder built before the native one existed); or already instantiated FMUs to
        reuse (reset before the run; the pair of the contact's dimension).  ``None`` is
        ``"pythonfmu"``.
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
        3D: ``None``, ``"rest"`` or a multi-harmonic balance point, started on its motion at
        ``t = 0`` with the force :func:`oscillator.time_integrate_contacts` starts with
        (:func:`initial_contact3d`).
    progress : callable, optional
        ``progress(period, residual)`` after each period.

    Returns
    -------
    CosimResult
        ``fmu_build`` says which build ran (``fmu_builds``: of each FMU); 3D: with ``z``, ``Z``,
        ``amp_z``, ``n0``, ``open_fraction``, ``max_normal_load``.

    Raises
    ------
    FrictionInputError
        Before any FMU runs: a load or contact the contact FMU refuses
        (:func:`oscillator.cosim.fmus.check_contact_parameters`: ``mu n`` 0 or in
        [1e-300, 1e300] N, ...; 3D: ``kt``, ``kn``, ``mu``, ``n0`` outside FrictionContact3D's
        limits), a frequency whose step the oscillator FMU cannot take
        (``h = 1 / (freq_hz steps_per_period)`` so large that its exact step overflows, or not
        finite), sizes beyond the memory limit, or FMUs that are not the pair of the contact's
        dimension.
    """
    if not (isinstance(fmus, FMUPair) or fmus is None or (isinstance(fmus, str) and fmus in FMU_BUILDS)):
        raise FrictionInputError(f"`fmus` must be one of {', '.join(map(repr, FMU_BUILDS))} or an "
                                 f"FMUPair, got {fmus!r}")
    model = cosim_model(system, normal_load)          # also what the contact FMU takes
    run = run_arguments(freq_hz, steps_per_period, min_periods, max_periods, max_iterations, tol, iteration_tol,
                        coupling, iterate)
    h = step_size(model.system, run.freq_hz, run.steps_per_period, run.max_periods, model.d)
    model = model.started(run.freq_hz, _start(model, initial, 2.0 * math.pi * run.freq_hz, h))
    scale = model.force_scale
    pair, own = _pair_of(fmus, model.d, contact_fmu, oscillator_fmu)
    t_start = time.perf_counter()
    try:
        motion, fb = initialize_pair(pair, model, run.coupling.input_hold)
        x = Exchange(pair, motion, fb, run.max_iterations, run.iteration_tol * (scale if scale > 0.0 else 1.0))
        rec = _Periods(run.steps_per_period, run.max_periods, scale, d=model.d)
        steps = _run(x, run, rec, h, progress)
    finally:
        elapsed = time.perf_counter() - t_start
        if own:
            pair.close()
    return _result(model, run, h, x, rec, steps, elapsed, pair)


def cosimulate3d(freq_hz: float, *, system: ModalSystem, contact: Any = None, **kwargs) -> CosimResult:
    """:func:`cosimulate` of the 3D pair: ``cosimulate(contact, freq_hz, system=system, **kwargs)``
    with ``contact`` required to be one 3D contact.

    The two-mode ``system`` with one 3D contact (``kn``, ``n0``: e.g.
    ``oscillator.load_modal_model(oscillator.model.example_path("table1_3d.json"))``; ``contact``:
    as ``time_integrate_contacts``'s ``contacts``, default the system's), run by
    ``ModalOscillator3D.fmu`` and ``FrictionContact3D.fmu`` (:func:`cosimulate`'s other arguments:
    ``contact_fmu``, ``oscillator_fmu``, ``fmus``, ``steps_per_period``, ``tol``,
    ``min_periods``, ``max_periods``, ``coupling``, ``iterate``, ``max_iterations``,
    ``iteration_tol``, ``initial`` (None, "rest" or an MHB point), ``progress``).  The same model as
    :func:`oscillator.time_integrate_contacts` (which it is tested against).

    Raises
    ------
    FrictionInputError
        ``contact`` not one 3D contact, and as :func:`cosimulate`.
    """
    ct = contact3d_of(system, contact)
    return cosimulate([ct], freq_hz, system=system, **kwargs)


def initial_contact3d(system: ModalSystem, ct, initial: Any, omega: float, h: float) -> tuple:
    """``(q0, qd0, f0)`` at ``t = 0`` [m], [m/s], [N] from ``initial`` (see :func:`cosimulate`, 3D).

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


