"""What ``python build_fmu.py`` and ``frictionfmu build-fmu`` write, and the user cache of builds.

:func:`build_all` writes the pythonfmu FMUs and the SSP file into a folder
(``dist/`` by default) and, with ``native=True``, the native build into its
``native/`` subfolder; :func:`add_arguments`/:func:`run` are the one command
line both entry points share.

:func:`cached_build` is where the co-simulation finds FMUs nobody built: it
builds them once into the user cache (:func:`cache_dir`), in a folder keyed by
the project version and the digest of every source that goes into the FMUs
(``fmus-<version>-<digest>``, native: ``native-<version>-<digest>-<platform>``).
The build runs in a private temporary folder inside the cache and is renamed
into place when complete (``os.replace`` of a directory, atomic on one file
system); a lock file serialises concurrent processes, so when several start at
once one builds and the others wait for its result.  A completed build is
marked by ``paths.json`` (relative paths), checked on every use.

The cache runs code (the FMUs' Python), so nobody else may write it: the cache
folder is created 0700 and, like every build folder in it, must be owned by
this user with no access for group or others before it is used
(``check_private_folder`` of :mod:`fmu_src._bootstrap`: ``PermissionError``
naming the folder, its owner and mode, and the fix).
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Optional

from contact.cli_common import try_lock
import fmu_src._bootstrap as bootstrap  # the same owner and mode rule as the FMUs' own cache copy
from fmu_src import builder, ssp

__all__ = ["CACHE_ENV", "DIST_ENV", "build_all", "build_cached", "cache_dir", "cached_build", "check_caches",
           "current_guids",
           "find_fmus", "host_platform",
           "add_arguments", "run", "main"]

#: Environment variable that moves the user cache of FMU builds.
CACHE_ENV = "FRICTIONFMU_FMU_CACHE"
#: How long a process waits for another one's build [s] before giving up.
LOCK_TIMEOUT = 1800.0


def host_platform() -> Optional[str]:
    """The FMI platform folder of this machine among the native build's, or ``None``."""
    system, machine = platform.system(), platform.machine().lower()
    if machine in ("x86_64", "amd64"):
        return {"Linux": "linux64", "Windows": "win64", "Darwin": "darwin64"}.get(system)
    if machine in ("aarch64", "arm64"):
        return {"Linux": "aarch64-linux", "Darwin": "aarch64-darwin"}.get(system)
    return None


def _native_build():
    from fmu_src.native import build  # lazy: needs numba/llvmlite only when native FMUs are built

    return build


def build_all(out_dir="dist", *, normal_load_input: bool = False, normal_load: float = 5.0,
              frequency: float = 1.3, preload: float = 1.0, native: bool = False, targets=None,
              progress: Optional[Callable] = None) -> dict:
    """Build the FMUs and the SSP files into ``out_dir``; return ``{name: path}``.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    normal_load_input : bool
        Also build ``FrictionContact2D_load_input.fmu`` (``normal_load`` an input).
    normal_load, frequency : float
        Normal load [N] and excitation frequency [Hz] bound in ``YangMenq2DOF.ssp`` (the 2D
        pair); the frequency also in ``YangMenq2DOF3D.ssp``; checked first
        (:func:`fmu_src.ssp.experiment`).
    preload : float
        The 3D contact's preload ``n0`` [N] bound in ``YangMenq2DOF3D.ssp`` (the 3D benchmark
        model, the example model ``table1_3d.json``: 1 N).
    native : bool
        Also build the native FMUs, ``YangMenq2DOF.ssp`` and ``YangMenq2DOF3D.ssp`` into
        ``out_dir/native`` (``native_*`` keys).
    targets : sequence of str, optional
        Platforms of the native build (default all).
    progress : callable, optional
        ``progress(done, total, label)`` before each stage (``label``: the file being built,
        ``done`` of ``total`` stages finished) and ``progress(total, total, "done")`` at the end,
        e.g. a :class:`contact.cli_common.Progress`; the library itself prints nothing.
    """
    ssp.experiment(frequency)                    # refuse before anything is built
    out = Path(out_dir)
    total = len(builder.pythonfmu_files(normal_load_input)) + 2
    if native:
        nb = _native_build()
        total += nb.native_stages(normal_load_input)
    done = [0]

    def stage(label: str) -> None:
        if progress is not None:
            progress(done[0], total, label)
        done[0] += 1

    paths = builder.build_pythonfmu(out, normal_load_input=normal_load_input, stage=stage)
    stage(f"{ssp.SYSTEM_NAME}.ssp")
    paths["ssp"] = ssp.build_ssp(out, paths["contact"], paths["oscillator"], normal_load=normal_load,
                                 frequency=frequency)
    stage(f"{ssp.SYSTEM3D_NAME}.ssp")
    paths["ssp3d"] = ssp.build_ssp3d(out, paths["contact3d"], paths["oscillator3d"], n0=preload,
                                     frequency=frequency)
    if native:
        kw = {} if targets is None else {"targets": tuple(targets)}
        paths.update({f"native_{k}": v for k, v in nb.build_native(
            out / "native", normal_load=normal_load, frequency=frequency, preload=preload,
            normal_load_input=normal_load_input, reference=paths, stage=stage, **kw).items()})
    if progress is not None:
        progress(total, total, "done")
    return paths


