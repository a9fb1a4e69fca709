"""What reaches the plant: the commanded ``u`` through the scenario's actuator, batch-first.

docs/bench.md, "Actuators", states the laws and their order.

Every control period, after the engine has checked that the controller's ``u`` is finite,
:meth:`Actuation.apply` turns the commanded ``u`` ``shape + (n_u,)`` into the command held
for the period (zero-order hold), in this order:

1. dead zone ``d``: ``u - d`` above ``d``, ``u + d`` below ``-d``, ``0`` between (a
   continuous dead zone: the actuator's output starts from zero at the edge);
2. saturation: ``min(max(u, low), high)`` (the scenario's bound, or the model's
   ``ctrlrange x gear`` / ``forcerange`` with ``saturation: model``);
3. rate limit ``R`` (physical units per second) at the control period ``T``:
   ``v_k = v_{k-1} + min(max(u_k - v_{k-1}, -R T), R T)``, from ``v_{-1} = 0`` (the actuator
   starts at rest).

The engine writes ``ctrl = command / gear``; a first-order lag is then MuJoCo's own
actuator dynamics (``dyntype`` filter on the plant's actuators, set before the model is
compiled: :func:`lagged_model`), and MuJoCo's clamps (``ctrlrange``, ``forcerange``) act as
they always do. :meth:`Actuation.applied` is the generalized force MuJoCo applies during
the period's first physics step, ``gear x actuator_force``: the same operations as
MuJoCo's ``mj_fwdActuation`` for a fixed-gain, bias-free motor (the activation at the
period's start where the actuator lags), so that the log's ``u_applied`` row is known
before the step (tests/test_actuation.py checks it against ``data.actuator_force``).

:func:`actuate` is the compiled form of both (the same operations in the same order), so
the compiled loop gives the Python path's bits.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from ..compiled import CompiledPart
from ..fuzzy.kernels import njit
from ..plants.actuators import Actuator


class Actuation:
    """The scenario's actuator between the controller and MuJoCo, for every input (arrays ``(n_u,)``,
    or ``(nsim, n_u)`` once a batch's runs are stacked).

    ``dead``, ``low``/``high`` and ``step`` (the rate limit times the control period) are the
    knobs; ``use_dead``, ``use_sat``, ``use_rate`` whether each is on (a knob that is off is
    not computed, so that its absence changes no bit); ``rated`` which inputs the rate limit
    holds. ``gear``, ``gain``, ``ctrl_low``/``ctrl_high``, ``force_low``/``force_high`` and
    ``act_index`` describe MuJoCo's actuators (:meth:`applied`); ``lagged`` which of them
    carry MuJoCo's filter dynamics (``act[act_index]`` their activation), ``wrenched`` whether the
    plant applies its inputs itself as body wrenches (no MuJoCo actuator: the command is what is applied).
    """

    def __init__(self, n_inputs: int, *, dead=None, low=None, high=None, rate=None, control_period: float = 1.0,
                 gear=None, gain=None, ctrl_range=None, force_range=None, act_index=None, lagged=None,
                 wrenched: bool = False):
        def per_input(values, default):
            return np.full(n_inputs, default) if values is None else np.asarray(values, dtype=float).copy()

        self.use_dead, self.use_sat = dead is not None, low is not None or high is not None
        self.use_rate = rate is not None
        self.dead = per_input(dead, 0.0)
        self.low, self.high = per_input(low, -math.inf), per_input(high, math.inf)
        rate = per_input(rate, math.inf)
        self.rated = np.isfinite(rate)
        self.step = np.where(self.rated, rate * control_period, math.inf)
        self.gear, self.gain = per_input(gear, 1.0), per_input(gain, 1.0)
        unlimited = np.full((n_inputs, 2), (-math.inf, math.inf))
        ctrl_range = unlimited if ctrl_range is None else np.asarray(ctrl_range, dtype=float)
        force_range = unlimited if force_range is None else np.asarray(force_range, dtype=float)
        self.ctrl_low, self.ctrl_high = ctrl_range[:, 0].copy(), ctrl_range[:, 1].copy()
        self.force_low, self.force_high = force_range[:, 0].copy(), force_range[:, 1].copy()
        self.act_index = np.zeros(n_inputs, dtype=np.int64) if act_index is None else np.asarray(act_index, np.int64)
        self.lagged = np.zeros(n_inputs, dtype=bool) if lagged is None else np.asarray(lagged, dtype=bool)
        self.use_lag, self.wrenched = bool(self.lagged.any()), bool(wrenched)
        self.held = np.zeros(n_inputs)  # v_{k-1} of the rate limit

    def reset(self, shape: tuple[int, ...]) -> None:
        """The actuator at rest (``v_{-1} = 0``) for a backend of batch ``shape``."""
        self.held = np.zeros(shape + self.dead.shape[-1:])

    def apply(self, u: np.ndarray) -> np.ndarray:
        """The command held for the period, ``shape + (n_u,)``, from the commanded ``u`` (module docstring)."""
        v = u
        if self.use_dead:
            d = self.dead
            v = np.where(v > d, v - d, np.where(v < -d, v + d, 0.0))
        if self.use_sat:
            v = np.minimum(np.maximum(v, self.low), self.high)
        if self.use_rate:
            held = self.held
            v = np.where(self.rated, held + np.minimum(np.maximum(v - held, -self.step), self.step), v)
            self.held[...] = v
        return v

    def applied(self, ctrl: np.ndarray, act: np.ndarray, command: np.ndarray) -> np.ndarray:
        """The generalized force of each input during the period's first physics step, ``shape + (n_u,)``:
        ``gear * clip(gain * clip(ctrl, ctrlrange), forcerange)``, or with the lag
        ``gear * clip(gain * act, forcerange)`` (MuJoCo's ``mj_fwdActuation``); ``command`` itself where
        the plant applies its inputs as wrenches."""
        if self.wrenched:
            return command
        v = np.minimum(np.maximum(ctrl, self.ctrl_low), self.ctrl_high)
        if self.use_lag:
            v = np.where(self.lagged, act[..., self.act_index], v)
        return self.gear * np.minimum(np.maximum(self.gain * v, self.force_low), self.force_high)

    def compiled(self) -> CompiledPart:
        """``actuate(u, command OUT, ctrl OUT, act, applied OUT, divisor, *args)``: :meth:`apply`, ``ctrl = command /
        divisor`` and :meth:`applied` of one simulation (:mod:`fuzzy_sm.engine.compiled`)."""
        return CompiledPart(actuate, (self.use_dead, self.use_sat, self.use_rate, self.wrenched, self.use_lag,
                                      self.dead, self.low, self.high, self.step, self.rated, self.held,
                                      self.gear, self.gain, self.ctrl_low, self.ctrl_high, self.force_low,
                                      self.force_high, self.lagged, self.act_index))


@njit
def actuate(u, command, ctrl, act, applied, divisor, use_dead, use_sat, use_rate, wrenched, use_lag, dead, low, high,
            step, rated, held, gear, gain, ctrl_low, ctrl_high, force_low, force_high, lagged, act_index):
    """One period of :class:`Actuation` for one simulation: the command, ``ctrl = command / divisor`` (the
    engine's gear), and the applied force; the operations of :meth:`Actuation.apply` and :meth:`Actuation.applied`."""
    for i in range(u.shape[0]):
        v = u[i]
        if use_dead:
            d = dead[i]
            v = v - d if v > d else (v + d if v < -d else 0.0)
        if use_sat:
            v = min(max(v, low[i]), high[i])
        if use_rate:
            if rated[i]:
                v = held[i] + min(max(v - held[i], -step[i]), step[i])
            held[i] = v
        command[i] = v
        if wrenched:
            applied[i] = v
            continue
        ctrl[i] = v / divisor[i]
        c = min(max(ctrl[i], ctrl_low[i]), ctrl_high[i])
        if use_lag and lagged[i]:
            c = act[act_index[i]]
        applied[i] = gear[i] * min(max(gain[i] * c, force_low[i]), force_high[i])


def with_scenario_actuator(found, actuation: Actuation | None, input_names) -> tuple | None:
    """The inputs' :class:`~fuzzy_sm.plants.actuators.Actuator` s (``found``: MuJoCo's, ``None`` where the inputs
    are not its motors) with the scenario's dead zone and bound, which the saturation metrics read
    (docs/metrics.md §3.1); ``found`` itself where the scenario has neither."""
    if actuation is None or not (actuation.use_sat or actuation.use_dead):
        return found
    base = found if found is not None else tuple(Actuator(name, 1.0, 1.0) for name in input_names)
    return tuple(dataclasses.replace(a, dead_zone=float(actuation.dead[i]) if actuation.use_dead else 0.0,
                                     bound=(float(actuation.low[i]), float(actuation.high[i])))
                 for i, a in enumerate(base))


def filter_dyntype(integrator: int) -> int:
    """The filter MuJoCo integrates a lag with: ``filterexact`` (the exact response to a held input) under the
    Euler-type integrators, ``filter`` under RK4 (whose stages mix ``filterexact``'s exact update with the
    other stages and lose it; RK4 integrates the linear filter itself to about 1e-8 of the step at dt/tau = 0.05)."""
    return int(mujoco.mjtDyn.mjDYN_FILTER if integrator == mujoco.mjtIntegrator.mjINT_RK4
               else mujoco.mjtDyn.mjDYN_FILTEREXACT)


def lagged_model(spec: mujoco.MjSpec, time_constants, integrator: int) -> mujoco.MjModel:
    """``spec`` compiled with a first-order lag of time constant ``time_constants[i]`` (s, ``None``: none) on its
    actuator ``i``: MuJoCo's filter dynamics (``dyntype``, ``dynprm[0] = tau``, ``actearly`` off, so that the
    force of a step uses the activation at its start). Each lagged actuator gets one activation in ``act``."""
    for actuator, tau in zip(spec.actuators, time_constants, strict=True):
        if tau is None:
            continue
        actuator.dyntype = filter_dyntype(integrator)
        actuator.dynprm[0] = float(tau)
        actuator.actearly = 0
    return spec.compile()


__all__ = ["Actuation", "actuate", "filter_dyntype", "lagged_model", "with_scenario_actuator"]
