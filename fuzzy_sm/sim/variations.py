"""Time-varying plant parameters: named parameters of the plant changed during a run.

Paper 002 varies its link masses randomly at every resampling instant
(docs/models/two_link_arm.md §3). A :class:`ParameterSchedule` evaluates one :mod:`signal <fuzzy_sm.sim.signals>`
per varied parameter at every physics step and, when a value changes, writes it
into the compiled ``MjModel`` (MuJoCo rebuilds the composite inertia from
``body_mass`` on every step) and has the analytic plant re-read its parameters,
so that the analytic model keeps following MuJoCo. Controllers hold their own
copy of the plant built before the run: they see the nominal parameters only.

:meth:`ParameterSchedule.compiled` is the same for one simulation as a generated numba
kernel (:mod:`.variation_kernels`), which the compiled closed loop calls at every
physics step (docs/engine.md, "The compiled path").
"""

from __future__ import annotations

from collections.abc import Sequence
import copy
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
            if plant.parameters[variation.name].choices is not None:  # a switch, docs/models/families.md §4
                raise ValueError(f"{variation.name!r} is a switch, not a parameter that varies during a run")
            variation.signal.prepare(timestep)
        self.specs = [plant.parameters[v.name] for v in self.variations]
        self.initial = [spec.get(model) for spec in self.specs]
        self.log_names = tuple(v.name for v in self.variations)
        #: The parameters' current values, and whether the last :meth:`apply` changed one.
        self.values = np.array(self.initial, dtype=float)
        self.changed = False
        self._environment: dict = {}
        #: Why :meth:`compiled` gave no compiled form (one line), ``None`` when it gave one.
        self.compiled_reason: str | None = None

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
                    raise DomainError(self.domain_message(i, value, t))
                spec.set(self.model, value)
                self.values[i] = value
                changed = True
        if changed:
            self.plant.refresh(self.model)
        self.changed = changed
        return self.values

    def domain_message(self, index: int, value: float, t: float) -> str:
        """What a run that drove variation ``index`` to ``value`` at ``t`` (outside its domain) is told."""
        return f"{self.variations[index].name} became {value} at t = {t:.4f} s; it must stay positive"

    def compiled(self, steps: int):
        """The compiled form of :meth:`apply` for one simulation over a run of ``steps`` physics steps
        (a ``CompiledPart``, :mod:`.variation_kernels`), or ``None``: :attr:`compiled_reason` says why."""
        from .variation_kernels import compile_schedule

        try:
            part = compile_schedule(self, steps)
        except ValueError as why:
            self.compiled_reason = f"the parameter schedule is not compiled: {why}"
            return None
        self.compiled_reason = None
        return part

    def perturbed_plant(self) -> tuple[Plant | None, np.ndarray]:
        """The plant of a copy of the model whose varied parameters all differ from their current values, each
        by another factor, and those values, ``(n_p,)`` (the plant is ``None`` where it cannot be built from
        that copy): what a compiled part that reads the parameters changes with."""
        probe = copy.deepcopy(self.model)
        values = np.array([spec.get(self.model) * (1.5 + 0.25 * i) + 0.25 * (i + 1)
                           for i, spec in enumerate(self.specs)])
        for spec, value in zip(self.specs, values, strict=True):
            spec.set(probe, float(value))
        try:
            return type(self.plant).from_model(probe), values
        except ValueError:
            return None, values

    def finish(self, values: np.ndarray) -> None:
        """After a compiled run: the values it left (``(n_p,)``), and the plant re-read from the model it wrote."""
        if not np.array_equal(values, self.values):
            self.values[:] = values
            self.plant.refresh(self.model)
