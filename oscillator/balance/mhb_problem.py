"""The condensed multi-harmonic balance problems: in contact space and in modal space.

The residual and Jacobian that the FRF driver (:mod:`oscillator.balance.frf`)
follows, for the model of :mod:`oscillator.balance.multi`.  Two equivalent
formulations of the same harmonic balance (``docs/mhb.md``):

* :class:`MHBProblem`, **contact space**: the unknowns are the harmonics of the
  ``P = dC`` contact coordinates, ``n = P M`` (``M = 2 H + 1``), the modes
  condensed exactly,

  .. math::

      \\mathbf U_h - \\mathbf U_{lin,h} + \\mathbf G_h \\mathbf F_h(\\mathbf U) = 0,\\qquad
      \\mathbf G_h = \\boldsymbol\\Phi^T \\boldsymbol\\Lambda_h \\boldsymbol\\Phi,\\quad
      \\boldsymbol\\Lambda_h = \\mathrm{diag}\\big(1/(m_r(\\omega_r^2 - h^2\\omega^2
      + 2 i \\zeta_r \\omega_r h \\omega))\\big);

* :class:`ModalMHBProblem`, **modal space**: the unknowns are the harmonics of
  the ``N`` modal coordinates, ``n = N M``,

  .. math::

      \\mathbf q_h - \\boldsymbol\\Lambda_1 \\mathbf Q \\delta_{h1}
      + \\boldsymbol\\Lambda_h \\boldsymbol\\Phi \\mathbf F_h(\\boldsymbol\\Phi^T \\mathbf q) = 0 ,

  whose Jacobian ``I + Lambda Phi dF/dU Phi^T`` is the capacitance matrix of
  the Woodbury identity for the contact-space Jacobian ``I + Phi^T Lambda Phi
  dF/dU`` (the same Newton steps, projected).  ``Phi dF/dU Phi^T`` is built
  from the AFT's per-contact blocks (:func:`mhb_modal_project`) and one matrix
  product per group of contacts, never as a dense product of dense matrices.

:func:`make_problem` chooses: modal space when the modes are fewer than the
contact coordinates (``N < P``), else contact space; both give the same
solution to the Newton tolerance.
"""

from __future__ import annotations

import math
from typing import List, Optional

import numpy as np

from contact._law_jac_kernels import FREE, STUCK
from contact.validation import FrictionInputError

from ..model.contacts import ModalContact
from ..model.ellipse import decompose_ellipse
from ..model.system import ModalSystem
from ._mhb_kernels import (mhb_assemble, mhb_linear, mhb_modal_jacobian, mhb_modal_linear, mhb_modal_project,
                           mhb_modal_residual)
from .aft import AFT, ISO3, pack_harmonics, unpack_harmonics
from .frf import MODAL_GROUP_NUMBERS, SCALE_FLOOR, amplitude_scale, cycle_energy, static_response
from .results import HBPoint, MHBPoint
from .stability import floquet_exponents, is_stable, linear_exponents

__all__ = ["MHBProblem", "ModalMHBProblem", "make_problem", "resolve_space", "SPACES", "contact_shapes", "modal_scales",
           "linear_contact_stiffness", "modal_stiffness"]

#: the formulations of :func:`make_problem`
SPACES = ("auto", "contact", "modal")


