"""fuzzy_sm.envs: every scenario as a dm_env environment (docs/envs.md).

dm_env's own conformance tests run on three bundled scenarios (short durations);
the policy-equivalence tests step an environment with the scenario's controller as
its policy and compare the trajectory with the run of the same scenario, bit for bit.
"""

import math
import re
import runpy
import sys
from pathlib import Path

import dm_env
import mujoco
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import specs, test_utils

import fuzzy_sm
import fuzzy_sm.envs as envs
from fuzzy_sm.scenario import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
#: Short copies of bundled scenarios: a cart-pole with state-dependent disturbances, an arm
#: with time-varying masses, a random load and friction, and a double pendulum.
SHORT = {"cartpole_hfsmc": 0.02, "arm_afsmc": 0.002, "dip_smc": 0.02}
_loaded: dict = {}


def short(name: str, duration: float | None = None, timestep: float | None = None):
    """The bundled scenario ``name`` shortened, optionally with a finer physics step than its control
    period (several physics steps per environment step); loaded once per module."""
    key = (name, duration or SHORT[name], timestep)
    if key not in _loaded:
        changes = {"simulation.duration": key[1]}
        if timestep is not None:
            changes["simulation.timestep"] = timestep
        _loaded[key] = fuzzy_sm.load(name).replace(changes)
    return _loaded[key]


class _Conformance(test_utils.EnvironmentTestMixin):
    scenario: str

    def make_object_under_test(self):
        return envs.load(short(self.scenario))

    def make_action_sequence(self):
        """Small random commands, for longer than an episode (so that its end and the restart are checked)."""
        spec, rng = self.environment.action_spec(), np.random.default_rng(0)
        for _ in range(2 * self.environment.task.n_control + 3):
            yield rng.uniform(-1, 1, spec.shape)


class CartpoleConformanceTest(_Conformance, absltest.TestCase):
    scenario = "cartpole_hfsmc"


class ArmConformanceTest(_Conformance, absltest.TestCase):
    scenario = "arm_afsmc"


class DoublePendulumConformanceTest(_Conformance, absltest.TestCase):
    scenario = "dip_smc"


def episode(env, policy):
    """One episode from reset: the time steps and the actions taken."""
    steps, actions = [env.reset()], []
    while not steps[-1].last():
        actions.append(policy(steps[-1]))
        steps.append(env.step(actions[-1]))
    return steps, np.array(actions)


def stacked(steps, key: str) -> np.ndarray:
    return np.array([s.observation[key] for s in steps])


#: How close the environment must stay to a run that the engine executed as compiled code, whose
#: transcendental functions may round the last bit unlike numpy's (docs/envs.md §6); a run on the
#: engine's Python path computes what the environment computes, in the same order: bit for bit.
COMPILED_TOLERANCE = 1e-9


def assert_follows_the_run(scenario, seed=None):
    """The environment driven by the scenario's controller retraces ``fuzzy_sm.simulate``'s run."""
    run = fuzzy_sm.simulate(scenario, seed=seed)
    env = envs.load(scenario, seed=seed)
    steps, actions = episode(env, env.controller.as_policy())
    exact = getattr(run.setup.loop.engine, "compiled_reason", "the Python path") is not None

    def same(actual, expected):
        if exact:
            np.testing.assert_array_equal(actual, expected)
        else:
            np.testing.assert_allclose(actual, expected, rtol=COMPILED_TOLERANCE, atol=COMPILED_TOLERANCE)

    n = len(run)
    # The run logs the instants it computed a control at; the episode has one observation more, the last state.
    assert len(steps) == n + 1 and len(actions) == n
    same(stacked(steps, "state")[:n], run.x)
    gear = getattr(env.task.plant, "actuator_gear", None)  # the action is the command a run writes into ctrl
    same(actions, run.u if gear is None else run.u / gear)
    same(stacked(steps, "qpos")[:n], run.qpos)
    np.testing.assert_array_equal(stacked(steps, "time")[:n], run.t)
    np.testing.assert_array_equal(stacked(steps, "reference")[:n], run.reference)
    assert env.task.status == run.status and env.task.message == run.message
    assert steps[-1].discount == (1.0 if run.status == "ok" else 0.0)
    # The rewards of the steps between logged samples sum to minus the run's ISE (trapezoidal, summed
    # over the outputs); only the order of the additions differs.
    ise = sum(run.metrics["outputs"][o]["ise"] for o in env.task.plant.output_names)
    assert math.isclose(-sum(s.reward for s in steps[1:n]), ise, rel_tol=1e-12 if exact else COMPILED_TOLERANCE)
    return run, env, steps


