"""Disturbances, injected as real forces through ``data.xfrc_applied``.

Four kinds, all active in a time window ``[start, end)``, each channel driven by
a :mod:`signal <fuzzy_sm.sim.signals>` (an expression of t and the state, random
steps, band-limited white noise):

* :class:`AccelerationDisturbance`: the papers' ``d_i(x, t)``, added to the
  acceleration of the paper's i-th second-order coordinate;
* :class:`JointTorque`: a generalized force on named joints (paper 002's ``T_d``,
  paper 004's noise load on the arm);
* :class:`InputLoad`: a load added to the plant's inputs on the plant side (paper
  004's noise load on the continuum robot's actuator forces), realised as the
  inputs are: through the plant's input wrenches, or as ``B u`` through the map below;
* :class:`BodyWrench`: a force and/or torque on a named body, optionally at a
  point of the body (``torque += (p - com) x F``) and in the body's frame: a push.
  An impulse is a body wrench of given ``integral F dt`` spread over a short window.

The first two are one mechanism: the generalized force ``tau = M(q) delta_qacc +
tau_joints`` (``M`` from the analytic plant, ``delta_qacc`` the plant's mapping of
d onto MuJoCo's coordinates) is realised exactly as body wrenches by
:class:`fuzzy_sm.plants.wrenches.WrenchMap` (docs/models/cartpole.md §5,
docs/models/two_link_arm.md §5, docs/models/double_pendulum.md §5).

:class:`DisturbanceSet` evaluates all of them at the state at the start of each
physics step and overwrites ``xfrc_applied`` (which MuJoCo otherwise keeps from
step to step). :meth:`DisturbanceSet.compiled` is the same for one simulation as a
generated numba kernel (:mod:`.disturbance_kernels`, docs/compiled_expressions.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .._arrays import matvec, unstack
from ..plants import Plant
from ..plants.wrenches import WrenchMap
from .signals import Signal


@dataclass
class Window:
    """A time window ``[start, end)``, turned into physics-step indices ``[first, stop)``."""

    start: float = 0.0
    end: float = math.inf
    first: int = 0
    stop: int = 0

    def prepare(self, timestep: float) -> None:
        # Step k covers [k dt, (k+1) dt); a window edge within 1e-9 dt of a step
        # boundary counts as on it, so that [0.5, 0.51) at dt = 1e-3 is 10 steps.
        self.first = max(0, math.ceil(self.start / timestep - 1e-9))
        self.stop = math.ceil(self.end / timestep - 1e-9) if math.isfinite(self.end) else np.iinfo(np.int64).max

    def contains(self, step: int) -> bool:
        return self.first <= step < self.stop


@dataclass
class AccelerationDisturbance:
    """The papers' acceleration disturbances ``d_i(t, x)``: channel index -> signal."""

    channels: dict[int, Signal]
    window: Window = field(default_factory=Window)
    name: str = "d"
    scale: float = 1.0  # multiplies every channel (a sweepable amplitude)
    needs_kinematics = False

    def add(self, step: int, t: float, environment: dict, out: np.ndarray) -> None:
        for index, signal in self.channels.items():
            out[..., index] += self.scale * signal.value(step, t, environment)


@dataclass
class _NamedChannels:
    """Signals on indexed channels, each logged under its own name."""

    channels: dict[int, Signal]
    names: dict[int, str]  # channel index -> logged name
    window: Window = field(default_factory=Window)
    name: str = ""
    scale: float = 1.0  # multiplies every channel (a sweepable amplitude)
    needs_kinematics = False


@dataclass
class JointTorque(_NamedChannels):
    """A generalized force on named joints: dof index -> signal (N m for hinges, N for slides)."""

    name: str = "torque"


@dataclass
class InputLoad(_NamedChannels):
    """A load added to the plant's inputs: input index -> signal (in the inputs' units)."""

    name: str = "load"


@dataclass
class BodyWrench:
    """A force (and torque) on one body; ``point`` in the body frame (default: its centre of mass)."""

    body: int
    force: np.ndarray
    torque: np.ndarray
    point: np.ndarray | None = None
    frame: str = "world"
    window: Window = field(default_factory=Window)
    name: str = "push"
    scale: float = 1.0  # multiplies force and torque (a sweepable amplitude)
    #: Multiplies the wrench at every step: a signal of t and the state (``None``: constant).
    amplitude: Signal | None = None

    @property
    def needs_kinematics(self) -> bool:
        return self.point is not None or self.frame == "body"

    def wrench(self, data) -> np.ndarray:
        """``[F, T]`` in the world frame at the body's centre of mass, ``(..., 6)``.

        ``data`` holds the bodies' current kinematics (an ``MjData``, or a batch's view
        with ``(nsim, nbody, ...)`` fields), read for a push at a point or in the body's
        frame; the products are written as products and sums over the last axis, so that a
        simulation of a batch gets the bits it gets alone.
        """
        force, torque = self.force, self.torque
        if np.ndim(self.scale) == 0 and self.frame == "world" and self.point is None:
            return self.scale * np.concatenate([force, torque])
        force, torque = np.multiply.outer(self.scale, force), np.multiply.outer(self.scale, torque)
        if self.needs_kinematics:
            rotation = data.xmat[..., self.body, :].reshape(data.xmat.shape[:-2] + (3, 3))
        if self.frame == "body":
            force, torque = matvec(rotation, force), matvec(rotation, torque)
        if self.point is not None:
            arm = data.xpos[..., self.body, :] + matvec(rotation, self.point) - data.xipos[..., self.body, :]
            torque = torque + np.cross(arm, force)
        return np.concatenate(np.broadcast_arrays(force, torque), axis=-1)


