"""Which library files an FMU ships: the import closure of its slave (used by ``build_fmu.py``).

Build-time only (like ``elfpatch.py``; never shipped).  A slave module
(``fmu_src/<model>.py``) imports the library modules it uses as ordinary
absolute imports (``from contact.law import Contact2D``).  The FMU ships
exactly those modules and, transitively, every module of the libraries
(:data:`LIBRARIES`) that they import, found with :mod:`ast`: absolute and
relative imports, at module level or inside functions (imports under
``if TYPE_CHECKING:`` never run and are skipped).  The packages on the way
get minimal ``__init__.py`` files, not the real ones (which import the
whole library), so a module may not import a name from a package's
``__init__``: it must import it from the module that defines it.  Moving a
module (or splitting one) changes what is shipped with no edit here.

Beside the library modules the FMU ships the ``fmu_src/`` modules that run
inside it (:func:`infrastructure`: those the slave imports, ``fmi_common``
and its slave base class, and what they import of ``fmu_src/``), as
top-level modules of its private package; their imports of the libraries
are followed too.

The shipped copies have their absolute imports of the libraries (and, in
the slave, of ``fmi_common``, the other ``fmu_src/`` modules it imports and
``pythonfmu``) rewritten into the FMU's private package by
:func:`rewrite_imports`; relative imports need nothing.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path
from typing import Dict, Iterator, Tuple

__all__ = ["LIBRARIES", "ShippingError", "library_closure", "package_inits", "rewrite_imports",
           "module_file", "imported_modules", "infrastructure"]

#: the project's library packages whose modules an FMU may ship
LIBRARIES = ("contact", "oscillator")

_MINIMAL_INIT = '"""{doc} (private copy shipped inside a frictionfmu FMU)."""\n'


class ShippingError(RuntimeError):
    """A slave or library module whose imports cannot be shipped (the message says where)."""


def module_file(root: Path, name: str) -> Path | None:
    """Source file of module ``name`` (``a.b`` -> ``root/a/b.py`` or ``root/a/b/__init__.py``)."""
    base = Path(root).joinpath(*name.split("."))
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    return None


def _runtime_nodes(node: ast.AST) -> Iterator[ast.AST]:
    """Every node below ``node`` except the bodies of ``if TYPE_CHECKING:`` blocks."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and _is_type_checking(child.test):
            for other in child.orelse:
                yield other
                yield from _runtime_nodes(other)
            continue
        yield child
        yield from _runtime_nodes(child)


def _is_type_checking(test: ast.AST) -> bool:
    return ((isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
            or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _absolute(name: str, is_package: bool, node: ast.ImportFrom, where: str) -> str:
    """The absolute module of ``from <node.level dots><node.module> import ...`` in ``name``."""
    if not node.level:
        return node.module or ""
    parts = name.split(".") if is_package else name.split(".")[:-1]
    if node.level - 1 >= len(parts):
        raise ShippingError(f"{where}: relative import beyond the top-level package")
    base = parts[:len(parts) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imported_modules(root: Path, path: Path, name: str) -> Dict[str, str]:
    """Library modules imported anywhere in ``path`` (module ``name``; ``""`` for a slave).

    Returns ``{module: "file:line"}``.  Raises :class:`ShippingError` for an
    import of a name from a library package's ``__init__`` or of a module
    that does not exist.
    """
    tree = ast.parse(Path(path).read_text(encoding="utf-8"), str(path))
    is_package = Path(path).name == "__init__.py"
    found: Dict[str, str] = {}
    for node in _runtime_nodes(tree):
        where = f"{path}:{getattr(node, 'lineno', 0)}"
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = _absolute(name, is_package, node, where)
            if mod.split(".")[0] not in LIBRARIES:
                continue
            targets = []
            for a in node.names:
                sub = f"{mod}.{a.name}"
                targets.append(sub if a.name != "*" and module_file(root, sub) else mod)
        else:
            continue
        for target in targets:
            if target.split(".")[0] not in LIBRARIES:
                continue
            path_of = module_file(root, target)
            if path_of is None:
                raise ShippingError(f"{where}: imports {target!r}, which does not exist under {root}")
            if path_of.name == "__init__.py":
                raise ShippingError(
                    f"{where}: imports from the package {target!r} (its __init__ is not shipped); "
                    f"import from the module that defines the name")
            found.setdefault(target, where)
    return found


#: the module name under which :func:`imported_modules` reads an ``fmu_src/`` module the FMU ships
#: (a top-level module of the private package: its relative imports stay inside the package)
_IN_PACKAGE = "_private_package.{}"


def _fmu_src_imports(root: Path, path: Path) -> Iterator[str]:
    """The ``fmu_src/`` modules ``path`` imports: ``import x``, ``from x import`` or ``from .x import``."""
    for node in _runtime_nodes(ast.parse(Path(path).read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level <= 1 and node.module:
            names = [node.module]
        else:
            continue
        for name in names:
            if "." not in name and (Path(root) / "fmu_src" / f"{name}.py").is_file():
                yield name


def infrastructure(root: Path, slave: Path) -> Dict[str, Path]:
    """``{name: file}`` of the ``fmu_src/`` modules the FMU of ``slave`` ships, sorted by name.

    Every module ``fmu_src/<name>.py`` that the slave imports as a top-level
    module (``from fmi_common import ...``) and, transitively, those that
    these import (relatively inside the package: ``from .fmi_common import
    ...``).
    """
    todo = list(_fmu_src_imports(root, slave))
    seen: Dict[str, Path] = {}
    while todo:
        name = todo.pop()
        if name not in seen:
            seen[name] = Path(root) / "fmu_src" / f"{name}.py"
            todo.extend(_fmu_src_imports(root, seen[name]))
    return dict(sorted(seen.items()))


def library_closure(root: Path, slave: Path) -> Dict[str, Path]:
    """``{module: file}`` of every library module the slave ``slave`` needs, sorted by name
    (its imports and those of the ``fmu_src/`` modules it ships, :func:`infrastructure`)."""
    todo = list(imported_modules(root, slave, "").items())
    for name, path in infrastructure(root, slave).items():
        todo.extend(imported_modules(root, path, _IN_PACKAGE.format(name)).items())
    seen: Dict[str, Path] = {}
    while todo:
        name, _ = todo.pop()
        if name in seen:
            continue
        seen[name] = module_file(root, name)
        todo.extend((m, w) for m, w in imported_modules(root, seen[name], name).items() if m not in seen)
    return dict(sorted(seen.items()))


def package_inits(modules) -> Dict[str, str]:
    """Minimal ``__init__.py`` (relative path -> text) of every package on the way to ``modules``."""
    inits = {}
    for name in modules:
        parts = name.split(".")[:-1]
        for i in range(1, len(parts) + 1):
            pkg = ".".join(parts[:i])
            inits["/".join(parts[:i]) + "/__init__.py"] = _MINIMAL_INIT.format(doc=f"Package {pkg}")
    return inits


def rewrite_imports(text: str, pkg: str, path: str, tops: Tuple[str, ...] = LIBRARIES) -> str:
    """Point absolute ``from <top>... import`` statements of ``tops`` into the package ``pkg``."""
    alt = "|".join(re.escape(t) for t in tops)
    out = re.sub(rf"^(\s*)from ({alt})(\.| )", rf"\1from {pkg}.\2\3", text, flags=re.M)
    if re.search(rf"^\s*import ({alt})\b", out, re.M):
        raise ShippingError(f"{path}: a plain `import {'/'.join(tops)}` cannot be shipped; "
                            f"use `from ... import ...`")
    return out