# ----------------------------------------------------------------- the user cache
def cache_dir() -> Path:
    """The user cache of FMU builds.

    ``$FRICTIONFMU_FMU_CACHE`` if set; else ``%LOCALAPPDATA%\\frictionfmu\\Cache`` (Windows),
    ``~/Library/Caches/frictionfmu`` (macOS), ``$XDG_CACHE_HOME/frictionfmu`` or
    ``~/.cache/frictionfmu``.  Created 0700 on first use, and refused unless private
    (module docstring).
    """
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    if sys.platform == "win32" and os.environ.get("LOCALAPPDATA"):
        return Path(os.environ["LOCALAPPDATA"]) / "frictionfmu" / "Cache"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "frictionfmu"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "frictionfmu"


def check_caches() -> None:
    """Refuse, before any long work, a user cache that exists but another user could write.

    The FMU build cache (:func:`cache_dir`) and the pythonfmu FMUs' package copies
    (``fmu_src._bootstrap.cache_root``) must be folders owned by this user with mode 0700
    where they exist (missing ones are created so when first used).

    Raises
    ------
    PermissionError
        Naming the folder, its owner and mode, and the fix.
    """
    for root, what in ((cache_dir(), "FMU cache folder"), (Path(bootstrap.cache_root()), "FMU package cache")):
        if root.exists():
            bootstrap.check_private_folder(str(root), what)


def _read_marker(folder: Path) -> Optional[dict]:
    """``paths.json`` of a completed build as absolute paths, or ``None`` (missing, broken, or
    pointing at a file that is not there)."""
    try:
        rel = json.loads((folder / "paths.json").read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if not isinstance(rel, dict):
        return None
    paths = {}
    for key, name in rel.items():
        if not (isinstance(key, str) and isinstance(name, str)) or Path(name).is_absolute() or ".." in Path(name).parts:
            return None
        p = folder / name
        if not p.exists():
            return None
        paths[key] = p
    return paths


class _Lock:
    """An exclusive lock on ``path`` (:func:`contact.cli_common.try_lock`), polled up to ``timeout`` [s].

    Released by the OS if the holder dies, so a killed build never blocks the next one.
    """

    def __init__(self, path: Path, timeout: float = LOCK_TIMEOUT) -> None:
        self.path, self.timeout, self.fh = path, timeout, None

    def _try(self) -> bool:
        return try_lock(self.fh.fileno())

    def __enter__(self) -> "_Lock":
        self.fh = open(self.path, "a+")
        deadline = time.monotonic() + self.timeout
        while not self._try():
            if time.monotonic() > deadline:
                self.fh.close()
                raise RuntimeError(f"another process has held the FMU build lock {self.path} for "
                                   f"{self.timeout:g} s; remove the cache folder's partial build and retry")
            time.sleep(0.2)
        return self

    def __exit__(self, *exc) -> None:
        self.fh.close()                       # closing releases the lock


def _build_once(root: Path, key: str, build) -> dict:
    """``build(tmp_folder) -> {name: path}`` once into ``root/key`` (module docstring)."""
    final = root / key
    bootstrap.make_private_folder(root)
    if os.path.lexists(final):
        bootstrap.check_private_folder(final, "FMU build folder")
    found = _read_marker(final)
    if found is not None:
        return found
    with _Lock(root / f".{key}.lock"):
        if os.path.lexists(final):
            bootstrap.check_private_folder(final, "FMU build folder")
        found = _read_marker(final)            # built by another process while we waited
        if found is not None:
            return found
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}.tmp-", dir=root))
        try:
            paths = build(tmp)
            rel = {k: Path(v).resolve().relative_to(tmp.resolve()).as_posix() for k, v in paths.items()}
            (tmp / "paths.json").write_text(json.dumps(rel, indent=1, sort_keys=True), encoding="utf-8")
            if final.exists():                 # an incomplete or broken build of the same key
                shutil.rmtree(final)
            os.replace(tmp, final)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    found = _read_marker(final)
    if found is None:  # pragma: no cover - the folder vanished under us
        raise RuntimeError(f"the FMU build in {final} is incomplete")
    return found


