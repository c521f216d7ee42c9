"""Fixtures of the contact tests: the ``frictionfmu`` command line run in-process.

``run(*argv)`` is ``(exit code, stdout, stderr)`` of ``frictionfmu argv...``
(``contact.cli.main``, no registrars: the contact subcommands only);
``run_json(*argv)`` adds ``--json`` and checks the output contract: exactly one
strict JSON object (no NaN/Infinity) on one line of stdout.
"""

from __future__ import annotations

import json

import pytest

from contact import cli


def _no_nan(token):
    raise AssertionError(f"non-standard JSON constant {token!r} in output")


@pytest.fixture
def run(capsys):
    def _run(*argv):
        rc = cli.main([str(a) for a in argv], registrars=())
        out, err = capsys.readouterr()
        return rc, out, err
    return _run


@pytest.fixture
def run_json(run):
    def _run_json(*argv):
        rc, out, err = run(*argv, "--json")
        # exactly one JSON object on stdout, strict JSON (no NaN/Infinity)
        assert out.endswith("\n") and out.count("\n") == 1, out
        payload = json.loads(out, parse_constant=_no_nan)
        assert isinstance(payload, dict)
        return rc, payload, err
    return _run_json
