"""Adaptive fuzzy approximators g_hat(x) = theta^T xi(x) with projection.

Several approximators usually share one basis xi(x) (paper 001 learns f_i, b_i and
rho_i for every subsystem from the same rule grid), so one
:class:`AdaptiveApproximators` holds a stack of parameter vectors, one row per
approximated function, shape ``(..., n_functions, n_rules)``. The estimate of
all of them is a single matrix-vector product and the adaptive step a single
rank-one update.

Projection (L.-X. Wang; paper 001 eqs. (38)-(43); docs/controllers/fuzzy_systems.md §5),
in the discrete form every run uses: after each explicit
Euler step, rows with a floor ``delta`` are clipped element-wise to ``>= delta``
and a row whose norm exceeds its radius ``N`` is rescaled back to norm ``N``
(then floored again). Rescaling first would agree whenever the ball is
inactive, which it is in every bundled run (radii 1e4),
and flooring last is what guarantees ``theta_b >= delta`` in every case.
With a floor on a vector whose basis sums to one, ``theta^T xi >= delta``, which
keeps an estimated control gain away from zero.

The compiled law (:func:`fuzzy_sm.fuzzy.kernels.advance_and_estimate`) holds each step back
and applies it in its next pass over ``theta``: :attr:`pending` and :attr:`bases` keep
that step, and reading :attr:`theta` or :attr:`norms` applies it first (:meth:`settle`), so
that they always read as the steps applied at once (docs/performance.md, "Compiled
controller laws").
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._arrays import matvec
from .basis import FuzzyBasis


class AdaptiveApproximators:
    """A stack of ``theta_j^T xi(x)`` sharing one :class:`FuzzyBasis`.

    Parameters
    ----------
    basis:
        The shared fuzzy basis.
    initial:
        Initial value of each row, a constant per row: ``theta_j(0) = initial[j] * 1``
        (because sum(xi) = 1 this makes ``g_hat_j`` start at exactly ``initial[j]``).
    radius:
        Ball radius ``N_j`` of each row (``inf`` for none).
    floor:
        Element-wise lower bound ``delta_j`` of each row (``-inf`` for none).
    """

    def __init__(
        self,
        basis: FuzzyBasis,
        initial: Sequence[float],
        radius: Sequence[float],
        floor: Sequence[float],
    ):
        self.basis = basis
        self.initial = np.asarray(initial, dtype=float)
        self.radius = np.asarray(radius, dtype=float)
        self.floor = np.asarray(floor, dtype=float)
        n = self.initial.shape[0]
        if self.initial.shape != (n,) or self.radius.shape != (n,) or self.floor.shape != (n,):
            raise ValueError("initial, radius and floor need one value per approximated function")
        if np.any(self.radius <= 0):
            raise ValueError("projection radii must be positive")
        if np.any(self.initial < self.floor):
            raise ValueError("an initial value lies below its floor")
        self.n_functions = n
        floored = np.flatnonzero(np.isfinite(self.floor))
        contiguous = floored.size and np.array_equal(floored, np.arange(floored[0], floored[-1] + 1))
        # A slice keeps the floor an in-place operation on a view.
        self._floored = slice(floored[0], floored[-1] + 1) if contiguous else floored
        self._floor_column = self.floor[self._floored, None]
        self._has_floor = bool(floored.size)
        self._bounded = bool(np.any(np.isfinite(self.radius)))
        self._theta: np.ndarray = np.empty((0,))
        self._norms: np.ndarray = np.empty((0,))
        #: ``(..., 1 + n_functions)``: a step held back by the compiled law, ``(1 + b, steps...)``
        #: with its basis in ``bases[..., b, :]`` (``bases`` ``(..., 2, n_rules)``), or ``(0, ...)``.
        self.pending: np.ndarray = np.zeros((1 + n,))
        self.bases: np.ndarray = np.zeros((2, self.basis.n_rules))
        self.reset()

    @property
    def theta(self) -> np.ndarray:
        """``(..., n_functions, n_rules)``: the parameters, any pending step applied (:meth:`settle`)."""
        self.settle()
        return self._theta

    @theta.setter
    def theta(self, value: np.ndarray) -> None:
        self._theta = value
        self.pending[..., 0] = 0.0  # these are the parameters now: a step held for the old ones is dropped

    @property
    def norms(self) -> np.ndarray:
        """``(..., n_functions)``: the rows' norms, any pending step applied (:meth:`settle`)."""
        self.settle()
        return self._norms

    @norms.setter
    def norms(self, value: np.ndarray) -> None:
        self._norms = value

    def settle(self) -> None:
        """Apply a step the compiled law holds back (:func:`fuzzy_sm.fuzzy.kernels.settle`): the same
        numbers as applying it when it was taken, and none of the later steps changes."""
        if not self.pending[..., 0].any():
            return
        from .kernels import per_simulation, settle

        n, rules = self.n_functions, self.basis.n_rules
        theta = self._theta = np.ascontiguousarray(self._theta, dtype=float)
        norms = self._norms = np.ascontiguousarray(self._norms, dtype=float)
        batch = int(np.prod(theta.shape[:-2], dtype=int))
        radius, floor = per_simulation((self.radius, self.floor), (1, 1), batch)
        settle(theta.reshape(batch, n, rules), self.pending.reshape(batch, n + 1),
               self.bases.reshape(batch, 2, rules), radius, floor, norms.reshape(batch, n), np.empty(n))

    def reset(self, batch_shape: tuple[int, ...] = ()) -> None:
        """Start every row (of every batch member) from its constant initial value."""
        shape = tuple(batch_shape) + (self.n_functions, self.basis.n_rules)
        self.pending = np.zeros(tuple(batch_shape) + (1 + self.n_functions,))
        self.bases = np.zeros(tuple(batch_shape) + (2, self.basis.n_rules))
        self.theta = np.broadcast_to(self.initial[:, None], shape).copy()
        self._step = np.empty(shape)
        # An enormous initial value (1e308) overflows the norm to inf: that is the value, not a
        # fault to warn about (the run's own errstate covers the projections that follow).
        with np.errstate(over="ignore"):
            self.norms = np.linalg.norm(self.theta, axis=-1)

    def estimate(self, xi: np.ndarray) -> np.ndarray:
        """All estimates ``theta_j^T xi``, shape ``(..., n_functions)``."""
        # A product and a sum along the contiguous rule axis: numpy sums every row the same
        # way whatever the batch and the memory alignment, so a state in a batch gets the
        # same bits as alone. np.matmul and np.einsum are up to 3x faster here but pick
        # their inner loops by layout and alignment (measured: 1e-14 differences).
        return matvec(self.theta, xi)

    def update(self, rates: np.ndarray, xi: np.ndarray, dt: float) -> None:
        """One explicit Euler step ``theta_j += dt * rates_j * xi``, then projection.

        ``rates`` has shape ``(..., n_functions)``: every adaptive law of the
        papers has the form ``theta_dot = (scalar) * xi(x)``.
        """
        # einsum writes the outer product about 1.6x faster than a broadcast multiply.
        np.einsum("...j,...m->...jm", dt * rates, xi, out=self._step)
        self.theta += self._step
        self.project()

    def project(self) -> None:
        """Discrete projection onto the balls and floors (see module docstring)."""
        theta = self.theta
        if self._has_floor:
            if isinstance(self._floored, slice):
                rows = theta[..., self._floored, :]
                np.maximum(rows, self._floor_column, out=rows)
            else:
                theta[..., self._floored, :] = np.maximum(theta[..., self._floored, :], self._floor_column)
        norms = np.sqrt((theta * theta).sum(axis=-1))  # not einsum: see estimate()
        if self._bounded:
            outside = norms > self.radius
            if outside.any():
                theta *= np.where(outside, self.radius / np.where(outside, norms, 1.0), 1.0)[..., None]
                if self._has_floor:  # rescaling may push a floored row below its floor again
                    theta[..., self._floored, :] = np.maximum(theta[..., self._floored, :], self._floor_column)
                norms = np.sqrt((theta * theta).sum(axis=-1))
        self.norms = norms
