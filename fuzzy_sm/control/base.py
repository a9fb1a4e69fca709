"""The small interface every controller implements.

A controller sees the paper's state ``x`` (never MuJoCo), the time and the
reference sample, and returns the actuator command. Adaptive controllers advance
their parameters by one explicit Euler step of one control period inside
:meth:`Controller.compute`, using the control they just computed
(docs/controllers/fuzzy_systems.md §6: read x, compute u, update the adaptive
parameters, apply u).

Batch-first: ``x`` is ``(..., n_states)`` and ``u`` ``(..., n_inputs)``; a single
run is a batch of shape ``()``. :meth:`reset` allocates the internal state for a
batch shape.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from ..plants import Plant
from ..sim.references import ReferenceSample
from .policy import ControllerPolicy


class Controller(ABC):
    """Base class of all controllers."""

    #: What it is, in one line (shown by ``fuzzy-sm`` and in plots).
    title: ClassVar[str]
    #: Internal signals that :meth:`run_metrics` reads (the rest need not be kept by a sweep).
    metric_signals: ClassVar[tuple[str, ...]] = ()
    #: Whether :meth:`compute` runs the compiled law (decided by :meth:`reset`; :func:`compiled_law_applies`).
    _compiled: bool = False

    def __init__(self, plant: Plant, control_period: float):
        self.plant = plant
        self.dt = float(control_period)
        #: Names of the internal signals exposed for logging, in the order of :attr:`signals`.
        self.signal_names: tuple[str, ...] = ()
        #: Latest values of the internal signals, ``(..., len(signal_names))``.
        self.signals = np.zeros(0)

    @classmethod
    @abstractmethod
    def from_config(cls, config, plant: Plant, control_period: float) -> "Controller":
        """Build from the validated configuration (the class's ``Config`` model)."""

    @abstractmethod
    def reset(self, batch_shape: tuple[int, ...] = ()) -> None:
        """Restore the initial internal state for a batch of the given shape."""

    @abstractmethod
    def compute(self, t: float, x: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """The control ``u`` (``(..., n_inputs)``) to hold over the next control period."""

    def as_policy(self) -> ControllerPolicy:
        """This controller as a policy of a :mod:`fuzzy_sm.envs` environment: ``policy(time_step) -> u``.

        The policy keeps this controller's adaptive state from step to step and
        restarts it on the first step of each episode (docs/envs.md).
        """
        return ControllerPolicy(self)

    def plot_panels(self) -> list[tuple[str, tuple[str, ...]]]:
        """Panels of internal signals for the run's plot: ``(title, signal names)``."""
        return []

    def run_metrics(self, log, transition_bands=(0.05, 0.01), late_window=10.0) -> dict:
        """Controller-specific metrics of a finished (or diverged) run, for ``metrics.json``."""
        return {}


class TracksOutputs:
    """Mixin: tracking errors ``e = x_out - r`` and ``e_dot = x_rate - r_dot`` of the plant's outputs."""

    def _init_tracking(self, plant: Plant) -> None:
        names = plant.state_names
        self._outputs = np.array([names.index(o) for o in plant.output_names])
        self._rates = np.array([names.index(r) for r in plant.output_rates])

    def errors(self, x: np.ndarray, reference: ReferenceSample) -> tuple[np.ndarray, np.ndarray]:
        return x[..., self._outputs] - reference.value, x[..., self._rates] - reference.rate


def saturate(z):
    """``sat(z) = clip(z, -1, 1)``, for scalars and arrays alike."""
    return np.minimum(np.maximum(z, -1.0), 1.0)


def compiled_law_applies(controller, base: type, hooks: tuple[str, ...], parts=()) -> bool:
    """Whether ``controller`` can run its compiled law: the numba backend and ``base``'s own hooks.

    A compiled kernel encodes the hooks of ``base`` (docs/performance.md). A subclass that
    overrides one, or an instance that replaces one (an ablation does), gets the numpy
    reference, which calls them. ``parts`` are ``(object, its class, method names)`` of
    helper objects whose methods the kernel encodes too (a sliding surface).
    """
    if getattr(controller, "backend", "numpy") != "numba":
        return False
    if any(getattr(type(controller), hook) is not getattr(base, hook) or hook in vars(controller) for hook in hooks):
        return False
    return all(type(part) is cls and not set(methods) & set(vars(part)) for part, cls, methods in parts)
