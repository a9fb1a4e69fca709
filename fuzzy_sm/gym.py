"""Every bundled scenario as a Gymnasium environment, on the dm_env layer of :mod:`fuzzy_sm.envs` (docs/envs.md,
"Gymnasium").

>>> import gymnasium
>>> import fuzzy_sm.gym                                   # registers fuzzy_sm/<scenario> for every bundled one
>>> env = gymnasium.make("fuzzy_sm/cartpole_hfsmc")      # doctest: +SKIP
>>> observation, info = env.reset(seed=0)               # doctest: +SKIP

Gymnasium 1.x reads no entry points: importing this module registers the environments
(``gymnasium.make("fuzzy_sm.gym:fuzzy_sm/cartpole_hfsmc")`` imports it for you). One step is
one control period of the scenario, stepped by the dm_env environment of
:func:`fuzzy_sm.envs.load` (this module adds no third implementation of the period):

* observation: a ``Dict`` of float64 ``Box`` es, what a controller sees: ``time`` ``(1,)``, ``state``
  ``(n_states,)``, ``reference``, ``reference_rate``, ``reference_acceleration`` ``(n_outputs,)``
  each (the dm_env observation without ``qpos``/``qvel``, so that a policy runs unchanged as a
  controller: :func:`policy_controller`);
* action: MuJoCo's ``ctrl``, a ``Box`` bounded by the actuators' ``ctrlrange`` where they are limited
  (unbounded otherwise); for the continuum robot its input wrenches ``u``;
* reward: minus the period's tracking cost, ``-T/2 (c(t_k) + c(t_k+1))`` with ``c = sum_i (y_i - r_i)^2``
  (the metrics' ISE, docs/envs.md);
* ``terminated`` where a run of the scenario would stop early (``diverged``, ``invalid``),
  ``truncated`` at the scenario's duration; ``info`` has ``status``, ``message`` and ``time``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import api
from .errors import DependencyError

try:
    import gymnasium
    from gymnasium import spaces
except ImportError:  # an optional extra: one line with the fix, not the import's traceback
    raise DependencyError("fuzzy_sm.gym needs gymnasium, which is not installed: pip install 'fuzzy-sm[gymnasium]' "
                          "(an optional extra)") from None
from .control.function import FunctionController
from .control.policy import REFERENCE, REFERENCE_ACCELERATION, REFERENCE_RATE, STATE, TIME

#: The namespace of the registered ids: ``fuzzy_sm/<scenario>``.
NAMESPACE = "fuzzy_sm"
#: The keys of an observation, in order.
KEYS = (TIME, STATE, REFERENCE, REFERENCE_RATE, REFERENCE_ACCELERATION)


class ScenarioGymEnv(gymnasium.Env):
    """A scenario as a :class:`gymnasium.Env` (the module docstring), over :func:`fuzzy_sm.envs.load`.

    Parameters
    ----------
    scenario : fuzzy_sm.Scenario, str, pathlib.Path or mapping
        What :func:`fuzzy_sm.load` takes.
    seed : int, optional
        The scenario's seed (its random signals); ``reset(seed=...)`` sets it too.
    render_mode : {None, "rgb_array"}
        ``"rgb_array"``: :meth:`render` returns a frame of the scenario's camera (OpenGL needed).

    Raises
    ------
    fuzzy_sm.scenario.ScenarioError
        A scenario that cannot be an environment (what :func:`fuzzy_sm.envs.load` refuses).
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, scenario, seed: int | None = None, render_mode: str | None = None):
        from . import envs

        self.scenario = api.load(scenario)
        self.render_mode = render_mode
        self._seed = self.scenario.config.seed if seed is None else seed  # the scenario's random signals' seed
        self._env = envs.load(self.scenario, seed=seed)
        task = self._env.task
        self.metadata = {**self.metadata, "render_fps": max(1, round(1 / task.control_period))}
        self.observation_names = {key: task.observation_names[key] for key in KEYS}
        self.observation_space = spaces.Dict({
            key: spaces.Box(-np.inf, np.inf, (len(names),), np.float64) for key, names in self.observation_names.items()})
        spec = self._env.action_spec()
        low = np.broadcast_to(getattr(spec, "minimum", -np.inf), spec.shape).astype(np.float64)
        high = np.broadcast_to(getattr(spec, "maximum", np.inf), spec.shape).astype(np.float64)
        self.action_space = spaces.Box(low, high, spec.shape, np.float64)
        #: The names of the action's columns (the plant's inputs).
        self.action_names = tuple(task.plant.input_names)

    @property
    def dm_env(self):
        """The dm_env environment underneath (:class:`fuzzy_sm.envs.ScenarioEnvironment`)."""
        return self._env

    def _observation(self, time_step) -> dict[str, np.ndarray]:
        observed = time_step.observation
        return {key: np.array(observed[key], dtype=np.float64).reshape(-1) for key in KEYS}

    def _info(self) -> dict:
        task = self._env.task
        return {"status": task.status, "message": task.message, "time": task.time}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """The scenario's start; a ``seed`` other than the scenario's current one rebuilds it with that seed
        (its random signals: masses, noise loads); the same seed gives the same episode."""
        super().reset(seed=seed)
        if seed is not None and seed != self._seed:
            from . import envs

            self._seed, self._env = seed, envs.load(self.scenario, seed=seed)
        return self._observation(self._env.reset()), self._info()

    def step(self, action):
        time_step = self._env.step(np.asarray(action, dtype=np.float64))
        reward = float(time_step.reward or 0.0)
        ended = time_step.last()
        truncated = bool(ended and self._env.task.status == "ok")
        return self._observation(time_step), reward, bool(ended and not truncated), truncated, self._info()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        camera = self._env.setup.camera
        options = self.scenario.config.outputs.video
        return self._env.physics.render(options.height, options.width, camera_id=camera if camera else -1)


