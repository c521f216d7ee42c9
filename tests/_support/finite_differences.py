"""Central finite differences for Jacobian checks (shared by the balance tests)."""

import numpy as np


def fd_jacobian(fun, x, h):
    """``d fun / d x`` by central differences, step ``h * max(1, |x_j|)`` per column."""
    cols = []
    for j in range(x.size):
        hj = h * max(1.0, abs(x[j]))
        xp = x.copy()
        xm = x.copy()
        xp[j] += hj
        xm[j] -= hj
        cols.append((fun(xp) - fun(xm)) / (2 * hj))
    return np.column_stack(cols)


def assert_residual_jacobian(prob, xs, h=1e-6, rel=1e-6):
    """For each ``x`` of ``xs``: the Jacobian ``J`` of ``R, J = prob(x)`` against central
    differences of ``R`` (step ``h``), to ``rel`` of ``J``'s largest entry."""
    for x in xs:
        _, J = prob(x)
        fd = fd_jacobian(lambda y: prob(y)[0], x, h)
        np.testing.assert_allclose(J, fd, atol=rel * np.abs(J).max())
