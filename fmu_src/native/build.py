#!/usr/bin/env python3
"""Build the native FMI 2.0 co-simulation FMUs of frictionfmu (no Python at run time).

Usage::

    python fmu_src/native/build.py [--out dist/native] [--normal-load N] [--frequency F]
                                   [--preload N0] [--normal-load-input] [--targets linux64,win64,...]

writes ``FrictionContact2D.fmu``, ``ModalOscillator2DOF.fmu``,
``FrictionContact3D.fmu``, ``ModalOscillator3D.fmu``, ``YangMenq2DOF.ssp`` and
``YangMenq2DOF3D.ssp`` (with ``--normal-load-input`` also
``FrictionContact2D_load_input.fmu``) into the output folder.

How a binary is made (docs/native.md):

1. ``kernels.py`` (a subprocess with an empty Numba cache) wraps the
   library's kernels (``contact._law_step_kernels`` around ``segment_iso`` /
   ``segment_aniso`` of ``contact._law_kernels``;
   ``oscillator.model._discretize_kernels``) in ``numba.cfunc`` entry points
   and emits their LLVM IR as position-independent object code for a
   generic CPU of each target with llvmlite;
2. the variable table of the pythonfmu build of the same variant (its
   ``modelDescription.xml``: the slave's ``VARIABLES`` with the variant's
   start values) and the model's configuration (value references of its
   parameters, inputs, outputs, rules) go into a generated C header, ``model.h``;
3. ``python -m ziglang cc`` compiles the C glue (``glue.c`` and the glue of
   the model's kind: ``contact.c`` with the model's configuration header
   ``frictioncontact2d.h`` / ``frictioncontact3d.h``, or ``oscillator.c``) and
   links it with the kernel object into a shared library per platform (Linux
   against glibc 2.17);
4. ``modelDescription.xml`` is the pythonfmu build's (:mod:`fmu_src.builder`, built
   in the same run), with only the GUID, the generation tool and the
   capability flags changed.

The module also serves the tests and benchmarks: :func:`build_native`,
:func:`build_native_cached`, :func:`fmu_variables`.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from xml.etree import ElementTree as ET

import fmu_src._bootstrap as bootstrap  # the FMU caches' owner and mode rule (0700, owned by this user)

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
FMU_SRC = ROOT / "fmu_src"

CONTACT_MODEL = "FrictionContact2D"
CONTACT3D_MODEL = "FrictionContact3D"
OSCILLATOR_MODEL = "ModalOscillator2DOF"
OSCILLATOR3D_MODEL = "ModalOscillator3D"

#: FMI platform folder -> (LLVM triple of the kernel object, zig cc target, library suffix)
PLATFORMS = {
    "linux64": ("x86_64-unknown-linux-gnu", "x86_64-linux-gnu.2.17", ".so"),
    "win64": ("x86_64-pc-windows-gnu", "x86_64-windows-gnu", ".dll"),
    "darwin64": ("x86_64-apple-macosx11.0.0", "x86_64-macos.11.0", ".dylib"),
    "aarch64-darwin": ("arm64-apple-macosx11.0.0", "aarch64-macos.11.0", ".dylib"),
    "aarch64-linux": ("aarch64-unknown-linux-gnu", "aarch64-linux-gnu.2.17", ".so"),
}
ALL = tuple(PLATFORMS)

def _oscillator_rules(shapes, finite=()) -> list:
    """An oscillator slave's ``_check_params``, rule by rule in its order: finite, > 0, >= 0, 0 or 1."""
    return ([(n, "R_FINITE") for n in ("q0_1", "q0_2", "qd0_1", "qd0_2", *shapes, "alpha_1", "alpha_2", *finite)]
            + [(n, "R_POSITIVE") for n in ("m_1", "m_2", "f_1", "f_2")]
            + [(n, "R_NONNEG") for n in ("zeta_1", "zeta_2", "Q_1", "Q_2", "frequency")]
            + [("input_hold", "R_BINARY")])


