"""The example model files shipped inside the package (package data, ``example_files/``).

They are the models the documentation and the report use (``table1_3d.json``: the 3D-contact
benchmark of the report's section "Variable normal load and separation"; ``table1.json``,
``two_contacts.json``, ...; format: ``docs/mhb.md``).  Being package data, they are there in an
installed package as in a source checkout: :func:`example_path` names one,
``ModalSystem.from_file(example_path("table1_3d.json"))`` loads it, and
``frictionfmu examples --out DIR`` copies them all into ``DIR`` for the commands of the docs
(``--model DIR/table1_3d.json``).  A JSON model may name a CSV mode table beside it
(``"modes": "table1_3d_modes.csv"``): the files are always copied together.
"""

from __future__ import annotations

from pathlib import Path
from typing import List

from contact import FrictionInputError

__all__ = ["EXAMPLES_DIR", "example_names", "example_path"]

#: The folder of the example model files inside the installed package.
EXAMPLES_DIR = Path(__file__).resolve().parent / "example_files"


def example_names() -> List[str]:
    """The file names of the example models (``.json`` models and ``.csv`` mode tables), sorted."""
    return sorted(p.name for p in EXAMPLES_DIR.iterdir() if p.is_file() and p.suffix in (".json", ".csv"))


def example_path(name: str) -> Path:
    """The path of the example model file ``name`` (e.g. ``"table1_3d.json"``) in the package.

    Parameters
    ----------
    name : str
        One of :func:`example_names` (a bare file name, no folder).

    Returns
    -------
    pathlib.Path
        An existing file (readable by :meth:`oscillator.ModalSystem.from_file`).

    Raises
    ------
    contact.FrictionInputError
        ``name`` is not one of the example files.
    """
    names = example_names()
    if not isinstance(name, str) or name not in names:
        raise FrictionInputError(f"`name` must be one of the example files {', '.join(names)}, got {name!r}")
    return EXAMPLES_DIR / name
