"""Pydantic building blocks shared by the scenario schema and the controllers' configurations.

Every model forbids unknown keys, so a typo in a scenario is an error, not a
silently ignored setting. Numbers may be written as constant expressions
(``-pi/6``, ``5.5*pi/180``), evaluated by the safe evaluator of
:mod:`fuzzy_sm.sim.expressions`.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal, Union

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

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
#: Ceilings of a fuzzy partition: the seeds use at most 7 sets on 4 inputs.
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
