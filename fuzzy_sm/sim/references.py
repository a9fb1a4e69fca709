"""Reference trajectories r(t) of the tracked outputs, with their first two derivatives.

Sliding-mode laws need ``r``, ``r_dot`` and ``r_ddot`` (docs/controllers/hierarchical_smc.md,
"Subsystem sliding surfaces"); every
signal here supplies all three exactly (an ``expression`` signal states its
derivatives explicitly instead of differentiating numerically).

:meth:`Reference.compiled` is the numba form for the compiled closed loop
(docs/compiled_expressions.md): ``reference(k, t, r, r_dot, r_ddot, *args)``
writes the three ``(n_outputs,)`` arrays at control step ``k``, time ``t``, with the
same operations as the Python signals (``math.sin`` is the C library's in both, so a
sine is bit for bit; an expression's functions may differ from numpy's by an ulp).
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

    def compiled_lines(self, source, i: int) -> list[str] | None:
        """Numba source lines writing ``r[i], r_dot[i], r_ddot[i]`` at time ``t`` (constants become
        ``source``'s arguments), or ``None``: no compiled form (a plugin's signal)."""
        return None


@dataclass(frozen=True)
class Constant(Signal):
    """``r = value`` (``value`` after ``time``, ``initial`` before: a step)."""

    value: float = 0.0
    time: float = 0.0
    initial: float = 0.0

    def __call__(self, t):
        return (self.value if t >= self.time else self.initial), 0.0, 0.0

    def compiled_lines(self, source, i):
        value, time, initial = source.arguments((float(self.value), float(self.time), float(self.initial)))
        return [f"r[{i}] = {value} if t >= {time} else {initial}", f"r_dot[{i}] = 0.0", f"r_ddot[{i}] = 0.0"]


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

    def compiled_lines(self, source, i):
        a, w, phase, offset = source.arguments(
            (float(self.amplitude), float(self.omega), float(self.phase), float(self.offset)))
        return [f"angle = {w} * t + {phase}",
                "if not math.isfinite(angle):",
                f"    r[{i}] = r_dot[{i}] = r_ddot[{i}] = math.nan",
                "else:",
                "    s, c = math.sin(angle), math.cos(angle)",
                f"    r[{i}], r_dot[{i}], r_ddot[{i}] = {offset} + {a} * s, {a} * {w} * c, -{a} * {w} * {w} * s"]


@dataclass(frozen=True)
class ExpressionTrajectory(Signal):
    """``r``, ``r_dot`` and ``r_ddot`` given as expressions of ``t``."""

    value: Expression
    rate: Expression
    acceleration: Expression

    def __call__(self, t):
        env = {"t": t}
        return float(self.value(env)), float(self.rate(env)), float(self.acceleration(env))

    def compiled_lines(self, source, i):
        from .expression_kernels import expression_code

        names = {"t": "t"}
        return [f"r[{i}] = {expression_code(self.value, names)}", f"r_dot[{i}] = {expression_code(self.rate, names)}",
                f"r_ddot[{i}] = {expression_code(self.acceleration, names)}"]


class Reference:
    """The references of all tracked outputs (missing ones are 0: regulation)."""

    def __init__(self, signals: Sequence[Signal]):
        self.signals = tuple(signals)
        #: Why :meth:`compiled` gave no compiled form (one line), ``None`` when it gave one.
        self.compiled_reason: str | None = None
        self.constant = all(isinstance(s, Constant) and s.time <= 0 for s in self.signals)
        if self.constant:
            values = np.array([s(0.0)[0] for s in self.signals], dtype=float)
            zeros = np.zeros(len(self.signals))
            self._fixed = ReferenceSample(values, zeros, zeros.copy())

    def compiled(self):
        """``reference(k, t, r, r_dot, r_ddot (n_outputs,) OUT, *args)`` as a ``CompiledPart``, or ``None``
        (:attr:`compiled_reason` says why)."""
        from ..plants.kernel_parts import CompiledPart, compiled_available
        from .expression_kernels import IMPORTS
        from .generated import KernelSource

        self.compiled_reason = None
        if not compiled_available():
            self.compiled_reason = "the reference is not compiled: compiled kernels are off"
            return None
        source = KernelSource("reference", ("k", "t", "r", "r_dot", "r_ddot"), IMPORTS + "import math\n")
        if self.constant:  # the same fixed sample at every step
            value = source.argument(np.ascontiguousarray(self._fixed.value))
            source.line(f"r[:] = {value}")
            source.line("r_dot[:] = 0.0")
            source.line("r_ddot[:] = 0.0")
            return CompiledPart(source.function(), tuple(source.args))
        for i, signal in enumerate(self.signals):
            lines = signal.compiled_lines(source, i)
            if lines is None:
                self.compiled_reason = f"the reference is not compiled: {type(signal).__name__} has no compiled form"
                return None
            for line in lines:
                source.line(line)
        return CompiledPart(source.function(), tuple(source.args))

    def __call__(self, t: float) -> ReferenceSample:
        if self.constant:
            return self._fixed
        samples = np.array([s(t) for s in self.signals], dtype=float)
        return ReferenceSample(samples[:, 0], samples[:, 1], samples[:, 2])
