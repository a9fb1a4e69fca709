"""The compiled closed loop: whole control periods of one simulation in one numba function.

When every part of a run offers a compiled form (:class:`~fuzzy_sm.compiled.CompiledPart`:
the plant's state map and, where it has them, passive forces and input wrenches; the
controller's law; the reference; the disturbances; the parameter schedule), the engine
runs the control periods of :mod:`fuzzy_sm.engine.core` here instead of in Python:
observe, limits, reference, control law, the non-finite check, ``ctrl``, the log's row,
then for every physics step the parameter schedule (written into the model), the passive
forces, disturbances and input wrenches and MuJoCo's ``mj_step`` (its C function,
:mod:`fuzzy_sm.compiled`), and MuJoCo's warning counters at the end of the period. The
steps, their order and their arithmetic are the Python path's, so a run gives the same
numbers on both paths (docs/engine.md, "The compiled path").

Python runs the loop in chunks of periods (:func:`run_periods`): between chunks it
reports progress, honours Ctrl-C and hands the recorder its rows; a stop ends a chunk
with a code, the period and a column, and the engine words it with the same functions as
the Python path (:mod:`.core`).
"""

from __future__ import annotations

import functools
import math
import os
import weakref

import numpy as np

from .. import compiled, kernel_cache
from ..fuzzy.kernels import njit
from ..sim.sensors import measure_positions, see

#: How a chunk of periods ended: it ran every period, a state left its limits, the control
#: became non-finite, MuJoCo warned (the period's column is then the warning's kind), a varied
#: parameter left its domain (the column is the variation's index).
DONE, LIMIT, NONFINITE, UNSTABLE, INVALID = 0, 1, 2, 3, 4
#: About how many chunks a run is cut into (progress and Ctrl-C are handled between chunks), and the
#: fewest periods of a chunk (a call into the loop costs tens of microseconds: spread over 1000 periods).
CHUNKS, MIN_CHUNK = 100, 1000
#: What a first run on a machine is doing while its loop compiles (told to the progress's ``phase``).
COMPILING = "compiling the closed loop (first run on this machine)"
#: The fewest physics steps of a run that takes the compiled path. Compiling a loop costs 9-11 s of CPU the
#: first time on a machine, ten times a short run's Python path; warm, the compiled path pays from the first
#: step (docs/performance.md, "Cold start, warm start and the short-run threshold"); the rule looks at
#: the run alone — not at what is cached, nor at the batch it is in — so that the same scenario always
#: takes the same path and gets the same bits, alone or as a batch member. Every bundled scenario has
#: 10 000 physics steps or more. ``FUZZY_SM_COMPILE_MIN_STEPS`` sets it (the default test suite raises
#: it: its runs are checked on the Python path, the compiled path by its own tests and the slow suite).
COMPILE_MIN_STEPS = int(os.environ.get("FUZZY_SM_COMPILE_MIN_STEPS", "10000"))


@njit
def no_disturbances(step, t, x, qpos, qvel, xfrc, values, model_ptr, data_ptr):
    """An empty disturbance set: ``xfrc_applied`` is zero (as :meth:`DisturbanceSet.apply` leaves it)."""
    xfrc[:] = 0.0


@njit
def no_schedule(step, t, x, current, report):
    """No parameter schedule: every step's parameters are taken (its call is never reached)."""
    return -1


@njit
def _nothing(*args):
    """Stands for a part a run does not have (its call is never reached)."""


