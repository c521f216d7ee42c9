"""Direct time integration with several contacts: general ``k``, time-varying normal load.

The arbiter of the multi-harmonic balance (:func:`oscillator.multi_harmonic_balance`):
the modal equations are integrated by the central-difference scheme of
:func:`oscillator.timeint.time_integrate` (second order in the step), each
contact of a list of :class:`oscillator.model.ModalContact` updated over the
straight displacement segment of every step: exactly for an isotropic ``k``,
by ``substeps`` backward-Euler return mappings of the contact library for a
general ``k``.  A normal load ``n(t) = Re sum_h N_h e^{i h omega t}`` is handled
as in the AFT (slip limit ``mu n`` at the step's end, a fall applied by
radial return, zero force while ``n <= 0``, re-contact located inside the
step).  For one isotropic contact with a constant load this is the same
scheme as :func:`oscillator.timeint.time_integrate`.  A 3D contact (``kn``,
``n0``) is updated by the element's own kernels (``contact._law3d_kernels``:
exact for isotropic ``k``, ``substeps`` return mappings otherwise) with the
normal load ``n0 + kn u_z`` linear along the step; the structure feels
``-(f_x, f_y, n - n0)`` (``docs/mhb.md``, "Structures with 3D contacts").  The
run stops when the response is periodic (:mod:`oscillator.timeint.periodicity`).
"""

from __future__ import annotations

import math
import time
from typing import Any, List

import numpy as np

from contact._law_jac_kernels import ANISO, FREE, ISO, STUCK
from contact.validation import FrictionInputError, check_int, check_scalar

from ..model.contacts import ModalContact, kernel_stiffness, resolve_contacts
from ..model.records import record
from ..model.system import ModalSystem
from ._kernels import ANISO3, ISO3, Contacts, Run, ti_run
from .periodicity import PeriodicResponse, periodicity_fields
from .single import check_timeint_memory, stable_scheme

__all__ = ["ContactsTimeIntResult", "time_integrate_contacts"]


@record
class ContactsTimeIntResult(PeriodicResponse):
    """Steady periodic response of :func:`time_integrate_contacts`.

    The fields of :class:`~oscillator.timeint.periodicity.PeriodicResponse`
    (``X, Y, amp_x, amp_y, amp_x_p2p, amp_y_p2p`` of contact 0; ``f`` of
    shape (M, C, d): 3D ``f_x, f_y, n``, ``n = 0`` for a 2D contact), plus:

    Attributes
    ----------
    harmonics : ndarray, complex, shape (Hmax + 1, dC)
        Harmonics of the contact displacements over the last period [m]
        (``Hmax = steps_per_period // 2 - 1``, capped at 50); ``d = 2``, or
        3 (``x, y, z``) if any contact is 3D (``kn``, ``n0``).
    force_harmonics : ndarray, complex, shape (Hmax + 1, dC)
    u : ndarray, shape (M, dC)
        Contact displacements over the last period [m].
    """

    harmonics: np.ndarray
    force_harmonics: np.ndarray
    u: np.ndarray


def _max_circular_frequency(system: ModalSystem, Phi: np.ndarray, cts: List[ModalContact]) -> float:
    """Largest natural circular frequency [rad/s] with every contact stuck (the stability bound)."""
    C = len(cts)
    d = Phi.shape[1] // C
    Kc = np.zeros((d * C, d * C))
    for c, ct in enumerate(cts):
        Kc[d * c:d * c + 2, d * c:d * c + 2] = ct.k
        if ct.is_3d:
            Kc[d * c + 2, d * c + 2] = ct.kn
    m = system.mass
    Kst = np.diag(m * system.omega ** 2) + Phi @ Kc @ Phi.T
    ms = 1.0 / np.sqrt(m)
    return math.sqrt(max(float(np.max(np.linalg.eigvalsh(ms[:, None] * Kst * ms[None, :]))), 0.0))


