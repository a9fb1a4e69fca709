"""Membership functions of one input, evaluated element-wise on arrays of any shape.

Every family here is a fixed *shape* of an affine argument ``w = (z - center) * gain``:

==============  ===============================  =======================================
family          parameters (gain)                shape(w)
==============  ===============================  =======================================
gaussian        center, sigma (1/sigma)          exp(-w^2 / 2)
triangular      center, half_width (1/hw)        max(0, 1 - |w|)
sigmoid         center, slope (-slope)           exp(-log(1 + exp(w))) = 1 / (1 + exp(-slope (z - c)))
==============  ===============================  =======================================

That lets :class:`fuzzy_sm.fuzzy.FuzzyBasis` evaluate every set of every input
with one affine step and one call per family. The logistic is written with
``logaddexp``, which never overflows (paper 001's shoulders see arguments of
hundreds when a state runs away) and keeps full relative accuracy in its tails.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass
from typing import ClassVar

import numpy as np


@dataclass(frozen=True)
class MembershipFunction:
    """Base class: a named family, its parameters, and its standard shape."""

    family: ClassVar[str]

    @property
    def parameters(self) -> tuple[float, ...]:
        return astuple(self)

    # Every family has a ``center`` field and a ``gain`` property (see the table above).

    @staticmethod
    def shape(w: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def __call__(self, z) -> np.ndarray:
        return self.shape((np.asarray(z, dtype=float) - self.center) * self.gain)


@dataclass(frozen=True)
class Gaussian(MembershipFunction):
    """``exp(-((z - center) / sigma)**2 / 2)``.

    Paper 001's NM..PM sets ``exp(-(z - c)**2)`` are ``sigma = 1/sqrt(2)``
    (docs/controllers/hierarchical_smc.md §8, ambiguity A4); paper 002 uses this form directly.
    """

    center: float
    sigma: float
    family: ClassVar[str] = "gaussian"

    def __post_init__(self):
        if not self.sigma > 0:
            raise ValueError(f"gaussian sigma must be > 0, got {self.sigma}")

    @property
    def gain(self):
        return 1.0 / self.sigma

    @staticmethod
    def shape(w):
        return np.exp(-0.5 * np.square(w))


@dataclass(frozen=True)
class Triangular(MembershipFunction):
    """``max(0, 1 - |z - center| / half_width)``: paper 000's seven sets (docs/controllers/hierarchical_smc.md §8)."""

    center: float
    half_width: float
    family: ClassVar[str] = "triangular"

    def __post_init__(self):
        if not self.half_width > 0:
            raise ValueError(f"triangular half_width must be > 0, got {self.half_width}")

    @property
    def gain(self):
        return 1.0 / self.half_width

    @staticmethod
    def shape(w):
        return np.maximum(0.0, 1.0 - np.abs(w))


@dataclass(frozen=True)
class Sigmoid(MembershipFunction):
    """Logistic shoulder ``1 / (1 + exp(-slope (z - center)))``.

    Paper 001's NB is ``slope = -5, center = -2`` and PB ``slope = 5, center = 2``.
    """

    center: float
    slope: float
    family: ClassVar[str] = "sigmoid"

    def __post_init__(self):
        if self.slope == 0:
            raise ValueError("sigmoid slope must be non-zero")

    @property
    def gain(self):
        return -self.slope

    @staticmethod
    def shape(w):
        return np.exp(-np.logaddexp(0.0, w))


FAMILIES: dict[str, type[MembershipFunction]] = {
    cls.family: cls for cls in (Gaussian, Triangular, Sigmoid)
}
