"""The FMUs of the report's co-simulation points: which pair, which build, where from.

:func:`stage_fmus` decides (``frictionfmu reproduce``'s "FMUs" stage):

* ``fmu_dir`` given: its ``native/`` pair if it holds one (``frictionfmu build-fmu
  --native`` writes ``dist/native/``), else its own pair;
* else the pairs of :func:`oscillator.cosim.default_fmu_paths`: ``$FRICTIONFMU_DIST``,
  ``./dist`` if built from the current sources, else the user cache, where they are built
  once (the native pair for this machine's platform only, about 15 s the first time); both
  are copied into ``out/fmu/`` (native: ``out/fmu/native/``), so the report holds the FMUs
  it ran.

The native pair is used whenever it is there; the pythonfmu pair is the
fallback where the native toolchain (the ``ziglang`` package) is missing or
the native build fails, and :attr:`FMUSet.source` says why.  ``fmus`` forces
one build.  :attr:`FMUSet.build` is read from the FMUs' model descriptions
(:func:`oscillator.cosim.fmus.fmu_build_of`), so the report states the build
that ran.  The 3D pair of the section "Variable normal load and separation"
(:attr:`FMUSet.contact3d`, :attr:`FMUSet.oscillator3d`) is taken from beside the 2D pair: the
native 3D pair with the native 2D pair (each 3D FMU missing from a ``native/`` folder, as in
one built before the native ModalOscillator3D existed, from the pythonfmu folder above it).  This works the same from a source checkout and from an installed
package (the wheel carries ``fmu_src``).
"""

from __future__ import annotations

import importlib.util
import os
import platform
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

from contact import FrictionInputError
from fmu_src.dist import find_fmus, host_platform

from ..cosim.fmus import CONTACT_FMU, OSCILLATOR_FMU, fmu_build_of

__all__ = ["FMUSet", "REPORT_FMUS", "check_fmu_dir", "host_platform", "stage_fmus"]

#: The ``fmus`` choices of :func:`stage_fmus` (``"auto"``: native where it can be had).
REPORT_FMUS = ("auto", "native", "pythonfmu")
#: The 3D pair (copied along with the 2D pair where it is beside it).
PAIR3D = ("FrictionContact3D.fmu", "ModalOscillator3D.fmu")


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
    contact3d, oscillator3d : str
        ``FrictionContact3D.fmu`` and ``ModalOscillator3D.fmu`` (of ``build`` where they exist, else
        pythonfmu), ``""`` where missing.
    """

    contact: str
    oscillator: str
    source: str
    build: str = "pythonfmu"
    contact3d: str = ""
    oscillator3d: str = ""


def _has_pair(d: Path) -> bool:
    return (d / CONTACT_FMU).is_file() and (d / OSCILLATOR_FMU).is_file()


def _fmu_set(d: Path, source: str) -> FMUSet:
    c, o = d / CONTACT_FMU, d / OSCILLATOR_FMU
    build = fmu_build_of(c, o) if c.is_file() and o.is_file() else "pythonfmu"
    return FMUSet(str(c), str(o), source, build, *(_beside(d, n) for n in PAIR3D))


def _beside(d: Path, name: str) -> str:
    """``d/name``, else for a ``native/`` folder ``d/../name`` (the pythonfmu one); ``""`` if neither."""
    for p in (d / name,) + ((d.parent / name,) if d.name == "native" else ()):
        if p.is_file():
            return str(p)
    return ""


def _copy_pair(src_contact: Path, dest: Path) -> Path:
    """Copy the pair beside ``src_contact`` into ``dest`` (atomically per file); ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in (CONTACT_FMU, OSCILLATOR_FMU) + tuple(n for n in PAIR3D if (src_contact.parent / n).is_file()):
        tmp = dest / f".{name}.tmp{os.getpid()}"
        shutil.copyfile(src_contact.parent / name, tmp)
        os.replace(tmp, dest / name)
    return dest


def _native_pair() -> tuple:
    """``(contact path, where from)`` of the native pair for this platform, or ``(None, why not)``."""
    if host_platform() is None:
        return None, f"no native build for this platform ({platform.system()} {platform.machine()})"
    if importlib.util.find_spec("ziglang") is None:
        return None, "the native toolchain (the ziglang package) is not installed"
    try:
        dc, _, source = find_fmus(native=True)
    except (RuntimeError, OSError) as exc:       # the native build failed
        return None, f"the native build failed: {str(exc).strip().splitlines()[-1][:300]}"
    if not _has_pair(Path(dc).parent):
        return None, f"no native FMUs in {source}"
    return Path(dc), source


