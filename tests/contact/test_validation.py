"""Tests of the input-validation helpers in :mod:`contact.validation`.

DEVELOPING.md: errors are :class:`FrictionInputError` (a ``ValueError``) whose
message names the parameter, the rule and the value.
"""

from __future__ import annotations

import numpy as np
import pytest

from contact import FrictionInputError
from contact.validation import check_int, check_path, check_scalar, check_stiffness


def test_error_is_value_error():
    assert issubclass(FrictionInputError, ValueError)


# ------------------------------------------------------------------- check_scalar
@pytest.mark.parametrize("value, expected", [(0, 0.0), (0.5, 0.5), (np.float32(2.0), 2.0),
                                             (np.array(3.0), 3.0), ("1.5", 1.5), (True, 1.0)])
def test_check_scalar_accepts(value, expected):
    out = check_scalar("x", value)
    assert out == expected and type(out) is float


@pytest.mark.parametrize("value, kwargs, match", [
    (-0.1, {}, r"^`x` must be >= 0, got -0\.1$"),
    (np.nan, {}, r"^`x` must be finite, got nan$"),
    (np.inf, {}, r"^`x` must be finite, got inf$"),
    (-np.inf, {}, r"^`x` must be finite, got -inf$"),
    (None, {}, r"^`x` must be a real number, got None$"),
    ("abc", {}, r"^`x` must be a real number, got 'abc'$"),
    ([1.0, 2.0], {}, r"^`x` must be a real number, got \[1\. 2\.\]$"),
    (1 + 2j, {}, r"^`x` must be a real number"),
    (0.0, dict(strict=True), r"^`x` must be > 0, got 0\.0$"),
    (2.0, dict(maximum=1.0), r"^`x` must be <= 1, got 2\.0$"),
    (-5.0, dict(minimum=-1.0), r"^`x` must be >= -1, got -5\.0$"),
])
def test_check_scalar_rejects(value, kwargs, match):
    with pytest.raises(FrictionInputError, match=match):
        check_scalar("x", value, **kwargs)


def test_check_scalar_no_minimum():
    assert check_scalar("x", -7.0, minimum=None) == -7.0


# ---------------------------------------------------------------- check_stiffness
def test_check_stiffness_scalar_is_isotropic():
    np.testing.assert_array_equal(check_stiffness(4), [[4.0, 0.0], [0.0, 4.0]])
    assert check_stiffness(4.0).dtype == float


def test_check_stiffness_symmetrizes_round_off():
    """Asymmetry within 1e-12 of the largest entry is round-off: symmetrised."""
    k = np.array([[20.0, 5.0], [5.0 + 1e-12, 10.0]])
    out = check_stiffness(k)
    assert out[0, 1] == out[1, 0] == 0.5 * (5.0 + 5.0 + 1e-12)
    assert out is not k
    k[0, 0] = 99.0
    assert out[0, 0] == 20.0   # no aliasing of the caller's array


@pytest.mark.parametrize("k, name, match", [
    ([[20.0, 5.0], [5.1, 10.0]], "k", r"^`k` must be symmetric, got"),
    ([[1.0, 2.0], [2.0, 1.0]], "k", r"^`k` must be symmetric positive definite, got"),
    ([[0.0, 0.0], [0.0, 1.0]], "k", r"^`k` must be symmetric positive definite"),
    ([[-1.0, 0.0], [0.0, 2.0]], "k", r"^`k` must be symmetric positive definite"),
    ([[1.0, 0.0], [0.0, -1.0]], "k", r"^`k` must be symmetric positive definite"),
    ([[np.nan, 0.0], [0.0, 1.0]], "k", r"^`k` must be finite, got"),
    (np.inf, "k", r"^`k` must be finite, got inf$"),
    (0.0, "k", r"^`k` must be > 0, got 0\.0$"),
    (-1.0, "k[3]", r"^`k\[3\]` must be > 0, got -1\.0$"),
    (np.eye(3), "k", r"^`k` must be a scalar or have shape \(2, 2\), got shape \(3, 3\)$"),
    (np.ones((1, 2, 2)), "k", r"^`k` must be a scalar or have shape \(2, 2\), got shape \(1, 2, 2\)$"),
    ([1.0, 2.0], "k", r"^`k` must be a scalar or have shape \(2, 2\), got shape \(2,\)$"),
])
def test_check_stiffness_rejects(k, name, match):
    with pytest.raises(FrictionInputError, match=match):
        check_stiffness(k, name)