def impulse(body: int, linear: np.ndarray, angular: np.ndarray, time: float, duration: float,
            timestep: float, point=None, frame="world", name="impulse") -> BodyWrench:
    """A body wrench whose integral over its window is exactly the given impulse.

    The window is rounded to whole physics steps and the force scaled to the
    rounded length, so ``sum F dt`` equals ``linear`` to rounding error.
    """
    steps = max(1, round(duration / timestep))
    length = steps * timestep
    window = Window(time, time + length)
    return BodyWrench(body, np.asarray(linear) / length, np.asarray(angular) / length, point, frame, window, name)


#: The runtime disturbances :class:`DisturbanceSet` applies (a plugin's builder returns one of them, or its kind
#: is refused when the scenario is built: never ignored).
RUNTIME_KINDS = (AccelerationDisturbance, JointTorque, InputLoad, BodyWrench)


class DisturbanceSet:
    """All disturbances of a run, written into ``xfrc_applied`` each physics step.

    ``disturbances`` are instances of :data:`RUNTIME_KINDS`; anything else raises ``TypeError``
    (it would otherwise act on nothing).
    """

    def __init__(self, model: mujoco.MjModel, plant: Plant, disturbances: Sequence, timestep: float):
        unknown = [type(d).__name__ for d in disturbances if not isinstance(d, RUNTIME_KINDS)]
        if unknown:
            raise TypeError(f"DisturbanceSet applies {', '.join(k.__name__ for k in RUNTIME_KINDS)}, "
                            f"not {', '.join(unknown)}")
        self.model, self.plant = model, plant
        self.accelerations = [d for d in disturbances if isinstance(d, AccelerationDisturbance)]
        self.torques = [d for d in disturbances if isinstance(d, JointTorque)]
        self.wrenches = [d for d in disturbances if isinstance(d, BodyWrench)]
        self.loads = [d for d in disturbances if isinstance(d, InputLoad)]
        self.wrenched_inputs = getattr(plant, "inputs_as_wrenches", False)
        for d in disturbances:
            d.window.prepare(timestep)
            for signal in _signals_of(d):
                signal.prepare(timestep)
        mapped_loads = bool(self.loads) and not self.wrenched_inputs
        self.map = WrenchMap(model) if (self.accelerations or self.torques or mapped_loads) else None
        self.needs_kinematics = any(d.needs_kinematics for d in disturbances) or (
            self.map is not None and not self.map.constant
        )
        self.n_channels = len(plant.disturbance_names) if self.accelerations else 0
        torque_names = tuple(f"{d.name}_{d.names[dof]}" for d in self.torques + self.loads for dof in d.channels)
        #: Names of the logged disturbance signals, in the order of :meth:`apply`'s return.
        self.log_names: tuple[str, ...] = (
            plant.disturbance_names[: self.n_channels] + torque_names + tuple(f"{d.name}_force" for d in self.wrenches)
        )
        self._modulated = any(d.amplitude is not None for d in self.wrenches)
        self._environment: dict = {}
        #: Why :meth:`compiled` gave no compiled form (one line), ``None`` when it gave one.
        self.compiled_reason: str | None = None
        self.reset()

    @property
    def empty(self) -> bool:
        return not (self.accelerations or self.torques or self.wrenches or self.loads)

    def reset(self, batch_shape: tuple[int, ...] = ()) -> None:
        """Restart every random signal from its seed (a new run), for a batch of the given shape."""
        for d in self.accelerations + self.torques + self.loads + self.wrenches:
            for signal in _signals_of(d):
                signal.reset()
        self._values = np.zeros(tuple(batch_shape) + (len(self.log_names),))
        self._tau = np.zeros(tuple(batch_shape) + (self.model.nv,))
        # Input loads only where there are some (a plant stub of a test need not name its inputs).
        self._load = np.zeros(tuple(batch_shape) + (self.plant.n_inputs if self.loads else 0,))

    def apply(self, step: int, t: float, x: np.ndarray, qpos: np.ndarray, data,
              xfrc: np.ndarray | None = None) -> np.ndarray:
        """Overwrite ``xfrc_applied`` for physics step ``step``; return the logged values, ``(..., n_d)``.

        ``data`` is the ``MjData`` of a single run, or a batch's kinematics view (its
        ``refresh()`` computes the running simulations' kinematics; fields ``(nsim, nbody, ...)``),
        read only by disturbances that need the bodies' current kinematics (a push at a
        point or in a body frame, a configuration-dependent wrench map). ``xfrc`` defaults
        to ``data.xfrc_applied``; a batch passes its bound ``(nsim, nbody, 6)`` array.
        """
        if xfrc is None:
            xfrc = data.xfrc_applied
        xfrc[...] = 0.0
        values = self._values
        values[...] = 0.0
        if self.needs_kinematics:
            if data is None:
                raise ValueError("a disturbance at a point or in a body frame needs the bodies' kinematics")
            if isinstance(data, mujoco.MjData):
                mujoco.mj_kinematics(self.model, data)
                mujoco.mj_comPos(self.model, data)
            else:
                data.refresh()
        env = self._environment
        if self.map is not None or self._modulated or self.loads:
            env["t"] = t
            env.update(zip(self.plant.state_names, unstack(x)))
        if self.map is not None:
            tau, active = self._tau, False
            if self.accelerations:
                d = values[..., : self.n_channels]
                for disturbance in self.accelerations:
                    if disturbance.window.contains(step):
                        disturbance.add(step, t, env, d)
                        active = True
                if active:
                    delta = self.plant.disturbance_to_qacc(d)
                    tau[...] = matvec(self.plant.mass_matrix(qpos), delta)
                else:
                    tau[...] = 0.0
            else:
                tau[...] = 0.0
            column = self.n_channels
            active |= _add_channels(self.torques, tau, values, column, step, t, env)
            column += sum(len(d.channels) for d in self.torques)
            if self._loads(step, t, env, values, column) and not self.wrenched_inputs:
                tau += self.plant.actuator_force(self._load)
                active = True
            if active:
                xfrc += self.map.wrenches(tau, None if self.map.constant else data)
        if self.wrenched_inputs and self.loads and self._loads(step, t, env, values, len(self.log_names) - len(self.wrenches)
                                                - sum(len(d.channels) for d in self.loads)):
            xfrc += self.plant.input_wrenches(qpos, self._load)
        offset = len(self.log_names) - len(self.wrenches)
        for i, disturbance in enumerate(self.wrenches):
            if disturbance.window.contains(step):
                wrench = disturbance.wrench(data)
                if disturbance.amplitude is not None:
                    wrench = np.expand_dims(disturbance.amplitude.value(step, t, env), -1) * wrench
                xfrc[..., disturbance.body, :] += wrench
                values[..., offset + i] = np.sqrt((wrench[..., :3] ** 2).sum(axis=-1))
        return values

    def compiled(self, plant: Plant | None = None, steps: int | None = None):
        """The compiled form of :meth:`apply` for one simulation (a ``CompiledPart``), or ``None``.

        ``disturb(step, t, x, qpos, qvel, xfrc (nbody, 6) OUT, values (n_log,) OUT, model_ptr, data_ptr,
        *args)`` (:mod:`.disturbance_kernels`), built after :meth:`reset` for ``plant`` (default: the
        set's). ``steps``, the run's number of physics steps, is needed when a random signal is
        tabulated. ``None`` when something has no compiled form: :attr:`compiled_reason` says what.
        """
        from .disturbance_kernels import compile_set

        try:
            part = compile_set(self, plant if plant is not None else self.plant, steps)
        except ValueError as why:
            self.compiled_reason = f"the disturbances are not compiled: {why}"
            return None
        self.compiled_reason = None
        return part

    def _loads(self, step: int, t: float, env: dict, values: np.ndarray, column: int) -> bool:
        """Fill ``self._load`` with the input loads of step ``step`` (logged from ``column``); any active?"""
        self._load[...] = 0.0
        return _add_channels(self.loads, self._load, values, column, step, t, env)


def _add_channels(disturbances, out: np.ndarray, values: np.ndarray, column: int, step: int, t: float,
                  env: dict) -> bool:
    """Add the channels of named-channel disturbances (joint torques, input loads) active at
    ``step`` into ``out[..., index]``, logging each value from ``values[..., column]`` on; any active?"""
    active = False
    for disturbance in disturbances:
        inside = disturbance.window.contains(step)
        for index, signal in disturbance.channels.items():
            if inside:
                value = disturbance.scale * signal.value(step, t, env)
                out[..., index] += value
                values[..., column] = value
                active = True
            column += 1
    return active


def _signals_of(disturbance) -> list[Signal]:
    """The signals a disturbance evaluates: its channels, or a wrench's amplitude."""
    signals = list(getattr(disturbance, "channels", {}).values())
    amplitude = getattr(disturbance, "amplitude", None)
    return signals + ([amplitude] if amplitude is not None else [])
