"""Compile the library's Numba kernels into object files for the native FMUs.

Run as a script by ``build.py`` (in a subprocess, so that the build process
imports nothing of the kernels and Numba compiles afresh)::

    python kernels.py ROOT OUT_DIR TRIPLE [TRIPLE ...]

For each model it wraps the kernel functions in ``numba.cfunc`` entry points
(plain C signatures: ``double`` and ``double *`` arguments, ``int32``
result), takes the LLVM IR Numba generated for them, links it into one
module, renames the entry points to stable C names (``fc2d_*``, ``fc3d_*``,
``mo2d_*``, ``mo3d_*``: :data:`ENTRIES`), makes every other symbol internal, optimizes the module for a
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
import re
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


#: the models' entry points: ``{tag: [(role, C prototype, kernel call), ...]}``.  The cfunc of
#: each is generated from its prototype (``double *`` -> ``CPointer(float64)``, ``double`` ->
#: ``float64``, ``int`` -> ``int32``) with the body ``return <kernel call>``; the header declares
#: it and ``#define k_<role> <name>``, so one C glue serves the models of a kind
#: (``contact.c``: ``fc2d``, ``fc3d``; ``oscillator.c``: ``mo2d``, ``mo3d``).
ENTRIES = {
    "fc2d": [("setup", "int fc2d_setup(const double *par, double *aux)", "L.contact_setup(par, aux)"),
             ("initial", "int fc2d_initial(const double *aux, const double *u, double f0x, double f0y, double *out)",
              "L.contact_initial(aux, u, f0x, f0y, out)"),
             ("eval", "int fc2d_eval(const double *aux, const double *st, const double *u, double *out)",
              "L.contact_eval(aux, st, u, out)"),
             ("state_check", "int fc2d_state_check(const double *aux, const double *st, double n, double fixed_load)",
              "L.contact_state_check(aux, st, n, fixed_load)")],
    "fc3d": [("setup", "int fc3d_setup(const double *par, double *aux)", "L3.contact3d_setup(par, aux)"),
             ("initial", "int fc3d_initial(const double *aux, const double *u, double f0x, double f0y, double *out)",
              "L3.contact3d_initial(aux, u, f0x, f0y, out)"),
             ("eval", "int fc3d_eval(const double *aux, const double *st, const double *u, double *out)",
              "L3.contact3d_eval(aux, st, u, out)"),
             ("state_check", "int fc3d_state_check(const double *aux, const double *st)",
              "L3.contact3d_state_check(aux, st)")],
    # oscillators: par (K_NPAR, the order of build.py's kernel parameters), f (K_NDIR), prev (the
    # last committed f, its step, has_previous), out (K_OUT_LEN: new z, then the motion), work
    # (K_WORK_LEN)
    "mo2d": [("maps", "int mo2d_maps(const double *par, double h, double *big, double *work)",
              "D.modal_maps(2, par, h, big, work)"),
             ("step", ("int mo2d_step(const double *par, const double *big, const double *z, double t, "
                       "const double *f, const double *prev, int hold, double *out, double *work)"),
              "D.modal_hold_step(2, par, big, z, t, f[0], f[1], prev, hold, out)"),
             ("motion", "int mo2d_motion(const double *par, const double *z, double *out, double *work)",
              "D.modal_motion(2, par, z, out)")],
    "mo3d": [("maps", "int mo3d_maps(const double *par, double h, double *big, double *work)",
              "mo3d_maps_k(par, h, big, work)"),
             ("step", ("int mo3d_step(const double *par, const double *big, const double *z, double t, "
                       "const double *f, const double *prev, int hold, double *out, double *work)"),
              "mo3d_step_k(par, big, z, t, f, prev, hold, out, work)"),
             ("motion", "int mo3d_motion(const double *par, const double *z, double *out, double *work)",
              "mo3d_motion_k(par, z, out, work)")],
}

_PROTOTYPE = re.compile(r"int (\w+)\((.*)\)")


def _cfunc(prototype: str, call: str, namespace: dict):
    """The ``numba.cfunc`` of one entry point (:data:`ENTRIES`)."""
    from numba import cfunc
    from numba import types as nt

    c_types = {"double *": nt.CPointer(nt.float64), "double": nt.float64, "int": nt.int32}
    name, arglist = _PROTOTYPE.fullmatch(prototype).groups()
    args = [a.replace("const ", "").rsplit(" ", 1) for a in arglist.split(", ")]
    sig = nt.int32(*(c_types[t + (" *" if n.startswith("*") else "")] for t, n in args))
    names = [n.lstrip("*") for _, n in args]
    scope = dict(namespace)
    exec(f"def {name}({', '.join(names)}):\n    return {call}\n", scope)  # noqa: S102 - our own table
    return cfunc(sig, error_model="numpy")(scope[name])


class _Oscillator3D:
    """``ModalOscillator3D`` from the two-direction modal kernels (``mo3d`` of :data:`ENTRIES`).

    The slave (``fmu_src/modaloscillator3d.py``) runs the modal propagator in modal
    coordinates (mode shapes the identity: its "force" is the modal force, its "motion" the
    modal coordinates), with the modal forces ``p_r = phi_r . f`` and the contact motion
    ``u = sum_r phi_r q_r``.  Here all three products are ``modal_motion`` of
    ``_discretize_kernels``: ``u`` with the mode shapes' ``(x, y)`` and ``(z, z)`` columns, ``p``
    (and the previous step's ``p``, whose difference the first-order hold of
    ``modal_hold_step`` ramps) as the transposed product ``phi^T f``, i.e. ``modal_motion`` of
    three "modes" (the directions) in two "directions" (the modes) with the transposed shapes.

    ``par`` (18): ``m_r, f_r, zeta_r, phi_1x, phi_1y, phi_1z, phi_2x, phi_2y, phi_2z, Q_r,
    alpha_r, frequency, f_static_z``; ``work``: ``work_size(2) + 15``.
    """

    NPAR = 18
    PHI = 6                 # phi_1x .. phi_2z
    TAIL = 12               # Q_1 .. frequency (5), then f_static_z

    def __init__(self, D):
        from numba import types as nt
        from numba.extending import intrinsic

        from contact._jit import kernel as jit  # lazy: ROOT is put on sys.path by main()
        phi, tail, nw = self.PHI, self.TAIL, D.work_size(2)
        modal_motion, modal_maps, modal_hold_step = D.modal_motion, D.modal_maps, D.modal_hold_step
        self.work_len = nw + 15

        @intrinsic
        def at(typingctx, ptr, offset):
            """``ptr + offset``: a pointer into the same buffer (no carray, nothing can raise)."""
            if isinstance(ptr, nt.CPointer) and isinstance(offset, nt.Integer):
                return ptr(ptr, offset), lambda ctx, builder, sig, args: builder.gep(args[0], [args[1]])
            return None

        @jit
        def modal_par(par, w):
            """``w[0:15]``: the two-mode kernel parameters in modal coordinates (identity shapes)."""
            for i in range(6):
                w[i] = par[i]
            w[6] = 1.0
            w[7] = 0.0
            w[8] = 0.0
            w[9] = 1.0
            for i in range(5):
                w[10 + i] = par[tail + i]

        @jit
        def contact_motion(par, q, out, w):
            """``out`` = ``(x, y, z, v_x, v_y, v_z)`` of the modal ``q`` (4); ``w``: 14 values."""
            for r in range(2):
                w[6 + 2 * r] = par[phi + 3 * r]          # (x, y) columns, then (z, z)
                w[7 + 2 * r] = par[phi + 3 * r + 1]
            modal_motion(2, w, q, at(w, 10))
            out[0] = w[10]
            out[1] = w[11]
            out[3] = w[12]
            out[4] = w[13]
            for r in range(2):
                w[6 + 2 * r] = par[phi + 3 * r + 2]
                w[7 + 2 * r] = par[phi + 3 * r + 2]
            modal_motion(2, w, q, at(w, 10))
            out[2] = w[10]
            out[5] = w[12]

        @jit
        def maps(par, h, big, work):
            modal_par(par, at(work, nw))
            return modal_maps(2, at(work, nw), h, big, work)

        @jit
        def motion(par, z, out, work):
            contact_motion(par, z, out, work)
            return 0

        @jit
        def step(par, big, z, t, f, prev, hold, out, work):
            # work: [0, 15) the transposed shapes (modal_motion of 3 "modes": par[9 + 2 d + r]),
            # [15, 21) f and the previous f with f_static_z, [21, 25) p and the previous p,
            # [25, 29) the modal prev, [29, 37) the modal step, [40, 55) modal_par, [60, 74) motion
            for d in range(3):
                for r in range(2):
                    work[9 + 2 * d + r] = par[phi + 3 * r + d]
                work[15 + d] = f[d]
                work[18 + d] = prev[d]
            work[17] += par[tail + 5]
            work[20] += par[tail + 5]
            modal_motion(3, work, at(work, 15), at(work, 21))
            work[25] = work[23]
            work[26] = work[24]
            work[27] = prev[3]
            work[28] = prev[4]
            modal_par(par, at(work, 40))
            modal_hold_step(2, at(work, 40), big, z, t, work[21], work[22], at(work, 25), hold, at(work, 29))
            for i in range(4):
                out[i] = work[29 + i]
            contact_motion(par, at(work, 33), at(out, 4), at(work, 60))
            return 0

        self.maps, self.step, self.motion = maps, step, motion


def _entry_points():
    """``{tag: [(c_name, cfunc, c_prototype, role), ...]}`` and the header constants."""
    import contact._law3d_step_kernels as L3  # lazy: ROOT is put on sys.path by main()
    import contact._law_step_kernels as L  # lazy: ROOT is put on sys.path by main()
    import oscillator.model._discretize_kernels as D  # lazy: ROOT is put on sys.path by main()

    M3 = _Oscillator3D(D)
    namespace = {"L": L, "L3": L3, "D": D, "mo3d_maps_k": M3.maps, "mo3d_step_k": M3.step,
                 "mo3d_motion_k": M3.motion}
    entries = {tag: [(_PROTOTYPE.fullmatch(proto).group(1), _cfunc(proto, call, namespace), proto, role)
                     for role, proto, call in ents] for tag, ents in ENTRIES.items()}
    consts = {
        "fc2d": {"AUX_LEN": L.AUX_LEN, "ST_LEN": L.ST_LEN, "OUT_LEN": L.OUT_LEN},
        "fc3d": {"PAR_LEN": L3.PAR_LEN, "AUX_LEN": L3.AUX_LEN, "ST_LEN": L3.ST_LEN, "OUT_LEN": L3.OUT_LEN},
        "mo2d": {"NDIR": 2, "NPAR": 7 * 2 + 1, "BIG_LEN": D.big_size(2), "WORK_LEN": D.work_size(2),
                 "OUT_LEN": 2 * 2 + 4},
        "mo3d": {"NDIR": 3, "NPAR": M3.NPAR, "BIG_LEN": D.big_size(2), "WORK_LEN": M3.work_len,
                 "OUT_LEN": 4 + 2 * 3},
    }
    errors = {"fc2d": {"setup": L.SETUP_ERRORS, "initial": L.INITIAL_ERRORS},
              "fc3d": {"setup": L3.SETUP_ERRORS, "initial": L3.INITIAL_ERRORS}, "mo2d": {}, "mo3d": {}}
    return entries, consts, errors


def _linked_module(llvm, entries):
    """One LLVM module with the entry points renamed and everything else internal."""
    module = None
    for c_name, fn, _, _ in entries:
        m = llvm.parse_assembly(fn.inspect_llvm())
        for f in m.functions:
            if f.name == fn.native_name:
                f.name = c_name
        if module is None:
            module = m
        else:
            module.link_in(m)
    names = {c for c, _, _, _ in entries}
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
        lines += [f"#define {tag.upper()}_{k} {v}" for k, v in consts[tag].items()]
        lines += [f"#define K_{k} {tag.upper()}_{k}" for k in consts[tag]]
        lines += [p + ";" for _, _, p, _ in ents]
        lines += [f"#define k_{role} {name}" for name, _, _, role in ents]
        lines += ["#endif", ""]
        (out_dir / f"{tag}_kernels.h").write_text("\n".join(lines))
        manifest["errors"][tag] = {k: {str(c): list(v) for c, v in e.items()} for k, e in errors[tag].items()}
    (out_dir / "kernels.json").write_text(json.dumps(manifest, indent=1))
    return manifest


if __name__ == "__main__":
    compile_objects(Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3:])
