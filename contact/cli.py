"""Command-line interface ``frictionfmu`` (console script ``contact.cli:main``).

Subcommands
-----------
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
``{"error": "<message>"}`` on stdout.

Extending
---------
Other packages add subcommands through a module that defines
``register(subparsers)`` (see :data:`EXTENSIONS`).  ``register`` adds parsers
with ``subparsers.add_parser(...)``, and for each one calls
``parser.set_defaults(handler=fn)`` where ``fn(args) -> dict`` returns the
JSON payload; :func:`add_json_flag` adds the standard ``--json`` flag, and
``set_defaults(format_text=g)`` with ``g(payload) -> str`` overrides the
default human-readable rendering.  A payload key ``"success": False`` makes the
exit code 1.  Extension modules are imported only when the CLI runs, and a
missing module is skipped silently.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from typing import Any, Callable, Sequence

import numpy as np

from ._validation import FrictionInputError, check_scalar

__all__ = ["main", "build_parser", "add_json_flag", "to_jsonable", "EXTENSIONS"]

PROG = "frictionfmu"

#: Modules that may contribute subcommands via ``register(subparsers)``; each
#: is imported lazily and skipped if (exactly) that module does not exist.
EXTENSIONS: tuple[str, ...] = ("oscillator._cli", "oscillator._cli_cosim", "oscillator._cli_reproduce")


# --------------------------------------------------------------------- helpers
class _UsageError(Exception):
    """An argparse error, raised instead of exiting so that ``--json`` works."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # noqa: D401 - argparse API
        raise _UsageError(f"{self.format_usage()}{self.prog}: error: {message}")


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """Add the standard ``--json`` flag to a subcommand parser."""
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object on stdout (NaN as null) and nothing else")


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples and non-finite floats for :func:`json.dumps`.

    Non-finite floats (NaN, +-inf) become ``None`` (JSON ``null``).
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    return str(obj)


def _dumps(payload: dict) -> str:
    return json.dumps(to_jsonable(payload), allow_nan=False)


def _format_text(payload: dict) -> str:
    lines = []
    for key, val in payload.items():
        val = to_jsonable(val)
        if isinstance(val, float):
            val = f"{val:.10g}"
        elif isinstance(val, list):
            val = ", ".join(f"{v:.10g}" if isinstance(v, float) else str(v) for v in val) or "-"
        lines.append(f"{key:>16}: {val}")
    return "\n".join(lines)


