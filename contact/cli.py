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
``trajectory A B --plot FILE``
    Steady-state force path in the unit circle (Figures 3-4).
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

from . import ellipse, plots
from ._validation import FrictionInputError, check_scalar
from .cli_common import (add_json_flag, make_parser, parse_real, plot_path, run_main, save_figure,
                         to_jsonable)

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


def _cmd_trajectory(args) -> dict:
    plots = _plots()
    ss = ellipse.steady_state(args.a, args.b)
    payload = {
        "a": float(ss.a), "b": float(ss.b), "swapped": bool(ss.swapped),
        "regime": str(ss.regime),
        "transitions": [float(t) for t in np.asarray(ss.transitions).ravel()],
        "transition_kinds": [str(k) for k in ss.transition_kinds],
        "energy": float(ss.energy),
        "success": bool(ss.success), "message": str(ss.message),
    }
    payload["file"] = save_figure(plots.plot_trajectory(ss), args.plot)
    return payload


def _diagram_grid(amax: float, n: int) -> np.ndarray:
    """``n`` values of ``a`` in ``(1, amax]``, clustered towards ``a = 1``.

    Fewer if ``amax`` is so close to 1 that some round to 1 or coincide (the
    distinct floats above 1 are kept; ``amax`` always is).
    """
    s = np.arange(1, n + 1) / n
    a = 1.0 + (amax - 1.0) * s * s
    return np.unique(a[a > 1.0])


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


def register(sub) -> None:
    """Add the contact subcommands (df, boundary, trajectory, diagram, surfaces) to ``sub``.

    ``sub`` is the object returned by ``parser.add_subparsers(...)``; see
    :mod:`contact.cli_common` for the handler protocol.
    """
    p = sub.add_parser("df", help="describing function of an elliptical motion (eq. 15)",
                       description="Spring resistance fs and friction damping fc of the "
                       "dimensionless elliptical motion u = (A cos th, B sin th), A, B >= 0 "
                       "(Yang & Menq 1998, eq. 15).")
    p.add_argument("a", type=parse_real, metavar="A", help="major semi-axis k*u/(mu*n) [1]")
    p.add_argument("b", type=parse_real, metavar="B", help="minor semi-axis k*v/(mu*n) [1]")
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

    p = sub.add_parser("trajectory", help="steady-state force path in the unit circle (Figs 3-4)")
    p.add_argument("a", type=parse_real, metavar="A", help="major semi-axis [1]")
    p.add_argument("b", type=parse_real, metavar="B", help="minor semi-axis [1]")
    p.add_argument("--plot", type=plot_path, required=True, metavar="FILE.png")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_trajectory)

    p = sub.add_parser("diagram", help="stick-slip diagram in the (a, b) plane (Figure 5)")
    p.add_argument("--plot", type=plot_path, required=True, metavar="FILE.png")
    p.add_argument("--amax", type=parse_real, default=4.0, help="largest a (default 4)")
    p.add_argument("--n", type=int, default=60,
                   help=f"number of a values in (1, amax] (default 60, at most {N_MAX['diagram']})")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_diagram, format_text=_fmt_diagram)

    p = sub.add_parser("surfaces", help="the four describing functions over 0<=b<=a<=4 (Figure 6)")
    p.add_argument("--plot", type=plot_path, required=True, metavar="FILE.png")
    p.add_argument("--amax", type=parse_real, default=4.0, help="largest a (default 4)")
    p.add_argument("--n", type=int, default=None,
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