def cached_build(*, native: bool = False, cache=None) -> dict:
    """The FMUs of this version and these sources, built once into the user cache.

    Parameters
    ----------
    native : bool
        The native build for this machine's platform (``contact``, ``oscillator``,
        ``contact_load_input``, ``ssp``) instead of the pythonfmu build (same keys).
    cache : path, optional
        Cache folder (default :func:`cache_dir`).

    Returns
    -------
    dict
        ``{name: Path}``; the FMUs of one build sit in one folder, named as in ``dist/``.
    """
    root = Path(cache) if cache is not None else cache_dir()
    version = builder.project_version()
    key = f"fmus-{version}-{builder.source_digest()}"
    python = _build_once(root, key, lambda tmp: build_all(tmp, normal_load_input=True))
    if not native:
        return python
    target = host_platform()
    if target is None:
        raise RuntimeError(f"no native build for this platform ({platform.system()} {platform.machine()})")
    nb = _native_build()
    nkey = f"native-{version}-{nb.source_digest()}-{target}"
    return _build_once(root, nkey, lambda tmp: nb.build_native(
        tmp, targets=(target,), normal_load_input=True, reference=python))


#: Environment variable naming a folder of built FMUs (``dist/`` layout) that wins over ``./dist``.
DIST_ENV = "FRICTIONFMU_DIST"


def _guid_of(fmu: Path) -> Optional[str]:
    import zipfile
    from xml.etree import ElementTree as ET

    try:
        with zipfile.ZipFile(fmu) as zf:
            return ET.fromstring(zf.read("modelDescription.xml")).get("guid")
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, ET.ParseError):
        return None


def _pair_models(three_d: bool) -> tuple:
    return ((builder.CONTACT3D_MODEL, builder.OSCILLATOR3D_MODEL) if three_d
            else (builder.CONTACT_MODEL, builder.OSCILLATOR_MODEL))


def current_guids(native: bool = False, three_d: bool = False) -> dict:
    """``{model: GUID}`` that a build of the current sources gives (nothing is built)."""
    models = _pair_models(three_d)
    if native:
        nb = _native_build()
        digest = nb.source_digest()
        return {m: nb.native_guid(m, "default", digest) for m in models}
    return {m: builder.fmu_guid(m) for m in models}


