"""Pydantic building blocks shared by the scenario schema and the controllers' configurations.

Every model forbids unknown keys, so a typo in a scenario is an error, not a
silently ignored setting. Numbers may be written as constant expressions
(``-pi/6``, ``5.5*pi/180``), evaluated by the safe evaluator of
:mod:`fuzzy_sm.sim.expressions`.
"""

from __future__ import annotations

import math
from statistics import NormalDist
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from .fuzzy import FuzzyBasis, Gaussian, Sigmoid, Triangular
from .sim.expressions import Expression, ExpressionError, evaluate_constant


class Strict(BaseModel):
    """Base of every configuration model: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def _number(value):
    """A finite float from a number or a constant expression (``.inf``, ``.nan`` and 10**400 are errors).

    Every time, rate, gain and size of a scenario is finite: an infinite one has no
    meaning here and would only fail later, deep in a run (``round(inf)``).
    """
    if isinstance(value, bool):
        raise ValueError("expected a number, got a boolean")
    if isinstance(value, int):
        try:
            return float(value)
        except OverflowError:  # 309 digits or more
            raise ValueError("number too large (the largest is about 1.8e308)") from None
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"expected a finite number, got {value}")
        return value
    if isinstance(value, str):
        try:
            return evaluate_constant(value)
        except ExpressionError as err:
            raise ValueError(f"expected a number or a constant expression such as 'pi/6': {err}") from None
    raise ValueError(f"expected a number, got {type(value).__name__}")


#: A float, also accepted as a constant expression string.
Number = Annotated[float, BeforeValidator(_number)]
PositiveNumber = Annotated[Number, Field(gt=0)]
NonNegativeNumber = Annotated[Number, Field(ge=0)]


def _expression_text(value):
    if isinstance(value, bool):
        raise ValueError("expected an expression, got a boolean")
    if isinstance(value, (int, float)):
        return repr(_number(value))
    if not isinstance(value, str):
        raise ValueError(f"expected an expression string, got {type(value).__name__}")
    try:
        Expression(value, variables=_ANY_VARIABLE)  # syntax and whitelist of functions
    except ExpressionError as err:
        raise ValueError(str(err)) from None
    return value


class _AnyName(frozenset):
    """Accepts every variable name: names are checked later, once the plant is known."""

    def __contains__(self, item):
        return True


_ANY_VARIABLE = _AnyName()

#: An expression string (numbers are accepted too); its variable names are checked
#: against the plant's state when the scenario is built.
ExpressionText = Annotated[str, BeforeValidator(_expression_text)]


def per_subsystem(value: float | list[float], n: int) -> list[float]:
    """A scalar applied to every subsystem, or one value per subsystem."""
    if isinstance(value, (int, float)):
        return [float(value)] * n
    if len(value) != n:
        raise ValueError(f"expected one value or {n} values, got {len(value)}")
    return [float(v) for v in value]


# --- fuzzy sets ------------------------------------------------------------
class GaussianSet(Strict):
    type: Literal["gaussian"]
    center: Number
    sigma: PositiveNumber

    def build(self):
        return Gaussian(self.center, self.sigma)


class TriangularSet(Strict):
    type: Literal["triangular"]
    center: Number
    half_width: PositiveNumber

    def build(self):
        return Triangular(self.center, self.half_width)


class SigmoidSet(Strict):
    type: Literal["sigmoid"]
    center: Number
    slope: Number

    def build(self):
        return Sigmoid(self.center, self.slope)


FuzzySet = Annotated[Union[GaussianSet, TriangularSet, SigmoidSet], Field(discriminator="type")]
#: Ceilings of a fuzzy partition: the papers use at most 7 sets on 4 inputs.
MAX_SETS_PER_INPUT, MAX_INPUTS = 100, 16
SetList = Annotated[list[FuzzySet], Field(min_length=1, max_length=MAX_SETS_PER_INPUT)]


class FuzzyPartition(Strict):
    """Fuzzy sets on the inputs of an approximator.

    ``sets`` is one list used for every input, or ``per_input`` gives one list per
    input; ``range`` optionally clips every input first (``[low, high]``). At most
    ``MAX_SETS_PER_INPUT`` sets per input, and :data:`fuzzy_sm.fuzzy.MAX_RULES` rules in all.
    """

    sets: SetList | None = None
    per_input: Annotated[list[SetList], Field(min_length=1, max_length=MAX_INPUTS)] | None = None
    range: tuple[Number, Number] | None = None

    def build(self, n_inputs: int) -> FuzzyBasis:
        if (self.sets is None) == (self.per_input is None):
            raise ValueError("give exactly one of 'sets' (same sets on every input) or 'per_input'")
        partitions = [self.sets] * n_inputs if self.sets is not None else self.per_input
        if len(partitions) != n_inputs:
            raise ValueError(f"'per_input' needs {n_inputs} lists of sets, got {len(partitions)}")
        return FuzzyBasis(
            [[s.build() for s in p] for p in partitions],
            None if self.range is None else [tuple(self.range)] * n_inputs,
        )


# --- the `sweep:` block of a scenario (its runs are fuzzy_sm.sweep's) ---------------
GRID_KINDS = ("values", "linspace", "logspace")
RANDOM_KINDS = ("uniform", "loguniform", "normal")


class Spec(Strict):
    """One varied field: exactly one of the grid or random kinds."""

    values: list[Number] | None = None
    linspace: tuple[Number, Number, int] | None = None
    logspace: tuple[PositiveNumber, PositiveNumber, int] | None = None  # from a to b (the values, not exponents)
    uniform: tuple[Number, Number] | None = None
    loguniform: tuple[PositiveNumber, PositiveNumber] | None = None
    normal: tuple[Number, PositiveNumber] | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        given = [k for k in GRID_KINDS + RANDOM_KINDS if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"expected exactly one of {', '.join(GRID_KINDS + RANDOM_KINDS)}")
        return self

    @property
    def kind(self) -> str:
        return next(k for k in GRID_KINDS + RANDOM_KINDS if getattr(self, k) is not None)

    @property
    def args(self) -> tuple:
        return tuple(getattr(self, self.kind))

    @property
    def logarithmic(self) -> bool:
        return self.kind in ("logspace", "loguniform")

    def grid(self) -> list[float]:
        if self.kind == "values":
            return [float(v) for v in self.values]
        a, b, n = self.args
        return list(np.linspace(a, b, n) if self.kind == "linspace" else np.geomspace(a, b, n))

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Values from uniform draws ``u`` in (0, 1) (the inverse CDF)."""
        a, b = self.args
        if self.kind == "uniform":
            return a + (b - a) * u
        if self.kind == "loguniform":
            return np.exp(np.log(a) + (np.log(b) - np.log(a)) * u)
        inverse_cdf = NormalDist(a, b).inv_cdf  # the standard library's, no dependency for one function
        return np.array([inverse_cdf(float(v)) for v in np.ravel(u)]).reshape(np.shape(u))


class SweepConfig(Strict):
    """A ``sweep:`` block (in a scenario, or with ``scenarios:`` a sweep file of its own)."""

    vary: dict[str, Spec]
    runs: Annotated[int, Field(ge=1)] | None = None  # random draws (per grid point, if there is a grid)
    method: Literal["random", "lhs"] = "random"
    metrics: list[str] = Field(default_factory=list)  # what the plots show (default: chosen per controller)
    chunk: Annotated[int, Field(ge=1)] | None = None