def _real(text: str) -> float:
    """argparse type: any float literal (``nan``/``inf`` pass, the library rejects them
    with a message naming the parameter)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None


def _png_path(text: str) -> str:
    if not text:
        raise argparse.ArgumentTypeError("the plot file name must not be empty")
    return text


# ---------------------------------------------------------------- subcommands
def _item(x):
    """Python scalar of a scalar or size-1 array (the table method returns arrays)."""
    return np.asarray(x).item() if isinstance(x, np.ndarray) else x


def _table_unavailable(exc: ImportError) -> FrictionInputError:
    return FrictionInputError(f"`method` 'table' is not available in this installation ({exc})")


def _cmd_df(args) -> dict:
    import contact
    try:
        r = contact.describing_function(args.a, args.b, method=args.method)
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
    import contact
    b_crit = contact.full_slip_boundary(args.a)  # validates ``a`` (> 1)
    return {"a": float(args.a), "b_critical": float(b_crit)}


def _plots():
    """``contact.plots`` with matplotlib on the non-interactive Agg backend."""
    import matplotlib
    matplotlib.use("Agg")  # no display needed; must precede the pyplot import
    from . import plots
    return plots


def _save(fig, path: str) -> str:
    import matplotlib.pyplot as plt
    try:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    except OSError as exc:
        raise FrictionInputError(f"`--plot` could not be written: {exc}") from None
    finally:
        plt.close(fig)
    return path


def _cmd_trajectory(args) -> dict:
    import contact
    plots = _plots()
    ss = contact.steady_state(args.a, args.b)
    payload = {
        "a": float(ss.a), "b": float(ss.b), "swapped": bool(ss.swapped),
        "regime": str(ss.regime),
        "transitions": [float(t) for t in np.asarray(ss.transitions).ravel()],
        "transition_kinds": [str(k) for k in ss.transition_kinds],
        "energy": float(ss.energy),
        "success": bool(ss.success), "message": str(ss.message),
    }
    payload["file"] = _save(plots.plot_trajectory(ss), args.plot)
    return payload


def _diagram_grid(amax: float, n: int) -> np.ndarray:
    """``n`` values of ``a`` in ``(1, amax]``, clustered towards ``a = 1``."""
    s = np.arange(1, n + 1) / n
    return 1.0 + (amax - 1.0) * s * s


def _cmd_diagram(args) -> dict:
    import contact
    plots = _plots()
    amax = check_scalar("amax", args.amax, minimum=1.0, strict=True)
    if args.n < 2:
        raise FrictionInputError(f"`n` must be >= 2, got {args.n!r}")
    a_grid = _diagram_grid(amax, args.n)
    b_crit = np.array([contact.full_slip_boundary(a) for a in a_grid])
    payload = {"a": a_grid, "b_critical": b_crit}
    payload["file"] = _save(plots.plot_stick_slip_diagram(a_grid, b_crit), args.plot)
    return payload


def _cmd_surfaces(args) -> dict:
    plots = _plots()
    amax = check_scalar("amax", args.amax, minimum=0.0, strict=True)
    grid = plots.surface_grid(amax=amax, n=args.n, method=args.method)
    fig = plots.plot_surfaces(grid)
    payload = {"method": grid["method"], "amax": amax, "shape": list(grid["a"].shape)}
    payload["file"] = _save(fig, args.plot)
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


def _register_builtin(sub) -> None:
    p = sub.add_parser("df", help="describing function of an elliptical motion (eq. 15)",
                       description="Spring resistance fs and friction damping fc of the "
                       "dimensionless elliptical motion u = (A cos th, B sin th), A, B >= 0 "
                       "(Yang & Menq 1998, eq. 15).")
    p.add_argument("a", type=_real, metavar="A", help="major semi-axis k*u/(mu*n) [1]")
    p.add_argument("b", type=_real, metavar="B", help="minor semi-axis k*v/(mu*n) [1]")
    p.add_argument("--method", choices=("exact", "table"), default="exact",
                   help="exact steady state (default) or the interpolated table")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_df, format_text=_fmt_df)

    p = sub.add_parser("boundary", help="full-slip boundary b_crit(A) (Figure 5)",
                       description="Minor semi-axis above which the motion with major "
                       "semi-axis A > 1 slips all the time.")
    p.add_argument("a", type=_real, metavar="A", help="major semi-axis, > 1 [1]")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_boundary)

    p = sub.add_parser("trajectory", help="steady-state force path in the unit circle (Figs 3-4)")
    p.add_argument("a", type=_real, metavar="A", help="major semi-axis [1]")
    p.add_argument("b", type=_real, metavar="B", help="minor semi-axis [1]")
    p.add_argument("--plot", type=_png_path, required=True, metavar="FILE.png")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_trajectory)

    p = sub.add_parser("diagram", help="stick-slip diagram in the (a, b) plane (Figure 5)")
    p.add_argument("--plot", type=_png_path, required=True, metavar="FILE.png")
    p.add_argument("--amax", type=_real, default=4.0, help="largest a (default 4)")
    p.add_argument("--n", type=int, default=60, help="number of a values in (1, amax] (default 60)")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_diagram, format_text=_fmt_diagram)

    p = sub.add_parser("surfaces", help="the four describing functions over 0<=b<=a<=4 (Figure 6)")
    p.add_argument("--plot", type=_png_path, required=True, metavar="FILE.png")
    p.add_argument("--amax", type=_real, default=4.0, help="largest a (default 4)")
    p.add_argument("--n", type=int, default=None,
                   help="grid points per direction (default 81 with the table, 40 exact)")
    p.add_argument("--method", choices=("auto", "table", "exact"), default="auto",
                   help="auto (default): the table if available, else exact")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_surfaces)


def _load_extensions(sub) -> None:
    for name in EXTENSIONS:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            # skip only if the extension module itself (or its package) is absent;
            # an ImportError raised from inside it is a bug and propagates
            if exc.name is not None and (name == exc.name or name.startswith(exc.name + ".")):
                continue
            raise
        register: Callable | None = getattr(mod, "register", None)
        if register is not None:
            register(sub)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, built-in and extension subcommands."""
    parser = _Parser(prog=PROG, description="2D stick-slip friction contact (Yang & Menq 1998): "
                     "describing functions, stick-slip diagram and force trajectories.")
    try:
        from importlib.metadata import version
        ver = version("frictionfmu")
    except Exception:
        ver = "unknown"
    parser.add_argument("--version", action="version", version=f"%(prog)s {ver}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    _register_builtin(sub)
    _load_extensions(sub)
    return parser


def _error(message: str, want_json: bool, usage: str | None = None) -> int:
    if usage is not None:
        sys.stderr.write(usage if usage.endswith("\n") else usage + "\n")
    else:
        sys.stderr.write(f"{PROG}: error: {message}\n")
    if want_json:
        sys.stdout.write(json.dumps({"error": message}) + "\n")
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; return the exit code (the console script passes it to ``sys.exit``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    want_json = "--json" in argv
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        text = str(exc)
        return _error(text.rsplit(": error: ", 1)[-1], want_json, usage=text)
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    want_json = bool(getattr(args, "json", False))
    try:
        payload = args.handler(args)
    except FrictionInputError as exc:
        return _error(str(exc), want_json)
    if want_json:
        sys.stdout.write(_dumps(payload) + "\n")
    else:
        fmt = getattr(args, "format_text", None) or _format_text
        print(fmt(payload))
    if payload.get("success", True) is False:
        sys.stderr.write(f"{PROG}: warning: {payload.get('message', 'computation did not converge')}\n")
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
