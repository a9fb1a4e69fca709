"""A built scenario as a ``dm_control.rl.control.Task``: one environment step is one control period.

The task reproduces a run's control period (docs/engine.md) around an action that
comes from outside: :meth:`ScenarioTask.before_step` holds the action in ``ctrl``;
before every physics step of the period :meth:`ScenarioTask.before_substep` applies,
in the engine's order, the parameter changes, the plant's passive joint forces
(``qfrc_applied``), the disturbances (``xfrc_applied``) and, for a plant whose inputs
are body wrenches, its input wrenches; then the observation, the reward (minus the
tracking cost of the period) and the end of the episode are read. docs/envs.md
states each of these.
"""

from __future__ import annotations

import collections
import math

import mujoco
import numpy as np
from dm_control.rl import control
from dm_env import specs

from ..control.policy import REFERENCE, REFERENCE_ACCELERATION, REFERENCE_RATE, STATE, TIME
from ..errors import DomainError
from ..scenario import Setup

#: How an episode stands (:attr:`ScenarioTask.status`): still running, or a run's status at its end.
RUNNING = "running"


class ScenarioTask(control.Task):
    """The task of one built scenario (:class:`~fuzzy_sm.scenario.Setup`).

    Attributes
    ----------
    setup : fuzzy_sm.scenario.Setup
        The built scenario: its plant, reference, disturbances, parameter schedule
        and limits act in the environment; its controller is the one
        ``as_policy()`` drives (the environment itself never runs it).
    status : {"running", "ok", "diverged", "invalid"}
        How the current episode stands; at its end the ``status`` a run of the
        scenario would have had (``ok``: the duration was reached).
    message : str or None
        Why the episode ended early, in the words of a run's message.
    observation_names : dict of str to tuple of str
        The column names of every observation array.
    """

    def __init__(self, setup: Setup):
        super().__init__()
        loop = setup.loop
        self.setup, self.plant, self.model = setup, setup.plant, setup.model
        self.reference, self.disturbances, self.schedule = loop.reference, loop.disturbances, loop.schedule
        self.initial_state = loop.initial_state
        self.n_control, self.substeps = loop.n_control, loop.substeps
        self.timestep, self.control_period = loop.timestep, loop.control_period
        self.limits = loop.limits
        self.passive = loop.passive
        self.wrenched = bool(getattr(self.plant, "inputs_as_wrenches", False))
        self.external = not self.disturbances.empty or bool(self.schedule) or self.passive or self.wrenched
        plant = self.plant
        self._outputs = np.array([plant.state_names.index(o) for o in plant.output_names], dtype=int)
        self.observation_names = {
            TIME: ("t",), STATE: tuple(plant.state_names),
            "qpos": _joint_names(self.model, self.model.nq), "qvel": _joint_names(self.model, self.model.nv),
            REFERENCE: tuple(plant.reference_names),
            REFERENCE_RATE: tuple(f"{r}_dot" for r in plant.reference_names),
            REFERENCE_ACCELERATION: tuple(f"{r}_ddot" for r in plant.reference_names)}
        self._start_episode_state()

    def _start_episode_state(self) -> None:
        self.k = 0  # control periods taken in this episode
        self.status, self.message = RUNNING, None
        self._x = np.asarray(self.initial_state, dtype=float).copy()
        self._held = np.zeros(self.plant.n_inputs)
        self._cost = 0.0

    @property
    def time(self) -> float:
        """The current control instant ``t = k T`` [s], as a run computes it."""
        return round(self.k * self.control_period, 12)  # k T without the float noise of the product

    # --- episode ------------------------------------------------------------------
    def initialize_episode(self, physics) -> None:
        """The scenario's start: parameters, signals and the initial state, as a run begins."""
        self._start_episode_state()
        self._data = physics.data.ptr  # the raw MjData: the disturbances compute kinematics on it
        physics.before_substep = self.before_substep
        if self.schedule:
            self.schedule.reset()
        self.disturbances.reset(())
        qpos, qvel = self.plant.joint_state(self.initial_state)
        data = self._data
        data.qpos[:], data.qvel[:] = qpos, qvel
        self._x = self.plant.observe(data.qpos, data.qvel)
        self._cost = self._running_cost(self._x)

    def before_step(self, action, physics) -> None:
        """Hold ``action`` for the period (zero-order hold); a non-finite one ends the episode unstepped."""
        action = np.asarray(action, dtype=float)
        expected = self._action_shape(physics)
        if action.shape != expected:
            raise ValueError(f"expected an action of shape {expected}, got {action.shape}")
        if not math.isfinite(action.sum()):
            self._end("diverged", f"the control became non-finite at t = {self.time:.4f} s")
            return
        if self.wrenched:
            self._held = action.copy()
        else:
            physics.data.ptr.ctrl[:] = action

    def before_substep(self, j: int) -> bool:
        """Everything acting on the plant besides the control for the ``j``-th physics step of the
        period, in the engine's order; false when the episode has ended (nothing more is stepped)."""
        if self.status != RUNNING:
            return False
        if not self.external:
            return True
        physics_data = self._data
        step, t = self.k * self.substeps + j, self.time + j * self.timestep
        x = self._x if j == 0 else self.plant.observe(physics_data.qpos, physics_data.qvel)
        if self.schedule:
            try:
                self.schedule.apply(step, t, x)
            except DomainError as err:
                self._end("invalid", str(err))
        if self.passive:
            physics_data.qfrc_applied[:] = self.plant.passive_force(physics_data.qpos, physics_data.qvel)
        self.disturbances.apply(step, t, x, physics_data.qpos, physics_data, physics_data.xfrc_applied)
        if self.wrenched:  # after the disturbances, which overwrite xfrc_applied
            physics_data.xfrc_applied[:] += self.plant.input_wrenches(physics_data.qpos, self._held)
        return self.status == RUNNING

    def after_step(self, physics) -> None:
        """The period is over: the new state, what MuJoCo said, the limits, the duration."""
        self.k += 1
        data = physics.data.ptr
        with np.errstate(all="ignore"):
            self._x = self.plant.observe(data.qpos, data.qvel)
        if self.status != RUNNING:
            return
        if physics.warnings:
            self._end("diverged", f"MuJoCo became unstable at t = {self.time:.4f} s: {physics.warnings[-1]}")
        elif not np.isfinite(self._x).all():
            self._end("diverged", f"the state became non-finite at t = {self.time:.4f} s")
        elif self.k >= self.n_control:
            self.status = "ok"  # a run checks no limit after its last control period
        else:
            self._check_limits()

    def _check_limits(self) -> None:
        for index, name, low, high, reason in self.limits:
            value = self._x[index]
            if not low <= value <= high:
                message = f"{name} = {value:.4g} left its limits [{low:.4g}, {high:.4g}] at t = {self.time:.4f} s"
                self._end("diverged", f"{reason}: {message}" if reason else message)
                return

    def _end(self, status: str, message: str) -> None:
        if self.status == RUNNING:
            self.status, self.message = status, message

    # --- what the agent sees ------------------------------------------------------
    def get_observation(self, physics) -> collections.OrderedDict:
        """The control instant, the paper's state, the joint state and the reference sample at that instant."""
        data = physics.data.ptr
        sample = self.reference(self.time)
        return collections.OrderedDict([
            (TIME, np.array(self.time)), (STATE, self._x.copy()),
            ("qpos", data.qpos.copy()), ("qvel", data.qvel.copy()),
            (REFERENCE, np.array(sample.value, dtype=float)), (REFERENCE_RATE, np.array(sample.rate, dtype=float)),
            (REFERENCE_ACCELERATION, np.array(sample.acceleration, dtype=float))])

    def get_reward(self, physics) -> float:
        """Minus the period's tracking cost: ``-T/2 (c(t_k) + c(t_k+1))``, ``c = sum_i (y_i - r_i)^2``
        over the tracked outputs (the metrics' trapezoidal ISE of the period, docs/envs.md)."""
        previous, self._cost = self._cost, self._running_cost(self._x)
        return -0.5 * self.control_period * (previous + self._cost)

    def _running_cost(self, x: np.ndarray) -> float:
        with np.errstate(all="ignore"):
            error = x[self._outputs] - self.reference(self.time).value
            cost = float(np.dot(error, error))
        return cost if math.isfinite(cost) else math.inf

    def get_termination(self, physics) -> float | None:
        """``None`` while the episode runs; 1 where it reached the duration (a truncation), 0 where it ended."""
        if self.status == RUNNING:
            return None
        return 1.0 if self.status == "ok" else 0.0

    # --- specs ----------------------------------------------------------------------
    def _action_shape(self, physics) -> tuple[int]:
        return (self.plant.n_inputs,) if self.wrenched else (physics.model.nu,)

    def action_spec(self, physics):
        """The actuator commands (``ctrl``), bounded by ``ctrlrange`` where the actuators are limited;
        for a plant whose inputs are body wrenches, its inputs ``u`` unbounded."""
        shape = self._action_shape(physics)
        if self.wrenched or not physics.model.actuator_ctrllimited.any():
            return specs.Array(shape, np.float64, name="u")
        model = physics.model
        limited = model.actuator_ctrllimited.astype(bool)
        # An unlimited actuator among limited ones: dm_control's own bound for it (dm_control.mujoco.action_spec).
        low = np.where(limited, model.actuator_ctrlrange[:, 0], -mujoco.mjMAXVAL)
        high = np.where(limited, model.actuator_ctrlrange[:, 1], mujoco.mjMAXVAL)
        return specs.BoundedArray(shape, np.float64, low, high, name="u")

    def observation_spec(self, physics) -> collections.OrderedDict:
        """One float64 array per observation; each spec's name lists its columns."""
        return collections.OrderedDict(
            (key, specs.Array(() if key == TIME else (len(names),), np.float64, name=f"{key}: {', '.join(names)}"))
            for key, names in self.observation_names.items())


def _joint_names(model, n: int) -> tuple[str, ...]:
    """A name per ``qpos`` (or ``qvel``) coordinate: the joint's, indexed where a joint has several."""
    names = []
    address = model.jnt_qposadr if n == model.nq else model.jnt_dofadr
    for joint in range(model.njnt):
        start = address[joint]
        end = address[joint + 1] if joint + 1 < model.njnt else n
        name = model.joint(joint).name or f"joint{joint}"
        names += [name] if end - start == 1 else [f"{name}[{i}]" for i in range(end - start)]
    return tuple(names)


__all__ = ["RUNNING", "ScenarioTask"]
