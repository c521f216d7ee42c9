"""Issue 13 (hardening), time integration: sizes are bounded before anything is allocated.

``time_integrate(steps_per_period=10**9)`` was killed by the OS (it asked for
the last period's trajectory, 136 GB for Table 1).  Now the memory a run asks
for is checked first (:func:`oscillator.timeint.single.check_timeint_memory`,
limit ``MAX_TIMEINT_BYTES`` = 1 GiB), in ``time_integrate`` and
``time_integrate_contacts``, and the error names the parameter, the bound and
the memory the call would need.
"""

from __future__ import annotations

import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contact import FrictionInputError
from oscillator import ModalSystem
from oscillator.timeint import time_integrate, time_integrate_contacts
from oscillator.timeint.single import MAX_TIMEINT_BYTES, check_timeint_memory
from oscillator.model.examples import example_path

SYSTEM = ModalSystem.yang_menq()
SYS3D = ModalSystem.from_file(example_path("table1_3d.json"))  # Table 1 with a 3D contact (kn, n0)

CALLS = {
    "time_integrate": lambda f, **kw: time_integrate(SYSTEM, 5.0, f, **kw),
    "contacts-2d": lambda f, **kw: time_integrate_contacts(SYSTEM, 5.0, f, **kw),
    "contacts-3d": lambda f, **kw: time_integrate_contacts(SYS3D, SYS3D.contacts, f, **kw),
}


def _bound(message: str) -> int:
    return int(re.search(r"must be <= (\d+)", message).group(1))


@pytest.mark.parametrize("call", CALLS)
@pytest.mark.parametrize("name, value", [("steps_per_period", 10 ** 9), ("steps_per_period", 2 ** 62),
                                         ("max_periods", 10 ** 12)])
def test_huge_sizes_are_refused_before_allocation(call, name, value):
    """Issue: steps_per_period = 10**9 was killed by the OS.  The error names the parameter, its
    largest allowed value and the memory it would need; nothing is integrated."""
    with pytest.raises(FrictionInputError) as exc:
        CALLS[call](1.3, **{name: value})
    msg = str(exc.value)
    assert msg.startswith(f"`{name}` must be <= ") and f"got {value}" in msg
    assert "memory limit 1 GiB" in msg and re.search(r"would need [0-9.e+]+ GB", msg)
    assert 0 < _bound(msg) < value


def test_the_stated_bound_is_the_largest_allowed():
    """steps_per_period = bound passes the check, bound + 1 does not (Table 1, 17 numbers/step)."""
    with pytest.raises(FrictionInputError) as exc:
        time_integrate(SYSTEM, 5.0, 1.3, steps_per_period=10 ** 9)
    most = _bound(str(exc.value))
    per_step = SYSTEM.n_modes + 15
    assert check_timeint_memory(most, 20000, per_step) <= MAX_TIMEINT_BYTES
    with pytest.raises(FrictionInputError, match="steps_per_period"):
        check_timeint_memory(most + 1, 20000, per_step)


@settings(deadline=None, max_examples=200)
@given(nper=st.integers(8, 2 ** 64), max_p=st.integers(2, 2 ** 64), per_step=st.integers(1, 64))
def test_memory_check_is_exact(nper, max_p, per_step):
    """The check raises exactly when 8 (nper per_step + max_p) bytes exceed the limit, names the
    larger of the two demands, and its stated bound passes while bound + 1 fails."""
    need = 8 * (nper * per_step + max_p)
    if need <= MAX_TIMEINT_BYTES:
        assert check_timeint_memory(nper, max_p, per_step) == need
        return
    with pytest.raises(FrictionInputError) as exc:
        check_timeint_memory(nper, max_p, per_step)
    msg = str(exc.value)
    name = "steps_per_period" if nper * per_step >= max_p else "max_periods"
    assert msg.startswith(f"`{name}` must be <= ")
    most = _bound(msg)

    def check(v):
        sizes = (v, max_p) if name == "steps_per_period" else (nper, v)
        return check_timeint_memory(*sizes, per_step)

    if most > 0:  # 0: the other size alone is over the limit
        assert check(most) <= MAX_TIMEINT_BYTES
    with pytest.raises(FrictionInputError):
        check(most + 1)


@pytest.mark.parametrize("call", CALLS)
def test_a_very_slow_excitation_states_the_steps_it_needs(call):
    """At 1e-300 Hz the stable step needs ~1e301 steps per period: said in a short number (not
    309 digits), before any coefficient overflows."""
    with pytest.raises(FrictionInputError) as exc:
        CALLS[call](1e-300)
    msg = str(exc.value)
    assert msg.startswith("`steps_per_period` must be >= ") and len(msg) < 160, msg
    assert re.search(r">= \d\.\d+e\+30[01] ", msg)


def test_the_stability_bound_is_the_one_stated():
    """The least steps_per_period in the message passes the stability check; one less fails
    (h = 1 / (f steps_per_period), omega_max h <= 1; the old single-contact message divided by
    omega instead of f, 2 pi too small)."""
    freq = 0.2  # about 50 steps per period needed
    with pytest.raises(FrictionInputError) as exc:
        time_integrate(SYSTEM, 5.0, freq, steps_per_period=8, max_periods=2, min_periods=2)
    need = int(re.search(r">= (\d+) ", str(exc.value)).group(1))
    time_integrate(SYSTEM, 5.0, freq, steps_per_period=need, max_periods=2, min_periods=2)
    with pytest.raises(FrictionInputError):
        time_integrate(SYSTEM, 5.0, freq, steps_per_period=need - 1, max_periods=2, min_periods=2)


@pytest.mark.parametrize("call", CALLS)
def test_nothing_is_allocated_for_a_refused_size(call):
    """Over the limit (2e7 steps per period: 1.8 to 2.7 GB, which numpy would hand out lazily),
    the refusal comes before any array of the run: the traced peak stays below 10 MB."""
    import tracemalloc

    tracemalloc.start()
    try:
        with pytest.raises(FrictionInputError, match="steps_per_period"):
            CALLS[call](1.3, steps_per_period=2 * 10 ** 7)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 10e6


@pytest.mark.parametrize("kw, name", [(dict(max_periods=10 ** 400), "max_periods"),
                                      (dict(steps_per_period=10 ** 400), "steps_per_period")])
def test_counts_beyond_the_floats_are_refused_by_name(kw, name):
    """``time_integrate(max_periods=10**400)`` raised ``OverflowError`` while the memory bound wrote its
    message (``need / 1e9``): the error names the count, its bound and the digits."""
    with pytest.raises(FrictionInputError, match=rf"^`{name}` must be <= \d+ .*got an integer of about "
                       r"401 digits, which would need about 10\^39\d GB$"):
        time_integrate(ModalSystem.yang_menq(), 5.0, 1.3, **kw)
