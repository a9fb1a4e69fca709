"""The one closed loop: every control period of one simulation or of a batch, over a backend.

Every control period (a whole number of physics steps), for every simulation still running:

1. the time ``t = k T`` and the paper's state ``x`` from ``qpos, qvel``;
2. the state limits (leaving one ends the simulation as ``diverged``);
3. the reference at t and the controller's ``u`` (it also advances its adaptive
   parameters by one period); a non-finite ``u`` ends the simulation; the scenario's
   actuator, where it has one, turns the commanded ``u`` into the command it applies
   (:class:`~fuzzy_sm.sim.actuation.Actuation`: dead zone, saturation, rate limit);
4. the command ``/ gear`` into ``ctrl`` (``u`` is a generalized force; MuJoCo's motor applies ``gear * ctrl``,
   clamped by ``ctrlrange`` and ``forcerange``), held for the period (zero-order hold), and the log's row (a
   plant whose inputs are body wrenches it computes, the continuum robot, holds ``u``
   itself: step 5 adds its wrenches);
5. for every physics step of the period, from the state at its start: the parameter
   changes (a parameter leaving its domain ends the simulation as ``invalid``), the
   plant's passive joint forces (``qfrc_applied``), the disturbances
   (``xfrc_applied``), such a plant's input wrenches (added to ``xfrc_applied``),
   then the physics step;
6. MuJoCo's warnings (MuJoCo resets an unstable simulation and carries on, which
   would otherwise hide the failure): a simulation that warned ends as ``diverged``
   at the end of the period, keeping the sample taken before it.

A stopped simulation is frozen where it stopped (it is not stepped again), keeps every
sample recorded before it, and the others go on bit for bit as they would alone.
Ctrl-C ends every running simulation as ``interrupted``. The plant, controller and
disturbances are batch-first: one code path serves a backend of shape ``()`` (one
``MjData``) and of shape ``(nsim,)`` (``mujoco.batch``). Where every part of a single
run offers a compiled form, the same periods run compiled (:mod:`.compiled`), and
their stops are worded by this module's messages. See docs/engine.md.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from ..errors import ControllerOutputError, DomainError
from ..log import RunResult
from .compiled import compiled_form, run_periods
from .paths import choose, record

#: MuJoCo's distinct warnings a run keeps (``RunResult.warnings``); a run that warns every step says the same few.
MAX_WARNINGS = 20


class Engine:
    """The closed loops of ``loops`` (run descriptions of one structure), stepped together on ``backend``.

    ``plant``, ``controller`` and ``disturbances`` serve every simulation at once (for a
    batch, their differing numbers carry the batch axis: :func:`~fuzzy_sm.engine.batch.stack`);
    ``initial_state`` is ``backend.shape + (n_states,)``.
    """

    def __init__(self, loops: Sequence, backend, plant, controller, reference, disturbances,
                 initial_state: np.ndarray, sensors=None, actuation=None):
        first = loops[0]
        self.loops, self.backend = list(loops), backend
        self.plant, self.controller, self.reference, self.disturbances = plant, controller, reference, disturbances
        self.initial_state = initial_state
        #: What the controller sees (:class:`~fuzzy_sm.sim.sensors.Sensors`); None: the true state.
        self.sensors = sensors
        self.n_control, self.substeps = first.n_control, first.substeps
        self.timestep, self.control_period = first.timestep, first.control_period
        self.limits = first.limits
        self._limit_index = np.array([limit[0] for limit in self.limits], dtype=int)
        self._lows = np.array([limit[2] for limit in self.limits], dtype=float)
        self._highs = np.array([limit[3] for limit in self.limits], dtype=float)
        self.schedules = [loop.schedule for loop in self.loops] if first.schedule else None
        self.passive = first.passive
        #: The plant's inputs act as body wrenches it computes each physics step (the continuum robot).
        self.wrenched = bool(getattr(plant, "inputs_as_wrenches", False))
        self._held = None
        #: ``ctrl = u / gear``: the controller's u is a generalized force, the motor applies gear * ctrl
        #: (``u / 1.0`` is ``u`` bit for bit: the bundled models' gear is 1).
        self._gear = np.asarray(plant.actuator_gear, dtype=float)
        #: The scenario's actuator between ``u`` and ``ctrl`` (None: ``ctrl = u / gear``, docs/bench.md).
        self.actuation = actuation
        self.external = not disturbances.empty or bool(self.schedules) or self.passive or self.wrenched
        #: Why the last run took the Python path, in one line (None: it ran compiled, :mod:`.compiled`).
        self.compiled_reason: str | None = None
        #: The fewest physics steps for which a run compiles its loop (None: the default of :mod:`.compiled`).
        self.compile_min_steps: int | None = None

    def reset(self) -> None:
        """Every simulation at its initial state, every signal and controller restarted."""
        backend = self.backend
        if self.schedules:
            for i, (loop, schedule) in enumerate(zip(self.loops, self.schedules, strict=True)):
                schedule.reset()
                backend.set_parameters(i, loop.model)
            self._follow_plants()
        self.disturbances.reset(backend.shape)
        qpos, qvel = self.plant.joint_state(self.initial_state)
        backend.reset(qpos, qvel)  # MuJoCo's activations (an actuator's lag) at zero
        self.controller.reset(backend.shape)
        self._held = np.zeros(backend.shape + (self.plant.n_inputs,))  # u before the first (late) sample
        if self.sensors is not None:
            self.sensors.reset(backend.shape)
        if self.actuation is not None:
            self.actuation.reset(backend.shape)

    def run(self, recorder, progress: Callable[[float], None] | None = None,
            keep_interrupted: bool = True, said: list[str] | None = None, cancelled=None) -> list[RunResult]:
        """Run every simulation for the duration; one :class:`~fuzzy_sm.log.RunResult` each.

        ``recorder`` takes the log's rows (:mod:`fuzzy_sm.engine.recording`);
        ``progress(fraction)`` is called about 100 times. Ctrl-C ends the runs as
        ``interrupted`` and keeps them (``keep_interrupted``) or, for a sweep's chunk,
        discards them and raises again. The periods run compiled where every part offers
        a compiled form (:mod:`.compiled`; :attr:`compiled_reason` says why not, and every
        result records the path: :mod:`.paths`).
        ``said`` collects MuJoCo's warning texts where the caller installed the handler (a
        batch's threads share one), and ``cancelled`` stops a compiled run between chunks.
        """
        own_handler = said is None
        if own_handler:  # MuJoCo's warnings, here instead of the terminal and a MUJOCO_LOG.TXT
            said = []
            previous_handler = mujoco.get_mju_user_warning()
            mujoco.set_mju_user_warning(said.append)
        try:  # the reset computes the initial state's dynamics: MuJoCo may warn already (a singular inertia)
            self.reset()
            run, self.compiled_reason = choose(self, self.compile_min_steps, compiled_form)
        except BaseException:
            if own_handler:
                mujoco.set_mju_user_warning(previous_handler)
            raise
        out = Outcomes(self.backend)
        started = _time.perf_counter()
        try:
            with np.errstate(all="ignore"):  # non-finite values are caught below, not warned about
                if run is not None:
                    run_periods(run, recorder, out, said, progress, cancelled)
                else:
                    self._periods(recorder, out, said, progress)
        except KeyboardInterrupt:
            if not keep_interrupted:
                recorder.discard()
                raise
            out.stop(out.alive, "interrupted", out.t, out.complete, lambda i: self.interrupted_message(out.t))
        except BaseException:
            recorder.discard()
            raise
        finally:
            if own_handler:
                mujoco.set_mju_user_warning(previous_handler)
        wall = _time.perf_counter() - started
        out.finish()
        if progress is not None and all(s == "ok" for s in out.status):
            progress(1.0)
        try:
            logs = recorder.finish(out.recorded)
        except BaseException:
            recorder.discard()
            raise
        warnings = list(dict.fromkeys(" ".join(text.split()) for text in said))[:MAX_WARNINGS]
        return [RunResult(log, out.status[i], out.stopped_at[i] if out.status[i] == "diverged" else None,
                          out.message[i], wall / len(logs), int(out.recorded[i]) * self.substeps,
                          stopped_at=out.stopped_at[i], engine=record(self.compiled_reason), warnings=warnings)
                for i, log in enumerate(logs)]

    def _periods(self, recorder, out: "Outcomes", said: list[str], progress) -> None:
        """The control periods, recorded into ``recorder``; stops are noted in ``out``."""
        backend, plant, controller = self.backend, self.plant, self.controller
        n, sub, dt, tc = self.n_control, self.substeps, self.timestep, self.control_period
        qpos, qvel, ctrl = backend.qpos, backend.qvel, backend.ctrl
        observe, reference, compute = plant.observe, self.reference, controller.compute
        limited, external, nsim = bool(self.limits), self.external, backend.nsim
        actuation = self.actuation
        step, warned, isfinite = backend.step, backend.warned, math.isfinite
        report_every = max(1, n // 100)
        seen = 0
        sensors = self.sensors
        for k in range(n):
            t = round(k * tc, 12)  # k T without the float noise of the product
            out.t = t
            late = 0 if sensors is None else sensors.sampling_step()  # jitter: the previous u holds till then
            if late and not self._held_steps(k, late, t, out):
                return
            x = observe(qpos, qvel)
            if limited:
                value = x[..., self._limit_index]
                broken = ~((value >= self._lows) & (value <= self._highs))
                if broken.any() and self._left_limits(out, broken.reshape(nsim, -1), value.reshape(nsim, -1), t, k):
                    return
            r = reference(t)
            x_seen = x if sensors is None else sensors.measure(qpos, qvel, observe)  # the limits judge the true x
            u = compute(t, x_seen, r)
            if not k:  # once per run, on its first period: a wrong shape would fail below, far from its cause
                self._check_control(u)
            if not isfinite(u.sum()) and out.stop(  # a finite sum: every element is finite
                    ~np.isfinite(u).all(axis=-1).reshape(nsim), "diverged", t, k,
                    lambda i: self.nonfinite_message(t)):
                return
            command = u if actuation is None else actuation.apply(u)
            if self.wrenched:
                self._held = command
            else:
                ctrl[...] = command / self._gear
            recorder.record(t, x, r.value, u, controller.signals, qpos)
            if sensors is not None:
                recorder.record_seen(x_seen)
            if actuation is not None:
                recorder.record_applied(actuation.applied(ctrl, backend.act, command))
            if not external:
                out.complete = k + 1  # a sample counts once its row is whole
            for j in range(late, sub):
                if external:
                    values = self._external(k * sub + j, t + j * dt, x if j == late else observe(qpos, qvel), out)
                    if j == late:
                        recorder.record_disturbance(values)
                        out.complete = k + 1
                    if not out.running:
                        return
                step()
            if warned() and self._unstable(out, backend.unstable(), said[seen:], t + tc, k + 1):
                return
            seen = len(said)
            if progress is not None and k % report_every == 0:
                progress(k / n)

    def _held_steps(self, k: int, late: int, t: float, out: "Outcomes") -> bool:
        """The physics steps of period ``k`` before its late sampling instant (sampling jitter,
        docs/bench.md "Timing"), under the previous period's control; whether the run goes on."""
        sub, dt, backend = self.substeps, self.timestep, self.backend
        for j in range(late):
            if self.external:
                self._external(k * sub + j, t + j * dt, self.plant.observe(backend.qpos, backend.qvel), out)
                if not out.running:
                    return False
            backend.step()
        return True

    def _check_control(self, u) -> None:
        """Refuse a controller's ``u`` that is not an array of ``backend.shape + (n_inputs,)``, in one line
        (:class:`~fuzzy_sm.errors.ControllerOutputError`); a scalar is refused for a one-input plant too."""
        expected = self.backend.shape + (self.plant.n_inputs,)
        if isinstance(u, np.ndarray) and u.shape == expected:
            return
        got = f"shape {u.shape}" if isinstance(u, np.ndarray) else f"a {type(u).__name__}, not a numpy array"
        if isinstance(u, np.ndarray) and u.shape == ():
            got += " (a scalar)"
        controller = self.controller
        label = getattr(controller, "label", None) or f"the controller {type(controller).__name__}"
        form = "(n_inputs,)" if self.backend.shape == () else "(batch, n_inputs)"
        raise ControllerOutputError(
            f"{label}: returned u of {got} at t = 0; expected shape {expected} = {form}, one value per input "
            f"({', '.join(self.plant.input_names)}) (docs/examples/README.md)")

    @staticmethod
    def nonfinite_message(t: float) -> str:
        return f"the control became non-finite at t = {t:.4f} s"

    @staticmethod
    def interrupted_message(t: float) -> str:
        from ..stops import described  # the signal, where one other than Ctrl-C stopped the run

        return f"interrupted{described()} at t = {t:.4f} s"

    def _left_limits(self, out: "Outcomes", broken: np.ndarray, value: np.ndarray, t: float, k: int) -> bool:
        """Stop the simulations that left a limit (the first in the scenario's order names it)."""
        for i in np.flatnonzero(broken.any(axis=1) & out.alive):
            column = int(np.argmax(broken[i]))
            _, name, lo, hi, reason = self.limits[column]
            message = f"{name} = {value[i, column]:.4g} left its limits [{lo:.4g}, {hi:.4g}] at t = {t:.4f} s"
            out.stop_one(i, "diverged", t, k, f"{reason}: {message}" if reason else message)
        return not out.running

    def _unstable(self, out: "Outcomes", unstable: np.ndarray, said: list[str], t: float, samples: int) -> bool:
        """Stop the simulations MuJoCo warned about during the period that ended at ``t``.

        MuJoCo's text names the cause; when several simulations warned with different
        texts, which text is whose cannot be told, and each gets its counters' first warning.
        """
        new = unstable & out.alive
        texts = [text.strip() for text in said]
        common = texts[-1] if texts and (new.sum() == 1 or len(set(texts)) == 1) else None
        out.stop(new, "diverged", t, samples, lambda i: (
            f"MuJoCo became unstable at t = {t:.4f} s: {common or self.backend.warning_name(i)}"))
        return not out.running

    def _external(self, step: int, t: float, x: np.ndarray, out: "Outcomes") -> np.ndarray:
        """Everything acting on the plant besides the control, for one physics step, in this
        order: parameter changes, the plant's passive joint forces (``qfrc_applied``), the
        disturbances (``xfrc_applied``), the inputs of a plant that applies them as body
        wrenches (added to ``xfrc_applied``). Returns the logged values, ``shape + (n_d,)``."""
        backend = self.backend
        parameters = self._parameters(step, t, x, out) if self.schedules else None
        if self.passive:
            backend.qfrc[...] = self.plant.passive_force(backend.qpos, backend.qvel)
        values = self.disturbances.apply(step, t, x, backend.qpos, backend.kinematics, backend.xfrc)
        if self.wrenched:  # after the disturbances, which overwrite xfrc_applied
            backend.xfrc[...] += self.plant.input_wrenches(backend.qpos, self._held)
        return values if parameters is None else np.concatenate([values, parameters], axis=-1)

    def _parameters(self, step: int, t: float, x: np.ndarray, out: "Outcomes") -> np.ndarray:
        """Apply every simulation's parameter schedule; the parameters' values, ``shape + (n_p,)``."""
        states, rows, changed = x.reshape(self.backend.nsim, -1), [], False
        for i, (loop, schedule) in enumerate(zip(self.loops, self.schedules, strict=True)):
            if out.alive[i]:
                try:
                    schedule.apply(step, t, states[i])
                except DomainError as err:
                    out.stop_one(i, "invalid", out.t, out.complete, str(err))
                if schedule.changed:
                    self.backend.set_parameters(i, loop.model)
                    changed = True
            rows.append(schedule.values)
        if changed:
            self._follow_plants()
        return rows[0] if self.backend.shape == () else np.stack(rows)

    def _follow_plants(self) -> None:
        """A batch's merged plant takes its simulations' parameters again (a schedule changed some)."""
        if self.backend.shape != ():
            from .batch import stack

            self.plant.__dict__.update(stack([loop.plant for loop in self.loops], "plant").__dict__)


