"""The friction contacts of a modal model: their types, the one "stuck" encoding, resolution.

A contact of a modal structure (Yang & Menq 1998, Section 5, generalised to
several contacts) is a 2D stick-slip element of stiffness ``k`` (2x2 SPD) in
series with a Coulomb point of friction coefficient ``mu`` under a normal
load ``n`` (eqs. 1-3).  Two types describe it:

:class:`ContactSpec`
    A resolved contact of the single-contact solvers (harmonic balance, time
    integration, co-simulation): ``k``, ``mu`` and a constant ``n`` [N].
:class:`ModalContact`
    A contact of a modal model with its own mode shapes (N, 2), ``k``,
    ``mu``, a normal load with harmonics of the excitation frequency, a name
    and return-mapping substeps (multi-harmonic balance, model files).

**Stuck.**  The fully stuck (bonded) limit is the limit ``n -> infinity``, and
that is its one encoding in both types: ``normal_load`` is ``math.inf``
(:class:`ContactSpec`) or the harmonics ``[inf]`` (:class:`ModalContact`), and
``.stuck`` tests it.  :data:`STUCK` (``"stuck"``) is how it is spelt at the
edges (arguments, JSON, labels); :func:`is_stuck` recognises every accepted
spelling (``"stuck"``, ``"inf"``, ``"infinity"``, ``math.inf``).

:func:`resolve_contact` and :func:`resolve_contacts` turn what the solvers
accept (a normal load, ``"stuck"``, a :class:`contact.Contact2D`, a
:class:`ContactSpec`, :class:`ModalContact` objects) into these types against
a system's defaults; :func:`stiffness_eig` is the one eigendecomposition of a
2x2 stiffness used by every solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, List, Sequence, Union

import numpy as np

from contact.validation import (FrictionInputError, as_float_array, check_int, check_scalar, check_stiffness,
                                 raise_nonfinite)
from contact._stiffness_kernels import stiffness_eig as _eig_kernel
from contact.law import Contact2D

__all__ = ["STUCK", "NormalLoad", "ContactSpec", "ModalContact", "is_stuck", "normal_load_harmonics",
           "stiffness_eig", "kernel_stiffness", "check_contacts", "resolve_contact", "resolve_contacts"]

#: How the fully stuck limit (``n -> infinity``) is spelt in arguments, JSON and labels.
STUCK = "stuck"

NormalLoad = Union[float, str]

_STUCK_WORDS = ("stuck", "inf", "infinity")


def is_stuck(value: Any) -> bool:
    """True if ``value`` spells the fully stuck limit: ``"stuck"``, ``"inf"``, ``"infinity"``
    (any case, surrounding blanks ignored) or ``+inf``."""
    if isinstance(value, str):
        return value.strip().lower() in _STUCK_WORDS
    if isinstance(value, (bool, dict, list, tuple)):
        return False
    try:
        if np.ndim(value) != 0:
            return False
        n = float(value)
    except (TypeError, ValueError):
        return False
    return math.isinf(n) and n > 0


def stiffness_eig(k) -> tuple:
    """Eigendecomposition of a symmetric 2x2 stiffness ``k`` [N/m].

    Returns ``(kxx, kxy, kyy, c, s, k1, k2)``: the entries, the rotation
    ``(c, s) = (cos th, sin th)`` with ``tan 2 th = 2 kxy / (kxx - kyy)``, and
    the eigenvalues ``k1`` (along ``(c, s)``) and ``k2`` (along ``(-s, c)``),
    the form the return-mapping kernels take (``contact._law_kernels``).
    """
    kxx, kxy, kyy = float(k[0, 0]), float(k[0, 1]), float(k[1, 1])
    c, s, k1, k2 = _eig_kernel(kxx, kxy, kyy)
    return kxx, kxy, kyy, c, s, k1, k2


def kernel_stiffness(k) -> np.ndarray:
    """``(k, kxx, kxy, kyy, c, s, k1, k2)``, shape (8,): the stiffness row of the
    ``contact._law_jac_kernels`` dispatch (``k = kxx``, used when isotropic)."""
    kxx, kxy, kyy, c, s, k1, k2 = stiffness_eig(k)
    return np.array([kxx, kxx, kxy, kyy, c, s, k1, k2])


def normal_load_harmonics(name: str, value: Any) -> np.ndarray:
    """Validate a normal load: a number ``>= 0``, the stuck limit, or harmonics.

    Harmonics: a mapping ``{"mean": n0, "harmonics": [[re, im], ...]}`` or a
    complex sequence ``(n0, N_1, ..., N_H)`` with
    ``n(t) = n0 + Re sum_h N_h exp(i h omega t)`` [N]; ``n0`` real.  A load
    that reaches ``n(t) <= 0`` is valid (separation: zero force there).

    Returns
    -------
    ndarray, complex, shape (H + 1,), read-only
        ``[inf]`` for the stuck limit (:func:`is_stuck`).
    """
    if is_stuck(value):
        return _frozen(np.array([math.inf], dtype=complex))
    value = _load_number(name, value, "a number >= 0, 'stuck' or harmonics")
    try:
        ndim = np.ndim(value) if not isinstance(value, dict) else -1
    except (TypeError, ValueError):  # a ragged list
        raise FrictionInputError(f"`{name}` harmonics must be a flat list of numbers, got {value!r:.40}") from None
    if isinstance(value, dict):
        out = _harmonics_mapping(name, value)
    elif ndim == 0:
        try:
            n = float(value)
        except (TypeError, ValueError):
            raise FrictionInputError(
                f"`{name}` must be a number >= 0, 'stuck' or harmonics, got {value!r}") from None
        out = np.array([check_scalar(name, n)], dtype=complex)
    else:
        try:
            out = np.asarray(value, dtype=complex).ravel()
        except (TypeError, ValueError):
            raise FrictionInputError(f"`{name}` must be a number, 'stuck' or harmonics, got {value!r:.40}") from None
        if out.size == 0 or not np.all(np.isfinite(out)):
            raise FrictionInputError(f"`{name}` harmonics must be finite and non-empty, got {value!r:.40}")
        if out[0].imag != 0.0:
            raise FrictionInputError(f"`{name}` mean (entry 0) must be real, got {out[0]!r}")
    if out.size == 1 and out[0].real < 0:
        raise FrictionInputError(f"`{name}` must be >= 0, got {out[0].real!r}")
    return _frozen(out)


def _load_number(name: str, value: Any, accepted: str) -> Any:
    """A normal load that is not the stuck limit, as written: a string parsed as a number, a bool
    refused (``True`` is not a load), anything else returned as it is.  ``accepted`` names what
    ``name`` may be in the error ("a number >= 0 or 'stuck'")."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            raise FrictionInputError(f"`{name}` must be {accepted}, got {value!r:.40}") from None
    if isinstance(value, bool):
        raise FrictionInputError(f"`{name}` must be {accepted}, got {value!r}")
    return value


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