@functools.lru_cache(maxsize=None)
def make_loop(observe, control, reference, disturb, passive, input_wrenches, limited: bool, external: bool,
              wrenched: bool, geared: bool, schedule=None, sensed: bool = False, jittered: bool = False,
              actuate=None):
    """The compiled loop over the parts' functions (one specialisation per combination, cached).

    The flags are the run's structure: limits to check, anything acting per physics step
    (``external``: a parameter schedule, passive forces, disturbances, input wrenches), inputs
    held as body wrenches, an actuator gear other than 1 (``ctrl = u / gear``), sensors between the
    state and the controller (``sensed``, the compiled part ``measure``: docs/bench.md)
    and a late sampling instant (``jittered``). Without sensors the loop is the one it
    was before they existed: its sensor arguments are placeholders, never read. ``actuate`` is the
    scenario's actuator (:func:`fuzzy_sm.sim.actuation.actuate`; ``None``: none, and the loop
    is the one without it): the command it applies replaces ``u`` from ``ctrl`` on.
    """
    # The structure's stamp, a constant of the machine code: a finished chunk returns it, and the engine
    # checks it before the first period (CompiledRun.prepare), so a loop loaded from a cache entry
    # compiled for another structure is never run.
    structure = kernel_cache.stamp(observe, control, reference, disturb, passive, input_wrenches, limited,
                                   external, wrenched, geared, schedule, sensed, jittered, actuate)
    scheduled = schedule is not None
    schedule = schedule or no_schedule
    passive_on = passive is not None
    passive = passive or _nothing
    input_wrenches = input_wrenches or _nothing
    measure = measure_positions if sensed else _nothing
    delay_line = see if sensed else _nothing
    actuated = actuate is not None
    actuate = actuate or _nothing
    mj_step = compiled.mj_step

    @njit(cache=False)  # compiled inside the loop, whose cached machine code carries it
    def acting(step, t, state, qpos, qvel, qfrc, xfrc, d_values, p_values, report, held, model_ptr, data_ptr,
               passive_args, disturb_args, wrench_args, schedule_args):
        """Everything acting on the plant for one physics step besides ``ctrl``, in the Python path's order
        (``Engine._external``); the index of a varied parameter that left its domain, else -1."""
        if scheduled:  # first: the parameters of the step act on everything after them
            bad = schedule(step, t, state, p_values, report, *schedule_args)
            if bad >= 0:
                return bad
        if passive_on:
            passive(qpos, qvel, qfrc, *passive_args)
        disturb(step, t, state, qpos, qvel, xfrc, d_values, model_ptr, data_ptr, *disturb_args)
        if wrenched:  # after the disturbances, which overwrite xfrc_applied
            input_wrenches(qpos, held, xfrc, *wrench_args)
        return -1

    @njit
    def loop(k0, k1, times, substeps, dt, model_ptr, data_ptr, qpos, qvel, ctrl, xfrc, qfrc, warnings,
             limit_index, lows, highs, gear, act, x, x_step, r, r_dot, r_ddot, u, command, applied, signals,
             values, d_values, p_values, report, log_t, log_x, log_r, log_u, log_d, log_s, signal_columns, log_q,
             log_a, row0, observe_args, control_args, reference_args, disturb_args, passive_args, wrench_args,
             schedule_args, actuate_args, z_q, z_v, lateness, q_m, v_m, x_m, x_seen, log_seen, sensor_args):
        """Periods ``k0 .. k1 - 1``, logged from buffer row ``row0``; returns ``(code, period, column)``.

        A finished chunk returns ``(DONE, k1, structure)``, the stamp of the structure it was built for.
        ``values`` is the logged row of the disturbances (``d_values``, its first part) and the
        parameters (``p_values``, the rest); a parameter leaving its domain puts the physics step
        of the period in ``report[1]`` (its value is in ``report[0]``, the period's sampling step in
        ``report[2]``). With sensors, ``z_q, z_v, lateness`` are the chunk's draws
        (:meth:`~fuzzy_sm.sim.sensors.Sensors.tables`).
        """
        for k in range(k0, k1):
            t = times[k]
            late = 0
            if jittered:  # the physics steps before the late sampling instant, under the previous control
                late = lateness[k - k0]
                report[2] = late
                for j in range(late):
                    if external:
                        observe(qpos, qvel, x_step, *observe_args)
                        bad = acting(k * substeps + j, t + j * dt, x_step, qpos, qvel, qfrc, xfrc, d_values, p_values,
                                     report, command if actuated else u, model_ptr, data_ptr, passive_args,
                                     disturb_args, wrench_args, schedule_args)
                        if bad >= 0:
                            report[1] = j
                            return INVALID, k, bad
                    mj_step(model_ptr, data_ptr)
            observe(qpos, qvel, x, *observe_args)
            if limited:
                for c in range(limit_index.shape[0]):  # the first limit in the scenario's order names the stop
                    value = x[limit_index[c]]
                    if not (value >= lows[c] and value <= highs[c]):
                        return LIMIT, k, c
            reference(k, t, r, r_dot, r_ddot, *reference_args)
            if sensed:  # the controller computes from what it sees; the limits judged the true x
                measure(k, qpos, qvel, z_q[k - k0], z_v[k - k0], q_m, v_m, *sensor_args)
                observe(q_m, v_m, x_m, *observe_args)
                delay_line(k, x_m, x_seen, sensor_args[-1])
                control(t, x_seen, r, r_dot, r_ddot, u, signals, *control_args)
            else:
                control(t, x, r, r_dot, r_ddot, u, signals, *control_args)
            for i in range(u.shape[0]):
                if not math.isfinite(u[i]):
                    return NONFINITE, k, i
            if actuated:  # the command, ctrl = command / gear and the force applied (docs/bench.md)
                actuate(u, command, ctrl, act, applied, gear, *actuate_args)
            elif not wrenched:
                for i in range(u.shape[0]):
                    ctrl[i] = u[i] / gear[i] if geared else u[i]
            row = row0 + k - k0
            log_t[row] = t
            log_x[row] = x
            log_r[row] = r
            log_u[row] = u
            for j in range(signal_columns.shape[0]):
                log_s[row, j] = signals[signal_columns[j]]
            log_q[min(row, log_q.shape[0] - 1)] = qpos  # a one-row buffer: not kept
            if sensed:
                log_seen[min(row, log_seen.shape[0] - 1)] = x_seen
            if actuated:
                log_a[row] = applied
            for j in range(late, substeps):
                if external:
                    state = x
                    if j > late:
                        observe(qpos, qvel, x_step, *observe_args)
                        state = x_step
                    bad = acting(k * substeps + j, t + j * dt, state, qpos, qvel, qfrc, xfrc, d_values, p_values,
                                 report, command if actuated else u, model_ptr, data_ptr, passive_args, disturb_args,
                                 wrench_args, schedule_args)
                    if bad >= 0:
                        report[1] = j
                        return INVALID, k, bad
                    if j == late:
                        log_d[min(row, log_d.shape[0] - 1)] = values
                mj_step(model_ptr, data_ptr)
            for w in range(warnings.shape[0]):
                if warnings[w] != 0:
                    return UNSTABLE, k, w
        return DONE, k1, structure

    loop.structure = structure
    return loop


