"""Multi-harmonic balance with alternating frequency-time evaluation of the exact contact law.

Model (Section 5.1 of the paper, generalised): ``N`` modes and ``C`` 2D
friction contacts (:class:`oscillator.model.contacts.ModalContact`), contact ``c``
with mode shapes ``Phi_c`` (N, 2) in its own tangential directions, its own
SPD stiffness ``k_c``, friction coefficient ``mu_c`` and normal load
``n_c(t)`` (constant, stuck, or with harmonics of the excitation).  With
``u_c = Phi_c^T q`` the relative displacement of contact ``c`` and ``f_c``
its force on the ground,

.. math::

    m_r (\\ddot q_r + 2 \\zeta_r \\omega_r \\dot q_r + \\omega_r^2 q_r)
    = \\mathrm{Re}(Q_r e^{i \\omega t}) - \\sum_c \\boldsymbol\\phi_{cr}^T \\mathbf f_c .

Harmonic balance with harmonics ``h = 0..H`` of ``omega``,
``u(t) = U_0 + Re sum_h U_h e^{i h omega t}``, condensed exactly onto the
``P = 2C`` contact coordinates as in the single-term path
(:mod:`oscillator.balance.single`, generalised):

.. math::

    \\mathbf U_h - \\mathbf U_{lin,h}(\\omega) + \\mathbf G_h(\\omega) \\mathbf F_h(\\mathbf U) = 0,\\qquad
    \\mathbf G_h = \\boldsymbol\\Phi^T \\mathrm{diag}\\big(1/(m_r(\\omega_r^2 - h^2\\omega^2
    + 2 i \\zeta_r \\omega_r h \\omega))\\big) \\boldsymbol\\Phi ,

``U_lin`` the linear response to the excitation (fundamental only).

The contact forces ``F_h(U)`` and their exact Jacobian come from the
alternating frequency-time evaluation of the exact contact law,
:mod:`oscillator.balance.aft` (the periodic steady-state convention, the
analytic Jacobian and the time-varying normal load are documented there and
in ``docs/mhb.md``).  The normal load of a 2D contact is given, not an
unknown; a 3D contact (``kn``, ``n0``) adds its normal coordinate ``z`` and the
load ``n = max(0, n0 + kn u_z)`` follows the motion (AFT of the exact 3D law,
:mod:`oscillator.balance._aft3d_kernels`; 3 coordinates per contact then).

Frequency is followed by the FRF driver :mod:`oscillator.balance.frf`,
exactly as the single-term path; results are :class:`MHBResult` (an
:class:`FRFResult`) of :class:`MHBPoint` (an :class:`HBPoint`: fundamental
amplitudes, phases, ellipse, regime, ...) plus the harmonic content.

``oscillator.time_integrate_contacts`` integrates the same model directly
(the arbiter for several contacts, anisotropic ``k`` and time-varying normal
loads).
"""

from __future__ import annotations

import math
import time
from typing import Any, List

import numpy as np

from contact._law_jac_kernels import FREE, STUCK
from contact._validation import FrictionInputError, check_int, check_scalar

from ..model.contacts import ModalContact, resolve_contacts
from ..model.ellipse import decompose_ellipse
from ..model.system import ModalSystem
from ._mhb_kernels import mhb_assemble, mhb_linear
from .aft import AFT, ISO3, unpack_harmonics
from .frf import (SCALE_FLOOR, amplitude_scale, check_freq_range, check_freqs, check_mhb_memory, cycle_energy,
                  solve_start, static_response, trace_frf)
from .results import HBPoint, MHBPoint, MHBResult

__all__ = ["MHBProblem", "multi_harmonic_balance", "mhb_point"]


# --------------------------------------------------------------------------
# the condensed problem
# --------------------------------------------------------------------------


