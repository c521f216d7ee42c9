"""The layering and size rules of docs/DEVELOPING.md, checked statically (tests/_support/arch.py).

Each test names the rule it enforces; the failure message lists every offending place.  The
library is ``contact/``, ``oscillator/`` and ``fmu_src/``; the scripts of ``benchmarks/`` and
``scripts/`` sit above it in the layer map and follow its rules on file sizes and private names.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from _support import arch

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tree():
    return arch.scan(ROOT)


def _fail_if(items, what):
    if items:
        pytest.fail(f"{len(items)} {what}:\n  " + "\n  ".join(map(str, items)))


def test_no_import_cycles(tree):
    """No import cycle anywhere, function-local imports included."""
    _fail_if([" <-> ".join(c) for c in arch.cycles(tree)], "import cycles")


def test_every_module_has_a_layer(tree):
    """Every library module belongs to one of the layers in docs/DEVELOPING.md."""
    _fail_if(arch.unplaced(tree), "modules outside the layer map")


def test_imports_go_downward(tree):
    """A module imports only its own layer or below (balance and timeint are siblings)."""
    _fail_if(arch.layer_violations(tree), "upward or sideways imports")


def test_ground_layer_does_not_name_the_top(tree):
    """contact/ knows nothing of oscillator/, not even by a module name in a string."""
    _fail_if(arch.ground_mentions_top(tree), "references to oscillator in contact/")


def test_no_transitional_shims(tree):
    """Old module paths are gone; nothing re-exports a moved module."""
    _fail_if(arch.shims(tree), "transitional shims")


def test_no_private_names_across_modules(tree):
    """No `_name` is imported from another module or read as an attribute of an imported module
    (`E._solve`); private modules only within their package (except contact._jit and the
    *_kernels modules)."""
    _fail_if(arch.private_imports(tree) + arch.private_attributes(tree), "private names used across modules")


def test_function_local_imports_are_justified(tree):
    """A function-local import of our own modules carries a `# lazy: reason` comment."""
    _fail_if(arch.unmarked_local_imports(tree), "unjustified function-local imports")


def test_numba_configured_in_one_place(tree):
    """Every njit decorator comes from contact/_jit.py."""
    _fail_if(arch.numba_outside_jit(tree), "numba decorators outside contact/_jit.py")


def test_file_sizes():
    """No file of the library, benchmarks/ or scripts/ over 600 lines."""
    _fail_if([f"{p}: {n} lines" for n, p in arch.file_sizes(ROOT) if n > arch.MAX_FILE_LINES],
             f"files over {arch.MAX_FILE_LINES} lines")


def test_function_sizes():
    """No library function (kernels included, fmu_src too) over 120 lines."""
    _fail_if([f"{f}: {n} lines" for n, f in arch.function_sizes(ROOT) if n > arch.MAX_FUNCTION_LINES],
             f"functions over {arch.MAX_FUNCTION_LINES} lines")


def test_analysis_sees_a_known_cycle(tmp_path):
    """The checker itself: a two-module cycle and an upward import are found."""
    pkg = tmp_path / "contact"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "law.py").write_text("from .table import x\n")
    (pkg / "table.py").write_text("def f():\n    from .law import y\n")
    (pkg / "_jit.py").write_text("from .law import z\n")
    (tmp_path / "oscillator").mkdir()
    (tmp_path / "oscillator" / "__init__.py").write_text("")
    t = arch.scan(tmp_path)
    assert arch.cycles(t) == [["contact.law", "contact.table"]]
    assert any("contact._jit" in v for v in arch.layer_violations(t))
    assert arch.unmarked_local_imports(t) == [
        "contact.table:2 function-local import of contact.law without '# lazy: reason'"]


def test_analysis_sees_private_names_of_scripts(tmp_path):
    """The checker itself: a script reading a private name of a library module, imported or as an
    attribute, is found; its public names and the kernel modules are not."""
    pkg = tmp_path / "contact"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "ellipse.py").write_text("def _solve():\n    pass\ndef solve():\n    pass\n")
    (pkg / "_ellipse_kernels.py").write_text("def step():\n    pass\n")
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "benchmarks" / "bench_x.py").write_text(
        "from contact import ellipse as E\nfrom contact.ellipse import _solve\n"
        "from contact import _ellipse_kernels\nE._solve()\nE.solve()\n_ellipse_kernels.step()\n")
    t = arch.scan(tmp_path)
    assert arch.private_imports(t) == ["benchmarks.bench_x:2 imports private name _solve from contact.ellipse"]
    assert arch.private_attributes(t) == ["benchmarks.bench_x:4 uses private name _solve of contact.ellipse"]
    assert arch.layer("benchmarks.bench_x")[1] == "benchmarks" and arch.layer_violations(t) == []
