"""Small dense linear algebra of Newton's method and the continuation (private Numba kernels).

Used by :mod:`oscillator.balance.continuation`: Gaussian elimination with
partial pivoting (no LAPACK call overhead for the 5 to 50 unknowns of the
balance problems), the bordered Newton step and the null tangent of the
branch.
"""

from __future__ import annotations

import math

import numpy as np

from contact._jit import kernel


@kernel
def _gauss(A, b):
    """Solve ``A x = b`` in place (partial pivoting); returns False if singular."""
    n = b.shape[0]
    for k in range(n):
        p = k
        m = abs(A[k, k])
        for i in range(k + 1, n):
            v = abs(A[i, k])
            if v > m:
                m = v
                p = i
        if m == 0.0 or not math.isfinite(m):
            return False
        if p != k:
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
            t = b[k]
            b[k] = b[p]
            b[p] = t
        piv = A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] / piv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, n):
            s -= A[k, j] * b[j]
        b[k] = s / A[k, k]
    return True


@kernel
def newton_step(J, R, c, cres, fix, dx):
    """Newton step for ``R(x) = 0`` plus one equation.

    ``J`` (n, n+1), ``R`` (n,).  ``fix``: keep ``x[n]`` (``dx[n] = 0``);
    otherwise the bordered system with the row ``c . dx = -cres``.  Writes
    ``dx`` (n+1,); returns False if singular.
    """
    n = R.shape[0]
    if fix:
        A = np.empty((n, n))
        b = np.empty(n)
        for i in range(n):
            for j in range(n):
                A[i, j] = J[i, j]
            b[i] = -R[i]
        ok = _gauss(A, b)
        for i in range(n):
            dx[i] = b[i]
        dx[n] = 0.0
        return ok
    A = np.empty((n + 1, n + 1))
    b = np.empty(n + 1)
    for i in range(n):
        for j in range(n + 1):
            A[i, j] = J[i, j]
        b[i] = -R[i]
    for j in range(n + 1):
        A[n, j] = c[j]
    b[n] = -cres
    ok = _gauss(A, b)
    for i in range(n + 1):
        dx[i] = b[i]
    return ok


@kernel
def null_tangent(J, sigma, prev, t):
    """Unit null vector of ``J diag(sigma)`` with ``t . prev = 1`` before normalising.

    Returns False if the bordered matrix is singular.
    """
    n = J.shape[0]
    A = np.empty((n + 1, n + 1))
    b = np.zeros(n + 1)
    for i in range(n):
        for j in range(n + 1):
            A[i, j] = J[i, j] * sigma[j]
    for j in range(n + 1):
        A[n, j] = prev[j]
    b[n] = 1.0
    ok = _gauss(A, b)
    if not ok:
        return False
    s = 0.0
    for i in range(n + 1):
        s += b[i] * b[i]
    s = math.sqrt(s)
    if not (s > 0.0 and math.isfinite(s)):
        return False
    for i in range(n + 1):
        t[i] = b[i] / s
    return True
