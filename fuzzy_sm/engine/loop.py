"""One closed-loop run: a plant in MuJoCo, a controller, a reference and disturbances.

:class:`ClosedLoop` describes a run (what the scenario builder makes) and runs it as
a batch of one on a single ``MjData``, with its whole log, through the one engine of
:mod:`fuzzy_sm.engine.core` (the steps of a control period are listed there). A run
that turns non-finite or makes MuJoCo warn stops there, keeping every sample recorded
before it; so does a run whose parameter schedule leaves the model's domain
(``invalid``) and one interrupted by Ctrl-C (``interrupted``). The log is taken at the
control rate: t, x, the reference, u, the disturbance signals, the controller's
internal signals, qpos (for the video) and, with an ``actuators:`` section, the force applied;
it lives in memory or streams to disk
(:mod:`fuzzy_sm.log`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from ..control import Controller
from ..log import STATUSES, Log, LogFile, LogLayout, RunResult
from ..plants import Plant
from ..sim.actuation import Actuation
from ..sim.disturbances import DisturbanceSet
from ..sim.references import Reference
from ..sim.sensors import Sensors
from ..sim.variations import ParameterSchedule
from .backends import SingleBackend
from .core import Engine
from .recording import FullRecorder

__all__ = ["STATUSES", "ClosedLoop", "Log", "LogFile", "RunResult"]


class ClosedLoop:
    """One closed-loop run of a plant, a controller, a reference and disturbances in MuJoCo."""

    def __init__(
        self,
        model: mujoco.MjModel,
        plant: Plant,
        controller: Controller,
        reference: Reference,
        disturbances: DisturbanceSet,
        initial_state: np.ndarray,
        duration: float,
        control_period: float,
        limits: list[tuple[int, str, float, float, str | None]] = (),
        schedule: ParameterSchedule | None = None,
        actuation: Actuation | None = None,
        sensors: Sensors | None = None,
    ):
        self.model, self.plant, self.controller = model, plant, controller
        self.reference, self.disturbances = reference, disturbances
        self.initial_state = np.asarray(initial_state, dtype=float)
        self.duration = float(duration)
        self.timestep = float(model.opt.timestep)
        self.substeps = round(control_period / self.timestep)
        if self.substeps < 1 or not math.isclose(self.substeps * self.timestep, control_period, rel_tol=1e-9):
            raise ValueError("the control period must be a whole number of physics time steps")
        self.control_period = self.substeps * self.timestep
        self.n_control = round(self.duration / self.control_period)
        #: ``(state index, name, low, high, reason)``: leaving a bound ends the run as diverged.
        self.limits = tuple(limits)
        self.schedule = schedule if schedule else None
        #: The scenario's actuator between the commanded u and MuJoCo (docs/bench.md, "Actuators").
        self.actuation = actuation
        #: What the controller sees (docs/bench.md); None: the true state.
        self.sensors = sensors
        self.backend = SingleBackend(model)
        self.data = self.backend.data
        qpos, qvel = plant.joint_state(self.initial_state)
        self.passive = plant.passive_force(qpos, qvel) is not None
        #: Names of the logged disturbance and parameter signals.
        self.external_names = disturbances.log_names + (self.schedule.log_names if self.schedule else ())
        self.engine = Engine([self], self.backend, plant, controller, reference, disturbances, self.initial_state,
                             actuation, sensors)

    def reset(self) -> None:
        """The run's start: initial state, signals and controller restarted."""
        self.engine.reset()

    def layout(self) -> LogLayout:
        """The names of the log's columns (see :mod:`fuzzy_sm.log`)."""
        plant = self.plant
        return LogLayout(plant.state_names, plant.reference_names, plant.input_names, self.external_names,
                         self.controller.signal_names, self.model.nq, applied=self.actuation is not None,
                         seen=self.sensors is not None)

    def run(self, progress: Callable[[float], None] | None = None, log_folder: Path | None = None) -> RunResult:
        """Run for the scenario's duration; ``progress(fraction)`` is called about 100 times.

        With ``log_folder`` the log streams to raw files there (the result's log is a
        :class:`~fuzzy_sm.log.LogFile`, and memory stays flat in the duration);
        without, it is kept in memory. Ctrl-C ends the run as ``status: interrupted``
        and a parameter leaving its domain as ``status: invalid``, each keeping the
        samples recorded before it.
        """
        (result,) = self.engine.run(FullRecorder(self.layout(), log_folder), progress)
        return result
