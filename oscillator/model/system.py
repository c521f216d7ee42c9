"""Modal structures with 2D friction contacts (Yang & Menq 1998, Section 5).

The structure is described by ``N`` modes (modal mass ``m_r`` [kg], natural
frequency ``f_r`` [Hz], damping ratio ``zeta_r`` [1], mode shape
``phi_r = (phi_rx, phi_ry)`` at the contact [1] and a modal excitation
``Q_r cos(omega t + alpha_r)`` [N]).  The physical displacement of the contact
point is ``u = (x, y) = sum_r phi_r q_r`` [m] and, with ``f = k (u - w)`` the
force of the contact element *on the ground* (``-f`` acts on the structure),

.. math::

    m_r \\left(\\ddot q_r + 2 \\zeta_r \\omega_r \\dot q_r + \\omega_r^2 q_r\\right)
    = Q_r \\cos(\\omega t + \\alpha_r) - \\boldsymbol\\phi_r^T \\mathbf f .

The two linear limits are exact: ``n = 0`` (no contact, ``f = 0``) and the fully
stuck contact (``w = 0``, ``f = k u``: the contact stiffness ``Phi^T k Phi`` is
added to the modal stiffness).  Table 1 of the paper is
:meth:`ModalSystem.yang_menq`.  Contacts: :mod:`oscillator.model.contacts`;
model files: :meth:`ModalSystem.from_file` (:mod:`oscillator.model.io`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from contact.validation import FrictionInputError, as_float_array, check_scalar, check_stiffness, raise_nonfinite

from .contacts import ContactSpec, NormalLoad, check_contacts, resolve_contact
from .io import model_fields, read_model

__all__ = ["ModalSystem", "load_modal_model", "model_from_dict", "MAX_MODAL"]

#: Bound on the derived modal quantities of a :class:`ModalSystem`: the modal
#: stiffness ``m_r (2 pi f_r)^2`` [N/m] (in ``[1 / MAX_MODAL, MAX_MODAL]``), the modal
#: damping ``2 zeta_r (2 pi f_r) m_r`` [N s/m], ``1 / m_r`` [1/kg], the excitation
#: ``Q_r`` [N] and the stuck contact stiffness ``phi_r^T k phi_r`` (3D: also ``kn phi_rz^2``) [N/m] (each
#: ``<= MAX_MODAL``), so that the dynamic stiffness and the receptances stay finite;
#: a violation is reported against the field the user gave.
MAX_MODAL = 1e300


def _vector(name: str, value: Any, n: int | None, *, minimum: float | None = None,
            strict: bool = False) -> np.ndarray:
    arr = np.atleast_1d(as_float_array(name, value)) if not isinstance(value, str) else None
    if arr is None or arr.ndim != 1:
        raise FrictionInputError(f"`{name}` must be a 1D array of real numbers, got {value!r:.40}")
    if n is not None and arr.shape[0] != n:
        raise FrictionInputError(
            f"`{name}` must have one entry per mode ({n}), got shape {arr.shape}")
    if arr.shape[0] == 0:
        raise FrictionInputError(f"`{name}` must hold at least one mode, got an empty array")
    if not np.all(np.isfinite(arr)):
        raise_nonfinite(name, arr)
    if minimum is not None:
        bad = ~(arr > minimum) if strict else ~(arr >= minimum)
        if np.any(bad):
            rule = ">" if strict else ">="
            i = int(np.argmax(bad))
            raise FrictionInputError(f"`{name}` must be {rule} {minimum:g}, got {float(arr[i])!r} (mode {i})")
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


def _check_modal_scale(mass: np.ndarray, freq_hz: np.ndarray, damping_ratio: np.ndarray) -> None:
    """Raise if a derived modal quantity leaves its range (:data:`MAX_MODAL`), naming the input
    field that drives it (the factor of largest magnitude) and the value it may take."""
    lim = np.log10(MAX_MODAL)
    with np.errstate(divide="ignore"):
        lm, lw, lz = np.log10(mass), np.log10(2.0 * np.pi) + np.log10(freq_hz), np.log10(2.0) + np.log10(damping_ratio)
    i = int(np.argmax(-lm))
    if -lm[i] > lim:
        raise FrictionInputError(f"`mass` must be >= {1.0 / MAX_MODAL:g} (its inverse enters the "
                                 f"receptance), got {float(mass[i])!r} (mode {i})")
    stiffness = "modal stiffness mass * (2 pi freq_hz)^2 [N/m]"
    # (quantity, bound side, factors as (field, power, log10 of the field's factor) per mode)
    for what, side, terms in ((stiffness, 1, (("mass", 1, lm), ("freq_hz", 2, lw))),
                              (stiffness, -1, (("mass", 1, lm), ("freq_hz", 2, lw))),
                              ("modal damping 2 damping_ratio (2 pi freq_hz) mass [N s/m]", 1,
                               (("damping_ratio", 1, lz), ("freq_hz", 1, lw), ("mass", 1, lm)))):
        total = sum(p * lg for _, p, lg in terms)
        bad = side * total > lim
        if not np.any(bad):
            continue
        i = int(np.argmax(bad))
        field, p, lg = max(terms, key=lambda t: side * t[1] * t[2][i])
        value = {"mass": mass, "freq_hz": freq_hz, "damping_ratio": damping_ratio}[field][i]
        bound = value * 10.0 ** ((side * lim - total[i]) / p)
        rule, limit = ("<=", f"<= {MAX_MODAL:g}") if side > 0 else (">=", f">= {1.0 / MAX_MODAL:g}")
        raise FrictionInputError(f"`{field}` must be {rule} {bound:.4g} (mode {i}) so that the {what} stays "
                                 f"{limit}, got {float(value)!r}")


def _check_stuck_scale(shape_name: str, k_name: str, shp: np.ndarray, k: np.ndarray,
                       what: str = "the stuck contact stiffness phi_r^T k phi_r") -> None:
    """Raise if the stuck contact stiffness ``|phi_r|^2 |k|`` of a mode exceeds :data:`MAX_MODAL`,
    naming the mode shape or the stiffness (whichever is further from 1); ``what`` names the
    quantity (a 3D contact's normal column: ``kn phi_rz^2``)."""
    with np.errstate(divide="ignore"):
        lp = 2.0 * np.log10(np.max(np.abs(shp), axis=1))
    lk = np.log10(np.max(np.abs(k)))
    total = lp + lk
    lim = np.log10(MAX_MODAL)
    if np.any(total > lim):
        i = int(np.argmax(total > lim))
        name = shape_name if lp[i] >= lk else k_name
        raise FrictionInputError(f"`{name}` is too large: {what} "
                                 f"of mode {i} (about 10^{total[i]:.0f} N/m) must stay <= {MAX_MODAL:g}")


@dataclass(frozen=True, eq=False)
class ModalSystem:
    """``N`` modes of a structure with one 2D friction contact at ``(x, y)``.

    Parameters
    ----------
    mass : array_like, shape (N,)
        Modal masses ``m_r`` [kg], ``> 0``.
    freq_hz : array_like, shape (N,)
        Natural frequencies ``f_r`` [Hz], ``> 0``.
    damping_ratio : array_like, shape (N,)
        Modal damping ratios ``zeta_r`` [1], ``>= 0``.
    mode_shape : array_like, shape (N, 2)
        ``(phi_rx, phi_ry)``: mode shape of mode ``r`` at the contact, in its two
        tangential directions [1].
    force_amplitude : array_like, shape (N,)
        Modal excitation amplitudes ``Q_r`` [N], ``>= 0``.
    force_phase_deg : array_like, shape (N,), optional
        Modal excitation phases ``alpha_r`` [deg] (default 0).
    contact_stiffness : float or array_like, shape (2, 2), optional
        Default contact stiffness ``k`` [N/m] for :meth:`contact` (default
        ``diag(20, 20)``, the paper's value).
    mu : float, optional
        Default friction coefficient (default 0.5, the paper's value).
    contacts : sequence of ModalContact, optional
        Several contacts, each with its own mode shapes, stiffness, ``mu``
        and normal load (:class:`oscillator.model.contacts.ModalContact`; used by
        :func:`oscillator.multi_harmonic_balance`).  Default: none (the
        single contact above, ``mode_shape``, ``contact_stiffness``, ``mu``).

    Notes
    -----
    Equation of motion of mode ``r`` (Section 5.1 of the paper; ``f`` is the
    contact force on the ground, ``f = k (u - w)``, ``u = Phi q``):

    .. math::

        m_r (\\ddot q_r + 2 \\zeta_r \\omega_r \\dot q_r + \\omega_r^2 q_r)
        = Q_r \\cos(\\omega t + \\alpha_r) - \\boldsymbol\\phi_r^T \\mathbf f,
        \\qquad \\omega_r = 2 \\pi f_r .

    Modal damping ``c_r = 2 zeta_r omega_r m_r`` is a fixed viscous coefficient:
    it does not change when the contact stiffness is added (stuck limit).
    """

    mass: np.ndarray
    freq_hz: np.ndarray
    damping_ratio: np.ndarray
    mode_shape: np.ndarray
    force_amplitude: np.ndarray
    force_phase_deg: np.ndarray = field(default=None)  # type: ignore[assignment]
    contact_stiffness: np.ndarray = field(default=None)  # type: ignore[assignment]
    mu: float = 0.5
    contacts: tuple = ()

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        mass = _vector("mass", self.mass, None, minimum=0.0, strict=True)
        n = mass.shape[0]
        set_(self, "mass", mass)
        set_(self, "freq_hz", _vector("freq_hz", self.freq_hz, n, minimum=0.0, strict=True))
        set_(self, "damping_ratio", _vector("damping_ratio", self.damping_ratio, n, minimum=0.0))
        _check_modal_scale(self.mass, self.freq_hz, self.damping_ratio)
        shp = as_float_array("mode_shape", self.mode_shape)
        if shp.ndim == 1 and n == 1 and shp.shape == (2,):
            shp = shp.reshape(1, 2)
        if shp.shape != (n, 2):
            raise FrictionInputError(
                f"`mode_shape` must have shape ({n}, 2) (one (x, y) pair per mode), got shape {shp.shape}")
        if not np.all(np.isfinite(shp)):
            raise_nonfinite("mode_shape", shp)
        shp = shp.copy()
        shp.setflags(write=False)
        set_(self, "mode_shape", shp)
        set_(self, "force_amplitude", _vector("force_amplitude", self.force_amplitude, n, minimum=0.0))
        if np.any(self.force_amplitude > MAX_MODAL):
            i = int(np.argmax(self.force_amplitude > MAX_MODAL))
            raise FrictionInputError(f"`force_amplitude` must be <= {MAX_MODAL:g}, "
                                     f"got {float(self.force_amplitude[i])!r} (mode {i})")
        ph = np.zeros(n) if self.force_phase_deg is None else self.force_phase_deg
        set_(self, "force_phase_deg", _vector("force_phase_deg", ph, n))
        k = np.diag([20.0, 20.0]) if self.contact_stiffness is None else self.contact_stiffness
        k = check_stiffness(k, "contact_stiffness")
        k.setflags(write=False)
        set_(self, "contact_stiffness", k)
        set_(self, "mu", check_scalar("mu", self.mu))
        if self.contacts is None:
            set_(self, "contacts", ())
        if not isinstance(self.contacts, (tuple, list)):
            raise FrictionInputError(
                f"`contacts` must be a sequence of ModalContact, got {type(self.contacts).__name__}")
        if self.contacts:
            set_(self, "contacts", tuple(check_contacts(self, self.contacts)))
        for i, c in enumerate(self.contacts):
            _check_stuck_scale(f"contacts[{i}].mode_shape", f"contacts[{i}].k", c.mode_shape[:, :2], c.k)
            if c.is_3d:            # the normal spring of a closed contact, kn phi_rz^2
                _check_stuck_scale(f"contacts[{i}].mode_shape", f"contacts[{i}].kn", c.mode_shape[:, 2:3],
                                   np.array([[c.kn]]), "the normal contact stiffness kn phi_rz^2")
        _check_stuck_scale("mode_shape", "contact_stiffness", shp, k)

    # ------------------------------------------------------------ factories
    @classmethod
    def from_file(cls, path, *, allowed_dirs=()) -> "ModalSystem":
        """Modal model from a file (JSON with its contacts, or a CSV mode table).

        The format is documented in ``docs/mhb.md`` and
        :mod:`oscillator.model.io`; invalid files raise
        :class:`contact.FrictionInputError` naming the field.  A ``"modes"``
        CSV must lie in the model file's folder or one of ``allowed_dirs``
        (:func:`oscillator.model.io.read_model`, which also states the size limits).
        """
        return cls(**read_model(path, allowed_dirs=allowed_dirs))

    @classmethod
    def yang_menq(cls) -> "ModalSystem":
        """Table 1 of Yang & Menq (1998): the 2DOF oscillator of Figure 7.

        Two modes, unit modal masses, 0.9 and 1.1 Hz, damping ratio 0.02,
        mode shapes ``(1, 1)`` and ``(1, -1)``, excitation ``1.0 /_ 0 deg`` on
        both; contact ``k = diag(20, 20)`` [N/m], ``mu = 0.5``.
        """
        return cls(mass=[1.0, 1.0], freq_hz=[0.9, 1.1], damping_ratio=[0.02, 0.02],
                   mode_shape=[[1.0, 1.0], [1.0, -1.0]], force_amplitude=[1.0, 1.0],
                   force_phase_deg=[0.0, 0.0], contact_stiffness=np.diag([20.0, 20.0]), mu=0.5)

    # ---------------------------------------------------------- properties
    @property
    def n_modes(self) -> int:
        return int(self.mass.shape[0])

    @property
    def omega(self) -> np.ndarray:
        """Natural circular frequencies ``omega_r`` [rad/s], shape (N,)."""
        return 2.0 * np.pi * self.freq_hz

    @property
    def modal_force(self) -> np.ndarray:
        """Complex modal excitation ``Q_r exp(i alpha_r)`` [N], shape (N,)."""
        return self.force_amplitude * np.exp(1j * np.deg2rad(self.force_phase_deg))

    def __repr__(self) -> str:
        return (f"ModalSystem(n_modes={self.n_modes}, freq_hz={self.freq_hz.tolist()}, "
                f"damping_ratio={self.damping_ratio.tolist()}, mu={self.mu})")

    # -------------------------------------------------------------- contact
    def contact(self, normal_load: NormalLoad) -> ContactSpec:
        """The system's default contact (``contact_stiffness``, ``mu``) at a normal load.

        Parameters
        ----------
        normal_load : float or "stuck"
            ``n`` [N] ``>= 0``, or ``"stuck"`` for the fully stuck limit.
        """
        return resolve_contact(self, normal_load)

    # --------------------------------------------------------------- linear
    def receptance(self, freq_hz) -> np.ndarray:
        """Modal receptances ``H_r = 1 / (m_r (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega))``.

        Parameters
        ----------
        freq_hz : array_like, shape S
            Excitation frequencies [Hz].

        Returns
        -------
        ndarray, complex, shape S + (N,)  [m/N]
        """
        w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)[..., None]
        wr = self.omega
        return 1.0 / (self.mass * (wr * wr - w * w + 2j * self.damping_ratio * wr * w))

    def dynamic_stiffness(self, freq_hz, stuck: bool = False, k=None) -> np.ndarray:
        """Modal dynamic stiffness matrix, shape S + (N, N) [N/m].

        ``diag(m_r (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega))``, plus
        ``Phi^T k Phi`` when ``stuck`` (``k`` defaults to ``contact_stiffness``).
        """
        w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)[..., None]
        wr = self.omega
        d = self.mass * (wr * wr - w * w + 2j * self.damping_ratio * wr * w)
        out = d[..., :, None] * np.eye(self.n_modes)
        if stuck:
            kk = self.contact_stiffness if k is None else check_stiffness(k)
            out = out + self.mode_shape @ kk @ self.mode_shape.T
        return out

    def contact_receptance(self, freq_hz) -> np.ndarray:
        """``G = Phi^T-condensed receptance`` at the contact, shape S + (2, 2) [m/N].

        ``G(omega) = sum_r phi_r phi_r^T H_r(omega)``: the contact displacement
        produced by a unit harmonic force on the structure.
        """
        h = self.receptance(freq_hz)
        p = self.mode_shape
        return np.einsum("...r,ri,rj->...ij", h, p, p)

    def free_response(self, freq_hz) -> np.ndarray:
        """Contact displacement amplitudes without contact (``n = 0``).

        Returns
        -------
        ndarray, complex, shape S + (2,)
            ``(X, Y)`` [m] with ``x(t) = Re(X exp(i omega t))``.
        """
        h = self.receptance(freq_hz)
        return np.einsum("...r,ri->...i", h * self.modal_force, self.mode_shape)

    def stuck_modal_response(self, freq_hz, k=None) -> np.ndarray:
        """Modal amplitudes of the fully stuck limit, shape S + (N,) [m].

        Closed form ``q = (K - omega^2 M + i omega C + Phi^T k Phi)^{-1} Q``.
        """
        d = self.dynamic_stiffness(freq_hz, stuck=True, k=k)
        qf = np.broadcast_to(self.modal_force, d.shape[:-1])
        return np.linalg.solve(d, qf[..., None])[..., 0]

    def stuck_response(self, freq_hz, k=None) -> np.ndarray:
        """Contact displacement amplitudes ``(X, Y)`` [m] of the fully stuck limit."""
        return self.stuck_modal_response(freq_hz, k) @ self.mode_shape

    def natural_frequencies(self, stuck: bool = False, k=None) -> np.ndarray:
        """Undamped natural frequencies [Hz] of the free or stuck system, ascending.

        Free: the modal ``f_r``.  Stuck: eigenvalues of
        ``M^{-1} (K + Phi^T k Phi)`` (Section 5.2: 0.9 / 1.1 Hz become
        1.35 / 1.49 Hz for Table 1).
        """
        if not stuck:
            return np.sort(self.freq_hz.copy())
        kk = self.contact_stiffness if k is None else check_stiffness(k)
        K = np.diag(self.mass * self.omega ** 2) + self.mode_shape @ kk @ self.mode_shape.T
        minv_sqrt = 1.0 / np.sqrt(self.mass)
        A = minv_sqrt[:, None] * K * minv_sqrt[None, :]
        lam = np.linalg.eigvalsh(A)
        return np.sqrt(np.maximum(lam, 0.0)) / (2.0 * np.pi)


def load_modal_model(path, *, allowed_dirs=()) -> ModalSystem:
    """Read a modal model file: ``.json`` (with contacts) or ``.csv`` (modes only).

    Returns
    -------
    ModalSystem
        With ``contacts`` for a JSON file; a CSV file gives a system with the
        default contact (columns ``phi_x``, ``phi_y`` are its mode shapes).

    Raises
    ------
    FrictionInputError
        Unreadable file or invalid content; the message names the field.
    """
    return ModalSystem.from_file(path, allowed_dirs=allowed_dirs)


def model_from_dict(d: dict, base_dir: str = ".", source: str = "model", *,
                    allowed_dirs=()) -> ModalSystem:
    """A :class:`ModalSystem` (with its contacts) from a parsed JSON model.

    See :mod:`oscillator.model.io` for the fields.  ``base_dir`` resolves a
    ``"modes"`` CSV path, which must lie inside it or one of ``allowed_dirs``.
    """
    return ModalSystem(**model_fields(d, base_dir, source, allowed_dirs=allowed_dirs))