#: The period times of the runs under way, shared by those of one length and period; kept only while a run
#: holds them (a cache would keep 24 MB per 3,000,000 periods for the rest of the process: docs/reliability.md).
_TIMES: weakref.WeakValueDictionary = weakref.WeakValueDictionary()


def _period_times(n: int, control_period: float) -> np.ndarray:
    """``t_k = k T`` rounded to 12 digits, as core.py's periods take it (read-only: shared by runs)."""
    times = _TIMES.get((n, control_period))
    if times is None:
        # Filled one value at a time: a list of n Python floats first would cost 4x the array (100 MB at 3M periods).
        times = np.fromiter((round(k * control_period, 12) for k in range(n)), dtype=float, count=n)
        times.flags.writeable = False
        _TIMES[n, control_period] = times
    return times


def _offer(owner, method: str, *args):
    """``owner.method(*args)``, or None where ``owner`` has no such method."""
    offer = getattr(owner, method, None)
    return offer(*args) if offer is not None else None


class CompiledRun:
    """A run's compiled loop and everything it is called with, made by :func:`compiled_form`."""

    def __init__(self, engine, parts: dict, values: np.ndarray):
        backend, plant, data = engine.backend, engine.plant, engine.backend.data
        self.engine, self.parts = engine, parts
        gear = getattr(plant, "actuator_gear", None)
        gear = np.ones(backend.ctrl.shape) if gear is None else np.asarray(gear, dtype=float).reshape(-1).copy()
        geared = bool(np.any(gear != 1.0))
        external = engine.external
        function = {name: (part.function if part is not None else None) for name, part in parts.items()}
        sensors = self.sensors = engine.sensors
        jittered = sensors is not None and sensors.jitter_steps > 0
        self.structure = (function["observe"], function["control"], function["reference"],
                          function["disturb"] or no_disturbances, function["passive"], function["input_wrenches"],
                          bool(engine.limits), external, engine.wrenched, geared, function["schedule"],
                          sensors is not None, jittered, function["actuate"])
        self.loop = make_loop(*self.structure)
        self.times = _period_times(engine.n_control, engine.control_period)
        n_states, n_r = plant.n_states, len(plant.reference_names)
        self.x, self.x_step = np.zeros(n_states), np.zeros(n_states)
        self.r, self.r_dot, self.r_ddot = np.zeros(n_r), np.zeros(n_r), np.zeros(n_r)
        self.u = np.zeros(plant.n_inputs)
        self.command, self.applied = np.zeros(plant.n_inputs), np.zeros(plant.n_inputs)
        self.signals = np.zeros(len(engine.controller.signal_names))
        n_d = len(engine.disturbances.log_names)
        schedule = engine.schedules[0] if engine.schedules else None
        self.values = values  # the disturbances' logged values, then the parameters' (which parts may read)
        self.d_values, self.p_values = self.values[:n_d], self.values[n_d:]
        if schedule:  # the parameters the run starts from (engine.reset wrote them)
            self.p_values[:] = schedule.values
        self.report = np.zeros(3)  # a bad value, its physics step, the sampling step
        # Where the rows of the groups a recorder does not keep go (a one-row buffer is not kept).
        self.unkept = {4: self.values[None, :], 6: np.zeros((1, backend.qpos.shape[-1])),
                       7: np.zeros((1, plant.n_inputs))}
        self.physics = (engine.substeps, engine.timestep, engine.backend.model._address, data._address,
                        backend.qpos, backend.qvel, backend.ctrl, backend.xfrc, backend.qfrc, data.warning.number,
                        engine._limit_index.astype(np.int64), engine._lows, engine._highs, gear, backend.act)
        self.part_args = tuple(tuple(parts[name].args) if parts[name] is not None else ()
                               for name in ("observe", "control", "reference", "disturb", "passive", "input_wrenches",
                                            "schedule", "actuate"))
        nq, nv = backend.qpos.shape[-1], backend.qvel.shape[-1]
        self.nq, self.nv = nq, nv
        # The measurement's buffers and persistent state (placeholders without sensors).
        self.q_m, self.v_m, self.x_m, self.x_seen = np.zeros(nq), np.zeros(nv), np.zeros(n_states), np.zeros(n_states)
        self.sensor_args = sensors.compiled_state(nq, n_states) if sensors is not None else (np.zeros((1, n_states)),)
        self.no_draws = (np.zeros((1, nq)), np.zeros((1, nv)), np.zeros(1, dtype=np.int64))
        self.unseen = np.zeros((1, n_states))

    def chunk(self, k0: int, k1: int, buffers: tuple, signal_columns: np.ndarray, row0: int,
              seen: np.ndarray | None = None) -> tuple[int, int, int]:
        """Run periods ``k0 .. k1 - 1`` into the recorder's ``buffers`` (t, x, r, u, d, s, q, u_applied) and
        ``seen`` (x_seen) from ``row0``; ``None`` for a group it does not keep."""
        t, x, r, u, d, s, q, a = (self.unkept[i] if b is None else b for i, b in enumerate(buffers))
        draws = self.no_draws if self.sensors is None else self.sensors.tables(k1 - k0, self.nq, self.nv)
        return self.loop(k0, k1, self.times, *self.physics, self.x, self.x_step, self.r, self.r_dot, self.r_ddot,
                         self.u, self.command, self.applied, self.signals, self.values, self.d_values,
                         self.p_values, self.report, t, x, r, u, d, s, signal_columns, q, a, row0,
                         *self.part_args, *draws, self.q_m, self.v_m, self.x_m, self.x_seen,
                         self.unseen if seen is None else seen, self.sensor_args)

    def prepare(self, buffers: tuple, signal_columns: np.ndarray, row0: int, seen, progress) -> None:
        """Load or compile the loop for these arguments and check it is this structure's, before the first period.

        A call of no periods returns the stamp compiled into the machine code (:func:`make_loop`). Where it
        is another structure's (a wrong disk-cache entry), this structure's entries are removed from the
        cache, the loop is compiled again and one line on stderr says so. A first run on a machine
        tells ``progress`` (its ``phase``, where it has one) that the loop is being compiled.
        """
        phase = getattr(progress, "phase", None)
        cold = phase is not None and not kernel_cache.is_cached(self.loop)
        if cold:
            phase(COMPILING)
        if self.chunk(0, 0, buffers, signal_columns, row0, seen)[2] != self.loop.structure:
            kernel_cache.say_once("the compiled-code cache held another structure's machine code for this run's "
                                  "closed loop; the entry was removed and the loop is compiled again")
            kernel_cache.forget(self.loop)
            make_loop.cache_clear()  # a new dispatcher: the wrong code is in the old one's memory
            self.loop = make_loop(*self.structure)
            if self.chunk(0, 0, buffers, signal_columns, row0, seen)[2] != self.loop.structure:
                raise RuntimeError("the compiled closed loop does not return its structure's stamp "
                                   "after a fresh compile (a bug: please report it)")
        if cold:
            phase(None)

    def finish(self) -> None:
        """The schedule, if any, takes the parameters the compiled run left (the plant re-reads them)."""
        if self.engine.schedules:
            self.engine.schedules[0].finish(self.p_values)