def observation_of(t: float, x: np.ndarray, reference) -> dict[str, np.ndarray]:
    """The observation :class:`ScenarioGymEnv` gives at instant ``t`` in state ``x`` with that reference sample."""
    return {TIME: np.array([t], dtype=np.float64), STATE: np.array(x, dtype=np.float64),
            REFERENCE: np.array(reference.value, dtype=np.float64),
            REFERENCE_RATE: np.array(reference.rate, dtype=np.float64),
            REFERENCE_ACCELERATION: np.array(reference.acceleration, dtype=np.float64)}


def policy_controller(policy: Callable, scenario, name: str | None = None) -> FunctionController:
    """A Gymnasium policy ``action = policy(observation)`` as a controller of ``scenario``.

    For :func:`fuzzy_sm.simulate` and :func:`fuzzy_sm.compare` (``controllers={"agent":
    policy_controller(policy, scenario), "hfsmc": None}``): each control period the policy gets
    the observation :class:`ScenarioGymEnv` would give (:func:`observation_of`), and its action,
    MuJoCo's ``ctrl``, becomes the ``u`` that a run turns back into that ``ctrl`` (``u = action * gear``;
    the bundled models' gear is 1, and the run then applies the policy's action bit for bit). It
    runs interpreted, like any function.
    """
    scenario = api.load(scenario)
    plant = scenario.plant()
    wrenched = getattr(plant, "inputs_as_wrenches", False)
    gear = None if wrenched else np.asarray(getattr(plant, "actuator_gear", 1.0), dtype=float)

    def law(t, x, reference):
        action = np.asarray(policy(observation_of(t, x, reference)), dtype=float)
        return action if gear is None else action * gear

    label = name or getattr(policy, "__qualname__", None) or type(policy).__name__
    return FunctionController(law, plant, scenario.control_period, label)


def environment_scenarios() -> list[str]:
    """The bundled scenarios that can be environments: no ``sensors:`` and no ``actuators:`` section (docs/envs.md)."""
    usable = []
    for name in api.bundled_scenarios():
        config = api.load(name).config
        if config.sensors is None and config.actuators is None:
            usable.append(name)
    return usable


def register_bundled() -> list[str]:
    """Register ``fuzzy_sm/<name>`` for every bundled scenario that can be an environment (done on import); the ids."""
    ids = []
    for name in environment_scenarios():
        env_id = f"{NAMESPACE}/{name}"
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=f"{__name__}:ScenarioGymEnv", kwargs={"scenario": name})
        ids.append(env_id)
    return ids


#: The ids registered by importing this module.
IDS = tuple(register_bundled())

__all__ = ["IDS", "KEYS", "NAMESPACE", "ScenarioGymEnv", "environment_scenarios", "observation_of",
           "policy_controller", "register_bundled"]
