"""The single-term contact forces by the describing functions with the interface of
:class:`oscillator.balance.aft.AFT` at ``H = 1``: the closed-form check path (``method="df"``)
of :func:`oscillator.balance.nlmode.nonlinear_mode`."""

from __future__ import annotations

from typing import List, Optional

import numpy as np

from contact._law_jac_kernels import FREE, ISO, STUCK
from contact.validation import FrictionInputError

from ..model.contacts import ModalContact
from ._hb_kernels import hb_axes, hb_force
from .describing import REGIMES, DFProvider, default_provider

__all__ = ["DFForces"]


class DFForces:
    """The single-term contact forces by the describing functions, with the interface of
    :class:`oscillator.balance.aft.AFT` at ``H = 1`` (``method="df"`` of :func:`nonlinear_mode`).

    Each 2D contact (isotropic ``k``, constant normal load) gives the fundamental
    ``F = mu n F_bar(k U / (mu n))`` of eq. (16) by the provider's describing functions
    (:func:`oscillator.balance._hb_kernels.hb_force`, the single-term balance's), and no
    mean force (the stuck describing-function convention).  Layout as the AFT's:
    ``fhat`` (C, 2, 3), ``dF`` (C, 6, 6) over ``[U_0, Re U_1, Im U_1]`` per coordinate.
    """

    #: the AFT index of the hb_force unknowns (Re X, Re Y, Im X, Im Y)
    _IDX = (1, 4, 2, 5)

    def __init__(self, contacts: List[ModalContact], provider: Optional[DFProvider] = None):
        C = len(contacts)
        self.contacts = contacts
        self.provider = default_provider(provider)
        self.C, self.d, self.H, self.M, self.S = C, 2, 1, 3, 0
        self.kind = np.empty(C, dtype=np.int64)
        self.us = np.ones(2 * C)
        self.slip = np.zeros(C)
        self.k = np.zeros(C)
        for c, ct in enumerate(contacts):
            if ct.is_3d or not ct.isotropic or not ct.constant_load:
                raise FrictionInputError(
                    f"`method` 'df' needs 2D contacts with an isotropic k and a constant normal load, "
                    f"`contacts[{c}]` is not (use method='aft')")
            self.k[c] = float(ct.k[0, 0])
            if ct.stuck:
                self.kind[c] = STUCK
            elif ct.mean_load * ct.mu <= 0.0:
                self.kind[c] = FREE
            else:
                self.kind[c] = ISO
                self.slip[c] = ct.mu * ct.mean_load
                self.us[2 * c:2 * c + 2] = self.k[c] / self.slip[c]
        self.fhat = np.zeros((C, 2, 3))
        self.dF = np.zeros((C, 6, 6))
        self.codes = np.zeros(C, dtype=np.int64)
        self._F = np.zeros(2, dtype=complex)
        self._dF = np.zeros((4, 4))

    def __call__(self, U: np.ndarray, want_jac: bool = True):
        """``U`` (C, 2, 3) [m] -> ``fhat`` (C, 2, 3) [N], ``dF`` (C, 6, 6) (internal buffers)."""
        idx = self._IDX
        self.fhat[:] = 0.0
        self.dF[:] = 0.0
        for c in range(self.C):
            if self.kind[c] == FREE:
                continue
            if self.kind[c] == STUCK:
                self.fhat[c, :, 1:] = self.k[c] * U[c, :, 1:]
                for i in idx:
                    self.dF[c, i, i] = self.k[c]
                continue
            us = self.us[2 * c]
            xb = us * np.array([U[c, 0, 1], U[c, 1, 1], U[c, 0, 2], U[c, 1, 2]])
            a, b = hb_axes(xb)
            vals, da, db = self.provider.scalar(a, b)
            hb_force(xb, vals, da, db, self._F, self._dF)
            self.codes[c] = int(self.provider.regime_codes(np.array([a]), np.array([b]))[0])
            F = self.slip[c] * self._F
            self.fhat[c, 0, 1], self.fhat[c, 0, 2] = F[0].real, F[0].imag
            self.fhat[c, 1, 1], self.fhat[c, 1, 2] = F[1].real, F[1].imag
            for i in range(4):
                for j in range(4):
                    self.dF[c, idx[i], idx[j]] = self.k[c] * self._dF[i, j]
        return self.fhat, self.dF

    def regimes(self) -> List[str]:
        return ["free" if self.kind[c] == FREE else "stuck" if self.kind[c] == STUCK else REGIMES[self.codes[c]]
                for c in range(self.C)]

    def open_fraction(self) -> np.ndarray:
        return np.zeros(self.C)
