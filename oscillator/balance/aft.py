"""Alternating frequency-time evaluation (AFT) of the exact contact law.

The displacement harmonics ``U_h`` of every contact are synthesised at ``S``
samples ``theta_j = 2 pi j / S`` of one period, the exact time-domain contact
law runs over the sampled path (straight segments between samples: the exact
isotropic update, or the backward-Euler return mapping for a general SPD
``k``) to its periodic steady state, and the force samples are projected
back onto the harmonics (rectangle rule = DFT), with the exact Jacobian
``dF/dU`` (``docs/mhb.md``, "AFT and its periodic steady state").
:class:`AFT` does this for a contact list (used by
:mod:`oscillator.balance.multi`), :func:`aft_forces` for one contact.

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
start force and its displacement increment (``contact._law_jac_kernels.seg_iso_d``,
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

Real layout of the harmonics (``M = 2H + 1`` per coordinate):
``[U_0, Re U_1, Im U_1, ..., Re U_H, Im U_H]`` with
``u(theta) = U_0 + Re sum_h U_h e^{i h theta}``; :func:`pack_harmonics` and
:func:`unpack_harmonics` convert from and to complex ``(H + 1, ...)`` arrays.
"""

from __future__ import annotations

import math
from typing import List

import numpy as np

from contact._law_jac_kernels import ANISO, FREE, ISO, STUCK, slip_limits
from contact._validation import FrictionInputError, check_int

from ..model.contacts import ModalContact, kernel_stiffness
from ._aft_kernels import aft_eval

__all__ = ["AFT", "aft_forces", "pack_harmonics", "unpack_harmonics"]


class AFT:
    """AFT of a contact list: kinds, stiffness parameters, slip limits, bases; call to evaluate.

    Parameters
    ----------
    contacts : list of ModalContact
    H : int
        Highest harmonic.
    S : int
        Samples per period.
    tol : float
        Periodicity tolerance of the contact cycles, relative to ``max F``.
    max_cycles : int
        Cycle limit of the periodic steady state.

    Attributes
    ----------
    T, W : ndarray, shape (S, 2H + 1)
        Synthesis matrix ``[1, cos th, -sin th, cos 2th, ...]`` and projection
        weights at ``th_j = 2 pi j / S``.
    kind : ndarray of int, shape (C,)
        ``FREE``, ``STUCK``, ``ISO`` or ``ANISO`` (``contact._law_jac_kernels``).
    us : ndarray, shape (2C,)
        Scales of the dimensionless unknowns, ``k_max / (mu n_mean)`` per
        contact (1 for a free or stuck contact).
    info : ndarray, shape (C, 8)
        Of the last evaluation (see ``_aft_kernels.aft_eval``).
    """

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
            self.kpar[c] = kernel_stiffness(ct.k)
            self.sub[c] = ct.substeps
            if ct.stuck:
                self.kind[c] = STUCK
                continue
            slip_limits(np.ascontiguousarray(ct.normal_load, dtype=complex), float(ct.mu), S,
                          self.Fs[c], self.Fm[c], self.Lam[c])
            Fs = self.Fs[c]
            if not np.any(Fs > 0.0):
                self.kind[c] = FREE
                continue
            self.kind[c] = ISO if ct.isotropic else ANISO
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
        aft_eval(np.ascontiguousarray(U), self.T, self.W, self.Fs, self.Fm, self.Lam, self.kind, self.kpar, self.sub,
                   self.tol, self.max_cycles, want_jac, self.fhat, self.dF, self.fout, self.info)
        return self.fhat, self.dF

    def regimes(self) -> List[str]:
        out = []
        for c in range(self.C):
            kd = self.kind[c]
            if kd == FREE:
                out.append("free")
            elif kd == STUCK:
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
    S = check_int("samples", samples, 4 * H + 4)
    aft = AFT([contact], H, S)
    U = pack_harmonics(Uh[None], H)
    fhat, dF = aft(U)
    F = unpack_harmonics(fhat[0], H)
    info = {"cycles": int(aft.info[0, 0]), "converged": bool(aft.info[0, 1] > 0.5),
            "slipping": bool(aft.info[0, 2] > 0.5), "regime": aft.regimes()[0]}
    if jacobian:
        return F, aft.fout[0].copy(), info, dF[0].copy()
    return F, aft.fout[0].copy(), info


def pack_harmonics(Uh: np.ndarray, H: int) -> np.ndarray:
    """complex (C, H+1, 2) -> real (C, 2, M)."""
    C = Uh.shape[0]
    U = np.empty((C, 2, 2 * H + 1))
    U[:, :, 0] = Uh[:, 0, :].real
    for h in range(1, H + 1):
        U[:, :, 2 * h - 1] = Uh[:, h, :].real
        U[:, :, 2 * h] = Uh[:, h, :].imag
    return U


def unpack_harmonics(U: np.ndarray, H: int) -> np.ndarray:
    """real (..., M) -> complex (H+1, ...) along the last axis."""
    out = np.empty((H + 1,) + U.shape[:-1], dtype=complex)
    out[0] = U[..., 0]
    for h in range(1, H + 1):
        out[h] = U[..., 2 * h - 1] + 1j * U[..., 2 * h]
    return out
