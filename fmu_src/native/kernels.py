"""Compile the library's Numba kernels into object files for the native FMUs.

Run as a script by ``build.py`` (in a subprocess, so that the build process
imports nothing of the kernels and Numba compiles afresh)::

    python kernels.py ROOT OUT_DIR TRIPLE [TRIPLE ...]

For each model it wraps the kernel functions in ``numba.cfunc`` entry points
(plain C signatures: ``double`` and ``double *`` arguments, ``int32``
result), takes the LLVM IR Numba generated for them, links it into one
module, renames the entry points to stable C names (``fc2d_*``, ``fc3d_*``,
``mo2d_*``), makes every other symbol internal, optimizes the module for a
generic CPU of each target triple and emits position-independent object code
with llvmlite: ``OUT_DIR/<tag>-<triple>.o``.  ``OUT_DIR/<tag>_kernels.h``
declares the entry points and the buffer sizes; ``OUT_DIR/kernels.json``
lists the external symbols each object needs (only C math functions: the
build fails if anything of Python or of Numba's runtime is left).

The kernel modules are imported with stand-in parent packages
(``contact``, ``oscillator``, ``oscillator.model`` without their
``__init__``), i.e. exactly the kernel sources and ``contact._jit``.
``NUMBA_CACHE_DIR`` should point to an empty folder (``build.py`` does so):
Numba's cache does not track cross-module inlining.
"""

from __future__ import annotations

import json
import sys
import types
from pathlib import Path

#: external symbols the objects may reference (C99 math and the memory intrinsics)
ALLOWED_EXTERNALS = frozenset({"exp", "log", "sqrt", "cos", "sin", "atan2", "hypot", "fabs", "memset",
                               "memcpy", "memmove", "pow", "log1p", "expm1", "ceil"})


def _stub_packages(root: Path) -> None:
    for name, rel in (("contact", "contact"), ("oscillator", "oscillator"),
                      ("oscillator.model", "oscillator/model")):
        mod = types.ModuleType(name)
        mod.__path__ = [str(root / rel)]
        mod.__file__ = None
        sys.modules[name] = mod


def _entry_points():
    """``{tag: [(c_name, cfunc, c_prototype), ...]}`` and the header constants."""
    from numba import cfunc, types as nt

    import contact._law3d_step_kernels as L3  # lazy: ROOT is put on sys.path by main()
    import contact._law_step_kernels as L  # lazy: ROOT is put on sys.path by main()
    import oscillator.model._discretize_kernels as D  # lazy: ROOT is put on sys.path by main()

    P = nt.CPointer(nt.float64)
    d = nt.float64
    i32 = nt.int32
    opts = dict(error_model="numpy")

    @cfunc(i32(P, P), **opts)
    def fc2d_setup(par, aux):
        return L.contact_setup(par, aux)

    @cfunc(i32(P, P, d, d, P), **opts)
    def fc2d_initial(aux, u, f0x, f0y, out):
        return L.contact_initial(aux, u, f0x, f0y, out)

    @cfunc(i32(P, P, P, P), **opts)
    def fc2d_eval(aux, st, u, out):
        return L.contact_eval(aux, st, u, out)

    @cfunc(i32(P, P, d, d), **opts)
    def fc2d_state_check(aux, st, n, fixed_load):
        return L.contact_state_check(aux, st, n, fixed_load)

    @cfunc(i32(P, P), **opts)
    def fc3d_setup(par, aux):
        return L3.contact3d_setup(par, aux)

    @cfunc(i32(P, P, d, d, P), **opts)
    def fc3d_initial(aux, u, f0x, f0y, out):
        return L3.contact3d_initial(aux, u, f0x, f0y, out)

    @cfunc(i32(P, P, P, P), **opts)
    def fc3d_eval(aux, st, u, out):
        return L3.contact3d_eval(aux, st, u, out)

    @cfunc(i32(P, P), **opts)
    def fc3d_state_check(aux, st):
        return L3.contact3d_state_check(aux, st)

    @cfunc(i32(P, d, P, P), **opts)
    def mo2d_maps(par, h, big, work):
        return D.modal_maps(2, par, h, big, work)

    @cfunc(i32(P, P, P, d, d, d, P, i32, P), **opts)
    def mo2d_step(par, big, z, t, fx, fy, prev, hold, out):
        return D.modal_hold_step(2, par, big, z, t, fx, fy, prev, hold, out)

    @cfunc(i32(P, P, P), **opts)
    def mo2d_motion(par, z, out):
        return D.modal_motion(2, par, z, out)

    entries = {
        "fc2d": [("fc2d_setup", fc2d_setup, "int fc2d_setup(const double *par, double *aux)"),
                 ("fc2d_initial", fc2d_initial,
                  "int fc2d_initial(const double *aux, const double *u, double f0x, double f0y, double *out)"),
                 ("fc2d_eval", fc2d_eval,
                  "int fc2d_eval(const double *aux, const double *st, const double *u, double *out)"),
                 ("fc2d_state_check", fc2d_state_check,
                  "int fc2d_state_check(const double *aux, const double *st, double n, double fixed_load)")],
        "fc3d": [("fc3d_setup", fc3d_setup, "int fc3d_setup(const double *par, double *aux)"),
                 ("fc3d_initial", fc3d_initial,
                  "int fc3d_initial(const double *aux, const double *u, double f0x, double f0y, double *out)"),
                 ("fc3d_eval", fc3d_eval,
                  "int fc3d_eval(const double *aux, const double *st, const double *u, double *out)"),
                 ("fc3d_state_check", fc3d_state_check,
                  "int fc3d_state_check(const double *aux, const double *st)")],
        "mo2d": [("mo2d_maps", mo2d_maps, "int mo2d_maps(const double *par, double h, double *big, double *work)"),
                 ("mo2d_step", mo2d_step,
                  "int mo2d_step(const double *par, const double *big, const double *z, double t, double fx, "
                  "double fy, const double *prev, int hold, double *out)"),
                 ("mo2d_motion", mo2d_motion, "int mo2d_motion(const double *par, const double *z, double *out)")],
    }
    consts = {
        "fc2d": {"FC2D_AUX_LEN": L.AUX_LEN, "FC2D_ST_LEN": L.ST_LEN, "FC2D_OUT_LEN": L.OUT_LEN},
        "fc3d": {"FC3D_PAR_LEN": L3.PAR_LEN, "FC3D_AUX_LEN": L3.AUX_LEN, "FC3D_ST_LEN": L3.ST_LEN,
                 "FC3D_OUT_LEN": L3.OUT_LEN},
        "mo2d": {"MO2D_NPAR": 7 * 2 + 1, "MO2D_BIG_LEN": D.big_size(2), "MO2D_WORK_LEN": D.work_size(2),
                 "MO2D_OUT_LEN": 2 * 2 + 4},
    }
    errors = {"fc2d": {"setup": L.SETUP_ERRORS, "initial": L.INITIAL_ERRORS},
              "fc3d": {"setup": L3.SETUP_ERRORS, "initial": L3.INITIAL_ERRORS}, "mo2d": {}}
    return entries, consts, errors


