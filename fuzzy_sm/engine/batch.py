"""Many closed loops at once on MuJoCo's batch engine (``mujoco.batch``).

A sweep's runs differ only in numbers (a mass, a gain, an amplitude, an initial
angle). :func:`stack` merges the per-run objects the scenario builder made (plants,
controllers, disturbances) into one object whose differing numbers have become
arrays with a leading batch axis, and :class:`BatchLoop` steps them all together:
physics on MuJoCo's C thread pool (GIL released, bit-identical to one ``MjData``
per simulation at any thread count), controllers and disturbances through the
same batch-first numpy code that serves a single run. This is the adapter the
brief asks for: one code path, a batch of one or of thousands.

What does not batch raises :class:`NotBatchable` (and the sweep runs those
simulations one by one): time-varying parameters, disturbances that need a
body's current kinematics (a push at a point, or in a body frame), references
that differ between runs, configuration-dependent wrench maps, and anything whose
merged numbers a controller's code cannot broadcast.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Sequence
from dataclasses import fields, is_dataclass
from types import FunctionType, MethodType

import mujoco
import mujoco.batch
import numpy as np
from pydantic import BaseModel

from ..log import Log, RunResult
from ..sim.expressions import Expression
from ..sim.signals import ExpressionSignal, Signal


class NotBatchable(ValueError):
    """These runs cannot share one batch (they are then run one by one)."""


class StackedSignals(Signal):
    """One random signal per simulation (each with its own generator): ``value`` is ``(nsim,)``."""

    def __init__(self, signals: Sequence[Signal]):
        self.signals = list(signals)

    def prepare(self, timestep):
        for signal in self.signals:
            signal.prepare(timestep)

    def reset(self):
        for signal in self.signals:
            signal.reset()

    def value(self, step, t, environment):
        return np.array([s.value(step, t, environment) for s in self.signals])


def stack(objects: Sequence, where: str = "") -> object:
    """Merge per-run objects into one whose differing numbers carry a leading batch axis.

    Equal values stay as they are; differing floats become ``(nsim,)`` arrays and
    differing arrays ``(nsim, ...)``; objects are merged attribute by attribute.
    Strings, booleans, types and functions must agree (they are structure).
    """
    first = objects[0]
    if all(o is first for o in objects):
        return first
    if isinstance(first, (mujoco.MjModel, mujoco.MjData)):
        return first  # structure only: every run's model has the same layout (checked by the loop)
    if isinstance(first, (bool, str, type, type(None), FunctionType, MethodType, np.ufunc)) or callable(first) and not hasattr(first, "__dict__"):
        if all(o == first for o in objects):
            return first
        raise NotBatchable(f"{where or 'a value'} differs between runs and is not a number")
    if isinstance(first, (int, float, np.integer, np.floating)):
        if all(o == first for o in objects):
            return first
        return np.array(objects, dtype=float)
    if isinstance(first, np.ndarray):
        if all(np.array_equal(o, first) for o in objects):
            return first
        if any(np.shape(o) != first.shape for o in objects):
            raise NotBatchable(f"{where} has different shapes between runs")
        return np.stack(objects)
    if isinstance(first, np.random.Generator):
        raise NotBatchable(f"{where}: random generators must be stacked as signals")
    if isinstance(first, Expression):
        if all(o.text == first.text for o in objects):
            return first
        raise NotBatchable(f"{where}: the expressions differ between runs")
    if isinstance(first, ExpressionSignal):
        return first if all(o.expression.text == first.expression.text for o in objects) else stack(
            [o.expression for o in objects], where)
    if isinstance(first, Signal):  # random signals: one generator per simulation
        return StackedSignals(objects)
    if isinstance(first, BaseModel):
        if all(o == first for o in objects):
            return first
        raise NotBatchable(f"{where}: configurations differ beyond their numbers")
    if isinstance(first, (list, tuple)):
        if any(len(o) != len(first) for o in objects):
            raise NotBatchable(f"{where} has different lengths between runs")
        merged = [stack([o[i] for o in objects], f"{where}[{i}]") for i in range(len(first))]
        return type(first)(merged) if not hasattr(first, "_fields") else type(first)(*merged)
    if isinstance(first, dict):
        if any(o.keys() != first.keys() for o in objects):
            raise NotBatchable(f"{where} has different keys between runs")
        return {k: stack([o[k] for o in objects], f"{where}.{k}") for k in first}
    if isinstance(first, slice):
        if all(o == first for o in objects):
            return first
        raise NotBatchable(f"{where} differs between runs")
    if any(type(o) is not type(first) for o in objects):
        raise NotBatchable(f"{where}: objects of different types")
    if is_dataclass(first) and getattr(type(first), "__dataclass_params__").frozen:
        values = {f.name: stack([getattr(o, f.name) for o in objects], f"{where}.{f.name}") for f in fields(first)}
        return type(first)(**values)
    if hasattr(first, "__dict__"):
        merged = copy.copy(first)
        for key in vars(first):
            setattr(merged, key, stack([vars(o)[key] for o in objects], f"{where}.{key}" if where else key))
        return merged
    raise NotBatchable(f"{where}: cannot merge {type(first).__name__}")


class BatchLoop:
    """The closed loops of several built scenarios of identical structure, on one ``mujoco.batch.Batch``.

    Returns one :class:`~fuzzy_sm.engine.loop.RunResult` per run. The logs keep the
    states, the control and the controller's ``metric_signals`` (what the metrics
    need), at the control rate. A run that stops (left its limits, a non-finite
    control, MuJoCo unstable) is frozen where it stopped: the batch steps only the
    runs still going, so a stopped run neither moves nor warns, and the others are
    bit for bit what they would be alone.
    """

    def __init__(self, setups: Sequence, nthread: int = 0):
        if not setups:
            raise ValueError("an empty batch")
        self.setups = list(setups)
        first = self.setups[0].loop
        for setup in self.setups:
            loop = setup.loop
            if loop.schedule is not None:
                raise NotBatchable("time-varying parameters change one model at a time")
            same = (loop.n_control, loop.substeps, loop.timestep, loop.model.nq, loop.model.nv, loop.model.nu,
                    loop.model.nbody, int(loop.model.opt.integrator))
            if same != (first.n_control, first.substeps, first.timestep, first.model.nq, first.model.nv,
                        first.model.nu, first.model.nbody, int(first.model.opt.integrator)):
                raise NotBatchable("the runs differ in duration, time step, integrator or model structure")
            if loop.limits != first.limits:
                raise NotBatchable("the runs' limits differ")
        self.nsim = len(self.setups)
        loops = [s.loop for s in self.setups]
        self.plant = stack([lp.plant for lp in loops], "plant")
        self.controller = stack([lp.controller for lp in loops], "controller")
        # Every run tracks the same reference (the loop evaluates it once per step for all).
        probes = (0.0, 0.37, 1.3, first.duration / 2)
        for loop in loops[1:]:
            if any(not all(np.array_equal(a, b) for a, b in zip(loop.reference(t), first.reference(t), strict=True))
                   for t in probes):
                raise NotBatchable("the references differ between runs")
        self.reference = first.reference
        self.disturbances = stack([lp.disturbances for lp in loops], "disturbances")
        if self.disturbances.needs_kinematics:
            raise NotBatchable("a disturbance needs one simulation's kinematics (a push at a point or in a body frame)")
        if self.disturbances.map is not None and not self.disturbances.map.constant:
            raise NotBatchable("this model's wrench map depends on the configuration")
        self.initial_state = np.stack([lp.initial_state for lp in loops])
        self.loops = loops
        self.models = [lp.model for lp in loops]
        self.batch = mujoco.batch.Batch(first.model, nsim=self.nsim, nthread=nthread)
        if any(m is not first.model for m in self.models):
            self.batch.set_models(self.models)
        self.passive = first.passive
        self.external_names = first.external_names

    def run(self, progress: Callable[[float], None] | None = None) -> list[RunResult]:
        B, first = self.nsim, self.loops[0]
        n, sub, dt, tc = first.n_control, first.substeps, first.timestep, first.control_period
        plant, controller, disturbances, reference = self.plant, self.controller, self.disturbances, self.reference
        batch = self.batch
        qpos, qvel, ctrl = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl")
        xfrc, qfrc = batch.bind("xfrc_applied"), batch.bind("qfrc_applied")
        warning_counts = batch.warning[..., 1]
        batch.reset()
        start_qpos, start_qvel = plant.joint_state(self.initial_state)
        qpos[:], qvel[:] = start_qpos, start_qvel
        controller.reset((B,))
        disturbances.reset((B,))
        wrenched = getattr(plant, "inputs_as_wrenches", False)  # inputs as body wrenches (the continuum robot)
        external = not disturbances.empty or self.passive or wrenched

        keep = [controller.signal_names.index(s) for s in controller.metric_signals]
        log_x = np.zeros((B, n, plant.n_states))
        log_u = np.zeros((B, n, plant.n_inputs))
        log_s = np.zeros((B, n, len(keep)))
        log_ref = np.zeros((n, len(plant.reference_names)))
        log_t = np.zeros(n)
        recorded = np.full(B, n)
        status = np.array(["ok"] * B, dtype=object)
        diverged_at = np.full(B, np.nan)
        messages: list[str | None] = [None] * B
        alive = np.ones(B, dtype=bool)
        limits = first.limits
        report_every = max(1, n // 100)
        started = time.perf_counter()

        stepping = None  # the simulations batch.step advances: None (all) until one stops

        def stop(mask, t, samples, message):
            nonlocal stepping
            for i in np.flatnonzero(mask & alive):
                status[i], diverged_at[i], recorded[i], messages[i] = "diverged", t, samples, message(i)
            alive[mask] = False
            stepping = np.flatnonzero(alive).astype(np.int32)  # found once per stop, not once per step

        # MuJoCo's warnings (an unstable simulation) come to this list, from the batch's threads,
        # instead of the terminal and a MUJOCO_LOG.TXT in the working directory; the warning
        # counters say which simulation warned.
        warned: list[str] = []
        seen = 0
        previous_handler = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(warned.append)
        try:
            with np.errstate(all="ignore"):
                for k in range(n):
                    t = round(k * tc, 12)
                    x = plant.observe(qpos, qvel)
                    for i_state, name, lo, hi, reason in limits:
                        value = x[:, i_state]
                        broken = ~((value >= lo) & (value <= hi))
                        if broken.any():
                            stop(broken, t, k, lambda i, name=name, lo=lo, hi=hi, reason=reason, value=value: (
                                (f"{reason}: " if reason else "")
                                + f"{name} = {value[i]:.4g} left its limits [{lo:.4g}, {hi:.4g}] at t = {t:.4f} s"))
                    r = reference(t)
                    u = controller.compute(t, x, r)
                    bad = ~np.isfinite(u).all(axis=-1)
                    if bad.any():
                        stop(bad, t, k, lambda i: f"the control became non-finite at t = {t:.4f} s")
                    u = np.where(alive[:, None], u, 0.0)
                    if not wrenched:
                        ctrl[:] = u
                    log_t[k] = t
                    log_x[:, k], log_u[:, k], log_ref[k] = x, u, r.value
                    if keep:
                        log_s[:, k] = controller.signals[:, keep]
                    for j in range(sub):
                        if external:
                            xj = x if j == 0 else plant.observe(qpos, qvel)
                            if self.passive:
                                qfrc[:] = plant.passive_force(qpos, qvel)
                            disturbances.apply(k * sub + j, t + j * dt, xj, qpos, None, xfrc)
                            if wrenched:
                                xfrc += plant.input_wrenches(qpos, u)
                        batch.step(stepping)
                    # MuJoCo resets an unstable simulation and carries on; its warning
                    # counters are the only trace (as in the single-run loop).
                    unstable = warning_counts.sum(axis=-1) > 0
                    if (unstable & alive).any():
                        said = {text.strip() for text in warned[seen:]}
                        seen = len(warned)
                        stop(unstable, t + tc, k + 1, lambda i, said=said: (
                            f"MuJoCo became unstable at t = {t + tc:.4f} s: "
                            + (next(iter(said)) if len(said) == 1 else _warning_name(batch.warning[i]))))
                    if not alive.any():
                        break
                    if progress is not None and k % report_every == 0:
                        progress(k / n)
        finally:
            mujoco.set_mju_user_warning(previous_handler)
        wall = time.perf_counter() - started
        names = [controller.signal_names[i] for i in keep]
        results = []
        for i in range(B):
            m = int(recorded[i])
            log = Log(log_t[:m].copy(), log_x[i, :m], log_ref[:m], log_u[i, :m],
                      np.zeros((m, 0)), log_s[i, :m], np.zeros((m, 0)), plant.state_names, plant.reference_names,
                      plant.input_names, (), tuple(names))
            diverged = status[i] == "diverged"
            results.append(RunResult(log, str(status[i]), float(diverged_at[i]) if diverged else None,
                                     messages[i], wall / B, m * sub))
        return results


def _warning_name(counters: np.ndarray) -> str:
    """The first warning a simulation raised, from its ``(mjNWARNING, 2)`` counters (lastinfo, number).

    Used where the texts MuJoCo wrote cannot be told apart between the simulations that warned.
    """
    kind = int(np.flatnonzero(counters[:, 1])[0]) if counters[:, 1].any() else None
    if kind is None:
        return "non-finite state"
    return f"{mujoco.mjtWarning(kind).name} (info {int(counters[kind, 0])})"


def run_one_by_one(setups: Sequence) -> list[RunResult]:
    """The fallback: each run's own :class:`~fuzzy_sm.engine.loop.ClosedLoop`."""
    return [setup.loop.run() for setup in setups]


def physics_steps_per_second(model: mujoco.MjModel, nsim: int, steps: int, nthread: int = 0) -> float:
    """Physics-only stepping of a batch (constant control), for the throughput benchmark."""
    batch = mujoco.batch.Batch(model, nsim=nsim, nthread=nthread)
    ctrl = batch.bind("ctrl")
    started = time.perf_counter()
    for _ in range(steps):
        ctrl[:] = 0.0
        batch.step()
    return nsim * steps / (time.perf_counter() - started)


__all__ = ["BatchLoop", "NotBatchable", "StackedSignals", "physics_steps_per_second", "run_one_by_one", "stack"]