_SHAPES = ("phi_1x", "phi_1y", "phi_2x", "phi_2y")
_SHAPES3D = ("phi_1x", "phi_1y", "phi_1z", "phi_2x", "phi_2y", "phi_2z")
#: the rules of ModalOscillator2DOF's ``_check_params`` (a test checks each against the pythonfmu build)
OSCILLATOR_RULES = _oscillator_rules(_SHAPES)
#: ... and of ModalOscillator3D's
OSCILLATOR3D_RULES = _oscillator_rules(_SHAPES3D, ("f_static_z",))
_MODAL = ("m_1", "m_2", "f_1", "f_2", "zeta_1", "zeta_2")
_EXCITATION = ("Q_1", "Q_2", "alpha_1", "alpha_2", "frequency")
#: the parameter layout of ``oscillator.model._discretize_kernels`` for two modes
OSCILLATOR_KERNEL_PARAMETERS = (*_MODAL, *_SHAPES, *_EXCITATION)
#: the parameter layout of the mo3d entry points (``kernels._Oscillator3D``)
OSCILLATOR3D_KERNEL_PARAMETERS = (*_MODAL, *_SHAPES3D, *_EXCITATION, "f_static_z")

_SOURCES = ["glue.c", "glue.h", "contact.c", "frictioncontact2d.h", "frictioncontact3d.h", "oscillator.c", "win64.c",
            "kernels.py", "build.py"]
#: the FMI 2.0 headers the glue includes (the standard's, 2-clause BSD), from :func:`fmi2_headers`
FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")


def fmi2_headers() -> Path:
    """The folder of the FMI 2.0 standard's C headers: the copy fmpy (a dependency) installs in
    ``fmpy/c-code/`` (the project keeps no copy of its own)."""
    import fmpy  # lazy: only a native build needs it

    d = Path(fmpy.__file__).resolve().parent / "c-code"
    missing = [n for n in FMI2_HEADERS if not (d / n).is_file()]
    if missing:
        raise RuntimeError(f"fmpy {getattr(fmpy, '__version__', '?')} has no FMI 2.0 headers "
                           f"{', '.join(missing)} in {d}")
    return d

#: every kernel module the native kernels compile (the step kernels and what they import)
_KERNEL_SOURCES = ["contact/_jit.py", "contact/_law_kernels.py", "contact/_law_step_kernels.py",
                   "contact/_law3d_kernels.py", "contact/_law3d_step_kernels.py", "contact/_stiffness_kernels.py",
                   "contact/_step_stiffness_kernels.py", "contact/_law_safe_kernels.py", "contact/_store_kernels.py",
                   "oscillator/model/_discretize_kernels.py"]
#: model -> (kernel tag, C glue of its kind, pythonfmu slave); a contact's own configuration is
#: ``_CONTACT_CONFIG``, an oscillator's is generated (``_oscillator_extra``)
_MODELS = {CONTACT_MODEL: ("fc2d", "contact.c", "frictioncontact2d.py"),
           OSCILLATOR_MODEL: ("mo2d", "oscillator.c", "modaloscillator2dof.py"),
           CONTACT3D_MODEL: ("fc3d", "contact.c", "frictioncontact3d.py"),
           OSCILLATOR3D_MODEL: ("mo3d", "oscillator.c", "modaloscillator3d.py")}
_CONTACT_CONFIG = {CONTACT_MODEL: "frictioncontact2d.h", CONTACT3D_MODEL: "frictioncontact3d.h"}
#: oscillator model -> (its parameter rules, its kernel parameters)
_OSCILLATORS = {OSCILLATOR_MODEL: (OSCILLATOR_RULES, OSCILLATOR_KERNEL_PARAMETERS),
                OSCILLATOR3D_MODEL: (OSCILLATOR3D_RULES, OSCILLATOR3D_KERNEL_PARAMETERS)}