def _default_pairs(out: Path, fmus: str, progress) -> FMUSet:
    try:
        dc, _, source = find_fmus()
    except (RuntimeError, OSError) as exc:
        raise FrictionInputError(f"no FMUs, and building them failed: {exc}") from exc
    dc = Path(dc)
    if not _has_pair(dc.parent):
        raise FrictionInputError(f"no FMUs in {source} (build them with `frictionfmu build-fmu`)")
    dest = _copy_pair(dc, out / "fmu")
    progress(1, 2)
    python = f"{source}, copied into fmu/"
    if fmus == "pythonfmu":
        return _fmu_set(dest, python)
    nc, why = _native_pair()
    if nc is not None:
        return _fmu_set(_copy_pair(nc, out / "fmu" / "native"),
                        f"native build for {host_platform()}: {why}, copied into fmu/native/")
    if fmus == "native":
        raise FrictionInputError(f"`fmus` 'native': no native FMUs ({why})")
    return _fmu_set(dest, f"{python} (pythonfmu: {why})")


def _pair_folder(d: Path, fmus: str) -> Path:
    """The folder of the 2D pair :func:`stage_fmus` takes from ``fmu_dir = d``."""
    return d / "native" if fmus != "pythonfmu" and _has_pair(d / "native") else d


def check_fmu_dir(fmu_dir, fmus: str = "auto", pair3d: bool = True) -> Path:
    """``fmu_dir`` as a :class:`~pathlib.Path` once it is known to hold the report's FMUs.

    The folder must exist and hold ``FrictionContact2D.fmu`` and ``ModalOscillator2DOF.fmu`` (in
    its ``native/`` folder or in itself; ``fmus="pythonfmu"``: in itself) and, with ``pair3d``, the
    3D pair ``FrictionContact3D.fmu``, ``ModalOscillator3D.fmu`` beside them (or, for a ``native/``
    pair, in the folder above; the report's section "Variable normal load and separation"
    co-simulates them), each an FMU whose model description can be read; with ``fmus="native"``
    the 2D pair must be native.  Checked before any
    work, so that a wrong folder is bad input (``frictionfmu reproduce`` exits 2), not 100
    failed co-simulation jobs after a minute of computing.

    Raises
    ------
    contact.FrictionInputError
        Naming ``fmu_dir``: missing, not a folder, an FMU missing or unreadable.
    """
    try:
        d = Path(fmu_dir)
    except TypeError:
        raise FrictionInputError(f"`fmu_dir` must be a folder path, got {fmu_dir!r}") from None
    if not d.exists():
        raise FrictionInputError(f"`fmu_dir` must be an existing folder, got {str(d)!r} (no such folder)")
    if not d.is_dir():
        raise FrictionInputError(f"`fmu_dir` must be a folder, got the file {str(d)!r}")
    pair = _pair_folder(d, fmus)
    needed = [pair / CONTACT_FMU, pair / OSCILLATOR_FMU]
    if pair3d:
        needed += [Path(_beside(pair, n)) if _beside(pair, n) else pair / n for n in PAIR3D]
    missing = [p.name for p in needed if not p.is_file()]
    if missing:
        names = ", ".join([CONTACT_FMU, OSCILLATOR_FMU] + (list(PAIR3D) if pair3d else []))
        raise FrictionInputError(
            f"`fmu_dir` must hold the FMUs of the report ({names}; `frictionfmu build-fmu --out DIR` "
            f"writes them), got {str(d)!r} without {', '.join(missing)}")
    from fmpy import read_model_description  # lazy: fmpy only when FMUs are given

    mds = []
    for p in needed:
        try:
            mds.append(read_model_description(str(p)))
        except Exception as exc:  # fmpy raises several types for a damaged archive
            raise FrictionInputError(f"`fmu_dir`: {str(p)!r} is not a readable FMU: "
                                     f"{type(exc).__name__}: {exc}") from None
    if fmus == "native" and fmu_build_of(*mds[:2]) != "native":
        raise FrictionInputError(f"`fmus` 'native': the FMUs of `fmu_dir` {str(d)!r} are not native "
                                 "(`frictionfmu build-fmu --native` writes them into its native/ folder)")
    return d


def stage_fmus(out: Path, fmu_dir=None, progress: Optional[Callable[[int, int], None]] = None,
               fmus: str = "auto") -> FMUSet:
    """The FMUs of the report in ``out`` (module docstring).

    Parameters
    ----------
    out : Path
        Report directory (the FMUs found or built are copied into ``out/fmu/``).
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
    if fmu_dir is not None:
        d = check_fmu_dir(fmu_dir, fmus, pair3d=False)   # the 3D pair is optional here
        if _pair_folder(d, fmus) != d:
            res = _fmu_set(d / "native", f"given directory {d} (its native/ folder)")
        else:
            res = _fmu_set(d, f"given directory {d}")
    else:
        res = _default_pairs(Path(out), fmus, progress)
    if fmus == "native" and res.build != "native":
        raise FrictionInputError(f"`fmus` 'native': the FMUs of {res.source} are not native")
    progress(2, 2)
    return res
