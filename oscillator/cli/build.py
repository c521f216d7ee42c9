"""``frictionfmu build-fmu``: build the FMUs and the SSP file from the installed package.

Added to the console script by :func:`register` (see :mod:`oscillator.cli`).  The same code as
``python build_fmu.py`` in a checkout (:mod:`fmu_src.dist`): the wheel carries ``fmu_src`` with
its C sources, so a pip-installed package builds the same FMUs.
"""

from __future__ import annotations

import time

from contact.validation import check_scalar
from contact.cli_common import Progress, parse_real

from .common import subcommand

__all__ = ["register"]


def _cmd_build(args) -> dict:
    from fmu_src import dist, ssp  # lazy: the build code (and numba for --native) only for this command

    check_scalar("normal_load", args.normal_load)                 # the SSP's bindings
    check_scalar("preload", args.preload)
    ssp.experiment(args.frequency)
    t0 = time.perf_counter()
    bar = Progress.for_args(args, "build-fmu", label_width=44)   # on stderr: the file being built, done/total

    def progress(done: int, total: int, label: str) -> None:
        bar(done, total, f"build-fmu: {label}")

    try:
        paths = dist.run(args, progress=progress)
    finally:
        bar.close()
    return {"out": str(args.out), "files": {k: str(v) for k, v in paths.items()},
            "native": bool(args.native), "normal_load": args.normal_load, "frequency": args.frequency,
            "preload": args.preload,
            "elapsed_s": time.perf_counter() - t0, "success": True, "message": f"{len(paths)} files written"}


def _fmt(p: dict) -> str:
    return "\n".join([f"{k:>20}: {v}" for k, v in p["files"].items()]
                     + [f"{p['message']} in {p['elapsed_s']:.1f} s"])


@subcommand("build-fmu", handler=_cmd_build, format_text=_fmt,
            help="build the FMUs and the SSP file (pythonfmu; --native: no Python at run time)")
def register(p) -> None:
    """Build FrictionContact2D.fmu, ModalOscillator2DOF.fmu, FrictionContact3D.fmu,
    ModalOscillator3D.fmu, YangMenq2DOF.ssp and YangMenq2DOF3D.ssp into OUT (and, with --native, the
    native FrictionContact2D.fmu, ModalOscillator2DOF.fmu, FrictionContact3D.fmu,
    ModalOscillator3D.fmu, YangMenq2DOF.ssp and YangMenq2DOF3D.ssp into OUT/native). YangMenq2DOF.ssp binds the paper's Table 1 with the given normal load and
    frequency, YangMenq2DOF3D.ssp the 3D benchmark model (the example model table1_3d.json of
    `frictionfmu examples`) with the given preload and frequency; the FMUs inside carry the same
    values as start values. Progress (the file being built, done/total, elapsed) is shown on stderr."""
    from fmu_src import dist  # lazy: keeps `frictionfmu --help` from importing the build code

    dist.add_arguments(p, default_out="dist")
    for action in p._actions:                    # numbers as the other subcommands parse them
        if action.dest in ("normal_load", "frequency", "preload"):
            action.type = parse_real