def test_cartpole_with_state_dependent_disturbances_follows_its_run_bit_for_bit():
    # d1 = 1.5 x2^2, d2 = x1^2 x2 as body wrenches, recomputed from the state before every one of the
    # four physics steps of a control period
    run, env, _ = assert_follows_the_run(short("cartpole_hfsmc", 1.0, timestep=0.00025))
    assert run.status == "ok" and len(run) == 1000 and env.task.substeps == 4


def test_arm_with_varying_masses_load_and_friction_follows_its_run_bit_for_bit():
    # RK4 at 0.1 ms; masses redrawn every millisecond, a random torque on joint 2, configuration-dependent friction
    # (halved: two physics steps per control period)
    run, env, _ = assert_follows_the_run(short("arm_afsmc", 0.2, timestep=0.00005))
    assert run.status == "ok" and run.setup.stochastic and env.task.substeps == 2


def test_the_continuum_robot_whose_inputs_are_body_wrenches_follows_its_run_bit_for_bit():
    # The action is the robot's six inputs, held and turned into body wrenches before every physics step
    run, env, _ = assert_follows_the_run(short("continuum_vsc_noiseless", 0.05))
    assert run.status == "ok" and env.action_spec().shape == (6,) and env.physics.model.nu == 0


def test_on_the_numpy_reference_the_environment_follows_the_engines_python_path_bit_for_bit(monkeypatch):
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")  # the controllers' numpy reference; no compiled code anywhere
    run, env, _ = assert_follows_the_run(short("cartpole_hfsmc", 0.5, timestep=0.0005))
    assert env.controller.backend == run.setup.controller.backend == "numpy"


def test_a_seed_given_to_the_environment_is_the_seed_of_the_run():
    scenario = short("arm_afsmc", 0.02)
    assert_follows_the_run(scenario, seed=3)
    seeded, default = (episode(e, e.controller.as_policy())[1] for e in (envs.load(scenario, seed=3),
                                                                          envs.load(scenario)))
    assert not np.array_equal(seeded, default)


def test_an_episode_ends_where_the_run_leaves_its_limits():
    # The printed a1 = +1.1 lets the pole fall: the run stops as diverged at x1 = -pi/2, and so does the episode
    run, env, steps = assert_follows_the_run(short("cartpole_hfsmc_printed", 1.0))
    assert run.status == "diverged" and "left its limits" in run.message
    assert steps[-1].step_type == dm_env.StepType.LAST and steps[-1].discount == 0.0
    assert abs(steps[-1].observation["state"][0]) > math.pi / 2  # the state that broke the limit is observed


def test_the_next_episode_starts_over_every_signal_and_the_controller():
    env = envs.load(short("arm_afsmc", 0.01))
    policy = env.controller.as_policy()
    first, second = episode(env, policy), episode(env, policy)
    np.testing.assert_array_equal(first[1], second[1])
    np.testing.assert_array_equal(stacked(first[0], "state"), stacked(second[0], "state"))
    assert env.step(first[1][0]).first()  # a step after the last one starts the next episode


def test_observations_are_named_and_the_action_is_the_actuator_command():
    env = envs.load(short("cartpole_hfsmc"))
    spec = env.observation_spec()
    assert list(spec) == ["time", "state", "qpos", "qvel", "reference", "reference_rate", "reference_acceleration"]
    assert spec["state"].shape == (4,) and spec["state"].name == "state: x1, x2, x3, x4"
    assert spec["qpos"].name == "qpos: slider, hinge" and spec["time"].shape == ()
    first = env.reset()
    np.testing.assert_array_equal(first.observation["state"], env.setup.loop.initial_state)
    assert first.observation["time"] == 0.0
    action = env.action_spec()  # the model's motor is unlimited: an unbounded array of one command
    assert type(action) is specs.Array and action.shape == (1,)
    env.step(np.array([2.5]))
    assert env.physics.data.ctrl[0] == 2.5 and env.step(np.array([0.0])).observation["time"] == 0.002
    with pytest.raises(ValueError, match=r"expected an action of shape \(1,\)"):
        env.step(np.zeros(2))


