"""Static architecture analysis of the library packages (used by tests/test_architecture.py).

Reads ``contact/``, ``oscillator/`` and ``fmu_src/`` (the library) and the scripts of
``benchmarks/`` and ``scripts/`` with :mod:`ast` (nothing is imported) and reports the import
graph (module level and function-local imports), its cycles, the layer each module belongs to,
file and function sizes, numba decorators outside ``contact/_jit.py`` and private names used
across modules (imported, or read as an attribute of an imported module).  The scripts sit above
the library in the layer map and follow its rules on sizes and private names; the rules on the
library's own structure (cycles, lazy imports, numba, shims) cover the library only.

Run as a script to print the figures quoted in closing notes::

    python tests/_support/arch.py [ROOT]
"""

from __future__ import annotations

import ast
import fnmatch
import sys
from dataclasses import dataclass, field
from pathlib import Path

PACKAGES = ("contact", "oscillator", "fmu_src")
#: Script folders: they use the library as a user does (public names, or the kernel modules)
SCRIPT_DIRS = ("benchmarks", "scripts")

#: Layers, bottom to top: (rank, group, patterns).  An import ``src -> dst`` is allowed when
#: ``rank(dst) < rank(src)`` or both are in the same group.  Package ``__init__`` modules sit at
#: the top of their package.
LAYERS = [
    (0, "contact.base", ["contact._jit", "contact.validation"]),
    (1, "contact.kernels", ["contact._*kernels", "contact.closed_forms"]),
    (2, "contact.elements", ["contact.law", "contact.law3d", "contact.table"]),
    (3, "contact.ellipse", ["contact.ellipse"]),
    (4, "contact.tools", ["contact.plots", "contact.plots3d", "contact.cli_common", "contact.progress"]),
    (5, "contact.cli", ["contact.cli"]),
    (6, "contact", ["contact"]),
    (10, "oscillator.model", ["oscillator.model", "oscillator.model.*"]),
    (11, "oscillator.balance", ["oscillator.balance", "oscillator.balance.*"]),
    (11, "oscillator.timeint", ["oscillator.timeint", "oscillator.timeint.*"]),
    # the FMU adapters and their builds: the slaves use contact and oscillator.model, the
    # co-simulation finds (or builds) FMUs with fmu_src.dist
    (15, "fmu_src.harness", ["fmu_src.native.harness"]),   # test/benchmark harness of the native FMUs
    (11, "fmu_src", ["fmu_src", "fmu_src.*"]),
    (12, "oscillator.cosim", ["oscillator.cosim", "oscillator.cosim.*"]),
    (13, "oscillator.sweep", ["oscillator.sweep", "oscillator.sweep.*"]),
    (14, "oscillator.report", ["oscillator.report", "oscillator.report.*"]),
    (15, "oscillator.cli", ["oscillator.cli", "oscillator.cli.*"]),
    (16, "oscillator", ["oscillator"]),
    # scripts that use the library (nothing in it imports them)
    (20, "benchmarks", ["benchmarks.*"]),
    (20, "scripts", ["scripts.*"]),
]

#: Private modules that other packages may import (the project-internal kernel/validation API).
SHARED_PRIVATE_MODULES = ("contact._jit", "*._*kernels")

MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 120
SHIM_MARKER = "TRANSITIONAL SHIM"


@dataclass
class Import:
    src: str
    dst: str
    line: int
    local: bool            # inside a function
    names: tuple = ()      # names imported from dst (``from dst import a, b``)
    lazy_marked: bool = False


@dataclass
class Tree:
    root: Path
    modules: dict = field(default_factory=dict)     # name -> Path
    imports: list = field(default_factory=list)
    sources: dict = field(default_factory=dict)     # name -> text


