"""Single-input single-output Mamdani fuzzy systems (min implication, max aggregation, centroid).

Paper 004 replaces the saturation of sliding-mode control by a seven-rule Mamdani
table ``S -> alpha`` (docs/controllers/vsc.md §4.1). The engine here is
general: any input and output sets, any rule list ``input set -> output set``,
the output universe discretised for the centroid. :meth:`Mamdani.tabulate` turns
it into a piecewise-linear lookup (``np.interp``), which is what a control loop
should call: the exact centroid costs a pass over the whole output grid per input.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .membership import MembershipFunction, Triangular


class Mamdani:
    """``y = centroid( max_r min(mu_in_r(z), mu_out_r(y)) )`` over a discretised output universe."""

    def __init__(
        self,
        input_sets: Sequence[MembershipFunction],
        output_sets: Sequence[MembershipFunction],
        rules: Sequence[tuple[int, int]],
        universe: tuple[float, float],
        resolution: int = 401,
        input_range: tuple[float, float] | None = None,
    ):
        if not rules:
            raise ValueError("a Mamdani system needs at least one rule")
        for i, o in rules:
            if not (0 <= i < len(input_sets) and 0 <= o < len(output_sets)):
                raise ValueError(f"rule {i} -> {o} refers to a set that does not exist")
        self.input_sets, self.output_sets = tuple(input_sets), tuple(output_sets)
        self.rules = tuple(rules)
        self.input_range = input_range
        self.grid = np.linspace(universe[0], universe[1], resolution)
        # Output membership of each rule's consequent on the grid: (n_rules, resolution).
        self._consequents = np.stack([self.output_sets[o](self.grid) for _, o in self.rules])

    def firing(self, z) -> np.ndarray:
        """Firing strength of every rule, ``(..., n_rules)``."""
        z = np.asarray(z, dtype=float)
        if self.input_range is not None:
            z = np.clip(z, *self.input_range)
        return np.stack([self.input_sets[i](z) for i, _ in self.rules], axis=-1)

    def __call__(self, z) -> np.ndarray:
        """The exact centroid output, same shape as ``z``."""
        strength = self.firing(z)
        aggregated = np.minimum(strength[..., :, None], self._consequents).max(axis=-2)
        total = aggregated.sum(axis=-1)
        if np.any(total == 0):
            raise ValueError("no rule fires for some input: the input sets do not cover it")
        return (aggregated * self.grid).sum(axis=-1) / total

    def tabulate(self, low: float, high: float, points: int = 2001) -> "Tabulated":
        """A linear interpolation of the system on ``[low, high]`` (clamped outside)."""
        z = np.linspace(low, high, points)
        return Tabulated(z, self(z))


class Tabulated:
    """A tabulated scalar function, evaluated by linear interpolation (constant outside the table)."""

    def __init__(self, z: np.ndarray, y: np.ndarray):
        self.z, self.y = np.asarray(z, dtype=float), np.asarray(y, dtype=float)

    def __call__(self, z) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        return np.interp(z.ravel(), self.z, self.y).reshape(z.shape)[()]


def seven_set_saturation(resolution: int = 401) -> Mamdani:
    """Paper 004's fuzzy saturation (docs/controllers/fuzzy_systems.md §3, ambiguity A20).

    Inputs NB..PB and outputs LL..LR: triangles at ``k/3``, ``k = -3..3``, half-base
    ``1/3``; the input clipped to ``[-1, 1]`` (the outer sets act as shoulders); rules
    NB->LL, ..., PB->LR (the paper's Table 1); min-max inference, centroid over
    ``[-4/3, 4/3]`` with 401 points, so the outer output triangles are complete.
    """
    centres = [k / 3 for k in range(-3, 4)]
    sets = [Triangular(c, 1 / 3) for c in centres]
    return Mamdani(sets, sets, [(k, k) for k in range(7)], (-4 / 3, 4 / 3), resolution, input_range=(-1.0, 1.0))
