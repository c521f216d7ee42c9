"""What users of ``frictionfmu`` rely on: its subcommands, options and ``--json`` keys stay; every
option is explained in ``--help`` (units, defaults) and in the documentation.

``cli_pins.json`` records, at e02c0aa, the subcommands, every option string with its choices and
the positional arguments of each subcommand (a script that passes them breaks if one disappears
or is renamed), and the keys of the ``--json`` object of one small run per computing subcommand
(scripts read them).  Only what existed must still exist: a new option or key needs no update
here.  The help texts themselves are not pinned: they are checked by rules.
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
ROOT = Path(__file__).resolve().parents[3]
NUM = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
#: argument types whose values carry a unit (a load [N], a frequency [Hz], a stiffness [N/m]...)
PHYSICAL = {"parse_real", "parse_stiffness", "parse_normal_load"}



def _subparsers(parser):
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


SUB = _subparsers(build_parser())


def _options(name):
    return [a for a in SUB[name]._actions if a.option_strings and not isinstance(a, argparse._HelpAction)]


def test_subcommands_stay():
    assert [c for c in PINS["commands"] if c not in SUB] == []


@pytest.mark.parametrize("name", sorted(PINS["options"]))
def test_options_and_choices_stay(name):
    """Every option string of e02c0aa still parses, with at least its choices; the positional
    arguments keep their order."""
    got = {o: a for a in _options(name) for o in a.option_strings}
    assert [o for o in PINS["options"][name] if o not in got] == []
    for o, choices in PINS["options"][name].items():
        if choices is not None:
            assert set(choices) <= set(got[o].choices), (name, o)
    assert [a.dest for a in SUB[name]._actions if not a.option_strings] == PINS["positionals"][name]


@pytest.mark.parametrize("name", sorted(SUB))
def test_help_explains_every_option(name):
    """Every option has a help text; one that takes a physical value names its unit in brackets
    ([N], [Hz], [m], [N/m], [1] ...); one with a default says it (the word or the value)."""
    bad = []
    for a in _options(name):
        opt = a.option_strings[-1]
        h = a.help or ""
        if not h.strip() or h == argparse.SUPPRESS:
            bad.append(f"{opt}: no help")
            continue
        if getattr(a.type, "__name__", "") in PHYSICAL and not re.search(r"\[[^\]]+\]", h):
            bad.append(f"{opt}: no unit in {h!r}")
        if a.default not in (None, False, argparse.SUPPRESS) and "default" not in h and str(a.default) not in h:
            bad.append(f"{opt}: default {a.default!r} not stated in {h!r}")
    assert bad == []


def _docs():
    return (ROOT / "README.md").read_text(encoding="utf-8") + "".join(
        p.read_text(encoding="utf-8") for p in sorted((ROOT / "docs").glob("*.md")))


def test_docs_name_every_long_option():
    """A user finds every long option of the oscillator subcommands in README.md or docs/*.md."""
    docs = _docs()
    missing = [(name, o) for name in ("frf", "timeint", "optimum", "cosim", "reproduce", "sweep", "nlmode")
               for a in _options(name) for o in a.option_strings
               if o.startswith("--") and o not in ("--json",) and o not in docs]
    assert missing == []


def _has_keys(got, pin, where="") -> list:
    """The keys of ``pin`` (a nested dict, lists by their first element) missing from ``got``."""
    if isinstance(pin, dict):
        if not isinstance(got, dict):
            return [where or "<top>"]
        return [m for k, v in pin.items()
                for m in ([f"{where}/{k}"] if k not in got else _has_keys(got[k], v, f"{where}/{k}"))]
    if isinstance(pin, list):
        return _has_keys(got[0], pin[0], where + "/0") if isinstance(got, list) and got else [where]
    return []


def _curves(d):
    return [p["freq_hz"] for c in d["curves"] for p in c["peaks"][:1]] + \
        [100 * v["max_abs_rel_dev"] for v in d["validation"]]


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
    "optimum": ["optimum", "--fmin", "0.9", "--fmax", "1.5", "--step", "0.05", "--bounds", "1", "4",
                "--n-scan", "3", "--xtol", "0.5", "--provider", "table"],
}
#: numbers of the --json object that the text output shows a person (each printed to >= 3 digits)
SHOWN = {
    "frf": _curves, "frf_mhb": _curves,
    "timeint": lambda d: [d["freq_hz"], d["amp_x"], d["energy_per_cycle"]],
    "cosim": lambda d: [d["freq_hz"], d["amp_x"], d["amp_y"], d["timeint_amp_x"]],
    "sweep": lambda d: [d["n_jobs"], d["n_computed"], d["n_failed"]],
    "optimum": lambda d: [d["normal_load"], d["peak_amp_x"], d["peak_freq_hz"]],
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_json_keys_and_text(name, capsys, tmp_path, request):
    """One small run of each computing subcommand: the exit code, the --json keys of e02c0aa, and
    the text output (run again, without --json) shows the same results: the numbers of SHOWN."""
    fmu = str(request.getfixturevalue("fmus")["contact"].parent) if name == "cosim" else "<FMU>"
    argv = [a.replace("<FMU>", fmu).replace("<TMP>", str(tmp_path)) for a in CASES[name]]
    pin = PINS["runs"][name]
    assert main(argv + ["--json"]) == pin["rc"]
    d = json.loads(capsys.readouterr().out)
    assert _has_keys(d, pin["keys"]) == []
    assert main(argv + (["--overwrite"] if name == "sweep" else [])) == pin["rc"]   # its journal has rows now
    out = capsys.readouterr().out
    assert out.strip() and not out.lstrip().startswith("{")
    printed = [_printed(m) for m in NUM.finditer(out)]
    for v in SHOWN[name](d):
        assert any(abs(p - v) <= half_ulp * (1 + 1e-9) for p, half_ulp in printed), (v, out)


def _printed(m) -> tuple:
    """``(value, half a unit of its last printed digit)`` of a number in the text output: the
    JSON's value rounded as printed lies within that of it."""
    mant, exp = m.group(1), m.group(2)
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    return float(m.group(0)), 0.5 * 10.0 ** (int(exp[1:]) if exp else 0) * 10.0 ** -decimals