class MHBProblem:
    """Residual/Jacobian of the condensed MHB; ``x = (us * U (P*M), f_hz)``.

    The :class:`oscillator.balance.frf.FRFProblem` of the multi-harmonic
    balance: ``x[p*M + m] = us[p] U[p, m]`` for contact coordinate ``p`` and
    real coefficient ``m`` (:mod:`oscillator.balance.aft` layout), then the
    frequency [Hz].
    """

    #: the formulation (``docs/mhb.md``)
    space = "contact"
    #: compute the Floquet exponents of every result point (:mod:`oscillator.balance.stability`)
    stability = False
    #: ``(x, dF)`` of the last evaluation (:meth:`on_point` reads its Jacobian)
    _last = None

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
        self.Phi = contact_shapes(contacts, d)
        self.PhiT = np.ascontiguousarray(self.Phi.T)
        self.mass = np.ascontiguousarray(system.mass)
        self.wr = np.ascontiguousarray(system.omega)
        self.zeta = np.ascontiguousarray(system.damping_ratio)
        Q = system.modal_force
        self.qre = np.ascontiguousarray(Q.real)
        self.qim = np.ascontiguousarray(Q.imag)
        self._alloc()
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
        self._finish()

    def _alloc(self) -> None:
        P, H = self.P, self.H
        self.G = np.empty((H + 1, P, P), dtype=complex)
        self.dG = np.empty((H + 1, P, P), dtype=complex)
        self.ul = np.empty(P, dtype=complex)
        self.dul = np.empty(P, dtype=complex)

    def _finish(self) -> None:
        #: ``amp_rows @ x`` = (Re, Im) of the fundamental of contact 0's x, scaled (frf.FRFProblem)
        self.amp_rows = np.zeros((2, self.n + 1))
        self.amp_rows[0, 1] = self.amp_rows[1, 2] = 1.0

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
        self._last = (x, dF)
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
        return np.append((real_harmonics(Uh, self.H) * self.ux[:, None]).ravel(), f_hz)

    def guess(self, f_hz: float, which: str) -> np.ndarray:
        """Linear response (fundamental) with every friction contact stuck or free."""
        Uh = np.zeros((self.H + 1, self.P), dtype=complex)
        Uh[1] = self.Phi.T @ self.linear_q(f_hz, which)
        return self.x_of(Uh, f_hz)

    def linear_q(self, f_hz: float, which: str) -> np.ndarray:
        """Modal amplitudes (N,) [m] of the linear response with every friction contact stuck or free."""
        s = self.system
        Kc = linear_contact_stiffness(self.contacts, self.aft.kind, self.d, which)
        Dm = s.dynamic_stiffness(f_hz) + self.Phi @ Kc @ self.Phi.T
        return np.linalg.solve(Dm, s.modal_force)

    def on_point(self, x: np.ndarray) -> Optional[np.ndarray]:
        """The Floquet exponents of a branch point (``stability`` only), from the AFT Jacobian of
        the evaluation just made at ``x`` (``trace_branch``'s ``on_point``): :meth:`points` then
        evaluates the AFT there without its Jacobian.  None when the last evaluation was
        elsewhere."""
        last = self._last
        if not self.stability or last is None or last[0] is not x:
            return None
        return self.floquet(last[1], self.aft.regimes(), float(x[-1]))

    def points(self, xs, residual, iterations, success, on_grid, exponents=None) -> List[MHBPoint]:
        """Result points of the solutions ``xs`` (P, n + 1); ``exponents`` (P,) what
        :meth:`on_point` gave for each (None entries are computed here)."""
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
            lam = None if exponents is None else exponents[i]
            fhat, dF = self.aft(U, want_jac=self.stability and lam is None)
            regimes = self.aft.regimes()
            if self.stability and lam is None:
                lam = self.floquet(dF, regimes, f_hz)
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
                                                  for c in range(self.C)],
                floquet_exponents=lam, stable=None if lam is None else is_stable(lam, w)))
        return out

    def floquet(self, dF: np.ndarray, regimes: List[str], f_hz: float) -> np.ndarray:
        """The ``2N`` Floquet exponents [1/s] of the point whose AFT Jacobian is ``dF`` (Hill's method
        in modal space, :func:`oscillator.balance.stability.floquet_exponents`).

        A contact stuck over the whole cycle is linear: its mean resists a perturbation with ``k``
        (the AFT's mean-free convention gives the steady state ``F_0 = 0`` whatever ``U_0`` for a
        friction contact that happens to stick; the tangential mean block is set to ``k``).  A
        slipping contact forgets a shift of its mean within the cycle and keeps the AFT's
        ``dF_0/dU_0``.  When every contact is stuck or free the point is linear and time invariant:
        the exponents are the ``2N`` eigenvalues of the linear system
        (:func:`~oscillator.balance.stability.linear_exponents`), not those of its Hill matrix."""
        d, M = self.d, self.M
        s = self.system
        w = 2.0 * math.pi * f_hz
        N = self.Phi.shape[0]
        if all(r in ("stuck", "free") for r in regimes):
            # linear and time invariant: the first harmonic's block of dF is the contacts' stiffness
            Pc = self.Phi.reshape(N, self.C, d)
            K1 = np.einsum("nci,cij,mcj->nm", Pc, dF[:, 1::M, 1::M], Pc, optimize=False)
            return linear_exponents(s.mass, s.omega, s.damping_ratio, w, K1)
        stuck = [c for c in range(self.C) if regimes[c] == "stuck"]
        if stuck:
            dF = np.array(dF, copy=True)
        for c in stuck:
            dF[c, 0:2 * M:M, 0:2 * M:M] = self.contacts[c].k
        K = modal_stiffness(self.Phi, self.PhiT, dF, d)
        K = K.reshape(N, M, M, N).transpose(0, 1, 3, 2).reshape(N * M, N * M)
        return floquet_exponents(s.mass, s.omega, s.damping_ratio, w, self.H, K)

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
    if isinstance(initial, MHBPoint) and isinstance(prob, ModalMHBProblem):
        qh = initial.modal_harmonics
        if qh is not None and qh.ndim == 2 and qh.shape[1] == prob.N:
            return prob.x_of_modal(qh, f0)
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




