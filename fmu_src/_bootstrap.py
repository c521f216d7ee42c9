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
#
# The copy runs as whoever instantiates the FMU, so nobody else may write it:
# the cache folder and the copy are created 0700 and, before use, must be
# owned by this user with no access for group or others
# (:func:`check_private_folder`; refused with a message otherwise), and every
# file the package's ``MANIFEST`` lists must have the SHA-256 it lists, with no
# other ``.py`` file in the package (a copy that fails is replaced by a fresh
# one) before anything is imported.
import hashlib as _hashlib
import importlib.util as _ilu
import os as _os
import shutil as _shutil
import stat as _stat
import sys as _sys
import tempfile as _tempfile

_HERE = _os.path.dirname(_os.path.abspath(__file__))


def cache_root():
    """The folder of the FMUs' package copies: ``$FRICTIONFMU_CACHE_DIR``, else the user cache."""
    root = _os.environ.get("FRICTIONFMU_CACHE_DIR")
    if not root:
        base = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
        root = _os.path.join(base, "frictionfmu")
    return root


def check_private_folder(path, what="FMU cache folder"):
    """Raise ``PermissionError`` unless ``path`` is a folder owned by this user with mode 0700
    (no access for group or others); nothing to check where there are no POSIX owners (Windows)."""
    getuid = getattr(_os, "getuid", None)
    if getuid is None:  # pragma: no cover - Windows: the per-user profile's ACLs
        return
    st = _os.stat(path)
    uid, mode = getuid(), _stat.S_IMODE(st.st_mode)
    if _stat.S_ISDIR(st.st_mode) and st.st_uid == uid and not mode & 0o077:
        return
    kind = "folder" if _stat.S_ISDIR(st.st_mode) else "non-folder"
    raise PermissionError(
        f"refusing the {what} {path}: a {kind} owned by uid {st.st_uid} with mode {mode:04o}, but it must "
        f"be a folder owned by you (uid {uid}) with mode 0700 (no access for group or others), or another "
        f"user could plant code that runs as you; fix: remove it (it is rebuilt), or, if it is yours and "
        f"nobody else could have written it, `chmod 700 {path}`")


def make_private_folder(path, what="FMU cache folder"):
    """Create ``path`` and its missing parents with mode 0700, then :func:`check_private_folder`."""
    path = _os.path.abspath(path)
    missing = []
    head = path
    while not _os.path.lexists(head):
        missing.append(head)
        head = _os.path.dirname(head)
    for p in reversed(missing):
        try:
            _os.mkdir(p, 0o700)
        except FileExistsError:
            pass
    check_private_folder(path, what)
    return path


def _read(path):
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError:
        return None


def _verified(folder, manifest):
    """True if every file ``manifest`` (the bytes of a MANIFEST) lists is in ``folder`` with its
    SHA-256, and ``folder`` holds no other ``.py`` file."""
    try:
        lines = manifest.decode("utf-8").splitlines()[1:]
        listed = {}
        for line in lines:
            digest, rel = line.split("  ", 1)
            listed[_os.path.normpath(rel)] = digest
        for rel, digest in listed.items():
            data = _read(_os.path.join(folder, rel))
            if data is None or _hashlib.sha256(data).hexdigest() != digest:
                return False
        for base, dirs, files in _os.walk(folder):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            for name in files:
                rel = _os.path.normpath(_os.path.relpath(_os.path.join(base, name), folder))
                if name.endswith(".py") and rel not in listed:
                    return False
        return "__init__.py" in listed
    except (ValueError, UnicodeDecodeError, OSError):
        return False


def _stable_copy(src):
    """Return the folder holding the verified stable copy of package ``_PKG`` (or None).

    Raises ``PermissionError`` for a cache folder or copy that another user could write.
    """
    manifest = _read(_os.path.join(src, "MANIFEST"))
    if manifest is None:
        return None
    root = cache_root()
    target = _os.path.join(root, _PKG)
    try:
        make_private_folder(root)
    except PermissionError:
        if _os.path.isdir(root):
            raise  # there, but not private: refused
        return None  # cannot be created: import from the extracted FMU
    except OSError:
        return None
    if _os.path.lexists(target):
        check_private_folder(target, "FMU package copy")
        if _read(_os.path.join(target, "MANIFEST")) == manifest and _verified(target, manifest):
            return target
    try:
        tmp = _tempfile.mkdtemp(prefix=f".{_PKG}.tmp-", dir=root)
    except OSError:
        return None
    try:
        fresh = _os.path.join(tmp, _PKG)
        _shutil.copytree(src, fresh, ignore=_shutil.ignore_patterns("__pycache__"))
        _os.chmod(fresh, 0o700)
        if not _verified(fresh, manifest):
            return None
        try:
            _os.rename(fresh, target)
        except OSError:
            pass  # another process won the race, or a stale or tampered copy is in the way
        check_private_folder(target, "FMU package copy")
        if _read(_os.path.join(target, "MANIFEST")) == manifest and _verified(target, manifest):
            return target
        stale = _os.path.join(tmp, "stale")
        try:
            _os.rename(target, stale)
            _os.rename(fresh, target)
        except OSError:
            pass
        check_private_folder(target, "FMU package copy")
        ok = _read(_os.path.join(target, "MANIFEST")) == manifest and _verified(target, manifest)
        return target if ok else None
    except PermissionError:
        raise
    except OSError:
        return None
    finally:
        _shutil.rmtree(tmp, ignore_errors=True)


def _load_private_package():
    mod = _sys.modules.get(_PKG)
    if mod is not None:
        return mod
    src = _os.path.join(_HERE, _PKG)
    where = _stable_copy(src)
    if where is None:
        manifest = _read(_os.path.join(src, "MANIFEST"))
        if manifest is None or not _verified(src, manifest):
            raise ImportError(f"the FMU's package {src} does not match its MANIFEST (a damaged FMU)")
        where = src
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
