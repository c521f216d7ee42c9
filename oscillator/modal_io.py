"""Friction contacts of a modal model, and modal data files (JSON, with a CSV option).

A modal model (e.g. exported from a finite-element model) is ``N`` modes
(natural frequencies, damping ratios, modal masses, modal excitation) and one
or more 2D friction contacts, each with the mode shapes of the ``N`` modes in
its own pair of tangential directions, its own 2x2 SPD stiffness, friction
coefficient and normal load (constant, ``"stuck"``, or with harmonics of the
excitation frequency).  :class:`ModalContact` holds one contact;
:func:`load_modal_model` (also ``ModalSystem.from_file``) reads a file.  The
format is documented in ``docs/mhb.md``; every error names the offending field,
e.g. ``"`contacts[1].k` must be symmetric positive definite, got ..."``.

JSON (``.json``)::

    {
      "freq_hz":         [0.9, 1.1],          # natural frequencies [Hz], > 0
      "damping_ratio":   [0.02, 0.02],        # modal damping ratios, >= 0
      "mass":            [1.0, 1.0],          # modal masses [kg], > 0 (default 1)
      "force_amplitude": [1.0, 1.0],          # modal excitation |Q_r| [N], >= 0
      "force_phase_deg": [0.0, 0.0],          # its phase [deg] (default 0)
      "contacts": [
        {"name": "root",
         "mode_shape": [[1.0, 1.0], [1.0, -1.0]],   # (N, 2): phi_rx, phi_ry
         "k": [[20.0, 5.0], [5.0, 10.0]],           # [N/m], scalar = isotropic
         "mu": 0.5,
         "normal_load": 2.0}                        # [N], or "stuck", or
      ]                                             # {"mean": n0, "harmonics": [[re, im], ...]}
    }

The modal arrays may instead come from a CSV table, ``"modes": "modes.csv"``
(path relative to the JSON file), one row per mode, with a header naming the
columns ``freq_hz, damping_ratio, mass, force_amplitude, force_phase_deg`` and
``<contact name>.x``, ``<contact name>.y`` for the mode shapes of the contacts
that give no ``"mode_shape"``.  A bare ``.csv`` file is a model without
contact parameters: its mode shapes are the columns ``phi_x, phi_y`` and the
contact is the default one of :class:`oscillator.ModalSystem` (``k = 20``,
``mu = 0.5``, normal load given at the call).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass
from typing import Any, List, Sequence, Union

import numpy as np

from contact import FrictionInputError
from contact._validation import check_scalar, check_stiffness

__all__ = ["ModalContact", "load_modal_model", "model_from_dict", "normal_load_harmonics"]

_MODE_FIELDS = ("freq_hz", "damping_ratio", "mass", "force_amplitude", "force_phase_deg")
_CONTACT_FIELDS = ("name", "mode_shape", "k", "mu", "normal_load", "substeps")


def normal_load_harmonics(name: str, value: Any) -> Union[np.ndarray, str]:
    """Validate a normal load: a number ``>= 0``, ``"stuck"``, or harmonics.

    Harmonics: a mapping ``{"mean": n0, "harmonics": [[re, im], ...]}`` or a
    complex sequence ``(n0, N_1, ..., N_H)`` with
    ``n(t) = n0 + Re sum_h N_h exp(i h omega t)`` [N]; ``n0`` real.  A load
    that reaches ``n(t) <= 0`` is valid (separation: zero force there).

    Returns ``"stuck"`` or a complex array of shape (H + 1,).
    """
    if isinstance(value, str):
        if value.strip().lower() in ("stuck", "inf", "infinity"):
            return "stuck"
        try:
            value = float(value)
        except ValueError:
            raise FrictionInputError(
                f"`{name}` must be a number >= 0, 'stuck' or harmonics, got {value!r}") from None
    if isinstance(value, bool):
        raise FrictionInputError(f"`{name}` must be a number >= 0, 'stuck' or harmonics, got {value!r}")
    if isinstance(value, dict):
        unknown = set(value) - {"mean", "harmonics"}
        if unknown:
            raise FrictionInputError(f"`{name}` has unknown key(s) {sorted(unknown)!r} "
                                     "(allowed: 'mean', 'harmonics')")
        if "mean" not in value:
            raise FrictionInputError(f"`{name}.mean` is missing")
        n0 = check_scalar(f"{name}.mean", value["mean"], minimum=None)
        hs = value.get("harmonics", [])
        try:
            arr = np.asarray(hs, dtype=float)
        except (TypeError, ValueError):
            raise FrictionInputError(
                f"`{name}.harmonics` must be a list of [re, im] pairs, got {hs!r:.80}") from None
        if arr.size == 0:
            arr = arr.reshape(0, 2)
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise FrictionInputError(
                f"`{name}.harmonics` must be a list of [re, im] pairs, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise FrictionInputError(f"`{name}.harmonics` must be finite, got {arr.tolist()!r}")
        out = np.concatenate([[n0], arr[:, 0] + 1j * arr[:, 1]]).astype(complex)
    elif np.ndim(value) == 0:
        try:
            n = float(value)
        except (TypeError, ValueError):
            raise FrictionInputError(
                f"`{name}` must be a number >= 0, 'stuck' or harmonics, got {value!r}") from None
        if math.isinf(n) and n > 0:
            return "stuck"
        out = np.array([check_scalar(name, n)], dtype=complex)
    else:
        try:
            out = np.asarray(value, dtype=complex).ravel()
        except (TypeError, ValueError):
            raise FrictionInputError(f"`{name}` must be a number, 'stuck' or harmonics, got {value!r:.80}") from None
        if out.size == 0 or not np.all(np.isfinite(out)):
            raise FrictionInputError(f"`{name}` harmonics must be finite and non-empty, got {value!r:.80}")
        if out[0].imag != 0.0:
            raise FrictionInputError(f"`{name}` mean (entry 0) must be real, got {out[0]!r}")
    if out.size == 1 and out[0].real < 0:
        raise FrictionInputError(f"`{name}` must be >= 0, got {out[0].real!r}")
    out.setflags(write=False)
    return out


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
    name : str, optional
    substeps : int, optional
        Anisotropic ``k``: backward-Euler return mappings per sample interval
        (default 1; the return mapping is first order in the slip increment).
    """

    mode_shape: np.ndarray
    k: Any = 20.0
    mu: float = 0.5
    normal_load: Any = 0.0
    name: str = "contact"
    substeps: int = 1

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        pre = f"contacts[{self.name}]" if self.name else "contact"
        shp = np.asarray(self.mode_shape, dtype=float) if not isinstance(self.mode_shape, str) else None
        if shp is None or shp.ndim not in (1, 2):
            raise FrictionInputError(f"`{pre}.mode_shape` must be an (N, 2) array, got {self.mode_shape!r:.80}")
        if shp.ndim == 1 and shp.shape == (2,):
            shp = shp.reshape(1, 2)
        if shp.ndim != 2 or shp.shape[1] != 2 or shp.shape[0] < 1:
            raise FrictionInputError(
                f"`{pre}.mode_shape` must have shape (N, 2) (one (x, y) pair per mode), got shape {shp.shape}")
        if not np.all(np.isfinite(shp)):
            raise FrictionInputError(f"`{pre}.mode_shape` must be finite, got {shp.tolist()!r}")
        shp = shp.copy()
        shp.setflags(write=False)
        set_(self, "mode_shape", shp)
        k = check_stiffness(self.k, f"{pre}.k")
        k.setflags(write=False)
        set_(self, "k", k)
        set_(self, "mu", check_scalar(f"{pre}.mu", self.mu))
        set_(self, "normal_load", normal_load_harmonics(f"{pre}.normal_load", self.normal_load))
        sub = self.substeps
        if isinstance(sub, bool) or not isinstance(sub, (int, np.integer)) or sub < 1:
            raise FrictionInputError(f"`{pre}.substeps` must be an integer >= 1, got {sub!r}")
        set_(self, "substeps", int(sub))
        if not isinstance(self.name, str):
            raise FrictionInputError(f"`contact.name` must be a string, got {self.name!r}")

    @property
    def n_modes(self) -> int:
        return int(self.mode_shape.shape[0])

    @property
    def stuck(self) -> bool:
        return isinstance(self.normal_load, str)

    @property
    def isotropic(self) -> bool:
        return bool(self.k[0, 1] == 0.0 and self.k[0, 0] == self.k[1, 1])

    @property
    def constant_load(self) -> bool:
        """The normal load has no harmonics (or they are all zero)."""
        return self.stuck or bool(np.all(self.normal_load[1:] == 0.0))

    @property
    def mean_load(self) -> float:
        """``n0`` [N] (``inf`` when stuck)."""
        return math.inf if self.stuck else float(self.normal_load[0].real)

    @property
    def label(self) -> Any:
        """JSON label of the normal load: a float, ``"stuck"`` or ``[n0, [re, im], ...]``."""
        if self.stuck:
            return "stuck"
        if self.constant_load:
            return float(self.normal_load[0].real)
        return [float(self.normal_load[0].real)] + [[float(z.real), float(z.imag)]
                                                     for z in self.normal_load[1:]]

    def slip_limit(self, theta) -> np.ndarray:
        """``mu max(n(theta), 0)`` [N] at phases ``theta = omega t`` [rad]."""
        th = np.asarray(theta, dtype=float)
        if self.stuck:
            return np.full(th.shape, math.inf)
        n = np.full(th.shape, self.normal_load[0].real)
        for h, z in enumerate(self.normal_load[1:], start=1):
            n = n + (z * np.exp(1j * h * th)).real
        return self.mu * np.maximum(n, 0.0)

    def with_normal_load(self, normal_load) -> "ModalContact":
        return ModalContact(self.mode_shape, self.k, self.mu, normal_load, self.name, self.substeps)

    def to_dict(self) -> dict:
        nl = self.label
        if isinstance(nl, list):
            nl = {"mean": nl[0], "harmonics": nl[1:]}
        return {"name": self.name, "mode_shape": self.mode_shape.tolist(), "k": self.k.tolist(),
                "mu": self.mu, "normal_load": nl, "substeps": self.substeps}