class MHBProblem:
    """Residual/Jacobian of the condensed MHB; ``x = (us * U (P*M), f_hz)``.

    The :class:`oscillator.balance.frf.FRFProblem` of the multi-harmonic
    balance: ``x[p*M + m] = us[p] U[p, m]`` for contact coordinate ``p`` and
    real coefficient ``m`` (:mod:`oscillator.balance.aft` layout), then the
    frequency [Hz].
    """

    amp_index = (1, 2)  # Re X_1, Im X_1 of contact 0's x in x

    def __init__(self, system: ModalSystem, contacts: List[ModalContact], H: int, S: int,
                 aft_tol: float = 1e-12):
        self.system = system
        self.contacts = contacts
        self.H = H
        self.S = S
        self.M = 2 * H + 1
        self.C = len(contacts)
        self.aft = AFT(contacts, H, S, aft_tol)
        self.d = d = self.aft.d
        self.P = d * self.C
        self.n = self.P * self.M
        self.us = self.aft.us
        # (N, dC); with 3D contacts a 2D contact's z column is zero
        self.Phi = np.ascontiguousarray(np.column_stack(
            [np.column_stack([c.mode_shape, np.zeros((c.n_modes, d - c.mode_shape.shape[1]))]) for c in contacts]))
        self.mass = np.ascontiguousarray(system.mass)
        self.wr = np.ascontiguousarray(system.omega)
        self.zeta = np.ascontiguousarray(system.damping_ratio)
        Q = system.modal_force
        self.qre = np.ascontiguousarray(Q.real)
        self.qim = np.ascontiguousarray(Q.imag)
        P = self.P
        self.G = np.empty((H + 1, P, P), dtype=complex)
        self.dG = np.empty((H + 1, P, P), dtype=complex)
        self.ul = np.empty(P, dtype=complex)
        self.dul = np.empty(P, dtype=complex)
        self._om = None
        self.nev = 0
        self.linear_only = bool(np.all((self.aft.kind == FREE) | (self.aft.kind == STUCK)))
        # x holds us * U / c (c a power of two, 1 at ordinary amplitudes): frf.amplitude_scale
        what = "`modal_force` (a model's `force_amplitude`) with the contacts' `mu * normal_load`"
        self.c = amplitude_scale(self.us, static_response(self.Phi, Q, self.mass, self.wr), what)
        if self.d == 3:
            self.c = _scale_3d(self.c)
        if self.c == 0.0 and not self.linear_only and self.d == 2:
            # k |u| / (mu n) below 2**-1020 everywhere: the stuck response is the solution
            self.__init__(system, [ct.with_normal_load("stuck") for ct in contacts], H, S, aft_tol)
            self.contacts = contacts  # labels and loads as given
            return
        if self.c == 0.0:
            raise FrictionInputError(
                f"{what} must give a linear response above 2**-{SCALE_FLOOR} (9e-308) [m], or "
                "[k |u| / (mu n)] with friction, got less (scale the model's units)")
        self.ux = self.us / self.c

    def linear(self, f_hz: float):
        om = 2.0 * math.pi * f_hz
        if om != self._om:
            mhb_linear(om, self.H, self.mass, self.wr, self.zeta, self.Phi, self.qre, self.qim,
                         self.G, self.dG, self.ul, self.dul)
            self._om = om

    def U_of(self, x: np.ndarray) -> np.ndarray:
        return (x[:self.n].reshape(self.P, self.M) / self.ux[:, None]).reshape(self.C, self.d, self.M)

    def __call__(self, x: np.ndarray):
        self.nev += 1
        self.linear(float(x[-1]))
        fhat, dF = self.aft(self.U_of(x))
        R = np.empty(self.n)
        J = np.empty((self.n, self.n + 1))
        mhb_assemble(x, self.ux, self.H, self.G, self.dG, self.ul, self.dul,
                       fhat.reshape(self.P, self.M), dF, R, J)
        J[:, self.n] *= 2.0 * math.pi  # d/df_hz
        return R, J

    # ------------------------------------------------------------- helpers
    def y_scale(self, x: np.ndarray) -> float:
        """Scale of the unknowns for the continuation: 5% of their norm."""
        return 0.05 * max(float(np.linalg.norm(x[:self.n])), 1e-300)

    def guesses(self, f0: float, initial=None) -> List[np.ndarray]:
        """``initial`` (see :func:`mhb_point`), the linear responses with every friction
        contact stuck and free, and (with friction) the stuck shape scaled to 3."""
        guesses = []
        if initial is not None:
            guesses.append(_initial_x(self, initial, f0))
        g = self.guess(f0, "stuck")
        guesses += [g, self.guess(f0, "free")]
        amax = float(np.max(np.abs(g[:-1]))) if g.size > 1 else 0.0
        if amax > 0 and not self.linear_only:
            h = g.copy()
            h[:-1] *= 3.0 / (amax * self.c)
            guesses.append(h)
        return guesses

    def x_of(self, Uh: np.ndarray, f_hz: float) -> np.ndarray:
        """complex harmonics (H+1, P) [m] -> x."""
        U = np.zeros((self.P, self.M))
        hmax = min(Uh.shape[0] - 1, self.H)
        U[:, 0] = Uh[0].real
        for h in range(1, hmax + 1):
            U[:, 2 * h - 1] = Uh[h].real
            U[:, 2 * h] = Uh[h].imag
        return np.append((U * self.ux[:, None]).ravel(), f_hz)

    def guess(self, f_hz: float, which: str) -> np.ndarray:
        """Linear response (fundamental) with every friction contact stuck or free."""
        s = self.system
        d = self.d
        Kc = np.zeros((self.P, self.P))
        for c, ct in enumerate(self.contacts):
            if self.aft.kind[c] == STUCK or (which == "stuck" and self.aft.kind[c] != FREE):
                Kc[d * c:d * c + 2, d * c:d * c + 2] = ct.k
            if self.aft.kind[c] == ISO3:
                Kc[d * c + 2, d * c + 2] = ct.kn  # closed normal spring
        Dm = s.dynamic_stiffness(f_hz) + self.Phi @ Kc @ self.Phi.T
        q = np.linalg.solve(Dm, s.modal_force)
        Uh = np.zeros((self.H + 1, self.P), dtype=complex)
        Uh[1] = self.Phi.T @ q
        return self.x_of(Uh, f_hz)

    def points(self, xs, residual, iterations, success, on_grid) -> List[MHBPoint]:
        xs = np.atleast_2d(np.asarray(xs, dtype=float))
        Pn = xs.shape[0]
        res = np.broadcast_to(np.asarray(residual, float), (Pn,))
        its = np.broadcast_to(np.asarray(iterations, int), (Pn,))
        ok = np.broadcast_to(np.asarray(success, bool), (Pn,))
        og = np.broadcast_to(np.asarray(on_grid, bool), (Pn,))
        s = self.system
        out = []
        for i in range(Pn):
            x = xs[i]
            f_hz = float(x[-1])
            U = self.U_of(x)
            fhat, _ = self.aft(U, want_jac=False)
            regimes = self.aft.regimes()
            opened = self.aft.open_fraction()
            cycles = int(np.max(self.aft.info[:, 0])) if self.C else 0
            Uh = unpack_harmonics(U.reshape(self.P, self.M), self.H)      # (H+1, P)
            Fh = unpack_harmonics(fhat.reshape(self.P, self.M), self.H)   # (H+1, P)
            for c in np.flatnonzero(self.aft.kind == ISO3):
                Fh[0, self.d * c + 2] += self.contacts[c].n0  # report n (the AFT gives n - n0)
            w = 2.0 * math.pi * f_hz
            hs = np.arange(self.H + 1)[:, None]
            D = s.mass * (s.omega ** 2 - (hs * w) ** 2 + 2j * s.damping_ratio * s.omega * hs * w)
            rhs = -unpack_harmonics(fhat.reshape(self.P, self.M), self.H) @ self.Phi.T
            rhs[1] += s.modal_force
            qh = rhs / D
            energy = float(cycle_energy(Uh.ravel(), Fh.ravel(), np.repeat(hs[:, 0], Uh.shape[1])))
            X, Y = complex(Uh[1, 0]), complex(Uh[1, 1])
            el = decompose_ellipse(np.array([X, Y]))
            a, b = float(el.a), float(el.b)
            kd = self.aft.kind[0]
            if kd == FREE:
                abar = bbar = math.inf
            elif kd == STUCK:
                abar = bbar = 0.0
            else:
                abar, bbar = a * self.us[0], b * self.us[0]
            ux = self.aft.T @ U[0, 0]
            uy = self.aft.T @ U[0, 1]
            out.append(MHBPoint(
                freq_hz=f_hz, X=X, Y=Y, amp_x=abs(X), amp_y=abs(Y),
                phase_x_deg=math.degrees(math.atan2(X.imag, X.real)),
                phase_y_deg=math.degrees(math.atan2(Y.imag, Y.real)), a=a, b=b,
                a_bar=float(abar), b_bar=float(bbar), aspect_ratio=float(el.aspect_ratio),
                regime=regimes[0], residual=float(res[i]), iterations=int(its[i]),
                success=bool(ok[i]), modal_amplitudes=qh[1].copy(), contact_force=Fh[1, :2].copy(),
                energy_per_cycle=energy, on_grid=bool(og[i]), harmonics=Uh, force_harmonics=Fh,
                modal_harmonics=qh, amp_x_p2p=0.5 * float(ux.max() - ux.min()),
                amp_y_p2p=0.5 * float(uy.max() - uy.min()), contact_regimes=regimes,
                aft_cycles=cycles, open_fraction=[float(opened[c]) if self.aft.kind[c] == ISO3 else None
                                                  for c in range(self.C)]))
        return out

    def point(self, x, residual, iterations, success, on_grid) -> MHBPoint:
        return self.points(x[None, :], residual, iterations, success, on_grid)[0]


