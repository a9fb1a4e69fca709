"""Fuzzy basis functions over a full grid of per-input fuzzy sets.

A rule base that contains every combination of one set per input (the "grid"),
with singleton fuzzifier, product inference and centre-average defuzzification,
has the fuzzy basis functions (paper 001 eqs. (6)-(8), docs/controllers/fuzzy_systems.md §2)

    xi_l(x) = prod_i mu_{i,k_i(l)}(x_i) / sum_l' prod_i mu_{i,k_i(l')}(x_i).

Because the denominator of a full grid factorises, sum_l' prod_i mu = prod_i sum_k mu_{i,k},
xi is the Kronecker product of the per-input *normalised* membership vectors
mu_i / sum_k mu_{i,k}. That costs one multiplication per rule instead of one per
rule and input, and is how it is computed here. Rule order is C order with the
first input slowest.

Everything is batch-first: ``x`` has shape ``(..., n_inputs)`` and the basis
``(..., n_rules)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .membership import MembershipFunction

# A row of memberships that all underflow (e.g. Gaussians far from every centre,
# with no shoulder sets) would give 0/0; adding this gives xi = 0 there instead of
# NaN, and changes no sum above 1e-284 (it is far below their last bit).
_TINY = 1e-300

#: The most rules of a grid: the papers' largest is 7^4 = 2401 (paper 000). A grid costs
#: memory and time per rule and step, times the batch of a sweep; beyond this a typo
#: (``sets: 1.0e12``) would exhaust the memory instead of being an error.
MAX_RULES = 20_000


class FuzzyBasis:
    """Normalised product basis of a grid of fuzzy sets (one list per input).

    Parameters
    ----------
    partitions:
        ``partitions[i]`` is the list of membership functions of input ``i``.
    input_ranges:
        Optional ``(low, high)`` per input (or ``None`` for no clipping). Inputs
        are clipped to their range first, so that the outer sets act as shoulders
        (paper 000 clips to [-3, 3]: docs/controllers/hierarchical_smc.md §8).
    """

    def __init__(
        self,
        partitions: Sequence[Sequence[MembershipFunction]],
        input_ranges: Sequence[tuple[float, float] | None] | None = None,
    ):
        if not partitions or any(len(p) == 0 for p in partitions):
            raise ValueError("every input needs at least one fuzzy set")
        self.partitions = tuple(tuple(p) for p in partitions)
        self.n_inputs = len(self.partitions)
        self.sizes = tuple(len(p) for p in self.partitions)
        self.n_rules = math.prod(self.sizes)
        if self.n_rules > MAX_RULES:
            raise ValueError(f"{' x '.join(map(str, self.sizes))} = {self.n_rules} rules, more than the ceiling "
                             f"of {MAX_RULES} rules of a fuzzy grid: use fewer sets per input")
        self._max_size = max(self.sizes)

        if input_ranges is None:
            input_ranges = [None] * self.n_inputs
        if len(input_ranges) != self.n_inputs:
            raise ValueError(f"{len(input_ranges)} input ranges for {self.n_inputs} inputs")
        self.input_ranges = tuple(None if r is None else (float(r[0]), float(r[1])) for r in input_ranges)
        if any(r is not None and not r[0] < r[1] for r in self.input_ranges):
            raise ValueError("an input range must have low < high")
        self._clip = any(r is not None for r in self.input_ranges)
        self._low = np.array([-np.inf if r is None else r[0] for r in self.input_ranges])
        self._high = np.array([np.inf if r is None else r[1] for r in self.input_ranges])

        # Sort the (input, set) entries by family, so that each family is one
        # contiguous slice evaluated by a single call on the affine arguments
        # w = (z_input - center) * gain of all its entries.
        cells = [(type(mf).family, i, k, mf) for i, p in enumerate(self.partitions) for k, mf in enumerate(p)]
        rank = {family: r for r, family in enumerate(dict.fromkeys(c[0] for c in cells))}
        entries = sorted(cells, key=lambda c: (rank[c[0]], c[1], c[2]))
        self._inputs = np.array([e[1] for e in entries])
        self._centers = np.array([e[3].center for e in entries], dtype=float)
        self._gains = np.array([e[3].gain for e in entries], dtype=float)
        self._families = []
        for family in dict.fromkeys(e[0] for e in entries):
            positions = [j for j, e in enumerate(entries) if e[0] == family]
            self._families.append((type(entries[positions[0]][3]).shape, slice(positions[0], positions[-1] + 1)))
        # Where each grid cell (input, set) finds its value; padding cells point
        # past the end, at an appended zero.
        n_entries = len(entries)
        position = {(e[1], e[2]): j for j, e in enumerate(entries)}
        order = [position.get((i, k), n_entries) for i in range(self.n_inputs) for k in range(self._max_size)]
        self._padded = n_entries < self.n_inputs * self._max_size
        self._order = None if order == list(range(n_entries)) else np.array(order)
        self._four_equal = self.n_inputs == 4 and len(set(self.sizes)) == 1

    def memberships(self, x) -> np.ndarray:
        """Per-input normalised memberships, shape ``(..., n_inputs, max_sets)``.

        Inputs with fewer sets than the largest partition are padded with zeros.
        """
        z = np.asarray(x, dtype=float)[..., : self.n_inputs]
        if z.shape[-1] != self.n_inputs:
            raise ValueError(f"expected {self.n_inputs} inputs, got shape {z.shape}")
        if self._clip:
            z = np.minimum(np.maximum(z, self._low), self._high)
        w = (z[..., self._inputs] - self._centers) * self._gains
        if len(self._families) == 1:
            values = self._families[0][0](w)
        else:
            values = np.empty_like(w)
            for shape, part in self._families:
                values[..., part] = shape(w[..., part])
        if self._padded:
            values = np.concatenate([values, np.zeros(values.shape[:-1] + (1,))], axis=-1)
        if self._order is not None:
            values = values[..., self._order]
        grades = values.reshape(values.shape[:-1] + (self.n_inputs, self._max_size))
        return grades / (grades.sum(axis=-1, keepdims=True) + _TINY)

    def __call__(self, x) -> np.ndarray:
        """The basis vector xi(x), shape ``(..., n_rules)``; xi >= 0 and sum(xi) = 1."""
        mu = self.memberships(x)
        batch = mu.shape[:-2]
        if self._four_equal:
            # The papers' case (four states, one partition): a balanced pair of outer
            # products, 3x faster than the general fold for a single state.
            a = (mu[..., 0, :, None] * mu[..., 1, None, :]).reshape(batch + (-1, 1))
            b = (mu[..., 2, :, None] * mu[..., 3, None, :]).reshape(batch + (1, -1))
            return (a * b).reshape(batch + (-1,))
        xi = mu[..., 0, : self.sizes[0]]
        for i in range(1, self.n_inputs):
            xi = (xi[..., :, None] * mu[..., i, None, : self.sizes[i]]).reshape(batch + (-1,))
        return xi

    def __repr__(self) -> str:
        return f"FuzzyBasis(sizes={self.sizes}, n_rules={self.n_rules})"
