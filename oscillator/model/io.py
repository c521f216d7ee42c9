"""Modal data files (JSON, with a CSV option): parsing and validation.

A modal model (e.g. exported from a finite-element model) is ``N`` modes
(natural frequencies, damping ratios, modal masses, modal excitation) and one
or more 2D friction contacts, each with the mode shapes of the ``N`` modes in
its own pair of tangential directions, its own 2x2 SPD stiffness, friction
coefficient and normal load (constant, ``"stuck"``, or with harmonics of the
excitation frequency; :class:`oscillator.model.contacts.ModalContact`).
This module turns a file or a parsed JSON object into the validated fields
of an :class:`oscillator.model.ModalSystem` (:func:`read_model`,
:func:`model_fields`); ``ModalSystem.from_file``,
:func:`oscillator.model.system.load_modal_model` and
:func:`oscillator.model.system.model_from_dict` build the system.  The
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

A 3D contact (``contact.law3d.Contact3D``) gives ``"kn"`` (normal stiffness
[N/m], ``> 0``) and ``"n0"`` (preload [N] at zero normal displacement,
``>= 0``) instead of ``"normal_load"``, and its ``"mode_shape"`` rows may
have a third, normal entry ``phi_rz`` (``u_z > 0`` presses; default 0)::

    {"name": "platform", "mode_shape": [[1.0, 1.0, 0.4], [1.0, -1.0, -0.3]],
     "k": 20.0, "mu": 0.5, "kn": 40.0, "n0": 1.0}

The modal arrays may instead come from a CSV table, ``"modes": "modes.csv"``
(path relative to the JSON file), one row per mode, with a header naming the
columns ``freq_hz, damping_ratio, mass, force_amplitude, force_phase_deg`` and
``<contact name>.x``, ``<contact name>.y`` (and, for a 3D contact, optionally
``<contact name>.z``) for the mode shapes of the contacts that give no
``"mode_shape"``.  A bare ``.csv`` file is a model without
contact parameters: its mode shapes are the columns ``phi_x, phi_y`` and the
contact is the default one of :class:`oscillator.ModalSystem` (``k = 20``,
``mu = 0.5``, normal load given at the call).
"""

from __future__ import annotations

import csv
import io
import json
import os
from typing import Any, List

import numpy as np

from contact._validation import FrictionInputError

from .contacts import ModalContact

__all__ = ["read_model", "model_fields"]

_MODE_FIELDS = ("freq_hz", "damping_ratio", "mass", "force_amplitude", "force_phase_deg")
_CONTACT_FIELDS = ("name", "mode_shape", "k", "mu", "normal_load", "substeps", "kn", "n0")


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


def model_fields(d: dict, base_dir: str = ".", source: str = "model") -> dict:
    """The keyword arguments of :class:`oscillator.model.ModalSystem` (with its contacts)
    from a parsed JSON model.

    See the module docstring for the fields.  ``base_dir`` resolves a
    ``"modes"`` CSV path; ``source`` names the model in error messages.

    Raises
    ------
    FrictionInputError
        Invalid content; the message names the field.
    """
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
        three = "kn" in c or "n0" in c
        if three and "normal_load" in c:
            raise FrictionInputError(f"`contacts[{i}].normal_load` must not be given for a 3D contact "
                                     f"(`kn`, `n0`: the load follows the normal motion; contact {name!r})")
        for f in ("k", "mu") + (("kn", "n0") if three else ("normal_load",)):
            if f not in c:
                raise FrictionInputError(f"`contacts[{i}].{f}` is missing (contact {name!r})")
        shp = _contact_shape(c, i, name, cols)
        try:
            mc = ModalContact(shp, c["k"], c["mu"], c.get("normal_load", 0.0), name, c.get("substeps", 1),
                              c.get("kn"), c.get("n0"))
        except FrictionInputError as exc:
            raise FrictionInputError(str(exc).replace(f"contacts[{name}]", f"contacts[{i}]")) from None
        contacts.append(mc)
    n = kw["freq_hz"].shape[0]
    for i, c in enumerate(contacts):
        if c.mode_shape.shape[0] != n:
            raise FrictionInputError(
                f"`contacts[{i}].mode_shape` must have one row per mode ({n}), got shape {c.mode_shape.shape}")
    first = contacts[0]
    return dict(mode_shape=first.mode_shape[:, :2], contact_stiffness=first.k, mu=first.mu,
                contacts=tuple(contacts), **kw)


def _contact_shape(c: dict, i: int, name: str, cols: dict):
    """Mode shapes of contact ``i``: its ``mode_shape`` or the CSV columns ``name.x``, ``name.y``
    (and ``name.z``, the normal component of a 3D contact, if present)."""
    if "mode_shape" in c:
        return c["mode_shape"]
    if f"{name}.x" in cols and f"{name}.y" in cols:
        zs = [cols[f"{name}.z"]] if f"{name}.z" in cols else []
        if zs and "kn" not in c and "n0" not in c:
            raise FrictionInputError(f"`{name}.z` (CSV column): contact {i} ({name!r}) has a normal "
                                     "column, so it needs `kn` and `n0` (a 3D contact)")
        return np.column_stack([cols[f"{name}.x"], cols[f"{name}.y"]] + zs)
    raise FrictionInputError(f"`contacts[{i}].mode_shape` is missing (contact {name!r}; "
                             f"give it, or CSV columns '{name}.x' and '{name}.y')")


def read_model(path) -> dict:
    """Read a modal model file: ``.json`` (with contacts) or ``.csv`` (modes only).

    Returns
    -------
    dict
        The keyword arguments of :class:`oscillator.model.ModalSystem`: with
        ``contacts`` for a JSON file; a CSV file gives the modal data and the
        mode shapes of the default contact (columns ``phi_x``, ``phi_y``).

    Raises
    ------
    FrictionInputError
        Unreadable file or invalid content; the message names the field.
    """
    p = os.fspath(path)
    ext = os.path.splitext(p)[1].lower()
    if ext == ".csv":
        cols = _read_csv(p)
        for f in ("phi_x", "phi_y"):
            if f not in cols:
                raise FrictionInputError(f"`{f}` column is missing from the CSV model {p!r}")
        if "phi_z" in cols:
            raise FrictionInputError(f"`phi_z` column: a bare CSV model {p!r} has the default 2D contact; "
                                     "give a 3D contact (`kn`, `n0`) in a JSON model")
        data = {f: cols[f] for f in _MODE_FIELDS if f in cols}
        kw = _system_kwargs(data, p)
        return dict(mode_shape=np.column_stack([cols["phi_x"], cols["phi_y"]]), **kw)
    try:
        with open(p) as fh:
            d = json.load(fh)
    except OSError as exc:
        raise FrictionInputError(f"`model` file could not be read: {exc}") from None
    except json.JSONDecodeError as exc:
        raise FrictionInputError(f"`model` file {p!r} is not valid JSON: {exc}") from None
    return model_fields(d, os.path.dirname(os.path.abspath(p)), p)
