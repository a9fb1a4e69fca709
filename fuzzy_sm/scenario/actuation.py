"""The scenario's ``actuators:`` section: what reaches the plant (docs/bench.md, "Actuators").

Every knob is off by default, and a scenario without the section runs as it did before
it existed, bit for bit. Each knob is a number for every input, or a mapping of the
plant's input names (``plant.input_names``) and ``all`` to numbers (a named input
overrides ``all``); ``saturation`` may also be ``model``, the model's own
``ctrlrange x gear`` / ``forcerange``. :func:`actuation` builds the runtime
:class:`~fuzzy_sm.sim.actuation.Actuation`, :func:`lag_model` the model with MuJoCo's filter
dynamics where a lag is asked for.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

import mujoco
import numpy as np
from pydantic import BeforeValidator

from ..plants.actuators import actuators_of
from ..schema import Strict, _number
from ..sim.actuation import Actuation, lagged_model
from .errors import _shown


def _per_input(positive: bool, allow_model: bool = False):
    """A validator of one knob: ``None``, a number (``> 0`` or ``>= 0``), ``{input|all: number}``, or ``model``."""
    what = "a positive number" if positive else "a number >= 0"

    def check(value):
        if value is None or (allow_model and value == "model"):
            return value
        if isinstance(value, dict):
            if not value:
                raise ValueError(f"expected {what} or {{<input>|all: {what}}}, got an empty mapping")
            return {str(key): check_number(number, f"{key}: ") for key, number in value.items()}
        return check_number(value, "")

    def check_number(value, where: str) -> float:
        try:
            number = _number(value)
        except ValueError as err:
            raise ValueError(f"{where}{err}") from None
        if not (number > 0 if positive else number >= 0):
            raise ValueError(f"{where}expected {what}{' or model' if allow_model and not where else ''}, "
                             f"got {_shown(value)}")
        return number

    return BeforeValidator(check)


Knob = dict[str, float] | float | None


class ActuatorsConfig(Strict):
    """``actuators:`` (docs/scenarios.md, "actuators"): what the actuator does to the commanded ``u``."""

    #: ``null`` (none), ``model`` (the MJCF's ctrlrange x gear / forcerange), a symmetric bound in physical
    #: units, or ``{input: bound, all: bound}``.
    saturation: Annotated[Knob | Literal["model"], _per_input(True, allow_model=True)] = None
    #: Physical units per second, applied at the control period (the command is held between periods).
    rate_limit: Annotated[Knob, _per_input(True)] = None
    #: s: the time constant of a first-order lag, MuJoCo's own filter actuator dynamics.
    lag: Annotated[Knob, _per_input(True)] = None
    #: Physical units: ``|u| <= d`` gives 0, beyond it ``u - d sign(u)``.
    dead_zone: Annotated[Knob, _per_input(False)] = None

    @property
    def empty(self) -> bool:
        return all(getattr(self, name) is None for name in ("saturation", "rate_limit", "lag", "dead_zone"))


def _values(knob, names: tuple[str, ...], where: str, fail) -> list[float | None]:
    """One value per input (``None``: off for that input) from a number or ``{input|all: number}``."""
    if knob is None:
        return [None] * len(names)
    if not isinstance(knob, dict):
        return [float(knob)] * len(names)
    for key in knob:
        if key != "all" and key not in names:
            fail(f"{where}.{key}", f"not an input of the plant; expected all or one of: {', '.join(names)}")
    return [knob.get(name, knob.get("all")) for name in names]


def _model_bounds(model: mujoco.MjModel, plant, fail) -> tuple[list[float], list[float]]:
    """The model's own bounds of each input in physical units: MuJoCo's clamp chain at ``u = -inf, inf``."""
    found = actuators_of(model)
    if found is None or len(found) != plant.n_inputs or getattr(plant, "inputs_as_wrenches", False):
        fail("actuators.saturation", "model: the plant's inputs are not the model's motors one for one, so the "
             "model has no ctrlrange or forcerange of its inputs; give a bound in physical units instead")
    lows, highs = [], []
    for name, actuator in zip(plant.input_names, found, strict=True):
        low, high = sorted(float(v) for v in actuator.applied(np.array([-math.inf, math.inf])))
        if not (math.isfinite(low) and math.isfinite(high)):
            fail("actuators.saturation", f"model: the actuator of {name} ({actuator.name}) has no ctrlrange or "
                 "forcerange in the model; give a bound in physical units instead")
        lows.append(low)
        highs.append(high)
    return lows, highs


def lag_model(config: ActuatorsConfig | None, model_path: Path, model: mujoco.MjModel, plant, fail,
              prepare) -> mujoco.MjModel:
    """The run's model: ``model`` itself without a lag; with one, the model recompiled from its file with MuJoCo's
    filter dynamics on the lagged actuators (``prepare(model)`` then applies what the build applied to ``model``:
    the plant's parameters, the time step and integrator)."""
    taus = _values(config.lag if config else None, plant.input_names, "actuators.lag", fail)
    if all(tau is None for tau in taus):
        return model
    if getattr(plant, "inputs_as_wrenches", False) or actuators_of(model) is None or model.nu != plant.n_inputs:
        fail("actuators.lag", "the plant's inputs are not the model's motors one for one (MuJoCo's filter "
             "dynamics lag a motor); this plant cannot take a lag")
    try:
        spec = mujoco.MjSpec.from_file(str(model_path))
        lagged = lagged_model(spec, taus, int(model.opt.integrator))
    except ValueError as err:
        fail("actuators.lag", f"MuJoCo cannot compile {model_path.name} with the lag: {' '.join(str(err).split())}")
    prepare(lagged)
    return lagged


def actuation(config: ActuatorsConfig | None, model: mujoco.MjModel, plant, control_period: float,
              fail) -> Actuation | None:
    """The runtime actuator of the scenario (``None`` without an ``actuators:`` section)."""
    if config is None:
        return None
    names, n = plant.input_names, plant.n_inputs
    dead = _values(config.dead_zone, names, "actuators.dead_zone", fail)
    rate = _values(config.rate_limit, names, "actuators.rate_limit", fail)
    taus = _values(config.lag, names, "actuators.lag", fail)
    if config.saturation == "model":
        low, high = _model_bounds(model, plant, fail)
    else:
        bound = _values(config.saturation, names, "actuators.saturation", fail)
        low = [-b if b is not None else -math.inf for b in bound]
        high = [b if b is not None else math.inf for b in bound]
    wrenched = bool(getattr(plant, "inputs_as_wrenches", False))
    motors = None if wrenched else actuators_of(model)
    if not wrenched and (motors is None or len(motors) != n):
        fail("actuators", "the plant's inputs are not fixed-gain motors of the model one for one, so the force "
             "MuJoCo applies cannot be logged (u_applied)")
    kwargs: dict[str, Any] = {}
    if motors is not None:
        kwargs = dict(gear=[a.gear for a in motors], gain=[a.gain for a in motors],
                      ctrl_range=[a.ctrl_range for a in motors], force_range=[a.force_range for a in motors],
                      act_index=[max(int(model.actuator_actadr[i]), 0) for i in range(n)],
                      lagged=[tau is not None for tau in taus])
    return Actuation(n, dead=None if config.dead_zone is None else [d or 0.0 for d in dead],
                     low=None if config.saturation is None else low, high=None if config.saturation is None else high,
                     rate=None if config.rate_limit is None else [r if r is not None else math.inf for r in rate],
                     control_period=control_period, wrenched=wrenched, **kwargs)


__all__ = ["ActuatorsConfig", "actuation", "lag_model"]