# --------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------


def _read_csv(path: str) -> dict:
    try:
        with open(path, newline="") as fh:
            text = fh.read()
    except OSError as exc:
        raise FrictionInputError(f"`modes` CSV file could not be read: {exc}") from None
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 2:
        raise FrictionInputError(f"`modes` CSV file {path!r} must have a header row and one row per mode")
    head = [h.strip() for h in rows[0]]
    if len(set(head)) != len(head):
        raise FrictionInputError(f"`modes` CSV header has duplicate columns: {head!r}")
    cols = {h: [] for h in head}
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != len(head):
            raise FrictionInputError(
                f"`modes` CSV row {i} has {len(r)} values, the header {len(head)} ({path!r})")
        for h, v in zip(head, r):
            try:
                cols[h].append(float(v))
            except ValueError:
                raise FrictionInputError(f"`{h}` (CSV row {i}) must be a number, got {v.strip()!r}") from None
    return cols


def _system_kwargs(d: dict, where: str) -> dict:
    missing = [f for f in ("freq_hz", "damping_ratio", "force_amplitude") if f not in d]
    if missing:
        raise FrictionInputError(f"`{missing[0]}` is missing from the modal data ({where})")
    kw = {f: _num_array(f, d[f]) for f in _MODE_FIELDS if f in d}
    n = kw["freq_hz"].shape[0]
    if "mass" not in kw:
        kw["mass"] = np.ones(n)
    return kw


