"""Signal kinds (random steps, white noise), registered in :data:`~fuzzy_sm.registry.SIGNALS`, and the
signal type of the schema: an expression string or any registered kind."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Discriminator, Tag, create_model, model_validator

from ..registry import SIGNALS, register_signal
from ..schema import ExpressionText, NonNegativeNumber, Number, PositiveNumber, Strict
from ..sim.signals import RandomSteps, WhiteNoise


class RandomStepsConfig(Strict):
    """Uniform on [low, high), held for ``period`` seconds (paper 002's ``rand`` signals)."""

    type: Literal["random_steps"]
    low: Number
    high: Number
    period: PositiveNumber

    @model_validator(mode="after")
    def _ordered(self):
        if not self.high > self.low:
            raise ValueError("expected high > low")
        return self


class RmsOf(Strict):
    """The RMS of a logged signal of another scenario's run (paper 004: "40 % of the input amplitude")."""

    scenario: str  # path, relative to this scenario file
    signal: str  # a column of its trajectory, e.g. tau1
    fraction: PositiveNumber = 1.0
    #: ``final``: the RMS of ``signal - signal(t_f)``, the amplitude of a signal that
    #: settles on a holding value (the continuum robot's gravity- and spring-holding forces).
    about: Literal["zero", "final"] = "zero"


class WhiteNoiseConfig(Strict):
    """Band-limited white noise: ``power`` (two-sided PSD, unit^2/Hz) and ``bandwidth`` (Hz), or
    ``std`` and ``sample_time`` (s), where ``std`` may be ``rms_of`` another run's signal."""

    type: Literal["white_noise"]
    power: PositiveNumber | None = None
    bandwidth: PositiveNumber | None = None
    std: NonNegativeNumber | None = None
    rms_of: RmsOf | None = None
    sample_time: PositiveNumber | None = None
    mean: Number = 0.0

    @model_validator(mode="after")
    def _one_parameterisation(self):
        by_power = self.power is not None and self.bandwidth is not None
        by_std = (self.std is not None) != (self.rms_of is not None) and self.sample_time is not None
        given = sum(v is not None for v in (self.power, self.bandwidth, self.std, self.rms_of, self.sample_time))
        if by_power == by_std or given != 2:
            raise ValueError("give either power and bandwidth, or sample_time and one of std, rms_of")
        return self


def _random_steps(spec: RandomStepsConfig, seed, context, where):
    return RandomSteps(seed, spec.low, spec.high, spec.period)


def _white_noise(spec: WhiteNoiseConfig, seed, context, where):
    if spec.power is not None:
        return WhiteNoise.from_power(seed, spec.power, spec.bandwidth, spec.mean)
    std = spec.std if spec.rms_of is None else context.level(f"{where}.rms_of")
    return WhiteNoise(seed, std, spec.sample_time, spec.mean)


register_signal(RandomStepsConfig, _random_steps)
register_signal(WhiteNoiseConfig, _white_noise)


def _signal_kind(value):
    if isinstance(value, (str, int, float)) and not isinstance(value, bool):
        return "expression"
    if isinstance(value, dict):
        return value.get("type")
    return getattr(value, "type", None)  # a validated kind, as pydantic passes it when the scenario is dumped


def signal_type():
    """A signal: an expression of t and the state, or a registered kind (chosen by its form,
    so that an error is reported against the kind of signal that was meant)."""
    members = [Annotated[ExpressionText, Tag("expression")]]
    members += [Annotated[entry.value, Tag(entry.name)] for entry in SIGNALS.entries()]
    return Annotated[
        Union[tuple(members)],
        Discriminator(_signal_kind, custom_error_type="signal",
                      custom_error_message=f"expected an expression or a signal {{type: {' | '.join(SIGNALS)}, ...}}"),
    ]


#: The signal type as the built-in kinds make it; :func:`with_signals` swaps in the current one.
SignalConfig = signal_type()


def with_signals(config: type, signal) -> type:
    """``config`` with its signal fields (``config.signal_fields``: a signal, or a mapping of signals)
    typed by ``signal``; ``config`` itself when it has none. Field order and names are kept."""
    names = getattr(config, "signal_fields", ())
    if not names or signal is SignalConfig:
        return config
    fields = {}
    for name in names:
        info = config.model_fields[name]
        annotation = dict[str, signal] if getattr(info.annotation, "__origin__", None) is dict else signal
        fields[name] = (annotation, info.default if not info.is_required() else ...)
    return create_model(config.__name__, __base__=config, __module__=config.__module__, __doc__=config.__doc__,
                        **fields)
