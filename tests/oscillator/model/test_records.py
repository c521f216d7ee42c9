"""Tests of oscillator.model.records: the one repr policy of result and model dataclasses."""

import dataclasses
from typing import Optional

import numpy as np
import pytest

from oscillator.model.records import record


@record(frozen=True)
class _Example:
    name: str
    values: np.ndarray
    maybe: Optional[np.ndarray] = None
    kept: np.ndarray = dataclasses.field(default=None, compare=False)
    count: int = 0


def test_arrays_out_of_the_repr_and_settings_kept():
    """Every field annotated as an ndarray (bare, with a default, or a field()) has repr=False;
    the rest of the declaration and the dataclass options stay."""
    e = _Example("a", np.arange(3), kept=np.ones(2), count=2)
    assert repr(e) == "_Example(name='a', count=2)"
    fields = {f.name: f for f in dataclasses.fields(_Example)}
    assert [n for n, f in fields.items() if not f.repr] == ["values", "maybe", "kept"]
    assert fields["maybe"].default is None and fields["kept"].compare is False
    with pytest.raises(dataclasses.FrozenInstanceError):
        e.count = 3  # type: ignore[misc]