def _harmonics_mapping(name: str, value: dict) -> np.ndarray:
    unknown = set(value) - {"mean", "harmonics"}
    if unknown:
        raise FrictionInputError(f"`{name}` has unknown key(s) {sorted(unknown)!r:.40} "
                                 "(allowed: 'mean', 'harmonics')")
    if "mean" not in value:
        raise FrictionInputError(f"`{name}.mean` is missing")
    n0 = check_scalar(f"{name}.mean", value["mean"], minimum=None)
    hs = value.get("harmonics", [])
    try:
        arr = np.asarray(hs, dtype=float)
    except (TypeError, ValueError):
        raise FrictionInputError(
            f"`{name}.harmonics` must be a list of [re, im] pairs, got {hs!r:.40}") from None
    if arr.size == 0:
        arr = arr.reshape(0, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise FrictionInputError(
            f"`{name}.harmonics` must be a list of [re, im] pairs, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise_nonfinite(f"{name}.harmonics", arr)
    return np.concatenate([[n0], arr[:, 0] + 1j * arr[:, 1]]).astype(complex)


def _isotropic(k: np.ndarray) -> bool:
    return bool(k[0, 1] == 0.0 and k[0, 0] == k[1, 1])


@dataclass(frozen=True, eq=False)
class ContactSpec:
    """A resolved contact of the single-contact solvers: stiffness, friction, constant load.

    Attributes
    ----------
    k : ndarray, shape (2, 2)
        Contact stiffness [N/m].
    mu : float
        Friction coefficient [1].
    normal_load : float
        Normal load [N]; ``math.inf`` for the fully stuck limit (the one
        encoding of "stuck", see the module docstring).
    """

    k: np.ndarray
    mu: float
    normal_load: float

    @property
    def slip_limit(self) -> float:
        """``mu * n`` [N] (``inf`` when stuck, ``0`` when free)."""
        if self.stuck:
            return math.inf
        return self.mu * self.normal_load

    @property
    def stuck(self) -> bool:
        return math.isinf(self.normal_load)

    @property
    def free(self) -> bool:
        return self.slip_limit == 0.0

    @property
    def isotropic(self) -> bool:
        return _isotropic(self.k)

    @property
    def label(self) -> NormalLoad:
        """The normal load as given on the CLI: a float or ``"stuck"``."""
        return STUCK if self.stuck else float(self.normal_load)


@dataclass(frozen=True, eq=False)
class ModalContact:
    """One 2D friction contact of a modal model.

    Parameters
    ----------
    mode_shape : array_like, shape (N, 2)
        ``(phi_rx, phi_ry)``: the mode shapes of the ``N`` modes at the
        contact, in its two tangential directions [1].  The relative
        displacement of the contact (to the ground) is ``u = Phi^T q`` [m].
    k : float or array_like, shape (2, 2)
        Contact stiffness [N/m], symmetric positive definite (scalar:
        isotropic).
    mu : float
        Friction coefficient [1], ``>= 0``.
    normal_load : float, "stuck" or harmonics
        ``n >= 0`` [N]; ``"stuck"`` (bonded, ``f = k u``); or the harmonics
        ``(n0, N_1, ..., N_H)`` (complex) of
        ``n(t) = n0 + Re sum_h N_h e^{i h omega t}`` in the excitation
        frequency ``omega`` (also ``{"mean": n0, "harmonics": [[re, im], ...]}``).
        The slip limit is ``mu max(n(t), 0)``: zero force while separated.
        Stored as the complex harmonics, shape (H + 1,); stuck is ``[inf]``
        (:func:`normal_load_harmonics`).
    name : str, optional
    substeps : int, optional
        Anisotropic ``k``: backward-Euler return mappings per sample interval
        (default 1; the return mapping is first order in the slip increment).
    kn, n0 : float, optional
        A **3D contact** (``contact.law3d.Contact3D``): normal stiffness
        ``kn > 0`` [N/m] and preload ``n0 >= 0`` [N] at zero normal
        displacement; the normal load follows the motion,
        ``n = max(0, n0 + kn u_z)`` (open at ``n = 0``), instead of a given
        ``normal_load`` (leave it at its default).  ``mode_shape`` may then
        have a third column ``phi_rz`` (normal, ``u_z > 0`` presses; shape
        (N, 3); an (N, 2) shape means ``phi_rz = 0``) and is stored as (N, 3).
        ``u = 0`` is the static equilibrium under the preload: the structure
        feels ``-(f_x, f_y, n - n0)`` (a static force balances ``n0``).
        ``normal_load`` is stored as ``[n0]``.
    """

    mode_shape: np.ndarray
    k: Any = 20.0
    mu: float = 0.5
    normal_load: Any = 0.0
    name: str = "contact"
    substeps: int = 1
    kn: Any = None
    n0: Any = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        pre = f"contacts[{self.name}]" if self.name else "contact"
        shp = as_float_array(f"{pre}.mode_shape", self.mode_shape) if not isinstance(self.mode_shape, str) else None
        if shp is None or shp.ndim not in (1, 2):
            raise FrictionInputError(f"`{pre}.mode_shape` must be an (N, 2) array, got {self.mode_shape!r:.40}")
        three = self.kn is not None or self.n0 is not None
        if shp.ndim == 1 and shp.shape in ((2,), (3,)):
            shp = shp.reshape(1, -1)
        if shp.ndim != 2 or shp.shape[1] not in (2, 3) or shp.shape[0] < 1:
            raise FrictionInputError(
                f"`{pre}.mode_shape` must have shape (N, 2) or (N, 3) (one (x, y[, z]) row per mode), "
                f"got shape {shp.shape}")
        if shp.shape[1] == 3 and not three:
            raise FrictionInputError(
                f"`{pre}.mode_shape` must have shape (N, 2) for a 2D contact (a normal column z needs "
                f"`kn` and `n0`: a 3D contact), got shape {shp.shape}")
        if not np.all(np.isfinite(shp)):
            raise_nonfinite(f"{pre}.mode_shape", shp)
        if three and shp.shape[1] == 2:
            shp = np.column_stack([shp, np.zeros(shp.shape[0])])
        set_(self, "mode_shape", _frozen(shp.copy()))
        set_(self, "k", _frozen(check_stiffness(self.k, f"{pre}.k")))
        set_(self, "mu", check_scalar(f"{pre}.mu", self.mu))
        if three:
            _check_3d(self, pre)
        else:
            set_(self, "normal_load", normal_load_harmonics(f"{pre}.normal_load", self.normal_load))
        set_(self, "substeps", check_int(f"{pre}.substeps", self.substeps, 1))
        if not isinstance(self.name, str):
            raise FrictionInputError(f"`contact.name` must be a string, got {self.name!r}")

    @property
    def n_modes(self) -> int:
        return int(self.mode_shape.shape[0])

    @property
    def is_3d(self) -> bool:
        """A 3D contact (``kn``, ``n0``: the normal load follows the normal motion)."""
        return self.kn is not None

    @property
    def stuck(self) -> bool:
        return math.isinf(self.normal_load[0].real)

    @property
    def isotropic(self) -> bool:
        return _isotropic(self.k)

    @property
    def constant_load(self) -> bool:
        """The normal load has no harmonics (or they are all zero)."""
        return bool(np.all(self.normal_load[1:] == 0.0))

    @property
    def mean_load(self) -> float:
        """``n0`` [N] (``inf`` when stuck)."""
        return float(self.normal_load[0].real)

    @property
    def label(self) -> Any:
        """JSON label of the normal load: a float, ``"stuck"`` or ``[n0, [re, im], ...]``."""
        if self.stuck:
            return STUCK
        if self.constant_load:
            return float(self.normal_load[0].real)
        return [float(self.normal_load[0].real)] + [[float(z.real), float(z.imag)]
                                                     for z in self.normal_load[1:]]

    def slip_limit(self, theta) -> np.ndarray:
        """``mu max(n(theta), 0)`` [N] at phases ``theta = omega t`` [rad] (``inf`` when stuck)."""
        th = np.asarray(theta, dtype=float)
        if self.stuck:
            return np.full(th.shape, math.inf)
        n = np.full(th.shape, self.normal_load[0].real)
        for h, z in enumerate(self.normal_load[1:], start=1):
            n = n + (z * np.exp(1j * h * th)).real
        return self.mu * np.maximum(n, 0.0)

    def with_normal_load(self, normal_load) -> "ModalContact":
        """The same contact at another normal load (a 3D contact: at another preload ``n0``)."""
        if self.is_3d:
            return self.with_preload(normal_load)
        return ModalContact(self.mode_shape, self.k, self.mu, normal_load, self.name, self.substeps)

    def with_preload(self, n0) -> "ModalContact":
        """A 3D contact at another preload ``n0`` [N]."""
        if not self.is_3d:
            raise FrictionInputError(f"`n0` applies to a 3D contact only (contact {self.name!r} has no `kn`)")
        return ModalContact(self.mode_shape, self.k, self.mu, 0.0, self.name, self.substeps, self.kn, n0)

    def to_dict(self) -> dict:
        base = {"name": self.name, "mode_shape": self.mode_shape.tolist(), "k": self.k.tolist(),
                "mu": self.mu}
        if self.is_3d:
            return {**base, "kn": self.kn, "n0": self.n0, "substeps": self.substeps}
        nl = self.label
        if isinstance(nl, list):
            nl = {"mean": nl[0], "harmonics": nl[1:]}
        return {**base, "normal_load": nl, "substeps": self.substeps}


def _check_3d(c: ModalContact, pre: str) -> None:
    """Validate ``kn``, ``n0`` of a 3D contact; its ``normal_load`` becomes ``[n0]``."""
    if c.kn is None or c.n0 is None:
        missing = "kn" if c.kn is None else "n0"
        raise FrictionInputError(f"`{pre}.{missing}` is missing (a 3D contact needs both `kn` and `n0`)")
    nl = c.normal_load
    if not (nl is None or (np.ndim(nl) == 0 and isinstance(nl, (int, float, np.integer, np.floating))
                           and not isinstance(nl, bool) and float(nl) == 0.0)):
        raise FrictionInputError(f"`{pre}.normal_load` must not be given for a 3D contact (the normal "
                                 f"load follows from `n0` and `kn`), got {nl!r:.40}")
    if isinstance(c.kn, (bool, str)) or isinstance(c.n0, (bool, str)):
        bad = "kn" if isinstance(c.kn, (bool, str)) else "n0"
        raise FrictionInputError(f"`{pre}.{bad}` must be a number, got {getattr(c, bad)!r:.40}")
    kn = check_scalar(f"{pre}.kn", c.kn, minimum=0.0, strict=True)
    n0 = check_scalar(f"{pre}.n0", c.n0, minimum=0.0)
    object.__setattr__(c, "kn", kn)
    object.__setattr__(c, "n0", n0)
    object.__setattr__(c, "normal_load", _frozen(np.array([n0], dtype=complex)))


# --------------------------------------------------------------------------
# resolution against a system's defaults
# --------------------------------------------------------------------------


def check_contacts(system, contacts: Sequence[Any]) -> List[ModalContact]:
    """Validate a contact list against ``system`` (one mode-shape row per mode)."""
    out = []
    for i, c in enumerate(contacts):
        if not isinstance(c, ModalContact):
            raise FrictionInputError(f"`contacts[{i}]` must be a ModalContact, got {type(c).__name__}")
        if c.mode_shape.shape[0] != system.n_modes:
            raise FrictionInputError(
                f"`contacts[{i}].mode_shape` must have one row per mode ({system.n_modes}), "
                f"got shape {c.mode_shape.shape}")
        out.append(c)
    return out


def resolve_contact(system, contact: Any) -> ContactSpec:
    """Turn ``contact`` into a :class:`ContactSpec`.

    ``contact`` may be a :class:`contact.Contact2D`, a :class:`ContactSpec`, a
    normal load ``n >= 0`` [N] (the system's default ``k`` and ``mu`` are used),
    or the stuck limit (``"stuck"``, :func:`is_stuck`).  ``system`` is an
    :class:`oscillator.model.ModalSystem` (its ``contact_stiffness`` and ``mu``).
    """
    if isinstance(contact, ContactSpec):
        return contact
    if isinstance(contact, Contact2D):
        return ContactSpec(contact.k.copy(), float(contact.mu), float(contact.normal_load))
    if is_stuck(contact):
        return ContactSpec(system.contact_stiffness.copy(), system.mu, math.inf)
    contact = _load_number("normal_load", contact, "a number >= 0 or 'stuck'")
    try:
        n = float(contact)
    except (TypeError, ValueError):
        raise FrictionInputError(
            f"`contact` must be a Contact2D, a normal load >= 0 or 'stuck', got {contact!r}") from None
    n = check_scalar("normal_load", n)
    return ContactSpec(system.contact_stiffness.copy(), system.mu, n)


def _is_system(system) -> bool:
    return all(hasattr(system, a) for a in ("n_modes", "mode_shape", "contact_stiffness", "mu", "contacts"))


def resolve_contacts(system, contacts: Any) -> List[ModalContact]:
    """The contact list of a problem.

    ``contacts`` may be ``None`` (the system's ``contacts``), a
    :class:`ModalContact` or a sequence of them, or anything
    :func:`resolve_contact` accepts (a normal load ``n >= 0`` [N],
    ``"stuck"``, a :class:`contact.Contact2D` or :class:`ContactSpec`): then
    one contact at the system's ``mode_shape``.  A normal load may also be
    harmonics ``(n0, N_1, ...)`` or ``{"mean": ..., "harmonics": ...}``.
    ``system`` is an :class:`oscillator.model.ModalSystem`.
    """
    if not _is_system(system):
        raise FrictionInputError(f"`system` must be a ModalSystem, got {type(system).__name__}")
    if contacts is None:
        if not system.contacts:
            raise FrictionInputError("`contacts` must be given (the system defines none)")
        return list(system.contacts)
    if isinstance(contacts, ModalContact):
        return check_contacts(system, [contacts])
    if isinstance(contacts, (list, tuple)) and contacts and all(isinstance(c, ModalContact) for c in contacts):
        return check_contacts(system, list(contacts))
    if isinstance(contacts, (Contact2D, ContactSpec)):
        return [ModalContact(system.mode_shape, contacts.k, contacts.mu, contacts.normal_load)]
    if isinstance(contacts, (list, tuple)) and contacts and any(isinstance(c, ModalContact) for c in contacts):
        bad = next(i for i, c in enumerate(contacts) if not isinstance(c, ModalContact))
        raise FrictionInputError(f"`contacts[{bad}]` must be a ModalContact, got {type(contacts[bad]).__name__}")
    return [ModalContact(system.mode_shape, system.contact_stiffness, system.mu, contacts)]
