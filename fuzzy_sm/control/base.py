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
    """Base class of all controllers: the contract a plugin's controller honours.

    A controller sees the paper's state ``x``, the time and the reference sample, never
    MuJoCo, and returns the control ``u`` held over the next control period (zero-order
    hold). Adaptive laws advance their parameters by one explicit Euler step of the control
    period inside :meth:`compute`, with the control they just computed.

    A subclass implements

    * ``Config``: a pydantic model (subclass :class:`fuzzy_sm.schema.Strict`) of its
      ``controller:`` block, whose ``type`` field is ``Literal["<its name>"]``;
    * :meth:`from_config` ``(config, plant, control_period)``: the controller;
    * :meth:`reset` ``(batch_shape)``: its internal state (adaptive parameters,
      :attr:`signals`) allocated for a batch of that shape and restarted;
    * :meth:`compute` ``(t, x, reference) -> u``;

    and may add :meth:`compiled_step` (its law as a numba function: the run then takes
    the compiled closed loop, at the bundled controllers' speed), :meth:`plot_panels` and
    :meth:`run_metrics`, and set :attr:`title` and :attr:`metric_signals`. It is made
    usable in scenarios by :func:`fuzzy_sm.register_controller`.

    Batch-first: ``x`` is ``(..., n_states)``, each of ``reference.value``, ``reference.rate``,
    ``reference.acceleration`` is ``(..., n_outputs)``, ``u`` is ``(..., n_inputs)`` and
    :attr:`signals` ``(..., len(signal_names))``, all float64. A single run is a batch of
    shape ``()`` (``x`` ``(n_states,)``), a sweep on ``mujoco.batch`` one of ``(B,)``; what
    differs between a sweep's runs (a gain) arrives with that batch axis. The names and
    sizes come from the plant: ``plant.state_names``, ``plant.output_names`` (the tracked
    states), ``plant.reference_names``, ``plant.input_names``.

    Parameters
    ----------
    plant : fuzzy_sm.plants.Plant
        The controller's model of the plant (the scenario's nominal plant where it gives one).
    control_period : float
        ``T`` [s], kept as :attr:`dt`: the Euler step of adaptive laws.

    See Also
    --------
    docs/examples/README.md : the plugin guide; ``docs/examples/my_controller.py`` (numpy)
        and ``docs/examples/super_twisting.py`` (with a compiled step).
    docs/engine.md : the closed loop and its compiled path.
    """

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
        """The control ``u`` (``(..., n_inputs)``) to hold over the next control period.

        The engine checks the first period's ``u`` of every run: anything but a numpy array of
        ``batch_shape + (n_inputs,)`` (a scalar included) is one line naming the controller
        (:class:`~fuzzy_sm.errors.ControllerOutputError`).
        """

    def compiled_step(self):
        """The control law of one simulation as a numba function for the compiled closed loop, or ``None``.

        Called by the engine after ``reset(())`` (a single run) for every run long enough
        to compile (docs/engine.md, "The compiled path"). ``None`` (this default) keeps the run on
        the Python path (interpreted: :meth:`compute` once per period, several times slower),
        and the run records why (``run.json``'s ``engine``); a plugin's controller is told so
        once on stderr. A controller that can also be used on ``mujoco.batch`` (a sweep) keeps
        :meth:`compute`: both must give the same numbers.

        Returns
        -------
        fuzzy_sm.compiled.CompiledPart or None
            ``CompiledPart(function, args)``: ``function`` a numba dispatcher (decorate it with
            :func:`fuzzy_sm.fuzzy.kernels.njit`: cached on disk, no GIL, numpy's division), called
            once per control period as::

                function(t, x, r, r_dot, r_ddot, u, signals, *args)

            ``t`` : float64, the sampling instant ``k T``.
            ``x`` : float64 array ``(n_states,)``, the paper's state (read only).
            ``r, r_dot, r_ddot`` : float64 arrays ``(n_outputs,)`` each, the reference sample
            (``reference.value``, ``.rate``, ``.acceleration`` of :meth:`compute`; read only).
            ``u`` : float64 array ``(n_inputs,)``, written: the control of the period.
            ``signals`` : float64 array ``(len(signal_names),)``, written: the logged signals.
            ``args`` : the constants and the persistent state, in the order the function takes
            them: C-contiguous float64 (or int64) arrays, Python floats and ints, tuples of those.
            State the law advances (an integral, an adaptive estimate) is the controller's
            **own** arrays, advanced in place, so that after a compiled run the object holds
            what :meth:`compute` would leave. Nothing is returned.

            The function must use the operations of :meth:`compute` in the same order for the
            two paths to agree bit for bit (otherwise to roundoff). The engine compiles it for
            these argument types before the run; a function numba cannot compile keeps the run
            interpreted with numba's message as the reason.
        """
        return None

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