class ModalMHBProblem(MHBProblem):
    """The multi-harmonic balance in modal space; ``x = (s * q (N*M), f_hz)``.

    Same model, AFT and result points as :class:`MHBProblem`; the unknowns are
    the modal harmonics, ``x[r*M + m] = s[r] q[r, m]``, with ``s[r]`` the
    power of two nearest ``max_p |Phi[r, p]| us[p] / c`` (the dimensionless
    contact displacement per unit ``q_r``, as the contact-space scaling
    ``us / c``; modes that move no contact take the largest ``s``).  The
    residual of mode ``r`` is scaled by ``s[r]`` too.  Cheaper than contact
    space when ``N < P``: the Newton matrix is ``(N M + 1)`` square instead of
    ``(P M + 1)``, and no ``(H + 1, P, P)`` receptances are kept.
    """

    space = "modal"

    def _alloc(self) -> None:
        N, H, M = self.Phi.shape[0], self.H, self.M
        self.N = N
        self.lam = np.empty((N, H + 1), dtype=complex)
        self.dlam = np.empty((N, H + 1), dtype=complex)

    def _finish(self) -> None:
        N, M = self.N, self.M
        self.s = modal_scales(self.Phi, self.ux)
        self.n = N * M
        #: rows mapping x onto the (Re, Im) fundamental of contact 0's x, as in contact space
        self.amp_rows = np.zeros((2, self.n + 1))
        if self.P:
            self.amp_rows[0, 1:self.n:M] = self.Phi[:, 0] * self.ux[0] / self.s
            self.amp_rows[1, 2:self.n:M] = self.Phi[:, 0] * self.ux[0] / self.s

    def linear(self, f_hz: float):
        om = 2.0 * math.pi * f_hz
        if om != self._om:
            mhb_modal_linear(om, self.H, self.mass, self.wr, self.zeta, self.lam, self.dlam)
            self._om = om

    def q_of(self, x: np.ndarray) -> np.ndarray:
        """Modal harmonics (N, M) [m] of ``x``."""
        return x[:self.n].reshape(self.N, self.M) / self.s[:, None]

    def U_of(self, x: np.ndarray) -> np.ndarray:
        return (self.Phi.T @ self.q_of(x)).reshape(self.C, self.d, self.M)

    def __call__(self, x: np.ndarray):
        self.nev += 1
        self.linear(float(x[-1]))
        fhat, dF = self.aft(self.U_of(x))
        self._last = (x, dF)
        N, M, n, d = self.N, self.M, self.n, self.d
        PF = self.Phi @ fhat.reshape(self.P, M)
        R = np.empty(n)
        J = np.empty((n, n + 1))
        mhb_modal_residual(x, self.s, self.H, self.lam, self.dlam, self.qre, self.qim, PF, R, J[:, n])
        K = self._stiffness(dF)
        mhb_modal_jacobian(K.reshape(n, M, N), self.s, self.H, self.lam, J)
        J[:, n] *= 2.0 * math.pi  # d/df_hz
        return R, J

    def _stiffness(self, dF: np.ndarray) -> np.ndarray:
        return modal_stiffness(self.Phi, self.PhiT, dF, self.d)

    def x_of_modal(self, qh: np.ndarray, f_hz: float) -> np.ndarray:
        """complex modal harmonics (H'+1, N) [m] -> x."""
        return np.append((real_harmonics(qh, self.H) * self.s[:, None]).ravel(), f_hz)

    def x_of(self, Uh: np.ndarray, f_hz: float) -> np.ndarray:
        """complex contact harmonics (H'+1, P) [m] -> x: the least-norm modal harmonics that move
        the contacts so (exact when ``Uh`` is a response of the model)."""
        qh = np.linalg.lstsq(self.Phi.T, np.asarray(Uh, dtype=complex).T, rcond=None)[0].T
        return self.x_of_modal(qh, f_hz)

    def guess(self, f_hz: float, which: str) -> np.ndarray:
        qh = np.zeros((2, self.N), dtype=complex)
        qh[1] = self.linear_q(f_hz, which)
        return self.x_of_modal(qh, f_hz)


def real_harmonics(Zh: np.ndarray, H: int) -> np.ndarray:
    """complex harmonics (H'+1, K) -> real coefficients (K, 2H+1) (:func:`~oscillator.balance.aft.pack_harmonics`
    layout): harmonics above ``H`` dropped, missing ones zero."""
    Z = np.zeros((H + 1, Zh.shape[1]), dtype=complex)
    k = min(Zh.shape[0], H + 1)
    Z[:k] = Zh[:k]
    return pack_harmonics(Z.T[:, :, None], H)[:, 0, :]


