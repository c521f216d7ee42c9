"""The FMUs of the report's co-simulation points: which pair, which build, where from.

:func:`stage_fmus` decides (``frictionfmu reproduce``'s "FMUs" stage):

* ``fmu_dir`` given: its ``native/`` pair if it holds one (``python build_fmu.py
  --native`` writes ``dist/native/``), else its own pair;
* else, in a source checkout: the pythonfmu pair built by ``build_fmu.py``
  into ``out/fmu/`` as before, and the native pair built by
  ``fmu_src/native/build.py`` into ``out/fmu/native/`` for this machine's
  platform only (about 15 s);
* else the pair of :func:`oscillator.cosim.default_fmu_paths`, native if
  ``dist/native/`` holds one.

The native pair is used whenever it is there; the pythonfmu pair is the
fallback where the native toolchain (the ``ziglang`` package) is missing or
the native build fails, and :attr:`FMUSet.source` says why.  ``fmus`` forces
one build.  :attr:`FMUSet.build` is read from the FMUs' model descriptions
(:func:`oscillator.cosim.fmus.fmu_build_of`), so the report states the build
that ran.
"""

from __future__ import annotations

import importlib.util
import platform
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

from contact import FrictionInputError

from ..cosim.fmus import CONTACT_FMU, OSCILLATOR_FMU, default_fmu_paths, fmu_build_of

__all__ = ["FMUSet", "REPORT_FMUS", "find_build_script", "host_platform", "stage_fmus"]

#: The ``fmus`` choices of :func:`stage_fmus` (``"auto"``: native where it can be had).
REPORT_FMUS = ("auto", "native", "pythonfmu")


@dataclass(frozen=True)
class FMUSet:
    """The two FMUs of the co-simulation jobs and where they came from.

    Attributes
    ----------
    contact, oscillator : str
        Paths of ``FrictionContact2D.fmu`` and ``ModalOscillator2DOF.fmu``.
    source : str
        Where they came from (and why not native, for a pythonfmu pair).
    build : str
        ``"native"`` or ``"pythonfmu"``.
    """

    contact: str
    oscillator: str
    source: str
    build: str = "pythonfmu"


def find_build_script() -> Optional[Path]:
    """``build_fmu.py`` of the source checkout this package runs from (or of the current directory)."""
    for root in (Path(__file__).resolve().parents[2], Path.cwd()):
        p = root / "build_fmu.py"
        if p.is_file() and (p.parent / "fmu_src").is_dir():
            return p
    return None


def host_platform() -> Optional[str]:
    """The FMI platform folder of this machine among the native build's, or ``None``."""
    system, machine = platform.system(), platform.machine().lower()
    if machine in ("x86_64", "amd64"):
        return {"Linux": "linux64", "Windows": "win64", "Darwin": "darwin64"}.get(system)
    if machine in ("aarch64", "arm64"):
        return {"Linux": "aarch64-linux", "Darwin": "aarch64-darwin"}.get(system)
    return None


def _has_pair(d: Path) -> bool:
    return (d / CONTACT_FMU).is_file() and (d / OSCILLATOR_FMU).is_file()


def _fmu_set(d: Path, source: str) -> FMUSet:
    c, o = d / CONTACT_FMU, d / OSCILLATOR_FMU
    build = fmu_build_of(c, o) if c.is_file() and o.is_file() else "pythonfmu"
    return FMUSet(str(c), str(o), source, build)


def _build_native(script: Path, dest: Path) -> Optional[str]:
    """Build the native pair for this platform into ``dest``; ``None``, or why it was not built."""
    native = script.parent / "fmu_src" / "native" / "build.py"
    target = host_platform()
    if not native.is_file():
        return "this checkout has no fmu_src/native/build.py"
    if target is None:
        return f"no native build for this platform ({platform.system()} {platform.machine()})"
    if importlib.util.find_spec("ziglang") is None:
        return "the native toolchain (the ziglang package) is not installed"
    r = subprocess.run([sys.executable, str(native), "--out", str(dest), "--targets", target],
                       capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        return f"the native build failed ({r.returncode}): {r.stderr.strip()[-300:]}"
    return None


def _from_checkout(script: Path, out: Path, fmus: str, progress) -> FMUSet:
    dest = out / "fmu"
    r = subprocess.run([sys.executable, str(script), "--out", str(dest)], capture_output=True,
                       text=True, timeout=600)
    if r.returncode != 0:
        raise RuntimeError(f"build_fmu.py failed ({r.returncode}): {r.stderr.strip()[-400:]}")
    progress(1, 2)
    python = f"built from this checkout by {script.name} into fmu/"
    if fmus == "pythonfmu":
        return _fmu_set(dest, python)
    why = _build_native(script, dest / "native")
    if why is None:
        return _fmu_set(dest / "native", f"built from this checkout by fmu_src/native/build.py "
                                         f"into fmu/native/ ({host_platform()})")
    found = default_fmu_paths(native=True)[0].parent
    if _has_pair(found):
        return _fmu_set(found, f"{found} (not rebuilt: {why})")
    if fmus == "native":
        raise FrictionInputError(f"`fmus` 'native': no native FMUs ({why})")
    return _fmu_set(dest, f"{python} (pythonfmu: {why})")


def stage_fmus(out: Path, fmu_dir=None, progress: Optional[Callable[[int, int], None]] = None,
               fmus: str = "auto") -> FMUSet:
    """The FMUs of the report in ``out`` (module docstring).

    Parameters
    ----------
    out : Path
        Report directory (FMUs built from the checkout go to ``out/fmu/``).
    fmu_dir : path, optional
        Directory holding the FMUs (its ``native/`` pair is preferred).
    progress : callable, optional
        ``progress(done, total)``.
    fmus : {"auto", "native", "pythonfmu"}
        ``"auto"``: native when it is built or can be built, else pythonfmu;
        ``"native"``: the native pair or an error; ``"pythonfmu"``: never native.
    """
    if fmus not in REPORT_FMUS:
        raise FrictionInputError(f"`fmus` must be one of {', '.join(map(repr, REPORT_FMUS))}, got {fmus!r}")
    progress = progress or (lambda i, n: None)
    progress(0, 2)
    script = find_build_script()
    if fmu_dir is not None:
        d = Path(fmu_dir)
        if fmus != "pythonfmu" and _has_pair(d / "native"):
            res = _fmu_set(d / "native", f"given directory {d} (its native/ folder)")
        else:
            res = _fmu_set(d, f"given directory {d}")
    elif script is not None:
        res = _from_checkout(script, out, fmus, progress)
    else:
        dc, _ = default_fmu_paths(native=fmus != "pythonfmu")
        if fmus != "pythonfmu" and _has_pair(dc.parent):
            res = _fmu_set(dc.parent, "default_fmu_paths(native=True)")
        else:
            dc, _ = default_fmu_paths()
            res = _fmu_set(dc.parent, "default_fmu_paths()")
    if fmus == "native" and res.build != "native":
        raise FrictionInputError(f"`fmus` 'native': the FMUs of {res.source} are not native")
    progress(2, 2)
    return res
