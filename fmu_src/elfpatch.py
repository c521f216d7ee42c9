"""Fix of the exit-time heap corruption of pythonfmu 0.7's Linux export library.

Used by ``build_fmu.py`` on the copy of ``libpythonfmu-export.so`` that goes
into each FMU (``binaries/linux64/<modelIdentifier>.so``); not shipped inside
the FMU.

The bug
-------
The library keeps the embedded interpreter's state in a namespace-scope
``std::shared_ptr<PyState> pyState``.  Two things release it at exit:

1. the static destructor of ``pyState`` itself, registered with
   ``__cxa_atexit`` when the library is loaded, run by ``exit()`` (or by
   ``dlclose``) through ``__run_exit_handlers`` / ``__cxa_finalize``: it
   drops the last reference and frees the control block (128 bytes, shared
   with the ``PyState``), joining the interpreter thread;
2. a ``__attribute__((destructor))`` function in ``.fini_array`` that calls
   the exported ``finalizePythonInterpreter()``, i.e. ``pyState.reset()``,
   run later by ``_dl_fini``.

``pyState`` still holds the (dangling) control-block pointer when (2) runs,
so ``reset()`` decrements a use count inside freed memory (valgrind: "Invalid
read of size 4 in finalizePythonInterpreter ... inside a block of size 128
free'd ... by __run_exit_handlers").  That write corrupts the allocator's
free lists, and the next big ``free()`` aborts the process: typically the
finalizer of the libgfortran bundled with scipy (loaded because numba
imports ``scipy.linalg``), "free(): corrupted unsorted chunks" or "corrupted
double-linked list" in ``_gfortrani_close_units`` called from ``_dl_fini``.
It happens in any host, with or without its own interpreter, whenever the
freed chunk was not reused in between (about 40 % of the runs of a plain
fmpy script here).

The fix
-------
Point the ``.fini_array`` slot of that destructor at the library's ``_fini``
(an empty function), so the ``PyState`` is released exactly once, by (1).
:func:`patch` verifies every assumption (ELF64 x86-64, the slot's target is
``endbr64; jmp finalizePythonInterpreter@plt``, ``_fini`` is empty) and
changes only the relocation addend of that slot and the slot's bytes.
Hosts that call ``finalizePythonInterpreter()`` themselves are unaffected
(it resets ``pyState`` to null, so the static destructor has nothing left).
"""

from __future__ import annotations

import struct

__all__ = ["patch", "PatchError"]

R_X86_64_RELATIVE = 8
R_X86_64_JUMP_SLOT = 7
_ENDBR64 = b"\xf3\x0f\x1e\xfa"
_EMPTY_FINI = b"\xf3\x0f\x1e\xfa\x48\x83\xec\x08\x48\x83\xc4\x08\xc3"


class PatchError(RuntimeError):
    """The library does not look as expected; it is left unchanged."""


def _sections(data: bytes):
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        raise PatchError("not a little-endian ELF64 file")
    (e_machine,) = struct.unpack_from("<H", data, 18)
    if e_machine != 62:
        raise PatchError("not an x86-64 library")
    e_shoff, = struct.unpack_from("<Q", data, 0x28)
    e_shentsize, e_shnum, e_shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    secs = []
    for i in range(e_shnum):
        off = e_shoff + i * e_shentsize
        name, stype, flags, addr, offset, size, link, info, align, entsize = struct.unpack_from(
            "<IIQQQQIIQQ", data, off)
        secs.append(dict(name=name, type=stype, addr=addr, offset=offset, size=size, link=link,
                         entsize=entsize))
    strtab = secs[e_shstrndx]
    for s in secs:
        raw = data[strtab["offset"] + s["name"]:]
        s["name"] = raw[:raw.index(b"\0")].decode()
    return {s["name"]: s for s in secs}, secs


def _vaddr_to_offset(secs, addr: int) -> int:
    for s in secs:
        if s["type"] != 8 and s["addr"] <= addr < s["addr"] + s["size"] and s["addr"]:
            return s["offset"] + (addr - s["addr"])
    raise PatchError(f"address {addr:#x} is in no section")


def _symbols(data, secs, symtab_name):
    by = {s["name"]: s for s in secs}
    st = by.get(symtab_name)
    if st is None:
        return []
    strtab = secs[st["link"]]
    out = []
    for i in range(st["size"] // 24):
        name, info, other, shndx, value, size = struct.unpack_from("<IBBHQQ", data, st["offset"] + 24 * i)
        raw = data[strtab["offset"] + name:]
        out.append((raw[:raw.index(b"\0")].decode(errors="replace"), value))
    return out


def _relocs(data, sec):
    for i in range(sec["size"] // 24):
        off = sec["offset"] + 24 * i
        r_offset, r_info, r_addend = struct.unpack_from("<QQq", data, off)
        yield off, r_offset, r_info & 0xFFFFFFFF, r_info >> 32, r_addend


def patch(data: bytes) -> tuple[bytes, str]:
    """Return ``(patched bytes, description)``; raise :class:`PatchError` if not applicable."""
    by, secs = _sections(data)
    for need in (".fini_array", ".rela.dyn", ".rela.plt", ".dynsym", ".fini"):
        if need not in by:
            raise PatchError(f"no {need} section")
    dynsym = _symbols(data, secs, ".dynsym")
    fini_addr = by[".fini"]["addr"]
    if data[by[".fini"]["offset"]:by[".fini"]["offset"] + len(_EMPTY_FINI)] != _EMPTY_FINI:
        raise PatchError("_fini is not the empty function")
    # GOT slot of finalizePythonInterpreter (its PLT target)
    got = None
    for _, r_off, rtype, rsym, _ in _relocs(data, by[".rela.plt"]):
        if rtype == R_X86_64_JUMP_SLOT and dynsym[rsym][0] == "finalizePythonInterpreter":
            got = r_off
    if got is None:
        raise PatchError("finalizePythonInterpreter is not called through the PLT")
    fa = by[".fini_array"]
    slots = {fa["addr"] + 8 * i for i in range(fa["size"] // 8)}
    found = []
    for roff_file, r_off, rtype, rsym, addend in _relocs(data, by[".rela.dyn"]):
        if r_off not in slots or rtype != R_X86_64_RELATIVE:
            continue
        code = _vaddr_to_offset(secs, addend)
        head = data[code:code + 9]
        if head[:4] != _ENDBR64 or head[4] != 0xE9:
            continue
        (rel,) = struct.unpack_from("<i", head, 5)
        plt = addend + 9 + rel
        p = _vaddr_to_offset(secs, plt)
        stub = data[p:p + 11]
        if stub[:4] != _ENDBR64 or stub[4:7] != b"\xf2\xff\x25":
            continue
        (disp,) = struct.unpack_from("<i", stub, 7)
        if plt + 11 + disp == got:
            found.append((roff_file, r_off))
    if len(found) != 1:
        raise PatchError(f"expected one .fini_array destructor calling finalizePythonInterpreter, found {len(found)}")
    roff_file, slot = found[0]
    out = bytearray(data)
    struct.pack_into("<q", out, roff_file + 16, fini_addr)
    struct.pack_into("<Q", out, _vaddr_to_offset(secs, slot), fini_addr)
    return bytes(out), (f".fini_array slot {slot:#x}: destructor calling finalizePythonInterpreter "
                        f"replaced by _fini ({fini_addr:#x})")
