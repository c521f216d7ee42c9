"""Co-simulation points of the report section "Variable normal load and separation" (issue 14).

:class:`FMUCosim3D` is the ``cosim`` hook of :func:`oscillator.report.normal_load.normal_load_study`:
one :func:`oscillator.cosimulate3d` run of the benchmark model per point with the report's 3D FMU
pair (:class:`oscillator.report.fmus.FMUSet`: ``FrictionContact3D.fmu`` native when the report
runs the native build, else pythonfmu, and ``ModalOscillator3D.fmu`` the same), coupled by
Gauss-Seidel at 400 steps per period, from the MHB point until periodic (the time integration's
start; measured at n0 = 0.5 N: 17-21 periods, 0.4 s per point, against 50-61 periods, 1 s, from
rest, with the same result to 2e-6).  Gauss-Seidel is second order in the step: it agrees with the
time integration to about 2e-5 in ``amp_x`` at 1 Hz, ``n0 = 1`` N (tests/oscillator/cosim/
test_master.py) and to 1e-4 at most report points, 1.4e-3 at the most step-sensitive one
(n0 = 2 N, 1.05 Hz, on the rise to the jump; 1.2e-4 at 1600 steps per period); the first-order
Jacobi scheme of libcosim is 4.7 % off in ``amp_y`` at 1 Hz.

:func:`report_cosim3d` builds the hook from an :class:`~oscillator.report.fmus.FMUSet` (or says
why there is none); :func:`cosim_row`, :func:`cosim_checks` and :func:`cosim_table` are the
points' rows, ``summary.json`` entry and report table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, List, Optional, Tuple

from ..cosim.fmus import fmu_build_of
from ..cosim.master import CosimResult, cosimulate3d
from ..model.contacts import ModalContact
from ..model.system import ModalSystem
from .compare import COSIM_TI_TOLERANCE
from .fmus import FMUSet
from .rows import percent_columns
from .sections import Table

__all__ = ["COSIM3D_TOLERANCE", "COSIM_COLUMNS", "FMUCosim3D", "report_cosim3d", "cosim_row",
           "cosim_ok", "cosim_checks", "cosim_table"]

#: Tolerance on ``|cosim/TI - 1|`` of the x amplitude: the 2D co-simulation's 0.5 % at 400 steps
#: per period (:data:`oscillator.report.compare.COSIM_TI_TOLERANCE`), the step error of the
#: second-order coupling (measured up to 1.4e-3 on the full report's points, module docstring).
COSIM3D_TOLERANCE = COSIM_TI_TOLERANCE
#: Columns of ``normal_load_cosim.csv`` and of the section's co-simulation table.
COSIM_COLUMNS = ["n0 [N]", "freq_hz [Hz]", "ti_amp_x [m]", "cosim_amp_x [m]", "cosim/ti-1 [-]",
                 "mhb_open_fraction [-]", "cosim_open_fraction [-]", "periods", "periodic"]


@dataclass
class FMUCosim3D:
    """The ``cosim`` hook: ``hook(contact, freq_hz, mhb_point)`` -> :class:`~oscillator.cosim.CosimResult`
    (its 3D fields set).

    Attributes
    ----------
    contact_fmu, oscillator_fmu : str
        ``FrictionContact3D.fmu`` and ``ModalOscillator3D.fmu``.
    model : path
        The benchmark model (its modes, masses, damping and forcing; the contact is the hook's).
    steps_per_period : int
        Communication steps per period (400).
    coupling : str
        ``"gauss-seidel"`` (second order; ``"jacobi"`` is first order).
    start : str
        ``"mhb"``: from the MHB point (``mhb_point``; at rest if it is None), ``"rest"``: from rest.
    max_periods : int
        Periods at most (a slowly relaxing point is reported as not periodic).
    """

    contact_fmu: str
    oscillator_fmu: str
    model: Any
    steps_per_period: int = 400
    coupling: str = "gauss-seidel"
    start: str = "mhb"
    max_periods: int = 2000
    _system: Optional[ModalSystem] = field(default=None, init=False, repr=False)

    def __call__(self, contact: ModalContact, freq_hz: float, mhb_point: Any = None) -> CosimResult:
        if self._system is None:
            self._system = ModalSystem.from_file(self.model)
        return cosimulate3d(float(freq_hz), system=self._system, contact=[contact], contact_fmu=self.contact_fmu,
                            oscillator_fmu=self.oscillator_fmu, steps_per_period=self.steps_per_period,
                            coupling=self.coupling, max_periods=self.max_periods,
                            initial=mhb_point if self.start == "mhb" else None)

    def builds(self) -> Tuple[str, str]:
        """``(contact build, oscillator build)``: ``"native"`` or ``"pythonfmu"`` (model descriptions)."""
        return fmu_build_of(self.contact_fmu), fmu_build_of(self.oscillator_fmu)

    def describe(self) -> str:
        """The runs in words: the FMUs and their builds, coupling, step, start."""
        c, o = self.builds()
        order = "second order" if self.coupling == "gauss-seidel" else "first order"
        start = "the MHB point" if self.start == "mhb" else "rest"
        return (f"FrictionContact3D.fmu ({c}) with ModalOscillator3D.fmu ({o}), {self.coupling} coupling "
                f"({order}), {self.steps_per_period} steps per period, from {start} until periodic")


def report_cosim3d(fmus: Optional[FMUSet], model) -> Tuple[Optional[FMUCosim3D], str]:
    """``(hook, "")`` for the 3D pair of ``fmus`` (:attr:`FMUSet.contact3d`, ``oscillator3d``),
    or ``(None, why not)``."""
    if fmus is None:
        return None, "no FMUs"
    if not fmus.contact3d or not fmus.oscillator3d:
        return None, f"the 3D FMU pair (FrictionContact3D.fmu, ModalOscillator3D.fmu) is not in {fmus.source}"
    return FMUCosim3D(fmus.contact3d, fmus.oscillator3d, Path(model)), ""


def cosim_row(n0: float, freq_hz: float, ti_amp_x: float, mhb_point: Any, res: Any) -> list:
    """A row of :data:`COSIM_COLUMNS` (``res``: the hook's result; open fraction and periods if it has them)."""
    return [float(n0), float(freq_hz), float(ti_amp_x), float(res.amp_x), float(res.amp_x / ti_amp_x - 1.0),
            float(mhb_point.open_fraction[0]) if mhb_point is not None else None,
            float(getattr(res, "open_fraction", math.nan)), int(getattr(res, "cycles", 0)), bool(res.success)]


def _ok_rows(rows: List[list]) -> Tuple[list, list]:
    beyond = [[r[0], r[1], r[4]] for r in rows if not abs(r[4]) <= COSIM3D_TOLERANCE]
    return beyond, [[r[0], r[1]] for r in rows if not r[8]]


def cosim_ok(rows: List[list], errors: List[str]) -> bool:
    """Every point periodic and within :data:`COSIM3D_TOLERANCE` of the time integration, no error."""
    beyond, not_periodic = _ok_rows(rows)
    return not (beyond or not_periodic or errors)


def cosim_checks(rows: List[list], errors: List[str], note: str, skipped: str) -> Any:
    """The ``normal_load_cosim`` entry of ``summary.json``."""
    if skipped:
        return f"not run: {skipped}"
    beyond, not_periodic = _ok_rows(rows)
    return {"points": len(rows), "max_rel_dev": max((abs(r[4]) for r in rows), default=math.nan),
            "tolerance": COSIM3D_TOLERANCE, "beyond_tolerance": beyond, "not_periodic": not_periodic,
            "errors": list(errors), "max_open_fraction": max((r[6] for r in rows), default=math.nan),
            "setup": note, "ok": cosim_ok(rows, errors)}


def cosim_table(rows: List[list]) -> Table:
    """The section's table of the co-simulation points (deviation and open fractions in percent, as
    every table of the report; ``normal_load_cosim.csv`` holds fractions)."""
    return Table(f"Co-simulation against time integration (x amplitude; tolerance on |cosim/TI-1|: "
                 f"{100 * COSIM3D_TOLERANCE:.1f} %) and the open fraction by MHB and co-simulation (percent)",
                 ["n0 [N]", "freq_hz [Hz]", "TI |X1| [m]", "cosim |X1| [m]", "cosim/TI-1 [%]", "open (MHB) [%]",
                  "open (cosim) [%]", "periods", "periodic"], percent_columns(rows, (4, 5, 6)),
                 "normal_load_cosim.csv")
