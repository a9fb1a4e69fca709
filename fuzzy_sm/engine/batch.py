"""Many closed loops at once on MuJoCo's batch engine (``mujoco.batch``).

A sweep's runs differ only in numbers (a mass, a gain, an amplitude, an initial
angle). :func:`stack` merges the per-run objects the scenario builder made (plants,
controllers, disturbances) into one object whose differing numbers have become
arrays with a leading batch axis, and :func:`run_batch` steps them all together:
physics on MuJoCo's C thread pool (GIL released, bit-identical to one ``MjData``
per simulation at any thread count), controllers and disturbances through the
same batch-first code that serves a single run, in the one engine of
:mod:`fuzzy_sm.engine.core`: a batch of one or of thousands. Time-varying
parameters, pushes at a point or in a body frame and configuration-dependent
wrench maps batch too (per-simulation model fields, per-simulation kinematics).

Runs that have compiled forms do not need ``mujoco.batch``: :func:`run_batch` runs them
on threads, each on its own ``MjData`` through the compiled loop (:func:`run_threaded`).
For the others, what does not batch raises :class:`NotBatchable` (and the sweep runs those
simulations one by one): runs of different durations, time steps or model
structures, different limits, references or varied parameters, and anything whose
merged numbers are not numbers (see docs/engine.md).
"""

from __future__ import annotations

import concurrent.futures
import copy
import os
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import fields, is_dataclass
from types import FunctionType, MethodType

import mujoco
import mujoco.batch
import numpy as np
from pydantic import BaseModel

from ..log import RunResult
from ..sim.expressions import Expression
from ..sim.sensors import Sensors
from ..sim.signals import ExpressionSignal, Signal
from .backends import BatchBackend, varied_fields
from .core import Engine
from .paths import choose, record
from .recording import MetricsRecorder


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


def batch_engine(loops: Sequence, nthread: int = 0) -> Engine:
    """The one engine of :mod:`fuzzy_sm.engine.core` over the runs ``loops`` (:class:`~fuzzy_sm.engine.loop.ClosedLoop`
    descriptions of one structure) on one ``mujoco.batch.Batch``; raises :class:`NotBatchable`.

    The plants, controllers and disturbances are merged by :func:`stack`; each run keeps
    its own parameter schedule, whose changes reach the batch's per-simulation model
    fields and the merged plant. A stopped run is frozen where it stopped: the batch steps
    only the runs still going, so a stopped run neither moves nor warns, and the others
    are bit for bit what they would be alone.
    """
    if not loops:
        raise ValueError("an empty batch")
    first = loops[0]
    for loop in loops:
        same = (loop.n_control, loop.substeps, loop.timestep, loop.model.nq, loop.model.nv, loop.model.nu,
                loop.model.na, loop.model.nbody, int(loop.model.opt.integrator))
        if same != (first.n_control, first.substeps, first.timestep, first.model.nq, first.model.nv,
                    first.model.nu, first.model.na, first.model.nbody, int(first.model.opt.integrator)):
            raise NotBatchable("the runs differ in duration, time step, integrator or model structure")
        if (loop.actuation is None) != (first.actuation is None):
            raise NotBatchable("some runs have an actuators: section and others not")
        if loop.limits != first.limits:
            raise NotBatchable("the runs' limits differ")
        if (loop.schedule.log_names if loop.schedule else ()) != (first.schedule.log_names if first.schedule else ()):
            raise NotBatchable("the runs vary different parameters")
    plant = stack([lp.plant for lp in loops], "plant")
    controller = stack([lp.controller for lp in loops], "controller")
    # Every run tracks the same reference (the loop evaluates it once per step for all).
    probes = (0.0, 0.37, 1.3, first.duration / 2)
    for loop in loops[1:]:
        if any(not all(np.array_equal(a, b) for a, b in zip(loop.reference(t), first.reference(t), strict=True))
               for t in probes):
            raise NotBatchable("the references differ between runs")
    disturbances = stack([lp.disturbances for lp in loops], "disturbances")
    sensors = _stacked_sensors(loops)
    disturbances.plant = plant  # one merged plant, which the parameter schedules keep current
    actuation = stack([lp.actuation for lp in loops], "actuators") if first.actuation is not None else None
    varied = varied_fields(first.model, first.schedule.specs) if first.schedule else ()
    backend = BatchBackend([lp.model for lp in loops], nthread=nthread, varied=varied)
    return Engine(loops, backend, plant, controller, first.reference, disturbances,
                  np.stack([lp.initial_state for lp in loops]), sensors, actuation)


