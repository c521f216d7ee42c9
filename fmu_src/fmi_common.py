"""FMI helpers shared by the frictionfmu slaves (shipped inside each FMU).

``build_fmu.py`` copies this module into each FMU's private package
(``resources/<package>/fmi_common.py``, the package name is unique per FMU
and build), so it must import nothing from the project: only the standard
library.

FMU state format
----------------
The serialized FMU state is a small versioned record of plain numbers, never
a pickle (state bytes may come from elsewhere)::

    offset  size  content
    0       4     magic  b"FFMU"
    4       8     model tag, ASCII, NUL padded (e.g. b"FC2D\\0\\0\\0\\0")
    12      2     format version, uint16 little-endian
    14      2     n, number of values, uint16 little-endian
    16      8 n   the values, IEEE-754 float64 little-endian
    16+8n   4     CRC-32 (zlib.crc32) of bytes [0, 16 + 8 n), uint32 LE

Decoding checks the length, the magic, the tag, the version, ``n`` and the
checksum, so truncated, padded or corrupted bytes raise
:class:`StateFormatError` and are never loaded.
"""

from __future__ import annotations

import math
import struct
import zlib
from typing import Sequence, Tuple

__all__ = ["StateFormatError", "encode_state", "decode_state", "finite", "HEADER", "pin"]

MAGIC = b"FFMU"
HEADER = struct.Struct("<4s8sHH")
CRC = struct.Struct("<I")


class StateFormatError(ValueError):
    """Serialized FMU state bytes that cannot be loaded (the message says why)."""


def _tag(tag: str) -> bytes:
    raw = tag.encode("ascii")
    if len(raw) > 8:
        raise ValueError(f"model tag {tag!r} is longer than 8 bytes")
    return raw.ljust(8, b"\0")


def encode_state(tag: str, version: int, values: Sequence[float]) -> bytes:
    """Serialize ``values`` (plain floats) with header and checksum."""
    vals = [float(v) for v in values]
    body = HEADER.pack(MAGIC, _tag(tag), int(version), len(vals)) + struct.pack(f"<{len(vals)}d", *vals)
    return body + CRC.pack(zlib.crc32(body) & 0xFFFFFFFF)


def decode_state(tag: str, versions: dict, data) -> Tuple[int, Tuple[float, ...]]:
    """Parse serialized state bytes.

    Parameters
    ----------
    tag : str
        Expected model tag.
    versions : dict
        ``{version: number_of_values}`` of the formats this model can read.
    data : bytes-like

    Returns
    -------
    (version, values)

    Raises
    ------
    StateFormatError
        If the bytes are not a complete, intact state of this model.
    """
    try:
        data = bytes(data)
    except TypeError:
        raise StateFormatError(f"FMU state must be bytes, got {type(data).__name__}") from None
    if len(data) < HEADER.size + CRC.size:
        raise StateFormatError(f"FMU state is truncated: {len(data)} bytes, "
                               f"at least {HEADER.size + CRC.size} expected")
    magic, mtag, version, n = HEADER.unpack_from(data, 0)
    if magic != MAGIC:
        raise StateFormatError(f"FMU state has a wrong magic number {magic!r} (expected {MAGIC!r})")
    if mtag != _tag(tag):
        other = mtag.rstrip(b"\0").decode("ascii", "replace")
        raise StateFormatError(f"FMU state belongs to model {other!r}, not {tag!r}")
    if version not in versions:
        raise StateFormatError(f"FMU state format version {version} is not supported "
                               f"(supported: {sorted(versions)})")
    if n != versions[version]:
        raise StateFormatError(f"FMU state version {version} must hold {versions[version]} values, got {n}")
    size = HEADER.size + 8 * n + CRC.size
    if len(data) != size:
        what = "truncated" if len(data) < size else "too long"
        raise StateFormatError(f"FMU state is {what}: {len(data)} bytes, {size} expected")
    body = data[:size - CRC.size]
    (crc,) = CRC.unpack_from(data, size - CRC.size)
    if zlib.crc32(body) & 0xFFFFFFFF != crc:
        raise StateFormatError("FMU state is corrupt: checksum mismatch")
    values = struct.unpack_from(f"<{n}d", data, HEADER.size)
    return version, tuple(values)


def finite(*values: float) -> bool:
    """True if every value is a finite float."""
    try:
        return all(math.isfinite(v) for v in values)
    except TypeError:
        return False


def pin(obj, count: int = 1 << 20) -> None:
    """Add ``count`` references to ``obj`` so that it is never freed.

    pythonfmu 0.7 drops one reference too many to the slave's ``log_queue``
    (the list it caches at instantiation) each time a Python exception
    reaches it (every ``fmi2Fatal``); after two such calls the list is freed
    and the next call crashes the host.  Pinning the list costs one list per
    instance, kept for the life of the process.
    """
    import ctypes

    incref = ctypes.pythonapi.Py_IncRef
    incref.argtypes = [ctypes.py_object]
    incref.restype = None
    # one call per reference would be slow; Py_IncRef is cheap but 1e6 calls
    # are not: bump the reference count field directly when it is safe.
    if hasattr(__import__("sys"), "getrefcount") and ctypes.sizeof(ctypes.c_ssize_t) == 8:
        refcnt = ctypes.c_ssize_t.from_address(id(obj))
        before = refcnt.value
        incref(obj)
        if refcnt.value == before + 1:      # the first field is ob_refcnt (CPython)
            refcnt.value += count - 1
            return
        return
    for _ in range(min(count, 1024)):  # pragma: no cover - non-CPython fallback
        incref(obj)
