"""The MuJoCo closed loop: read joint state, compute the control, hold it, step the physics.

Every control period (a whole number of physics steps):

1. read ``qpos, qvel`` and map them to the paper's state x;
2. evaluate the reference and let the controller compute ``u`` (it also advances
   its adaptive parameters by one period);
3. write ``u`` to ``data.ctrl`` and hold it (zero-order hold) for the period (a
   plant whose inputs are body wrenches, the continuum robot, holds it itself);
4. for every physics step of the period, rewrite the disturbances (and such a
   plant's input wrenches) into ``data.xfrc_applied`` from the state at the start
   of that step, then ``mj_step``.

The log is taken at the control rate: t, x, the reference, u, the disturbance
signals, the controller's internal signals, and qpos (for the video). A run that
turns non-finite or makes MuJoCo warn (MuJoCo resets an unstable simulation and
carries on, which would otherwise hide the failure) stops there, keeping every
sample recorded before it; so does a run whose parameter schedule leaves the
model's domain (``invalid``) and one interrupted by Ctrl-C (``interrupted``). The
log lives in memory or streams to disk (:mod:`fuzzy_sm.log`).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ..control import Controller
from ..errors import DomainError
from ..log import STATUSES, Log, LogFile, LogLayout, LogRecorder, RunResult
from ..plants import Plant
from ..sim.disturbances import DisturbanceSet
from ..sim.references import Reference
from ..sim.variations import ParameterSchedule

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
        self.data = mujoco.MjData(model)
        qpos, qvel = plant.joint_state(self.initial_state)
        self.passive = plant.passive_force(qpos, qvel) is not None
        #: The plant's inputs act as body wrenches it computes each physics step (the continuum robot).
        self.wrenched = getattr(plant, "inputs_as_wrenches", False)
        self._held = np.zeros(plant.n_inputs)
        #: Names of the logged disturbance and parameter signals.
        self.external_names = disturbances.log_names + (self.schedule.log_names if self.schedule else ())

    def reset(self) -> None:
        if self.schedule:
            self.schedule.reset()
        self.disturbances.reset()
        mujoco.mj_resetData(self.model, self.data)
        qpos, qvel = self.plant.joint_state(self.initial_state)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)
        self.controller.reset(())

    def layout(self) -> LogLayout:
        """The names of the log's columns (see :mod:`fuzzy_sm.log`)."""
        plant = self.plant
        return LogLayout(plant.state_names, plant.reference_names, plant.input_names, self.external_names,
                         self.controller.signal_names, self.model.nq)

    def run(self, progress: Callable[[float], None] | None = None, log_folder: Path | None = None) -> RunResult:
        """Run for the scenario's duration; ``progress(fraction)`` is called about 100 times.

        With ``log_folder`` the log streams to raw files there (the result's log is a
        :class:`~fuzzy_sm.log.LogFile`, and memory stays flat in the duration);
        without, it is kept in memory. Ctrl-C ends the run as ``status: interrupted``
        and a parameter leaving its domain as ``status: invalid``, each keeping the
        samples recorded before it.
        """
        self.reset()
        recorder = LogRecorder(self.layout(), log_folder)
        messages: list[str] = []
        previous_handler = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(messages.append)
        started = _time.perf_counter()
        state = _RunState()
        try:
            with np.errstate(all="ignore"):  # non-finite values are caught below, not warned about
                self._steps(recorder, state, messages, progress)
        except KeyboardInterrupt:
            state.stop("interrupted", state.t, f"interrupted at t = {state.t:.4f} s")
        except DomainError as err:
            state.stop("invalid", state.t, str(err))
        except BaseException:
            recorder.discard()
            raise
        finally:
            mujoco.set_mju_user_warning(previous_handler)
        wall = _time.perf_counter() - started
        if progress is not None and state.status == "ok":
            progress(1.0)
        try:
            log = recorder.finish(state.recorded)
        except BaseException:
            recorder.discard()
            raise
        diverged_at = state.stopped_at if state.status == "diverged" else None
        return RunResult(log, state.status, diverged_at, state.message, wall, state.recorded * self.substeps,
                         stopped_at=state.stopped_at)

    def _steps(self, recorder: LogRecorder, state: "_RunState", messages: list[str],
               progress: Callable[[float], None] | None) -> None:
        """The control periods of a run, recorded into ``recorder``; a stop is noted in ``state``."""
        model, data, plant, controller = self.model, self.data, self.plant, self.controller
        n, sub, dt, tc = self.n_control, self.substeps, self.timestep, self.control_period
        undisturbed = self.disturbances.empty and not self.schedule and not self.passive and not self.wrenched
        external = self._external
        qpos, qvel, ctrl, warnings = data.qpos, data.qvel, data.ctrl, data.warning.number
        observe, reference, compute = plant.observe, self.reference, controller.compute
        report_every = max(1, n // 100)
        limits = self.limits
        log_t, log_x, log_r, log_u = recorder.t, recorder.x, recorder.reference, recorder.u
        log_d, log_s, log_q = recorder.disturbance, recorder.signals, recorder.qpos
        for k in range(n):
            t = round(k * tc, 12)  # k dt without the float noise of the product
            state.t = t
            x = observe(qpos, qvel)
            if limits:
                broken = next((limit for limit in limits if not limit[2] <= x[limit[0]] <= limit[3]), None)
                if broken is not None:
                    i, name, lo, hi, reason = broken
                    message = f"{name} = {x[i]:.4g} left its limits [{lo:.4g}, {hi:.4g}] at t = {t:.4f} s"
                    state.stop("diverged", t, f"{reason}: {message}" if reason else message)
                    return
            r = reference(t)
            u = compute(t, x, r)
            if not math.isfinite(u.sum()):  # a sum is non-finite iff some element is
                state.stop("diverged", t, f"the control became non-finite at t = {t:.4f} s")
                return
            if self.wrenched:
                self._held = u
            else:
                ctrl[:] = u
            row = recorder.row()
            log_t[row] = t
            log_x[row] = x
            log_r[row] = r.value
            log_u[row] = u
            log_s[row] = controller.signals
            log_q[row] = qpos
            # The sample counts once its row is whole (its disturbance values come with the first step).
            state.recorded = k + 1 if undisturbed else k
            step = k * sub
            for j in range(sub):
                if not undisturbed:
                    values = external(step + j, t + j * dt, x if j == 0 else observe(qpos, qvel))
                    if j == 0:
                        log_d[row] = values
                        state.recorded = k + 1
                mujoco.mj_step(model, data)
            # MuJoCo resets an unstable simulation and carries on; its
            # warning counters are the only trace. The sample at t was
            # taken before the unstable step and is kept.
            if warnings.any():
                detail = messages[-1].strip() if messages else "non-finite state"
                state.stop("diverged", t + tc, f"MuJoCo became unstable at t = {t + tc:.4f} s: {detail}")
                return
            if progress is not None and k % report_every == 0:
                progress(k / n)

    def _external(self, step: int, t: float, x: np.ndarray) -> np.ndarray:
        """Everything acting on the plant besides the control, for one physics step, in this
        order: parameter changes, the plant's passive joint forces (``qfrc_applied``), the
        disturbances (``xfrc_applied``), the inputs of a plant that applies them as body
        wrenches (added to ``xfrc_applied``). Returns the logged values."""
        data, plant = self.data, self.plant
        if self.schedule:
            parameters = self.schedule.apply(step, t, x)
        if self.passive:
            data.qfrc_applied[:] = plant.passive_force(data.qpos, data.qvel)
        values = self.disturbances.apply(step, t, x, data.qpos, data)
        if self.wrenched:  # after the disturbances, which overwrite xfrc_applied
            data.xfrc_applied += plant.input_wrenches(data.qpos, self._held)
        return np.concatenate([values, parameters]) if self.schedule else values


@dataclass
class _RunState:
    """Where a run is, and how it ended (the loop notes a stop here and returns)."""

    t: float = 0.0
    recorded: int = 0
    status: str = "ok"
    stopped_at: float | None = None
    message: str | None = None

    def stop(self, status: str, t: float, message: str) -> None:
        self.status, self.stopped_at, self.message = status, t, message