def _stacked_sensors(loops: Sequence):
    """The runs' sensors as one (each run keeps its own random numbers), or None; raises :class:`NotBatchable`."""
    present = [lp.sensors is not None for lp in loops]
    if not any(present):
        return None
    if not all(present):
        raise NotBatchable("some runs have sensors and others not")
    try:
        return Sensors.stacked([lp.sensors for lp in loops])
    except ValueError as err:
        raise NotBatchable(str(err)) from None


def run_batch(loops: Sequence, nthread: int = 0, progress: Callable[[float], None] | None = None) -> list[RunResult]:
    """Run ``loops`` as one batch (raises :class:`NotBatchable`); one result each, logs of what the metrics read.

    Runs with a compiled form run on threads (:func:`run_threaded`); the others on
    ``mujoco.batch``. Ctrl-C discards the batch and raises again (a sweep keeps only whole chunks).
    """
    reason = compiled_batch_reason(loops) if loops else None
    if loops and reason is None:
        return run_threaded(loops, nthread, progress)
    engine = batch_engine(loops, nthread)
    recorder = MetricsRecorder(engine.backend.nsim, engine.n_control, engine.plant, engine.controller,
                               engine.actuation is not None)
    results = engine.run(recorder, progress, keep_interrupted=False)
    for result in results:  # why the runs are on mujoco.batch: the reason of the run alone
        result.engine = record(reason or engine.compiled_reason)
    return results


def compiled_batch_reason(loops: Sequence) -> str | None:
    """Why ``loops`` do not run compiled on threads (None: they do), judged on the first
    (the runs of a sweep's chunk share their structure; one that has no compiled form
    would still run correctly, on the Python path, in its thread)."""
    loops[0].engine.reset()
    # The same rule as for the run alone (its own steps), so that a member takes the path it takes alone.
    reason = choose(loops[0].engine)[1]
    if reason is not None:  # every run restarted alike, so that their objects stack (the batch resets them again)
        for loop in loops[1:]:
            loop.engine.reset()
    return reason


def run_threaded(loops: Sequence, nthread: int = 0, progress: Callable[[float], None] | None = None
                 ) -> list[RunResult]:
    """Each run on its own ``MjData`` through the compiled loop, the runs spread over threads.

    ``nthread`` threads (0: one per CPU); the loop releases the GIL, so runs step in parallel,
    and each run is the very computation it is alone (bit for bit). MuJoCo's warning texts
    are collected per thread (a run stays on one thread). Ctrl-C stops every run between
    chunks, discards them and raises again.
    """
    texts: dict[int, list[str]] = {}

    def run_one(loop) -> RunResult:
        said = texts[threading.get_ident()] = []
        recorder = MetricsRecorder(1, loop.n_control, loop.plant, loop.controller, loop.actuation is not None)
        (result,) = loop.engine.run(recorder, keep_interrupted=False, said=said, cancelled=cancelled)
        return result

    cancelled = threading.Event()
    previous_handler = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda text: texts.setdefault(threading.get_ident(), []).append(text))
    workers = min(len(loops), nthread or os.cpu_count() or 1)
    try:
        with concurrent.futures.ThreadPoolExecutor(workers) as pool:
            futures = [pool.submit(run_one, loop) for loop in loops]
            try:
                while not all(f.done() for f in futures):
                    concurrent.futures.wait(futures, timeout=0.2)
                    if progress is not None:
                        progress(sum(f.done() for f in futures) / len(futures))
            except KeyboardInterrupt:
                cancelled.set()
                raise
            return [f.result() for f in futures]
    finally:
        mujoco.set_mju_user_warning(previous_handler)


def run_one_by_one(loops: Sequence) -> list[RunResult]:
    """The fallback: each run alone, on its own ``MjData``."""
    return [loop.run() for loop in loops]


def physics_steps_per_second(model: mujoco.MjModel, nsim: int, steps: int, nthread: int = 0) -> float:
    """Physics-only stepping of a batch (constant control), for the throughput benchmark."""
    batch = mujoco.batch.Batch(model, nsim=nsim, nthread=nthread)
    ctrl = batch.bind("ctrl")
    started = time.perf_counter()
    for _ in range(steps):
        ctrl[:] = 0.0
        batch.step()
    return nsim * steps / (time.perf_counter() - started)


__all__ = ["NotBatchable", "StackedSignals", "batch_engine", "compiled_batch_reason", "physics_steps_per_second",
           "run_batch", "run_one_by_one", "run_threaded", "stack"]