def find_fmus(directory=None, *, native: bool = False, build: bool = True, three_d: bool = False) -> tuple:
    """``(contact, oscillator, source)``: the FMU pair to run and where it came from.

    In this order: ``directory`` if given, else ``$FRICTIONFMU_DIST`` if set (each as is, also when
    it holds no FMUs: the caller reports them missing); else ``./dist`` if it holds a pair built from
    the current sources (its GUIDs are checked, so a stale ``dist/`` is passed over); else the user
    cache (:func:`cached_build`, built now if missing, unless ``build`` is false; a cache or build
    folder another user owns or could write raises ``PermissionError``).  ``native``: the
    ``native/`` subfolder of each, or the cache's native build for this platform.  ``three_d``:
    the 3D pair (``FrictionContact3D.fmu``, ``ModalOscillator3D.fmu``; with ``native``, the native ones).
    """
    models = _pair_models(three_d)
    names = (f"{models[0]}.fmu", f"{models[1]}.fmu")
    sub = "native" if native else ""
    for given, what in ((directory, "given folder"), (os.environ.get(DIST_ENV) or None, f"${DIST_ENV}")):
        if given is not None:
            d = Path(given) / sub
            return d / names[0], d / names[1], f"{what} {d}"
    d = Path.cwd() / "dist" / sub
    pair = (d / names[0], d / names[1])
    if all(p.is_file() for p in pair):
        try:
            want = current_guids(native, three_d)
        except Exception:  # pragma: no cover - e.g. numba missing for the native digest
            want = {}
        if [_guid_of(p) for p in pair] == [want.get(models[0]), want.get(models[1])]:
            return pair[0], pair[1], f"{d}"
    if not build:
        return pair[0], pair[1], f"{d}"
    paths = cached_build(native=native)
    keys = ("contact3d", "oscillator3d") if three_d else ("contact", "oscillator")
    return paths[keys[0]], paths[keys[1]], f"user cache {paths[keys[0]].parent}"


def build_cached(base_dir) -> dict:
    """The pythonfmu build of :func:`cached_build` with ``base_dir`` as the cache (tests: one build
    per session, shared by concurrent test processes)."""
    return cached_build(cache=base_dir)


# ----------------------------------------------------------------- command line
def add_arguments(p, *, default_out: str = "dist") -> None:
    """The options of ``build_fmu.py`` and ``frictionfmu build-fmu``."""
    p.add_argument("--out", default=default_out, help=f"output folder (default: {default_out})")
    p.add_argument("--normal-load-input", action="store_true",
                   help="also build FrictionContact2D_load_input.fmu (normal_load as an input)")
    p.add_argument("--normal-load", type=float, default=5.0, help="normal load bound in the SSP file [N] (default 5)")
    p.add_argument("--frequency", type=float, default=1.3,
                   help="excitation frequency bound in both SSP files [Hz] (default 1.3; the SSP's step "
                        "1/(400 frequency) and stop time 120/frequency must lie in [1e-300, 1e300] s)")
    p.add_argument("--preload", type=float, default=1.0,
                   help="the 3D contact's preload n0 bound in YangMenq2DOF3D.ssp [N] (default 1: the 3D "
                        "benchmark model, the example table1_3d.json)")
    p.add_argument("--native", action="store_true",
                   help="also build the native FMUs and both SSP files (no Python at run time) into "
                        "OUT/native (needs the ziglang package; docs/native.md)")


def run(args, progress: Optional[Callable] = None) -> dict:
    """Build what ``args`` (parsed by :func:`add_arguments`) asks for; ``{name: path}``
    (``progress``: as :func:`build_all`)."""
    return build_all(args.out, normal_load_input=args.normal_load_input, normal_load=args.normal_load,
                     frequency=args.frequency, preload=args.preload, native=args.native, progress=progress)


def main(argv=None, *, default_out: str = "dist") -> int:
    """``python build_fmu.py``: build, print ``name: path`` per file."""
    import argparse

    p = argparse.ArgumentParser(description="Build the FMI 2.0 co-simulation FMUs and the SSP file of "
                                            "frictionfmu (docs/fmu.md, docs/native.md).")
    add_arguments(p, default_out=default_out)
    from contact.cli_common import Progress  # lazy: the command line only

    bar = Progress("build_fmu.py")
    try:
        paths = run(p.parse_args(argv), progress=bar)
    finally:
        bar.close()
    for key, path in paths.items():
        print(f"{key:>20}: {path}")
    return 0
