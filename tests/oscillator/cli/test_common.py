"""Tests of the oscillator's argument types (``oscillator/cli/common.py``)."""

from __future__ import annotations

import argparse

import pytest

from oscillator.cli.common import load_value, parse_normal_load, parse_stiffness


@pytest.mark.parametrize("text,value", [("5", 5.0), (" 0.5 ", 0.5), ("stuck", "stuck"), ("INF", "stuck"),
                                        ("infinity", "stuck"), ("-1", -1.0)])
def test_normal_load(text, value):
    assert parse_normal_load(text) == value


@pytest.mark.parametrize("text,value", [("20", 20.0), ("20,5,10", (20.0, 5.0, 10.0))])
def test_stiffness(text, value):
    assert parse_stiffness(text) == value


@pytest.mark.parametrize("parse,text,match", [(parse_normal_load, "loose", "invalid normal load"),
                                              (parse_stiffness, "20,5", "invalid stiffness"),
                                              (parse_stiffness, "a", "invalid stiffness")])
def test_invalid(parse, text, match):
    with pytest.raises(argparse.ArgumentTypeError, match=match):
        parse(text)


def test_load_value():
    assert load_value("stuck") == "stuck" and load_value(2) == 2.0 and isinstance(load_value(2), float)

