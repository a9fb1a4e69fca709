"""Fuzzy systems: membership functions, the grid fuzzy basis, adaptive approximators, Mamdani tables."""

from .adaptive import AdaptiveApproximators
from .basis import MAX_RULES, FuzzyBasis
from .mamdani import Mamdani, Tabulated, seven_set_saturation
from .membership import FAMILIES, Gaussian, MembershipFunction, Sigmoid, Triangular

__all__ = [
    "AdaptiveApproximators",
    "FAMILIES",
    "FuzzyBasis",
    "Gaussian",
    "MAX_RULES",
    "Mamdani",
    "MembershipFunction",
    "Sigmoid",
    "Tabulated",
    "Triangular",
    "seven_set_saturation",
]