# --------------------------------------------------------------------- check_path
def test_check_path_converts():
    """Integers become floats; non-contiguous input becomes C-contiguous."""
    out = check_path("u", [[0, 1], [2, 3]])
    assert out.dtype == float and out.flags.c_contiguous
    f = np.asfortranarray(np.arange(6.0).reshape(3, 2))
    out = check_path("u", f)
    assert out.flags.c_contiguous
    np.testing.assert_array_equal(out, f)
    view = np.arange(12.0).reshape(6, 2)[::2]
    assert check_path("u", view).flags.c_contiguous
    assert check_path("u", np.zeros((3, 4, 2))).shape == (3, 4, 2)
    assert check_path("u", np.zeros((1, 2))).shape == (1, 2)


@pytest.mark.parametrize("u, kwargs, match", [
    (np.zeros((3, 3)), {}, r"^`u` must have shape \(N, 2\) or \(M, N, 2\), got shape \(3, 3\)$"),
    (np.zeros(3), {}, r"^`u` must have shape"),
    (np.zeros(()), {}, r"^`u` must have shape"),
    (np.zeros((2, 3, 2)), dict(allow_batch=False), r"^`u` must have shape \(N, 2\), got shape \(2, 3, 2\)$"),
    (np.zeros((0, 2)), {}, r"^`u` must hold at least one sample, got shape \(0, 2\)$"),
    (np.zeros((2, 0, 2)), {}, r"^`u` must hold at least one sample, got shape \(2, 0, 2\)$"),
    ([[0.0, 1.0], [2.0, np.nan]], {}, r"^`u` must be finite, got .*nan.* at index \(1, 1\)$"),
    (np.full((2, 3, 2), np.inf), {}, r"^`u` must be finite, got .*inf.* at index \(0, 0, 0\)$"),
])
def test_check_path_rejects(u, kwargs, match):
    with pytest.raises(FrictionInputError, match=match):
        check_path("u", u, **kwargs)


# ------------------------------------------------------------------- known bugs
@pytest.mark.parametrize("func, value, name", [
    (check_stiffness, "abc", "k"),
    (check_stiffness, 1 + 2j, "k"),
    (check_stiffness, [[1.0, 2.0], [3.0]], "k"),
    (check_path, "abc", "u"),
    (check_path, [[0.0, "a"]], "u"),
    (check_path, [[0.0, 1.0], [2.0]], "u"),
])
def test_non_numeric_input_raises_friction_input_error(func, value, name):
    """Bug found in 1d2da6d (regression test): non-numeric or ragged ``k`` / ``u`` escape validation.

    ``np.asarray(value, dtype=float)`` raises a bare ``ValueError`` ("could not
    convert string to float", "inhomogeneous shape") or even a ``TypeError``
    (complex ``k``), whose message does not name the parameter.  Reproducer:
    ``contact.Contact2D("abc", 0.5, 2.0)`` or
    ``contact.Contact2D(10.0, 0.5, 2.0).simulate([[0, 0], [1]])``.
    """
    with pytest.raises(FrictionInputError, match=f"^`{name}`"):
        func(name, value) if func is check_path else func(value, name)


# ------------------------------------------------------------------ check_int
@pytest.mark.parametrize("v, minimum", [(3, 1), (np.int64(5), 5), (0, 0), (np.int32(2), -1)])
def test_check_int_accepts(v, minimum):
    out = check_int("n", v, minimum)
    assert out == int(v) and type(out) is int


@pytest.mark.parametrize("v", [0, -3, True, False, 2.0, np.float64(3.0), "3", None, [3]])
def test_check_int_rejects(v):
    # the message names the parameter, the rule and the value (the three old copies' wording)
    with pytest.raises(FrictionInputError, match=r"^`steps` must be an integer >= 1, got ") as exc:
        check_int("steps", v, 1)
    assert str(exc.value).endswith(repr(v))


def test_stiffness_near_the_float_maximum_does_not_overflow():
    """Averaging the halves of ``k`` must not overflow (found by the model-file fuzzer)."""
    import numpy as np

    from contact.validation import check_stiffness

    big = 1.7e308
    assert np.array_equal(check_stiffness([[big, 0.0], [0.0, big]]), np.array([[big, 0.0], [0.0, big]]))
    k = check_stiffness([[big, 1e308], [1e308, big]])
    assert np.all(np.isfinite(k)) and k[0, 1] == 1e308
