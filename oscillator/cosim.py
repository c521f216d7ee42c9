"""Co-simulation of the modal oscillator and the friction contact FMUs (fmpy master).

A fixed-step master over :class:`fmpy.fmi2.FMU2Slave` that couples
``ModalOscillator2DOF.fmu`` (no direct feedthrough) and
``FrictionContact2D.fmu`` (direct feedthrough), both built by
``build_fmu.py``.  Each communication step ``t_k -> t_k + h`` is a
Gauss-Seidel sweep:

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
its geometric extrapolation below ``tol``), and returns a
:class:`CosimResult`: the fields of :class:`oscillator.TimeIntResult` plus
the step data.
"""

from __future__ import annotations

import atexit
import math
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from contact import Contact2D, ContactState, FrictionInputError
from contact._validation import check_scalar

from .ellipse import decompose_ellipse
from .modal import ModalSystem, resolve_contact
from .timeint import TimeIntResult, _initial_state

__all__ = ["CosimResult", "cosimulate", "default_fmu_paths", "FMUPair"]

CONTACT_FMU = "FrictionContact2D.fmu"
OSCILLATOR_FMU = "ModalOscillator2DOF.fmu"


@dataclass
class CosimResult(TimeIntResult):
    """Result of :func:`cosimulate`: :class:`oscillator.TimeIntResult` plus the step data.

    Additional attributes
    ---------------------
    step_size : float
        Communication step ``h`` [s].
    steps_per_period : int
    coupling : str
        ``"gauss-seidel"`` or ``"gauss-seidel-iterative"``.
    iterations : int
        Oscillator steps taken in total (``steps`` without iteration).
    max_iterations_used : int
        Largest number of sweeps of one step (1 without iteration).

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

    def to_dict(self) -> dict:
        d = super().to_dict()
        d.update(step_size=self.step_size, steps_per_period=self.steps_per_period,
                 coupling=self.coupling, iterations=self.iterations,
                 max_iterations_used=self.max_iterations_used, elapsed_s=self.elapsed)
        return d


def default_fmu_paths(directory=None) -> tuple[Path, Path]:
    """``(contact, oscillator)`` FMU paths in ``directory``.

    Default: ``$FRICTIONFMU_DIST`` if set, else ``dist/`` in the current
    directory, else ``dist/`` of the source checkout this package runs from.
    """
    candidates = []
    if directory is not None:
        candidates.append(Path(directory))
    else:
        if os.environ.get("FRICTIONFMU_DIST"):
            candidates.append(Path(os.environ["FRICTIONFMU_DIST"]))
        candidates.append(Path.cwd() / "dist")
        candidates.append(Path(__file__).resolve().parents[1] / "dist")
    for d in candidates:
        if (d / CONTACT_FMU).is_file() and (d / OSCILLATOR_FMU).is_file():
            return d / CONTACT_FMU, d / OSCILLATOR_FMU
    d = candidates[0]
    return d / CONTACT_FMU, d / OSCILLATOR_FMU


_EXTRACTED: dict = {}


def _cleanup_extracted() -> None:
    for d in list(_EXTRACTED.values()):
        shutil.rmtree(d, ignore_errors=True)
    _EXTRACTED.clear()


atexit.register(_cleanup_extracted)


def _extract(path: Path) -> str:
    """Extract an FMU once per process (removed at exit)."""
    from fmpy import extract

    key = (str(path.resolve()), path.stat().st_mtime_ns)
    d = _EXTRACTED.get(key)
    if d is None or not os.path.isdir(d):
        d = extract(str(path))
        _EXTRACTED[key] = d
    return d


class _Slave:
    """An instantiated FMU with its value references by name.

    ``log``, a list, collects ``(status, message)`` of the FMU's log
    messages (then all categories are logged).
    """

    def __init__(self, path: Path, instance_name: str, log: Optional[list] = None) -> None:
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        if not Path(path).is_file():
            raise FrictionInputError(
                f"FMU not found: {str(path)!r} (build it with `python build_fmu.py`, or pass its path)")
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=_extract(Path(path)),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self._callbacks = None
        if log is None:
            self.fmu.instantiate(loggingOn=False)
        else:
            from ctypes import byref

            from fmpy import calloc, free
            from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                                   fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

            def _logger(env, inst, status, category, message):
                log.append((int(status), message.decode("utf-8", "replace")))

            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(_logger)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            try:
                from fmpy.logging import addLoggerProxy

                addLoggerProxy(byref(cb))
            except Exception:  # pragma: no cover - older fmpy: unformatted messages
                pass
            self._callbacks = (cb, _logger)
            self.fmu.instantiate(callbacks=cb, loggingOn=True)

    def refs(self, *names):
        return [self.vr[n] for n in names]

    def close(self) -> None:
        try:
            self.fmu.terminate()
        except Exception:
            pass
        try:
            self.fmu.freeInstance()
        except Exception:
            pass


class FMUPair:
    """The two FMUs, instantiated once and reused for several runs (``fmi2Reset``)."""

    def __init__(self, contact_fmu=None, oscillator_fmu=None) -> None:
        dc, do = default_fmu_paths()
        self.contact_path = Path(contact_fmu) if contact_fmu is not None else dc
        self.oscillator_path = Path(oscillator_fmu) if oscillator_fmu is not None else do
        for name, p in (("contact_fmu", self.contact_path), ("oscillator_fmu", self.oscillator_path)):
            if not p.is_file():
                raise FrictionInputError(f"`{name}` not found: {str(p)!r} (build the FMUs with "
                                         f"`python build_fmu.py`, or pass the path)")
        self.oscillator = _Slave(self.oscillator_path, "oscillator")
        try:
            self.contact = _Slave(self.contact_path, "contact")
        except BaseException:
            self.oscillator.close()
            raise
        for name in ("u_x", "u_y", "f_x", "f_y", "dissipated_energy", "mu", "normal_load"):
            if name not in self.contact.vr:
                raise FrictionInputError(f"`contact_fmu` has no variable {name!r}: not a FrictionContact2D FMU")
        for name in ("f_x", "f_y", "x", "y", "v_x", "v_y", "frequency", "input_hold"):
            if name not in self.oscillator.vr:
                raise FrictionInputError(f"`oscillator_fmu` has no variable {name!r}: not a ModalOscillator2DOF FMU")
        self._used = False

    def reset(self) -> None:
        if self._used:
            self.oscillator.fmu.reset()
            self.contact.fmu.reset()
        self._used = True

    def close(self) -> None:
        self.contact.close()
        self.oscillator.close()

    def __enter__(self) -> "FMUPair":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _check_int(name: str, v, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < minimum:
        raise FrictionInputError(f"`{name}` must be an integer >= {minimum}, got {v!r}")
    return int(v)


def _initial_modal(system: ModalSystem, initial: Any, omega: float):
    """``(q0, qd0)`` from ``initial`` (None, complex modal amplitudes or an HB point)."""
    n = system.n_modes
    if initial is None or (isinstance(initial, str) and initial == "rest"):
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


def _initial_contact_force(system: ModalSystem, spec, initial: Any, omega: float, h: float) -> np.ndarray:
    """Force on the ground [N] at ``t = 0`` with which :func:`oscillator.time_integrate` starts.

    ``time_integrate`` (``timeint._initial_state``) puts the contact at
    ``t = -h`` at ``u(-h) = Phi^T Re(q_hat exp(-i omega h))`` with the force
    ``Re(F_hat exp(-i omega h))`` (``F_hat`` = ``initial.contact_force``) or,
    without one, ``k u(-h)``, scaled onto the slip disk if it is outside; its
    force at ``t = 0`` is the exact response of the contact to the straight
    segment ``u(-h) -> u(0)``.  Zero at rest.
    """
    if initial is None or (isinstance(initial, str) and initial == "rest"):
        return np.zeros(2)
    n = system.n_modes
    st = _initial_state(system, spec, initial, omega, h, n)
    u0 = system.mode_shape.T @ st[:n]
    c = Contact2D(spec.k, spec.mu, spec.normal_load)
    prev = ContactState(st[2 * n + 2:2 * n + 4].copy(), st[2 * n:2 * n + 2].copy(), 0.0)
    return c.simulate_path(u0[None, :], prev).f[0].copy()


def cosimulate(normal_load: Any, freq_hz: float, *, system: Optional[ModalSystem] = None,
               contact_fmu=None, oscillator_fmu=None, fmus: Optional[FMUPair] = None,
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
        The FMUs (default :func:`default_fmu_paths`).
    fmus : FMUPair, optional
        Already instantiated FMUs to reuse (reset before the run).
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
        masters exactly.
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
        response to the segment ``u(-h) -> u(0)``.
    progress : callable, optional
        ``progress(period, residual)`` after each period.

    Returns
    -------
    CosimResult
    """
    system = ModalSystem.yang_menq() if system is None else system
    if not isinstance(system, ModalSystem):
        raise FrictionInputError(f"`system` must be a ModalSystem, got {type(system).__name__}")
    if system.n_modes != 2:
        raise FrictionInputError(f"`system` must have 2 modes for the 2DOF FMU, got {system.n_modes}")
    if isinstance(normal_load, str) or (isinstance(normal_load, (int, float)) and math.isinf(normal_load)):
        raise FrictionInputError(f"`normal_load` must be a finite number >= 0 for co-simulation, got {normal_load!r}")
    spec = resolve_contact(system, normal_load)
    f0 = check_scalar("freq_hz", freq_hz, minimum=0.0, strict=True)
    nper = _check_int("steps_per_period", steps_per_period, 8)
    min_p = _check_int("min_periods", min_periods, 2)
    max_p = _check_int("max_periods", max_periods, min_p)
    max_it = _check_int("max_iterations", max_iterations, 1)
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    itol = check_scalar("iteration_tol", iteration_tol, minimum=0.0, strict=True)
    if coupling not in ("gauss-seidel", "jacobi"):
        raise FrictionInputError(f"`coupling` must be 'gauss-seidel' or 'jacobi', got {coupling!r}")
    jacobi = coupling == "jacobi"
    if jacobi and iterate:
        raise FrictionInputError("`iterate` applies to the Gauss-Seidel coupling only")
    h = 1.0 / (f0 * nper)
    omega = 2.0 * math.pi * f0
    q0, qd0 = _initial_modal(system, initial, omega)
    f_start = _initial_contact_force(system, spec, initial, omega, h)   # on the ground
    F = spec.slip_limit
    fscale = F if F > 0.0 else 1.0
    phi = np.asarray(system.mode_shape, dtype=float)       # (2 modes, 2 directions)
    phiT_inv = np.linalg.inv(phi.T)                          # (x, y) -> q

    own = fmus is None
    pair = FMUPair(contact_fmu, oscillator_fmu) if own else fmus
    t_start = time.perf_counter()
    try:
        pair.reset()
        osc, con = pair.oscillator, pair.contact
        of, cf = osc.fmu, con.fmu
        of.setupExperiment(startTime=0.0)
        cf.setupExperiment(startTime=0.0)
        of.enterInitializationMode()
        cf.enterInitializationMode()
        k = spec.k
        oparams = {"m_1": system.mass[0], "m_2": system.mass[1],
                   "f_1": system.freq_hz[0], "f_2": system.freq_hz[1],
                   "zeta_1": system.damping_ratio[0], "zeta_2": system.damping_ratio[1],
                   "phi_1x": phi[0, 0], "phi_1y": phi[0, 1], "phi_2x": phi[1, 0], "phi_2y": phi[1, 1],
                   "Q_1": system.force_amplitude[0], "Q_2": system.force_amplitude[1],
                   "alpha_1": system.force_phase_deg[0], "alpha_2": system.force_phase_deg[1],
                   "frequency": f0, "q0_1": q0[0], "q0_2": q0[1], "qd0_1": qd0[0], "qd0_2": qd0[1]}
        of.setReal(osc.refs(*oparams), [float(v) for v in oparams.values()])
        of.setInteger(osc.refs("input_hold"), [0 if iterate else 1])
        cparams = {"k_xx": k[0, 0], "k_xy": k[0, 1], "k_yy": k[1, 1], "mu": spec.mu,
                   "normal_load": spec.normal_load}
        if f_start[0] != 0.0 or f_start[1] != 0.0:
            if "f0_x" not in con.vr or "f0_y" not in con.vr:
                raise FrictionInputError(
                    "`contact_fmu` has no parameters f0_x, f0_y (an older build): it cannot start "
                    "with the contact force of `initial`; rebuild it with `python build_fmu.py`")
            cparams.update(f0_x=-f_start[0], f0_y=-f_start[1])
        cf.setReal(con.refs(*cparams), [float(v) for v in cparams.values()])
        of.exitInitializationMode()
        vr_motion = osc.refs("x", "y", "v_x", "v_y")
        vr_fin = osc.refs("f_x", "f_y")
        vr_u = con.refs("u_x", "u_y")
        vr_fout = con.refs("f_x", "f_y", "dissipated_energy")
        motion = of.getReal(vr_motion)
        cf.setReal(vr_u, motion[:2])
        cf.exitInitializationMode()
        fb = cf.getReal(vr_fout)        # force on the body at t = 0 (and the energy)

        xs = np.empty((nper, 4))
        fs = np.empty((nper, 2))
        es = np.empty(nper)
        hist = np.zeros(max_p)
        r_prev = -1.0
        rho = math.nan
        res = est = math.inf
        conv = False
        p = 0
        n_sweeps = 0
        max_used = 1
        t = 0.0
        step = 0
        prev_fb = list(fb)
        fin = list(fb[:2])              # Jacobi: the oscillator's input (delayed force)
        while p < max_p:
            s0 = np.array(list(motion) + [-fb[0], -fb[1]])
            for j in range(nper):
                xs[j] = motion
                fs[j, 0] = -fb[0]
                fs[j, 1] = -fb[1]
                es[j] = fb[2]
                if jacobi:
                    of.setReal(vr_fin, fin)
                    of.doStep(t, h)
                    cf.doStep(t, h)
                    fin = cf.getReal(vr_fout)[:2]     # force at the committed u_k
                    motion = of.getReal(vr_motion)
                    cf.setReal(vr_u, motion[:2])
                    fnew = cf.getReal(vr_fout)
                    n_sweeps += 1
                elif not iterate:
                    of.setReal(vr_fin, fb[:2])
                    of.doStep(t, h)
                    motion = of.getReal(vr_motion)
                    cf.doStep(t, h)
                    cf.setReal(vr_u, motion[:2])
                    fnew = cf.getReal(vr_fout)
                    n_sweeps += 1
                else:
                    so = of.getFMUstate()
                    sc = cf.getFMUstate()
                    guess = [2.0 * fb[0] - prev_fb[0], 2.0 * fb[1] - prev_fb[1], 0.0]
                    try:
                        for it in range(1, max_it + 1):
                            of.setReal(vr_fin, [0.5 * (fb[0] + guess[0]), 0.5 * (fb[1] + guess[1])])
                            of.doStep(t, h)
                            motion = of.getReal(vr_motion)
                            cf.doStep(t, h)
                            cf.setReal(vr_u, motion[:2])
                            fnew = cf.getReal(vr_fout)
                            n_sweeps += 1
                            d = max(abs(fnew[0] - guess[0]), abs(fnew[1] - guess[1]))
                            if d <= itol * fscale:
                                break
                            if it == max_it:
                                raise RuntimeError(
                                    f"the step at t = {t!r} did not converge in {max_it} iterations "
                                    f"(force change {d:.3e} N)")
                            of.setFMUstate(so)
                            cf.setFMUstate(sc)
                            guess = list(fnew)
                        max_used = max(max_used, it)
                    finally:
                        of.freeFMUstate(so)
                        cf.freeFMUstate(sc)
                prev_fb = fb
                fb = fnew
                step += 1
                t = step * h
            es_end = fb[2]
            p += 1
            s1 = np.array(list(motion) + [-fb[0], -fb[1]])
            dscale = max(np.max(np.abs(xs[:, :2])), 1e-300)
            vscale = max(np.max(np.abs(xs[:, 2:])), 1e-300)
            d = max(np.max(np.abs(s1[:2] - s0[:2])) / dscale, np.max(np.abs(s1[2:4] - s0[2:4])) / vscale)
            if F > 0.0:
                d = max(d, np.max(np.abs(s1[4:] - s0[4:])) / fscale)
            res = float(d)
            hist[p - 1] = res
            if r_prev > 0.0:
                rho = res / r_prev
                est = res * rho / (1.0 - rho) if rho < 1.0 else res
            else:
                rho = math.nan
                est = math.inf if res > 0.0 else 0.0
            r_prev = res
            if progress is not None:
                progress(p, res)
            if p >= min_p and res < tol and est < tol:
                conv = True
                break
        energy = float(es_end - es[0])
    finally:
        elapsed = time.perf_counter() - t_start
        if own:
            pair.close()

    x, y = xs[:, 0], xs[:, 1]
    tt = np.arange(nper) * h
    ph = np.exp(-1j * omega * tt)
    X = complex(2.0 / nper * np.dot(x, ph))
    Y = complex(2.0 / nper * np.dot(y, ph))
    el = decompose_ellipse(np.array([X, Y]))
    q = xs[:, :2] @ phiT_inv.T
    qd = xs[:, 2:] @ phiT_inv.T
    # excitation work and modal damping energy over the last period (periodic trapezoid)
    Qc = system.modal_force
    ex = np.real(Qc[None, :] * np.exp(1j * omega * tt)[:, None])
    work_in = float(h * np.sum(ex * qd))
    c = 2.0 * system.damping_ratio * system.omega * system.mass
    e_damp = float(h * np.sum(c[None, :] * qd * qd))
    slip = np.zeros(nper) if F == 0.0 else np.maximum(es - es[0], 0.0) / F
    slip = np.append(slip[1:], max(es_end - es[0], 0.0) / F if F > 0.0 else 0.0)
    if conv:
        msg = f"periodic after {p} periods (residual {res:.2e})"
    else:
        msg = f"not periodic after {p} periods: residual {res:.2e}, estimate {est:.2e} > tol {tol:.1e}"
    return CosimResult(
        freq_hz=f0, normal_load=spec.label, X=X, Y=Y, amp_x=abs(X), amp_y=abs(Y),
        amp_x_p2p=0.5 * float(x.max() - x.min()), amp_y_p2p=0.5 * float(y.max() - y.min()),
        a=float(el.a), b=float(el.b), aspect_ratio=float(el.aspect_ratio),
        energy_per_cycle=energy, work_in=work_in, energy_damping=e_damp, cycles=p,
        periodicity_residual=res, residual_estimate=float(est), success=conv, message=msg,
        t=tt, q=q, x=x.copy(), y=y.copy(), f=fs.copy(), slip=slip,
        state=np.array(list(motion) + [-fb[0], -fb[1]]), steps=step, elapsed=elapsed,
        residual_history=hist[:p].copy(), step_size=h, steps_per_period=nper,
        coupling="gauss-seidel-iterative" if iterate else coupling,
        iterations=n_sweeps, max_iterations_used=max_used)