def compiled_form(engine, min_steps: int | None = None) -> tuple[CompiledRun | None, str | None]:
    """The run's compiled loop, or ``(None, why not)`` in one line; call after ``engine.reset()``.

    The compiled path is taken only for runs of ``min_steps`` physics steps or more (default
    :data:`COMPILE_MIN_STEPS`), whatever is already compiled.
    """
    if compiled.UNAVAILABLE:
        return None, compiled.UNAVAILABLE
    if os.environ.get("FUZZY_SM_BACKEND") == "numpy":
        return None, "FUZZY_SM_BACKEND=numpy selects the Python path"
    if engine.backend.shape != ():
        return None, "the run is on a mujoco.batch backend"
    plant, controller, disturbances = engine.plant, engine.controller, engine.disturbances
    replaceable = [(controller, "compute"), (plant, "observe"), (plant, "passive_force"), (plant, "input_wrenches"),
                   (disturbances, "apply"), (engine.reference, "__call__")]
    if engine.actuation is not None:
        replaceable += [(engine.actuation, "apply"), (engine.actuation, "applied")]
    for owner, method in replaceable:
        if method in vars(owner):  # replaced on the object (an ablation, a test): its compiled form would ignore it
            return None, f"the {type(owner).__name__}'s {method} is replaced on the object"
    wanted = (("observe", plant, "compiled_observe", (), True),
              ("passive", plant, "compiled_passive", (), engine.passive),
              ("input_wrenches", plant, "compiled_input_wrenches", (), engine.wrenched),
              ("control", controller, "compiled_step", (), True),
              ("reference", engine.reference, "compiled", (), True),
              ("disturb", disturbances, "compiled", (plant, engine.n_control * engine.substeps),
               engine.external and not disturbances.empty),
              ("actuate", engine.actuation, "compiled", (), engine.actuation is not None))
    steps = engine.n_control * engine.substeps
    schedule = engine.schedules[0] if engine.schedules else None
    if schedule is not None:
        wanted += (("schedule", schedule, "compiled", (steps,), True),)
    parts = {}
    for name, owner, method, args, needed in wanted:
        parts[name] = _offer(owner, method, *args) if needed else None
        if needed and parts[name] is None:  # the owner's own words where it has them
            return None, getattr(owner, "compiled_reason", None) or (
                f"the {type(owner).__name__} has no compiled form ({method})")
    parts.setdefault("schedule", None)
    threshold = COMPILE_MIN_STEPS if min_steps is None else min_steps
    if steps < threshold:
        return None, (f"a short run ({steps} physics steps): compiling its loop would cost more than it saves "
                      f"(runs of {threshold} steps or more are compiled)")
    values = np.zeros(len(disturbances.log_names) + (len(schedule.log_names) if schedule else 0))
    if schedule is not None:
        reason = _follow_parameters(engine, parts, schedule, steps, values[len(disturbances.log_names):])
        if reason is not None:
            return None, reason
    return CompiledRun(engine, parts, values), None