def _linked_module(llvm, entries):
    """One LLVM module with the entry points renamed and everything else internal."""
    module = None
    for c_name, fn, _ in entries:
        m = llvm.parse_assembly(fn.inspect_llvm())
        for f in m.functions:
            if f.name == fn.native_name:
                f.name = c_name
        if module is None:
            module = m
        else:
            module.link_in(m)
    names = {c for c, _, _ in entries}
    for f in module.functions:
        if f.is_declaration:
            continue
        if f.name in names:
            f.linkage = "external"
            f.visibility = "hidden"
        else:
            f.linkage = "internal"
    for g in module.global_variables:
        if not g.is_declaration:
            g.linkage = "internal"
    return module


def _externals(module) -> list:
    """Functions and globals the optimized module still needs from outside."""
    out = set()
    for f in module.functions:
        if f.is_declaration and f.name.startswith("llvm."):
            base = f.name.split(".")[1]
            if base in ("exp", "log", "sqrt", "cos", "sin", "pow", "fabs", "memset", "memcpy", "memmove",
                        "ceil"):
                out.add(base)
        elif f.is_declaration:
            out.add(f.name)
    for g in module.global_variables:
        if g.is_declaration:
            out.add(g.name)
    return sorted(out)


def compile_objects(root: Path, out_dir: Path, triples) -> dict:
    """Write the objects and headers into ``out_dir``; return the manifest."""
    _stub_packages(root)
    import llvmlite.binding as llvm

    llvm.initialize_all_targets()
    llvm.initialize_all_asmprinters()
    entries, consts, errors = _entry_points()
    out_dir.mkdir(parents=True, exist_ok=True)
    manifest = {"objects": {}, "externals": {}, "errors": {}}
    for tag, ents in entries.items():
        ir = str(_linked_module(llvm, ents))
        for triple in triples:
            tm = llvm.Target.from_triple(triple).create_target_machine(
                cpu="generic", features="", reloc="pic", codemodel="default", opt=3)
            mod = llvm.parse_assembly(ir)
            mod.triple = triple
            mod.data_layout = str(tm.target_data)
            mod.verify()
            pb = llvm.create_pass_builder(tm, llvm.create_pipeline_tuning_options(speed_level=3))
            pb.getModulePassManager().run(mod, pb)
            ext = _externals(mod)
            bad = [e for e in ext if e not in ALLOWED_EXTERNALS]
            if bad:
                raise RuntimeError(f"{tag} kernels for {triple} reference {bad}: something in them can "
                                   f"raise or allocate (Python's error API / Numba's runtime)")
            path = out_dir / f"{tag}-{triple}.o"
            path.write_bytes(tm.emit_object(mod))
            manifest["objects"][f"{tag}/{triple}"] = path.name
            manifest["externals"][f"{tag}/{triple}"] = ext
        lines = [f"/* generated by fmu_src/native/kernels.py: the {tag} Numba kernels (cfunc entry points) */",
                 f"#ifndef {tag.upper()}_KERNELS_H", f"#define {tag.upper()}_KERNELS_H"]
        lines += [f"#define {k} {v}" for k, v in consts[tag].items()]
        lines += [p + ";" for _, _, p in ents]
        lines += ["#endif", ""]
        (out_dir / f"{tag}_kernels.h").write_text("\n".join(lines))
        manifest["errors"][tag] = {k: {str(c): list(v) for c, v in e.items()} for k, e in errors[tag].items()}
    (out_dir / "kernels.json").write_text(json.dumps(manifest, indent=1))
    return manifest


if __name__ == "__main__":
    compile_objects(Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3:])
