"""Command-line interface of the contact library: the subcommands of Sections 3-4.

Subcommands (added by :func:`register`)
---------------------------------------
``df A B``
    Describing function of the elliptical motion ``u_bar = (A cos th, B sin th)``
    (Section 4, eq. 15): spring resistance ``fs_u, fs_v``, friction damping
    ``fc_u, fc_v``, dissipated energy per cycle and the stick-slip regime.
``boundary A``
    Critical minor axis ``b_crit(A)`` above which the contact slips all the
    time (Section 3, Figure 5).
``trajectory A B [--plot FILE] [--json]``
    Steady-state force path in the unit circle (Figures 3-4).
``trajectory3d A B --normal-amplitude C --normal-phase PSI [--plot FILE] [--json]``
    The 3D contact over a cycle of elliptical tangential and harmonic normal motion: force
    path and normal load with stick, slip and open phases (:mod:`contact.plots3d`).
    Both need ``--plot``, ``--json`` or both (``--json`` alone: ``"file": null``).
``diagram --plot FILE``
    Stick-slip diagram in the (a, b) plane (Figure 5).
``surfaces --plot FILE``
    The four describing functions over ``0 <= b <= a <= 4`` (Figure 6).

Every computing subcommand takes ``--json`` and then prints exactly one JSON
object on stdout (non-finite numbers as ``null``) and nothing else there.

Exit codes: 0 success; 1 a computation did not converge (the JSON is still
printed, with ``"success": false``); 2 invalid input (a
:class:`~contact.FrictionInputError` or an argparse error), reported on stderr
as ``frictionfmu: error: <message>`` and, with ``--json``, as
``{"error": "<message>"}`` on stdout.  Inputs are validated before any work
(``--plot`` must name a file with a figure extension, ``--n`` is bounded by
:data:`N_MAX`), so an invalid one writes no file.

Extending
---------
This module knows only its own subcommands.  A package with more
subcommands writes registrars ``register(subparsers)`` against
:mod:`contact.cli_common` (which documents the handler protocol) and builds
its console script as ``main(argv, registrars=(its registrars...))``;
:func:`build_parser` puts :func:`register` first.
"""

from __future__ import annotations

import argparse
from typing import Callable, Iterable, Sequence

import numpy as np

from . import ellipse, plots, plots3d
from .validation import FrictionInputError, check_scalar
from .cli_common import (add_json_flag, make_parser, parse_int, parse_real, plot_path, run_main,
                         save_figure, to_jsonable)

__all__ = ["main", "build_parser", "register", "add_json_flag", "to_jsonable"]

PROG = "frictionfmu"
DESCRIPTION = ("2D stick-slip friction contact (Yang & Menq 1998): "
               "describing functions, stick-slip diagram and force trajectories.")


# ---------------------------------------------------------------- subcommands
def _item(x):
    """Python scalar of a scalar or size-1 array (the table method returns arrays)."""
    return np.asarray(x).item() if isinstance(x, np.ndarray) else x


def _table_unavailable(exc: ImportError) -> FrictionInputError:
    return FrictionInputError(f"`method` 'table' is not available in this installation ({exc})")


def _cmd_df(args) -> dict:
    try:
        r = ellipse.describing_function(args.a, args.b, method=args.method)
    except ModuleNotFoundError as exc:
        if args.method == "table" and exc.name is not None and exc.name.startswith("contact"):
            raise _table_unavailable(exc) from None
        raise
    return {
        "a": float(_item(r.a)), "b": float(_item(r.b)),
        "fs_u": float(_item(r.fs_u)), "fc_u": float(_item(r.fc_u)),
        "fs_v": float(_item(r.fs_v)), "fc_v": float(_item(r.fc_v)),
        "energy": float(_item(r.energy)), "regime": str(_item(r.regime)),
        "swapped": bool(_item(r.swapped)), "method": args.method,
    }


def _cmd_boundary(args) -> dict:
    b_crit = ellipse.full_slip_boundary(args.a)  # validates ``a`` (> 1)
    return {"a": float(args.a), "b_critical": float(b_crit)}


def _plots():
    """``contact.plots`` with matplotlib on the non-interactive Agg backend."""
    import matplotlib  # lazy: matplotlib only for the plotting subcommands
    matplotlib.use("Agg")  # no display needed; must precede the pyplot import
    return plots


