"""Scenarios as Gymnasium environments (issue 29): registered ids, gymnasium's own checker, the same
period as the dm_env layer and as a run, and a Gymnasium policy in fuzzy_sm.compare beside a bundled
controller."""

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the environments need gymnasium: pip install 'fuzzy-sm[gymnasium]'")

import fuzzy_sm  # noqa: E402
import fuzzy_sm.gym  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

DURATION = 0.3


@pytest.fixture(scope="module")
def short():
    return fuzzy_sm.load("cartpole_hfsmc").replace({"simulation.duration": DURATION,
                                                    "outputs": {"plot": False, "video": {"enabled": False}}})


def _checked(env) -> None:
    with warnings.catch_warnings():
        # gymnasium's advice for learning (finite, normalised boxes); a plant's state and force are unbounded
        warnings.filterwarnings("ignore", message=".*(infinity|symmetric and normalized)")
        check_env(env.unwrapped, skip_render_check=True)  # rendering needs OpenGL, which a test machine may lack


def test_a_registered_scenario_passes_gymnasiums_checker():
    assert "fuzzy_sm/cartpole_hfsmc" in fuzzy_sm.gym.IDS and "fuzzy_sm/cartpole_hfsmc" in gymnasium.registry
    env = gymnasium.make("fuzzy_sm/cartpole_hfsmc")
    assert env.action_space.shape == (1,) and env.observation_space["state"].shape == (4,)
    _checked(env)


def pd_policy(observation):
    x = observation["state"]
    return np.array([-(40.0 * x[0] + 8.0 * x[1])])


def test_a_policy_steps_the_environment_as_a_run_applies_it(short):
    """The same deterministic policy, through the environment and as a controller of a run: the same states."""
    env = fuzzy_sm.gym.ScenarioGymEnv(short)
    observation, info = env.reset(seed=0)
    states, rewards, ended = [observation["state"]], [], (False, False)
    while not any(ended):
        observation, reward, *ended, info = env.step(pd_policy(observation))
        states.append(observation["state"])
        rewards.append(reward)
    assert ended == [False, True] and info["status"] == "ok"  # truncated at the duration
    run = fuzzy_sm.simulate(short, controller=fuzzy_sm.gym.policy_controller(pd_policy, short))
    assert np.array_equal(np.array(states[:-1]), run.x)  # the run logs each period's start
    # The rewards of the logged periods add up to the run's ISE over the tracked outputs (docs/envs.md).
    ise = sum(run.metrics["outputs"][output]["ise"] for output in run.metrics["outputs"])
    assert np.isclose(-sum(rewards[:-1]), ise, rtol=1e-9)


def test_a_random_gymnasium_policy_runs_in_compare_beside_a_bundled_controller(short, tmp_path, monkeypatch):
    import fuzzy_sm.plots

    monkeypatch.setattr(fuzzy_sm.plots, "plot_comparison", lambda *a, **k: None)  # 1 s, tested elsewhere
    env = fuzzy_sm.gym.ScenarioGymEnv(short)
    env.action_space.seed(0)
    random_policy = lambda observation: env.action_space.sample()  # noqa: E731
    agent = fuzzy_sm.gym.policy_controller(random_policy, short, name="random")
    comparison = fuzzy_sm.compare(short, tmp_path, controllers={"random": agent, "hfsmc": None})
    random_run, hfsmc = comparison.results
    assert comparison.table.splitlines()[0] == "| metric | random | hfsmc |"
    assert random_run.status == "ok" and random_run.engine["path"] == "interpreted"
    assert not np.array_equal(random_run.log.u, hfsmc.log.u)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", fuzzy_sm.gym.IDS)
def test_every_bundled_scenario_passes_gymnasiums_checker(env_id):
    _checked(gymnasium.make(env_id))