#: a 3D contact's dimensionless amplitude ``k |u| / (mu n0)`` must be >= 2**-SCALE_3D
SCALE_3D = 33


def _scale_3d(c: float) -> float:
    """The scale of a problem with 3D contacts: never below 1.

    The AFT resolves the normal force ``n0 + kn u_z`` to ``eps n0`` only, so a
    response far below the preload's slip distance ``mu n0 / k`` is rounding
    noise (it came out as 1e-17 m at forcing 1e-150, "converged"): below
    ``2**-SCALE_3D`` (1e-10, noise 1e-6 relative) that is an error.
    """
    if c < 2.0 ** -SCALE_3D:  # c is 1 or the power of two nearest the amplitude
        raise FrictionInputError(
            "`modal_force` (a model's `force_amplitude`) with the 3D contacts' `mu * n0` must give a "
            f"linear response k |u| / (mu n0) >= 2**-{SCALE_3D} (1e-10): the normal force n0 + kn u_z "
            "is resolved to 1e-16 n0 only (raise the forcing or lower the preload n0)")
    return max(c, 1.0)


def _initial_x(prob: MHBProblem, initial, f0: float) -> np.ndarray:
    if isinstance(initial, MHBPoint):
        return prob.x_of(initial.harmonics, f0)
    if isinstance(initial, HBPoint):
        Uh = np.zeros((2, prob.P), dtype=complex)
        Uh[1, :2] = [initial.X, initial.Y]
        return prob.x_of(Uh, f0)
    arr = np.asarray(initial, dtype=complex)
    if arr.ndim == 1 and arr.shape[0] == prob.P:
        Uh = np.zeros((2, prob.P), dtype=complex)
        Uh[1] = arr
        return prob.x_of(Uh, f0)
    if arr.ndim == 2 and arr.shape[1] == prob.P:
        return prob.x_of(arr, f0)
    raise FrictionInputError(
        f"`initial` must be an HBPoint, the fundamental ({prob.P},) or harmonics (H + 1, {prob.P}) "
        f"of the contact displacements, got shape {arr.shape}")


