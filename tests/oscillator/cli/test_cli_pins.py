"""The oscillator subcommands of ``frictionfmu`` as they were before the issue-10 refactor.

``cli_pins.json`` was written by the pristine checkout: the list of subcommands, every option
of ``frf, timeint, optimum, cosim, reproduce, sweep`` (flags, dest, default, nargs, choices,
required, help, metavar), and for one small run of each computing subcommand its exit code, the
key structure of its ``--json`` object and its text output with every number masked.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import pytest

from _support.fmu import fmus  # noqa: F401 (session fixture)
from oscillator.cli import build_parser, main

PINS = json.loads(Path(__file__).with_name("cli_pins.json").read_text(encoding="utf-8"))
NUM = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _keys(d):
    if isinstance(d, dict):
        return {k: _keys(v) for k, v in d.items()}
    if isinstance(d, list) and d and isinstance(d[0], dict):
        return [_keys(d[0])]
    return None


def _subparsers(parser):
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


def test_subcommands():
    assert list(_subparsers(build_parser())) == PINS["commands"]


@pytest.mark.parametrize("name", sorted(PINS["options"]))
def test_options(name):
    p = _subparsers(build_parser())[name]
    got = [[a.option_strings, a.dest, repr(a.default), repr(a.nargs), repr(a.choices), a.required,
            a.help, repr(a.metavar)] for a in p._actions if not isinstance(a, argparse._HelpAction)]
    assert got == PINS["options"][name]


CASES = {
    "frf": ["frf", "--normal-load", "5", "stuck", "--fmin", "1.3", "--fmax", "1.4", "--step", "0.01",
            "--provider", "exact", "--validate", "--validate-step", "0.05"],
    "frf_mhb": ["frf", "--normal-load", "5", "--fmin", "1.3", "--fmax", "1.32", "--step", "0.01",
                "--harmonics", "3", "--samples", "64", "--validate", "--validate-step", "0.05"],
    "timeint": ["timeint", "--normal-load", "5", "--freq", "1.3"],
    "cosim": ["cosim", "--normal-load", "5", "--freq", "1.3", "--compare", "--contact-fmu",
              "<FMU>/FrictionContact2D.fmu", "--oscillator-fmu", "<FMU>/ModalOscillator2DOF.fmu"],
    "sweep": ["sweep", "--normal-load", "1", "stuck", "--freq", "1.2", "--kind", "timeint", "--serial",
              "--out", "<TMP>/s.csv"],
    "optimum": ["optimum", "--fmin", "0.9", "--fmax", "1.5", "--step", "0.02", "--bounds", "1", "4",
                "--n-scan", "3", "--xtol", "0.1", "--provider", "exact"],
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_json_keys_and_text(name, capsys, tmp_path, request):
    fmu = str(request.getfixturevalue("fmus")["contact"].parent) if name == "cosim" else "<FMU>"
    argv = [a.replace("<FMU>", fmu).replace("<TMP>", str(tmp_path)) for a in CASES[name]]
    pin = PINS[name]
    rc = main(argv + ["--json"])
    out = capsys.readouterr().out
    assert rc == pin["rc"]
    assert _keys(json.loads(out)) == pin["keys"]
    rc = main(argv + (["--overwrite"] if name == "sweep" else []))   # its journal has rows now
    out = capsys.readouterr().out.replace(str(tmp_path), "<TMP>").replace(fmu, "<FMU>")
    assert rc == pin["rc"]
    assert [NUM.sub("#", ln) for ln in out.splitlines()] == pin["text"]
