"""The ``sensors:`` section: what the controller sees (docs/bench.md, "Sensors" and "Timing").

:class:`SensorsConfig` validates the section's shape (a negative std, ``cutoff`` without
``source: filtered``, ...); :func:`build_sensors` checks it against the compiled model and
the control period (joint names, encoders on hinges only, jitter shorter than the period)
and makes the run's :class:`~fuzzy_sm.sim.sensors.Sensors`.
"""

from __future__ import annotations

import math
import zlib
from typing import Annotated, Literal

import mujoco
import numpy as np
from pydantic import Field, model_validator

from ..schema import NonNegativeNumber, Number, PositiveNumber, Strict
from ..sim.sensors import Sensors

#: The key of a per-joint mapping that stands for every joint (a named joint overrides it).
ALL = "all"


class JointSensorConfig(Strict):
    """One joint's position sensor: Gaussian std, constant bias, quantisation (joint units)."""

    noise: NonNegativeNumber | None = None
    bias: Number | None = None
    resolution: NonNegativeNumber | None = None
    #: An encoder on a hinge: a step of 2 pi / counts (instead of ``resolution``).
    counts_per_revolution: Annotated[int, Field(gt=0)] | None = None

    @model_validator(mode="after")
    def _one_step(self):
        if self.resolution is not None and self.counts_per_revolution is not None:
            raise ValueError("give resolution or counts_per_revolution, not both")
        return self


class VelocityConfig(Strict):
    """Where the controller's velocities come from: measured, or estimated from the measured positions."""

    source: Literal["measured", "difference", "filtered"] = "measured"
    cutoff: PositiveNumber | None = None  # Hz, the filtered derivative's cut-off
    noise: dict[str, NonNegativeNumber] = Field(default_factory=dict)  # std per joint or `all`, measured only

    @model_validator(mode="after")
    def _source_fields(self):
        if self.source == "filtered" and self.cutoff is None:
            raise ValueError("source: filtered needs a cutoff (Hz)")
        if self.source != "filtered" and self.cutoff is not None:
            raise ValueError(f"cutoff is only for source: filtered, not {self.source}")
        if self.source != "measured" and self.noise:
            raise ValueError(f"noise is only for source: measured (source: {self.source} derives the velocities "
                             "from the measured positions)")
        return self


class SensorsConfig(Strict):
    """The whole section; every knob off by default."""

    position: dict[str, JointSensorConfig] = Field(default_factory=dict)
    velocity: VelocityConfig = Field(default_factory=VelocityConfig)
    delay: Annotated[int, Field(ge=0, le=100_000)] = 0  # whole control periods
    jitter: NonNegativeNumber = 0.0  # s, shorter than the control period
    seed: Annotated[int, Field(ge=0)] | None = None  # default: the scenario's seed (the sensors' own stream)


def build_sensors(config: SensorsConfig | None, model: mujoco.MjModel, control_period: float, seed: int,
                  fail) -> Sensors | None:
    """The run's measurement, or None without a ``sensors:`` section; ``fail(field, message)`` reports."""
    if config is None:
        return None
    names = _joints(model, fail)
    hinges = {i for i in range(model.njnt) if int(model.jnt_type[i]) == int(mujoco.mjtJoint.mjJNT_HINGE)}
    bias, noise, step = (np.zeros(model.nq) for _ in range(3))
    for key in config.position:
        _known(key, names, "sensors.position", fail)
    for j, name in enumerate(names):
        fields = _merged(config.position, name)
        bias[j], noise[j] = fields.get("bias", 0.0), fields.get("noise", 0.0)
        if fields.get("counts_per_revolution") is not None:
            if j not in hinges:
                fail(f"sensors.position.{_where(config.position, name, 'counts_per_revolution')}",
                     f"counts_per_revolution is for hinge joints; {name!r} is a slide (give resolution)")
            step[j] = 2.0 * math.pi / fields["counts_per_revolution"]
        else:
            step[j] = fields.get("resolution", 0.0)
    velocity_noise = np.zeros(model.nv)
    for key in config.velocity.noise:
        _known(key, names, "sensors.velocity.noise", fail)
    for j, name in enumerate(names):
        velocity_noise[j] = config.velocity.noise.get(name, config.velocity.noise.get(ALL, 0.0))
    timestep = float(model.opt.timestep)
    if not config.jitter < control_period:
        fail("sensors.jitter", f"expected less than the control period ({control_period:g} s), got {config.jitter:g}")
    jitter_steps = math.floor(config.jitter / timestep * (1 + 1e-12))
    own = config.seed if config.seed is not None else seed
    stream = np.random.SeedSequence(own, spawn_key=(zlib.crc32(b"sensors"),))
    return Sensors(bias, noise, step, velocity_noise, config.velocity.source, config.velocity.cutoff or 0.0,
                   config.delay, jitter_steps, stream, control_period)


def _joints(model: mujoco.MjModel, fail) -> list[str]:
    """The model's joint names, in qpos order; every joint must be a hinge or a slide."""
    names = []
    for i in range(model.njnt):
        name = model.joint(i).name or f"joint {i}"
        if int(model.jnt_type[i]) not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            fail("sensors", f"the model's joint {name!r} is a ball or free joint; sensors measure hinges and slides")
        names.append(name)
    return names


def _known(key: str, names: list[str], where: str, fail) -> None:
    if key != ALL and key not in names:
        fail(f"{where}.{key}", f"no joint {key!r} in the model; expected {ALL} or one of: {', '.join(names)}")


def _merged(position: dict[str, JointSensorConfig], name: str) -> dict:
    """The joint's fields: those given under its name, the others from ``all``."""
    merged = {}
    for key in (ALL, name):
        if key in position:
            given = position[key].model_dump(exclude_none=True)
            if key == name and ("resolution" in given or "counts_per_revolution" in given):
                merged.pop("resolution", None)  # the joint's own step replaces all's, of either kind
                merged.pop("counts_per_revolution", None)
            merged.update(given)
    return merged


def _where(position: dict[str, JointSensorConfig], name: str, field: str) -> str:
    """Which key of ``position`` gave a joint's ``field`` (for the message)."""
    own = position.get(name)
    return f"{name}.{field}" if own is not None and getattr(own, field) is not None else f"{ALL}.{field}"


__all__ = ["ALL", "JointSensorConfig", "SensorsConfig", "VelocityConfig", "build_sensors"]