def contact_shapes(contacts: List[ModalContact], d: int) -> np.ndarray:
    """The contacts' mode shapes side by side, (N, d C); with ``d = 3`` a 2D contact's z column is zero."""
    return np.ascontiguousarray(np.column_stack(
        [np.column_stack([c.mode_shape, np.zeros((c.n_modes, d - c.mode_shape.shape[1]))]) for c in contacts]))


def modal_scales(Phi: np.ndarray, ux: np.ndarray) -> np.ndarray:
    """Scales (N,) of the modal unknowns: the power of two nearest ``max_p |Phi[r, p]| ux[p]`` (the
    dimensionless contact displacement per unit ``q_r``); modes that move no contact take the largest."""
    N = Phi.shape[0]
    w = np.max(np.abs(Phi) * ux[None, :], axis=1) if Phi.shape[1] else np.zeros(N)
    top = float(np.max(w)) if w.size and np.max(w) > 0 else 1.0
    w = np.where(w > 0, w, top)
    return np.ldexp(1.0, np.round(np.log2(w)).astype(int))


def linear_contact_stiffness(contacts: List[ModalContact], kind: np.ndarray, d: int, which: str) -> np.ndarray:
    """Contact stiffness (dC, dC) [N/m] of a linear limit: ``which = "stuck"`` (every friction contact
    stuck) or ``"free"`` (only those stuck by definition); a 3D contact's normal spring ``kn`` closed."""
    Kc = np.zeros((d * len(contacts), d * len(contacts)))
    for c, ct in enumerate(contacts):
        if kind[c] == STUCK or (which == "stuck" and kind[c] != FREE):
            Kc[d * c:d * c + 2, d * c:d * c + 2] = ct.k
        if kind[c] == ISO3:
            Kc[d * c + 2, d * c + 2] = ct.kn
    return Kc


def modal_stiffness(Phi: np.ndarray, PhiT: np.ndarray, dF: np.ndarray, d: int) -> np.ndarray:
    """``Phi dF Phi^T`` (N, M M N), layout ``[r, m, q, t]`` (row ``(r, m)``, column ``(t, q)``):
    per group of contacts one :func:`mhb_modal_project` and one matrix product (BLAS), a group
    as many contacts as fit :data:`~oscillator.balance.frf.MODAL_GROUP_NUMBERS` projected numbers
    (``N M^2 d`` per contact).

    ``Phi`` (N, dC) the mode shapes, ``PhiT`` its contiguous transpose, ``dF`` (C, dM, dM) the
    AFT's per-contact Jacobian blocks."""
    N, C = Phi.shape[0], dF.shape[0]
    M = dF.shape[1] // d
    g = max(1, min(C, MODAL_GROUP_NUMBERS // max(1, N * M * M * d)))
    K = np.empty((N, M * M * N))
    V = np.empty((g * d, M, M, N))
    tmp = None
    for c0 in range(0, C, g):
        c1 = min(C, c0 + g)
        Vg = V[:(c1 - c0) * d]
        mhb_modal_project(PhiT, dF, c0, c1, Vg)
        A = Phi[:, d * c0:d * c1]
        if c0 == 0:
            np.dot(A, Vg.reshape((c1 - c0) * d, M * M * N), out=K)
        else:
            tmp = np.empty_like(K) if tmp is None else tmp
            np.dot(A, Vg.reshape((c1 - c0) * d, M * M * N), out=tmp)
            K += tmp
    if C == 0:
        K[:] = 0.0
    return K


def resolve_space(system: ModalSystem, contacts: List[ModalContact], space: str = "auto") -> str:
    """The formulation ``space`` (:data:`SPACES`) stands for: ``"auto"`` is modal space when the
    modes are fewer than the contact coordinates (``N < dC``, ``d`` = 3 with any 3D contact)."""
    if not (isinstance(space, str) and space in SPACES):
        raise FrictionInputError(f"`space` must be one of {SPACES}, got {space!r}")
    if space == "auto":
        d = 3 if any(c.is_3d for c in contacts) else 2
        space = "modal" if system.n_modes < d * len(contacts) else "contact"
    return space


def make_problem(system: ModalSystem, contacts: List[ModalContact], H: int, S: int, space: str = "auto",
                 aft_tol: float = 1e-12) -> MHBProblem:
    """The problem in the formulation ``space`` (:func:`resolve_space`)."""
    cls = ModalMHBProblem if resolve_space(system, contacts, space) == "modal" else MHBProblem
    return cls(system, contacts, H, S, aft_tol)
