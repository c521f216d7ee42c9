"""Direct time integration of a modal structure with one 2D friction contact.

The arbiter of the harmonic-balance results (Section 5.3 of the paper): the
modal equations (:class:`oscillator.ModalSystem`) are integrated by the
central-difference scheme

.. math::

    m_r \\left(\\frac{q^{n+1} - 2 q^n + q^{n-1}}{h^2}
    + 2 \\zeta_r \\omega_r \\frac{q^{n+1} - q^{n-1}}{2 h}
    + \\omega_r^2 q^n\\right)
    = Q_r \\cos(\\omega t_n + \\alpha_r) - \\boldsymbol\\phi_r^T \\mathbf f^n,

second order in the step ``h``, explicit (the contact force depends on the
displacement history only).  The contact force ``f^n`` is the *exact* response
of the contact element (``contact._law_kernels.segment_iso``) to the displacement
moving on a straight line from ``u^{n-1}`` to ``u^n``: no extra error beyond
the piecewise-linear interpolation of ``u`` in time, which is second order.

The step is ``h = T / steps_per_period`` with ``T = 1 / f`` the excitation
period, and the run stops when the response is periodic: the Poincare residual
(change of the nodal state over one period) and its geometric extrapolation
(the estimated distance to the periodic state) are below ``tol``
(:mod:`oscillator.timeint.periodicity`).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from contact.validation import FrictionInputError, check_int, check_scalar, memory_limit_error

from ..model.contacts import ContactSpec, resolve_contact, stiffness_eig
from ..model.records import record
from ..model.system import ModalSystem
from ._kernels import ContactLaw, Run, Scheme, timeint_run
from .periodicity import PeriodicResponse, fundamental_fields, periodicity_fields

__all__ = ["MAX_TIMEINT_BYTES", "TimeIntResult", "check_timeint_memory", "initial_state", "min_steps_text",
           "stable_scheme", "time_integrate", "timeint_coefficients"]


@record
class TimeIntResult(PeriodicResponse):
    """Steady periodic response from direct time integration.

    The fields of :class:`~oscillator.timeint.periodicity.PeriodicResponse`
    (``freq_hz``, the fundamental ``X, Y, amp_x, amp_y``, ``amp_x_p2p,
    amp_y_p2p``, the periodicity ``cycles, periodicity_residual,
    residual_estimate, success, message, residual_history``, the last period
    ``t, q`` and ``f`` (shape (M, 2)), ``state``, ``elapsed``), plus:

    Attributes
    ----------
    normal_load : float or "stuck"
        Normal load [N].
    a, b, aspect_ratio : float
        Semi-axes [m] of the fundamental's ellipse of relative motion and ``b/a``.
    energy_per_cycle : float
        Energy dissipated by friction over the last period [J].
    work_in, energy_damping : float
        Work of the excitation and energy dissipated by modal damping over the
        last period [J]; in a periodic state
        ``work_in = energy_damping + energy_per_cycle`` up to ``O(h^2)``.
    x, y : ndarray, shape (M,)
        Contact displacement [m].
    slip : ndarray, shape (M,)
        Cumulative slip length within the last period [m].
    steps : int
        Number of time steps taken.
    """

    normal_load: Any
    a: float
    b: float
    aspect_ratio: float
    energy_per_cycle: float
    work_in: float
    energy_damping: float
    x: np.ndarray
    y: np.ndarray
    slip: np.ndarray
    steps: int = 0

    def to_dict(self) -> dict:
        """JSON-ready summary (no trajectory)."""
        return {
            "freq_hz": self.freq_hz,
            "normal_load": self.normal_load,
            "amp_x": self.amp_x,
            "amp_y": self.amp_y,
            "amp_x_p2p": self.amp_x_p2p,
            "amp_y_p2p": self.amp_y_p2p,
            "phase_x_deg": math.degrees(math.atan2(self.X.imag, self.X.real)),
            "phase_y_deg": math.degrees(math.atan2(self.Y.imag, self.Y.real)),
            "a": self.a,
            "b": self.b,
            "aspect_ratio": self.aspect_ratio,
            "energy_per_cycle": self.energy_per_cycle,
            "work_in": self.work_in,
            "energy_damping": self.energy_damping,
            "cycles": self.cycles,
            "steps": self.steps,
            "periodicity_residual": self.periodicity_residual,
            "residual_estimate": self.residual_estimate,
            "success": self.success,
            "message": self.message,
        }


#: Memory [bytes] a time integration may ask for: the last period's trajectory, the Poincare
#: residual history and the post-processing of the last period (see :func:`check_timeint_memory`).
MAX_TIMEINT_BYTES = 2 ** 30


def check_timeint_memory(steps_per_period: int, max_periods: int, floats_per_step: int,
                         limit: int = MAX_TIMEINT_BYTES) -> int:
    """Bound the memory a time integration asks for, before anything is allocated.

    The run keeps the last period (``floats_per_step`` 8-byte numbers per
    step, including the post-processing of that period) and one residual
    per period (``max_periods``), so it needs about
    ``8 (steps_per_period floats_per_step + max_periods)`` bytes.

    Parameters
    ----------
    steps_per_period, max_periods : int
        As :func:`time_integrate` (validated integers).
    floats_per_step : int
        Numbers stored per step of the last period.
    limit : int
        Largest memory allowed [bytes] (default :data:`MAX_TIMEINT_BYTES`, 1 GiB).

    Returns
    -------
    int
        The memory needed [bytes].

    Raises
    ------
    FrictionInputError
        Naming ``steps_per_period`` or ``max_periods`` (whichever asks for
        more), its largest allowed value and the memory the call would need:
        "`steps_per_period` must be <= 8947848 (memory limit 1 GiB: 15 numbers
        per step are kept for the last period), got 1000000000, which would
        need 120 GB".
    """
    per_step = 8 * int(floats_per_step)
    need = per_step * int(steps_per_period) + 8 * int(max_periods)
    if need <= limit:
        return need
    if per_step * steps_per_period >= 8 * max_periods:
        raise memory_limit_error("steps_per_period", steps_per_period, max((limit - 8 * max_periods) // per_step, 0),
                                 limit, f"{floats_per_step} numbers per step are kept for the last period", need)
    raise memory_limit_error("max_periods", max_periods, max((limit - per_step * steps_per_period) // 8, 0), limit,
                             "one residual per period is kept", need)


def min_steps_text(wmax: float, freq_hz: float) -> str:
    """The least ``steps_per_period`` of a stable step as message text.

    ``omega_max h <= 1`` with ``h = 1 / (freq_hz steps_per_period)`` needs
    ``steps_per_period >= omega_max / freq_hz`` (``wmax`` [rad/s], ``freq_hz``
    [Hz]); written ``1.49e+308`` rather than with 309 digits for a very slow
    excitation.
    """
    need = wmax / freq_hz
    return str(math.ceil(need)) if need < 1e15 else f"{need:.3g}"


def stable_scheme(system: ModalSystem, f0: float, nper: int, wmax: float) -> tuple:
    """The central-difference scheme of a run and its step: ``(Scheme, h)``.

    ``f0`` [Hz] and ``nper`` steps per period (validated); ``wmax`` [rad/s]
    the largest circular frequency of the linearised system (every contact
    stuck).  The step must be stable and accurate, ``omega_max h <= 1``
    (checked before the coefficients overflow), else
    :class:`~contact.validation.FrictionInputError` naming the least
    ``steps_per_period`` (:func:`min_steps_text`).  The scheme holds
    :func:`timeint_coefficients` and the modal force's real and imaginary parts.
    """
    if wmax * (1.0 / (f0 * nper)) > 1.0:
        raise FrictionInputError(
            f"`steps_per_period` must be >= {min_steps_text(wmax, f0)} for a stable and "
            f"accurate step at {f0!r} Hz (omega_max * h <= 1), got {nper}")
    A, B, C, ch, h = timeint_coefficients(system, f0, nper)
    Q = system.modal_force
    return Scheme(A, B, C, ch, np.ascontiguousarray(Q.real), np.ascontiguousarray(Q.imag)), h


def timeint_coefficients(system: ModalSystem, freq_hz: float, steps_per_period: int):
    """Recursion coefficients ``(A, B, C, c/h, h)`` of the central-difference scheme.

    ``q[n+1] = A q[n] - B q[n-1] + C g[n]`` per mode (module docstring) with
    ``A = (2 - w_r^2 h^2) / d``, ``B = (1 - z_r w_r h) / d``,
    ``C = h^2 / (m_r d)``, ``d = 1 + z_r w_r h``; ``c/h = 2 z_r w_r m_r / h``
    (modal damping over the step, for the energy balance) and the step
    ``h = 1 / (freq_hz steps_per_period)`` [s].  Arrays of shape ``(N,)``.
    """
    h = 1.0 / (freq_hz * steps_per_period)
    wr = system.omega
    z = system.damping_ratio
    m = system.mass
    d = 1.0 + z * wr * h
    A = (2.0 - (wr * h) ** 2) / d
    B = (1.0 - z * wr * h) / d
    C = h * h / (m * d)
    ch = 2.0 * z * wr * m / h
    return A, B, C, ch, h


def time_integrate(system: ModalSystem, contact: Any, freq_hz: float, *,
                   steps_per_period: int = 1024, tol: float = 1e-9,
                   min_periods: int = 3, max_periods: int = 20000,
                   initial: Any = None) -> TimeIntResult:
    """Integrate until periodic; steady amplitude, trajectory, dissipated energy.

    Parameters
    ----------
    system : ModalSystem
    contact : Contact2D, ContactSpec, float or "stuck"
        The contact (a number is the normal load [N] with the system's default
        ``k`` and ``mu``).  An anisotropic ``k`` uses the contact library's
        return mapping (first order in the slip increment).
    freq_hz : float
        Excitation frequency [Hz], ``> 0``.
    steps_per_period : int, optional
        Steps per excitation period (default 1024; the amplitude error is
        ``O(steps_per_period^-2)``, about 1e-5 relative at 1024 for Table 1).
    tol : float, optional
        Periodicity tolerance (relative; default 1e-9).
    min_periods, max_periods : int, optional
        Bounds on the number of periods integrated.
    initial : None, TimeIntResult, array_like or object, optional
        Initial state.  ``None``: at rest, contact unloaded.  A
        :class:`TimeIntResult` (or its ``state``): continue from it (same
        system and step).  Complex modal amplitudes ``(N,)`` (or an object with
        attribute ``modal_amplitudes``, e.g. a harmonic-balance point):
        ``q(t) = Re(q_hat exp(i omega t))`` at ``t = 0, -h``, contact force
        ``k u(-h)`` at ``t = -h`` clipped to the slip disk (or the object's
        ``contact_force`` at ``t = -h`` clipped, if it has one); see
        :func:`initial_state`.

    Returns
    -------
    TimeIntResult
    """
    if not isinstance(system, ModalSystem):
        raise FrictionInputError(f"`system` must be a ModalSystem, got {type(system).__name__}")
    spec: ContactSpec = resolve_contact(system, contact)
    f0 = check_scalar("freq_hz", freq_hz, minimum=0.0, strict=True)
    nper = check_int("steps_per_period", steps_per_period, 8)
    min_p = check_int("min_periods", min_periods, 2)
    max_p = check_int("max_periods", max_periods, min_p)
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    # kept per step of the last period: q (N), f and slip (3); x, y, t, f, slip of the result (6);
    # the fundamental's phase factors and their temporaries (6)
    check_timeint_memory(nper, max_p, system.n_modes + 15)
    omega = 2.0 * math.pi * f0
    wmax = float(np.max(system.natural_frequencies(stuck=True))) * 2.0 * math.pi
    scheme, h = stable_scheme(system, f0, nper, wmax)
    n = system.n_modes
    phx = np.ascontiguousarray(system.mode_shape[:, 0])
    phy = np.ascontiguousarray(system.mode_shape[:, 1])
    kxx, kxy, kyy, ec, es, k1, k2 = stiffness_eig(spec.k)
    law = ContactLaw(phx, phy, bool(spec.isotropic), float(spec.k[0, 0]), kxx, kxy, kyy, ec, es,
                     k1, k2, float(spec.slip_limit))
    run = Run(nper, h, omega, math.cos(omega * h), math.sin(omega * h), min_p, max_p, tol)
    state = initial_state(system, spec, initial, omega, h)
    traj_q = np.empty((nper, n))
    traj_f = np.empty((nper, 3))
    stats = np.zeros(8)
    hist = np.zeros(max_p)
    t0 = time.perf_counter()
    timeint_run(scheme, law, run, state, traj_q, traj_f, stats, hist)
    elapsed = time.perf_counter() - t0
    periods = int(stats[0])
    x = traj_q @ phx
    y = traj_q @ phy
    return TimeIntResult(
        freq_hz=f0, normal_load=spec.label, **fundamental_fields(x, y, omega, h),
        energy_per_cycle=float(stats[3]), work_in=float(stats[5]), energy_damping=float(stats[6]),
        **periodicity_fields(bool(stats[4] > 0.5), periods, stats[1], stats[7], tol, hist),
        t=np.arange(nper) * h, q=traj_q, x=x, y=y, f=traj_f[:, :2].copy(),
        slip=traj_f[:, 2].copy(), state=state, steps=periods * nper, elapsed=elapsed)


def initial_state(system: ModalSystem, spec: ContactSpec, initial: Any, omega: float,
                  h: float) -> np.ndarray:
    """The integrator state :func:`time_integrate` starts from (see its ``initial``).

    Parameters
    ----------
    system : ModalSystem
    spec : ContactSpec
        The contact (its ``k`` and slip limit).
    initial : None, "rest", TimeIntResult, array_like or object
        As :func:`time_integrate`.
    omega, h : float
        The run's excitation frequency [rad/s] and step [s]
        (:func:`stable_scheme`).

    Returns
    -------
    ndarray, shape (2N + 4,)
        ``[q(0) (N), q(-h) (N), fx, fy, ux, uy]``: the modal displacements at
        ``t = 0`` and ``t = -h`` [m], the contact force on the ground [N] and
        the contact displacement [m] at ``t = -h``.  From modal amplitudes
        ``q_hat``: ``q(t) = Re(q_hat exp(i omega t))``, the force
        ``Re(F_hat exp(-i omega h))`` (``F_hat = initial.contact_force``) or
        ``k u(-h)``, scaled onto the slip disk ``|f| <= mu n`` if outside.
    """
    n = system.n_modes
    state = np.zeros(2 * n + 4)
    if initial is None or (isinstance(initial, str) and initial == "rest"):
        return state
    if isinstance(initial, TimeIntResult):
        initial = initial.state
    force = None
    if hasattr(initial, "modal_amplitudes"):
        force = getattr(initial, "contact_force", None)
        initial = initial.modal_amplitudes
    arr = np.asarray(initial)
    if arr.shape == (2 * n + 4,) and not np.iscomplexobj(arr):
        st = np.array(arr, dtype=float)
        if not np.all(np.isfinite(st)):
            raise FrictionInputError("`initial` state must be finite")
        return st
    if arr.shape != (n,):
        raise FrictionInputError(
            f"`initial` must be None, a TimeIntResult, a state of shape ({2 * n + 4},) or complex "
            f"modal amplitudes of shape ({n},), got shape {arr.shape}")
    qh = arr.astype(complex)
    if not np.all(np.isfinite(qh)):
        raise FrictionInputError("`initial` modal amplitudes must be finite")
    q0 = qh.real
    qm = (qh * np.exp(-1j * omega * h)).real
    state[:n] = q0
    state[n:2 * n] = qm
    um = system.mode_shape.T @ qm
    if force is not None:
        fm = np.real(np.asarray(force, dtype=complex) * np.exp(-1j * omega * h))
    else:
        fm = spec.k @ um
    F = spec.slip_limit
    nf = math.hypot(fm[0], fm[1])
    if F == 0.0:
        fm = np.zeros(2)
    elif nf > F:
        fm = fm * (F / nf)
    state[2 * n:2 * n + 2] = fm
    state[2 * n + 2:2 * n + 4] = um
    return state