def run_periods(run: CompiledRun, recorder, out, said: list[str], progress, cancelled=None) -> None:
    """The run's control periods on the compiled loop, chunk by chunk; stops are noted in ``out``.

    ``cancelled`` (a :class:`threading.Event`) ends the run between chunks as Ctrl-C would
    (a batch's worker threads do not receive Ctrl-C themselves).
    """
    try:
        _chunks(run, recorder, out, said, progress, cancelled)
    finally:
        run.finish()
    run.engine.controller.signals = run.signals.copy()  # the latest signals, as the Python path leaves them


def _chunks(run: CompiledRun, recorder, out, said: list[str], progress, cancelled) -> None:
    """The chunks of :func:`run_periods`, until the last period or the first stop."""
    engine = run.engine
    n = engine.n_control
    per_chunk = max(MIN_CHUNK, math.ceil(n / CHUNKS))
    k, seen = 0, len(said)
    while k < n:
        if cancelled is not None and cancelled.is_set():
            raise KeyboardInterrupt
        row0, count, buffers, columns = recorder.reserve(min(per_chunk, n - k))
        if k == 0:
            run.prepare(buffers, columns, row0, recorder.seen_rows(), progress)
        code, stop, column = run.chunk(k, k + count, buffers, columns, row0, recorder.seen_rows())
        if code == DONE:
            out.t, out.complete, k = float(run.times[stop - 1]), stop, stop
            if progress is not None:
                progress(k / n)
            continue
        out.t = t = float(run.times[stop])
        out.complete = stop + 1 if code == UNSTABLE else stop
        if code == INVALID:  # the period's row is whole once the first physics step after it was taken
            step = int(run.report[1])
            out.complete = stop + 1 if step > int(run.report[2]) else stop
            message = engine.schedules[0].domain_message(column, float(run.report[0]), t + step * engine.timestep)
            out.stop_one(0, "invalid", t, out.complete, message)
        elif code == LIMIT:
            engine._left_limits(out, _column_mask(column, len(engine.limits)),
                                run.x[engine._limit_index][None, :], t, stop)
        elif code == NONFINITE:
            out.stop(np.ones(1, dtype=bool), "diverged", t, stop, lambda i: engine.nonfinite_message(t))
        else:
            engine._unstable(out, np.ones(1, dtype=bool), said[seen:], t + engine.control_period, stop + 1)
        break


