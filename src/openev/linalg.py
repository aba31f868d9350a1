"""Small dense linear algebra in a fixed order of operations.

numpy's ``@`` and ``numpy.linalg`` call BLAS and LAPACK, which pick their kernels (and so the order
of every sum, and whether products are fused) by CPU and by matrix shape: the last bits of a
product differ between machines.  What a closed-loop run computes with matrices (the state
estimator's filter) goes through these compiled loops instead, which sum in index order.
"""

from __future__ import annotations

import numba
import numpy as np

from . import jit  # noqa: F401  (places the compiled-code cache first)


@numba.njit(cache=True)
def _matmul(a, b, out):
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            out[i, j] = 0.0
        for k in range(a.shape[1]):
            aik = a[i, k]
            for j in range(b.shape[1]):
                out[i, j] += aik * b[k, j]


def matmul(a, b) -> np.ndarray:
    """``a @ b`` for 2-D ``a[n, m]`` and ``b[m, p]`` (a 1-D ``b`` as a column), each sum over ``k`` in order."""
    a = np.ascontiguousarray(np.asarray(a, dtype=float))
    b = np.asarray(b, dtype=float)
    vec = b.ndim == 1
    b = np.ascontiguousarray(b[:, None] if vec else b)
    if a.ndim != 2 or a.shape[1] != b.shape[0]:
        raise ValueError(f"matmul: shapes {a.shape} and {b.shape} do not chain")
    out = np.empty((a.shape[0], b.shape[1]))
    _matmul(a, b, out)
    return out[:, 0] if vec else out


@numba.njit(cache=True)
def _solve(a, b):
    n = a.shape[0]
    for c in range(n):  # Gaussian elimination with partial pivoting, the pivot the first largest
        p = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[p, c]):
                p = r
        if a[p, c] == 0.0:
            return False
        if p != c:
            for j in range(n):
                a[c, j], a[p, j] = a[p, j], a[c, j]
            for j in range(b.shape[1]):
                b[c, j], b[p, j] = b[p, j], b[c, j]
        for r in range(c + 1, n):
            f = a[r, c] / a[c, c]
            for j in range(c, n):
                a[r, j] -= f * a[c, j]
            for j in range(b.shape[1]):
                b[r, j] -= f * b[c, j]
    for c in range(n - 1, -1, -1):
        for j in range(b.shape[1]):
            s = b[c, j]
            for k in range(c + 1, n):
                s -= a[c, k] * b[k, j]
            b[c, j] = s / a[c, c]
    return True


def solve(a, b) -> np.ndarray:
    """``x`` with ``a x = b`` (``a`` square, ``b`` a vector or a matrix): Gaussian elimination with partial pivoting.

    Raises
    ------
    numpy.linalg.LinAlgError
        if ``a`` is singular (a zero pivot).
    """
    a = np.array(a, dtype=float)
    b = np.asarray(b, dtype=float)
    vec = b.ndim == 1
    x = np.array(b[:, None] if vec else b, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or x.shape[0] != a.shape[0]:
        raise ValueError(f"solve: a {a.shape} must be square and match b {b.shape}")
    if not _solve(a, x):
        raise np.linalg.LinAlgError("solve: the matrix is singular")
    return x[:, 0] if vec else x
