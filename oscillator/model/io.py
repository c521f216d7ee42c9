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
(path relative to the JSON file, inside its folder), one row per mode, with a header naming the
columns ``freq_hz, damping_ratio, mass, force_amplitude, force_phase_deg`` and
``<contact name>.x``, ``<contact name>.y`` (and, for a 3D contact, optionally
``<contact name>.z``) for the mode shapes of the contacts that give no
``"mode_shape"``.  A bare ``.csv`` file is a model without
contact parameters: its mode shapes are the columns ``phi_x, phi_y`` and the
contact is the default one of :class:`oscillator.ModalSystem` (``k = 20``,
``mu = 0.5``, normal load given at the call).

Model files are untrusted input (``docs/limits.md``, "Model files"): a file
must be a regular file of UTF-8 text, at most :data:`MAX_JSON_BYTES` (JSON)
or :data:`MAX_CSV_BYTES` (CSV) long, read without blocking
(:func:`read_limited`); a JSON model nests at most :data:`MAX_JSON_DEPTH`
levels; a ``"modes"`` path must stay inside the model file's folder (no
absolute path, no ``..`` or symbolic link leading out) unless the caller
allows further folders (``allowed_dirs``, :func:`resolve_reference`).  Error
messages quote file content only as a short escaped excerpt
(:func:`excerpt`, at most :data:`EXCERPT_CHARS` characters).
"""

from __future__ import annotations

import csv
import io
import json
import os
import stat
from typing import Any, Iterable, List, Sequence

import numpy as np

from contact.validation import FrictionInputError

from .contacts import ModalContact

__all__ = ["read_model", "model_fields", "read_limited", "resolve_reference", "excerpt", "csv_header",
           "check_csv_row",
           "MAX_JSON_BYTES", "MAX_CSV_BYTES", "MAX_JSON_DEPTH", "EXCERPT_CHARS"]

_MODE_FIELDS = ("freq_hz", "damping_ratio", "mass", "force_amplitude", "force_phase_deg")
_CONTACT_FIELDS = ("name", "mode_shape", "k", "mu", "normal_load", "substeps", "kn", "n0")

#: Largest model JSON file read [bytes] (1 MiB: an inline model of tens of thousands of numbers;
#: larger mode tables go in a ``"modes"`` CSV).
MAX_JSON_BYTES = 1 << 20
#: Largest CSV mode table read [bytes] (4 MiB).
MAX_CSV_BYTES = 4 << 20
#: Deepest nesting of JSON arrays and objects accepted (the format itself needs 6).
MAX_JSON_DEPTH = 32
#: Characters of a file's content an error message may quote (as an escaped ``repr``).
EXCERPT_CHARS = 40


# --------------------------------------------------------------------------
# files (untrusted: a model file and the files it references)
# --------------------------------------------------------------------------


def excerpt(text: Any, limit: int = EXCERPT_CHARS) -> str:
    """A short, escaped excerpt of untrusted text for an error message.

    A string: the ``repr`` of its first ``limit`` characters (control
    characters and quotes escaped); any other value (a parsed JSON list or
    object): the first ``limit`` characters of its ``repr``.  ``...`` is
    appended when the text was cut.
    """
    if isinstance(text, str):
        return repr(text[:limit]) + ("..." if len(text) > limit else "")
    s = repr(text)
    return s[:limit] + ("..." if len(s) > limit else "")


def _within(path: str, root: str) -> bool:
    try:
        return os.path.commonpath([path, root]) == root
    except ValueError:  # different drives (Windows)
        return False


def resolve_reference(base_dir: str, ref: Any, name: str,
                      allowed_dirs: Iterable[Any] = ()) -> str:
    """Resolve a file named inside a model file (e.g. ``"modes": "modes.csv"``).

    Parameters
    ----------
    base_dir : str
        The model file's folder; a relative ``ref`` is relative to it.
    ref : str
        The path as written in the model file (untrusted).
    name : str
        The field, for error messages.
    allowed_dirs : iterable of path-like, optional
        Further folders the reference may lead into (default none).  An
        absolute ``ref`` is accepted only inside one of them.

    Returns
    -------
    str
        The real path (symbolic links resolved); it lies inside ``base_dir``
        or one of ``allowed_dirs``.

    Raises
    ------
    FrictionInputError
        ``ref`` is not a non-empty string, is absolute (outside
        ``allowed_dirs``), or leads outside the folders (``..``, a symbolic
        link).
    """
    if not isinstance(ref, str) or not ref.strip() or "\x00" in ref:
        raise FrictionInputError(f"`{name}` must be the path of a file (a non-empty string), "
                                 f"got {excerpt(ref)}")
    extra = [os.path.realpath(os.fspath(d)) for d in allowed_dirs]
    roots = extra if os.path.isabs(ref) else [os.path.realpath(base_dir)] + extra
    real = os.path.realpath(os.path.join(base_dir, ref))
    if not any(_within(real, r) for r in roots):
        also = " (or `allowed_dirs`)" if extra else ""
        if os.path.isabs(ref):
            raise FrictionInputError(f"`{name}` must be a path relative to the model file's folder{also}, "
                                     f"got the absolute path {excerpt(ref)}")
        raise FrictionInputError(f"`{name}` must name a file inside the model file's folder{also}, got "
                                 f"{excerpt(ref)}, which leads outside it (`..` or a symbolic link)")
    return real


def read_limited(path: str, name: str, max_bytes: int) -> bytes:
    """The bytes of the regular file ``path``, which must be at most ``max_bytes`` long.

    The file is checked with ``stat`` before it is opened (a FIFO, device,
    socket or directory is never opened), opened with ``O_NONBLOCK`` and
    checked again with ``fstat`` on the open descriptor; at most
    ``max_bytes + 1`` bytes are read, so a file that grows cannot exhaust memory.

    Raises
    ------
    FrictionInputError
        Missing or unreadable, not a regular file, or too large.
    """
    shown = excerpt(os.fspath(path), 200)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise FrictionInputError(f"`{name}` file {shown} could not be read: {exc.strerror or exc}") from None
    except ValueError:  # an embedded NUL
        raise FrictionInputError(f"`{name}` must be a file path without NUL characters, got {shown}") from None
    _check_regular(st, name, shown, max_bytes)  # before opening: a FIFO or device is never opened
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise FrictionInputError(f"`{name}` file {shown} could not be read: {exc.strerror or exc}") from None
    try:
        _check_regular(os.fstat(fd), name, shown, max_bytes)
        chunks, total = [], 0
        while total <= max_bytes:
            b = os.read(fd, min(1 << 16, max_bytes + 1 - total))
            if not b:
                break
            chunks.append(b)
            total += len(b)
    except OSError as exc:
        raise FrictionInputError(f"`{name}` file {shown} could not be read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if total > max_bytes:
        raise FrictionInputError(f"`{name}` file {shown} must be at most {max_bytes} bytes, it grew beyond")
    return b"".join(chunks)


def _check_regular(st: os.stat_result, name: str, shown: str, max_bytes: int) -> None:
    if not stat.S_ISREG(st.st_mode):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise FrictionInputError(f"`{name}` must be a regular file, got {kind}: {shown}")
    if st.st_size > max_bytes:
        raise FrictionInputError(f"`{name}` file {shown} must be at most {max_bytes} bytes, "
                                 f"got {st.st_size}")


def _decode(data: bytes, name: str, shown: str) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FrictionInputError(f"`{name}` file {shown} must be UTF-8 text: byte {exc.start} "
                                 f"({exc.reason})") from None


def _read_csv(path: str, name: str = "modes") -> dict:
    """The columns of a CSV mode table, ``{header: [cell, ...]}`` (cells unparsed; comment lines
    starting with ``#`` and empty lines skipped).

    Cells are converted to numbers only for the columns a model uses
    (:func:`_column`), so an error never quotes other content of the file.
    """
    shown = excerpt(path, 200)
    text = _decode(read_limited(path, name, MAX_CSV_BYTES), name, shown)
    try:
        rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    except csv.Error as exc:
        raise FrictionInputError(f"`{name}` file {shown} is not a valid CSV table: {exc}") from None
    if len(rows) < 2:
        raise FrictionInputError(f"`{name}` CSV file {shown} must have a header row and one row per mode")
    head = csv_header(rows[0], name, shown)
    cols = {h: [] for h in head}
    for i, r in enumerate(rows[1:], start=2):
        check_csv_row(r, head, i, name, shown)
        for h, v in zip(head, r):
            cols[h].append(v)
    return cols


def csv_header(row: Sequence[str], name: str, shown: str) -> List[str]:
    """The column names of a CSV table's header ``row``, stripped; each must appear once.

    The rule of every CSV table the package reads (a mode table, a ``sweep --grid``): ``name``
    is the input, ``shown`` the file as an error message names it.

    Raises
    ------
    FrictionInputError
        "`name` CSV header has the column 'x' twice (file)".
    """
    head = [h.strip() for h in row]
    seen = set()
    for h in head:
        if h in seen:
            raise FrictionInputError(f"`{name}` CSV header has the column {excerpt(h)} twice ({shown})")
        seen.add(h)
    return head


def check_csv_row(row: Sequence[str], head: Sequence[str], i: int, name: str, shown: str) -> None:
    """Check that the CSV row ``i`` (as the message counts it) has one value per header column.

    Raises
    ------
    FrictionInputError
        "`name` CSV row i has 4 values, the header 3 (file)" (a missing or an extra cell).
    """
    if len(row) != len(head):
        raise FrictionInputError(
            f"`{name}` CSV row {i} has {len(row)} values, the header {len(head)} ({shown})")


def _column(cols: dict, column: str, field: str) -> List[float]:
    """The numbers of CSV column ``column``; errors name the model's ``field``."""
    out = []
    for i, v in enumerate(cols[column], start=2):
        try:
            out.append(float(v))
        except ValueError:
            where = f"CSV row {i}" if field == column else f"CSV column {excerpt(column)}, row {i}"
            raise FrictionInputError(f"`{field}` ({where}) must be a number, got {excerpt(v.strip())}") from None
    return out


def _modal_columns(cols: dict) -> dict:
    return {f: _column(cols, f, f) for f in _MODE_FIELDS if f in cols}


def _system_kwargs(d: dict, where: str) -> dict:
    missing = [f for f in ("freq_hz", "damping_ratio", "force_amplitude") if f not in d]
    if missing:
        raise FrictionInputError(f"`{missing[0]}` is missing from the modal data ({where})")
    kw = {f: _num_array(f, d[f]) for f in _MODE_FIELDS if f in d}
    n = kw["freq_hz"].shape[0]
    if "mass" not in kw:
        kw["mass"] = np.ones(n)
    return kw


def _floats(name: str, v: Any, what: str) -> np.ndarray:
    """``np.asarray(v, float)`` of a JSON value; the error quotes only an excerpt of ``v``."""
    if isinstance(v, str):
        raise FrictionInputError(f"`{name}` must be {what}, got {excerpt(v)}")
    try:
        return np.asarray(v, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise FrictionInputError(f"`{name}` must be {what}, got {excerpt(v)}") from None


def _num_array(name: str, v: Any) -> np.ndarray:
    arr = np.atleast_1d(_floats(name, v, "a list of real numbers (one per mode)"))
    if arr.ndim != 1:
        raise FrictionInputError(f"`{name}` must be a list of real numbers (one per mode), got shape {arr.shape}")
    return arr


def _key(k: Any) -> str:
    """A JSON key for a message: as is if it is a short plain name, else an escaped excerpt."""
    if isinstance(k, str) and len(k) <= EXCERPT_CHARS and k.replace("_", "a").replace(".", "a").isalnum() \
            and k.isascii():
        return k
    return excerpt(k)


def model_fields(d: dict, base_dir: str = ".", source: str = "model", *,
                 allowed_dirs: Iterable[Any] = ()) -> dict:
    """The keyword arguments of :class:`oscillator.model.ModalSystem` (with its contacts)
    from a parsed JSON model.

    See the module docstring for the fields.  ``base_dir`` resolves a
    ``"modes"`` CSV path, which must lead to a regular file of at most
    :data:`MAX_CSV_BYTES` inside ``base_dir`` or one of ``allowed_dirs``
    (:func:`resolve_reference`); ``source`` names the model in error messages.

    Raises
    ------
    FrictionInputError
        Invalid content; the message names the field.
    """
    if not isinstance(d, dict):
        raise FrictionInputError(f"the model ({source}) must be a JSON object, got {type(d).__name__}")
    allowed = set(_MODE_FIELDS) | {"contacts", "modes", "format", "version", "description", "units",
                                   "name"}
    unknown = sorted((k for k in d if k not in allowed), key=str)
    if unknown:
        raise FrictionInputError(f"`{_key(unknown[0])}` is not a field of the model format ({source}); "
                                 f"allowed: {sorted(allowed)}")
    cols = {}
    if "modes" in d:
        if not isinstance(d["modes"], str):
            raise FrictionInputError(f"`modes` must be the path of a CSV file, got {excerpt(d['modes'])}")
        dup = [f for f in _MODE_FIELDS if f in d]
        if dup:
            raise FrictionInputError(f"`{dup[0]}` is given both inline and in the `modes` CSV file")
        cols = _read_csv(resolve_reference(base_dir, d["modes"], "modes", allowed_dirs))
        data = _modal_columns(cols)
    else:
        data = {f: d[f] for f in _MODE_FIELDS if f in d}
    kw = _system_kwargs(data, source)
    contacts_in = d.get("contacts")
    if contacts_in is None:
        raise FrictionInputError(f"`contacts` is missing from the model ({source})")
    if not isinstance(contacts_in, list) or not contacts_in:
        raise FrictionInputError(f"`contacts` must be a non-empty list, got {excerpt(contacts_in)}")
    contacts: List[ModalContact] = []
    names: set = set()
    for i, c in enumerate(contacts_in):
        contacts.append(_contact(c, i, names, cols))
    n = kw["freq_hz"].shape[0]
    for i, c in enumerate(contacts):
        if c.mode_shape.shape[0] != n:
            raise FrictionInputError(
                f"`contacts[{i}].mode_shape` must have one row per mode ({n}), got shape {c.mode_shape.shape}")
    first = contacts[0]
    return dict(mode_shape=first.mode_shape[:, :2], contact_stiffness=first.k, mu=first.mu,
                contacts=tuple(contacts), **kw)


def _contact(c: Any, i: int, names: set, cols: dict) -> ModalContact:
    """Contact ``i`` of a JSON model (``names``: the names taken so far, updated)."""
    if not isinstance(c, dict):
        raise FrictionInputError(f"`contacts[{i}]` must be an object, got {excerpt(c)}")
    unknown = sorted((k for k in c if k not in _CONTACT_FIELDS), key=str)
    if unknown:
        raise FrictionInputError(f"`contacts[{i}].{_key(unknown[0])}` is not a contact field; "
                                 f"allowed: {list(_CONTACT_FIELDS)}")
    name = c.get("name", f"contact{i}")
    if not isinstance(name, str) or not name:
        raise FrictionInputError(f"`contacts[{i}].name` must be a non-empty string, got {excerpt(name)}")
    if name in names:
        raise FrictionInputError(f"`contacts[{i}].name` {excerpt(name)} is used twice")
    names.add(name)
    three = "kn" in c or "n0" in c
    if three and "normal_load" in c:
        raise FrictionInputError(f"`contacts[{i}].normal_load` must not be given for a 3D contact "
                                 f"(`kn`, `n0`: the load follows the normal motion; contact {excerpt(name)})")
    for f in ("k", "mu") + (("kn", "n0") if three else ("normal_load",)):
        if f not in c:
            raise FrictionInputError(f"`contacts[{i}].{f}` is missing (contact {excerpt(name)})")
    for f in ("mu", "kn", "n0", "substeps"):
        if f in c:
            _json_number(c[f], f"contacts[{i}].{f}")
    nl = c.get("normal_load")
    if isinstance(nl, dict) and "mean" in nl:
        _json_number(nl["mean"], f"contacts[{i}].normal_load.mean")
    shp = _contact_shape(c, i, name, cols)
    try:
        k = _floats(f"contacts[{i}].k", c["k"], "a number or a 2x2 list of numbers")
        return ModalContact(shp, k, c["mu"], c.get("normal_load", 0.0), name, c.get("substeps", 1),
                            c.get("kn"), c.get("n0"))
    except FrictionInputError as exc:
        raise FrictionInputError(str(exc).replace(f"contacts[{name}]", f"contacts[{i}]")) from None


def _json_number(v: Any, field: str) -> None:
    """A scalar field must be a JSON number (checked here so that the message quotes only an excerpt)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise FrictionInputError(f"`{field}` must be a number, got {excerpt(v)}")


def _contact_shape(c: dict, i: int, name: str, cols: dict):
    """Mode shapes of contact ``i``: its ``mode_shape`` or the CSV columns ``name.x``, ``name.y``
    (and ``name.z``, the normal component of a 3D contact, if present)."""
    field = f"contacts[{i}].mode_shape"
    if "mode_shape" in c:
        return _floats(field, c["mode_shape"], "an (N, 2) or (N, 3) list of numbers (one row per mode)")
    if f"{name}.x" in cols and f"{name}.y" in cols:
        if f"{name}.z" in cols and "kn" not in c and "n0" not in c:
            raise FrictionInputError(f"`{_key(name + '.z')}` (CSV column): contact {i} ({excerpt(name)}) has "
                                     "a normal column, so it needs `kn` and `n0` (a 3D contact)")
        axes = ("x", "y", "z") if f"{name}.z" in cols else ("x", "y")
        return np.column_stack([_column(cols, f"{name}.{a}", field) for a in axes])
    raise FrictionInputError(f"`{field}` is missing (contact {excerpt(name)}; "
                             f"give it, or CSV columns {excerpt(name + '.x')} and {excerpt(name + '.y')})")


def _parse_int(text: str):
    """JSON integers: a long one becomes a float (``inf`` beyond 1.8e308, rejected by the
    finiteness checks), never a huge ``int`` that ``float()`` cannot convert."""
    return int(text) if len(text) <= 18 else float(text)


def _check_depth(d: Any, source: str) -> None:
    """Reject JSON nested deeper than :data:`MAX_JSON_DEPTH` (iteratively: no recursion)."""
    stack = [(d, 1)]
    while stack:
        v, depth = stack.pop()
        if isinstance(v, (dict, list)):
            if depth > MAX_JSON_DEPTH:
                raise FrictionInputError(f"`model` file {source} must not nest arrays and objects "
                                         f"deeper than {MAX_JSON_DEPTH} levels")
            stack.extend((x, depth + 1) for x in (v.values() if isinstance(v, dict) else v))


def _load_json(p: str) -> Any:
    shown = excerpt(p, 200)
    text = _decode(read_limited(p, "model", MAX_JSON_BYTES), "model", shown)
    try:
        d = json.loads(text, parse_int=_parse_int)
    except RecursionError:
        raise FrictionInputError(f"`model` file {shown} must not nest arrays and objects "
                                 f"deeper than {MAX_JSON_DEPTH} levels") from None
    except json.JSONDecodeError as exc:
        raise FrictionInputError(f"`model` file {shown} is not valid JSON: {exc.msg} "
                                 f"(line {exc.lineno}, column {exc.colno})") from None
    except ValueError as exc:  # pragma: no cover - json's own limits
        raise FrictionInputError(f"`model` file {shown} is not valid JSON: {exc}") from None
    _check_depth(d, shown)
    return d


def read_model(path, *, allowed_dirs: Sequence[Any] = ()) -> dict:
    """Read a modal model file: ``.json`` (with contacts) or ``.csv`` (modes only).

    The file is untrusted input: it must be a regular file of at most
    :data:`MAX_JSON_BYTES` (JSON) or :data:`MAX_CSV_BYTES` (CSV) bytes of
    UTF-8 text (:func:`read_limited`); a JSON model nests at most
    :data:`MAX_JSON_DEPTH` levels, and its ``"modes"`` CSV must lie inside the
    model file's folder or one of ``allowed_dirs`` (:func:`resolve_reference`).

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
        shown = excerpt(p, 200)
        cols = _read_csv(p, "model")
        for f in ("phi_x", "phi_y"):
            if f not in cols:
                raise FrictionInputError(f"`{f}` column is missing from the CSV model {shown}")
        if "phi_z" in cols:
            raise FrictionInputError(f"`phi_z` column: a bare CSV model {shown} has the default 2D contact; "
                                     "give a 3D contact (`kn`, `n0`) in a JSON model")
        kw = _system_kwargs(_modal_columns(cols), shown)
        return dict(mode_shape=np.column_stack([_column(cols, "phi_x", "phi_x"),
                                                _column(cols, "phi_y", "phi_y")]), **kw)
    return model_fields(_load_json(p), os.path.dirname(os.path.abspath(p)), p, allowed_dirs=allowed_dirs)
