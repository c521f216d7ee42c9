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
