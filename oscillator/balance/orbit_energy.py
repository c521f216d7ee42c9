"""The mechanical energy of a periodic orbit of the modal model with contacts (harmonic balance).

Used by :mod:`oscillator.balance.nlmode` for the decay damping ratio of a backbone point
(``docs/nlmode.md``, "Damping of the free decay").
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import List, Optional

import numpy as np

from contact._law_jac_kernels import FREE

from ..model.contacts import ModalContact
from .aft import ISO3

__all__ = ["orbit_energy"]


def orbit_energy(q: np.ndarray, omega: float, mass: np.ndarray, omega_r: np.ndarray, PhiT: np.ndarray,
                 contacts: List[ModalContact], kind: np.ndarray, fhat: np.ndarray,
                 force_samples: Optional[np.ndarray] = None) -> float:
    """Cycle mean of the mechanical energy [J] of the periodic orbit ``q``.

    Kinetic ``m_r q_r'^2 / 2`` and modal strain ``m_r omega_r^2 q_r^2 / 2`` energy, per contact the
    tangential spring's ``f^T k^-1 f / 2`` (the Jenkins element's stored energy) and, 3D, the
    normal spring's ``int_0^u_z (max(0, n0 + kn s) - n0) ds`` (the structure feels ``n - n0``).

    Parameters
    ----------
    q : ndarray, shape (N, 2H + 1)
        Modal harmonics ``[q_0, Re q_1, Im q_1, ...]`` per mode [m].
    omega : float
        Fundamental [rad/s].
    mass, omega_r : ndarray, shape (N,)
        Modal masses [kg] and natural circular frequencies [rad/s].
    PhiT : ndarray, shape (dC, N)
        Contact displacement per modal coordinate (``d`` coordinates per contact).
    contacts : list of ModalContact
    kind : ndarray of int, shape (C,)
        The AFT's contact kinds (``FREE`` contacts carry no force, ``ISO3`` the normal spring).
    fhat : ndarray, shape (C, d, 2H + 1)
        Contact force harmonics [N], used when ``force_samples`` is None (64 samples of them).
    force_samples : ndarray, shape (C, S, d), optional
        The contact forces at ``S`` equally spaced samples of the period [N] (the AFT's ``fout``;
        3D: ``f_x, f_y, n``): the energy is averaged over these samples.
    """
    M = q.shape[1]
    C = len(contacts)
    d = PhiT.shape[0] // C if C else 2
    S = force_samples.shape[1] if force_samples is not None else 64
    T, Td = _tables(S, (M - 1) // 2)
    qt = q @ T.T                                                      # (N, S)
    vt = omega * (q @ Td.T)
    e = 0.5 * np.sum(mass[:, None] * (vt ** 2 + (omega_r ** 2)[:, None] * qt ** 2), axis=0)
    ut = PhiT @ qt                                                    # (dC, S)
    ft = force_samples if force_samples is not None else np.transpose(fhat @ T.T, (0, 2, 1))
    for c, ct in enumerate(contacts):
        if kind[c] == FREE:
            continue
        ftan = ft[c, :, :2]
        e += 0.5 * np.sum((ftan @ np.linalg.inv(ct.k)) * ftan, axis=1)
        if kind[c] == ISO3:
            uz, n0, kn = ut[d * c + 2], ct.n0, ct.kn
            uo = -n0 / kn
            e += np.where(uz >= uo, 0.5 * kn * uz ** 2, 0.5 * kn * uo ** 2 - n0 * (uz - uo))
    return float(np.mean(e))


@lru_cache(maxsize=16)
def _tables(S: int, H: int):
    """``T`` (S, 2H + 1): ``[1, cos h th, -sin h th, ...]`` at ``th = 2 pi j / S`` (the AFT's
    synthesis), and ``Td``, its derivative in ``th`` (read-only, cached)."""
    hs = np.arange(1, H + 1)
    th = np.outer(2.0 * math.pi * np.arange(S) / S, hs)
    T = np.empty((S, 2 * H + 1))
    Td = np.empty((S, 2 * H + 1))
    T[:, 0], Td[:, 0] = 1.0, 0.0
    T[:, 1::2], T[:, 2::2] = np.cos(th), -np.sin(th)
    Td[:, 1::2], Td[:, 2::2] = -hs * np.sin(th), -hs * np.cos(th)
    T.flags.writeable = False
    Td.flags.writeable = False
    return T, Td
