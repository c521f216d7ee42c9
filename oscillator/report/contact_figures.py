"""Contact-library stage of ``frictionfmu reproduce``: Figures 3-6 of Yang & Menq (1998).

:func:`contact_figures` writes, into the report directory, each figure as a
PNG (matplotlib, Agg canvas, 120 dpi) and the numbers behind it as CSV
(header row with units, ``[-]`` for the dimensionless quantities), and
returns the report sections (:class:`oscillator.report.sections.Section`) with
numerical checks computed on the spot against the paper's closed forms and
independent computations.

Figures (all quantities dimensionless: ``u_bar = k u / (mu n)``,
``f_bar = f / (mu n)``, energy in units of ``(mu n)^2 / k``)

Figure 3
    The "state-by-state" transient of Section 3: the exact contact law
    (:class:`contact.Contact2D` with ``k = mu = n = 1``) driven along the
    ellipse from zero force, converging to the steady state of
    :func:`contact.steady_state` within a few cycles.
    Its first :data:`N_TRANSITIONS` transitions are listed in a table and
    labelled ``theta_k`` in the figure with the same numbers.
Figure 4
    The three types of steady-state force trajectory (fully stuck,
    stick-slip, fully slipping), :func:`contact.plots.plot_trajectory`.
Figure 5
    The stick-slip diagram, :func:`contact.full_slip_boundary` on ``(1, amax]``,
    :func:`contact.plots.plot_stick_slip_diagram`, the axes ending at ``amax``.
Figure 6
    The describing functions ``fs_u, fc_u, fs_v, fc_v`` over
    ``0 <= b <= a <= 4`` (:func:`contact.plots.surface_grid`): 3D surfaces on
    the triangle only, each beside its contour map, with the closed-form
    boundary curves ``b = 0``, eqs. 28-29, and ``b = a``, eqs. 22-23.

The drawing is :mod:`oscillator.report.contact_plots`.  No pyplot: every figure is a bare
:class:`matplotlib.figure.Figure`, so the stage is safe to run in a worker thread and leaves no
global state behind.  Every file is written atomically (:mod:`oscillator.report.csvfile`).
"""

from __future__ import annotations

import math
import pathlib
import time
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Sequence

import numpy as np

import contact
from contact import FrictionInputError, plots
from contact.closed_forms import closed_form_1d, closed_form_circle

from .contact_plots import plot_diagram, plot_surface_maps, plot_trajectories, plot_transient
from .csvfile import save_png, write_csv
from .paper import FIGURE3_AB, FIGURE4_CASES
from .sections import Figure, Section, Table

__all__ = ["contact_figures", "ContactFigures", "FIGURE3_AB", "FIGURE4_CASES", "TOLERANCES"]

#: Pass limits of the numerical checks, with the reason for each.
TOLERANCES: dict[str, tuple[float, str]] = {
    "fig3_last_cycle_vs_steady_state": (
        1e-4, "polygon of the sampled path vs the smooth ellipse: O(a dtheta^2/8) = 2e-5 at "
        "720 samples per cycle, 5e-6 at 1440"),
    "fig4_slip_radius_max_dev": (
        1e-9, "slip forces lie on the unit circle (eq. 3); the solvers work to ~1e-10"),
    "fig4_circle_vs_eq21": (
        1e-8, "exact solution of circular motion, eq. (21); solver accuracy ~1e-10"),
    "fig5_bcrit_table_max_abs_diff": (
        1e-6, "interpolated b_crit of the shipped table: documented < 3e-7 between nodes"),
    "fig5_regime_flips": (
        0.0, "exact regime at b_crit (1 -/+ 1e-4) must be stick-slip / slip"),
    "fig6_surface_b0_max_abs_err": (
        1e-5, "table surface vs eqs. 28-29 (documented table error 4.2e-6; "
        "exact method: the closed forms themselves)"),
    "fig6_surface_circle_max_abs_err": (
        1e-5, "table surface vs eqs. 22-23 (documented table error 4.2e-6)"),
    "fig6_solver_b0_max_abs_err": (
        1e-8, "exact solver forced off the closed forms (closed_forms=False) vs eqs. 28-29; "
        "solver accuracy ~1e-10"),
    "fig6_solver_circle_max_abs_err": (
        1e-8, "exact solver (closed_forms=False) vs eqs. 22-23"),
    "fig6_surface_vs_exact_max_abs": (
        1e-5, "surface vs the exact solver on every grid point (documented table error 4.2e-6)"),
}

