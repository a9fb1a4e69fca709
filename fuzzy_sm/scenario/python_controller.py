"""A built scenario with its ``controller:`` block replaced by a controller made in Python.

:func:`with_controller` is what ``fuzzy_sm.simulate(scenario, controller=...)`` and
``fuzzy_sm.compare(scenario, controllers={...})`` do to a built scenario: the closed loop
is rebuilt around a :class:`~fuzzy_sm.control.Controller` instance or a plain function
(:class:`~fuzzy_sm.control.function.FunctionController`), everything else (plant,
reference, disturbances, limits, sensors, actuators) as the scenario says. The recorded
scenario text says so in a first comment line, so that a run folder never passes for a run
of the file's own controller (its fingerprint differs: docs/reliability.md).
"""

from __future__ import annotations

import dataclasses

from ..control import Controller
from ..control.function import FunctionController
from ..errors import InputError
from ..engine.loop import ClosedLoop
from .building import Setup
from .errors import ScenarioError
from .loading import LoadedScenario


#: The first line of the text of a scenario whose controller was replaced in Python.
NOTE = "# controller: replaced in Python by"


def as_controller(controller, plant, control_period: float, name: str | None = None) -> Controller:
    """``controller`` as a :class:`~fuzzy_sm.control.Controller`: an instance as it is, a callable wrapped.

    Raises :class:`~fuzzy_sm.errors.InputError` for anything else (a class, a number).
    """
    if isinstance(controller, Controller):
        return controller
    if isinstance(controller, type):
        raise InputError(f"controller: {controller.__name__} is a class; pass an instance "
                            "(MyController(scenario.plant(), scenario.control_period)) or a function u = f(t, x)")
    if not callable(controller):
        raise InputError(f"controller: expected a fuzzy_sm.control.Controller or a function u = f(t, x), "
                            f"got {type(controller).__name__}")
    return FunctionController(controller, plant, control_period, name)


def describe(controller) -> str:
    """How a recorded scenario names a controller made in Python."""
    if isinstance(controller, FunctionController):
        return f"the Python function {controller.name!r}"
    return f"an instance of {type(controller).__module__}.{type(controller).__qualname__}"


def with_controller(setup: Setup, controller, name: str | None = None) -> Setup:
    """``setup`` with its controller replaced (the module docstring); ``setup`` itself is not changed.

    ``controller`` is a :class:`~fuzzy_sm.control.Controller` instance (its plant must have the
    scenario plant's states and inputs, its ``dt`` the control period) or a callable
    ``u = f(t, x[, reference])`` (:mod:`fuzzy_sm.control.function`); ``name`` names a function in
    messages and plots. Raises :class:`ScenarioError` (one line) for a controller that does not fit.
    """
    loop, file = setup.loop, setup.scenario.path
    plant = setup.controller.plant  # the controller's model: the scenario's nominal parameters applied
    built = as_controller(controller, plant, loop.control_period, name)
    if not isinstance(built, FunctionController):
        who = type(built).__name__
        theirs = getattr(built, "plant", None)
        for what in ("state_names", "input_names"):
            if tuple(getattr(theirs, what, ())) != tuple(getattr(plant, what)):
                raise ScenarioError(file, "controller", f"the {who} given in Python was made for a plant with "
                                    f"{what} {tuple(getattr(theirs, what, ()))}; this scenario's plant has "
                                    f"{tuple(getattr(plant, what))} (make it with scenario.plant())")
        if abs(float(getattr(built, "dt", 0.0)) - loop.control_period) > 1e-12 * loop.control_period:
            raise ScenarioError(file, "controller", f"the {who} given in Python has dt = {built.dt} s; this "
                                f"scenario's control period is {loop.control_period} s (scenario.control_period)")
    replaced = ClosedLoop(loop.model, loop.plant, built, loop.reference, loop.disturbances, loop.initial_state,
                          loop.duration, loop.control_period, loop.limits, loop.schedule, loop.sensors,
                          loop.actuation)
    replaced.engine.compile_min_steps = loop.engine.compile_min_steps
    text = setup.scenario.text
    if text.startswith(NOTE):  # replaced twice: the last one ran
        text = text.partition("\n")[2]
    text = f"{NOTE} {describe(built)}; the controller: block below did not run\n" + text
    scenario = LoadedScenario(setup.scenario.config, setup.scenario.path, text)
    return dataclasses.replace(setup, scenario=scenario, controller=built, loop=replaced)


__all__ = ["NOTE", "as_controller", "describe", "with_controller"]
