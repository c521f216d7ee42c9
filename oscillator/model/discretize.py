"""Exact discretization of the linear modal equations (first-order-hold input).

Between two communication points the modal structure of
:class:`oscillator.model.ModalSystem` is linear, so it can be propagated exactly
over a step ``h`` when the contact force on the structure is a known ramp.
With ``z = (q, q_dot)`` (``2N``), the excitation phasor
``e = (cos(omega t), sin(omega t))`` and the force on the body
``f(t) = f_k + (t - t_k) s_k`` [N] (``s_k`` [N/s], first-order hold),

.. math::

    \\dot{\\mathbf z} = \\mathbf A \\mathbf z + \\mathbf B_Q \\mathbf e
    + \\mathbf B_f \\mathbf f(t), \\qquad
    \\mathbf A = \\begin{pmatrix} 0 & I \\\\ -\\Omega^2 & -2 Z \\Omega \\end{pmatrix},
    \\quad
    \\mathbf B_f = \\begin{pmatrix} 0 \\\\ M^{-1} \\Phi \\end{pmatrix},

which is the modal equation of Section 5.1 of the paper,
``m_r (q_r'' + 2 zeta_r omega_r q_r' + omega_r^2 q_r) = Q_r cos(omega t +
alpha_r) + phi_r^T f_body`` (``f_body = -f``, ``f`` the force on the ground),
with ``B_Q = (0; M^{-1} [Q cos(alpha), -Q sin(alpha)])``.  Augmenting the
state with ``e`` (``e' = W e``), ``f`` and ``s`` gives a homogeneous linear
system whose matrix exponential (Van Loan's construction),

.. math::

    \\exp\\left(h \\begin{pmatrix} A & B_Q & B_f & 0 \\\\ 0 & W & 0 & 0 \\\\
    0 & 0 & 0 & I \\\\ 0 & 0 & 0 & 0 \\end{pmatrix}\\right)
    = \\begin{pmatrix} \\Phi_h & \\Gamma_e & \\Gamma_0 & \\Gamma_1 \\\\
    & \\cdots & & \\end{pmatrix},

yields the exact update
``z_{k+1} = Phi_h z_k + Gamma_e e_k + Gamma_0 f_k + Gamma_1 s_k``: no
truncation error for a piecewise-linear force, whatever the step.
``s_k = 0`` is the zero-order hold.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from contact.validation import FrictionInputError, check_scalar

from ._discretize_kernels import expm as pade_expm

__all__ = ["DiscreteModal", "ModalPropagator", "discretize", "modal_state_space", "van_loan_matrix"]


class DiscreteModal(NamedTuple):
    """Exact one-step maps of the modal equations for a step ``h``.

    Attributes
    ----------
    h : float
        Step [s].
    Phi : ndarray, shape (2N, 2N)
        State transition ``exp(A h)``.
    Gamma_e : ndarray, shape (2N, 2)
        Response to the excitation phasor ``e_k = (cos(omega t_k), sin(omega t_k))``.
    Gamma_0 : ndarray, shape (2N, 2)
        Response to the force on the body at the step start ``f_k`` [N].
    Gamma_1 : ndarray, shape (2N, 2)
        Response to the force rate ``s_k`` [N/s] (first-order hold).
    """

    h: float
    Phi: np.ndarray
    Gamma_e: np.ndarray
    Gamma_0: np.ndarray
    Gamma_1: np.ndarray


def _vec(name: str, value: Any, n: int | None, *, minimum: float | None, strict: bool = False) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n) or arr.shape[0] == 0:
        want = f"({n},)" if n is not None else "(N,), N >= 1"
        raise FrictionInputError(f"`{name}` must have shape {want}, got shape {arr.shape}")
    for i, x in enumerate(arr):
        check_scalar(f"{name}[{i}]", x, minimum=minimum, strict=strict)
    return arr.copy()


def modal_state_space(mass, freq_hz, damping_ratio, mode_shape, force_amplitude=None,
                      force_phase_deg=None):
    """First-order form ``(A, B_Q, B_f)`` of the modal equations.

    Parameters
    ----------
    mass, freq_hz, damping_ratio : array_like, shape (N,)
        Modal masses [kg] (> 0), natural frequencies [Hz] (> 0), damping ratios [1] (>= 0).
    mode_shape : array_like, shape (N, 2)
        ``(phi_rx, phi_ry)`` at the contact [1].
    force_amplitude, force_phase_deg : array_like, shape (N,), optional
        Modal excitation ``Q_r`` [N] and ``alpha_r`` [deg] (default 0).

    Returns
    -------
    A : ndarray, shape (2N, 2N)
    B_Q : ndarray, shape (2N, 2)
        Multiplies ``(cos(omega t), sin(omega t))``.
    B_f : ndarray, shape (2N, 2)
        Multiplies the force on the body ``(f_x, f_y)`` [N].
    """
    m = _vec("mass", mass, None, minimum=0.0, strict=True)
    n = m.shape[0]
    fr = _vec("freq_hz", freq_hz, n, minimum=0.0, strict=True)
    z = _vec("damping_ratio", damping_ratio, n, minimum=0.0)
    phi = np.asarray(mode_shape, dtype=float)
    if phi.shape == (2,) and n == 1:
        phi = phi.reshape(1, 2)
    if phi.shape != (n, 2):
        raise FrictionInputError(f"`mode_shape` must have shape ({n}, 2), got shape {phi.shape}")
    if not np.all(np.isfinite(phi)):
        raise FrictionInputError(f"`mode_shape` must be finite, got {phi.tolist()!r}")
    Q = np.zeros(n) if force_amplitude is None else _vec("force_amplitude", force_amplitude, n, minimum=0.0)
    al = np.zeros(n) if force_phase_deg is None else _vec("force_phase_deg", force_phase_deg, n, minimum=None)
    w = 2.0 * math.pi * fr
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.diag(w * w)
    A[n:, n:] = -np.diag(2.0 * z * w)
    BQ = np.zeros((2 * n, 2))
    a = np.deg2rad(al)
    BQ[n:, 0] = Q * np.cos(a) / m
    BQ[n:, 1] = -Q * np.sin(a) / m
    Bf = np.zeros((2 * n, 2))
    Bf[n:, :] = phi / m[:, None]
    return A, BQ, Bf


def _expm(M: np.ndarray) -> np.ndarray:
    """``exp(M)`` of a square matrix by the kernel, on a fresh work buffer (9 ``n^2``)."""
    n = M.shape[0]
    w = np.zeros(9 * n * n)
    w[:n * n] = M.ravel()
    off = pade_expm(w, 0, n)
    return w[off:off + n * n].reshape(n, n)


def van_loan_matrix(A, B_Q, B_f, excitation_hz: float) -> np.ndarray:
    """Van Loan's block matrix (module docstring), ``(2N + 6)`` square, of the state matrix ``A``
    (2N, 2N), the excitation and force inputs ``B_Q``, ``B_f`` (2N, 2) at ``excitation_hz`` [Hz]:
    ``exp(h M)`` holds the exact maps over a step ``h`` (:func:`discretize`)."""
    om = 2.0 * math.pi * excitation_hz
    A = np.asarray(A, dtype=float)
    m = A.shape[0]
    M = np.zeros((m + 6, m + 6))
    M[:m, :m] = A
    M[:m, m:m + 2] = B_Q
    M[:m, m + 2:m + 4] = B_f
    M[m:m + 2, m:m + 2] = [[0.0, -om], [om, 0.0]]
    M[m + 2:m + 4, m + 4:m + 6] = np.eye(2)
    return M


def discretize(A, B_Q, B_f, excitation_hz: float, h: float) -> DiscreteModal:
    """Exact maps over a step ``h`` [s] for excitation frequency ``excitation_hz`` [Hz].

    Van Loan's block matrix exponential (module docstring) of the
    ``(2N + 6)`` square matrix ``h M``, by the Pade kernel
    :func:`oscillator.model._discretize_kernels.expm` that the native
    oscillator FMU is compiled from (Al-Mohy & Higham 2009, the algorithm of
    :func:`scipy.linalg.expm`; agrees with it to round-off).
    """
    h = check_scalar("h", h, minimum=0.0, strict=True)
    M = van_loan_matrix(A, B_Q, B_f, check_scalar("excitation_hz", excitation_hz, minimum=0.0))
    m = M.shape[0] - 6
    E = _expm(M * h)
    return DiscreteModal(h, E[:m, :m].copy(), E[:m, m:m + 2].copy(), E[:m, m + 2:m + 4].copy(),
                         E[:m, m + 4:m + 6].copy())


class ModalPropagator:
    """Exact propagation of the modal structure under a piecewise-linear force.

    Parameters
    ----------
    mass, freq_hz, damping_ratio, mode_shape, force_amplitude, force_phase_deg
        As :func:`modal_state_space` (Table 1 of the paper is
        ``oscillator.ModalSystem.yang_menq()``, see :meth:`from_system`).
    excitation_hz : float
        Excitation frequency ``omega / 2 pi`` [Hz] (>= 0).

    Notes
    -----
    The maps of the last few step sizes are kept, so a fixed or alternating
    step costs one matrix exponential per distinct ``h``.
    """

    def __init__(self, mass, freq_hz, damping_ratio, mode_shape, force_amplitude=None,
                 force_phase_deg=None, *, excitation_hz: float = 0.0) -> None:
        self.A, self.B_Q, self.B_f = modal_state_space(mass, freq_hz, damping_ratio, mode_shape,
                                                       force_amplitude, force_phase_deg)
        self.n_modes = self.A.shape[0] // 2
        self.mode_shape = np.asarray(mode_shape, dtype=float).reshape(self.n_modes, 2).copy()
        self.excitation_hz = check_scalar("excitation_hz", excitation_hz)
        self.omega = 2.0 * math.pi * self.excitation_hz
        self._maps: dict = {}
        self._adv: dict = {}

    @classmethod
    def from_system(cls, system, excitation_hz: float) -> "ModalPropagator":
        """From an :class:`oscillator.ModalSystem` (duck-typed attributes)."""
        return cls(system.mass, system.freq_hz, system.damping_ratio, system.mode_shape,
                   system.force_amplitude, system.force_phase_deg, excitation_hz=excitation_hz)

    def maps(self, h: float) -> DiscreteModal:
        """The exact one-step maps for step ``h`` [s] (cached)."""
        return self._entry(h)[0]

    def _entry(self, h: float):
        e = self._maps.get(h)
        if e is None:
            d = discretize(self.A, self.B_Q, self.B_f, self.excitation_hz, h)
            stacked = np.hstack([d.Phi, d.Gamma_e, d.Gamma_0, d.Gamma_1])
            if len(self._maps) >= 8:
                self._maps.pop(next(iter(self._maps)))
            e = self._maps[h] = (d, stacked)
        return e

    @property
    def output_matrix(self) -> np.ndarray:
        """``C`` with ``(x, y, v_x, v_y) = C z``, shape (4, 2N)."""
        n = self.n_modes
        C = np.zeros((4, 2 * n))
        C[0:2, :n] = self.mode_shape.T
        C[2:4, n:] = self.mode_shape.T
        return C

    def step(self, z, t: float, h: float, f, s=(0.0, 0.0), out=None) -> np.ndarray:
        """State at ``t + h`` from state ``z`` (``(q, q_dot)``, shape (2N,)) at time ``t`` [s].

        ``f`` [N] is the force on the body at ``t`` and ``s`` [N/s] its rate
        over the step (first-order hold; ``(0, 0)``: zero-order hold).  One
        product with the stacked maps ``[Phi, Gamma_e, Gamma_0, Gamma_1]``.
        """
        stacked = self._entry(h)[1]
        wt = self.omega * t
        w = np.concatenate((np.asarray(z, dtype=float),
                            (math.cos(wt), math.sin(wt), f[0], f[1], s[0], s[1])))
        res = stacked @ w
        if out is not None:
            out[:] = res
            return out
        return res

    def advance(self, z, t: float, h: float, f, s=(0.0, 0.0)):
        """``(z(t + h), (x, y, v_x, v_y)(t + h))`` as lists: :meth:`step` and :meth:`contact_motion` at once.

        The fast path of the oscillator FMU: one product of the stacked maps
        and their output rows, ``(2N + 4, 2N + 6)``, with
        ``(z, cos(omega t), sin(omega t), f, s)``; same arguments as :meth:`step`.
        """
        big = self._adv.get(h)
        if big is None:
            stacked = self._entry(h)[1]
            big = self._adv[h] = np.vstack([stacked, self._output() @ stacked])
            if len(self._adv) > 8:
                self._adv.pop(next(iter(self._adv)))
        wt = self.omega * t
        r = big.dot(np.array([*z, math.cos(wt), math.sin(wt), f[0], f[1], s[0], s[1]])).tolist()
        m = 2 * self.n_modes
        return r[:m], r[m:]

    def _output(self):
        C = self.__dict__.get("_C")
        if C is None:
            C = self._C = self.output_matrix
        return C

    def contact_motion(self, z) -> np.ndarray:
        """``(x, y, v_x, v_y)`` of the contact point for state ``z`` [m, m/s]."""
        return self._output() @ np.asarray(z, dtype=float)