_DPI = 120
#: Transitions of the Figure 3 transient listed in its table and labelled in the figure.
N_TRANSITIONS = 8
_FIELDS = ("fs_u", "fc_u", "fs_v", "fc_v")


def _closed_form(curve: str, a) -> dict:
    """``{fs_u, fc_u, fs_v, fc_v}`` on the curve ``"b=0"`` (eqs. 28-29) or ``"b=a"`` (eqs. 22-23)."""
    if curve == "b=a":
        fs, fc = closed_form_circle(a)
        return {"fs_u": fs, "fc_u": fc, "fs_v": fs, "fc_v": fc}
    fs, fc = closed_form_1d(a)
    zero = np.zeros_like(fs)
    return {"fs_u": fs, "fc_u": fc, "fs_v": zero, "fc_v": zero}


# ------------------------------------------------------------------ output
def _save(fig, out_dir: pathlib.Path, name: str, files: list) -> str:
    files.append(save_png(fig, out_dir / name, dpi=_DPI))
    return name


def _write_csv(out_dir: pathlib.Path, name: str, header: Sequence[str], rows, files: list) -> str:
    files.append(write_csv(out_dir / name, header, rows, bools_as_int=True))
    return name


def _check_rows(checks: dict, names: Sequence[str]) -> list:
    rows = []
    for name in names:
        tol, why = TOLERANCES[name]
        val = checks[name]
        rows.append([name, val, tol, bool(val <= tol), why])
    return rows


_CHECK_COLUMNS = ["check", "value", "limit", "pass", "basis of the limit"]


