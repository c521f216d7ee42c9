"""Multi-harmonic balance with alternating frequency-time evaluation of the exact contact law.

Model (Section 5.1 of the paper, generalised): ``N`` modes and ``C`` 2D
friction contacts (:class:`oscillator.modal_io.ModalContact`), contact ``c``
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
(:mod:`oscillator.harmonic_balance`, eq. 17 generalised):

.. math::

    \\mathbf U_h - \\mathbf U_{lin,h}(\\omega) + \\mathbf G_h(\\omega) \\mathbf F_h(\\mathbf U) = 0,\\qquad
    \\mathbf G_h = \\boldsymbol\\Phi^T \\mathrm{diag}\\big(1/(m_r(\\omega_r^2 - h^2\\omega^2
    + 2 i \\zeta_r \\omega_r h \\omega))\\big) \\boldsymbol\\Phi ,

``U_lin`` the linear response to the excitation (fundamental only).

Alternating frequency-time (AFT): the displacement harmonics of every contact
are synthesised at ``S`` samples ``theta_j = 2 pi j / S`` of one period, the
exact time-domain contact law of the contact library is run over the sampled
path (straight segments between samples; the exact isotropic update,
``contact._kernels.segment_iso``, or the backward-Euler return mapping for
a general SPD ``k``, ``segment_aniso``) to its periodic steady state, and the
force samples are projected back onto the harmonics (rectangle rule = DFT).

Periodic steady state (the convention): the contact starts from the
mean-free state, ``f = k (u(theta_{S-1}) - U_0)``, clipped onto the slip disk
by the first segment if outside, and is cycled over the period.  A cycle
without slip is periodic (stick is exact and linear): the force keeps that
start, which for a stuck contact is ``k (u - U_0)`` (zero mean, the
describing-function convention).  A cycle with slip is repeated until the
state at the period start repeats to ``1e-12 max F`` (after the second cycle
Newton's method on the 2D fixed point of the period map accelerates the
geometric convergence of the force direction).  When the contact slips, the
periodic state is an attracting fixed point and is independent of the start.

Analytic Jacobian: each segment update is differentiated with respect to its
start force and its displacement increment (``oscillator._mhb_kernels.seg_iso_d``,
``seg_aniso_d``), chained over the samples, and through the periodic steady
state by the implicit function theorem, ``ds/dU = (I - dP/ds)^{-1} dP/dU``
(slipping), or along the cycles from the mean-free start (stuck), then
projected on the harmonics.

Time-varying normal load: the slip limit of the segment ending at sample
``j`` is ``mu n(theta_j)`` (its end value, so that a slipping contact has
``|f| = mu n`` at the samples; the contact library's segment update applies
a drop of the limit as an instantaneous radial return); the force is zero at every sample with
``n(theta_j) <= 0`` (separation), and when ``n`` crosses zero upwards inside
a segment the contact restarts from ``f = 0`` at the (linearly
interpolated) crossing, so that the events are located to second order.
The normal load is given, not an unknown.

Frequency is followed by the pseudo-arclength continuation of
:mod:`oscillator.continuation`, exactly as the single-term path; results are
:class:`MHBResult` (an :class:`oscillator.FRFResult`) of :class:`MHBPoint`
(an :class:`oscillator.HBPoint`: fundamental amplitudes, phases, ellipse,
regime, ...) plus the harmonic content.

:func:`time_integrate_contacts` integrates the same model directly
(central differences, the contact updates above per step, run until
periodic): the arbiter for several contacts, anisotropic ``k`` and
time-varying normal loads.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, List

import numpy as np
from scipy.optimize import brentq

from contact import Contact2D, FrictionInputError
from contact._validation import check_scalar

from . import _mhb_kernels as K
from .continuation import Branch, newton, tangent, trace_branch
from .ellipse import decompose_ellipse
from .harmonic_balance import FRFResult, HBPoint, Peak
from .modal import ContactSpec, ModalSystem
from .modal_io import ModalContact, check_contacts

__all__ = [
    "MHBPoint",
    "MHBResult",
    "ContactsTimeIntResult",
    "multi_harmonic_balance",
    "mhb_point",
    "aft_forces",
    "time_integrate_contacts",
    "resolve_contacts",
]


# --------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------


@dataclass
class MHBPoint(HBPoint):
    """One multi-harmonic balance solution: :class:`HBPoint` plus the harmonic content.

    The :class:`HBPoint` fields describe contact 0 and the fundamental
    (``X, Y``, ``amp_x`` = ``|X_1|``, ellipse ``a, b``, ``contact_force`` its
    fundamental, ``modal_amplitudes`` the modal fundamental);
    ``energy_per_cycle`` is the friction dissipation of all contacts over all
    harmonics, ``pi sum_h h Im(conj(U_h) . F_h)`` [J].

    Attributes
    ----------
    harmonics : ndarray, complex, shape (H + 1, 2C)
        Contact displacement harmonics ``U_h`` [m] (``U_0`` real), columns
        ``(x_0, y_0, x_1, y_1, ...)`` per contact.
    force_harmonics : ndarray, complex, shape (H + 1, 2C)
        Contact force harmonics (on the ground) [N].
    modal_harmonics : ndarray, complex, shape (H + 1, N)
        Modal harmonics ``q_h`` [m].
    amp_x_p2p, amp_y_p2p : float
        Half the peak-to-peak excursion of contact 0's ``x``, ``y`` [m].
    contact_regimes : list of str
        ``"free"``, ``"stuck"``, ``"stick-slip"``, ``"slip"`` or
        ``"separating"`` (some samples separated) per contact.
    aft_cycles : int
        Largest number of contact cycles needed for the periodic state.
    """

    harmonics: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    force_harmonics: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    modal_harmonics: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    amp_x_p2p: float = 0.0
    amp_y_p2p: float = 0.0
    contact_regimes: list = field(default_factory=list)
    aft_cycles: int = 0

    def harmonic_amplitudes(self, coordinate: int = 0) -> np.ndarray:
        """``|U_h|`` [m], ``h = 0..H``, of contact coordinate ``coordinate`` (0: x of contact 0)."""
        return np.abs(self.harmonics[:, coordinate])


@dataclass
class MHBResult(FRFResult):
    """Frequency response by multi-harmonic balance: :class:`FRFResult` plus.

    Attributes
    ----------
    harmonics : int
        ``H``.
    samples : int
        AFT samples per period ``S``.
    contacts : list of ModalContact
    """

    harmonics: int = 1
    samples: int = 0
    contacts: list = field(default_factory=list, repr=False)

    def harmonic_amplitudes(self, coordinate: int = 0) -> np.ndarray:
        """``|U_h|`` per point, shape (P, H + 1) [m]."""
        return np.array([p.harmonic_amplitudes(coordinate) for p in self.points])

    def to_dict(self, grid_only: bool = True) -> dict:
        """The single-term ``frf --json`` fields plus ``"harmonics"`` and the harmonic content."""
        d = super().to_dict(grid_only)
        pts = [p for p in self.points if p.on_grid or not grid_only]
        d["harmonics"] = self.harmonics
        d["samples"] = self.samples
        d["harmonic_amp_x"] = [p.harmonic_amplitudes(0).tolist() for p in pts]
        d["harmonic_amp_y"] = [p.harmonic_amplitudes(1).tolist() for p in pts]
        d["amp_x_p2p"] = [p.amp_x_p2p for p in pts]
        d["energy_per_cycle"] = [p.energy_per_cycle for p in pts]
        d["contact_regimes"] = [p.contact_regimes for p in pts]
        return d


# --------------------------------------------------------------------------
# contacts
# --------------------------------------------------------------------------


def resolve_contacts(system: ModalSystem, contacts: Any) -> List[ModalContact]:
    """The contact list of a problem.

    ``contacts`` may be ``None`` (the system's ``contacts``), a
    :class:`ModalContact` or a sequence of them, or anything
    :func:`oscillator.resolve_contact` accepts (a normal load ``n >= 0`` [N],
    ``"stuck"``, a :class:`contact.Contact2D` or :class:`ContactSpec`): then
    one contact at the system's ``mode_shape``.  A normal load may also be
    harmonics ``(n0, N_1, ...)`` or ``{"mean": ..., "harmonics": ...}``.
    """
    if not isinstance(system, ModalSystem):
        raise FrictionInputError(f"`system` must be a ModalSystem, got {type(system).__name__}")
    if contacts is None:
        if not system.contacts:
            raise FrictionInputError("`contacts` must be given (the system defines none)")
        return list(system.contacts)
    if isinstance(contacts, ModalContact):
        return check_contacts(system, [contacts])
    if isinstance(contacts, (list, tuple)) and contacts and all(isinstance(c, ModalContact) for c in contacts):
        return check_contacts(system, list(contacts))
    if isinstance(contacts, Contact2D):
        return [ModalContact(system.mode_shape, contacts.k, contacts.mu, contacts.normal_load)]
    if isinstance(contacts, ContactSpec):
        nl = "stuck" if contacts.stuck else contacts.normal_load
        return [ModalContact(system.mode_shape, contacts.k, contacts.mu, nl)]
    if isinstance(contacts, (list, tuple)) and contacts and any(isinstance(c, ModalContact) for c in contacts):
        bad = next(i for i, c in enumerate(contacts) if not isinstance(c, ModalContact))
        raise FrictionInputError(f"`contacts[{bad}]` must be a ModalContact, got {type(contacts[bad]).__name__}")
    return [ModalContact(system.mode_shape, system.contact_stiffness, system.mu, contacts)]


def _kpar(k: np.ndarray) -> np.ndarray:
    kxx, kxy, kyy = float(k[0, 0]), float(k[0, 1]), float(k[1, 1])
    th = 0.5 * math.atan2(2.0 * kxy, kxx - kyy)
    c, s = math.cos(th), math.sin(th)
    k1 = c * c * kxx + 2.0 * c * s * kxy + s * s * kyy
    k2 = s * s * kxx - 2.0 * c * s * kxy + c * c * kyy
    return np.array([kxx, kxx, kxy, kyy, c, s, k1, k2])


def _check_int(name: str, v, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < minimum:
        raise FrictionInputError(f"`{name}` must be an integer >= {minimum}, got {v!r}")
    return int(v)


class _AFT:
    """AFT data of a contact list: kinds, stiffness parameters, slip limits, bases."""

    def __init__(self, contacts: List[ModalContact], H: int, S: int, tol: float = 1e-12,
                 max_cycles: int = 200):
        self.contacts = contacts
        self.H = H
        self.S = S
        self.M = M = 2 * H + 1
        C = len(contacts)
        self.C = C
        th = 2.0 * math.pi * np.arange(S) / S
        T = np.empty((S, M))
        T[:, 0] = 1.0
        for h in range(1, H + 1):
            T[:, 2 * h - 1] = np.cos(h * th)
            T[:, 2 * h] = -np.sin(h * th)
        self.T = T
        W = T * (2.0 / S)
        W[:, 0] = 1.0 / S
        self.W = np.ascontiguousarray(W)
        self.theta = th
        self.kind = np.empty(C, dtype=np.int64)
        self.kpar = np.empty((C, 8))
        self.sub = np.empty(C, dtype=np.int64)
        self.Fs = np.zeros((C, S))
        self.Fm = np.zeros((C, S))
        self.Lam = np.full((C, S), -1.0)
        self.us = np.ones(2 * C)
        for c, ct in enumerate(contacts):
            self.kpar[c] = _kpar(ct.k)
            self.sub[c] = ct.substeps
            if ct.stuck:
                self.kind[c] = K.STUCK
                continue
            K.slip_limits(np.ascontiguousarray(ct.normal_load, dtype=complex), float(ct.mu), S,
                          self.Fs[c], self.Fm[c], self.Lam[c])
            Fs = self.Fs[c]
            if not np.any(Fs > 0.0):
                self.kind[c] = K.FREE
                continue
            self.kind[c] = K.ISO if ct.isotropic else K.ANISO
            # dimensionless unknowns u_bar = k u / (mu n) (the paper's, with the
            # largest eigenvalue of k and the mean slip limit)
            kmax = float(np.max(np.linalg.eigvalsh(ct.k)))
            self.us[2 * c:2 * c + 2] = kmax / float(np.mean(Fs))
        self.tol = tol
        self.max_cycles = max_cycles
        self.fhat = np.empty((C, 2, M))
        self.dF = np.empty((C, 2 * M, 2 * M))
        self.fout = np.empty((C, S, 2))
        self.info = np.empty((C, 8))

    def __call__(self, U: np.ndarray, want_jac: bool = True):
        """``U`` (C, 2, M) [m] -> ``fhat`` (C, 2, M) [N], ``dF`` (C, 2M, 2M) (internal buffers)."""
        K.aft_eval(np.ascontiguousarray(U), self.T, self.W, self.Fs, self.Fm, self.Lam, self.kind, self.kpar, self.sub,
                   self.tol, self.max_cycles, want_jac, self.fhat, self.dF, self.fout, self.info)
        return self.fhat, self.dF

    def regimes(self) -> List[str]:
        out = []
        for c in range(self.C):
            kd = self.kind[c]
            if kd == K.FREE:
                out.append("free")
            elif kd == K.STUCK:
                out.append("stuck")
            else:
                nsl, nsep = self.info[c, 5], self.info[c, 6]
                if nsep > 0:
                    out.append("separating")
                elif nsl == 0:
                    out.append("stuck")
                elif nsl >= self.S:
                    out.append("slip")
                else:
                    out.append("stick-slip")
        return out


def aft_forces(contact: ModalContact, u_harmonics, *, samples: int = 256, jacobian: bool = False):
    """AFT of one contact: force harmonics for displacement harmonics.

    Parameters
    ----------
    contact : ModalContact
        (its ``mode_shape`` is not used).
    u_harmonics : array_like, complex, shape (H + 1, 2)
        ``U_h`` of ``(x, y)`` [m], ``u(theta) = U_0 + Re sum_h U_h e^{i h theta}``
        (``Im U_0`` ignored).
    samples : int
        Samples per period ``S``.
    jacobian : bool
        Also return ``d F / d U`` in the real layout
        ``[U_0, Re U_1, Im U_1, ..., Im U_H]`` per coordinate, shape
        (2(2H+1), 2(2H+1)) [N/m].

    Returns
    -------
    F : ndarray, complex, shape (H + 1, 2)
        Force harmonics (force on the ground) [N].
    f : ndarray, shape (S, 2)
        Force samples of the periodic cycle at ``theta_j = 2 pi j / S`` [N].
    info : dict
        ``cycles``, ``converged``, ``slipping``, ``regime``.
    dF : ndarray (only with ``jacobian``)
    """
    if not isinstance(contact, ModalContact):
        raise FrictionInputError(f"`contact` must be a ModalContact, got {type(contact).__name__}")
    Uh = np.asarray(u_harmonics, dtype=complex)
    if Uh.ndim != 2 or Uh.shape[1] != 2 or Uh.shape[0] < 2:
        raise FrictionInputError(f"`u_harmonics` must have shape (H + 1, 2) with H >= 1, got {Uh.shape}")
    H = Uh.shape[0] - 1
    S = _check_int("samples", samples, 4 * H + 4)
    aft = _AFT([contact], H, S)
    U = _pack(Uh[None], H)
    fhat, dF = aft(U)
    F = _unpack(fhat[0], H)
    info = {"cycles": int(aft.info[0, 0]), "converged": bool(aft.info[0, 1] > 0.5),
            "slipping": bool(aft.info[0, 2] > 0.5), "regime": aft.regimes()[0]}
    if jacobian:
        return F, aft.fout[0].copy(), info, dF[0].copy()
    return F, aft.fout[0].copy(), info


def _pack(Uh: np.ndarray, H: int) -> np.ndarray:
    """complex (C, H+1, 2) -> real (C, 2, M)."""
    C = Uh.shape[0]
    U = np.empty((C, 2, 2 * H + 1))
    U[:, :, 0] = Uh[:, 0, :].real
    for h in range(1, H + 1):
        U[:, :, 2 * h - 1] = Uh[:, h, :].real
        U[:, :, 2 * h] = Uh[:, h, :].imag
    return U


def _unpack(U: np.ndarray, H: int) -> np.ndarray:
    """real (..., M) -> complex (H+1, ...) along the last axis."""
    out = np.empty((H + 1,) + U.shape[:-1], dtype=complex)
    out[0] = U[..., 0]
    for h in range(1, H + 1):
        out[h] = U[..., 2 * h - 1] + 1j * U[..., 2 * h]
    return out


# --------------------------------------------------------------------------
# the condensed problem
# --------------------------------------------------------------------------


class _MHBProblem:
    """Residual/Jacobian of the condensed MHB; ``x = (us * U (P*M), f_hz)``."""

    def __init__(self, system: ModalSystem, contacts: List[ModalContact], H: int, S: int,
                 aft_tol: float = 1e-12):
        self.system = system
        self.contacts = contacts
        self.H = H
        self.S = S
        self.M = 2 * H + 1
        self.C = len(contacts)
        self.P = 2 * self.C
        self.n = self.P * self.M
        self.aft = _AFT(contacts, H, S, aft_tol)
        self.us = self.aft.us
        self.Phi = np.ascontiguousarray(np.column_stack([c.mode_shape for c in contacts]))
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
        self.linear_only = bool(np.all((self.aft.kind == K.FREE) | (self.aft.kind == K.STUCK)))

    def linear(self, f_hz: float):
        om = 2.0 * math.pi * f_hz
        if om != self._om:
            K.mhb_linear(om, self.H, self.mass, self.wr, self.zeta, self.Phi, self.qre, self.qim,
                         self.G, self.dG, self.ul, self.dul)
            self._om = om

    def U_of(self, x: np.ndarray) -> np.ndarray:
        return (x[:self.n].reshape(self.P, self.M) / self.us[:, None]).reshape(self.C, 2, self.M)

    def __call__(self, x: np.ndarray):
        self.nev += 1
        self.linear(float(x[-1]))
        fhat, dF = self.aft(self.U_of(x))
        R = np.empty(self.n)
        J = np.empty((self.n, self.n + 1))
        K.mhb_assemble(x, self.us, self.H, self.G, self.dG, self.ul, self.dul,
                       fhat.reshape(self.P, self.M), dF, R, J)
        J[:, self.n] *= 2.0 * math.pi  # d/df_hz
        return R, J

    # ------------------------------------------------------------- helpers
    def x_of(self, Uh: np.ndarray, f_hz: float) -> np.ndarray:
        """complex harmonics (H+1, P) [m] -> x."""
        U = np.zeros((self.P, self.M))
        hmax = min(Uh.shape[0] - 1, self.H)
        U[:, 0] = Uh[0].real
        for h in range(1, hmax + 1):
            U[:, 2 * h - 1] = Uh[h].real
            U[:, 2 * h] = Uh[h].imag
        return np.append((U * self.us[:, None]).ravel(), f_hz)

    def guess(self, f_hz: float, which: str) -> np.ndarray:
        """Linear response (fundamental) with every friction contact stuck or free."""
        s = self.system
        Kc = np.zeros((self.P, self.P))
        for c, ct in enumerate(self.contacts):
            if self.aft.kind[c] == K.STUCK or (which == "stuck" and self.aft.kind[c] != K.FREE):
                Kc[2 * c:2 * c + 2, 2 * c:2 * c + 2] = ct.k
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
            cycles = int(np.max(self.aft.info[:, 0])) if self.C else 0
            Uh = _unpack(U.reshape(self.P, self.M), self.H)      # (H+1, P)
            Fh = _unpack(fhat.reshape(self.P, self.M), self.H)   # (H+1, P)
            w = 2.0 * math.pi * f_hz
            hs = np.arange(self.H + 1)[:, None]
            D = s.mass * (s.omega ** 2 - (hs * w) ** 2 + 2j * s.damping_ratio * s.omega * hs * w)
            rhs = -Fh @ self.Phi.T
            rhs[1] += s.modal_force
            qh = rhs / D
            energy = float(math.pi * np.sum(hs * np.imag(np.conj(Uh) * Fh)))
            X, Y = complex(Uh[1, 0]), complex(Uh[1, 1])
            el = decompose_ellipse(np.array([X, Y]))
            a, b = float(el.a), float(el.b)
            kd = self.aft.kind[0]
            if kd == K.FREE:
                abar = bbar = math.inf
            elif kd == K.STUCK:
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
                aft_cycles=cycles))
        return out

    def point(self, x, residual, iterations, success, on_grid) -> MHBPoint:
        return self.points(x[None, :], residual, iterations, success, on_grid)[0]


def _start(prob: _MHBProblem, f0: float, tol: float, initial=None):
    guesses = []
    if initial is not None:
        guesses.append(_initial_x(prob, initial, f0))
    guesses += [prob.guess(f0, "stuck"), prob.guess(f0, "free")]
    g = prob.guess(f0, "stuck")
    amax = float(np.max(np.abs(g[:-1]))) if g.size > 1 else 0.0
    if amax > 0 and not prob.linear_only:
        h = g.copy()
        h[:-1] *= 3.0 / amax
        guesses.append(h)
    best = None
    for gx in guesses:
        r = newton(prob, gx, tol=tol, maxit=40)
        if r.success:
            return r
        if best is None or r.residual < best.residual:
            best = r
    return best


def _initial_x(prob: _MHBProblem, initial, f0: float) -> np.ndarray:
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
    H = _check_int("harmonics", harmonics, 1)
    S = _check_int("samples", samples, 4 * H + 4)
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    return _MHBProblem(system, cts, H, S, aft_tol), tol


def mhb_point(system: ModalSystem, contacts: Any, freq_hz: float, *, harmonics: int = 5,
              samples: int = 256, initial=None, tol: float = 1e-10) -> MHBPoint:
    """Multi-harmonic balance at a single frequency (Newton from linear guesses).

    Parameters as :func:`multi_harmonic_balance`; ``initial`` may be an
    :class:`HBPoint`/:class:`MHBPoint`, or complex contact-displacement
    harmonics ``(H + 1, 2C)`` or fundamentals ``(2C,)`` [m].
    """
    prob, tol = _setup(system, contacts, harmonics, samples, tol)
    f0 = check_scalar("freq_hz", freq_hz, minimum=0.0, strict=True)
    r = _start(prob, f0, tol, initial)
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
    f = np.asarray(freqs_hz, dtype=float).ravel()
    if f.size < 1 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise FrictionInputError(f"`freqs_hz` must be finite, > 0 and non-empty, got {freqs_hz!r}")
    if f.size > 1 and np.any(np.diff(f) <= 0):
        raise FrictionInputError("`freqs_hz` must be strictly increasing")
    if prob.linear_only:
        tol = min(tol, 1e-14)
    label = _label(prob.contacts)
    extra = dict(harmonics=prob.H, samples=prob.S, contacts=prob.contacts)
    r0 = _start(prob, float(f[0]), tol, initial)
    if not r0.success:
        pts = [prob.point(r0.x, r0.residual, r0.iterations, False, True)]
        return MHBResult(label, pts, [], [], False, f"no solution found at {f[0]!r} Hz: {r0.message}",
                         "aft", time.perf_counter() - t0, **extra)
    if f.size == 1:
        pts = [prob.point(r0.x, r0.residual, r0.iterations, True, True)]
        return MHBResult(label, pts, [], [], True, "single frequency", "aft",
                         time.perf_counter() - t0, **extra)
    n = prob.n

    def yscale(x):
        return 0.05 * max(float(np.linalg.norm(x[:n])), 1e-300)

    br = trace_branch(prob, r0.x, f, y_scale=yscale, tol=tol)
    pts = prob.points(np.array([p.x for p in br.points]), [p.residual for p in br.points],
                      [p.iterations for p in br.points], True, [p.on_grid for p in br.points])
    reached = {p.grid_index for p in br.points if p.on_grid}
    missing = [i for i in range(f.size) if i not in reached]
    folds = []
    for i in br.folds:
        if 0 < i < len(br.points):
            folds.append(float(0.5 * (br.points[i - 1].x[-1] + br.points[i].x[-1])))
    peaks = _peaks(prob, br, tol, refine_peaks)
    ok = br.success and not missing
    msg = br.message
    if missing:
        msg += f"; {len(missing)} requested frequencies not reached (first {f[missing[0]]!r} Hz)"
    return MHBResult(label, pts, peaks, folds, ok, msg, "aft", time.perf_counter() - t0, **extra)


# --------------------------------------------------------------------------
# peaks (as harmonic_balance._peaks, on the fundamental of contact 0's x)
# --------------------------------------------------------------------------


def _amp2(x):
    return x[1] * x[1] + x[2] * x[2]


def _peaks(prob: _MHBProblem, br: Branch, tol: float, refine: bool) -> List[Peak]:
    P = br.points
    A = np.array([_amp2(p.x) for p in P])
    out: List[Peak] = []
    n = len(P)
    for i in range(1, n - 1):
        if not (A[i] > A[i - 1] and A[i] >= A[i + 1]):
            continue
        x = P[i].x
        refined = False
        if refine:
            xr = _refine_peak(prob, P[i - 1], P[i + 1], tol)
            if xr is not None and _amp2(xr) >= A[i] * (1.0 - 1e-12):
                x = xr
                refined = True
        pt = prob.point(x, 0.0, 0, True, False)
        out.append(Peak(pt.freq_hz, pt.amp_x, pt.amp_y, pt.aspect_ratio, pt.a_bar, pt.b_bar,
                        pt.regime, refined))
    return out


def _refine_peak(prob: _MHBProblem, p0, p1, tol: float):
    """Zero of ``d|X_1|^2/ds`` along the branch between two points (Brent)."""
    s = p0.sigma
    c = p0.t / s
    x0 = p0.x
    s_end = float(c @ (p1.x - x0))
    if not s_end > 0:
        return None
    cache = {}

    def solve(sig):
        w = sig / s_end
        guess = (1.0 - w) * x0 + w * p1.x
        r = newton(prob, guess, constraint=c, target=float(c @ x0 + sig), tol=tol, maxit=20)
        if not r.success:
            raise RuntimeError(r.message)
        t = tangent(r.J, s, p0.t)
        dx = t * s
        cache[sig] = r.x
        return 2.0 * (r.x[1] * dx[1] + r.x[2] * dx[2])

    try:
        g0 = solve(0.0)
        g1 = solve(s_end)
        if not (g0 > 0 > g1):
            return None
        sig = brentq(solve, 0.0, s_end, xtol=1e-13 * max(1.0, s_end), rtol=1e-12, maxiter=60)
    except (RuntimeError, ValueError):
        return None
    if sig not in cache:
        solve(sig)
    return cache[sig]


# --------------------------------------------------------------------------
# direct time integration of the same model
# --------------------------------------------------------------------------


@dataclass
class ContactsTimeIntResult:
    """Steady periodic response of :func:`time_integrate_contacts`.

    Attributes
    ----------
    freq_hz : float
    X, Y, amp_x, amp_y
        Fundamental of contact 0's ``x``, ``y`` over the last period [m].
    amp_x_p2p, amp_y_p2p : float
        Half the peak-to-peak excursions [m].
    harmonics : ndarray, complex, shape (Hmax + 1, 2C)
        Harmonics of the contact displacements over the last period [m]
        (``Hmax = steps_per_period // 2 - 1``, capped at 50).
    force_harmonics : ndarray, complex, shape (Hmax + 1, 2C)
    t : (M,) ; q : (M, N) ; u : (M, 2C) ; f : (M, C, 2)
        Last period [s], [m], [m], [N].
    cycles : int
    periodicity_residual, residual_estimate : float
    success : bool
    message : str
    elapsed : float [s]
    state : ndarray (pass as ``initial`` to continue)
    """

    freq_hz: float
    X: complex
    Y: complex
    amp_x: float
    amp_y: float
    amp_x_p2p: float
    amp_y_p2p: float
    harmonics: np.ndarray = field(repr=False)
    force_harmonics: np.ndarray = field(repr=False)
    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    f: np.ndarray = field(repr=False)
    cycles: int = 0
    periodicity_residual: float = math.nan
    residual_estimate: float = math.nan
    success: bool = False
    message: str = ""
    elapsed: float = 0.0
    state: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]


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
        As :func:`multi_harmonic_balance`.
    freq_hz : float
    steps_per_period : int
    tol, min_periods, max_periods
        Periodicity criterion (Poincare residual and its geometric
        extrapolation below ``tol``, relative).
    initial : None, ContactsTimeIntResult, MHBPoint or state array
        ``None``: at rest with unloaded contacts.  An :class:`MHBPoint`:
        its modal harmonics at ``t = 0, -h`` and its contact forces at
        ``-h`` (projected onto the slip disks).

    Returns
    -------
    ContactsTimeIntResult
    """
    cts = resolve_contacts(system, contacts)
    f0 = check_scalar("freq_hz", freq_hz, minimum=0.0, strict=True)
    nper = _check_int("steps_per_period", steps_per_period, 8)
    min_p = _check_int("min_periods", min_periods, 2)
    max_p = _check_int("max_periods", max_periods, min_p)
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    N = system.n_modes
    C = len(cts)
    h = 1.0 / (f0 * nper)
    wr = system.omega
    z = system.damping_ratio
    m = system.mass
    d = 1.0 + z * wr * h
    A = (2.0 - (wr * h) ** 2) / d
    B = (1.0 - z * wr * h) / d
    Cc = h * h / (m * d)
    Phi = np.ascontiguousarray(np.column_stack([c.mode_shape for c in cts]))
    Kc = np.zeros((2 * C, 2 * C))
    for c, ct in enumerate(cts):
        Kc[2 * c:2 * c + 2, 2 * c:2 * c + 2] = ct.k
    Kst = np.diag(m * wr ** 2) + Phi @ Kc @ Phi.T
    ms = 1.0 / np.sqrt(m)
    wmax = math.sqrt(max(float(np.max(np.linalg.eigvalsh(ms[:, None] * Kst * ms[None, :]))), 0.0))
    omega = 2.0 * math.pi * f0
    if wmax * h > 1.0:
        raise FrictionInputError(
            f"`steps_per_period` must be >= {math.ceil(wmax / f0)} for a stable and accurate step at "
            f"{f0!r} Hz (omega_max * h <= 1), got {nper}")
    kind = np.empty(C, dtype=np.int64)
    kpar = np.empty((C, 8))
    sub = np.empty(C, dtype=np.int64)
    mu = np.empty(C)
    hn = max([1] + [0 if ct.stuck else ct.normal_load.size for ct in cts])
    nload = np.zeros((C, hn), dtype=complex)
    for c, ct in enumerate(cts):
        kpar[c] = _kpar(ct.k)
        sub[c] = ct.substeps
        mu[c] = ct.mu
        if ct.stuck:
            kind[c] = K.STUCK
        else:
            nload[c, :ct.normal_load.size] = ct.normal_load
            Fs = ct.slip_limit(np.linspace(0, 2 * math.pi, 64, endpoint=False))
            kind[c] = K.FREE if not np.any(Fs > 0) and np.all(nload[c, 1:] == 0) else (
                K.ISO if ct.isotropic else K.ANISO)
    Q = system.modal_force
    state = _ti_initial(system, cts, initial, omega, h, N, C)
    traj_q = np.empty((nper, N))
    traj_f = np.empty((nper, C, 2))
    stats = np.zeros(4)
    hist = np.zeros(max_p)
    t0 = time.perf_counter()
    K.ti_run(A, B, Cc, Phi, np.ascontiguousarray(Q.real), np.ascontiguousarray(Q.imag), omega, h,
             kind, kpar, sub, mu, nload, nper, min_p, max_p, tol, state, traj_q, traj_f, stats, hist)
    elapsed = time.perf_counter() - t0
    u = traj_q @ Phi
    Hmax = min(nper // 2 - 1, 50)
    spec_u = np.fft.rfft(u, axis=0) / nper
    spec_f = np.fft.rfft(traj_f.reshape(nper, 2 * C), axis=0) / nper
    Uh = spec_u[:Hmax + 1].copy()
    Uh[1:] *= 2.0
    Fh = spec_f[:Hmax + 1].copy()
    Fh[1:] *= 2.0
    # rfft uses e^{-i...}: U_h = 2/M sum u_j e^{-i h th_j}, which is our convention
    X, Y = complex(Uh[1, 0]), complex(Uh[1, 1])
    periods = int(stats[0])
    conv = bool(stats[2] > 0.5)
    msg = (f"periodic after {periods} periods (residual {stats[1]:.2e})" if conv else
           f"not periodic after {periods} periods: residual {stats[1]:.2e}, estimate {stats[3]:.2e}")
    return ContactsTimeIntResult(
        freq_hz=f0, X=X, Y=Y, amp_x=abs(X), amp_y=abs(Y),
        amp_x_p2p=0.5 * float(u[:, 0].max() - u[:, 0].min()),
        amp_y_p2p=0.5 * float(u[:, 1].max() - u[:, 1].min()),
        harmonics=Uh, force_harmonics=Fh, t=np.arange(nper) * h, q=traj_q, u=u, f=traj_f,
        cycles=periods, periodicity_residual=float(stats[1]), residual_estimate=float(stats[3]),
        success=conv, message=msg, elapsed=elapsed, state=state)


def _ti_initial(system, cts, initial, omega, h, N, C) -> np.ndarray:
    size = 2 * N + 4 * C
    state = np.zeros(size)
    if initial is None:
        return state
    if isinstance(initial, ContactsTimeIntResult):
        initial = initial.state
    if isinstance(initial, MHBPoint):
        qh = initial.modal_harmonics
        Fh = initial.force_harmonics
        hs = np.arange(qh.shape[0])

        def at(Z, t):
            ph = np.exp(1j * hs * omega * t)[:, None]
            return Z[0].real + np.real(np.sum(Z[1:] * ph[1:], axis=0))

        state[:N] = at(qh, 0.0)
        state[N:2 * N] = at(qh, -h)
        fm = at(Fh, -h)
        um = state[N:2 * N] @ np.column_stack([c.mode_shape for c in cts])
        for c, ct in enumerate(cts):
            o = 2 * N + 4 * c
            fc = fm[2 * c:2 * c + 2].copy()
            if not ct.stuck:
                F = float(ct.slip_limit(np.array([-omega * h]))[0])
                nf = math.hypot(*fc)
                if F <= 0:
                    fc[:] = 0.0
                elif nf > F:
                    fc *= F / nf
            state[o:o + 2] = fc
            state[o + 2:o + 4] = um[2 * c:2 * c + 2]
        return state
    arr = np.asarray(initial, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise FrictionInputError(f"`initial` must be None, an MHBPoint, a ContactsTimeIntResult or a "
                                 f"finite state of shape ({size},), got shape {arr.shape}")
    return arr.copy()
