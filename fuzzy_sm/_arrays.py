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
