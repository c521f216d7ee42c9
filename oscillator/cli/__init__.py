"""The ``frictionfmu`` console script: contact's subcommands and the oscillator's.

:func:`main` is the console script (``[project.scripts] frictionfmu = "oscillator.cli:main"``; also
``python -m oscillator.cli``).  The parser is built by :func:`contact.cli.build_parser` from
:data:`REGISTRARS`, after contact's own ``df, boundary, trajectory, diagram, surfaces``:

``frf, timeint, optimum`` (:mod:`.frf`)
    Harmonic balance (single-term or multi-harmonic), time integration, the optimal normal load.
``cosim`` (:mod:`.cosim`)
    Co-simulation of the two FMUs at one frequency.
``reproduce`` (:mod:`.reproduce`)
    The report of the whole paper.
``sweep`` (:mod:`.sweep`)
    The validation engine on a grid of points.
``nlmode`` (:mod:`.nlmode`)
    The nonlinear mode (backbone) of one mode by EPMC.

Output and exit codes are those of :func:`contact.cli_common.run_main`; argument types of the
oscillator's options are in :mod:`.common`.
"""

from .console import REGISTRARS, build_parser, main

__all__ = ["main", "build_parser", "REGISTRARS"]
