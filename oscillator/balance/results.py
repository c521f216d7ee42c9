"""Results of the harmonic balance: points, peaks, frequency responses (single-term and multi-harmonic).

:class:`HBPoint` is one solution of the single-term balance (Section 5.2 of
the paper) at one frequency; :class:`MHBPoint` adds the harmonic content of
the multi-harmonic balance.  :class:`FRFResult` (:class:`MHBResult`) is a
traced frequency response made of them, with its refined resonance peaks
(:class:`Peak`) and folds.  Amplitudes are of the contact displacement ``(x,
y)`` [m] (contact 0 for several contacts), ``x(t) = Re(X exp(i omega t))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from ..model.records import record

__all__ = ["HBPoint", "Peak", "FRFResult", "MHBPoint", "MHBResult", "point_columns"]


@record
class HBPoint:
    """One harmonic-balance solution.

    Attributes
    ----------
    freq_hz : float
    X, Y : complex
        Complex amplitudes of ``x``, ``y`` at the contact [m].
    amp_x, amp_y : float
        ``|X|``, ``|Y|`` [m].
    phase_x_deg, phase_y_deg : float
        Phases of ``X``, ``Y`` relative to the excitation [deg].
    a, b : float
        Semi-axes of the relative-motion ellipse [m].
    a_bar, b_bar : float
        Same in the paper's dimensionless units ``k a / (mu n)`` (inf for
        ``n = 0``, 0 when stuck).
    aspect_ratio : float
        ``b / a`` (Table 2).
    regime : str
        ``"free"`` (n = 0), ``"stuck"``, ``"stick-slip"`` or ``"slip"``.
    residual : float
        ``max |R|`` of the dimensionless residual at the solution.
    iterations : int
        Newton iterations of the corrector.
    success : bool
    modal_amplitudes : ndarray, complex, shape (N,)
        ``q_r`` [m] (``q = H (Q - Phi^T F)``).
    contact_force : ndarray, complex, shape (2,)
        Fundamental of the contact force on the ground [N].
    energy_per_cycle : float
        Friction dissipation per cycle from the fundamental,
        ``pi Im(conj(z) . F)`` [J].
    on_grid : bool
        True for points at a requested frequency (False: auxiliary
        continuation points, e.g. around folds).
    """

    freq_hz: float
    X: complex
    Y: complex
    amp_x: float
    amp_y: float
    phase_x_deg: float
    phase_y_deg: float
    a: float
    b: float
    a_bar: float
    b_bar: float
    aspect_ratio: float
    regime: str
    residual: float
    iterations: int
    success: bool
    modal_amplitudes: np.ndarray
    contact_force: np.ndarray
    energy_per_cycle: float = 0.0
    on_grid: bool = True


@dataclass
class Peak:
    """A resonance peak of ``|X|`` located by refinement along the branch."""

    freq_hz: float
    amp_x: float
    amp_y: float
    aspect_ratio: float
    a_bar: float
    b_bar: float
    regime: str
    refined: bool

    def to_dict(self) -> dict:
        return {"freq_hz": self.freq_hz, "amp_x": self.amp_x, "amp_y": self.amp_y,
                "aspect_ratio": self.aspect_ratio, "regime": self.regime,
                "refined": self.refined}


def point_columns(columns: Dict[Any, str]):
    """Class decorator: the per-point columns of a result made of ``points``.

    For every entry ``dtype: "name name ..."`` of ``columns``, a read-only
    property ``name``: the attribute ``name`` of every point of
    ``self.points``, ``np.array([p.name for p in self.points], dtype)``, shape
    (P,) (``dtype`` ``None``: numpy's own choice).
    """
    def getter(name: str, dtype: Any):
        def column(self) -> np.ndarray:
            return np.array([getattr(p, name) for p in self.points], dtype=dtype)
        column.__name__ = column.__qualname__ = name
        return column

    def add(cls):
        for dtype, names in columns.items():
            for name in names.split():
                setattr(cls, name, property(getter(name, dtype), doc=f"``{name}`` of every point, shape (P,)."))
        return cls
    return add


@point_columns({float: "freq_hz amp_x amp_y phase_x_deg phase_y_deg a_bar b_bar aspect_ratio residual",
                complex: "X Y", int: "iterations", bool: "on_grid", None: "regime"})
@dataclass
class FRFResult:
    """Frequency response by harmonic balance for one contact.

    Point arrays are in branch order (along the continuation); at a fold a
    frequency can appear more than once.  ``on_grid`` marks the points at the
    requested frequencies.

    Attributes
    ----------
    normal_load : float or "stuck"
    freq_hz, amp_x, amp_y, phase_x_deg, phase_y_deg, a_bar, b_bar, aspect_ratio,
    residual : ndarray, shape (P,)
    X, Y : ndarray, complex, shape (P,)
    regime : ndarray of str, shape (P,)
    iterations : ndarray of int, shape (P,)
    on_grid : ndarray of bool, shape (P,)
    points : list of HBPoint
    peaks : list of Peak
    folds_hz : list of float
        Approximate turning-point frequencies (``dfreq/ds`` changes sign).
    success : bool
        Every requested frequency was reached and every point converged.
    message : str
    provider : str
    elapsed : float [s]
    """

    normal_load: Any
    points: List[HBPoint]
    peaks: List[Peak]
    folds_hz: List[float]
    success: bool
    message: str
    provider: str
    elapsed: float = 0.0

    def at(self, freq_hz: float) -> List[HBPoint]:
        """All grid solutions at ``freq_hz`` (several on a folded part)."""
        return [p for p in self.points if p.on_grid and abs(p.freq_hz - freq_hz) <= 1e-9 * max(1.0, freq_hz)]

    def to_dict(self, grid_only: bool = True) -> dict:
        """JSON-ready dict (the ``frf --json`` format)."""
        pts = [p for p in self.points if p.on_grid or not grid_only]
        return {
            "normal_load": self.normal_load,
            "freq_hz": [p.freq_hz for p in pts],
            "amp_x": [p.amp_x for p in pts],
            "amp_y": [p.amp_y for p in pts],
            "phase_x_deg": [p.phase_x_deg for p in pts],
            "phase_y_deg": [p.phase_y_deg for p in pts],
            "aspect_ratio": [p.aspect_ratio for p in pts],
            "regime": [p.regime for p in pts],
            "residual": [p.residual for p in pts],
            "iterations": [p.iterations for p in pts],
            "success": [p.success for p in pts],
            "peaks": [pk.to_dict() for pk in self.peaks],
            "folds_hz": list(self.folds_hz),
            "converged": self.success,
            "message": self.message,
        }


@record
class MHBPoint(HBPoint):
    """One multi-harmonic balance solution: :class:`HBPoint` plus the harmonic content.

    The :class:`HBPoint` fields describe contact 0 and the fundamental
    (``X, Y``, ``amp_x`` = ``|X_1|``, ellipse ``a, b``, ``contact_force`` its
    fundamental, ``modal_amplitudes`` the modal fundamental);
    ``energy_per_cycle`` is the friction dissipation of all contacts over all
    harmonics, ``pi sum_h h Im(conj(U_h) . F_h)`` [J].

    Attributes
    ----------
    harmonics : ndarray, complex, shape (H + 1, 2C)
        Contact displacement harmonics ``U_h`` [m] (``U_0`` real), columns
        ``(x_0, y_0, x_1, y_1, ...)`` per contact.
    force_harmonics : ndarray, complex, shape (H + 1, 2C)
        Contact force harmonics (on the ground) [N].
    modal_harmonics : ndarray, complex, shape (H + 1, N)
        Modal harmonics ``q_h`` [m].
    amp_x_p2p, amp_y_p2p : float
        Half the peak-to-peak excursion of contact 0's ``x``, ``y`` [m].
    contact_regimes : list of str
        ``"free"``, ``"stuck"``, ``"stick-slip"``, ``"slip"`` or
        ``"separating"`` (some samples separated) per contact.
    aft_cycles : int
        Largest number of contact cycles needed for the periodic state.
    open_fraction : list of float or None
        Per contact, the fraction of the cycle during which a 3D contact is open
        (``n = max(0, n0 + kn u_z) = 0``): the fraction of the ``S`` AFT samples
        with ``n = 0`` (resolution ``1/S``) [1]; ``None`` for a 2D contact.
    stable : bool or None
        Hill stability of the point (``stability=True``; ``None`` when not computed).
    floquet_exponents : ndarray, complex, shape (2N,) or None
        The physically meaningful Floquet exponents [1/s] (``docs/mhb.md``, "Stability").
    stability_loss : str or None
        Where ``stable`` changes along the branch (on the first point of the new state):
        ``"fold"``, ``"period-doubling"`` or ``"neimark-sacker"``.
    """

    harmonics: np.ndarray = None  # type: ignore[assignment]
    force_harmonics: np.ndarray = None  # type: ignore[assignment]
    modal_harmonics: np.ndarray = None  # type: ignore[assignment]
    amp_x_p2p: float = 0.0
    amp_y_p2p: float = 0.0
    contact_regimes: list = field(default_factory=list)
    aft_cycles: int = 0
    open_fraction: list = field(default_factory=list)
    stable: Optional[bool] = None
    floquet_exponents: Optional[np.ndarray] = None
    stability_loss: Optional[str] = None

    @property
    def floquet_multipliers(self) -> Optional[np.ndarray]:
        """``exp(lambda T)`` of :attr:`floquet_exponents`, ``T = 1 / freq_hz`` (``None`` when not computed)."""
        if self.floquet_exponents is None:
            return None
        return np.exp(self.floquet_exponents / self.freq_hz)

    def harmonic_amplitudes(self, coordinate: int = 0) -> np.ndarray:
        """``|U_h|`` [m], ``h = 0..H``, of contact coordinate ``coordinate`` (0: x of contact 0)."""
        return np.abs(self.harmonics[:, coordinate])


@dataclass
class MHBResult(FRFResult):
    """Frequency response by multi-harmonic balance: :class:`FRFResult` plus.

    Attributes
    ----------
    harmonics : int
        ``H``.
    samples : int
        AFT samples per period ``S``.
    contacts : list of ModalContact
    """

    harmonics: int = 1
    samples: int = 0
    contacts: list = field(default_factory=list, repr=False)

    def harmonic_amplitudes(self, coordinate: int = 0) -> np.ndarray:
        """``|U_h|`` per point, shape (P, H + 1) [m]."""
        return np.array([p.harmonic_amplitudes(coordinate) for p in self.points])

    @property
    def stable(self) -> Optional[np.ndarray]:
        """Hill stability per point, shape (P,) of bool (``None`` when computed without
        ``stability=True``)."""
        if not self.points or any(p.stable is None for p in self.points):
            return None
        return np.array([p.stable for p in self.points], dtype=bool)

    def open_fractions(self, contact: int = 0) -> np.ndarray:
        """Fraction of the cycle contact ``contact`` is open, per point, shape (P,) [1]
        (:attr:`MHBPoint.open_fraction`; NaN for a 2D contact)."""
        out = [p.open_fraction[contact] if len(p.open_fraction) > contact else None for p in self.points]
        return np.array([math.nan if v is None else v for v in out], dtype=float)

    def to_dict(self, grid_only: bool = True) -> dict:
        """The single-term ``frf --json`` fields plus ``"harmonics"``, the harmonic content and
        ``"open_fraction"`` (per point, per contact: float for a 3D contact, ``None`` for a 2D one);
        with stability, ``"stable"`` per point and ``"stability_changes"`` (every branch point where
        it changes: ``freq_hz``, ``amp_x``, the new ``stable``, ``kind``)."""
        d = super().to_dict(grid_only)
        pts = [p for p in self.points if p.on_grid or not grid_only]
        d["harmonics"] = self.harmonics
        d["samples"] = self.samples
        d["harmonic_amp_x"] = [p.harmonic_amplitudes(0).tolist() for p in pts]
        d["harmonic_amp_y"] = [p.harmonic_amplitudes(1).tolist() for p in pts]
        d["amp_x_p2p"] = [p.amp_x_p2p for p in pts]
        d["energy_per_cycle"] = [p.energy_per_cycle for p in pts]
        d["contact_regimes"] = [p.contact_regimes for p in pts]
        d["open_fraction"] = [p.open_fraction for p in pts]
        if any(p.stable is not None for p in self.points):
            d["stable"] = [p.stable for p in pts]
            d["stability_changes"] = [{"freq_hz": p.freq_hz, "amp_x": p.amp_x, "stable": p.stable,
                                       "kind": p.stability_loss} for p in self.points if p.stability_loss]
        return d
