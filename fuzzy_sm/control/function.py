"""A plain Python function as a controller: ``u = f(t, x)`` or ``u = f(t, x, reference)``.

What :func:`fuzzy_sm.simulate` and :func:`fuzzy_sm.compare` make of a callable passed as
``controller=`` (docs/examples/README.md, "Your controller as a Python function"): no
class, no ``Config``, no registration. The function is called once per control period
with

* ``t``: float, the control instant ``k T`` [s];
* ``x``: float64 array ``(n_states,)``, the paper's state in ``plant.state_names`` order
  (a fresh array each call; the function may keep it);
* ``reference`` (only when the function takes a third positional argument with no default,
  or ``*args``): a :class:`~fuzzy_sm.sim.references.ReferenceSample` whose ``value``,
  ``rate`` and ``acceleration`` are each ``(n_outputs,)`` in ``plant.output_names`` order;

and returns ``u``, one generalized force per plant input: anything :func:`numpy.asarray`
makes a float array of shape ``(n_inputs,)`` (a list, a tuple, an array). A scalar is
refused, also for a one-input plant (``return [u]``): the engine checks the first
period's ``u`` and names the function (:class:`~fuzzy_sm.errors.ControllerOutputError`).
The function keeps whatever state it wants itself (a closure, an object's method); the
engine never resets it. It runs on the Python path (interpreted), and the run says why
(``Run.engine``, ``run.json``).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

import numpy as np

from .base import Controller


def takes_reference(function: Callable) -> bool:
    """Whether ``function`` is called with the reference sample: a third positional parameter without a
    default, or ``*args``. A signature Python cannot read (some built-ins) gets ``(t, x)``."""
    try:
        parameters = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):
        return False
    positional = [p for p in parameters if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if any(p.kind is p.VAR_POSITIONAL for p in parameters):
        return True
    return len([p for p in positional if p.default is p.empty]) >= 3


def function_name(function: Callable) -> str:
    """The name a message gives ``function``: its qualified name, else its class's."""
    return getattr(function, "__qualname__", None) or getattr(function, "__name__", None) or type(function).__name__


class FunctionController(Controller):
    """``u = function(t, x[, reference])`` each control period (the module docstring), on the Python path.

    Parameters
    ----------
    function : callable
        The law.
    plant : fuzzy_sm.plants.Plant
        The controller's model of the plant (names and sizes only: the function is not given it).
    control_period : float
        ``T`` [s].
    name : str, optional
        What messages and plots call it (default: the function's qualified name).
    """

    title = "a Python function"

    def __init__(self, function: Callable, plant, control_period: float, name: str | None = None):
        super().__init__(plant, control_period)
        self.function = function
        self.name = name or function_name(function)
        self.title = f"{self.name} (a Python function)"
        #: What the engine's message calls it (:meth:`fuzzy_sm.engine.core.Engine._check_control`).
        self.label = f"the controller function {self.name!r}"
        self._with_reference = takes_reference(function)
        #: Why the run is interpreted (:func:`fuzzy_sm.engine.compiled.compiled_form` reads it).
        self.compiled_reason = (f"the controller is the Python function {self.name!r}, called once per control "
                                "period (a registered controller's compiled_step runs compiled)")

    @classmethod
    def from_config(cls, config, plant, control_period):  # pragma: no cover - never in a scenario file
        raise TypeError("a FunctionController is made from a function, not from a controller: block")

    def reset(self, batch_shape: tuple[int, ...] = ()) -> None:
        if batch_shape != ():
            raise ValueError(f"{self.label} runs one simulation at a time, not a batch of {batch_shape}")

    def compute(self, t, x, reference):
        state = np.array(x, dtype=float)  # the function's own copy: the engine's buffer moves on
        u = self.function(t, state, reference) if self._with_reference else self.function(t, state)
        if u is None:  # numpy would make it nan: the engine's check says what it is
            return u
        try:
            return np.asarray(u, dtype=float)
        except (TypeError, ValueError):
            return u  # not numbers: the engine's check names what it is

    def __repr__(self) -> str:
        return f"<FunctionController {self.name!r}>"


__all__ = ["FunctionController", "function_name", "takes_reference"]
