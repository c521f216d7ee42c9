"""The ``frictionfmu`` parser and entry point (re-exported by :mod:`oscillator.cli`)."""

from __future__ import annotations

import argparse
from typing import Optional, Sequence

from contact import cli as contact_cli

from . import build, cosim, examples, frf, nlmode, reproduce, sweep

__all__ = ["main", "build_parser", "REGISTRARS"]

#: ``register(subparsers)`` of the oscillator's subcommands, in the order of ``--help``.
REGISTRARS = (frf.register, cosim.register, reproduce.register, sweep.register, build.register,
              examples.register, nlmode.register)


def build_parser() -> argparse.ArgumentParser:
    """The full ``frictionfmu`` parser (contact's subcommands first)."""
    return contact_cli.build_parser(REGISTRARS)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run ``frictionfmu``; return the exit code (the console script passes it to ``sys.exit``).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default ``sys.argv[1:]``).
    """
    return contact_cli.main(argv, registrars=REGISTRARS)
