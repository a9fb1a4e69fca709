"""Scalar signals that drive disturbances and time-varying parameters.

A signal is evaluated once per physics step, in time order, with the step index,
the time and the current state. Three kinds:

* :class:`ExpressionSignal`: a safe expression of ``t`` and the state (``"0.0873*sin(t)"``);
* :class:`RandomSteps`: piecewise constant, uniform on ``[low, high)``, redrawn
  every ``period`` starting at the signal's first step (paper 002's random masses
  and ``T_d``: MATLAB ``rand`` held over a resampling period);
* :class:`WhiteNoise`: band-limited white noise in the sense of Simulink's block of
  that name: Gaussian samples held for ``sample_time``, of variance
  ``power / sample_time``, so that the two-sided power spectral density is ``power``
  at low frequency; with a ``bandwidth`` B the sample time is ``1/(2B)``
  (paper 004's torque load). It can also be given by its ``std`` directly.

Random signals draw from their own ``numpy.random.Generator``, spawned from the
scenario seed (:class:`numpy.random.SeedSequence`): the same scenario and seed
give the same numbers, and adding a signal does not change the others'.

Compiled form (:meth:`Signal.compiled_code`): an expression signal is its expression
in numba source (:mod:`.expression_kernels`); a held random signal is a table of its
draws for the whole run, made from its seed before the run (the same numbers, in
the same order, as its :meth:`~_Held.value` calls draw), read by index in the kernel.
"""

from __future__ import annotations

import math

import numpy as np

from .expressions import Expression


class Signal:
    """Base class: ``value(step, t, environment) -> float``; ``prepare(timestep)`` once before a run."""

    def prepare(self, timestep: float) -> None:
        pass

    def reset(self) -> None:
        pass

    def value(self, step: int, t: float, environment: dict) -> float:  # pragma: no cover
        raise NotImplementedError

    def compiled_code(self, source, names: dict[str, str], first: str, window: tuple[int, int]) -> str | None:
        """Numba source of the value at physics step ``step`` inside a kernel being generated, or ``None``.

        ``source`` is the :class:`~fuzzy_sm.sim.generated.KernelSource` (constants become its
        arguments), ``names`` maps the expression variables to source text, ``first`` is the
        source text of the first step of the signal's window and ``window`` that window's
        ``(first, stop)`` steps for this run. ``None``: no compiled form (a plugin's signal).
        """
        return None


class ExpressionSignal(Signal):
    def __init__(self, expression: Expression):
        self.expression = expression

    def value(self, step, t, environment):
        return self.expression(environment)

    def compiled_code(self, source, names, first, window):
        from .expression_kernels import expression_code

        return expression_code(self.expression, names)


class _Held(Signal):
    """A random value redrawn every ``hold`` physics steps, counted from the first evaluated step."""

    def __init__(self, seed: np.random.SeedSequence, period: float):
        self.seed, self.period = seed, float(period)
        self.hold = 1
        self.reset()

    def prepare(self, timestep):
        steps = self.period / timestep
        if not math.isfinite(steps):  # a period so long (or a bandwidth so narrow) that it overflows
            raise ValueError(f"the period {self.period} s is too long for time steps of {timestep} s")
        self.hold = max(1, round(steps))
        if not math.isclose(self.hold * timestep, self.period, rel_tol=1e-9):
            raise ValueError(f"the period {self.period} s is not a whole number of time steps ({timestep} s)")

    def reset(self):
        self.rng = np.random.default_rng(self.seed)
        self._first = None
        self._index = None
        self._current = 0.0

    def draw(self) -> float:  # pragma: no cover
        raise NotImplementedError

    def table(self, first: int, stop: int) -> np.ndarray:
        """The values held from physics step ``first`` (the first evaluated) to ``stop`` (excluded), one per
        period, ``(ceil((stop - first) / hold),)``: what :meth:`value` returns at step ``first + i hold``.

        Drawn from a new generator of the same seed (the signal's own is untouched), in one call
        (numpy fills an array with the same draws, in order, as repeated single draws).
        """
        count = max(0, -(-(stop - first) // self.hold))
        return self.draws(np.random.default_rng(self.seed), count)

    def draws(self, rng: np.random.Generator, count: int) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def compiled_code(self, source, names, first, window):
        table, hold = source.argument(self.table(*window), "table"), source.argument(self.hold, "hold")
        return f"_d.held({table}, (step - {first}) // {hold})"

    def value(self, step, t, environment):
        if self._first is None:
            self._first = step
        index = (step - self._first) // self.hold
        if index != self._index:
            self._index, self._current = index, self.draw()
        return self._current


class RandomSteps(_Held):
    def __init__(self, seed, low: float, high: float, period: float):
        self.low, self.high = float(low), float(high)
        if not math.isfinite(self.high - self.low):  # numpy's uniform() cannot draw from it
            raise ValueError(f"the range [{self.low}, {self.high}) is wider than a float can hold")
        super().__init__(seed, period)

    def draw(self):
        return float(self.rng.uniform(self.low, self.high))

    def draws(self, rng, count):
        return rng.uniform(self.low, self.high, count)


class WhiteNoise(_Held):
    def __init__(self, seed, std: float, sample_time: float, mean: float = 0.0):
        self.std, self.mean = float(std), float(mean)
        super().__init__(seed, sample_time)

    @classmethod
    def from_power(cls, seed, power: float, bandwidth: float, mean: float = 0.0) -> "WhiteNoise":
        """Two-sided PSD ``power`` (unit^2/Hz) up to ``bandwidth`` Hz: held for ``1/(2B)``, variance ``2 B power``."""
        sample_time = 1.0 / (2.0 * bandwidth)
        std = math.sqrt(power / sample_time)
        if not (math.isfinite(sample_time) and math.isfinite(std)):
            raise ValueError(f"power {power} and bandwidth {bandwidth} Hz give a sample time of {sample_time} s "
                             f"and a standard deviation of {std}: not finite")
        return cls(seed, std, sample_time, mean)

    @property
    def power(self) -> float:
        return self.std**2 * self.period

    def draw(self):
        return float(self.mean + self.std * self.rng.standard_normal())

    def draws(self, rng, count):
        return self.mean + self.std * rng.standard_normal(count)