def _contact_arrays(cts: List[ModalContact], Phi: np.ndarray) -> Contacts:
    """The kernel's description of the contacts (kinds, stiffness rows, loads)."""
    C = len(cts)
    kind = np.empty(C, dtype=np.int64)
    kpar = np.empty((C, 8))
    sub = np.empty(C, dtype=np.int64)
    mu = np.empty(C)
    kn = np.zeros(C)
    n0 = np.zeros(C)
    hn = max([1] + [0 if ct.stuck else ct.normal_load.size for ct in cts])
    nload = np.zeros((C, hn), dtype=complex)
    for c, ct in enumerate(cts):
        kpar[c] = kernel_stiffness(ct.k)
        sub[c] = ct.substeps
        mu[c] = ct.mu
        if ct.is_3d:
            kind[c] = ISO3 if ct.isotropic else ANISO3
            kn[c] = ct.kn
            n0[c] = ct.n0
            nload[c, 0] = ct.n0  # the force scale of the periodicity criterion
        elif ct.stuck:
            kind[c] = STUCK
        else:
            nload[c, :ct.normal_load.size] = ct.normal_load
            Fs = ct.slip_limit(np.linspace(0, 2 * math.pi, 64, endpoint=False))
            kind[c] = FREE if not np.any(Fs > 0) and np.all(nload[c, 1:] == 0) else (
                ISO if ct.isotropic else ANISO)
    return Contacts(Phi, kind, kpar, sub, mu, nload, kn, n0)


def contact_mode_shapes(cts: List[ModalContact]) -> np.ndarray:
    """``Phi`` (N, dC): the contacts' mode shapes, ``d = 3`` (``x, y, z``) if any contact is 3D
    (a 2D contact's ``z`` column is then zero), else 2."""
    d = 3 if any(ct.is_3d for ct in cts) else 2
    return np.ascontiguousarray(np.column_stack(
        [np.column_stack([c.mode_shape, np.zeros((c.n_modes, d - c.mode_shape.shape[1]))]) for c in cts]))


