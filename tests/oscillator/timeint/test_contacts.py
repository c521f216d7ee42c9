"""Tests of oscillator.timeint.contacts: the many-contact time integrator (the MHB arbiter).

Its physics is checked against multi-harmonic balance in tests/oscillator/balance (the MHB
tests) and against the single-contact integrator there; here: the regression against the
pre-refactor implementation.
"""

from pathlib import Path

import pytest

from _support import timeint_reference as ref

REFERENCE = ref.load_reference(Path(__file__).parent / "data" / "reference_d77521b.json")


@pytest.mark.parametrize("name", sorted(ref.tic_cases()))
def test_regression_against_pre_refactor(name):
    """Harmonics of the displacements and forces, final state and force samples equal those
    of commit d77521b (tests/_support/timeint_reference.py) to round-off (1e-10 relative)."""
    ref.assert_matches(ref.tic_summary(ref.run_tic(name)), REFERENCE["tic_" + name])