def _check_output(args) -> None:
    """``trajectory``, ``trajectory3d``: a figure, the JSON, or both; refused before any work."""
    if args.plot is None and not args.json:
        raise FrictionInputError("`--plot FILE` is required without `--json` (give --plot, --json or both)")


def _figure(args, make) -> "str | None":
    """``save_figure(make(), args.plot)``, or ``None`` (the JSON's ``"file": null``) without ``--plot``."""
    return None if args.plot is None else save_figure(make(), args.plot)


def _cmd_trajectory(args) -> dict:
    _check_output(args)
    ss = ellipse.steady_state(args.a, args.b)
    payload = {
        "a": float(ss.a), "b": float(ss.b), "swapped": bool(ss.swapped),
        "regime": str(ss.regime),
        "transitions": [float(t) for t in np.asarray(ss.transitions).ravel()],
        "transition_kinds": [str(k) for k in ss.transition_kinds],
        "energy": float(ss.energy),
        "success": bool(ss.success), "message": str(ss.message),
    }
    payload["file"] = _figure(args, lambda: _plots().plot_trajectory(ss))
    return payload


def _cmd_trajectory3d(args) -> dict:
    _check_output(args)
    cyc = plots3d.cycle3d(args.a, args.b, args.normal_amplitude, args.normal_phase, samples=args.samples)
    n = cyc.f[:, 2]
    payload = {
        "a": cyc.a, "b": cyc.b, "normal_amplitude": cyc.c, "normal_phase_deg": cyc.phase_deg,
        "samples": int(args.samples), "regime": cyc.regime, "fractions": dict(cyc.fractions),
        "transitions": [float(t) for t in cyc.transitions],
        "transitions_deg": [float(np.degrees(t)) for t in cyc.transitions],
        "transition_kinds": list(cyc.transition_kinds), "energy": cyc.energy,
        "normal_load_min": float(n.min()), "normal_load_max": float(n.max()),
        "cycles": cyc.cycles, "success": cyc.success, "message": cyc.message,
    }

    def draw():
        _plots()  # the Agg backend before pyplot
        return plots3d.plot_cycle3d(cyc)

    payload["file"] = _figure(args, draw)
    return payload


def _fmt_trajectory3d(p: dict) -> str:
    fr = p["fractions"]
    rows = [f"a = {p['a']:.6g}, b = {p['b']:.6g}, c = {p['normal_amplitude']:.6g}, "
            f"psi = {p['normal_phase_deg']:.6g} deg: {p['regime']} (stick {100 * fr['stick']:.2f} %, "
            f"slip {100 * fr['slip']:.2f} %, open {100 * fr['open']:.2f} %)",
            f"  normal load n/n0 in [{p['normal_load_min']:.6g}, {p['normal_load_max']:.6g}], "
            f"energy per cycle W = {p['energy']:.8g}, {p['message']}"]
    rows += [f"  theta = {t:8.3f} deg  {k}" for t, k in zip(p["transitions_deg"], p["transition_kinds"])]
    if p["file"] is not None:
        rows.append(f"plot written to {p['file']}")
    return "\n".join(rows)


def _diagram_grid(amax: float, n: int) -> np.ndarray:
    """``n`` values of ``a`` in ``(1, amax]``, clustered towards ``a = 1``.

    Fewer if ``amax`` is so close to 1 that some round to 1 or coincide (the
    distinct floats above 1 are kept; ``amax`` always is).
    """
    s = np.arange(1, n + 1) / n
    a = 1.0 + (amax - 1.0) * s * s
    return np.unique(a[a > 1.0])


#: ``--help`` of ``--plot`` where the figure is optional (``trajectory``, ``trajectory3d``).
PLOT_OR_JSON = ("draw the figure into FILE (a figure extension); required without --json, optional "
                "with it (then the JSON has \"file\": null)")

#: Largest ``--n`` of ``diagram`` (one full_slip_boundary, <= 25 ms, per value) and of
#: ``surfaces`` (n^2 table points; n^2/2 exact points at about 0.5 ms each, hence the smaller cap).
N_MAX = {"diagram": 2000, "surfaces": 2000, "surfaces-exact": 200}


