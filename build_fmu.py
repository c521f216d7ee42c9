#!/usr/bin/env python3
"""Build the FMI 2.0 co-simulation FMUs and the SSP file of frictionfmu.

Usage::

    python build_fmu.py [--out dist] [--normal-load-input] [--normal-load N] [--frequency F] [--native]

writes ``dist/FrictionContact2D.fmu`` (with ``--normal-load-input`` also
``FrictionContact2D_load_input.fmu``), ``dist/ModalOscillator2DOF.fmu``,
``dist/YangMenq2DOF.ssp`` and, with ``--native``, the native build in
``dist/native/``.  A thin entry point: the code is :mod:`fmu_src.dist`
(the same as ``frictionfmu build-fmu``, which an installed package has),
:mod:`fmu_src.builder`, :mod:`fmu_src.ssp` and :mod:`fmu_src.native.build`.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))

from fmu_src.builder import build_fmu, fmu_guid, library_modules, source_digest  # noqa: E402,F401
from fmu_src.dist import build_all, build_cached, main  # noqa: E402,F401
from fmu_src.ssp import build_ssp  # noqa: E402,F401

if __name__ == "__main__":
    sys.exit(main(default_out=str(ROOT / "dist")))
