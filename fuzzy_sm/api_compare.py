"""``fuzzy_sm.compare(scenario, controllers={...})``: named controllers side by side on one scenario.

Each contender is the scenario under another name (its run folder, its column), with its
controller made in Python (a function or a :class:`~fuzzy_sm.control.Controller` instance,
:mod:`fuzzy_sm.scenario.python_controller`), a ``controller:`` block of its own (a mapping,
validated as the file's block would be), or the scenario's own block (``None``). The
comparison itself is ``fuzzy-sm compare``'s (:func:`fuzzy_sm.compare.compare`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import yaml

from . import compare as _comparing
from .api_scenario import Scenario, load, python_hints
from .control import Controller
from .scenario import LoadedScenario, ScenarioError, load_scenario_data
from .scenario.python_controller import NOTE, with_controller


def single(scenarios) -> bool:
    """Whether ``scenarios`` is one scenario (what :func:`fuzzy_sm.load` takes), not a sequence of them."""
    return isinstance(scenarios, (str, Path, Mapping, Scenario, LoadedScenario))


def contenders(scenario, controllers: Mapping) -> tuple[list[LoadedScenario], list]:
    """The scenario once per named controller, and for each the function that puts its controller in.

    Raises :class:`~fuzzy_sm.scenario.ScenarioError` (one line) for fewer than two names, a name that cannot
    name a run folder, or a value that is no controller.
    """
    base = load(scenario).loaded
    if not isinstance(controllers, Mapping) or len(controllers) < 2:
        got = f"{len(controllers)}" if isinstance(controllers, Mapping) else type(controllers).__name__
        raise ScenarioError(base.path, "controllers", "expected a mapping of two or more names to controllers "
                            f"({{'mine': f, 'hfsmc': None}}), got {got}")
    text = base.text.partition("\n")[2] if base.text.startswith(NOTE) else base.text
    loaded, adapt = [], []
    for name, controller in controllers.items():
        data = yaml.safe_load(text)
        data["name"] = name  # validated as a scenario's name: it names the run folder
        if isinstance(controller, Mapping):
            data["controller"] = dict(controller)
        elif controller is not None and not (isinstance(controller, Controller) or callable(controller)):
            raise ScenarioError(base.path, f"controllers.{name}", "expected None (the scenario's own controller), "
                                "a controller: block (a mapping), a fuzzy_sm.control.Controller or a function "
                                f"u = f(t, x); got {type(controller).__name__}")
        loaded.append(load_scenario_data(data, base.path))
        python = controller is not None and not isinstance(controller, Mapping)
        adapt.append(_putting(controller, str(name)) if python else None)
    return loaded, adapt


def _putting(controller, name: str):
    return lambda setup: with_controller(setup, controller, name)


def compare_controllers(scenarios, controllers: Mapping, out, tuned: bool = False, **options):
    """:func:`fuzzy_sm.compare` with ``controllers`` (its docstring); ``options`` as :func:`fuzzy_sm.compare.compare`."""
    with python_hints():
        if not single(scenarios):
            if len(scenarios) != 1:
                raise ScenarioError(load(scenarios[0]).path, "controllers", "named controllers run on one "
                                    f"scenario; got {len(scenarios)} scenarios")
            scenarios = scenarios[0]
        if tuned:
            raise ScenarioError(load(scenarios).path, "tune", "a comparison of named controllers is not tuned "
                                "(leave tune and budget unset)")
        loaded, adapt = contenders(scenarios, controllers)
        folder = Path(out) if out is not None else Path("runs") / ("compare_" + "_vs_".join(s.name for s in loaded))
        return _comparing.compare(loaded, folder, adapt=adapt, **options)


__all__ = ["compare_controllers", "contenders", "single"]
