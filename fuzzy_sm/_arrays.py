"""Small array helpers for batch-first code that must also be fast for a batch of one."""

from __future__ import annotations

import numpy as np


def stack_last(*parts) -> np.ndarray:
    """``np.stack(parts, axis=-1)``, with a fast path for scalars (a single run).

    Parts broadcast against each other (a float parameter beside batch arrays is
    fine). ``np.stack`` costs several microseconds of Python overhead; when every
    part is a scalar (a single run), ``np.array`` does the same in a fraction of it.
    """
    if all(type(p) in _SCALARS for p in parts):
        return np.array(parts, dtype=float)
    return np.stack(np.broadcast_arrays(*parts), axis=-1)


_SCALARS = (float, int, np.float64)


def unstack(a) -> np.ndarray:
    """The components of the last axis as a leading axis: ``x1, x2, ... = unstack(x)``.

    For a single state (1-D) the components are numpy scalars, whose arithmetic
    is several times cheaper than that of the 0-d arrays ``a[..., i]`` returns.
    """
    a = np.asarray(a)
    return a if a.ndim == 1 else np.moveaxis(a, -1, 0)


def matvec(matrix, vector) -> np.ndarray:
    """``matrix @ vector`` over the last axes, ``(..., m, n) x (..., n) -> (..., m)``.

    Written as a product and a sum along the last, contiguous axis, whose
    summation order numpy keeps the same for every row, so that a simulation in
    a batch gets bit for bit what it gets alone (``np.matmul`` may take
    different BLAS paths for a batch and for a single vector).
    """
    return (np.asarray(matrix) * np.asarray(vector)[..., None, :]).sum(axis=-1)


def solve_by_elimination(matrix, columns) -> np.ndarray:
    """``matrix^-1 columns`` by Gaussian elimination without pivoting, ``(..., m, m) x (..., m, k) -> (..., m, k)``.

    For the symmetric positive definite mass matrices of the plants (no pivot is
    needed). Every operation is elementwise, in a fixed order that a compiled kernel
    repeats exactly (``fuzzy_sm/plants/families/cart_pendulum_kernels.py``), so that the
    compiled and the Python path give the same bits, and a simulation in a batch the
    bits it gets alone (LAPACK's ``solve`` promises neither).
    """
    A = np.array(matrix, dtype=float)
    B = np.array(np.broadcast_to(columns, A.shape[:-2] + np.shape(columns)[-2:]), dtype=float)
    m = A.shape[-1]
    for k in range(m - 1):
        for i in range(k + 1, m):
            factor = A[..., i, k] / A[..., k, k]
            A[..., i, k + 1:] = A[..., i, k + 1:] - factor[..., None] * A[..., k, k + 1:]
            B[..., i, :] = B[..., i, :] - factor[..., None] * B[..., k, :]
    X = np.empty_like(B)
    for i in range(m - 1, -1, -1):  # back-substitution, the known unknowns subtracted in ascending order
        total = B[..., i, :]
        for j in range(i + 1, m):
            total = total - A[..., i, j, None] * X[..., j, :]
        X[..., i, :] = total / A[..., i, i, None]
    return X