def _check_n(n, key: str) -> None:
    if n is not None and not 2 <= n <= N_MAX[key]:
        raise FrictionInputError(f"`n` must be an integer in [2, {N_MAX[key]}], got {n!r}")


def _cmd_diagram(args) -> dict:
    amax = check_scalar("amax", args.amax, minimum=1.0, strict=True)
    _check_n(args.n, "diagram")
    plots = _plots()
    a_grid = _diagram_grid(amax, args.n)
    if a_grid.size < 2:
        raise FrictionInputError(f"`amax` must leave room for 2 distinct values of a in (1, amax], got {amax!r}")
    b_crit = np.array([ellipse.full_slip_boundary(a) for a in a_grid])
    payload = {"a": a_grid, "b_critical": b_crit}
    payload["file"] = save_figure(plots.plot_stick_slip_diagram(a_grid, b_crit), args.plot)
    return payload


def _cmd_surfaces(args) -> dict:
    amax = check_scalar("amax", args.amax, minimum=0.0, strict=True)
    _check_n(args.n, "surfaces-exact" if args.method == "exact" else "surfaces")
    plots = _plots()
    grid = plots.surface_grid(amax=amax, n=args.n, method=args.method)
    fig = plots.plot_surfaces(grid)
    payload = {"method": grid["method"], "amax": amax, "shape": list(grid["a"].shape)}
    payload["file"] = save_figure(fig, args.plot)
    return payload


def _fmt_df(p: dict) -> str:
    sw = " (b > a given: u/v axes swapped)" if p.get("swapped") else ""
    return (f"a = {p['a']:.10g}, b = {p['b']:.10g}{sw}: {p['regime']}\n"
            f"  spring resistance  fs_u = {p['fs_u']:.10g}   fs_v = {p['fs_v']:.10g}\n"
            f"  friction damping   fc_u = {p['fc_u']:.10g}   fc_v = {p['fc_v']:.10g}\n"
            f"  energy per cycle   W    = {p['energy']:.10g}")


def _fmt_diagram(p: dict) -> str:
    rows = [f"{'a':>12} {'b_critical':>14}"]
    rows += [f"{a:12.6g} {b:14.8g}" for a, b in zip(p["a"], p["b_critical"])]
    rows.append(f"plot written to {p['file']}")
    return "\n".join(rows)


def _ellipse_parser(sub, name: str, help_: str, description: str, a_unit: str = "", b_unit: str = ""):
    """A subcommand of the elliptical motion ``(A cos th, B sin th)``: the positional semi-axes
    ``A``, ``B`` (their help ``major/minor semi-axis<unit> [1]``)."""
    p = sub.add_parser(name, help=help_, description=description)
    p.add_argument("a", type=parse_real, metavar="A", help=f"major semi-axis{a_unit} [1]")
    p.add_argument("b", type=parse_real, metavar="B", help=f"minor semi-axis{b_unit} [1]")
    return p


