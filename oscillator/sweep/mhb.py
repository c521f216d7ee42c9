"""Frequency-response jobs of a sweep (``kind="mhb"``): one multi-harmonic-balance FRF of a model each.

A :class:`MHBJob` is one frequency response by :func:`oscillator.multi_harmonic_balance` of a
modal model with its contacts (a model file, a :class:`~oscillator.ModalSystem`, or Table 1 by
default) over a frequency grid, for one *load set*: the model's own normal loads, every
contact at one normal load (a 3D contact: at one preload ``n0``), or the model's loads scaled
by one factor (``load_scale``: each 2D contact's normal load with its harmonics, each 3D
contact's preload ``n0``; a stuck contact stays stuck).  ``mu`` and ``k`` optionally replace
every contact's friction coefficient and tangential stiffness.  A preload or design study is a
list of such jobs (:func:`make_mhb_grid`), run by :func:`oscillator.run_sweep` like the
time-integration and co-simulation points, journaled and resumable.

The model is packed once by the client (:func:`pack_model`): read under the rules of every model
file (``docs/limits.md``, "Model files"), then written as one canonical JSON text (sorted keys,
every number exact, the CSV mode table inline) whose SHA-256 is part of the job key, so a model
whose content changed (the JSON or the mode table it names) is a new job, never a silently
resumed one.  The text travels to the workers (scattered once per sweep, not per job); a worker
checks it against its SHA-256 and builds the system with the validating constructors
(:func:`model_from_text`).

Row columns of this kind (:data:`MHB_COLUMNS`, beside the common ones of
:data:`oscillator.sweep.COLUMNS`): the identity (model name and hash, load scale, harmonics,
samples, the frequency range and count) and the results: the largest response in the band
(``peak_freq_hz``, ``peak_amp_x``, ``peak_amp_y``: the highest refined peak, or the highest grid
point when that is higher, e.g. at a band edge), the refined peaks (``peaks_freq_hz``,
``peaks_amp_x``), the FRF itself at the grid frequencies (``frf_freq_hz``, ``frf_amp_x``,
``frf_amp_y``: contact 0's fundamental amplitudes [m], several points at one frequency on a
folded branch), the largest residual, ``success`` and ``message``.  At most
:data:`MAX_MHB_FREQS` frequencies a job and :data:`MAX_FRF_POINTS` FRF points a row (about 50 bytes of journal per grid point: a
2000-frequency row is 97 kB, ``benchmarks/bench_journal.py --mhb-freqs 2000``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from contact.validation import FrictionInputError, check_int, check_scalar, check_stiffness

from ..balance.multi import mhb_memory, multi_harmonic_balance
from ..model.contacts import STUCK, ModalContact
from ..model.system import ModalSystem

__all__ = ["MAX_FRF_POINTS", "MAX_MHB_FREQS", "MHBJob", "MHB_COLUMNS", "MHB_LIST_COLUMNS", "ModelSource",
           "check_job_stiffness", "make_mhb_grid", "mhb_identity", "mhb_results", "model_from_text",
           "pack_model", "warm_up_mhb"]

#: Most frequencies of one FRF job (each a converged point: 0.002-40 s for the models of issue 20).
MAX_MHB_FREQS = 2000
#: Most FRF points a row holds (grid points; a folded branch has several at one frequency).
MAX_FRF_POINTS = 4 * MAX_MHB_FREQS
#: Most refined peaks a row holds.
MAX_PEAKS = 256

#: The columns of an ``mhb`` row beyond the common ones (``None`` in the other kinds' rows).
MHB_COLUMNS = (
    "model", "model_sha256", "load_scale", "n_contacts", "harmonics", "samples",
    "freq_min_hz", "freq_max_hz", "n_freqs", "peak_freq_hz", "peak_amp_x", "peak_amp_y", "n_peaks",
    "peaks_freq_hz", "peaks_amp_x", "frf_freq_hz", "frf_amp_x", "frf_amp_y", "residual",
)
#: The list columns among them (lists of floats; JSON text in a CSV table, ``list<double>`` in Parquet).
MHB_LIST_COLUMNS = ("peaks_freq_hz", "peaks_amp_x", "frf_freq_hz", "frf_amp_x", "frf_amp_y")


def check_job_stiffness(k: Any) -> Union[float, tuple]:
    """``k`` of a job: an isotropic stiffness > 0 [N/m] or ``(k_xx, k_xy, k_yy)`` of a symmetric
    positive definite matrix (:func:`contact.validation.check_stiffness`), as given."""
    bad = f"`k` must be a number or (k_xx, k_xy, k_yy), got {k!r:.80}"
    if isinstance(k, (str, bytes)):
        raise FrictionInputError(bad)
    try:
        arr = np.asarray(k, dtype=object)
    except ValueError:   # pragma: no cover - object arrays take ragged input
        raise FrictionInputError(bad) from None
    if arr.ndim == 0:
        return check_scalar("k", k, minimum=0.0, strict=True)
    if arr.shape != (3,):
        raise FrictionInputError(bad)
    entries = tuple(check_scalar("k", v, minimum=None) for v in arr)
    kxx, kxy, kyy = entries
    check_stiffness(np.array([[kxx, kxy], [kxy, kyy]]), "k")
    return entries


def _k_tuple(k) -> Optional[tuple]:
    if k is None:
        return None
    return (k, 0.0, k) if isinstance(k, float) else k


# ------------------------------------------------------------------ the model
def _model_doc(system: ModalSystem) -> dict:
    """Every field of ``system`` as plain JSON values (exact: floats keep their ``repr``)."""
    return {"mass": system.mass.tolist(), "freq_hz": system.freq_hz.tolist(),
            "damping_ratio": system.damping_ratio.tolist(), "mode_shape": system.mode_shape.tolist(),
            "force_amplitude": system.force_amplitude.tolist(),
            "force_phase_deg": system.force_phase_deg.tolist(),
            "contact_stiffness": system.contact_stiffness.tolist(), "mu": float(system.mu),
            "contacts": [c.to_dict() for c in system.contacts]}


def model_from_text(text: str, sha256: Optional[str] = None) -> ModalSystem:
    """The system of a canonical model text (:attr:`ModelSource.text`), checked against its
    SHA-256 when given, built with the validating constructors (:class:`ModalSystem`,
    :class:`~oscillator.model.contacts.ModalContact`)."""
    if not isinstance(text, str) or (sha256 is not None
                                     and hashlib.sha256(text.encode("utf-8")).hexdigest() != sha256):
        raise FrictionInputError("the shipped model text does not match its SHA-256 `model_sha256`")
    doc = json.loads(text)
    contacts = tuple(ModalContact(**c) for c in doc.pop("contacts"))
    return ModalSystem(**doc, contacts=contacts)


@dataclass(frozen=True)
class ModelSource:
    """A model as the jobs carry it: its canonical JSON ``text``, the ``sha256`` of that text,
    a display ``name`` (the file name, or ``"table1"``) and the ``system`` it describes.

    Made by :func:`pack_model`; two sources are equal when their texts are.
    """

    text: str = field(repr=False)
    sha256: str
    name: str
    system: ModalSystem = field(repr=False, compare=False)

    @property
    def n_contacts(self) -> int:
        return len(self.system.contacts)

    @property
    def has_3d(self) -> bool:
        return any(c.is_3d for c in self.system.contacts)


def pack_model(model: Any = None, *, allowed_dirs: Sequence[Any] = ()) -> ModelSource:
    """The :class:`ModelSource` of ``model``.

    Parameters
    ----------
    model : None, path, ModalSystem or ModelSource
        ``None``: Table 1 (:meth:`ModalSystem.yang_menq`, no contacts: a job then gives the
        normal load); a path: a model file, read by :meth:`ModalSystem.from_file` (its rules
        and limits; a ``"modes"`` CSV inside the file's folder or ``allowed_dirs``).
    allowed_dirs : sequence of path-like
        Further folders a model file's ``"modes"`` CSV may be in.

    Raises
    ------
    FrictionInputError
        An unreadable or invalid model file (the message names the field), or another type.
    """
    if isinstance(model, ModelSource):
        return model
    if model is None:
        system, name = ModalSystem.yang_menq(), "table1"
    elif isinstance(model, ModalSystem):
        system, name = model, "system"
    elif isinstance(model, (str, os.PathLike)):
        system, name = ModalSystem.from_file(model, allowed_dirs=allowed_dirs), Path(model).name
    else:
        raise FrictionInputError(f"`model` must be None, a model file path or a ModalSystem, "
                                 f"got {type(model).__name__}")
    text = json.dumps(_model_doc(system), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return ModelSource(text, hashlib.sha256(text.encode("utf-8")).hexdigest(), name, system)


# ------------------------------------------------------------------ the job
def _check_freqs(freqs) -> tuple:
    """The FRF grid as a tuple of floats: 1..MAX_MHB_FREQS finite frequencies > 0 [Hz], increasing."""
    if isinstance(freqs, (str, bytes)) or not hasattr(freqs, "__len__"):
        raise FrictionInputError(f"`freqs_hz` must be a sequence of frequencies [Hz], got {freqs!r:.80}")
    if not 1 <= len(freqs) <= MAX_MHB_FREQS:
        raise FrictionInputError(f"`freqs_hz` must hold 1 to {MAX_MHB_FREQS} frequencies (MAX_MHB_FREQS), "
                                 f"got {len(freqs)}")
    out = tuple(check_scalar("freqs_hz", f, minimum=0.0, strict=True) for f in freqs)
    for i in range(1, len(out)):
        if not out[i] > out[i - 1]:
            raise FrictionInputError(f"`freqs_hz` must be strictly increasing, got {out[i]!r} after "
                                     f"{out[i - 1]!r} (index {i})")
    return out


@dataclass(frozen=True)
class MHBJob:
    """One frequency response by multi-harmonic balance: a model, a frequency grid, one load set.

    Parameters
    ----------
    model : None, path, ModalSystem or ModelSource
        The model (:func:`pack_model`; default Table 1).
    freqs_hz : sequence of float
        The grid [Hz]: 1 to :data:`MAX_MHB_FREQS` finite frequencies ``> 0``, increasing.
    normal_load : float or "stuck", optional
        Every contact at this constant normal load [N] (a 3D contact: at this preload ``n0``;
        ``"stuck"`` only for 2D contacts).  Required for a model without contacts (Table 1, a
        CSV mode table).
    load_scale : float, optional
        Or: the model's normal loads (their harmonics) and 3D preloads times this factor
        ``>= 0`` [1] (stuck contacts stay stuck).  Neither: the model's own loads.
    mu : float, optional
        Friction coefficient ``>= 0`` of every contact (default: the model's).
    k : float or (k_xx, k_xy, k_yy), optional
        Tangential stiffness [N/m] of every contact, isotropic or symmetric positive definite
        (default: the model's).
    harmonics : int
        Highest harmonic ``H >= 1`` (default 5).
    samples : int
        AFT samples per period ``S >= 4 H + 4`` (default 256).
    tag : str
        Free label carried into the row.

    Raises
    ------
    FrictionInputError
        A parameter breaks its rule; the message names it, the rule and the value.
    """

    model: Any
    freqs_hz: Any
    normal_load: Optional[Union[float, str]] = None
    load_scale: Optional[float] = None
    mu: Optional[float] = None
    k: Optional[Union[float, tuple]] = None
    harmonics: int = 5
    samples: int = 256
    tag: str = ""

    kind = "mhb"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.tag, str):
            raise FrictionInputError(f"`tag` must be a string, got {self.tag!r:.80}")
        set_(self, "model", pack_model(self.model))
        set_(self, "freqs_hz", _check_freqs(self.freqs_hz))
        H = check_int("harmonics", self.harmonics, 1)
        set_(self, "harmonics", H)
        if isinstance(self.samples, (int, np.integer)) and not isinstance(self.samples, bool) \
                and self.samples < 4 * H + 4:
            raise FrictionInputError(f"`samples` must be an integer >= 4 harmonics + 4 ({4 * H + 4} at "
                                     f"H = {H}), got {self.samples!r}")
        set_(self, "samples", check_int("samples", self.samples, 4 * H + 4))
        self._check_loads()
        if self.mu is not None:
            set_(self, "mu", check_scalar("mu", self.mu, minimum=0.0))
        if self.k is not None:
            set_(self, "k", check_job_stiffness(self.k))
        # the contact set itself (every rule of ModalContact), and the balance's size (exit 2, not 1)
        mhb_memory(self.model.system, self.contacts(), self.harmonics, self.samples)

    def _check_loads(self) -> None:
        nl, scale, src = self.normal_load, self.load_scale, self.model
        if nl is not None and scale is not None:
            raise FrictionInputError(f"`normal_load` and `load_scale` must not both be given, got "
                                     f"{nl!r:.40} and {scale!r:.40}")
        if scale is not None:
            if not src.n_contacts:
                raise FrictionInputError(f"`load_scale` needs a model with contacts (model {src.name!r} has "
                                         f"none: give `normal_load`), got {scale!r:.40}")
            object.__setattr__(self, "load_scale", check_scalar("load_scale", scale, minimum=0.0))
        if nl is None:
            if not src.n_contacts and scale is None:
                raise FrictionInputError(f"`normal_load` must be given for a model without contacts "
                                         f"(model {src.name!r}), got None")
            return
        if isinstance(nl, str):
            if nl != STUCK:
                raise FrictionInputError(f"`normal_load` must be a number >= 0 or 'stuck', got {nl!r:.80}")
            if src.has_3d:
                raise FrictionInputError(f"`normal_load` 'stuck' is not a preload of a 3D contact (model "
                                         f"{src.name!r}; give a number, the preload n0 [N])")
        else:
            object.__setattr__(self, "normal_load", check_scalar("normal_load", nl, minimum=0.0))

    @property
    def stiffness(self) -> Optional[tuple]:
        """``(k_xx, k_xy, k_yy)`` [N/m] of the override, or ``None``."""
        return _k_tuple(self.k)

    @property
    def key(self) -> str:
        """Identity of the job: the model's SHA-256, the load set, the exact grid, H and S."""
        f = self.freqs_hz
        fsha = hashlib.sha256(",".join(map(repr, f)).encode()).hexdigest()[:16]
        load = ("model" if self.normal_load is None and self.load_scale is None
                else f"scale={self.load_scale!r}" if self.load_scale is not None
                else f"n={self.normal_load if isinstance(self.normal_load, str) else repr(self.normal_load)}")
        mu = "default" if self.mu is None else repr(self.mu)
        k = "default" if self.k is None else ",".join(map(repr, self.stiffness))
        return (f"mhb|model={self.model.sha256}|load={load}|f={f[0]!r}..{f[-1]!r}/{len(f)}#{fsha}"
                f"|mu={mu}|k={k}|H={self.harmonics}|S={self.samples}")

    def to_dict(self) -> dict:
        """The job as plain values; the model by its SHA-256 only (the text is shipped apart)."""
        return {"kind": "mhb", "key": self.key, "model_sha256": self.model.sha256, "model_name": self.model.name,
                "freqs_hz": list(self.freqs_hz), "normal_load": self.normal_load,
                "load_scale": self.load_scale, "mu": self.mu, "k": self.k, "harmonics": self.harmonics,
                "samples": self.samples, "tag": self.tag}

    @classmethod
    def from_dict(cls, d: dict, models: Optional[Dict[str, Any]] = None) -> "MHBJob":
        """The job of :meth:`to_dict`; ``models`` maps a SHA-256 to its :class:`ModelSource`
        or canonical text (checked against the SHA-256)."""
        sha = d.get("model_sha256")
        src = (models or {}).get(sha)
        if src is None:
            raise FrictionInputError(f"the model {sha!r:.80} of this job was not shipped with it")
        if not isinstance(src, ModelSource):
            src = _worker_model(sha, src, str(d.get("model_name") or "model"))
        kw = {f.name: d[f.name] for f in dataclasses.fields(cls) if f.name in d and f.name != "model"}
        return cls(model=src, **kw)

    def contacts(self) -> List[ModalContact]:
        """The contacts of this load set (``mu``, ``k`` applied)."""
        system = self.model.system
        k = None if self.k is None else _matrix(self.stiffness)
        if not system.contacts:
            return [ModalContact(system.mode_shape, system.contact_stiffness if k is None else k,
                                 system.mu if self.mu is None else self.mu, self.normal_load)]
        return [_contact_with(c, self.normal_load, self.load_scale, self.mu, k) for c in system.contacts]


def _matrix(k3: tuple) -> np.ndarray:
    kxx, kxy, kyy = k3
    return np.array([[kxx, kxy], [kxy, kyy]])


def _contact_with(c: ModalContact, n, scale, mu, k) -> ModalContact:
    """Contact ``c`` at the load set (``n``, or ``scale`` times its own) with ``mu``/``k`` if given."""
    mu = c.mu if mu is None else mu
    k = c.k if k is None else k
    if c.is_3d:
        n0 = c.n0 if n is None and scale is None else n if scale is None else c.n0 * scale
        return ModalContact(c.mode_shape, k, mu, 0.0, c.name, c.substeps, c.kn, n0)
    if n is not None:
        nl = n
    elif c.stuck:                          # stays stuck, whatever the scale
        nl = STUCK
    else:
        nl = c.normal_load if scale is None else c.normal_load * scale
    return ModalContact(c.mode_shape, k, mu, nl, c.name, c.substeps)


#: The systems this worker process built from shipped texts, by SHA-256 (the last few).
_MODELS: Dict[str, ModelSource] = {}


def _worker_model(sha: str, text: Any, name: str) -> ModelSource:
    src = _MODELS.get(sha)
    if src is None or src.text != text:
        src = ModelSource(text, sha, name, model_from_text(text, sha))
        if len(_MODELS) >= 4:
            _MODELS.clear()
        _MODELS[sha] = src
    return src


def make_mhb_grid(model: Any, freqs_hz: Sequence[float], *, normal_loads: Sequence = (None,),
                  load_scales: Sequence = (None,), mus: Sequence = (None,), ks: Sequence = (None,),
                  harmonics: int = 5, samples: int = 256, tag: str = "",
                  allowed_dirs: Sequence[Any] = ()) -> List[MHBJob]:
    """One :class:`MHBJob` per load set and ``mu``/``k``: the product of the given values.

    The model is read once (:func:`pack_model`).  Give ``normal_loads`` or ``load_scales`` (not
    both: one of them is the default ``(None,)``, the model's own loads).  Order: mu, k, load.
    """
    src = pack_model(model, allowed_dirs=allowed_dirs)
    loads = [(n, None) for n in normal_loads] if list(load_scales) == [None] else \
        [(None, s) for s in load_scales] if list(normal_loads) == [None] else None
    if loads is None:
        raise FrictionInputError("`normal_loads` and `load_scales` must not both be given")
    return [MHBJob(src, freqs_hz, normal_load=n, load_scale=s, mu=mu, k=k, harmonics=harmonics,
                   samples=samples, tag=tag)
            for mu in mus for k in ks for n, s in loads]


# ------------------------------------------------------------------ the row
def mhb_identity(job: MHBJob) -> dict:
    """The identity columns of ``job``'s row (before it runs)."""
    k = job.stiffness
    row = {"key": job.key, "kind": "mhb", "tag": job.tag, "normal_load": job.normal_load, "mu": job.mu,
           "model": job.model.name, "model_sha256": job.model.sha256, "load_scale": job.load_scale,
           "n_contacts": max(job.model.n_contacts, 1), "harmonics": job.harmonics, "samples": job.samples,
           "freq_min_hz": job.freqs_hz[0], "freq_max_hz": job.freqs_hz[-1], "n_freqs": len(job.freqs_hz)}
    if k is not None:
        row.update(zip(("k_xx", "k_xy", "k_yy"), k))
    return row


def _largest(freqs: List[float], amps: List[float], amps_y: List[float], peaks) -> Tuple[float, float, float]:
    best = max(peaks, key=lambda p: p.amp_x, default=None)
    i = int(np.argmax(amps)) if amps else None
    if best is not None and (i is None or best.amp_x >= amps[i]):
        return float(best.freq_hz), float(best.amp_x), float(best.amp_y)
    return (freqs[i], amps[i], amps_y[i]) if i is not None else (None, None, None)


def mhb_results(job: MHBJob) -> dict:
    """Run ``job`` (:func:`oscillator.multi_harmonic_balance`) and return its result columns.

    Raises whatever the balance raises (:func:`oscillator.sweep.run_job` makes it an error row).
    """
    r = multi_harmonic_balance(job.model.system, job.contacts(), np.array(job.freqs_hz),
                               harmonics=job.harmonics, samples=job.samples)
    pts = [p for p in r.points if p.on_grid]
    if len(pts) > MAX_FRF_POINTS or len(r.peaks) > MAX_PEAKS:
        raise FrictionInputError(f"the FRF has {len(pts)} grid points and {len(r.peaks)} peaks, more than "
                                 f"a row holds ({MAX_FRF_POINTS}, {MAX_PEAKS}): split the band")
    f = [float(p.freq_hz) for p in pts]
    ax = [float(p.amp_x) for p in pts]
    ay = [float(p.amp_y) for p in pts]
    pf, pa, pay = _largest(f, ax, ay, r.peaks)
    res = [float(p.residual) for p in pts if math.isfinite(p.residual)]
    return {"peak_freq_hz": pf, "peak_amp_x": pa, "peak_amp_y": pay, "n_peaks": len(r.peaks),
            "peaks_freq_hz": [float(p.freq_hz) for p in r.peaks], "peaks_amp_x": [float(p.amp_x) for p in r.peaks],
            "frf_freq_hz": f, "frf_amp_x": ax, "frf_amp_y": ay, "residual": max(res) if res else None,
            "n_contacts": len(r.contacts), "success": bool(r.success), "message": str(r.message)}


def warm_up_mhb(job: dict, models: Dict[str, Any]) -> int:
    """Compile (or load from the cache) the balance kernels of ``job``'s contacts in this process
    before the jobs are timed: its load set at its first frequency, H = 1, S = 8, no peak search.
    ``job`` is :meth:`MHBJob.to_dict` (``models`` as :meth:`MHBJob.from_dict`); returns the pid."""
    j = MHBJob.from_dict(job, models)
    try:
        multi_harmonic_balance(j.model.system, j.contacts(), np.array(j.freqs_hz[:1]), harmonics=1, samples=8,
                               refine_peaks=False)
    except FrictionInputError:      # the job itself will say why
        pass
    return os.getpid()
