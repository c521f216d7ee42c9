"""Nonlinear modes of friction-damped structures: the extended periodic motion concept (EPMC).

Krack (2015): the autonomous system (no excitation) with an artificial
negative mass-proportional damping ``-xi M q'`` that makes the damped motion
periodic,

.. math::

    m_r (\\ddot q_r + (2 \\zeta_r \\omega_r - \\xi) \\dot q_r + \\omega_r^2 q_r)
    + \\sum_c \\boldsymbol\\phi_{cr}^T \\mathbf f_c(\\boldsymbol\\Phi^T \\mathbf q) = 0 ,

solved by multi-harmonic balance in modal space (harmonics ``h = 0..H`` of the
unknown ``omega``, the exact 2D/3D contact laws by AFT with their analytic
Jacobian, :class:`oscillator.balance.aft.AFT`, every contact of the model):

.. math::

    \\mathbf D_h(\\omega, \\xi) \\mathbf q_h + \\boldsymbol\\Phi \\mathbf F_h(\\boldsymbol\\Phi^T\\mathbf q) = 0,\\qquad
    D_{h,r} = m_r(\\omega_r^2 - h^2\\omega^2) + i h \\omega m_r (2\\zeta_r\\omega_r - \\xi) .

Unknowns: the modal harmonics ``q`` (``N (2H + 1)``) but the fundamental of
the followed mode ``K``, whose cosine is the modal amplitude ``a`` (the
continuation parameter, followed in ``log a``) and whose sine is zero (the
phase normalisation), plus ``omega`` and ``xi`` in their two slots.  The modal
damping ratio is ``D = xi / (2 omega)``; ``xi`` injects per cycle the energy the
viscous damping and the contacts dissipate.

``D`` is the decay rate of the free motion for a linear mode (``-xi M q'`` is the
``-2 sigma M p'`` of ``q = e^{-sigma t} p``), not with contacts: the free decay
follows the slow-flow energy balance, ``-d(ln a)/dt = omega D_E`` with
``D_E = E_diss / (2 pi dE/d(ln a))`` and ``E`` the orbit's mechanical energy
(:func:`oscillator.balance.orbit_energy.orbit_energy`), reported per point as
``decay_damping_ratio`` (measured against time integration: ``docs/nlmode.md``,
"Damping of the free decay").

Scaling (as :class:`oscillator.balance.mhb_problem.ModalMHBProblem`): ``x[r M + m]
= s_r q[r, m]`` with ``s_r`` the power of two nearest the dimensionless contact
displacement per unit ``q_r``; the residual of mode ``r`` is ``s_r R_r / k_r``,
``k_r`` the stuck modal stiffness, so that it is a dimensionless contact
displacement as in the forced balance (the receptance form ``q - Lambda F`` of the
forced problem has a pole at the linear mode; the dynamic-stiffness form has none).
``omega`` and ``xi`` are kept as ``omega / omega_s`` and ``xi / omega_s``
(``omega_s`` the stuck linear frequency of mode ``K``).

Start: the stuck linear mode (every friction contact stuck, 3D contacts at the
static preloaded state with their normal spring closed) that continues the free
mode ``K`` (:func:`stuck_mode`), at an amplitude deep in stick, below the
requested range; pseudo-arclength continuation
(:func:`oscillator.balance.continuation.trace_branch`) in ``log a`` through the
requested amplitudes.  ``docs/nlmode.md``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, List, Optional

import numpy as np

from contact._law_jac_kernels import FREE, STUCK
from contact.validation import FrictionInputError, check_int, check_scalar

from ..model.contacts import ModalContact, resolve_contacts
from ..model.system import ModalSystem
from .mhb_problem import contact_shapes, linear_contact_stiffness, modal_scales, modal_stiffness
from .aft import AFT, ISO3, unpack_harmonics
from .continuation import trace_branch
from .describing import DFProvider
from .df_forces import DFForces
from .frf import check_mhb_memory, cycle_energy
from .orbit_energy import orbit_energy
from .results import point_columns

__all__ = ["NonlinearMode", "NonlinearModePoint", "EPMCProblem", "DFForces", "METHODS", "nonlinear_mode",
           "stuck_mode"]

#: the contact-force evaluations of :func:`nonlinear_mode`
METHODS = ("aft", "df")


@dataclass
class NonlinearModePoint:
    """One point of a nonlinear mode (a backbone point).

    Attributes
    ----------
    modal_amplitude : float
        Fundamental of the followed modal coordinate ``q_K`` [m] (``u = Phi^T q``), phase 0.
    freq_hz, damping_ratio, xi : float
        Frequency [Hz], modal damping ratio ``D = xi / (2 omega)``, artificial damping [1/s].
    energy_per_cycle, friction_energy_per_cycle : float
        Energy dissipated per cycle [J] (viscous plus contacts: what ``-xi M q'`` injects,
        ``pi omega xi sum_h h^2 m_r |q_rh|^2``), and the contacts' share of it [J].
    modal_harmonics : ndarray, complex, shape (H + 1, N)
        ``q(t) = Re sum_h q_h e^{i h omega t}`` [m].
    harmonics, force_harmonics : ndarray, complex, shape (H + 1, dC)
        Contact displacements [m] and forces [N] (3D: the normal force ``n``, not ``n - n0``).
    harmonic_content : ndarray, shape (H + 1,)
        ``|q_K,h| / |q_K,1|``: the relative amplitude of each harmonic of ``q_K``.
    contact_regimes : list of str
        Per contact ``"stuck"``, ``"stick-slip"``, ``"slip"``, ``"separating"`` (3D
        contact open during part of the cycle), ``"free"``.
    open_fraction : list of float or None
        Per contact the fraction of the period it is open (3D), None for 2D contacts.
    residual, iterations, success
        Newton's (the residual dimensionless, as the forced balance).
    mechanical_energy : float
        Cycle mean of the mechanical energy of the motion [J]: kinetic and modal strain energy,
        the contacts' tangential springs ``f^T k^-1 f / 2`` and the 3D normal springs
        ``int_0^u_z (n - n0) du_z`` (:meth:`EPMCProblem.mechanical_energy`).
    decay_damping_ratio : float
        The damping ratio of the free decay through this point,
        ``D_E = energy_per_cycle / (2 pi dE/d(ln a))`` with ``E`` the mechanical energy and the
        derivative along the backbone: the slow-flow energy balance ``dE/dt = -P`` of a free
        motion on the nonlinear mode gives ``-d(ln a)/dt = omega D_E``.  It is ``D`` when ``E``
        grows as ``a^2`` with twice the mean kinetic energy, a linear mode; a contact that
        opens or modes moving along with ``q_K`` make them differ (``docs/nlmode.md``).
    """

    modal_amplitude: float
    freq_hz: float
    damping_ratio: float
    xi: float
    energy_per_cycle: float
    friction_energy_per_cycle: float
    modal_harmonics: np.ndarray
    harmonics: np.ndarray
    force_harmonics: np.ndarray
    harmonic_content: np.ndarray
    contact_regimes: List[str]
    open_fraction: List[Optional[float]]
    residual: float
    iterations: int
    success: bool
    mechanical_energy: float = math.nan
    decay_damping_ratio: float = math.nan

    def to_dict(self) -> dict:
        """JSON-ready fields (complex harmonics as ``[re, im]`` pairs)."""
        return {
            "modal_amplitude": self.modal_amplitude, "freq_hz": self.freq_hz,
            "damping_ratio": self.damping_ratio, "xi": self.xi,
            "energy_per_cycle": self.energy_per_cycle,
            "friction_energy_per_cycle": self.friction_energy_per_cycle,
            "harmonic_content": [float(v) for v in self.harmonic_content],
            "contact_regimes": list(self.contact_regimes),
            "open_fraction": list(self.open_fraction),
            "residual": self.residual, "iterations": self.iterations, "success": self.success,
            "mechanical_energy": self.mechanical_energy, "decay_damping_ratio": self.decay_damping_ratio,
        }


@point_columns({None: "modal_amplitude freq_hz damping_ratio energy_per_cycle decay_damping_ratio"})
@dataclass
class NonlinearMode:
    """A nonlinear mode: its points at the requested modal amplitudes.

    Attributes
    ----------
    mode : int
        The followed mode ``K`` (0-based index of the model's modes).
    points : list of NonlinearModePoint
        At the requested amplitudes, increasing (those reached).
    linear_freq_hz, linear_damping_ratio : float
        The stuck linear mode (the start): its undamped frequency and the Rayleigh quotient of
        the modal damping (with non-proportional damping, contacts that couple the modes, the
        backbone's stuck limit differs by O(zeta^2)).
    success : bool
        Every requested amplitude was reached and converged.
    message : str
    harmonics, samples : int
    elapsed_s : float
    modal_amplitude, freq_hz, damping_ratio, energy_per_cycle, decay_damping_ratio : ndarray, shape (P,)
        The points' fields of these names, in point order.
    """

    mode: int
    points: List[NonlinearModePoint]
    linear_freq_hz: float
    linear_damping_ratio: float
    success: bool
    message: str
    harmonics: int
    samples: int
    elapsed_s: float = 0.0
    contacts: list = field(default_factory=list, repr=False)

    def to_dict(self) -> dict:
        """JSON-ready fields (the ``--json`` of ``frictionfmu nlmode``)."""
        return {"success": self.success, "message": self.message, "mode": self.mode,
                "harmonics": self.harmonics, "samples": self.samples,
                "linear_freq_hz": self.linear_freq_hz, "linear_damping_ratio": self.linear_damping_ratio,
                "elapsed_s": self.elapsed_s, "points": [p.to_dict() for p in self.points]}


class EPMCProblem:
    """Residual/Jacobian of the EPMC harmonic balance; ``x = (y (N M), log a)``.

    ``y[r M + m] = s_r q[r, m]`` except ``y[K M + 1] = omega / omega_s`` and
    ``y[K M + 2] = xi / omega_s`` (module docstring).
    """

    def __init__(self, system: ModalSystem, contacts: List[ModalContact], mode: int, H: int, S: int,
                 aft_tol: float = 1e-12, method: str = "aft", provider: Optional[DFProvider] = None):
        self.system = system
        self.contacts = contacts
        self.K = mode
        self.H = H
        self.S = S
        self.M = M = 2 * H + 1
        self.C = len(contacts)
        self.aft = AFT(contacts, H, S, aft_tol) if method == "aft" else DFForces(contacts, provider)
        self.d = d = self.aft.d
        self.P = d * self.C
        self.Phi = contact_shapes(contacts, d)
        self.PhiT = np.ascontiguousarray(self.Phi.T)
        self.N = N = self.Phi.shape[0]
        self.n = N * M
        self.mass = np.asarray(system.mass, dtype=float)
        self.wr = np.asarray(system.omega, dtype=float)
        self.zeta = np.asarray(system.damping_ratio, dtype=float)
        # scales: dimensionless contact displacement per unit q_r (as ModalMHBProblem's)
        self.s = modal_scales(self.Phi, self.aft.us)
        # the stuck linear system
        Kc = linear_contact_stiffness(contacts, self.aft.kind, d, "stuck")
        kfree = self.mass * self.wr ** 2
        kc = self.Phi @ Kc @ self.Phi.T
        self.kref = kfree + np.diag(kc)  # the stuck modal stiffnesses
        self.rs = self.s / self.kref  # residual row scales
        lam, V, j = stuck_mode(kfree, kc, self.mass, mode)
        if abs(V[mode, j]) < 1e-12 * np.max(np.abs(V[:, j])):
            raise FrictionInputError(f"`mode` {mode} has no stuck linear mode with a q_{mode} component")
        self.phi0 = V[:, j] / V[mode, j]
        self.om_s = math.sqrt(max(float(lam[j]), 0.0))
        if not self.om_s > 0:
            raise FrictionInputError(f"`mode` {mode}: the stuck linear frequency must be > 0, got {self.om_s}")
        c_modal = 2.0 * self.zeta * self.wr * self.mass
        self.xi_s = float(np.sum(c_modal * self.phi0 ** 2) / np.sum(self.mass * self.phi0 ** 2))
        self.iw = mode * M + 1  # slot of omega / om_s
        self.ix = mode * M + 2  # slot of xi / om_s
        self.nev = 0

    # ------------------------------------------------------------ unpacking
    def unpack(self, x: np.ndarray):
        """``x`` -> (q (N, M) [m], omega [rad/s], xi [1/s], a [m])."""
        a = math.exp(float(x[-1]))
        q = x[:self.n].reshape(self.N, self.M) / self.s[:, None]
        q[self.K, 1] = a
        q[self.K, 2] = 0.0
        return q, float(x[self.iw]) * self.om_s, float(x[self.ix]) * self.om_s, a

    def linear_x(self, a: float) -> np.ndarray:
        """The stuck linear mode at modal amplitude ``a`` as an ``x``."""
        y = np.zeros((self.N, self.M))
        y[:, 1] = self.phi0 * a * self.s
        y = y.ravel()
        y[self.iw] = 1.0
        y[self.ix] = self.xi_s / self.om_s
        return np.append(y, math.log(a))

    def y_scale(self, x: np.ndarray) -> float:
        return 0.05 * max(float(np.linalg.norm(x[:self.n])), 1e-300)

    # ------------------------------------------------------------ residual
    def __call__(self, x: np.ndarray):
        self.nev += 1
        q, om, xi, a = self.unpack(x)
        N, M, H, n, d = self.N, self.M, self.H, self.n, self.d
        U = (self.PhiT @ q).reshape(self.C, d, M)
        fhat, dF = self.aft(U)
        PF = self.Phi @ fhat.reshape(self.P, M)
        m, wr, rs = self.mass, self.wr, self.rs
        cr = 2.0 * self.zeta * wr * m - xi * m        # (N,) net damping coefficient
        R = np.empty((N, M))
        R[:, 0] = m * wr ** 2 * q[:, 0] + PF[:, 0]
        hs = np.arange(1, H + 1)
        Dr = m[:, None] * (wr[:, None] ** 2 - (hs[None, :] * om) ** 2)        # (N, H)
        Di = hs[None, :] * om * cr[:, None]                                    # (N, H)
        qr, qi = q[:, 1::2], q[:, 2::2]
        R[:, 1::2] = Dr * qr - Di * qi + PF[:, 1::2]
        R[:, 2::2] = Dr * qi + Di * qr + PF[:, 2::2]
        R *= rs[:, None]
        # Jacobian w.r.t. s_t q[t, q]: rs_r (D delta + Phi dF Phi^T) / s_t
        Kt = self._stiffness(dF).reshape(N, M, M, N)                           # [r, m, q, t]
        J = np.empty((n, n + 1))
        Jq = (Kt.transpose(0, 1, 3, 2) * (rs[:, None, None, None] / self.s[None, None, :, None]))
        Jq = Jq.reshape(n, n)
        for r in range(N):
            i0 = r * M
            f = rs[r] / self.s[r]
            Jq[i0, i0] += f * m[r] * wr[r] ** 2
            for h in range(1, H + 1):
                ir = i0 + 2 * h - 1
                dr, di = Dr[r, h - 1] * f, Di[r, h - 1] * f
                Jq[ir, ir] += dr
                Jq[ir, ir + 1] -= di
                Jq[ir + 1, ir] += di
                Jq[ir + 1, ir + 1] += dr
        J[:, :n] = Jq
        iw, ix = self.iw, self.ix
        # log a: the column of q_K1 times d q_K1 / d log a = a
        J[:, n] = Jq[:, iw] * self.s[self.K] * a
        # omega and xi (slots of q_K1's cosine and sine), times om_s
        dDr = -2.0 * m[:, None] * hs[None, :] ** 2 * om                      # dDr/dom
        dDi = hs[None, :] * cr[:, None]                                      # dDi/dom
        cw = np.zeros((N, M))
        cw[:, 1::2] = dDr * qr - dDi * qi
        cw[:, 2::2] = dDr * qi + dDi * qr
        cx = np.zeros((N, M))
        eDi = -hs[None, :] * om * m[:, None]                                 # dDi/dxi
        cx[:, 1::2] = -eDi * qi
        cx[:, 2::2] = eDi * qr
        J[:, iw] = (cw * rs[:, None]).ravel() * self.om_s
        J[:, ix] = (cx * rs[:, None]).ravel() * self.om_s
        return R.ravel(), J

    def _stiffness(self, dF: np.ndarray) -> np.ndarray:
        """``Phi dF Phi^T`` (N, M M N), layout ``[r, m, q, t]`` (as the forced modal balance)."""
        return modal_stiffness(self.Phi, self.PhiT, dF, self.d)

    # ------------------------------------------------------------ results
    def point(self, x: np.ndarray, residual: float, iterations: int, success: bool,
              direction: Optional[np.ndarray] = None) -> NonlinearModePoint:
        """The backbone point at ``x``; ``direction`` its tangent ``dx/d(ln a)`` (None: solved
        from the Jacobian at ``x``) for :attr:`NonlinearModePoint.decay_damping_ratio`."""
        q, om, xi, a = self.unpack(x)
        H, M, P = self.H, self.M, self.P
        U = (self.PhiT @ q).reshape(self.C, self.d, M)
        if direction is None:
            J = self(x)[1]
            direction = np.append(np.linalg.solve(J[:, :self.n], -J[:, self.n]), 1.0)
        slope = self.energy_slope(x, direction)
        energy, fhat = self._energy(x)  # the AFT at x: the regimes and open fraction below
        regimes = self.aft.regimes()
        opened = self.aft.open_fraction()
        qh = unpack_harmonics(q, H)                                   # (H+1, N)
        Uh = unpack_harmonics(U.reshape(P, M), H)                     # (H+1, P)
        Fh = unpack_harmonics(fhat.reshape(P, M), H)
        hs = np.arange(H + 1)
        e_fric = float(cycle_energy(Uh.ravel(), Fh.ravel(), np.repeat(hs, P))) if P else 0.0
        e_tot = float(math.pi * om * xi * np.sum((hs[:, None] ** 2) * self.mass[None, :] * np.abs(qh) ** 2))
        for c in np.flatnonzero(self.aft.kind == ISO3):
            Fh[0, self.d * c + 2] += self.contacts[c].n0
        content = np.abs(qh[:, self.K]) / a
        return NonlinearModePoint(
            modal_amplitude=a, freq_hz=om / (2.0 * math.pi), damping_ratio=xi / (2.0 * om), xi=xi,
            energy_per_cycle=e_tot, friction_energy_per_cycle=e_fric, modal_harmonics=qh,
            harmonics=Uh, force_harmonics=Fh, harmonic_content=content, contact_regimes=regimes,
            open_fraction=[float(opened[c]) if self.aft.kind[c] == ISO3 else None for c in range(self.C)],
            residual=float(residual), iterations=int(iterations), success=bool(success),
            mechanical_energy=energy, decay_damping_ratio=e_tot / (2.0 * math.pi * slope))

    def mechanical_energy(self, x: np.ndarray) -> float:
        """Cycle mean of the mechanical energy [J] of the orbit ``x``.

        Kinetic ``m_r q_r'^2 / 2`` and modal strain ``m_r omega_r^2 q_r^2 / 2`` energy, per contact
        the tangential spring's ``f^T k^-1 f / 2`` (the Jenkins element's stored energy) and, 3D,
        the normal spring's ``int_0^u_z (max(0, n0 + kn s) - n0) ds`` (the structure feels
        ``n - n0``), at the AFT's ``S`` samples with its force samples (the describing
        functions: 64 samples of their fundamental).
        """
        return self._energy(x)[0]

    def _energy(self, x: np.ndarray):
        """(:meth:`mechanical_energy`, the contact force harmonics ``fhat`` (C, d, M) at ``x``)."""
        q, om, _, _ = self.unpack(x)
        aft = self.aft
        fhat, _ = aft((self.PhiT @ q).reshape(self.C, self.d, self.M), want_jac=False)
        fs = aft.fout if isinstance(aft, AFT) else None
        return orbit_energy(q, om, self.mass, self.wr, self.PhiT, self.contacts, aft.kind, fhat, fs), fhat.copy()

    def energy_slope(self, x: np.ndarray, direction: np.ndarray, eps: float = 1e-4) -> float:
        """``dE/d(ln a)`` [J] along the backbone at ``x``: central differences of
        :meth:`mechanical_energy` over ``x +- eps direction`` (error ``O(eps^2)``), ``direction``
        the tangent ``dx/d(ln a)`` (last entry 1; nan at a fold of ``a``)."""
        if not np.all(np.isfinite(direction)):
            return math.nan
        return (self.mechanical_energy(x + eps * direction) - self.mechanical_energy(x - eps * direction)) / (
            2.0 * eps)

    def stick_amplitude(self) -> float:
        """A modal amplitude deep in stick: 1e-3 of the smallest slip amplitude ``mu n / (k |u|)``
        per unit ``q_K`` of the stuck mode over the friction contacts (1 if none slips)."""
        u = self.PhiT @ self.phi0                                     # contact displacement per unit a
        best = math.inf
        for c in range(self.C):
            if self.aft.kind[c] in (FREE, STUCK):
                continue
            uc = float(np.linalg.norm(u[self.d * c:self.d * c + self.d]) * self.aft.us[self.d * c])
            if uc > 0:
                best = min(best, 1.0 / uc)
        return 1e-3 * best if math.isfinite(best) else 1.0


def stuck_mode(k_free: np.ndarray, k_contact: np.ndarray, mass: np.ndarray, mode: int, steps: int = 16):
    """The stuck linear mode that continues the free mode ``mode``.

    The contacts' stiffness ``k_contact`` (N, N; ``Phi Kc Phi^T``) is switched on in ``steps``
    steps from 0 to 1 and the eigenvector is followed from the unit vector of ``mode`` by its
    mass-weighted overlap: the nonlinear mode runs this path backwards (the contacts' secant
    stiffness falls from ``k`` to 0 as they slip), so the stuck mode found here is the one whose
    backbone ends at the free mode ``mode``, also where the contacts mix the modes strongly
    (the stuck mode with the largest ``q_mode`` component can end at another free mode).

    Parameters
    ----------
    k_free : ndarray, shape (N,)
        Modal stiffnesses ``m_r omega_r^2`` [N/m].
    k_contact : ndarray, shape (N, N)
        The stuck contacts' modal stiffness [N/m].
    mass : ndarray, shape (N,)
        Modal masses [kg].
    mode : int

    Returns
    -------
    (lam, V, j)
        Eigenvalues ``omega^2`` [rad^2/s^2] (ascending) and mass-normalised eigenvectors
        (columns) of the stuck system, and the index of the followed one.
    """
    mi = 1.0 / np.sqrt(mass)
    v = np.zeros(mass.size)
    v[mode] = 1.0
    lam = V = None
    j = mode
    for t in np.linspace(0.0, 1.0, steps + 1)[1:]:
        A = (np.diag(k_free) + t * k_contact) * mi[:, None] * mi[None, :]
        lam, V = np.linalg.eigh(A)
        j = int(np.argmax(np.abs(V.T @ v)))
        v = V[:, j]
    return lam, V * mi[:, None], j


def nonlinear_mode(system: ModalSystem, mode: int, amplitudes, *, contacts: Any = None, harmonics: int = 7,
                   samples: int = 256, tol: float = 1e-10, points: int = 0, method: str = "aft",
                   provider: Any = None, progress: Optional[Callable[[int, int], Any]] = None) -> NonlinearMode:
    """Nonlinear mode (backbone) of a friction-damped mode by EPMC (Krack 2015).

    Parameters
    ----------
    system : ModalSystem
    mode : int
        The followed mode ``K`` (0-based index into the model's modes).
    amplitudes : array_like
        Modal amplitudes [m] of the fundamental of ``q_K`` at which points are wanted,
        increasing, > 0 (two values and ``points > 2``: a log-spaced grid between them).
    contacts : optional
        As :func:`oscillator.multi_harmonic_balance` (default: the model's own contacts).
    harmonics : int
        Highest harmonic ``H >= 1`` (default 7).
    samples : int
        AFT samples per period ``S >= 4 H + 4`` (default 256; the force coefficients
        carry an ``O(S^-2)`` sampling error).
    tol : float
        Newton tolerance on the dimensionless residual.
    points : int
        With two ``amplitudes``: the number of log-spaced grid values including both ends
        (0: just the given amplitudes).
    method : {"aft", "df"}
        The contact forces: the exact laws by AFT (default), or the describing functions
        (single-term, ``harmonics=1``, 2D contacts with isotropic ``k`` and constant load).
    provider : str or DFProvider
        The describing functions of ``method="df"`` (default: the table; ``"exact"``, see
        :func:`oscillator.balance.describing.default_provider`).
    progress : callable, optional
        ``progress(done, total)``: the requested amplitudes passed so far (by the largest
        amplitude of the evaluations), called when that number changes.

    Returns
    -------
    NonlinearMode
    """
    t0 = time.perf_counter()
    cts = resolve_contacts(system, contacts)
    H = check_int("harmonics", harmonics, 1)
    S = check_int("samples", samples, 4 * H + 4)
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    K = check_int("mode", mode, 0)
    if K >= system.n_modes:
        raise FrictionInputError(f"`mode` must be < the number of modes {system.n_modes}, got {K}")
    amps = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    if amps.ndim != 1 or amps.size < 1 or not np.all(np.isfinite(amps)) or not np.all(amps > 0):
        raise FrictionInputError(f"`amplitudes` must be finite modal amplitudes > 0 [m], got {amps.tolist()!r}")
    if amps.size > 1 and not np.all(np.diff(amps) > 0):
        raise FrictionInputError(f"`amplitudes` must be increasing, got {amps.tolist()!r}")
    npts = check_int("points", points, 0)
    if npts > 100000:
        raise FrictionInputError(f"`points` must be <= 100000, got {npts}")
    if npts > 2:
        if amps.size != 2:
            raise FrictionInputError(f"`points` needs two `amplitudes` (the ends), got {amps.size}")
        amps = np.geomspace(amps[0], amps[1], npts)
    if not (isinstance(method, str) and method in METHODS):
        raise FrictionInputError(f"`method` must be one of {METHODS}, got {method!r}")
    if method == "df" and H != 1:
        raise FrictionInputError(f"`harmonics` must be 1 with method 'df' (single-term), got {H}")
    for c, ct in enumerate(cts):
        if not ct.is_3d and not ct.stuck and not ct.constant_load:
            raise FrictionInputError(
                f"`contacts[{c}].normal_load` must be constant for a nonlinear mode (an autonomous motion: "
                f"harmonics of the load would follow its frequency), got {ct.label!r}")
    d = 3 if any(c.is_3d for c in cts) else 2
    check_mhb_memory(H, S, len(cts), d, modes=system.n_modes)
    prob = EPMCProblem(system, cts, K, H, S, method=method, provider=provider)
    a_st = min(prob.stick_amplitude(), 0.5 * float(amps[0]))
    grid, wanted = _continuation_grid(math.log(a_st), np.log(amps))
    ev = prob if progress is None else _with_progress(prob, np.log(amps), progress)
    br = trace_branch(ev, prob.linear_x(a_st), grid, y_scale=prob.y_scale, tol=tol, ds_max=2.0)
    pts, seen = [], set()
    for bp in br.points:
        j = wanted.get(bp.grid_index) if bp.on_grid else None
        if j is not None and j not in seen:
            seen.add(j)
            z = bp.sigma * bp.t  # the tangent in x
            pt = prob.point(bp.x, bp.residual, bp.iterations, True,
                            z / z[-1] if z[-1] != 0 else np.full(z.size, math.nan))
            pt.modal_amplitude = float(amps[j])  # exp(log a) to the last bit
            pts.append(pt)
    pts.sort(key=lambda p: p.modal_amplitude)
    ok = br.success and len(pts) == amps.size
    msg = br.message if ok or not br.success else f"{len(pts)} of {amps.size} amplitudes reached ({br.message})"
    if progress is not None:
        progress(len(pts), int(amps.size))
    return NonlinearMode(K, pts, prob.om_s / (2.0 * math.pi), prob.xi_s / (2.0 * prob.om_s), bool(ok), msg,
                         H, S, time.perf_counter() - t0, cts)


#: largest step of the continuation grid in log modal amplitude (a factor 2): with a single far
#: amplitude the branch was traced in steps too long for the slip onset ("step size below ds_min")
GRID_STEP = math.log(2.0)


def _continuation_grid(start: float, lams: np.ndarray):
    """The continuation's grid in ``log a``: ``start``, the requested ``lams`` and, between them,
    values at most :data:`GRID_STEP` apart (not reported); and {grid index: index into ``lams``}."""
    fill = np.arange(start, float(lams[-1]), GRID_STEP)[1:]
    fill = fill[np.min(np.abs(fill[:, None] - lams[None, :]), axis=1) > 0.1 * GRID_STEP] if fill.size else fill
    grid = np.concatenate([[start], fill, lams])
    order = np.argsort(grid, kind="stable")
    grid = grid[order]
    wanted = {int(np.flatnonzero(order == 1 + fill.size + j)[0]): j for j in range(lams.size)}
    return grid, wanted


def _with_progress(prob: EPMCProblem, lams: np.ndarray, progress: Callable[[int, int], Any]) -> Callable:
    """``prob`` as ``ev(x)`` that reports ``progress(done, total)`` when the number of the
    requested ``log a`` values at or below the largest one evaluated grows."""
    state = {"done": -1}

    def ev(x):
        done = int(np.searchsorted(lams, float(x[-1]), side="right"))
        if done > state["done"]:
            state["done"] = done
            progress(done, int(lams.size))
        return prob(x)

    return ev
