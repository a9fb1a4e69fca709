"""Every scenario as a ``dm_env`` environment, built on dm_control (docs/envs.md).

>>> import fuzzy_sm.envs
>>> env = fuzzy_sm.envs.load("cartpole_hfsmc")                 # a bundled name, a path or a Scenario
>>> policy = env.controller.as_policy()                          # the scenario's own controller
>>> time_step = env.reset()
>>> while not time_step.last():                                  # doctest: +SKIP
...     time_step = env.step(policy(time_step))

One environment step is one control period of the scenario; the observation holds
the control instant, the paper's state, the joint state and the reference sample;
the action is the actuator command; the reward is minus the period's tracking cost;
an episode ends where a run of the scenario would stop, and is truncated at its
duration. Stepped with the scenario's controller as its policy, the environment
follows the run of ``fuzzy-sm run`` bit for bit (tests/test_envs.py).
"""

from .environment import ScenarioEnvironment, load
from .physics import ScenarioPhysics
from .task import ScenarioTask

__all__ = ["ScenarioEnvironment", "ScenarioPhysics", "ScenarioTask", "load"]
