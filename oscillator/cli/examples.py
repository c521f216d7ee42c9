"""``frictionfmu examples``: write the example model files into a folder.

Added to the console script by :func:`register` (see :mod:`oscillator.cli`).  The files are the
package's own (:func:`oscillator.model.example_path`), so the commands of the docs work from an
installed package in any folder::

    frictionfmu examples --out examples/
    frictionfmu frf --model examples/table1_3d.json --normal-load 0.5 1 2 4 --validate

Every file is written atomically (a temporary file in ``--out``, then :func:`os.replace`).
Existing files are not overwritten unless ``--force``: then nothing is written and the command
exits 2 naming them, as it does for an ``--out`` that is an existing file, cannot be created or
written into, or whose name UTF-8 cannot encode.
"""

from __future__ import annotations

import os
from pathlib import Path

from contact import FrictionInputError
from contact.cli_common import atomic_write

from ..model.examples import example_names, example_path
from ..report.csvfile import check_folder_name
from .common import subcommand

__all__ = ["register", "write_examples"]


def _check_out(out) -> Path:
    text = os.fspath(out)
    check_folder_name(text, "--out")
    if not text:
        raise FrictionInputError("`--out` must be a folder name, got ''")
    d = Path(text)
    if d.exists() and not d.is_dir():
        raise FrictionInputError(f"`--out` must be a folder, got the existing file {text!r}")
    return d


def write_examples(out, force: bool = False) -> list:
    """Copy every example model file into the folder ``out`` (created if missing).

    Parameters
    ----------
    out : path
        Destination folder.
    force : bool
        Overwrite files of the same name (default: refuse, writing nothing).

    Returns
    -------
    list of str
        The files written, in the order of :func:`oscillator.model.example_names`.

    Raises
    ------
    contact.FrictionInputError
        Naming ``--out``: an existing file, a folder that cannot be created or written into,
        a name UTF-8 cannot encode, or files that exist already (without ``force``).
    """
    d = _check_out(out)
    names = example_names()
    there = [n for n in names if (d / n).exists()]
    if there and not force:
        raise FrictionInputError(f"`--out` {str(d)!r} already holds {', '.join(there)}: "
                                 "use --force to overwrite them")
    written = []
    try:
        d.mkdir(parents=True, exist_ok=True)
        for n in names:
            data = example_path(n).read_bytes()
            with atomic_write(d / n, "wb") as fh:
                fh.write(data)
            written.append(str(d / n))
    except OSError as exc:
        raise FrictionInputError(f"`--out` could not be written: {str(exc.filename or d)!r}: "
                                 f"{exc.strerror or exc}") from None
    return written


def _cmd_examples(args) -> dict:
    files = write_examples(args.out, force=args.force)
    return {"out": str(args.out), "files": files, "success": True,
            "message": f"{len(files)} example files written into {args.out}"}


def _fmt(p: dict) -> str:
    model = os.path.join(p["out"], "table1_3d.json")
    return "\n".join([*(f"  {f}" for f in p["files"]), p["message"],
                      f"e.g. frictionfmu frf --model {model} --normal-load 0.5 1 2 4 --validate"])


@subcommand("examples", handler=_cmd_examples, format_text=_fmt,
            help="write the example model files (table1_3d.json, ...) into a folder")
def register(p) -> None:
    """Write the example model files of the docs (JSON models and CSV mode tables; format: docs/mhb.md)
    into a folder, e.g. `frictionfmu examples --out examples/`, then `frictionfmu frf --model
    examples/table1_3d.json ...`. They come with the installed package."""
    p.add_argument("--out", default="examples", metavar="DIR",
                   help="folder to write into, created if missing (default examples/)")
    p.add_argument("--force", action="store_true", help="overwrite example files already in DIR")
