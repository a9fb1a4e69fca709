"""What the controller sees: measured joint positions and velocities, delayed, sampled with jitter.

Every control period ``k`` the engine measures MuJoCo's true ``qpos, qvel`` (joint level,
every joint a hinge or a slide, so ``nq = nv`` and coordinate ``i`` of both is joint ``i``),
and the plant's own state map (``plant.observe``) turns the measured ``q_m, v_m`` into the
paper's state the controller sees (docs/bench.md, "Sensors"):

* positions: ``q_m = Q(q + b + sigma z)``, ``z`` standard normal, with the quantiser
  ``Q(v) = s * rint(v / s)`` (round half to even) on the joints with a step ``s > 0``
  (``resolution``, or ``2 pi / counts_per_revolution`` on a hinge);
* velocities: ``measured`` ``v_m = qvel + sigma_v z_v``; ``difference``
  ``v_m[k] = (q_m[k] - q_m[k-1]) / T``; ``filtered`` ``v_m[k] = a v_m[k-1] + c (q_m[k] - q_m[k-1])``
  with ``a = 1 / (1 + w T)``, ``c = w / (1 + w T)``, ``w = 2 pi f_c`` (the backward-Euler image of
  ``s w / (s + w)``); both estimators start at rest (``q_m[-1] = q_m[0]``, ``v_m[-1] = 0``);
* a delay of ``d`` periods: the controller sees the state measured ``d`` periods earlier, and
  the measurement of period 0 during the first ``d`` periods;
* sampling jitter: the sampling instant of period ``k`` is ``k T + d_k dt``, ``d_k`` drawn
  uniformly among ``0 .. m`` physics steps (``m = floor(jitter / dt)``) as
  ``min(floor(u_k (m + 1)), m)`` with ``u_k`` uniform on ``[0, 1)``.

The random numbers come from three generators of the sensors' own seed (positions,
velocities, jitter), drawn once per period in that order and in the same numbers whether
one period at a time (the Python path, :meth:`Sensors.measure`) or as a chunk's tables
(the compiled path, :meth:`Sensors.tables`): numpy fills an array with the draws that
repeated single calls make. Shapes: one run ``()``, a batch ``(nsim,)`` in front.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..fuzzy.kernels import njit

#: Velocity sources, in the order of their codes in the compiled kernel.
SOURCES = ("measured", "difference", "filtered")


class Sensors:
    """The measurement of one run (or, :meth:`stacked`, of a batch's runs: numbers with a batch axis).

    Parameters
    ----------
    bias, noise, step : (nq,) arrays
        Per joint coordinate: constant bias, Gaussian std, quantisation step (0: none).
    velocity_noise : (nv,) array
        Std of the measured velocities (``source == "measured"`` only).
    source : str
        One of :data:`SOURCES`.
    cutoff : float
        The filtered derivative's cut-off frequency in Hz (``source == "filtered"``).
    delay : int
        Whole control periods between measuring and seeing.
    jitter_steps : int
        ``m``: the most physics steps the sampling instant is late (0: no jitter).
    seed : numpy.random.SeedSequence
        The sensors' own stream; three children (positions, velocities, jitter).
    control_period : float
        ``T`` [s], the estimators' step.
    """

    def __init__(self, bias, noise, step, velocity_noise, source: str, cutoff: float, delay: int,
                 jitter_steps: int, seed: np.random.SeedSequence, control_period: float):
        self.bias, self.noise = np.asarray(bias, dtype=float), np.asarray(noise, dtype=float)
        self.step = np.asarray(step, dtype=float)
        self.velocity_noise = np.asarray(velocity_noise, dtype=float)
        self.source, self.cutoff, self.delay = source, float(cutoff), int(delay)
        self.jitter_steps, self.control_period = int(jitter_steps), float(control_period)
        self.seeds = [np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, i)) for i in range(3)]
        omega = 2.0 * math.pi * self.cutoff
        self.a = 1.0 / (1.0 + omega * self.control_period)  # filtered: v[k] = a v[k-1] + c (q[k] - q[k-1])
        self.c = omega / (1.0 + omega * self.control_period)
        self.quantised = np.flatnonzero(self.step > 0)
        self.members: list[Sensors] | None = None  # a batch's runs, each with its own generators
        self.reset(())

    @classmethod
    def stacked(cls, runs: Sequence["Sensors"]) -> "Sensors":
        """One measurement for a batch of runs, each keeping its own generators; numbers that differ
        (bias, noise, steps, cut-off) get a leading batch axis.

        Raises ``ValueError`` when the runs differ in structure (velocity source, delay) or have
        sampling jitter (each run would sample at its own physics step: such runs go one by one).
        """
        first = runs[0]
        if any(run.source != first.source or run.delay != first.delay for run in runs):
            raise ValueError("the runs' sensors differ in velocity source or delay")
        if any(run.jitter_steps for run in runs):
            raise ValueError("sampling jitter: each run samples at its own physics step")
        merged = cls.__new__(cls)
        merged.__dict__.update(first.__dict__)
        for name in ("bias", "noise", "step", "velocity_noise"):
            values = [getattr(run, name) for run in runs]
            if any(not np.array_equal(v, values[0]) for v in values):
                setattr(merged, name, np.stack(values))
        for name in ("a", "c"):
            values = [getattr(run, name) for run in runs]
            if any(v != values[0] for v in values):
                setattr(merged, name, np.array(values)[:, None])
        merged.quantised = np.flatnonzero(np.any(np.reshape(merged.step > 0, (-1, merged.step.shape[-1])), axis=0))
        merged.members = list(runs)
        merged.reset((len(runs),))
        return merged

    def reset(self, shape: tuple[int, ...]) -> None:
        """Restart the generators, the estimators and the delay line for runs of ``shape``."""
        self.shape = shape
        owners = self.members or [self]
        self.rngs = [[np.random.default_rng(s) for s in owner.seeds] for owner in owners]
        self.k = 0
        self.q_previous = self.v_previous = None
        self.line: list[np.ndarray] = []

    def sampling_step(self) -> int:
        """``d_k`` of the next period: how many physics steps its sampling instant is late (one run only)."""
        if not self.jitter_steps:
            return 0
        return jitter_step(float(self.rngs[0][2].random()), self.jitter_steps)

    def measure(self, qpos: np.ndarray, qvel: np.ndarray, observe) -> np.ndarray:
        """The state the controller sees this period, ``shape + (n_x,)`` (a new array), from the true
        ``qpos`` ``shape + (nq,)`` and ``qvel`` ``shape + (nv,)``; advances one period."""
        z_q, z_v = self._draws(qpos.shape[-1], qvel.shape[-1])
        q = (qpos + self.bias) + self.noise * z_q
        if self.quantised.size:
            i = self.quantised
            step = self.step[..., i]  # a batch's runs may quantise different joints: keep the others'
            q[..., i] = np.where(step > 0, step * np.rint(q[..., i] / step), q[..., i])
        if self.source == "measured":
            v = qvel + self.velocity_noise * z_v
        else:
            previous = q if self.q_previous is None else self.q_previous
            if self.source == "difference":
                v = (q - previous) / self.control_period
            else:
                v_previous = np.zeros_like(q) if self.v_previous is None else self.v_previous
                v = self.a * v_previous + self.c * (q - previous)
            self.q_previous, self.v_previous = q, v
        x = np.array(observe(q, v), dtype=float)
        if not self.line:  # the first d periods see period 0's measurement
            self.line = [x] * (self.delay + 1)
        self.line[self.k % (self.delay + 1)] = x
        seen = self.line[(self.k + 1) % (self.delay + 1)].copy()
        self.k += 1
        return seen

    def _draws(self, nq: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
        """This period's standard normals of the positions and velocities, ``shape + (nq,)``, ``shape + (nv,)``."""
        velocities = self.source == "measured"
        z_q = [rngs[0].standard_normal(nq) for rngs in self.rngs]
        z_v = [rngs[1].standard_normal(nv) if velocities else np.zeros(nv) for rngs in self.rngs]
        if self.members is None:
            return z_q[0], z_v[0]
        return np.stack(z_q), np.stack(z_v)

    def tables(self, count: int, nq: int, nv: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The next ``count`` periods' draws for the compiled loop (one run): ``z_q (count, nq)``,
        ``z_v (count, nv)`` and ``d_k (count,)``, the numbers :meth:`measure` and
        :meth:`sampling_step` would draw one period at a time."""
        rng_q, rng_v, rng_j = self.rngs[0]
        z_q = rng_q.standard_normal((count, nq))
        z_v = rng_v.standard_normal((count, nv)) if self.source == "measured" else np.zeros((count, nv))
        if self.jitter_steps:
            uniform = rng_j.random(count)
            d = np.array([jitter_step(float(u), self.jitter_steps) for u in uniform], dtype=np.int64)
        else:
            d = np.zeros(count, dtype=np.int64)
        return z_q, z_v, d

    def compiled_state(self, nq: int, n_states: int) -> tuple:
        """The arguments of :func:`measure_positions` and :func:`see` after the per-period ones: the
        constants, then the persistent state (previous measurement and estimate, delay line)."""
        return (self.bias, self.noise, self.step, self.quantised.astype(np.int64), self.velocity_noise,
                SOURCES.index(self.source), self.a, self.c, self.control_period,
                np.zeros(nq), np.zeros(nq), np.zeros((self.delay + 1, n_states)))


def jitter_step(uniform: float, most: int) -> int:
    """``d_k = min(floor(u (m + 1)), m)``: a whole number of physics steps, uniform on ``0 .. m``."""
    return min(int(math.floor(uniform * (most + 1))), most)


@njit
def measure_positions(k, q_true, v_true, z_q, z_v, q, v, bias, noise, step, quantised, velocity_noise, source,
                      a, c, period, q_previous, v_previous, line):
    """The compiled :meth:`Sensors.measure` up to the state map: ``q, v`` (nq,) OUT from the true
    ``q_true, v_true`` and this period's draws ``z_q, z_v``; ``k`` is the period (0: the estimators
    start at rest). The same operations, in the same order, as the numpy form. The trailing
    arguments are :meth:`Sensors.compiled_state`'s, whose last, the delay ``line``, is :func:`see`'s."""
    n = q.shape[0]
    for i in range(n):
        q[i] = (q_true[i] + bias[i]) + noise[i] * z_q[i]
    for j in range(quantised.shape[0]):
        i = quantised[j]
        q[i] = step[i] * np.rint(q[i] / step[i])
    if source == 0:
        for i in range(n):
            v[i] = v_true[i] + velocity_noise[i] * z_v[i]
        return
    for i in range(n):
        previous = q[i] if k == 0 else q_previous[i]
        if source == 1:
            v[i] = (q[i] - previous) / period
        else:
            v[i] = a * (0.0 if k == 0 else v_previous[i]) + c * (q[i] - previous)
        q_previous[i], v_previous[i] = q[i], v[i]


@njit
def see(k, x, seen, line):
    """The delay line: store the measured state ``x`` (n_x,) of period ``k`` and write into ``seen`` (n_x,)
    OUT the one of period ``k - d`` (of period 0 while ``k < d``); ``line`` is ``(d + 1, n_x)``."""
    slots = line.shape[0]
    if k == 0:
        for s in range(slots):
            line[s] = x
    line[k % slots] = x
    seen[:] = line[(k + 1) % slots]


__all__ = ["SOURCES", "Sensors", "jitter_step", "measure_positions", "see"]