def test_a_limited_actuator_is_a_bounded_action():
    env = envs.load(short("cartpole_hfsmc"))
    xml = (fuzzy_sm.bundled.folder("models") / "cartpole.xml").read_text()
    limited = mujoco.MjModel.from_xml_string(xml.replace('ctrllimited="false"', 'ctrllimited="true" ctrlrange="-5 7"'))
    spec = env.task.action_spec(envs.ScenarioPhysics.of_model(limited))
    assert isinstance(spec, specs.BoundedArray)
    assert spec.minimum.tolist() == [-5.0] and spec.maximum.tolist() == [7.0]


def test_a_non_finite_action_ends_the_episode_unstepped():
    env = envs.load(short("cartpole_hfsmc"))
    first = env.reset()
    last = env.step(np.array([np.nan]))
    assert last.last() and last.discount == 0.0 and env.task.status == "diverged"
    assert env.task.message == "the control became non-finite at t = 0.0000 s"
    np.testing.assert_array_equal(last.observation["qpos"], first.observation["qpos"])


def test_the_policy_hands_out_its_own_copy_of_the_control():
    env = envs.load(short("cartpole_hfsmc"))
    policy = env.controller.as_policy()
    time_step = env.reset()
    u = policy(time_step)
    u[:] = 1e9
    assert policy(time_step)[0] != 1e9


def test_an_initial_state_outside_the_limits_is_refused_in_one_line():
    scenario = short("cartpole_hfsmc").replace({"initial_state[0]": 2.0})
    with pytest.raises(ScenarioError, match=r"initial_state: x1 = 2 is outside limits.x1 \[-1.571, 1.571\]"):
        envs.load(scenario)


def test_the_example_of_the_docs_page_runs(capsys):
    page = (ROOT / "docs" / "envs.md").read_text()
    block = re.search(r"```python\n(.*?)```", page, re.S).group(1)
    exec(compile(block, "docs/envs.md", "exec"), {})
    assert capsys.readouterr().out == "ok None\n"


def test_the_example_script_drives_the_environment_with_two_policies(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["env_policy.py", "0.5"])
    runpy.run_path(str(ROOT / "docs" / "examples" / "env_policy.py"), run_name="__main__")
    found = re.findall(r"^(hfsmc.*?): ok after 500 steps, return (\S+), max \|u\| = (\S+) N$",
                       capsys.readouterr().out, re.M)
    largest = {label: float(force) for label, _, force in found}
    assert set(largest) == {"hfsmc", "hfsmc, |u| <= 20 N"}
    assert largest["hfsmc, |u| <= 20 N"] == 20.0 < largest["hfsmc"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["cartpole_hfsmc", "arm_afsmc"])
def test_the_whole_bundled_run_is_retraced_bit_for_bit(name):
    # 30 s of paper 001 and 3 s of paper 002, as bundled (30,000 control periods each)
    run, _, _ = assert_follows_the_run(fuzzy_sm.load(name))
    assert run.status == "ok" and len(run) == 30000


def test_a_parameter_leaving_its_domain_ends_the_episode_as_invalid_where_the_run_stops():
    changes = {"simulation.duration": 0.05, "simulation.timestep": 0.0005,  # two physics steps per period
               "variations": [{"parameter": "pole_mass", "value": "0.1 - 10*t"}]}  # 0 at t = 0.01 s
    scenario = fuzzy_sm.load("cartpole_hsmc").replace(changes)
    run, env = fuzzy_sm.simulate(scenario), envs.load(scenario)
    steps, _ = episode(env, env.controller.as_policy())
    assert run.status == env.task.status == "invalid" and env.task.message == run.message
    assert run.message == "pole_mass became 0.0 at t = 0.0100 s; it must stay positive"
    # The run keeps the samples before t = 0.01 s; the episode took its action at 0.01 s, then stopped unstepped.
    states = stacked(steps, "state")
    np.testing.assert_array_equal(states[: len(run)], run.x)
    assert len(steps) == len(run) + 2 and np.array_equal(states[-1], states[-2]) and steps[-1].discount == 0.0


def test_mujoco_s_warning_ends_the_episode_with_its_text():
    env = envs.load(fuzzy_sm.load("cartpole_hsmc").replace({"simulation.duration": 0.05}))
    env.reset()
    last = env.step(np.array([1e30]))  # MuJoCo refuses a huge control, resets the state and warns
    assert last.last() and last.discount == 0.0 and env.task.status == "diverged"
    assert env.task.message.startswith("MuJoCo became unstable at t = 0.0010 s: Nan, Inf or huge value in CTRL")
