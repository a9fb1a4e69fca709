"""Reference kinds (constant, sine, expression), registered in :data:`~fuzzy_sm.registry.REFERENCES`."""

from __future__ import annotations

from typing import Literal

from ..registry import register_reference
from ..schema import ExpressionText, NonNegativeNumber, Number, Strict
from ..sim.expressions import Expression, ExpressionError
from ..sim.references import Constant, ExpressionTrajectory, Sine


class ConstantReference(Strict):
    type: Literal["constant"]
    value: Number = 0.0
    time: NonNegativeNumber = 0.0  # a step at this time ...
    initial: Number = 0.0  # ... from this value


class SineReference(Strict):
    type: Literal["sine"]
    amplitude: Number
    omega: Number = 1.0
    phase: Number = 0.0
    offset: Number = 0.0


class ExpressionReference(Strict):
    type: Literal["expression"]
    value: ExpressionText
    rate: ExpressionText
    acceleration: ExpressionText


def _constant(spec: ConstantReference, context, where):
    return Constant(spec.value, spec.time, spec.initial)


def _sine(spec: SineReference, context, where):
    return Sine(spec.amplitude, spec.omega, spec.phase, spec.offset)


def _expression(spec: ExpressionReference, context, where):
    exprs = {}
    for part in ("value", "rate", "acceleration"):
        try:
            exprs[part] = Expression(getattr(spec, part), ("t",))
        except ExpressionError as err:
            context.fail(f"{where}.{part}", str(err))
    return ExpressionTrajectory(**exprs)


register_reference(ConstantReference, _constant, label="a constant, or a step at `time` from `initial`")
register_reference(SineReference, _sine, label="offset + amplitude sin(omega t + phase)")
register_reference(ExpressionReference, _expression, label="expressions of t for the value, rate and acceleration")