_PART_NAMES = {"observe": "state map", "passive": "passive forces", "input_wrenches": "input wrenches",
               "disturb": "disturbances"}
#: The leading arguments the loop calls each plant part with (docs/engine.md, "The compiled path").
_FIXED = {"observe": ("qpos", "qvel", "x"), "passive": ("qpos", "qvel", "qfrc"),
          "input_wrenches": ("qpos", "u", "xfrc"),
          "disturb": ("step", "t", "x", "qpos", "qvel", "xfrc", "values", "model_ptr", "data_ptr")}


def _follow_parameters(engine, parts: dict, schedule, steps: int, current: np.ndarray) -> str | None:
    """Make the run's plant parts follow its schedule (``parts`` updated); why they cannot, or None.

    The plant's compiled parts carry its parameters as constants. Each is built again from a
    plant of a model whose varied parameters differ (the friction a schedule varies, the masses
    an acceleration disturbance's ``M(q)`` reads): a part whose constants are the varied values
    themselves reads them from ``current``, the schedule's values (``(n_p,)``), at every call
    (:func:`~fuzzy_sm.sim.variation_kernels.live_part`), as the Python path's plant re-reads
    the model; other dependences keep the run on the Python path. The controller holds its own
    nominal plant and is not concerned.
    """
    from ..sim.variation_kernels import live_part

    probe, perturbed = schedule.perturbed_plant()
    if probe is None:
        return "the parameter schedule is not compiled: the plant cannot be rebuilt from a varied model"
    offers = {"observe": lambda: probe.compiled_observe(), "passive": lambda: probe.compiled_passive(),
              "input_wrenches": lambda: probe.compiled_input_wrenches()}
    disturbances = engine.disturbances
    if parts["disturb"] is not None:
        offers["disturb"] = lambda: disturbances.compiled(probe, steps)
    for name, offer in offers.items():
        if parts[name] is None:
            continue
        other = offer()
        followed = "it is not offered for the varied model" if other is None else live_part(
            parts[name], other, _FIXED[name], schedule.values, perturbed, current)
        disturbances.compiled_reason = None
        if isinstance(followed, str):
            return (f"the parameter schedule is not compiled: the {_PART_NAMES[name]} read the parameters "
                    f"it varies ({', '.join(schedule.log_names)}): {followed}")
        parts[name] = followed
    return None


def _column_mask(column: int, n: int) -> np.ndarray:
    """``(1, n)``: only ``column`` broken (the loop returns the first broken limit)."""
    mask = np.zeros((1, n), dtype=bool)
    mask[0, column] = True
    return mask


__all__ = ["CHUNKS", "COMPILE_MIN_STEPS", "COMPILING", "INVALID", "MIN_CHUNK", "CompiledRun", "compiled_form", "make_loop",
           "no_disturbances", "no_schedule", "run_periods"]