class Outcomes:
    """How each simulation of a run ends: status, time, message and samples kept, and which still run."""

    def __init__(self, backend):
        self.backend, nsim = backend, backend.nsim
        self.status = ["ok"] * nsim
        self.stopped_at: list[float | None] = [None] * nsim
        self.message: list[str | None] = [None] * nsim
        self.recorded = np.full(nsim, -1)
        self.alive = np.ones(nsim, dtype=bool)
        self.running = True
        self.t = 0.0
        self.complete = 0  # rows whose every group is written

    def stop(self, mask: np.ndarray, status: str, t: float, samples: int, message: Callable[[int], str]) -> bool:
        """Stop the running simulations of ``mask``; whether none is left."""
        for i in np.flatnonzero(mask & self.alive):
            self.stop_one(int(i), status, t, samples, message(int(i)))
        return not self.running

    def stop_one(self, i: int, status: str, t: float, samples: int, message: str) -> None:
        if not self.alive[i]:
            return
        self.status[i], self.stopped_at[i], self.message[i], self.recorded[i] = status, t, message, samples
        self.alive[i] = False
        self.running = bool(self.alive.any())
        self.backend.stop(np.flatnonzero(self.alive).astype(np.int32))  # found once per stop, not once per step

    def finish(self) -> None:
        """The simulations that ran to the end (or to Ctrl-C) keep every whole row."""
        self.recorded[self.recorded < 0] = self.complete


__all__ = ["Engine", "Outcomes"]
