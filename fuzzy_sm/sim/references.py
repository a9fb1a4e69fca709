"""Reference trajectories r(t) of the tracked outputs, with their first two derivatives.

Sliding-mode laws need ``r``, ``r_dot`` and ``r_ddot`` (docs/controllers/hierarchical_smc.md,
"Subsystem sliding surfaces"); every
signal here supplies all three exactly (an ``expression`` signal states its
derivatives explicitly instead of differentiating numerically).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .expressions import Expression


class ReferenceSample(NamedTuple):
    """``r``, ``r_dot``, ``r_ddot`` of every tracked output at one instant, each ``(n_outputs,)``."""

    value: np.ndarray
    rate: np.ndarray
    acceleration: np.ndarray


class Signal:
    def __call__(self, t: float) -> tuple[float, float, float]:  # pragma: no cover
        raise NotImplementedError


@dataclass(frozen=True)
class Constant(Signal):
    """``r = value`` (``value`` after ``time``, ``initial`` before: a step)."""

    value: float = 0.0
    time: float = 0.0
    initial: float = 0.0

    def __call__(self, t):
        return (self.value if t >= self.time else self.initial), 0.0, 0.0


@dataclass(frozen=True)
class Sine(Signal):
    """``r = offset + amplitude sin(omega t + phase)``, omega in rad/s."""

    amplitude: float
    omega: float = 1.0
    phase: float = 0.0
    offset: float = 0.0

    def __call__(self, t):
        angle = self.omega * t + self.phase
        if not math.isfinite(angle):  # omega t + phase overflowed: math.sin would raise; NaN ends the run
            return math.nan, math.nan, math.nan
        s, c = math.sin(angle), math.cos(angle)
        a, w = self.amplitude, self.omega
        return self.offset + a * s, a * w * c, -a * w * w * s


@dataclass(frozen=True)
class ExpressionTrajectory(Signal):
    """``r``, ``r_dot`` and ``r_ddot`` given as expressions of ``t``."""

    value: Expression
    rate: Expression
    acceleration: Expression

    def __call__(self, t):
        env = {"t": t}
        return float(self.value(env)), float(self.rate(env)), float(self.acceleration(env))


class Reference:
    """The references of all tracked outputs (missing ones are 0: regulation)."""

    def __init__(self, signals: Sequence[Signal]):
        self.signals = tuple(signals)
        self.constant = all(isinstance(s, Constant) and s.time <= 0 for s in self.signals)
        if self.constant:
            values = np.array([s(0.0)[0] for s in self.signals], dtype=float)
            zeros = np.zeros(len(self.signals))
            self._fixed = ReferenceSample(values, zeros, zeros.copy())

    def __call__(self, t: float) -> ReferenceSample:
        if self.constant:
            return self._fixed
        samples = np.array([s(t) for s in self.signals], dtype=float)
        return ReferenceSample(samples[:, 0], samples[:, 1], samples[:, 2])