def module_name(root: Path, path: Path) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def scan(root: Path | str, dirs=PACKAGES + SCRIPT_DIRS) -> Tree:
    root = Path(root)
    tree = Tree(root)
    for pkg in dirs:
        for path in sorted((root / pkg).rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            name = module_name(root, path)
            tree.modules[name] = path
            tree.sources[name] = path.read_text(encoding="utf-8")
    for name, text in tree.sources.items():
        tree.imports.extend(_imports(tree, name, text))
    return tree


def is_library(name: str) -> bool:
    return name.split(".")[0] in PACKAGES


def _is_package(tree: Tree, name: str) -> bool:
    return tree.modules.get(name, Path("x")).name == "__init__.py"


def _resolve(tree: Tree, src: str, module: str | None, level: int) -> str:
    if level == 0:
        return module or ""
    base = src.split(".")
    if not _is_package(tree, src):
        base = base[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _imports(tree: Tree, src: str, text: str) -> list:
    lines = text.splitlines()
    out = []
    mod = ast.parse(text)
    local_nodes = set()
    for node in ast.walk(mod):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for sub in ast.walk(node):
                if isinstance(sub, (ast.Import, ast.ImportFrom)):
                    local_nodes.add(id(sub))
    for node in ast.walk(mod):
        if not isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        local = id(node) in local_nodes
        marked = "# lazy" in lines[node.lineno - 1]
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] in PACKAGES:
                    out.append(Import(src, _known(tree, a.name), node.lineno, local, (), marked))
            continue
        target = _resolve(tree, src, node.module, node.level)
        if target.split(".")[0] not in PACKAGES:
            continue
        if node.level and _known(tree, target) != target:
            continue        # a relative import of what exists only inside a built FMU (fmi_common)
        plain = []
        for a in node.names:
            sub = f"{target}.{a.name}"
            if sub in tree.modules:
                out.append(Import(src, sub, node.lineno, local, (), marked))
            else:
                plain.append(a.name)
        if plain:
            out.append(Import(src, _known(tree, target), node.lineno, local, tuple(plain), marked))
    return out


def _known(tree: Tree, name: str) -> str:
    while name and name not in tree.modules:
        name = name.rpartition(".")[0]
    return name


def layer(name: str):
    for rank, group, patterns in LAYERS:
        if any(fnmatch.fnmatchcase(name, p) for p in patterns):
            return rank, group
    return None


def graph(tree: Tree) -> dict:
    g = {m: set() for m in tree.modules}
    for imp in tree.imports:
        if imp.dst in g and imp.dst != imp.src:
            g[imp.src].add(imp.dst)
    return g


def cycles(tree: Tree) -> list:
    """Strongly connected components with more than one module (Tarjan)."""
    g = graph(tree)
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(max(10000, sys.getrecursionlimit()))
    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def _is_ancestor(pkg: str, mod: str) -> bool:
    return mod.startswith(pkg + ".")


def layer_violations(tree: Tree) -> list:
    bad = []
    for imp in tree.imports:
        if imp.dst == imp.src or imp.dst not in tree.modules:
            continue
        ls, ld = layer(imp.src), layer(imp.dst)
        if ls is None or ld is None:
            continue  # reported by unplaced()
        if _is_ancestor(imp.dst, imp.src) and _is_package(tree, imp.dst) and ls[1] == ld[1]:
            bad.append(f"{imp.src}:{imp.line} imports its own package __init__ {imp.dst}")
            continue
        if ld[0] < ls[0] or ld[1] == ls[1]:
            continue
        bad.append(f"{imp.src}:{imp.line} -> {imp.dst} (layer {ls[1]} may not import {ld[1]})")
    return bad


def unplaced(tree: Tree) -> list:
    return sorted(m for m in tree.modules if layer(m) is None)


def shims(tree: Tree) -> list:
    return sorted(m for m, t in tree.sources.items() if is_library(m) and SHIM_MARKER in t[:400])


def private_imports(tree: Tree) -> list:
    bad = []
    for imp in tree.imports:
        for n in imp.names:
            if n.startswith("_") and not n.startswith("__"):
                bad.append(f"{imp.src}:{imp.line} imports private name {n} from {imp.dst}")
        if imp.names:
            continue
        last = imp.dst.rpartition(".")[2]
        if last.startswith("_") and not last.startswith("__"):
            same_pkg = imp.src.startswith(imp.dst.rpartition(".")[0] + ".")
            shared = any(fnmatch.fnmatchcase(imp.dst, p) for p in SHARED_PRIVATE_MODULES)
            if not (same_pkg or shared):
                bad.append(f"{imp.src}:{imp.line} imports private module {imp.dst}")
    return bad


def _module_aliases(tree: Tree, mod: ast.Module, src: str) -> dict:
    """Local name -> our module, for every ``import m [as x]`` and ``from p import m [as x]``."""
    out = {}
    for node in ast.walk(mod):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in tree.modules:
                    out[a.asname or a.name.split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(tree, src, node.module, node.level)
            for a in node.names:
                if f"{target}.{a.name}" in tree.modules:
                    out[a.asname or a.name] = f"{target}.{a.name}"
    return out


def private_attributes(tree: Tree) -> list:
    """``m._name`` where ``m`` is another of our modules, imported (``from contact import ellipse
    as E; E._solve``): a private name used across modules as surely as an imported one."""
    bad = []
    for src, text in tree.sources.items():
        mod = ast.parse(text)
        aliases = _module_aliases(tree, mod, src)
        for node in ast.walk(mod):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                    and node.value.id in aliases and aliases[node.value.id] != src \
                    and node.attr.startswith("_") and not node.attr.startswith("__"):
                bad.append(f"{src}:{node.lineno} uses private name {node.attr} of {aliases[node.value.id]}")
    return bad


def unmarked_local_imports(tree: Tree) -> list:
    return [f"{i.src}:{i.line} function-local import of {i.dst} without '# lazy: reason'"
            for i in tree.imports if i.local and not i.lazy_marked and is_library(i.src)]


def local_import_count(tree: Tree) -> tuple[int, int]:
    """(function-local imports of anything, of our own modules), counted per statement."""
    total = own = 0
    for name, text in tree.sources.items():
        mod = ast.parse(text)
        for node in ast.walk(mod):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for sub in ast.walk(node):
                    if isinstance(sub, (ast.Import, ast.ImportFrom)):
                        total += 1
                        if isinstance(sub, ast.ImportFrom):
                            tgt = _resolve(tree, name, sub.module, sub.level)
                        else:
                            tgt = sub.names[0].name
                        own += tgt.split(".")[0] in PACKAGES
    return total, own


def file_sizes(root: Path | str, dirs=PACKAGES + SCRIPT_DIRS) -> list:
    root = Path(root)
    out = []
    for d in dirs:
        for p in sorted((root / d).rglob("*.py")):
            if "__pycache__" not in p.parts:
                out.append((len(p.read_text(encoding="utf-8").splitlines()), str(p.relative_to(root))))
    return sorted(out, reverse=True)


def function_sizes(root: Path | str, dirs=PACKAGES) -> list:
    """(lines, 'path:line name') of every function, largest first (nested functions included)."""
    root = Path(root)
    out = []
    for d in dirs:
        for p in sorted((root / d).rglob("*.py")):
            if "__pycache__" in p.parts:
                continue
            for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    n = node.end_lineno - node.lineno + 1
                    out.append((n, f"{p.relative_to(root)}:{node.lineno} {node.name}"))
    return sorted(out, reverse=True)


def numba_outside_jit(tree: Tree) -> list:
    bad = []
    for name, text in tree.sources.items():
        if name == "contact._jit" or not is_library(name):
            continue
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ImportFrom) and node.module == "numba":
                names = {a.name for a in node.names}
                if names & {"njit", "jit", "vectorize", "guvectorize"}:
                    bad.append(f"{name}:{node.lineno} imports {sorted(names)} from numba")
            elif isinstance(node, ast.Attribute) and node.attr in ("njit", "jit") \
                    and isinstance(node.value, ast.Name) and node.value.id in ("numba", "nb"):
                bad.append(f"{name}:{node.lineno} uses numba.{node.attr}")
    return bad


def ground_mentions_top(tree: Tree) -> list:
    """String constants in contact/ code (not docstrings) naming oscillator modules."""
    bad = []
    for name, text in tree.sources.items():
        if not name.startswith("contact"):
            continue
        mod = ast.parse(text)
        docs = set()
        for node in ast.walk(mod):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                body = getattr(node, "body", [])
                if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                    docs.add(id(body[0].value))
        for node in ast.walk(mod):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs \
                    and node.value.startswith("oscillator"):
                bad.append(f"{name}:{node.lineno} names {node.value!r}")
    return bad


def main(argv=None) -> None:
    root = Path((argv or sys.argv[1:] or ["."])[0]).resolve()
    tree = scan(root)
    print(f"root: {root}")
    print("10 largest files (library, benchmarks/, scripts/):")
    for n, p in file_sizes(root)[:10]:
        print(f"  {n:5d}  {p}")
    big = [f for f in function_sizes(root) if f[0] > MAX_FUNCTION_LINES]
    print(f"functions over {MAX_FUNCTION_LINES} lines: {len(big)}")
    for n, f in big[:10]:
        print(f"  {n:5d}  {f}")
    cyc = cycles(tree)
    print(f"import cycles: {len(cyc)}")
    for c in cyc:
        print("  " + " <-> ".join(c))
    total, own = local_import_count(tree)
    print(f"function-local imports: {total} ({own} of our own modules)")
    print(f"layer violations: {len(layer_violations(tree))}, unplaced modules: {len(unplaced(tree))}, "
          f"shims: {len(shims(tree))}, private imports: {len(private_imports(tree))}, "
          f"private attributes: {len(private_attributes(tree))}, "
          f"numba outside _jit: {len(numba_outside_jit(tree))}, "
          f"contact naming oscillator: {len(ground_mentions_top(tree))}")


if __name__ == "__main__":
    main()