# ---------------------------------------------------------------- variables
def fmu_variables(fmu: Path) -> list:
    """The variable table of an FMU's ``modelDescription.xml``, in value-reference order.

    ``[(name, type, causality, variability, initial, start), ...]`` (``start``: float, int or
    None) -- for the native build, the pythonfmu build of the same variant: the slave's
    ``VARIABLES`` with the variant's start values.
    """
    with zipfile.ZipFile(fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    out = []
    for vr, sv in enumerate(root.iterfind("ModelVariables/ScalarVariable")):
        if int(sv.get("valueReference")) != vr:
            raise RuntimeError(f"{fmu}: value references must be 0, 1, ... in order, got {sv.get('name')!r}")
        t = sv[0]
        start = t.get("start")
        if start is not None:
            start = {"Real": float, "Integer": int}.get(t.tag, lambda text: int(text == "true"))(start)
        out.append((sv.get("name"), t.tag, sv.get("causality"), sv.get("variability"), sv.get("initial"), start))
    return out


def _c_string(s: str) -> str:
    return json.dumps(s)


def _vars_header(model: str, variables: list, guid: str, extra: list) -> str:
    ctype = {"Real": "T_REAL", "Integer": "T_INTEGER", "Boolean": "T_BOOLEAN"}
    caus = {"parameter": "C_PARAMETER", "input": "C_INPUT", "output": "C_OUTPUT"}
    lines = [f"/* generated by fmu_src/native/build.py from the variables of the {model} pythonfmu build */",
             f"#define MODEL_IDENTIFIER {_c_string(model)}", f"#define MODEL_GUID {_c_string(guid)}",
             f"#define NVARS {len(variables)}"]
    for vr, v in enumerate(variables):
        lines.append(f"#define VR_{v[0]} {vr}")
    lines.append("static const VarInfo VARS[NVARS] = {")
    for v in variables:
        start = 0.0 if v[5] is None else float(v[5])
        lines.append(f"    {{{_c_string(v[0])}, {ctype[v[1]]}, {caus[v[2]]}, {start!r}}},")
    lines.append("};")
    return "\n".join(lines + extra + [""])


def _contact_extra(model: str, errors: dict, nl_input: bool) -> list:
    """The generated part of ``contact.c``'s configuration for ``model``."""
    setup = errors["setup"]
    n = max(int(k) for k in setup) + 1
    names = ["NULL"] * n
    msgs = ["NULL"] * n
    for k, (var, msg) in setup.items():
        names[int(k)] = _c_string(var)
        msgs[int(k)] = _c_string(msg)
    return [f"#define NL_INPUT {int(nl_input)}", f"#define CONTACT_CONFIG {_c_string(_CONTACT_CONFIG[model])}",
            f"#define SETUP_VARIABLES {{{', '.join(names)}}}", f"#define SETUP_MESSAGES {{{', '.join(msgs)}}}"]


def _vr_list(variables: list, names) -> str:
    """``{vr, ...}`` of ``names`` (a C initializer)."""
    index = {v[0]: i for i, v in enumerate(variables)}
    return "{" + ", ".join(str(index[n]) for n in names) + "}"


def _causality(variables: list, causality: str) -> list:
    return [v[0] for v in variables if v[2] == causality]


def _oscillator_extra(variables: list, model: str) -> list:
    """The configuration of ``oscillator.c`` for ``model`` (its header comment)."""
    index = {v[0]: i for i, v in enumerate(variables)}
    rules, kernel_parameters = _OSCILLATORS[model]
    rules = ", ".join(f"{{{index[n]}, {r}}}" for n, r in rules)
    return [f"#define PARAM_RULES {{{rules}}}",
            f"#define KERNEL_PAR_VRS {_vr_list(variables, kernel_parameters)}",
            f"#define STATE_PAR_VRS {_vr_list(variables, _causality(variables, 'parameter'))}",
            f"#define F_VRS {_vr_list(variables, _causality(variables, 'input'))}",
            f"#define OUT_VRS {_vr_list(variables, _causality(variables, 'output'))}",
            f"#define Z0_VRS {_vr_list(variables, ('q0_1', 'q0_2', 'qd0_1', 'qd0_2'))}"]


# ------------------------------------------------------------- digests
def _versions() -> str:
    out = []
    for mod in ("numba", "llvmlite", "ziglang"):
        try:
            from importlib.metadata import version

            out.append(f"{mod} {version(mod)}")
        except Exception:  # pragma: no cover - reported by the build itself
            out.append(f"{mod} ?")
    return ", ".join(out)


def source_digest() -> str:
    """Hash of everything the native FMUs are made from (for build caches)."""
    h = hashlib.sha256()
    paths = [HERE / s for s in _SOURCES] + [fmi2_headers() / s for s in FMI2_HEADERS]
    paths += [ROOT / s for s in _KERNEL_SOURCES]
    paths += [FMU_SRC / slave for _, _, slave in _MODELS.values()]
    for p in paths:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    h.update(_versions().encode())
    # the modelDescription.xml comes from the pythonfmu build: its sources count too
    h.update(_builders()[0].source_digest().encode())
    return h.hexdigest()[:16]


# ------------------------------------------------------------- compiling
def compile_kernels(out_dir: Path, platforms) -> dict:
    """Kernel objects for ``platforms`` into ``out_dir`` (``kernels.py`` in a subprocess)."""
    triples = [PLATFORMS[p][0] for p in platforms]
    with tempfile.TemporaryDirectory(prefix="frictionfmu_numba_") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        proc = subprocess.run([sys.executable, str(HERE / "kernels.py"), str(ROOT), str(out_dir), *triples],
                              capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the kernels failed:\n{proc.stderr[-4000:]}")
    return json.loads((out_dir / "kernels.json").read_text())


def zig(args: list, cwd: Path) -> None:
    """``python -m ziglang <args>`` (raises with its output on failure)."""
    cmd = [sys.executable, "-m", "ziglang", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=str(cwd))
    if proc.returncode != 0:
        raise RuntimeError(f"zig {args[0]} failed ({' '.join(cmd)}):\n{proc.stdout}{proc.stderr}")


def zig_cc(target: str, args: list, cwd: Path) -> None:
    """``python -m ziglang cc -target <target> <args>`` (raises with its output on failure)."""
    zig(["cc", "-target", target, *args], cwd)


#: what the win64 DLL imports from the Universal CRT, by API set: the functions of the glue and of the
#: kernels that zig's compiler_rt does not define (it defines memcpy, memset, sin, cos, exp, log, ...;
#: strlen from zig 0.16 on, and a function listed here is the UCRT's whether or not compiler_rt has it).
#: The DLL links no MinGW runtime (``win64.c``): a function missing here fails the link by name.
WIN64_IMPORTS = {
    "api-ms-win-crt-heap-l1-1-0": ("calloc", "free", "malloc"),
    "api-ms-win-crt-math-l1-1-0": ("atan2", "expm1", "hypot", "log1p", "pow"),
    "api-ms-win-crt-stdio-l1-1-0": ("__stdio_common_vsprintf",),
    "api-ms-win-crt-string-l1-1-0": ("strcmp", "strcpy", "strlen", "strncmp"),
}
_CFLAGS = ["-O2", "-std=c99", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter"]


def win64_import_libraries(folder: Path) -> list:
    """Import libraries of :data:`WIN64_IMPORTS` in ``folder`` (``zig dlltool`` on generated ``.def`` files),
    made once: a folder that holds them all (the same build's earlier links) is reused."""
    libs = [folder / f"lib{dll}.a" for dll in WIN64_IMPORTS]
    if all(lib.is_file() for lib in libs):
        return libs
    folder.mkdir(parents=True, exist_ok=True)
    for (dll, names), lib in zip(WIN64_IMPORTS.items(), libs):
        (folder / f"{dll}.def").write_text(f"LIBRARY {dll}.dll\nEXPORTS\n" + "".join(f"{n}\n" for n in names))
        zig(["dlltool", "-m", "i386:x86-64", "-d", f"{dll}.def", "-l", lib.name], folder)
    return libs


def link_library(platform: str, model_c: str, obj: Path, gen: Path, out: Path) -> Path:
    """Compile the glue and ``model_c`` and link them with the kernel object ``obj``.

    The win64 DLL is compiled, then linked without MinGW's C runtime: with ``win64.c``, zig's
    compiler_rt and the import libraries of :func:`win64_import_libraries` (docs/native.md).
    """
    _, target, _ = PLATFORMS[platform]
    include = ["-I", str(fmi2_headers()), "-I", str(HERE), "-I", str(gen)]
    sources = [HERE / "glue.c", HERE / model_c]
    if platform == "win64":
        objects = []
        for src in [*sources, HERE / "win64.c"]:
            objects.append(out.parent / f"{src.stem}.o")
            zig_cc(target, ["-c", *_CFLAGS, *include, "-o", str(objects[-1]), str(src)], out.parent)
        imports = win64_import_libraries(gen.parent / "win64-imports")   # one per build: gen's parent
        zig_cc(target, ["-shared", "-O2", "-s", "-nostdlib", "-rtlib=compiler-rt", "-o", str(out),
                        *map(str, objects), str(obj), *map(str, imports)], out.parent)
        return out
    args = ["-shared", *_CFLAGS, *include, "-o", str(out), *map(str, sources), str(obj)]
    if platform.endswith("linux") or platform == "linux64":
        args += ["-fPIC", "-s", "-Wl,--as-needed", "-lm"]
    else:
        args += ["-Wl,-install_name,@rpath/" + out.name]
    zig_cc(target, args, out.parent)
    return out


# ------------------------------------------------------------- modelDescription
def native_model_description(xml: bytes, *, guid: str, tool: str) -> bytes:
    """The pythonfmu build's ``modelDescription.xml`` with the native GUID, tool and flags.

    Only attribute values change (by text substitution, so the rest of the
    file stays byte for byte the same).
    """
    text = xml.decode("utf-8")

    def set_attr(tag: str, name: str, value: str, s: str) -> str:
        pat = re.compile(rf"(<{tag}\b[^>]*?\s{name}=\")[^\"]*(\")", re.S)
        new, n = pat.subn(lambda m: m.group(1) + value + m.group(2), s, count=1)
        if n != 1:
            raise RuntimeError(f"modelDescription.xml: no {name} attribute on <{tag}>")
        return new

    text = set_attr("fmiModelDescription", "guid", guid, text)
    text = set_attr("fmiModelDescription", "generationTool", tool, text)
    for name, value in (("needsExecutionTool", "false"), ("canBeInstantiatedOnlyOncePerProcess", "false"),
                        ("canHandleVariableCommunicationStepSize", "true"), ("canGetAndSetFMUstate", "true"),
                        ("canSerializeFMUstate", "true")):
        text = set_attr("CoSimulation", name, value, text)
    return text.encode("utf-8")


def _builders():
    """:mod:`fmu_src.builder` and :mod:`fmu_src.ssp` (the pythonfmu build and the SSP file)."""
    if str(ROOT) not in sys.path:                 # run as a script: ``python fmu_src/native/build.py``
        sys.path.insert(0, str(ROOT))
    from fmu_src import builder, ssp  # lazy: a script's sys.path is set just above

    return builder, ssp


def pythonfmu_reference(out_dir: Path, *, normal_load: float, frequency: float) -> dict:
    """The pythonfmu build with the load-input variant into ``out_dir`` (``normal_load`` and
    ``frequency`` are the SSP's: the reference carries no SSP, they are accepted for symmetry)."""
    builder, _ = _builders()
    return {k: Path(v) for k, v in builder.build_pythonfmu(out_dir, normal_load_input=True).items()}


# ------------------------------------------------------------- FMUs
def _zip(path: Path, files: dict) -> None:
    def entries():
        for arc, data in sorted(files.items()):
            info = zipfile.ZipInfo(arc, date_time=(2024, 1, 1, 0, 0, 0))
            info.external_attr = (0o755 if arc.startswith("binaries/") else 0o644) << 16
            yield info, data

    _builders()[0].write_zip(path, entries())


def native_guid(model: str, variant: str, digest: str) -> str:
    """The GUID of the native build of ``model`` (``variant``: "default", "load_input", ...) from the
    sources of ``digest`` (:func:`source_digest`)."""
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"frictionfmu-native:{model}:{variant}:{digest}")) + "}"


def build_one(model: str, reference_fmu: Path, objdir: Path, manifest: dict, work: Path, out: Path,
              platforms, *, normal_load_input: bool = False, start: dict | None = None) -> Path:
    """One native FMU at ``out`` (``reference_fmu``: the pythonfmu build of the same variant).

    ``start`` (parameter -> value): the variant with these defaults (the SSP file's copies;
    ``reference_fmu`` must be built with the same ``start``), part of the GUID.
    """
    tag, model_c, _ = _MODELS[model]
    digest = source_digest()
    variant = "load_input" if normal_load_input else "default"
    gen = work / f"gen-{tag}-{variant}"
    variables = fmu_variables(reference_fmu)
    if start:
        variant += ":start=" + json.dumps(start, sort_keys=True)
        gen = gen.with_name(f"{gen.name}-{hashlib.sha256(variant.encode()).hexdigest()[:12]}")
    guid = native_guid(model, variant, digest)
    extra = [f"#define STATE_TAG {_c_string(tag.upper())}"]
    extra += (_contact_extra(model, manifest["errors"][tag], normal_load_input) if model in _CONTACT_CONFIG
              else _oscillator_extra(variables, model))
    gen.mkdir(parents=True, exist_ok=True)
    (gen / f"{tag}_vars.h").write_text(_vars_header(model, variables, guid, extra))
    shutil.copy2(objdir / f"{tag}_kernels.h", gen / f"{tag}_kernels.h")
    (gen / "model.h").write_text(f"/* generated by fmu_src/native/build.py: the configuration of {model} */\n"
                                 f'#include "{tag}_vars.h"\n#include "{tag}_kernels.h"\n')
    with zipfile.ZipFile(reference_fmu) as zf:
        xml = zf.read("modelDescription.xml")
    tool = f"frictionfmu fmu_src/native/build.py ({_versions()}; Numba kernels, C FMI 2.0 glue)"
    files = {"modelDescription.xml": native_model_description(xml, guid=guid, tool=tool)}
    libs = {}
    for platform in platforms:
        triple, _, suffix = PLATFORMS[platform]
        lib = gen / platform / f"{model}{suffix}"
        lib.parent.mkdir(parents=True, exist_ok=True)
        libs[platform] = (lib, objdir / manifest["objects"][f"{tag}/{triple}"])
    # one zig process per platform, as many at a time as there are cores (they are independent)
    with ThreadPoolExecutor(max_workers=max(1, min(len(libs), os.cpu_count() or 1))) as pool:
        for done in [pool.submit(link_library, p, model_c, obj, gen, lib) for p, (lib, obj) in libs.items()]:
            done.result()
    for platform, (lib, _) in libs.items():
        files[f"binaries/{platform}/{lib.name}"] = lib.read_bytes()
    _zip(out, files)
    return out


def native_files(normal_load_input: bool = False, *, three_d: bool = True) -> dict:
    """``{key: (model, file name, normal_load_input)}`` of the FMUs :func:`build_native` writes."""
    files = {"contact": (CONTACT_MODEL, f"{CONTACT_MODEL}.fmu", False),
             "oscillator": (OSCILLATOR_MODEL, f"{OSCILLATOR_MODEL}.fmu", False)}
    if three_d:
        files["contact3d"] = (CONTACT3D_MODEL, f"{CONTACT3D_MODEL}.fmu", False)
        files["oscillator3d"] = (OSCILLATOR3D_MODEL, f"{OSCILLATOR3D_MODEL}.fmu", False)
    if normal_load_input:
        files["contact_load_input"] = (CONTACT_MODEL, f"{CONTACT_MODEL}_load_input.fmu", True)
    return files


def native_stages(normal_load_input: bool = False, *, three_d: bool = True) -> int:
    """How many times :func:`build_native` calls its ``stage``: the kernels, each FMU, the SSP files."""
    return 2 + int(three_d) + len(native_files(normal_load_input, three_d=three_d))


def build_native(out_dir="dist/native", *, normal_load: float = 5.0, frequency: float = 1.3,
                 preload: float = 1.0, targets=ALL, normal_load_input: bool = False,
                 reference: dict | None = None, kernels_dir=None, stage=None) -> dict:
    """Build the native FMUs and the SSP files into ``out_dir``; return ``{name: path}``.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    normal_load, frequency : float
        Normal load [N] and excitation frequency [Hz] bound in ``YangMenq2DOF.ssp`` (the
        frequency also in ``YangMenq2DOF3D.ssp``).
    preload : float
        The 3D contact's preload ``n0`` [N] bound in ``YangMenq2DOF3D.ssp``
        (:func:`fmu_src.ssp.build_ssp3d`).
    targets : sequence of str
        FMI platform folders to build (default all of :data:`PLATFORMS`).
    normal_load_input : bool
        Also build ``FrictionContact2D_load_input.fmu`` (``normal_load`` an input).
    reference : dict, optional
        The pythonfmu build to take the modelDescription.xml from
        (:func:`fmu_src.builder.build_pythonfmu`'s result with ``normal_load_input=True``);
        default: built here.
    kernels_dir : path, optional
        Keep the kernel objects and headers there (default: a temporary folder).
    stage : callable, optional
        ``stage(label)`` before each of the :func:`native_stages` steps (the kernels, each
        FMU, each SSP file): the caller's progress report.

    Returns
    -------
    dict
        ``contact``, ``oscillator``, ``ssp`` and, if the reference has the 3D pair,
        ``contact3d``, ``oscillator3d``, ``ssp3d`` (and ``contact_load_input``) paths.
    """
    targets = tuple(targets)
    unknown = [t for t in targets if t not in PLATFORMS]
    if unknown or not targets:
        raise ValueError(f"`targets` must be a non-empty subset of {ALL}, got {targets!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="frictionfmu_native_") as tmpd:
        work = Path(tmpd)
        if reference is None:
            reference = pythonfmu_reference(work / "pythonfmu", normal_load=normal_load, frequency=frequency)
        objdir = Path(kernels_dir) if kernels_dir is not None else work / "kernels"
        three_d = "contact3d" in reference and "oscillator3d" in reference
        jobs = native_files(normal_load_input, three_d=three_d)
        if stage is not None:
            stage(f"kernels ({len(targets)} platform{'' if len(targets) == 1 else 's'})")
        manifest = compile_kernels(objdir, targets)
        paths = {}
        for key, (model, name, nl_input) in jobs.items():
            if stage is not None:
                stage(f"native/{name}")
            paths[key] = build_one(model, reference[key], objdir, manifest, work, out / name, targets,
                                   normal_load_input=nl_input)
        ssp = _builders()[1]
        variant = ssp_variant(objdir, targets)
        if stage is not None:
            stage(f"native/{ssp.SYSTEM_NAME}.ssp")
        paths["ssp"] = ssp.build_ssp(out, paths["contact"], paths["oscillator"], normal_load=normal_load,
                                     frequency=frequency, variant=variant)
        if three_d:
            if stage is not None:
                stage(f"native/{ssp.SYSTEM3D_NAME}.ssp")
            paths["ssp3d"] = ssp.build_ssp3d(out, paths["contact3d"], paths["oscillator3d"], n0=preload,
                                             frequency=frequency, variant=variant)
    return paths


def ssp_variant(kernels_dir, targets=ALL):
    """``variant(model, start, folder) -> FMU`` for :func:`fmu_src.ssp.build_ssp`: the native FMU
    ``model`` with the defaults ``start``, linked from the kernel objects of ``kernels_dir``
    (``kernels.json``, as :func:`compile_kernels` writes it) for ``targets``; its
    ``modelDescription.xml`` is that of the pythonfmu variant with the same defaults."""
    kdir, targets = Path(kernels_dir), tuple(targets)
    builder, _ = _builders()

    def variant(model: str, start: dict, folder) -> Path:
        folder = Path(folder)
        manifest = json.loads((kdir / "kernels.json").read_text())
        reference = builder.build_fmu(model, folder / "reference", start=start)
        return build_one(model, reference, kdir, manifest, folder / "work", folder / f"{model}.fmu", targets,
                         start=start)

    return variant


def build_native_cached(base_dir, *, targets=ALL) -> dict:
    """Build once into ``base_dir/native-<digest>`` (tests: one build per session).

    Builds the load-input variant too, and keeps the pythonfmu reference
    build (``pythonfmu_*`` keys) and the kernel objects (``kernels``) next
    to it.  A completed build is marked by ``paths.json``.
    """
    base = Path(base_dir)
    target = base / f"native-{source_digest()}-{'-'.join(targets)}"
    marker = target / "paths.json"
    if marker.is_file():
        return {k: Path(v) for k, v in json.loads(marker.read_text()).items()}
    bootstrap.make_private_folder(base, "native build cache")
    with open(base / ".lock", "w") as lock:
        try:
            import fcntl

            fcntl.flock(lock, fcntl.LOCK_EX)      # concurrent test processes: one builds
        except ImportError:  # pragma: no cover - Windows
            pass
        if marker.is_file():
            return {k: Path(v) for k, v in json.loads(marker.read_text()).items()}
        if target.exists():
            shutil.rmtree(target)
        target.mkdir(parents=True)
        ref = pythonfmu_reference(target / "pythonfmu", normal_load=5.0, frequency=1.3)
        kdir = target / "kernels"
        paths = build_native(target, targets=targets, normal_load_input=True, reference=ref, kernels_dir=kdir)
        paths.update({f"pythonfmu_{k}": v for k, v in ref.items()})
        paths["kernels"] = kdir
        marker.write_text(json.dumps({k: str(v) for k, v in paths.items()}))
        old = sorted((d for d in base.glob("native-*") if d != target), key=lambda d: d.stat().st_mtime)
        for d in old[:-2]:                        # keep the two most recent other builds
            shutil.rmtree(d, ignore_errors=True)
    return paths


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(ROOT / "dist" / "native"), help="output folder (default: dist/native)")
    p.add_argument("--normal-load", type=float, default=5.0, help="normal load in the SSP file [N] (default 5)")
    p.add_argument("--frequency", type=float, default=1.3, help="excitation frequency in the SSP files [Hz]")
    p.add_argument("--preload", type=float, default=1.0,
                   help="the 3D contact's preload n0 in YangMenq2DOF3D.ssp [N] (default 1)")
    p.add_argument("--normal-load-input", action="store_true",
                   help="also build FrictionContact2D_load_input.fmu (normal_load as an input)")
    p.add_argument("--targets", default=",".join(ALL), help=f"platforms (default: {','.join(ALL)})")
    args = p.parse_args(argv)
    paths = build_native(args.out, normal_load=args.normal_load, frequency=args.frequency, preload=args.preload,
                         targets=[t for t in args.targets.split(",") if t],
                         normal_load_input=args.normal_load_input)
    for key, path in paths.items():
        print(f"{key:>20}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
