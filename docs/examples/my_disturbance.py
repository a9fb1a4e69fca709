"""A plugin: a disturbance kind of your own, ``sine_push``, a sinusoidal force on a named body.

Run it on the bundled cart-pole, with no edit to fuzzy_sm::

    fuzzy-sm run docs/examples/my_disturbance.yaml --plugin docs/examples/my_disturbance.py

or from Python: ``fuzzy_sm.load_plugin("docs/examples/my_disturbance.py")``.

A disturbance kind is two things, registered together with
:func:`fuzzy_sm.register_disturbance`: its config, a pydantic model whose ``type``
field is the name scenarios give (validated like the built-in kinds, with the same
one-line errors), and its builder, ``build(spec, context, where, index)``, which
returns the runtime disturbance. ``context`` (:class:`fuzzy_sm.scenario.BuildContext`)
holds the model, the plant and the time step, finds bodies by name and reports a
problem at ``where`` (``disturbances[0]``) in one line. Here the runtime object is a
:class:`~fuzzy_sm.sim.disturbances.BodyWrench` whose amplitude is a signal of time.
"""

from typing import Literal

import numpy as np

from fuzzy_sm import register_disturbance
from fuzzy_sm.schema import Number, PositiveNumber, Strict
from fuzzy_sm.sim.disturbances import BodyWrench
from fuzzy_sm.sim.signals import Signal


class SinePushConfig(Strict):
    """A force ``amplitude sin(2 pi frequency t + phase)`` along ``direction`` (world frame) on ``body``."""

    type: Literal["sine_push"]
    body: str
    amplitude: Number  # N
    frequency: PositiveNumber = 1.0  # Hz
    phase: Number = 0.0  # rad
    direction: tuple[Number, Number, Number] = (1.0, 0.0, 0.0)
    name: str | None = None
    scale: Number = 1.0  # multiplies the force: a single number to sweep


class SineWave(Signal):
    """sin(omega t + phase): the same for every run of a batch."""

    def __init__(self, omega: float, phase: float):
        self.omega, self.phase = omega, phase

    def value(self, step, t, environment):
        return np.sin(self.omega * t + self.phase)


def build_sine_push(spec: SinePushConfig, context, where: str, index: int) -> BodyWrench:
    body = context.body(spec.body, f"{where}.body")
    direction = np.array(spec.direction)
    norm = float(np.linalg.norm(direction))
    if not norm > 0:
        context.fail(f"{where}.direction", "expected a non-zero vector")
    return BodyWrench(body, spec.amplitude * direction / norm, np.zeros(3), name=spec.name or f"sine_push{index + 1}",
                      scale=spec.scale, amplitude=SineWave(2 * np.pi * spec.frequency, spec.phase))


register_disturbance(SinePushConfig, build_sine_push, label="a sinusoidal force on a body (a plugin)")