def register(sub) -> None:
    """Add the contact subcommands (df, boundary, trajectory, trajectory3d, diagram, surfaces) to ``sub``.

    ``sub`` is the object returned by ``parser.add_subparsers(...)``; see
    :mod:`contact.cli_common` for the handler protocol.
    """
    p = _ellipse_parser(sub, "df", "describing function of an elliptical motion (eq. 15)",
                        "Spring resistance fs and friction damping fc of the dimensionless elliptical "
                        "motion u = (A cos th, B sin th), A, B >= 0 (Yang & Menq 1998, eq. 15).",
                        " k*u/(mu*n)", " k*v/(mu*n)")
    p.add_argument("--method", choices=("exact", "table"), default="exact",
                   help="exact steady state (default) or the interpolated table")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_df, format_text=_fmt_df)

    p = sub.add_parser("boundary", help="full-slip boundary b_crit(A) (Figure 5)",
                       description="Minor semi-axis above which the motion with major "
                       "semi-axis A > 1 slips all the time.")
    p.add_argument("a", type=parse_real, metavar="A", help="major semi-axis, > 1 [1]")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_boundary)

    p = _ellipse_parser(sub, "trajectory", "steady-state force path in the unit circle (Figs 3-4)",
                        "Steady state of the elliptical motion u = (A cos th, B sin th): regime, "
                        "transitions, energy per cycle, and the force path in the unit circle (Figures "
                        "3-4) with --plot. Give --plot, --json or both.")
    p.add_argument("--plot", type=plot_path, default=None, metavar="FILE.png", help=PLOT_OR_JSON)
    add_json_flag(p)
    p.set_defaults(handler=_cmd_trajectory)

    p = sub.add_parser(
        "trajectory3d", help="3D contact over a cycle: force path, normal load, stick/slip/open",
        description="Periodic state of the 3D contact (contact.law3d.Contact3D, isotropic kt) "
        "under the tangential ellipse u = (A cos th, B sin th) and the normal motion "
        "z = C cos(th + PSI), th = omega t, in the dimensionless form of trajectory with the "
        "preload n0 as load scale: u = kt u_t/(mu n0), z = kn u_z/n0 (u_z > 0 presses), "
        "force f/(mu n0), normal load n/n0 = max(0, 1 + z) (open for C > 1 during part of "
        "the cycle), energy in units of (mu n0)^2/kt. C = 0 is trajectory A B. Plots the force "
        "path and the normal load over the cycle with the stick, slip and open phases; "
        "transitions are located to one sample (360/SAMPLES deg). Exit 1 if the state did not "
        "become periodic. Give --plot, --json or both.")
    p.add_argument("a", type=parse_real, metavar="A", help="tangential semi-axis along x, kt*u_x/(mu*n0) [1]")
    p.add_argument("b", type=parse_real, metavar="B", help="tangential semi-axis along y, kt*u_y/(mu*n0) [1]")
    p.add_argument("--normal-amplitude", type=parse_real, default=0.0, metavar="C",
                   help="normal amplitude kn*|u_z|/n0 [1] (default 0: constant load)")
    p.add_argument("--normal-phase", type=parse_real, default=0.0, metavar="PSI",
                   help="phase of u_z ahead of u_x [deg] (default 0)")
    p.add_argument("--samples", type=parse_int, default=3600,
                   help="samples per cycle (default 3600, 16 to 1000000)")
    p.add_argument("--plot", type=plot_path, default=None, metavar="FILE.png", help=PLOT_OR_JSON)
    add_json_flag(p)
    p.set_defaults(handler=_cmd_trajectory3d, format_text=_fmt_trajectory3d)

    p = sub.add_parser("diagram", help="stick-slip diagram in the (a, b) plane (Figure 5)")
    p.add_argument("--plot", type=plot_path, required=True, metavar="FILE.png", help="the figure's file (PNG)")
    p.add_argument("--amax", type=parse_real, default=4.0, help="largest a [1] (default 4)")
    p.add_argument("--n", type=parse_int, default=60,
                   help=f"number of a values in (1, amax] (default 60, at most {N_MAX['diagram']})")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_diagram, format_text=_fmt_diagram)

    p = sub.add_parser("surfaces", help="the four describing functions over 0<=b<=a<=4 (Figure 6)")
    p.add_argument("--plot", type=plot_path, required=True, metavar="FILE.png", help="the figure's file (PNG)")
    p.add_argument("--amax", type=parse_real, default=4.0, help="largest a [1] (default 4)")
    p.add_argument("--n", type=parse_int, default=None,
                   help="grid points per direction (default 81 with the table, 40 exact; at most "
                   f"{N_MAX['surfaces']}, {N_MAX['surfaces-exact']} exact)")
    p.add_argument("--method", choices=("auto", "table", "exact"), default="auto",
                   help="auto (default): the table if available, else exact")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_surfaces)


def build_parser(registrars: Iterable[Callable] = ()) -> argparse.ArgumentParser:
    """The ``frictionfmu`` parser: :func:`register` first, then each of ``registrars``."""
    return make_parser(PROG, DESCRIPTION, (register, *registrars))


def main(argv: Sequence[str] | None = None, registrars: Iterable[Callable] = ()) -> int:
    """Run the CLI; return the exit code (a console script passes it to ``sys.exit``).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default ``sys.argv[1:]``).
    registrars : iterable of callables
        Extra ``register(subparsers)`` functions, added after the contact
        subcommands (the ``frictionfmu`` console script passes the
        subcommands of the packages built on this one).
    """
    return run_main(build_parser(registrars), argv)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
