"""``fuzzy_sm.envs.load``: a scenario, built, as a ``dm_control.rl.control.Environment`` (docs/envs.md)."""

from __future__ import annotations

from dm_control.rl import control

from .. import api
from ..scenario import ScenarioError, Setup, build, load_scenario_text
from .compatibility import require_dm_control
from .physics import ScenarioPhysics
from .task import ScenarioTask


class ScenarioEnvironment(control.Environment):
    """dm_control's environment over a scenario's physics and task, with the scenario's pieces at hand.

    ``time_limit`` is not used: the task itself truncates the episode after the
    scenario's whole number of control periods (a time limit divided by the control
    period in floating point could grant one step more or less).
    """

    def __init__(self, setup: Setup):
        task = ScenarioTask(setup)
        physics = ScenarioPhysics.of_model(setup.model)
        # legacy_step is dm_control's mj_step2/mj_step1 split; the physics steps with plain mj_step anyway.
        super().__init__(physics, task, n_sub_steps=setup.loop.substeps, legacy_step=False)

    @property
    def setup(self) -> Setup:
        """The built scenario (:class:`~fuzzy_sm.scenario.Setup`)."""
        return self.task.setup

    @property
    def controller(self):
        """The scenario's controller: ``env.controller.as_policy()`` is the policy a run applies."""
        return self.task.setup.controller


def load(scenario: api.ScenarioLike, seed: int | None = None) -> ScenarioEnvironment:
    """A scenario as a ``dm_env.Environment``.

    Parameters
    ----------
    scenario : fuzzy_sm.Scenario, str or pathlib.Path
        What :func:`fuzzy_sm.load` takes: a bundled scenario's name, a path, or a
        scenario (``fuzzy_sm.load(name).replace({"simulation.duration": 2})``).
    seed : int, optional
        Overrides the scenario's ``seed``, as :func:`fuzzy_sm.simulate` does; every
        episode restarts the random signals from it.

    Returns
    -------
    ScenarioEnvironment
        A ``dm_control.rl.control.Environment`` (docs/envs.md).

    Raises
    ------
    fuzzy_sm.scenario.ScenarioError
        A scenario that cannot be built, whose initial state is already outside
        its ``limits`` (a run of it would stop before its first control period), or
        with a ``sensors:`` section (an environment observes the true state), or with an ``actuators:``
        section (docs/bench.md), which acts on the engine's ``u``, not on an action.
    fuzzy_sm.errors.DependencyError
        The installed dm_control does not work with the installed MuJoCo: one line naming both
        versions and the pip command that installs a working pair (docs/dependencies.md).
    """
    require_dm_control()  # an incompatible dm_control is one line with the fix, not its traceback
    loaded = api.load(scenario).loaded
    if seed is not None:
        loaded = load_scenario_text(loaded.text, loaded.path, seed=seed)
    setup = build(loaded)
    if setup.loop.sensors is not None:  # the agent observes the true state: the section would be silently lost
        raise ScenarioError(loaded.path, "sensors", "an environment observes the true state; a scenario with a "
                            "sensors: section runs with fuzzy-sm run or fuzzy_sm.simulate (docs/bench.md)")
    if setup.loop.actuation is not None:  # an action is ctrl itself: the engine's actuator would not act on it
        raise ScenarioError(loaded.path, "actuators", "an environment's action is MuJoCo's ctrl itself, so the "
                            "scenario's actuator (dead zone, saturation, rate limit, the u_applied log) would not "
                            "act on it; remove the actuators: section to make an environment of the scenario")
    for index, name, low, high, _ in setup.loop.limits:
        value = setup.loop.initial_state[index]
        if not low <= value <= high:
            raise ScenarioError(loaded.path, "initial_state",
                                f"{name} = {value:.4g} is outside limits.{name} [{low:.4g}, {high:.4g}]: "
                                "an episode would end before its first step")
    return ScenarioEnvironment(setup)


__all__ = ["ScenarioEnvironment", "load"]
