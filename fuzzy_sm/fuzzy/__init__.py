"""Fuzzy systems: membership functions, the grid fuzzy basis, adaptive approximators."""

from .adaptive import AdaptiveApproximators
from .basis import FuzzyBasis
from .membership import FAMILIES, Gaussian, MembershipFunction, Sigmoid, Triangular

__all__ = [
    "AdaptiveApproximators",
    "FAMILIES",
    "FuzzyBasis",
    "Gaussian",
    "MembershipFunction",
    "Sigmoid",
    "Triangular",
]
