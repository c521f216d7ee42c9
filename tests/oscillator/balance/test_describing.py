"""Tests of oscillator.balance.describing: the describing-function providers."""

import math

import numpy as np
import pytest

from contact import FrictionInputError
from contact.ellipse import describing_function
from oscillator.balance.describing import (ExactProvider, FunctionProvider, PathProvider,
                                           default_provider, regime_of)

EXACT = ExactProvider()


def test_stuck_region_exact():
    v, da, db = EXACT(np.array([0.3, 1.0]), np.array([0.1, 0.7]))
    np.testing.assert_array_equal(v, [[0.3, 0, 0.1, 0], [1.0, 0, 0.7, 0]])
    np.testing.assert_array_equal(da[:, 0], 1.0)
    np.testing.assert_array_equal(db[:, 2], 1.0)


@pytest.mark.parametrize("a", [1.5, 3.0, 10.0])
def test_one_dimensional_closed_form_and_derivative(a):
    """b = 0: eqs. (28)-(29) and their a-derivatives (closed form)."""
    v, da, db = EXACT.scalar(a, 0.0)
    th1 = math.acos(1 - 2 / a)
    assert v[0] == pytest.approx(a / math.pi * (th1 - 0.5 * math.sin(2 * th1)), abs=1e-10)
    assert v[1] == pytest.approx(4 / math.pi * (1 - 1 / a), abs=1e-10)
    assert da[1] == pytest.approx(4 / (math.pi * a * a), rel=1e-6)
    # mirror symmetry: fs_u, fc_u even in b (d/db = 0), fs_v, fc_v odd
    assert abs(db[0]) < 1e-6 and abs(db[1]) < 1e-6
    assert v[2] == 0.0 and v[3] == 0.0


@pytest.mark.parametrize("a", [1.5, 4.0])
def test_circle_total_derivative(a):
    """b = a: fs = 1/a, fc = sqrt(1 - 1/a^2) (eqs. 22-23); d/da + d/db along the diagonal."""
    v, da, db = EXACT.scalar(a, a)
    np.testing.assert_allclose(v, [1 / a, math.sqrt(1 - 1 / a ** 2)] * 2, atol=1e-9)
    tot = da + db
    assert tot[0] == pytest.approx(-1 / a ** 2, rel=1e-4)
    assert tot[1] == pytest.approx(1 / (a ** 3 * math.sqrt(1 - 1 / a ** 2)), rel=1e-4)


@pytest.mark.parametrize("a,b", [(2.0, 0.5), (5.0, 1.0), (2.0, 1.9), (30.0, 4.0)])
def test_path_provider_matches_exact(a, b):
    """Independent brute force (exact contact on a 4096-gon): agreement ~0.4/m^2."""
    p = PathProvider().one(a, b)
    d = describing_function(a, b)
    np.testing.assert_allclose(p[:4], [d.fs_u, d.fc_u, d.fs_v, d.fc_v], atol=5e-6 * max(1, a / 10))
    assert p[4] == pytest.approx(d.energy, rel=1e-5)


def test_regimes_match_exact():
    a = np.array([0.5, 2.0, 2.0, 5.0, 50.0])
    b = np.array([0.4, 0.5, 1.9, 1.0, 10.0])
    codes = regime_of(a, b)
    names = [("stuck", "stick-slip", "slip")[c] for c in codes]
    assert names == [describing_function(x, y).regime for x, y in zip(a, b)]


def test_function_provider_and_errors():
    fp = FunctionProvider(lambda a, b: (1 / a, 0.5, b / a, 0.25))
    v, da, db = fp.scalar(2.0, 1.0)
    np.testing.assert_allclose(v, [0.5, 0.5, 0.5, 0.25])
    assert da[0] == pytest.approx(-0.25, rel=1e-6)
    with pytest.raises(FrictionInputError):
        FunctionProvider(3.0)
    with pytest.raises(FrictionInputError, match="`provider`"):
        default_provider("nope")
    with pytest.raises(FrictionInputError):
        EXACT(np.array([-1.0]), np.array([0.0]))
    assert default_provider(EXACT) is EXACT
    assert default_provider().name in ("table", "exact")
