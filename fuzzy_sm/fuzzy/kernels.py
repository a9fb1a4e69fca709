"""Compiled kernels of the fuzzy systems: memberships, the grid basis, approximator passes.

The controllers' per-step laws (:mod:`fuzzy_sm.control.kernels`) are built from
these numba functions; the numpy classes of this package (:class:`FuzzyBasis`,
:class:`AdaptiveApproximators`) stay the reference implementation they are tested
against (docs/performance.md, "Compiled controller laws").

Every kernel takes arrays and scalars only (no Python objects), so that it can be
called from other compiled code, e.g. a fully compiled closed loop. Kernels work on
one simulation; the batch loop around them visits simulations one after another,
so a batch member gets exactly the bits it gets alone, whatever the batch size.

Sums over the rule axis (estimates, norms) are compiled with re-association and fused
multiply-adds allowed (SIMD); they differ from numpy's pairwise sums in the last bits
(≈ 1e-16 relative), never between a batch member and the same simulation alone. The
adaptive step itself keeps numpy's roundings, and is held back to the next step's pass
over the parameters (:func:`advance_and_estimate`), so that they are walked once per step.

Backend choice (:func:`resolve_backend`): ``numba`` when numba imports, else the
numpy reference with the same results to ≈ 1e-12; ``FUZZY_SM_BACKEND=numpy`` selects the
reference everywhere. Compiled code is cached on disk beside this file, or, where that
folder is read-only, under numba's user cache folder (``NUMBA_CACHE_DIR`` overrides both);
where none is writable, compiled in every process (:func:`njit`).
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..kernel_cache import make_safe, named_by_structure

try:  # numba is a dependency; a platform without it runs the numpy reference
    import numba
except ImportError:  # pragma: no cover - exercised on platforms without numba wheels
    numba = None

#: Backends a controller accepts: the compiled kernels, or the numpy reference.
BACKENDS = ("numba", "numpy")

# Membership families, as codes the kernels switch on (``FAMILY_CODES[mf.family]``).
GAUSSIAN, TRIANGULAR, SIGMOID, PADDING = 0, 1, 2, -1
FAMILY_CODES = {"gaussian": GAUSSIAN, "triangular": TRIANGULAR, "sigmoid": SIGMOID}
_LOG2 = math.log(2.0)
_TINY = 1e-300  # the same guard as FuzzyBasis: a row of underflowed memberships gives 0, not NaN


def resolve_backend(backend: str | None = None) -> str:
    """The backend to use: ``backend`` if given, else ``$FUZZY_SM_BACKEND``, else numba when it imports."""
    chosen = backend or os.environ.get("FUZZY_SM_BACKEND") or ("numba" if numba is not None else "numpy")
    if chosen not in BACKENDS:
        raise ValueError(f"unknown controller backend {chosen!r} (FUZZY_SM_BACKEND or backend=): "
                         f"expected one of {', '.join(BACKENDS)}")
    if chosen == "numba" and numba is None:
        raise ValueError("the numba backend was asked for, but numba is not installed on this platform: "
                         "install numba, or set FUZZY_SM_BACKEND=numpy for the numpy reference")
    return chosen


def flat(a) -> np.ndarray:
    """``a`` as a C-contiguous float array (itself when it is one): kernels advance state in place through views."""
    return a if isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous else (
        np.ascontiguousarray(a, dtype=float))


def per_simulation(constants, shared_ndims, n: int) -> tuple:
    """Kernel constants with a leading axis of ``n`` simulations, ``(n, ...)``, contiguous.

    ``shared_ndims[i]`` is the number of dimensions constant ``i`` has for one run
    (``None``: structure, passed as it is). A sweep's batch merges its runs' controllers,
    so a constant that differs between runs already carries the batch axis; one that is
    shared is repeated along it. The kernels read row ``b`` for simulation ``b``.
    """
    out = []
    for constant, ndim in zip(constants, shared_ndims):
        if ndim is None:
            out.append(constant)
            continue
        constant = np.asarray(constant, dtype=float)
        if constant.ndim == ndim:
            constant = np.broadcast_to(constant, (n,) + constant.shape)
        elif constant.shape[0] != n:
            raise ValueError(f"a controller constant of shape {constant.shape} does not fit a batch of {n}")
        out.append(np.ascontiguousarray(constant))
    return tuple(out)


def njit(function=None, *, reassociate: bool = False, fused: bool = False, cache: bool = True):
    """``numba.njit`` with this project's options: cached on disk, no GIL, numpy's division semantics.

    ``error_model="numpy"`` makes ``x / 0`` an inf or a NaN (caught by the closed loop's
    non-finite check) instead of an exception, as in the numpy reference.
    ``reassociate`` lets LLVM re-associate the sums of that function (SIMD reductions), and
    ``fused`` also lets it contract ``a * b + c`` into one fused multiply-add (one rounding).
    Without numba the function is returned as it is (never called: the numpy reference runs).
    Where no cache folder is writable (``NUMBA_CACHE_DIR`` unset, the package's folder and the
    user's cache folder read-only), numba refuses ``cache=True``: the kernel is then compiled
    in every process instead (docs/performance.md gives the cost). The disk cache is this package's
    (:mod:`fuzzy_sm.kernel_cache`: per-structure files, a lock, a check on load); ``cache=False``
    compiles in every process (a function only ever compiled inside a cached caller).
    """
    def decorate(f):
        if numba is None:  # pragma: no cover
            return f
        fastmath = ({"reassoc"} if reassociate else set()) | ({"contract"} if fused else set())
        options = {"nogil": True, "error_model": "numpy", "fastmath": fastmath or False}
        f = named_by_structure(f)  # a closure's machine-code symbols are its structure's own
        if not cache:
            return numba.njit(cache=False, **options)(f)
        try:
            return make_safe(numba.njit(cache=True, **options)(f))
        except RuntimeError:  # no writable cache folder anywhere: compile in every process instead
            return numba.njit(cache=False, **options)(f)

    return decorate if function is None else decorate(function)


def basis_tables(basis) -> dict[str, np.ndarray]:
    """The arrays that describe a :class:`FuzzyBasis` to the kernels.

    ``kind, center, gain`` are ``(n_inputs, max_sets)`` (``PADDING`` where an input has
    fewer sets), ``low, high`` the clipping range ``(n_inputs,)`` (``-inf, inf`` for none),
    ``sizes`` ``(n_inputs,)``.
    """
    n, width = basis.n_inputs, max(basis.sizes)
    kind = np.full((n, width), PADDING, dtype=np.int64)
    center, gain = np.zeros((n, width)), np.ones((n, width))
    for i, partition in enumerate(basis.partitions):
        for k, mf in enumerate(partition):
            kind[i, k], center[i, k], gain[i, k] = FAMILY_CODES[mf.family], mf.center, mf.gain
    low = np.array([-np.inf if r is None else r[0] for r in basis.input_ranges])
    high = np.array([np.inf if r is None else r[1] for r in basis.input_ranges])
    return {"kind": kind, "center": center, "gain": gain, "low": low, "high": high,
            "sizes": np.array(basis.sizes, dtype=np.int64)}


@njit
def membership(kind, w):
    """One membership grade of the affine argument ``w = (z - center) * gain`` (:mod:`.membership`)."""
    if kind == GAUSSIAN:
        return math.exp(-0.5 * (w * w))
    if kind == TRIANGULAR:
        return max(0.0, 1.0 - abs(w))
    if kind == SIGMOID:  # exp(-logaddexp(0, w)), written as numpy's logaddexp
        if w == 0.0:
            softplus = _LOG2
        elif w < 0.0:
            softplus = math.log1p(math.exp(w))
        elif w > 0.0:
            softplus = w + math.log1p(math.exp(-w))
        else:
            softplus = w  # NaN
        return math.exp(-softplus)
    return 0.0


@njit
def normalised_memberships(z, kind, center, gain, low, high, sizes, mu):
    """Per-input normalised memberships of one state ``z`` (``(n_inputs,)``) into ``mu`` (``(n_inputs, max_sets)``)."""
    for i in range(sizes.shape[0]):
        zi = min(max(z[i], low[i]), high[i])
        total = 0.0
        for k in range(sizes[i]):
            grade = membership(kind[i, k], (zi - center[i, k]) * gain[i, k])
            mu[i, k] = grade
            total += grade
        total += _TINY
        for k in range(sizes[i]):
            mu[i, k] = mu[i, k] / total


@njit
def kronecker(mu, sizes, xi):
    """The grid basis ``xi`` (``(n_rules,)``, first input slowest) from normalised memberships.

    Four inputs of equal size multiply as ``(mu0 mu1) (mu2 mu3)``, the pairing of
    :class:`FuzzyBasis`; any other grid folds one input at a time, as it does.
    """
    n = sizes.shape[0]
    if n == 4 and sizes[0] == sizes[1] == sizes[2] == sizes[3]:
        m = sizes[0]
        block = m * m
        # The right pair's products mu2 mu3 are a block of `block` values, written first into the last
        # block of xi (no allocation), so that every block is one multiplication of contiguous arrays
        # (SIMD); the last block is itself last, scaling its own values in place.
        last = xi.shape[0] - block
        for c in range(m):
            for d in range(m):
                xi[last + c * m + d] = mu[2, c] * mu[3, d]
        pair = xi[last:]
        for a in range(m):
            for b in range(m):
                left = mu[0, a] * mu[1, b]
                out = xi[(a * m + b) * block:(a * m + b + 1) * block]  # views: the loop vectorises
                for k in range(block):
                    out[k] = left * pair[k]
        return
    count = sizes[0]
    for k in range(count):
        xi[k] = mu[0, k]
    for i in range(1, n):
        m = sizes[i]
        # Expand in place from the end, so that no entry is overwritten before it is read.
        for l in range(count - 1, -1, -1):
            value = xi[l]
            for k in range(m - 1, -1, -1):
                xi[l * m + k] = value * mu[i, k]
        count *= m


@njit
def euler(value, step, xi):
    """``value + step * xi``, rounded twice as numpy rounds it (compiled without contraction, so it
    stays two operations where a function with ``fused`` sums inlines it)."""
    return value + step * xi


@njit(reassociate=True, fused=True)
def advance_row(row, step, pending_xi, floor, xi):
    """The held-back Euler step of one row and its estimate at the new basis, in one pass over it.

    ``row[l] = max(row[l] + step * pending_xi[l], floor)`` in place, with numpy's roundings
    (:func:`euler`: the values are :meth:`AdaptiveApproximators.update`'s bit for bit); returns
    ``(row . xi, ||row||^2)`` after the step, summed re-associated with fused multiply-adds (SIMD).
    With ``step = 0`` and ``floor = -inf`` the row keeps its values (a ``-0.0`` becomes ``+0.0``)
    and the pass is the estimate alone, summed in the same order.
    """
    estimate = 0.0
    total = 0.0
    for l in range(row.shape[0]):
        value = euler(row[l], step, pending_xi[l])
        if value < floor:  # a NaN stays NaN, as np.maximum keeps it
            value = floor
        row[l] = value
        total += value * value
        estimate += value * xi[l]
    return estimate, total


@njit(reassociate=True)
def rescale_row(row, factor, floor):
    """``row *= factor``, floored again; returns ``||row||^2`` (the projection onto a ball)."""
    total = 0.0
    for l in range(row.shape[0]):
        value = row[l] * factor
        if value < floor:
            value = floor
        row[l] = value
        total += value * value
    return total


@njit
def basis_slot(pending):
    """Which of a simulation's two basis buffers the next basis goes to: the one the pending step
    does not read (``pending[0]`` is 0 for no pending step, else 1 + the buffer it reads)."""
    return 1 if pending[0] == 1.0 else 0


@njit
def advance_and_estimate(theta, pending, bases, slot, radius, floor, norms, estimates):
    """The pending Euler step of ``theta`` with its projection, and the estimates at a new basis, in one pass.

    An adaptive step ``theta_j += steps_j xi(x_k)`` (:meth:`AdaptiveApproximators.update`) needs
    ``u_k``, known only after the estimates at ``x_k``; it is therefore held back
    (``pending = (1 + buffer of xi(x_k), steps...)``) and applied at the start of the next call, in
    the pass over ``theta`` that estimates at ``x_{k+1}``: ``theta`` is read and written once per
    step instead of read twice and written once. The numbers are those of the step applied at
    once, then projected (floor, ball, floor), then estimated.

    One simulation: ``theta`` ``(n_functions, n_rules)``, ``pending`` ``(1 + n_functions,)``,
    ``bases`` ``(2, n_rules)`` (the pending step's basis and, in buffer ``slot``
    (:func:`basis_slot`), the new one), ``radius``, ``floor`` ``(n_functions,)`` (``inf``, ``-inf``
    for none); ``norms`` (the rows' norms after the step, written only where a step was pending)
    and ``estimates`` ``(n_functions,)``. No step is pending after the call. Every estimate is
    summed by :func:`advance_row`, so that applying the step early (:func:`settle`) changes no
    later number.
    """
    xi = bases[slot]
    held = int(pending[0]) - 1
    for j in range(theta.shape[0]):
        if held >= 0:
            estimate, total = advance_row(theta[j], pending[1 + j], bases[held], floor[j], xi)
            norm = math.sqrt(total)
            if norm > radius[j]:
                norm = math.sqrt(rescale_row(theta[j], radius[j] / norm, floor[j]))
                estimate, total = advance_row(theta[j], 0.0, xi, -math.inf, xi)
            norms[j] = norm
        else:
            estimate, total = advance_row(theta[j], 0.0, xi, -math.inf, xi)
        estimates[j] = estimate
    pending[0] = 0.0


@njit
def settle(theta, pending, bases, radius, floor, norms, estimates):
    """Apply the pending steps of a batch now (:func:`advance_and_estimate`, estimates discarded).

    ``theta`` ``(B, n_functions, n_rules)``, ``pending`` ``(B, 1 + n_functions)``, ``bases``
    ``(B, 2, n_rules)``, ``radius``, ``floor``, ``norms`` ``(B, n_functions)``; ``estimates``
    ``(n_functions,)`` is scratch. Afterwards ``theta`` and ``norms`` are what
    :meth:`AdaptiveApproximators.update` leaves, and the next step gives the bits it would have
    given without this call.
    """
    for b in range(theta.shape[0]):
        if pending[b, 0] != 0.0:
            held = int(pending[b, 0]) - 1
            advance_and_estimate(theta[b], pending[b], bases[b], held, radius[b], floor[b], norms[b], estimates)
