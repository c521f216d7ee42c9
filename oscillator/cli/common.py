"""The oscillator subcommands' shared pieces, on top of :mod:`contact.cli_common`.

:func:`subcommand` is the one registration of a subcommand (its parser, ``--json``, the handler
and the text format of :func:`contact.cli_common.run_main`); :func:`parse_normal_load` (a number
or ``stuck``) and :func:`parse_stiffness` (``20`` or ``20,5,10``) are argparse types;
:func:`load_value` turns a parsed load into the value the library takes; :func:`add_dask_options`
and :func:`failure_rows` are the Dask options and the failed jobs' text of ``reproduce`` and
``sweep``.
"""

from __future__ import annotations

import argparse
from typing import Callable, Optional, Tuple, Union

from contact.cli_common import add_json_flag, parse_int

__all__ = ["subcommand", "add_dask_options", "failure_rows", "parse_normal_load", "parse_stiffness", "load_value",
           "DEFAULT_LOADS"]


def subcommand(name: str, *, help: str, handler: Callable, format_text: Optional[Callable] = None) -> Callable:
    """Decorator turning ``options(parser)`` (a subcommand's own options; its docstring is the
    subcommand's ``--help`` description, as in click) into its registrar ``register(subparsers)``.

    The registrar adds the parser ``name`` (``help`` in the command list), the options, the
    standard ``--json`` flag, ``handler(args) -> dict`` and, if given,
    ``format_text(payload) -> str`` (:mod:`contact.cli_common`'s handler protocol).  argparse
    folds the docstring's line breaks and indentation into single spaces.
    """
    def decorate(options: Callable[[argparse.ArgumentParser], None]) -> Callable:
        def register(subparsers) -> None:
            p = subparsers.add_parser(name, help=help, description=options.__doc__)
            options(p)
            add_json_flag(p)
            p.set_defaults(handler=handler)
            if format_text is not None:
                p.set_defaults(format_text=format_text)

        register.__doc__ = f"Add ``{name}`` to the ``frictionfmu`` CLI."
        register.__name__ = register.__qualname__ = f"register_{name.replace('-', '_')}"
        return register
    return decorate


def add_dask_options(p: argparse.ArgumentParser, scheduler_help: str) -> None:
    """``--scheduler ADDR`` and ``--workers`` of a subcommand that runs its jobs on Dask."""
    p.add_argument("--scheduler", default=None, metavar="ADDR", help=scheduler_help)
    p.add_argument("--workers", type=parse_int, default=None, help="LocalCluster workers (default: the cores)")


def failure_rows(failures, key: str) -> list:
    """The text rows of a run's failed jobs, ``  FAILED <failure[key]>: <failure["error"]>``."""
    return [f"  FAILED {f[key]}: {f['error']}" for f in failures]


#: The normal loads of Figure 8 (the default of ``frf --normal-load``).
DEFAULT_LOADS = ("0", "0.5", "1", "2", "5", "10", "15", "20", "stuck")


def parse_normal_load(text: str) -> Union[float, str]:
    """argparse type of a normal load [N]: a number, or ``stuck`` (also ``inf``, ``infinity``).

    The sign is not checked here: the library rejects a negative load with a message naming
    the parameter.
    """
    t = text.strip().lower()
    if t in ("stuck", "inf", "infinity"):
        return "stuck"
    try:
        return float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"invalid normal load: {text!r} (a number >= 0 or 'stuck')") from None


def parse_stiffness(text: str) -> Union[float, Tuple[float, float, float]]:
    """argparse type of a contact stiffness [N/m]: ``20`` (isotropic) or ``20,5,10``
    (``k_xx, k_xy, k_yy``)."""
    parts = text.split(",")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid stiffness: {text!r} (a number or k_xx,k_xy,k_yy)") from None
    if len(vals) == 1:
        return vals[0]
    if len(vals) == 3:
        return tuple(vals)
    raise argparse.ArgumentTypeError(f"invalid stiffness: {text!r} (a number or k_xx,k_xy,k_yy)")


def load_value(n) -> Union[float, str]:
    """A parsed normal load as the library takes it: ``"stuck"`` or a float."""
    return "stuck" if n == "stuck" else float(n)
