"""The MuJoCo closed loop: read joint state, compute the control, hold it, step the physics.

Every control period (a whole number of physics steps):

1. read ``qpos, qvel`` and map them to the paper's state x;
2. evaluate the reference and let the controller compute ``u`` (it also advances
   its adaptive parameters by one period);
3. write ``u`` to ``data.ctrl`` and hold it (zero-order hold) for the period;
4. for every physics step of the period, rewrite the disturbances into
   ``data.xfrc_applied`` from the state at the start of that step, then ``mj_step``.

The log is taken at the control rate: t, x, the reference, u, the disturbance
signals, the controller's internal signals, and qpos (for the video). A run that
turns non-finite or makes MuJoCo warn (MuJoCo resets an unstable simulation and
carries on, which would otherwise hide the failure) stops there, keeping every
sample recorded before it.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..control import Controller
from ..plants import Plant
from .disturbances import DisturbanceSet
from .references import Reference
from .variations import ParameterSchedule


@dataclass
class Log:
    """Signals recorded at the control rate, one row per control instant."""

    t: np.ndarray
    x: np.ndarray
    reference: np.ndarray
    u: np.ndarray
    disturbance: np.ndarray
    signals: np.ndarray
    qpos: np.ndarray
    state_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    input_names: tuple[str, ...]
    disturbance_names: tuple[str, ...]
    signal_names: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.t)

    def columns(self) -> tuple[list[str], np.ndarray]:
        """Names and values of the trajectory table: t, x1..xn, u, then every logged signal."""
        names = (["t", *self.state_names, *self.input_names, *self.reference_names,
                  *self.disturbance_names, *self.signal_names])
        values = np.column_stack([self.t, self.x, self.u, self.reference, self.disturbance, self.signals])
        return names, values

    def __getitem__(self, name: str) -> np.ndarray:
        for names, values in (
            (("t",), self.t[:, None]),
            (self.state_names, self.x),
            (self.input_names, self.u),
            (self.reference_names, self.reference),
            (self.disturbance_names, self.disturbance),
            (self.signal_names, self.signals),
        ):
            if name in names:
                return values[:, names.index(name)]
        raise KeyError(name)

    def __contains__(self, name: str) -> bool:
        try:
            self[name]
        except KeyError:
            return False
        return True

    _ARRAYS = ("t", "x", "reference", "u", "disturbance", "signals", "qpos")
    _NAMES = ("state_names", "reference_names", "input_names", "disturbance_names", "signal_names")

    def save(self, path) -> None:
        """Every array and name, exactly (``np.savez_compressed``): what a reused run is read back from."""
        np.savez_compressed(path, **{k: getattr(self, k) for k in self._ARRAYS},
                            **{k: np.array(getattr(self, k), dtype=str) for k in self._NAMES})

    @classmethod
    def load(cls, path) -> "Log":
        with np.load(path) as data:
            return cls(**{k: data[k] for k in cls._ARRAYS}, **{k: tuple(str(v) for v in data[k]) for k in cls._NAMES})

    def truncated(self, n: int) -> "Log":
        return Log(self.t[:n], self.x[:n], self.reference[:n], self.u[:n], self.disturbance[:n],
                   self.signals[:n], self.qpos[:n], self.state_names, self.reference_names,
                   self.input_names, self.disturbance_names, self.signal_names)


@dataclass
class RunResult:
    log: Log
    status: str  # "ok" or "diverged"
    diverged_at: float | None = None
    message: str | None = None
    wall_time: float = 0.0
    physics_steps: int = 0
    timings: dict = field(default_factory=dict)

    @property
    def diverged(self) -> bool:
        return self.status == "diverged"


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

    def run(self, progress: Callable[[float], None] | None = None) -> RunResult:
        """Run for the scenario's duration; ``progress(fraction)`` is called about 100 times."""
        self.reset()
        model, data, plant, controller = self.model, self.data, self.plant, self.controller
        n, sub, dt, tc = self.n_control, self.substeps, self.timestep, self.control_period
        undisturbed = self.disturbances.empty and not self.schedule and not self.passive
        external = self._external

        log = Log(
            t=np.zeros(n), x=np.zeros((n, plant.n_states)), reference=np.zeros((n, len(plant.reference_names))),
            u=np.zeros((n, plant.n_inputs)), disturbance=np.zeros((n, len(self.external_names))),
            signals=np.zeros((n, len(controller.signal_names))), qpos=np.zeros((n, model.nq)),
            state_names=plant.state_names, reference_names=plant.reference_names, input_names=plant.input_names,
            disturbance_names=self.external_names, signal_names=controller.signal_names,
        )
        qpos, qvel, ctrl, warnings = data.qpos, data.qvel, data.ctrl, data.warning.number
        observe, reference, compute = plant.observe, self.reference, controller.compute
        report_every = max(1, n // 100)
        limits = self.limits

        messages: list[str] = []
        previous_handler = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(messages.append)
        status, diverged_at, message = "ok", None, None
        recorded = 0
        started = _time.perf_counter()
        try:
            with np.errstate(all="ignore"):  # non-finite values are caught below, not warned about
                for k in range(n):
                    t = round(k * tc, 12)  # k dt without the float noise of the product
                    x = observe(qpos, qvel)
                    if limits:
                        broken = next((limit for limit in limits if not limit[2] <= x[limit[0]] <= limit[3]), None)
                        if broken is not None:
                            i, name, lo, hi, reason = broken
                            status, diverged_at = "diverged", t
                            message = f"{name} = {x[i]:.4g} left its limits [{lo:.4g}, {hi:.4g}] at t = {t:.4f} s"
                            if reason:
                                message = f"{reason}: {message}"
                            break
                    r = reference(t)
                    u = compute(t, x, r)
                    if not math.isfinite(u.sum()):  # a sum is non-finite iff some element is
                        status, diverged_at = "diverged", t
                        message = f"the control became non-finite at t = {t:.4f} s"
                        break
                    ctrl[:] = u
                    log.t[k] = t
                    log.x[k] = x
                    log.reference[k] = r.value
                    log.u[k] = u
                    log.signals[k] = controller.signals
                    log.qpos[k] = qpos
                    recorded = k + 1
                    step = k * sub
                    for j in range(sub):
                        if not undisturbed:
                            values = external(step + j, t + j * dt, x if j == 0 else observe(qpos, qvel))
                            if j == 0:
                                log.disturbance[k] = values
                        mujoco.mj_step(model, data)
                    # MuJoCo resets an unstable simulation and carries on; its
                    # warning counters are the only trace. The sample at t was
                    # taken before the unstable step and is kept.
                    if warnings.any():
                        status, diverged_at = "diverged", t + tc
                        detail = messages[-1].strip() if messages else "non-finite state"
                        message = f"MuJoCo became unstable at t = {t + tc:.4f} s: {detail}"
                        break
                    if progress is not None and k % report_every == 0:
                        progress(k / n)
        finally:
            mujoco.set_mju_user_warning(previous_handler)
        wall = _time.perf_counter() - started
        if progress is not None and status == "ok":
            progress(1.0)
        result_log = log if recorded == n else log.truncated(recorded)
        return RunResult(result_log, status, diverged_at, message, wall, recorded * sub)

    def _external(self, step: int, t: float, x: np.ndarray) -> np.ndarray:
        """Everything acting on the plant besides the control, for one physics step, in this
        order: parameter changes, the plant's passive joint forces (``qfrc_applied``), the
        disturbances (``xfrc_applied``). Returns the logged values."""
        data, plant = self.data, self.plant
        if self.schedule:
            parameters = self.schedule.apply(step, t, x)
        if self.passive:
            data.qfrc_applied[:] = plant.passive_force(data.qpos, data.qvel)
        values = self.disturbances.apply(step, t, x, data.qpos, data)
        return np.concatenate([values, parameters]) if self.schedule else values
