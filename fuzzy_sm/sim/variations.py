"""Time-varying plant parameters: named parameters of the plant changed during a run.

Paper 002 varies its link masses randomly at every resampling instant
(docs/models/two_link_arm.md §3). A :class:`ParameterSchedule` evaluates one :mod:`signal <fuzzy_sm.sim.signals>`
per varied parameter at every physics step and, when a value changes, writes it
into the compiled ``MjModel`` (MuJoCo rebuilds the composite inertia from
``body_mass`` on every step) and has the analytic plant re-read its parameters,
so that the analytic model keeps following MuJoCo. Controllers hold their own
copy of the plant built before the run: they see the nominal parameters only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from .._arrays import unstack
from ..errors import DomainError
from ..plants import Plant
from .signals import Signal


@dataclass
class ParameterVariation:
    name: str
    signal: Signal


class ParameterSchedule:
    def __init__(self, model: mujoco.MjModel, plant: Plant, variations: Sequence[ParameterVariation], timestep: float):
        self.model, self.plant = model, plant
        self.variations = list(variations)
        for variation in self.variations:
            if variation.name not in plant.parameters:
                raise KeyError(variation.name)
            variation.signal.prepare(timestep)
        self.specs = [plant.parameters[v.name] for v in self.variations]
        self.initial = [spec.get(model) for spec in self.specs]
        self.log_names = tuple(v.name for v in self.variations)
        #: The parameters' current values, and whether the last :meth:`apply` changed one.
        self.values = np.array(self.initial, dtype=float)
        self.changed = False
        self._environment: dict = {}

    def __bool__(self) -> bool:
        return bool(self.variations)

    def reset(self) -> None:
        """Restore the parameters the run starts from and restart the signals."""
        for spec, value, variation in zip(self.specs, self.initial, self.variations, strict=True):
            spec.set(self.model, value)
            variation.signal.reset()
        self.values[:] = self.initial
        self.changed = True
        self.plant.refresh(self.model)

    def apply(self, step: int, t: float, x: np.ndarray) -> np.ndarray:
        """Write the parameters' values at physics step ``step`` into the model (``x``: one state, ``(n,)``)."""
        self.changed = False
        env = self._environment
        env["t"] = t
        env.update(zip(self.plant.state_names, unstack(x)))
        changed = False
        for i, (spec, variation) in enumerate(zip(self.specs, self.variations, strict=True)):
            value = float(variation.signal.value(step, t, env))
            if value != self.values[i]:
                if spec.positive and not value > 0:
                    raise DomainError(f"{variation.name} became {value} at t = {t:.4f} s; it must stay positive")
                spec.set(self.model, value)
                self.values[i] = value
                changed = True
        if changed:
            self.plant.refresh(self.model)
        self.changed = changed
        return self.values
