"""The example model files as package data (``oscillator.model.examples``; issue 19: the report
looked for ``table1_3d.json`` in the source tree, which no installed package has)."""

from __future__ import annotations

import pytest

from contact import FrictionInputError
from oscillator.model import ModalSystem, example_names, example_path
from oscillator.model.examples import EXAMPLES_DIR


def test_every_example_is_package_data_and_loads():
    names = example_names()
    assert {"table1.json", "table1_3d.json", "table1_3d_modes.csv", "two_contacts.json"} <= set(names)
    for n in names:
        p = example_path(n)
        assert p.is_file() and p.parent == EXAMPLES_DIR
        # inside the package, not the checkout's docs/ (which an installed package has not)
        assert "docs" not in p.relative_to(EXAMPLES_DIR.parents[2]).parts
        if n.endswith(".json"):
            ModalSystem.from_file(p)                   # a model (its CSV mode table beside it)
    s = ModalSystem.from_file(example_path("table1_3d.json"))
    assert s.contacts[0].is_3d and s.contacts[0].kn == 40.0 and s.contacts[0].n0 == 1.0


def test_the_report_reads_the_packaged_benchmark():
    from oscillator.report.normal_load import MODEL

    assert MODEL == example_path("table1_3d.json") and MODEL.is_file()


@pytest.mark.parametrize("bad", ["nope.json", "../system.py", "example_files/table1.json", "", None, 3])
def test_unknown_names_are_refused(bad):
    with pytest.raises(FrictionInputError, match="`name` must be one of the example files"):
        example_path(bad)


def test_pyproject_ships_them():
    """The wheel's package data (tests/test_install.py checks the installed files)."""
    import tomllib

    root = EXAMPLES_DIR.parents[2]
    data = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert {"example_files/*.json", "example_files/*.csv"} <= set(data["oscillator.model"])


def test_the_docs_script_reads_the_packaged_model():
    """``docs/examples/table1_3d_frf.py`` (a script of the checkout) loads the packaged benchmark
    and still runs (a tiny case: 2 frequencies, H = 3, no time integration)."""
    import runpy

    root = EXAMPLES_DIR.parents[2]
    mod = runpy.run_path(str(root / "docs" / "examples" / "table1_3d_frf.py"))
    assert mod["MODEL"] == str(example_path("table1_3d.json"))
    res = mod["frfs"](preloads=(1.0,), freqs_hz=[1.0, 1.02], harmonics=3, samples=64, ti_points=0)
    assert set(res) == {1.0} and res[1.0]["peak_amp_x"] > 0 and res[1.0]["ti"] == []