def _setup(system, contacts, harmonics, samples, tol, aft_tol=1e-12):
    cts = resolve_contacts(system, contacts)
    H = check_int("harmonics", harmonics, 1)
    S = check_int("samples", samples, 4 * H + 4)
    check_mhb_memory(H, S, len(cts), 3 if any(c.is_3d for c in cts) else 2)
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    return MHBProblem(system, cts, H, S, aft_tol), tol


def mhb_point(system: ModalSystem, contacts: Any, freq_hz: float, *, harmonics: int = 5,
              samples: int = 256, initial=None, tol: float = 1e-10) -> MHBPoint:
    """Multi-harmonic balance at a single frequency (Newton from linear guesses).

    Parameters as :func:`multi_harmonic_balance`; ``initial`` may be an
    :class:`HBPoint`/:class:`MHBPoint`, or complex contact-displacement
    harmonics ``(H + 1, 2C)`` or fundamentals ``(2C,)`` [m].
    """
    prob, tol = _setup(system, contacts, harmonics, samples, tol)
    f0 = check_scalar("freq_hz", freq_hz, minimum=0.0, strict=True)
    check_freq_range(system, f0, prob.H, "freq_hz")
    r = solve_start(prob, prob.guesses(f0, initial), tol)
    return prob.point(r.x, r.residual, r.iterations, r.success, True)