def _num_array(name: str, v: Any) -> np.ndarray:
    try:
        arr = np.atleast_1d(np.asarray(v, dtype=float))
    except (TypeError, ValueError):
        raise FrictionInputError(f"`{name}` must be a list of real numbers (one per mode), got {v!r:.80}") from None
    if arr.ndim != 1:
        raise FrictionInputError(f"`{name}` must be a list of real numbers (one per mode), got shape {arr.shape}")
    return arr


def model_from_dict(d: dict, base_dir: str = ".", source: str = "model"):
    """A :class:`oscillator.ModalSystem` (with its contacts) from a parsed JSON model.

    See the module docstring for the fields.  ``base_dir`` resolves a
    ``"modes"`` CSV path.
    """
    from .modal import ModalSystem

    if not isinstance(d, dict):
        raise FrictionInputError(f"the model ({source}) must be a JSON object, got {type(d).__name__}")
    allowed = set(_MODE_FIELDS) | {"contacts", "modes", "format", "version", "description", "units",
                                   "name"}
    unknown = sorted(set(d) - allowed)
    if unknown:
        raise FrictionInputError(f"`{unknown[0]}` is not a field of the model format ({source}); "
                                 f"allowed: {sorted(allowed)}")
    cols = {}
    if "modes" in d:
        if not isinstance(d["modes"], str):
            raise FrictionInputError(f"`modes` must be the path of a CSV file, got {d['modes']!r:.80}")
        dup = [f for f in _MODE_FIELDS if f in d]
        if dup:
            raise FrictionInputError(f"`{dup[0]}` is given both inline and in the `modes` CSV file")
        cols = _read_csv(os.path.join(base_dir, d["modes"]))
        data = {f: cols[f] for f in _MODE_FIELDS if f in cols}
    else:
        data = {f: d[f] for f in _MODE_FIELDS if f in d}
    kw = _system_kwargs(data, source)
    contacts_in = d.get("contacts")
    if contacts_in is None:
        raise FrictionInputError(f"`contacts` is missing from the model ({source})")
    if not isinstance(contacts_in, list) or not contacts_in:
        raise FrictionInputError(f"`contacts` must be a non-empty list, got {contacts_in!r:.80}")
    contacts: List[ModalContact] = []
    names = set()
    for i, c in enumerate(contacts_in):
        if not isinstance(c, dict):
            raise FrictionInputError(f"`contacts[{i}]` must be an object, got {c!r:.80}")
        unknown = sorted(set(c) - set(_CONTACT_FIELDS))
        if unknown:
            raise FrictionInputError(f"`contacts[{i}].{unknown[0]}` is not a contact field; "
                                     f"allowed: {list(_CONTACT_FIELDS)}")
        name = c.get("name", f"contact{i}")
        if not isinstance(name, str) or not name:
            raise FrictionInputError(f"`contacts[{i}].name` must be a non-empty string, got {name!r}")
        if name in names:
            raise FrictionInputError(f"`contacts[{i}].name` {name!r} is used twice")
        names.add(name)
        for f in ("k", "mu", "normal_load"):
            if f not in c:
                raise FrictionInputError(f"`contacts[{i}].{f}` is missing (contact {name!r})")
        if "mode_shape" in c:
            shp = c["mode_shape"]
        elif f"{name}.x" in cols and f"{name}.y" in cols:
            shp = np.column_stack([cols[f"{name}.x"], cols[f"{name}.y"]])
        else:
            raise FrictionInputError(f"`contacts[{i}].mode_shape` is missing (contact {name!r}; "
                                     f"give it, or CSV columns '{name}.x' and '{name}.y')")
        try:
            mc = ModalContact(shp, c["k"], c["mu"], c["normal_load"], name, c.get("substeps", 1))
        except FrictionInputError as exc:
            raise FrictionInputError(str(exc).replace(f"contacts[{name}]", f"contacts[{i}]")) from None
        contacts.append(mc)
    n = kw["freq_hz"].shape[0]
    for i, c in enumerate(contacts):
        if c.mode_shape.shape[0] != n:
            raise FrictionInputError(
                f"`contacts[{i}].mode_shape` must have one row per mode ({n}), got shape {c.mode_shape.shape}")
    first = contacts[0]
    return ModalSystem(mode_shape=first.mode_shape, contact_stiffness=first.k, mu=first.mu,
                       contacts=tuple(contacts), **kw)


def load_modal_model(path):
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
    from .modal import ModalSystem

    p = os.fspath(path)
    ext = os.path.splitext(p)[1].lower()
    if ext == ".csv":
        cols = _read_csv(p)
        for f in ("phi_x", "phi_y"):
            if f not in cols:
                raise FrictionInputError(f"`{f}` column is missing from the CSV model {p!r}")
        data = {f: cols[f] for f in _MODE_FIELDS if f in cols}
        kw = _system_kwargs(data, p)
        return ModalSystem(mode_shape=np.column_stack([cols["phi_x"], cols["phi_y"]]), **kw)
    try:
        with open(p) as fh:
            d = json.load(fh)
    except OSError as exc:
        raise FrictionInputError(f"`model` file could not be read: {exc}") from None
    except json.JSONDecodeError as exc:
        raise FrictionInputError(f"`model` file {p!r} is not valid JSON: {exc}") from None
    return model_from_dict(d, os.path.dirname(os.path.abspath(p)), p)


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
