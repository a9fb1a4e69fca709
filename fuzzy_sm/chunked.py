"""Sums and extremes of long columns computed a block at a time, with the bits of numpy's whole-array result.

A 3000 s run at 1 ms has 3,000,000 samples a column (24 MB each): a metric written as
``np.trapezoid(np.abs(e), t)`` makes three or four such temporaries at once. The functions
here evaluate the summand a block at a time instead, so that a metric holds its
inputs and a block, not copies of whole columns (docs/reliability.md, "Memory flat
in the duration").

Bit-identity: numpy sums a contiguous float64 array pairwise (``numpy/_core/src/umath/
loops_utils.h.src``, ``pairwise_sum``): an array of more than 128 values is split at
``n2 = n // 2`` rounded down to a multiple of 8, each half summed the same way, and the
two halves added. :func:`pairwise_sum` follows that split tree and asks for the values of
a subtree of at most ``leaf`` elements at once, summing them with ``np.add.reduce``:
the same additions in the same order, so the same bits (tests/test_chunked.py checks it
against ``np.sum`` at many lengths). Elementwise operations (``abs``, products, ``diff``)
give the same value per element whether computed on a block or on the whole array.

This module imports nothing of the package.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: The most values one block of a sum holds (64k float64: 512 kB).
LEAF = 1 << 16


def pairwise_sum(n: int, values: Callable[[int, int], np.ndarray], leaf: int = LEAF) -> np.float64:
    """``np.add.reduce(a)`` of a float64 array ``a`` of ``n`` values that is never whole in memory.

    ``values(start, stop)`` returns ``a[start:stop]`` (float64); it is called left to
    right over consecutive ranges, each at most ``leaf`` long (``leaf >= 128``).
    """
    if leaf < 128:
        raise ValueError("a leaf holds at least numpy's pairwise block of 128 values")
    return _node(values, leaf, 0, n)


def _node(values, leaf: int, start: int, count: int) -> np.float64:
    """One subtree of :func:`pairwise_sum` (a module function: a nested recursive closure is a reference cycle
    that would keep ``values``, and the columns it reads, alive until the garbage collector runs)."""
    if count <= leaf:
        return np.add.reduce(np.asarray(values(start, start + count), dtype=np.float64))
    half = count // 2
    half -= half % 8  # numpy's split: the first half a multiple of its 8-way unrolled loop
    return _node(values, leaf, start, half) + _node(values, leaf, start + half, count - half)


def trapezoid(t: np.ndarray, y: Callable[[slice], np.ndarray], leaf: int = LEAF) -> float:
    """``float(np.trapezoid(y(slice(None)), t))`` with ``y(s)`` evaluated on blocks ``s`` of the samples.

    numpy computes ``(diff(t) * (y[1:] + y[:-1]) / 2.0).sum()`` (``numpy/lib/_function_base_impl.py``):
    the same elementwise terms, summed by :func:`pairwise_sum`.
    """
    n = len(t)
    if n < 2:
        return 0.0

    def terms(start: int, stop: int) -> np.ndarray:
        block = y(slice(start, stop + 1))
        return np.diff(t[start:stop + 1]) * (block[1:] + block[:-1]) / 2.0

    return float(pairwise_sum(n - 1, terms, leaf))


def blocks(n: int, rows: int = LEAF):
    """The slices ``[0, rows), [rows, 2 rows), ...`` covering ``n`` samples."""
    for start in range(0, n, rows):
        yield slice(start, min(n, start + rows))


def maximum(n: int, values: Callable[[slice], np.ndarray], rows: int = LEAF) -> float:
    """``values(slice(None)).max()`` block by block (a maximum does not depend on the order; NaN propagates)."""
    return float(np.max([np.max(values(s)) for s in blocks(n, rows)]))


def last_true(n: int, test: Callable[[slice], np.ndarray], rows: int = LEAF) -> int | None:
    """The last index where the boolean ``test(s)`` holds (``np.flatnonzero(...)[-1]``), or ``None``."""
    for start in reversed(range(0, n, rows)):
        hits = np.flatnonzero(test(slice(start, min(n, start + rows))))
        if hits.size:
            return start + int(hits[-1])
    return None


def gradient(f: np.ndarray, t: np.ndarray, rows: int = LEAF) -> np.ndarray:
    """``np.gradient(f, t)`` of 1-D float64 arrays (``edge_order=1``), computed a block at a time.

    numpy's formulas (``numpy/lib/_function_base_impl.py``, ``gradient``): if every step
    ``diff(t)`` equals the first, ``(f[i+1] - f[i-1]) / (2 dt)`` inside, else the
    second-order non-uniform weights ``a, b, c`` of the two neighbouring steps; one-sided
    differences at the ends. Each element is the same expression as numpy's, so the same
    bits; no temporary is longer than a block (numpy's makes about six of the whole column).
    """
    f, t = np.asarray(f, dtype=np.float64), np.asarray(t, dtype=np.float64)
    n = len(f)
    if n < 2 or len(t) != n:
        raise ValueError("a gradient needs at least 2 samples and as many times")
    first = t[1] - t[0]
    uniform = all(bool((np.diff(t[s.start:s.stop + 1]) == first).all()) for s in blocks(n - 1, rows))
    out = np.empty(n)
    for s in blocks(n - 2, rows):  # the interior samples 1 .. n-2, in blocks of centres
        lo, hi = s.start, s.stop + 2  # f[lo:hi] spans the block's neighbours
        f0, f1, f2 = f[lo:hi - 2], f[lo + 1:hi - 1], f[lo + 2:hi]
        if uniform:
            out[lo + 1:hi - 1] = (f2 - f0) / (2. * first)
        else:
            dx = np.diff(t[lo:hi])
            dx1, dx2 = dx[0:-1], dx[1:]
            a = -(dx2) / (dx1 * (dx1 + dx2))
            b = (dx2 - dx1) / (dx1 * dx2)
            c = dx1 / (dx2 * (dx1 + dx2))
            out[lo + 1:hi - 1] = a * f0 + b * f1 + c * f2
    out[0] = (f[1] - f[0]) / first
    out[-1] = (f[-1] - f[-2]) / (first if uniform else t[-1] - t[-2])
    return out


__all__ = ["LEAF", "blocks", "gradient", "last_true", "maximum", "pairwise_sum", "trapezoid"]