def time_integrate_contacts(system: ModalSystem, contacts: Any, freq_hz: float, *,
                            steps_per_period: int = 1024, tol: float = 1e-9, min_periods: int = 3,
                            max_periods: int = 20000, initial: Any = None) -> ContactsTimeIntResult:
    """Direct time integration until periodic, several contacts (the MHB arbiter).

    Central differences on the modal equations (second order in the step,
    as :func:`oscillator.time_integrate`), each contact updated over the
    straight displacement segment of every step: exact for isotropic ``k``,
    the contact library's backward-Euler return mapping (``substeps`` per
    step) for a general ``k``; a time-varying normal load is handled as in
    the AFT (slip limit ``mu n`` at the step's end, a fall applied by radial
    return, zero force while ``n <= 0``, re-contact located inside the step).
    For one isotropic contact with a constant load this is the same scheme
    as :func:`oscillator.time_integrate`.

    Parameters
    ----------
    system, contacts
        As :func:`oscillator.multi_harmonic_balance`.
    freq_hz : float
    steps_per_period : int
    tol, min_periods, max_periods
        Periodicity criterion (Poincare residual and its geometric
        extrapolation below ``tol``, relative).
    initial : None, ContactsTimeIntResult, MHBPoint or state array
        ``None``: at rest with unloaded contacts.  An :class:`MHBPoint` (any
        object with ``modal_harmonics`` and ``force_harmonics``): its modal
        harmonics at ``t = 0, -h`` and its contact forces at ``-h``
        (projected onto the slip disks).

    Returns
    -------
    ContactsTimeIntResult
    """
    cts = resolve_contacts(system, contacts)
    f0 = check_scalar("freq_hz", freq_hz, minimum=0.0, strict=True)
    nper = check_int("steps_per_period", steps_per_period, 8)
    min_p = check_int("min_periods", min_periods, 2)
    max_p = check_int("max_periods", max_periods, min_p)
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    N = system.n_modes
    C = len(cts)
    Phi = contact_mode_shapes(cts)
    d = Phi.shape[1] // C
    # kept per step of the last period: q (N), forces (dC), u (dC), t (1) and the complex spectra
    # of u and f (about dC each, half the steps at two numbers)
    check_timeint_memory(nper, max_p, N + 4 * d * C + 1)
    wmax = _max_circular_frequency(system, Phi, cts)
    omega = 2.0 * math.pi * f0
    scheme, h = stable_scheme(system, f0, nper, wmax)
    run = Run(nper, h, omega, math.cos(omega * h), math.sin(omega * h), min_p, max_p, tol)
    state = contacts_initial_state(system, cts, initial, omega, h)
    traj_q = np.empty((nper, N))
    traj_f = np.empty((nper, C, d))
    stats = np.zeros(4)
    hist = np.zeros(max_p)
    t0 = time.perf_counter()
    ti_run(scheme, _contact_arrays(cts, Phi), run, state, traj_q, traj_f, stats, hist)
    elapsed = time.perf_counter() - t0
    u = traj_q @ Phi
    Hmax = min(nper // 2 - 1, 50)
    spec_u = np.fft.rfft(u, axis=0) / nper
    spec_f = np.fft.rfft(traj_f.reshape(nper, d * C), axis=0) / nper
    Uh = spec_u[:Hmax + 1].copy()
    Uh[1:] *= 2.0
    Fh = spec_f[:Hmax + 1].copy()
    Fh[1:] *= 2.0
    # rfft uses e^{-i...}: U_h = 2/M sum u_j e^{-i h th_j}, which is our convention
    X, Y = complex(Uh[1, 0]), complex(Uh[1, 1])
    return ContactsTimeIntResult(
        freq_hz=f0, X=X, Y=Y, amp_x=abs(X), amp_y=abs(Y),
        amp_x_p2p=0.5 * float(u[:, 0].max() - u[:, 0].min()),
        amp_y_p2p=0.5 * float(u[:, 1].max() - u[:, 1].min()),
        harmonics=Uh, force_harmonics=Fh, t=np.arange(nper) * h, q=traj_q, u=u, f=traj_f,
        **periodicity_fields(bool(stats[2] > 0.5), int(stats[0]), stats[1], stats[3], tol, hist),
        elapsed=elapsed, state=state)


def contacts_initial_state(system: ModalSystem, cts: List[ModalContact], initial: Any, omega: float,
                           h: float) -> np.ndarray:
    """The state :func:`time_integrate_contacts` starts from (see its ``initial``).

    Returns
    -------
    ndarray, shape (2N + 4C,), with 3D contacts (2N + 5C,)
        ``[q(0), q(-h), (fx, fy, ux, uy) at t = -h per contact]`` [m], [N]
        (then ``uz`` at ``t = -h`` per contact).
    """
    N = system.n_modes
    C = len(cts)
    Phi = contact_mode_shapes(cts)
    d = Phi.shape[1] // C
    size = 2 * N + 4 * C + (C if d == 3 else 0)
    state = np.zeros(size)
    if initial is None:
        return state
    if isinstance(initial, ContactsTimeIntResult):
        initial = initial.state
    if hasattr(initial, "modal_harmonics") and hasattr(initial, "force_harmonics"):
        qh = initial.modal_harmonics
        Fh = initial.force_harmonics
        hs = np.arange(qh.shape[0])

        def at(Z, t):
            ph = np.exp(1j * hs * omega * t)[:, None]
            return Z[0].real + np.real(np.sum(Z[1:] * ph[1:], axis=0))

        state[:N] = at(qh, 0.0)
        state[N:2 * N] = at(qh, -h)
        fm = at(Fh, -h)
        um = state[N:2 * N] @ Phi
        for c, ct in enumerate(cts):
            o = 2 * N + 4 * c
            fc = fm[d * c:d * c + 2].copy()
            if d == 3:
                state[2 * N + 4 * C + c] = um[d * c + 2]
            if ct.is_3d:
                F = ct.mu * max(ct.n0 + ct.kn * um[d * c + 2], 0.0)
                nf = math.hypot(*fc)
                if F <= 0:
                    fc[:] = 0.0
                elif nf > F:
                    fc *= F / nf
            elif not ct.stuck:
                F = float(ct.slip_limit(np.array([-omega * h]))[0])
                nf = math.hypot(*fc)
                if F <= 0:
                    fc[:] = 0.0
                elif nf > F:
                    fc *= F / nf
            state[o:o + 2] = fc
            state[o + 2:o + 4] = um[d * c:d * c + 2]
        return state
    arr = np.asarray(initial, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise FrictionInputError(f"`initial` must be None, an MHBPoint, a ContactsTimeIntResult or a "
                                 f"finite state of shape ({size},), got shape {arr.shape}")
    return arr.copy()
