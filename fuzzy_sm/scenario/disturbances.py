"""Disturbance kinds (acceleration, joint_torque, input_load, body_force, impulse), registered in
:data:`~fuzzy_sm.registry.DISTURBANCES`: each one's config and its builder."""

from __future__ import annotations

from typing import ClassVar, Literal

import mujoco
import numpy as np
from pydantic import field_validator

from ..registry import register_disturbance
from ..schema import NonNegativeNumber, Number, PositiveNumber, Strict
from ..sim.disturbances import AccelerationDisturbance, BodyWrench, InputLoad, JointTorque, Window, impulse
from .signals import SignalConfig

Vector3 = tuple[Number, Number, Number]


class WindowFields(Strict):
    name: str | None = None
    window: tuple[NonNegativeNumber, Number] | None = None
    scale: Number = 1.0  # multiplies the disturbance: a single number to sweep its amplitude

    @field_validator("window")
    @classmethod
    def _ordered(cls, value):
        if value is not None and not value[1] > value[0]:
            raise ValueError("expected [start, end] with end > start")
        return value


def window_of(spec) -> Window:
    """The time window of a disturbance (``window: [start, end]``; default: the whole run)."""
    return Window(*spec.window) if getattr(spec, "window", None) else Window()


class AccelerationConfig(WindowFields):
    """The papers' acceleration disturbances: ``d1: "1.5*x2**2"`` (signals of t, x1..xn)."""

    signal_fields: ClassVar[tuple[str, ...]] = ("d",)
    type: Literal["acceleration"]
    d: dict[str, SignalConfig]


class JointTorqueConfig(WindowFields):
    """A generalized force on named joints (N m on a hinge, N on a slide), realised as body wrenches."""

    signal_fields: ClassVar[tuple[str, ...]] = ("torque",)
    type: Literal["joint_torque"]
    torque: dict[str, SignalConfig]


class InputLoadConfig(WindowFields):
    """A load added to named plant inputs on the plant side (N on the continuum robot's actuators)."""

    signal_fields: ClassVar[tuple[str, ...]] = ("input",)
    type: Literal["input_load"]
    input: dict[str, SignalConfig]


class BodyForceConfig(WindowFields):
    """A force and/or torque on a named body: a push."""

    type: Literal["body_force"]
    body: str
    force: Vector3 = (0.0, 0.0, 0.0)
    torque: Vector3 = (0.0, 0.0, 0.0)
    point: Vector3 | None = None  # in the body frame; default: the centre of mass
    frame: Literal["world", "body"] = "world"


class ImpulseConfig(Strict):
    """An impulse (N s) and/or angular impulse (N m s) on a body, spread over ``duration``."""

    type: Literal["impulse"]
    name: str | None = None
    scale: Number = 1.0
    body: str
    time: NonNegativeNumber
    impulse: Vector3 = (0.0, 0.0, 0.0)
    angular_impulse: Vector3 = (0.0, 0.0, 0.0)
    duration: PositiveNumber | None = None  # default: one physics step
    point: Vector3 | None = None
    frame: Literal["world", "body"] = "world"


def _acceleration(spec: AccelerationConfig, context, where, index):
    names, channels = context.plant.disturbance_names, {}
    for key, text in spec.d.items():
        if key not in names:
            context.fail(f"{where}.d.{key}", f"unknown channel; expected one of: {', '.join(names)}")
        channels[names.index(key)] = context.signal(text, f"{where}.d.{key}")
    return AccelerationDisturbance(channels, window_of(spec), spec.name or "d", spec.scale)


def _joint_torque(spec: JointTorqueConfig, context, where, index):
    model, channels, names = context.model, {}, {}
    for joint, text in spec.torque.items():
        found = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        if found < 0:
            joints = [model.joint(j).name for j in range(model.njnt)]
            context.fail(f"{where}.torque.{joint}", f"no joint {joint!r}; expected one of: {', '.join(joints)}")
        dof = int(model.jnt_dofadr[found])
        channels[dof], names[dof] = context.signal(text, f"{where}.torque.{joint}"), joint
    return JointTorque(channels, names, window_of(spec), spec.name or f"torque{index + 1}", spec.scale)


def _input_load(spec: InputLoadConfig, context, where, index):
    names, channels, logged = context.plant.input_names, {}, {}
    for key, text in spec.input.items():
        if key not in names:
            context.fail(f"{where}.input.{key}", f"unknown input; expected one of: {', '.join(names)}")
        channels[names.index(key)], logged[names.index(key)] = context.signal(text, f"{where}.input.{key}"), key
    return InputLoad(channels, logged, window_of(spec), spec.name or f"load{index + 1}", spec.scale)


def _point(spec):
    return None if spec.point is None else np.array(spec.point)


def _body_force(spec: BodyForceConfig, context, where, index):
    body = context.body(spec.body, f"{where}.body")
    return BodyWrench(body, np.array(spec.force), np.array(spec.torque), _point(spec), spec.frame,
                      window_of(spec), spec.name or f"push{index + 1}", spec.scale)


def _impulse(spec: ImpulseConfig, context, where, index):
    body = context.body(spec.body, f"{where}.body")
    kick = impulse(body, np.array(spec.impulse), np.array(spec.angular_impulse), spec.time,
                   spec.duration or context.timestep, context.timestep, _point(spec), spec.frame,
                   spec.name or f"impulse{index + 1}")
    kick.scale = spec.scale
    return kick


register_disturbance(AccelerationConfig, _acceleration)
register_disturbance(JointTorqueConfig, _joint_torque)
register_disturbance(InputLoadConfig, _input_load)
register_disturbance(BodyForceConfig, _body_force)
register_disturbance(ImpulseConfig, _impulse)