# --------------------------------------------------------------- Figure 3
def _figure3(out_dir: pathlib.Path, quick: bool, files: list, checks: dict) -> Section:
    a, b = FIGURE3_AB
    m = 720 if quick else 1440          # samples per cycle
    ncyc = 5
    th = np.linspace(0.0, 2.0 * np.pi * ncyc, ncyc * m + 1)
    u = np.column_stack([a * np.cos(th), b * np.sin(th)])
    law = contact.Contact2D(k=1.0, mu=1.0, normal_load=1.0)  # dimensionless: u_bar = u, f_bar = f
    res = law.simulate_path(u, f0=[0.0, 0.0])
    ss = contact.steady_state(a, b, n_points=m + 1)
    f_ss = np.vstack([ss.f[:-1]] * ncyc + [ss.f[-1:]])
    dev = np.hypot(*(res.f - f_ss).T)
    per_cycle = [float(dev[k * m:(k + 1) * m + 1].max()) for k in range(ncyc)]
    checks["fig3_last_cycle_vs_steady_state"] = per_cycle[-1]
    slipping = res.slipping.copy()
    slipping[0] = False  # the start: stuck with zero force
    edges = np.flatnonzero(slipping[1:] != slipping[:-1]) + 1
    # a transition lies in the segment that ends at the first sample of the new state
    trans = [(float(0.5 * (th[i - 1] + th[i])), "stick-to-slip" if slipping[i] else "slip-to-stick")
             for i in edges]

    labelled = trans[:N_TRANSITIONS]  # the table's transitions, numbered as there
    fig = plot_transient(th, res.f, slipping, labelled, dev, a, b, ncyc)
    png = _save(fig, out_dir, "figure3.png", files)

    step = max(1, m // 360)  # the CSV at 1 degree
    idx = np.arange(0, len(th), step)
    data = _write_csv(out_dir, "figure3.csv",
                      ["cycle [-]", "theta [rad]", "u [-]", "v [-]", "f_u [-]", "f_v [-]",
                       "slipping [bool]", "f_u_steady [-]", "f_v_steady [-]"],
                      ([int(min(i // m, ncyc - 1)) + 1, th[i], u[i, 0], u[i, 1], res.f[i, 0],
                        res.f[i, 1], slipping[i], f_ss[i, 0], f_ss[i, 1]] for i in idx), files)
    trans_rows = [[k + 1, t, math.degrees(t), kind] for k, (t, kind) in enumerate(labelled)]
    trans_csv = _write_csv(out_dir, "figure3_transitions.csv",
                           ["k [-]", "theta [rad]", "theta [deg]", "kind"], trans_rows, files)
    conv_rows = [[k + 1, v] for k, v in enumerate(per_cycle)]
    res_deg = 360.0 / m
    return Section(
        "figure3", "Figure 3 \u2013 friction force by state-by-state simulation",
        [
            f"The exact contact law (Section 2, integrated exactly on each straight segment) is "
            f"driven along the dimensionless ellipse u = ({a:g} cos theta, {b:g} sin theta), "
            f"{m} samples per cycle, starting stuck with zero force, as in Section 3 of the paper. "
            f"Stick arcs are thin blue, slip arcs thick red on the unit circle; the first "
            f"{len(labelled)} transitions are marked (circle: stick-to-slip, square: slip-to-stick) "
            f"and labelled theta_1 .. theta_{len(labelled)}, numbered as in the table below; "
            f"transitions at the same point of the circle share a label (from theta_5 on they "
            f"repeat at the steady state's transition points).",
            f"As the paper states, the steady state is reached within a few cycles: the largest "
            f"distance from the steady state of contact.steady_state (found independently, as "
            f"the fixed point of the half-cycle map) falls from {per_cycle[0]:.3g} in the first "
            f"cycle to {per_cycle[-1]:.2g} in cycle {ncyc}, the size of the error of replacing "
            f"the ellipse by its {m}-sided polygon.",
            f"Transition angles are resolved to the sample spacing ({res_deg:.2g} deg; each is "
            f"the midpoint of the segment in which the state changes).",
        ],
        [Figure(png, "Figure 3. (a) Force trajectory from zero force to "
                f"the steady state; (b) distance from the steady state (data: {data}).")],
        [Table(f"Transitions of the transient (first {len(labelled)}, labelled theta_k in the figure)",
               ["k", "theta [rad]", "theta [deg]", "kind"],
               trans_rows, trans_csv),
         Table("Convergence: max |f - f_steady| per cycle", ["cycle", "max |f - f_steady| [-]"],
               conv_rows),
         Table("Check", _CHECK_COLUMNS, _check_rows(checks, ["fig3_last_cycle_vs_steady_state"]))],
    )


# --------------------------------------------------------------- Figure 4
def _figure4(out_dir: pathlib.Path, quick: bool, files: list, checks: dict) -> Section:
    states = [(label, contact.steady_state(a, b)) for label, a, b in FIGURE4_CASES]
    fig = plot_trajectories(states)
    png = _save(fig, out_dir, "figure4.png", files)

    rows = []
    for label, ss in states:
        stuck = np.asarray(ss.sticking, dtype=bool)
        for th, f, st in zip(ss.theta, ss.f, stuck):
            rows.append([ss.regime, ss.a, ss.b, th, f[0], f[1], not st])
    data = _write_csv(out_dir, "figure4.csv",
                      ["regime", "a [-]", "b [-]", "theta [rad]", "f_u [-]", "f_v [-]",
                       "slipping [bool]"], rows, files)

    trows = []
    slip_dev = 0.0
    for label, ss in states:
        slip = ~np.asarray(ss.sticking, dtype=bool)
        if slip.any():
            slip_dev = max(slip_dev, float(np.abs(np.hypot(*ss.f[slip].T) - 1.0).max()))
        trans = np.asarray(ss.transitions, dtype=float)
        if trans.size == 0:
            note = "none (stuck all cycle)" if ss.regime == "stuck" else "none (slips all cycle)"
            trows.append([label, ss.a, ss.b, ss.regime, ss.energy, None, None, None, note])
        for k, (t, kind) in enumerate(zip(trans, ss.transition_kinds)):
            trows.append([label, ss.a, ss.b, ss.regime, ss.energy, k + 1, float(t),
                          math.degrees(float(t)), kind])
    checks["fig4_slip_radius_max_dev"] = slip_dev
    a_c = 2.0
    circ = contact.steady_state(a_c, a_c)
    th = np.asarray(circ.theta)
    s = math.sqrt(1.0 - 1.0 / a_c ** 2)
    eq21 = np.column_stack([np.cos(th) / a_c - s * np.sin(th), np.sin(th) / a_c + s * np.cos(th)])
    checks["fig4_circle_vs_eq21"] = float(np.abs(circ.f - eq21).max())
    tcols = ["case", "a [-]", "b [-]", "regime", "energy per cycle [-]", "k", "theta_k [rad]",
             "theta_k [deg]", "kind"]
    trans_csv = _write_csv(out_dir, "figure4_transitions.csv",
                           ["case", "a [-]", "b [-]", "regime", "energy [-]", "k [-]",
                            "theta [rad]", "theta [deg]", "kind"], trows, files)
    return Section(
        "figure4", "Figure 4 \u2013 three types of steady-state force trajectory",
        [
            "Steady-state friction force of the elliptical motion u = (a cos theta, b sin theta) "
            "in the unit circle (contact.steady_state, the periodic solution found as a fixed "
            "point of the half-cycle map): (a) fully stuck, an ellipse inside the circle; "
            "(b) alternating stick (thin blue) and slip (thick red, on the circle) with four "
            "transitions per cycle; (c) fully slipping, the force runs around the circle. The "
            "paper gives no values of a and b; these lie well inside the three regions of "
            f"Figure 5 (b_crit(2) = {contact.full_slip_boundary(2.0):.4f}).",
            "Checks: slip forces lie on the unit circle, and the steady state of circular motion "
            "a = b = 2 equals the paper's exact solution, eq. (21).",
        ],
        [Figure(png, "Figure 4. Steady-state friction force "
                f"trajectories: (a) fully stuck; (b) stick-slip; (c) fully slipping (data: {data}).")],
        [Table("Transition angles per case", tcols, trows, trans_csv),
         Table("Checks", _CHECK_COLUMNS,
               _check_rows(checks, ["fig4_slip_radius_max_dev", "fig4_circle_vs_eq21"]))],
    )


# --------------------------------------------------------------- Figure 5
def _diagram_grid(amax: float, n: int) -> np.ndarray:
    """``n`` values of ``a`` in ``(1, amax]``, clustered towards ``a = 1``
    (as ``frictionfmu diagram``)."""
    s = np.arange(1, n + 1) / n
    return 1.0 + (amax - 1.0) * s * s


def _figure5(out_dir: pathlib.Path, quick: bool, files: list, checks: dict) -> Section:
    amax, n = 4.0, (30 if quick else 60)
    a_grid = _diagram_grid(amax, n)
    b_crit = np.array([contact.full_slip_boundary(a) for a in a_grid])
    fig = plot_diagram(a_grid, b_crit)
    png = _save(fig, out_dir, "figure5.png", files)
    data = _write_csv(out_dir, "figure5.csv", ["a [-]", "b_critical [-]"],
                      zip(a_grid, b_crit), files)

    checks["fig5_bcrit_table_max_abs_diff"] = float(
        np.abs(contact.full_slip_boundary_table(a_grid) - b_crit).max())
    probe = a_grid[:: max(1, n // 6)]
    flips = 0
    for a, bc in zip(probe, b_crit[:: max(1, n // 6)]):
        below = contact.describing_function(a, bc * (1.0 - 1e-4)).regime
        above = contact.describing_function(a, bc * (1.0 + 1e-4)).regime
        flips += int(below != "stick-slip") + int(above != "slip")
    checks["fig5_regime_flips"] = float(flips)
    pick = sorted({0, n // 4, n // 2, (3 * n) // 4, n - 1})
    rows = [[float(a_grid[i]), float(b_crit[i]), float(b_crit[i] / math.sqrt(a_grid[i])),
             float(1.0 / a_grid[i])] for i in pick]
    return Section(
        "figure5", "Figure 5 \u2013 stick-slip diagram",
        [
            f"Full-slip boundary b_crit(a) (contact.full_slip_boundary: the minimum of the slip "
            f"rate c of the full-slip solution, eq. (14), touches zero) on {n} values of a in "
            f"(1, {amax:g}], clustered towards a = 1. Fully stuck for a < 1; stick-slip below "
            f"b_crit; full slip between b_crit and b = a, as in the paper.",
            "Checks: the interpolated boundary of the shipped describing-function table agrees "
            f"with the exact one, and the exact regime just below / above b_crit (factor "
            f"1 -/+ 1e-4) is stick-slip / slip at {len(probe)} values of a.",
        ],
        [Figure(png, "Figure 5. Stick-slip diagram.")],
        [Table("Full-slip boundary at selected a (all values in the CSV)",
               ["a [-]", "b_crit [-]", "b_crit / sqrt(a) [-]", "1 / a [-]"], rows, data),
         Table("Checks", _CHECK_COLUMNS,
               _check_rows(checks, ["fig5_bcrit_table_max_abs_diff", "fig5_regime_flips"]))],
    )


# --------------------------------------------------------------- Figure 6
def _figure6(out_dir: pathlib.Path, quick: bool, files: list, checks: dict) -> Section:
    amax = 4.0
    grid = plots.surface_grid(amax=amax, n=41 if quick else 81, method="auto")
    method = grid["method"]
    A, B = grid["a"], grid["b"]

    # the exact solver on every grid point: regimes, and the check of the surface
    exact = {k: np.empty(A.shape) for k in _FIELDS}
    regime = np.empty(A.shape, dtype=object)
    for idx in np.ndindex(A.shape):
        r = contact.describing_function(float(A[idx]), float(B[idx]), method="exact")
        regime[idx] = r.regime
        for k in _FIELDS:
            exact[k][idx] = getattr(r, k)
    diff = np.max([np.abs(grid[k] - exact[k]) for k in _FIELDS], axis=0)
    iw = np.unravel_index(int(np.argmax(diff)), diff.shape)
    checks["fig6_surface_vs_exact_max_abs"] = float(diff[iw])
    worst_at = (float(A[iw]), float(B[iw]))
    energy = np.pi * (A * grid["fc_u"] + B * grid["fc_v"])

    fig = plot_surface_maps(grid, b_crit=contact.full_slip_boundary_table)
    png = _save(fig, out_dir, "figure6.png", files)
    data = _write_csv(out_dir, "figure6.csv",
                      ["a [-]", "b [-]", "fs_u [-]", "fc_u [-]", "fs_v [-]", "fc_v [-]",
                       "energy [-]", "regime"],
                      ([A[i], B[i], grid["fs_u"][i], grid["fc_u"][i], grid["fs_v"][i],
                        grid["fc_v"][i], energy[i], regime[i]] for i in np.ndindex(A.shape)),
                      files)

    # boundary curves: the surface's edge rows (lambda = b/a = 0 and 1) against the closed
    # forms, and the general exact solver (closed forms switched off) on the same points
    a_edge = A[:, 0]
    rows, worst = [], {}
    for curve, col in (("b=0", 0), ("b=a", -1)):
        b_edge = B[:, col]
        cf = _closed_form(curve, a_edge)
        solver = {k: np.empty(a_edge.shape) for k in _FIELDS}
        for i, (a, b) in enumerate(zip(a_edge, b_edge)):
            r = contact.describing_function(float(a), float(b), closed_forms=False)
            for k in _FIELDS:
                solver[k][i] = getattr(r, k)
        worst[curve] = (max(np.abs(grid[k][:, col] - cf[k]).max() for k in _FIELDS),
                        max(np.abs(solver[k] - cf[k]).max() for k in _FIELDS))
        for i, (a, b) in enumerate(zip(a_edge, b_edge)):
            for k in _FIELDS:
                rows.append([curve, a, b, k, cf[k][i], grid[k][i, col], solver[k][i]])
    checks["fig6_surface_b0_max_abs_err"] = float(worst["b=0"][0])
    checks["fig6_surface_circle_max_abs_err"] = float(worst["b=a"][0])
    checks["fig6_solver_b0_max_abs_err"] = float(worst["b=0"][1])
    checks["fig6_solver_circle_max_abs_err"] = float(worst["b=a"][1])
    bnd = _write_csv(out_dir, "figure6_closed_forms.csv",
                     ["curve", "a [-]", "b [-]", "function", "closed_form [-]",
                      "surface [-]", "exact_solver [-]"], rows, files)

    table_err = ""
    if method == "table":
        overall = contact.table.TABLE_INFO.get("errors", {}).get("overall", {})
        if "max_abs" in overall:
            table_err = (f" For comparison, the table's stored validation error (against the "
                         f"exact solver, {overall.get('points', '?')} points, 0 <= b <= a <= 1000): "
                         f"max {overall['max_abs']:.2g}, rms {overall.get('rms', float('nan')):.2g}.")
    check_names = ["fig6_surface_b0_max_abs_err", "fig6_surface_circle_max_abs_err",
                   "fig6_solver_b0_max_abs_err", "fig6_solver_circle_max_abs_err",
                   "fig6_surface_vs_exact_max_abs"]
    return Section(
        "figure6", "Figure 6 \u2013 spring resistance and friction damping surfaces",
        [
            f"The describing functions fs_u, fc_u, fs_v, fc_v (eq. 15) on the grid "
            f"a = 0 .. {amax:g} ({A.shape[0]} values) by b/a = 0 .. 1 ({A.shape[1]} values), "
            f"by the {method} method (contact.plots.surface_grid), drawn on their domain "
            f"0 <= b <= a only: a 3D view (left) and a contour map with labelled contours and a "
            f"colour bar (right) of each function. The black curves are the "
            f"closed forms of one-dimensional motion b = 0, eqs. (28)-(29) (fs_v = fc_v = 0), "
            f"the red curves those of circular motion b = a, eqs. (22)-(23); both are stuck "
            f"(fs = a or b, fc = 0) for a <= 1. On the maps, the dashed white line a = 1 bounds "
            f"the fully stuck region and the dotted white curve is the full-slip boundary "
            f"b_crit(a) of Figure 5 (the shipped table's).",
            "Checks computed here: the surface's edges b = 0 and b = a against the closed forms; "
            "the general exact solver with the closed forms switched off (closed_forms=False) "
            "against them on the same points, an independent check of the solver against the "
            f"paper's analysis; and the surface against the exact solver on all {A.size} grid "
            f"points (largest difference {diff[iw]:.2g} at a = {worst_at[0]:.4g}, "
            f"b = {worst_at[1]:.4g}).{table_err}",
        ],
        [Figure(png, "Figure 6. Dimensionless spring resistance and "
                "friction damping of elliptical motion on 0 <= b <= a: 3D views and contour maps; "
                f"boundary curves: closed forms (data: {data}).")],
        [Table("Numerical checks (max abs difference over the four functions; "
               "boundary-curve data in the CSV)", _CHECK_COLUMNS, _check_rows(checks, check_names), bnd)],
    )


# -------------------------------------------------------------------- stage
_STEPS = (_figure3, _figure4, _figure5, _figure6)


@dataclass
class ContactFigures:
    """Result of :func:`contact_figures`.

    Attributes
    ----------
    sections : list of Section
        One report section per figure (ids ``figure3`` .. ``figure6``).
    files : list of str
        The file names written (relative to the report directory).
    checks : dict
        ``name -> value`` of the numerical checks (dimensionless; limits in :data:`TOLERANCES`).
    seconds : dict
        ``figure id -> wall time`` [s].
    """

    sections: List[Section]
    files: List[str]
    checks: Dict[str, float]
    seconds: Dict[str, float]

    def beyond_tolerance(self) -> Dict[str, float]:
        """The checks above their limit in :data:`TOLERANCES`."""
        return {k: v for k, v in self.checks.items()
                if k in TOLERANCES and not (v <= TOLERANCES[k][0])}


def contact_figures(out_dir: pathlib.Path, *, quick: bool = False,
                    progress: Callable[[int, int], Any] | None = None) -> ContactFigures:
    """Figures 3-6 of the paper, their data and numerical checks, into ``out_dir``.

    Parameters
    ----------
    out_dir : pathlib.Path
        Report directory (created if missing).  Written: ``figure3.png``,
        ``figure3.csv``, ``figure3_transitions.csv``, ``figure4.png``,
        ``figure4.csv``, ``figure4_transitions.csv``, ``figure5.png``,
        ``figure5.csv``, ``figure6.png``, ``figure6.csv``,
        ``figure6_closed_forms.csv``.
    quick : bool
        Coarser grids: Figure 5 on 30 values of ``a`` instead of 60, Figure 6
        on 41 x 41 instead of 81 x 81 points, Figure 3 at 720 instead of 1440
        samples per cycle.
    progress : callable, optional
        ``progress(i, n)`` after each of the ``n`` sub-steps (``i = 1 .. n``).

    Returns
    -------
    ContactFigures

    Raises
    ------
    contact.FrictionInputError
        For an invalid ``quick`` or ``progress``.
    """
    if not isinstance(quick, (bool, np.bool_)):
        raise FrictionInputError(f"`quick` must be a bool, got {quick!r}")
    if progress is not None and not callable(progress):
        raise FrictionInputError(f"`progress` must be callable or None, got {progress!r}")
    try:
        out_dir = pathlib.Path(out_dir)
    except TypeError:
        raise FrictionInputError(f"`out_dir` must be a path, got {out_dir!r}") from None
    out_dir.mkdir(parents=True, exist_ok=True)

    result = ContactFigures([], [], {}, {})
    for i, step in enumerate(_STEPS, start=1):
        t0 = time.perf_counter()
        sec = step(out_dir, bool(quick), result.files, result.checks)
        result.seconds[sec.id] = time.perf_counter() - t0
        result.sections.append(sec)
        if progress is not None:
            progress(i, len(_STEPS))
    return result