def _label(contacts: List[ModalContact]) -> Any:
    if len(contacts) == 1:
        return contacts[0].label
    return [c.label for c in contacts]


def multi_harmonic_balance(system: ModalSystem, contacts: Any, freqs_hz, *, harmonics: int = 5,
                           samples: int = 256, tol: float = 1e-10, refine_peaks: bool = True,
                           initial=None) -> MHBResult:
    """Frequency response by multi-harmonic balance (AFT of the exact contact law).

    Parameters
    ----------
    system : ModalSystem
    contacts : None, ModalContact, sequence of ModalContact, float, "stuck", Contact2D or ContactSpec
        The contacts (see :func:`resolve_contacts`); ``None`` takes
        ``system.contacts`` (e.g. from :meth:`ModalSystem.from_file`); a
        normal load [N] is one contact with the system's default ``k``,
        ``mu`` and ``mode_shape``.
    freqs_hz : array_like, shape (G,)
        Increasing frequencies [Hz] (the grid of the continuation).
    harmonics : int
        Highest harmonic ``H >= 1`` (harmonics ``0..H`` are balanced).
    samples : int
        AFT samples per period ``S >= 4 H + 4`` (default 256).  The sampled
        path is a polygon through the exact displacement: the force
        coefficients carry an ``O(S^-2)`` error (about 3e-5 of ``mu n`` at
        256 for Table 1).
    tol : float
        Newton tolerance on the dimensionless residual (default 1e-10).
    refine_peaks : bool
        Locate the peaks of ``|X_1|`` between samples (default True).
    initial : optional
        Guess at the first frequency (see :func:`mhb_point`).

    Returns
    -------
    MHBResult
        The single-term result fields (fundamental of contact 0) plus the
        harmonic content of every point.
    """
    t0 = time.perf_counter()
    prob, tol = _setup(system, contacts, harmonics, samples, tol)
    f = check_freqs(freqs_hz)
    check_freq_range(system, float(f[-1]), prob.H)
    if prob.linear_only:
        tol = min(tol, 1e-14)
    tr = trace_frf(prob, f, tol, refine_peaks, initial)
    return MHBResult(_label(prob.contacts), tr.points, tr.peaks, tr.folds_hz, tr.success, tr.message,
                     "aft", time.perf_counter() - t0, harmonics=prob.H, samples=prob.S,
                     contacts=prob.contacts)
