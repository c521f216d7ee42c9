# ---- frictionfmu FMU bootstrap (inlined into each slave script by build_fmu.py) ----
# The FMU's code lives in a private package whose name is unique per FMU and
# build (``_PKG``), so that two FMUs loaded in one process never share a
# ``sys.modules`` entry.  The package is imported from a stable per-user copy
# (``$FRICTIONFMU_CACHE_DIR``, else ``$XDG_CACHE_HOME/frictionfmu``, else
# ``~/.cache/frictionfmu``), not from the extracted FMU: the extraction folder
# is new for every run, and Numba keys its on-disk cache by source path and
# modification time, so a cache written next to the extracted sources is
# never found again.  The copy is made once, atomically (copy to a temporary
# folder, then ``os.rename``; a process that loses the race uses the
# winner's copy), so concurrent processes are safe; Numba writes its own
# cache files atomically as well.  If no cache folder can be written, the
# package is imported from the extracted FMU (correct, only slower).
import importlib.util as _ilu
import os as _os
import shutil as _shutil
import sys as _sys
import tempfile as _tempfile

_HERE = _os.path.dirname(_os.path.abspath(__file__))


def _cache_root():
    root = _os.environ.get("FRICTIONFMU_CACHE_DIR")
    if not root:
        base = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
        root = _os.path.join(base, "frictionfmu")
    return root


def _read(path):
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError:
        return None


def _stable_copy(src):
    """Return the folder holding the stable copy of package ``_PKG`` (or None)."""
    manifest = _read(_os.path.join(src, "MANIFEST"))
    root = _cache_root()
    target = _os.path.join(root, _PKG)
    if manifest is not None and _read(_os.path.join(target, "MANIFEST")) == manifest:
        return target
    try:
        _os.makedirs(root, exist_ok=True)
        tmp = _tempfile.mkdtemp(prefix=f".{_PKG}.tmp-", dir=root)
    except OSError:
        return None
    try:
        _shutil.copytree(src, _os.path.join(tmp, _PKG),
                         ignore=_shutil.ignore_patterns("__pycache__"))
        try:
            _os.rename(_os.path.join(tmp, _PKG), target)
        except OSError:
            pass  # another process won the race, or a stale copy is in the way
        if _read(_os.path.join(target, "MANIFEST")) == manifest:
            return target
        # a stale or partial copy (should not happen: names are content hashes)
        stale = _os.path.join(tmp, "stale")
        try:
            _os.rename(target, stale)
            _os.rename(_os.path.join(tmp, _PKG), target)
        except OSError:
            pass
        return target if _read(_os.path.join(target, "MANIFEST")) == manifest else None
    except OSError:
        return None
    finally:
        _shutil.rmtree(tmp, ignore_errors=True)


def _load_private_package():
    mod = _sys.modules.get(_PKG)
    if mod is not None:
        return mod
    src = _os.path.join(_HERE, _PKG)
    where = _stable_copy(src) or src
    spec = _ilu.spec_from_file_location(_PKG, _os.path.join(where, "__init__.py"),
                                        submodule_search_locations=[where])
    mod = _ilu.module_from_spec(spec)
    _sys.modules[_PKG] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del _sys.modules[_PKG]
        raise
    mod.LOADED_FROM = where
    return mod
# ---- end of bootstrap ----
