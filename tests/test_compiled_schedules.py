"""Parameter schedules on the compiled path (docs/engine.md, "The compiled path") against the Python path."""

import copy

import mujoco
import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

from fuzzy_sm import compiled
from fuzzy_sm.engine import batch as batch_module
from fuzzy_sm.engine import core
from fuzzy_sm.scenario import LoadedScenario, Scenario, build
from fuzzy_sm.sim.variation_kernels import Write, apply_plan, write_plan

pytestmark = pytest.mark.skipif(not compiled.available(), reason=str(compiled.UNAVAILABLE))

#: m1 driven below zero at physics step 151 (t = 0.0151 s, dt = 1e-4 s): the second step of a 5e-4 s period.
FALLING = {"parameter": "link1_mass", "value": "3.01 - 200*t"}


@pytest.fixture(autouse=True)
def compile_short_runs(monkeypatch):
    """These short runs take the compiled path (a run takes it from ``COMPILE_MIN_STEPS`` steps on)."""
    from fuzzy_sm.engine import compiled as engine_compiled

    monkeypatch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 0)


def loaded(name, duration, **changes):
    raw = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    raw["simulation"]["duration"] = duration
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(raw.get(key), dict):
            raw[key] = {**raw[key], **value}
        else:
            raw[key] = value
    return LoadedScenario(Scenario.model_validate(raw), SCENARIOS / f"{name}.yaml", yaml.safe_dump(raw))


def run_both(scenario, monkeypatch):
    """``(compiled result, its loop, Python-path result, its loop)`` of two builds of one scenario."""
    fast = build(scenario).loop
    first = fast.run()
    assert fast.engine.compiled_reason is None
    with monkeypatch.context() as patch:
        patch.setattr(core, "compiled_form", lambda engine, min_steps=None: (None, "the test asks for Python"))
        slow = build(scenario).loop
        second = slow.run()
    return first, fast, second, slow


def assert_same_run(a, b):
    assert (a.status, a.stopped_at, a.message, a.physics_steps) == (b.status, b.stopped_at, b.message,
                                                                   b.physics_steps)
    for group in ("t", "x", "reference", "u", "disturbance", "signals", "qpos"):
        np.testing.assert_array_equal(getattr(a.log, group), getattr(b.log, group), err_msg=group)


def assert_same_ends(fast, slow):
    """The model, the plant and the schedule are left where the Python path leaves them."""
    np.testing.assert_array_equal(fast.model.body_mass, slow.model.body_mass)
    np.testing.assert_array_equal(fast.schedule.values, slow.schedule.values)
    assert (fast.plant.m1, fast.plant.m2) == (slow.plant.m1, slow.plant.m2)


@pytest.mark.slow  # compiles its own loop (seconds cold): the default suite keeps the schedule on a bench below
def test_a_scheduled_run_is_the_python_path_bit_for_bit(monkeypatch):
    """Random masses every millisecond, a random load: 500 periods of arm_pd's own schedule."""
    first, fast, second, slow = run_both(loaded("arm_pd", 0.05), monkeypatch)
    assert first.status == "ok" and len(first.log.t) == 500
    assert first.log.disturbance.shape == (500, 3)  # the load, then link1_mass and link2_mass
    assert len(np.unique(first.log.disturbance[:, 1])) == 50  # redrawn every 10 steps
    assert_same_run(first, second)
    assert_same_ends(fast, slow)


@pytest.mark.slow  # each compiles a loop of its own (4 s cold): the default suite keeps the bench run below
@pytest.mark.parametrize("control_period, samples", [(1e-4, 151), (5e-4, 31)])
def test_a_parameter_leaving_its_domain_stops_both_paths_alike(control_period, samples, monkeypatch):
    """At the first physics step of a period (its row is not kept) and inside one (it is)."""
    scenario = loaded("arm_smc", 0.05, simulation={"control_period": control_period},
                      variations=[FALLING, {"parameter": "link2_mass",
                                            "value": {"type": "random_steps", "low": 1, "high": 4, "period": 3e-4}}])
    first, fast, second, slow = run_both(scenario, monkeypatch)
    assert first.status == "invalid" and len(first.log.t) == samples, (first.message, len(first.log.t))
    assert first.message.startswith("link1_mass became ") and first.message.endswith(
        " at t = 0.0151 s; it must stay positive")
    assert_same_run(first, second)
    np.testing.assert_array_equal(fast.model.body_mass, slow.model.body_mass)


def test_the_writes_found_for_a_parameter_are_its_setter_s_bit_for_bit():
    """Every parameter of the plants of the bundled models whose setter writes scaled copies of its value."""
    planned = {}
    for scenario in ("arm_pd", "cartpole_lqr", "dip_lqr"):
        setup = build(loaded(scenario, 0.01))
        model, model_name = setup.model, setup.plant.model_name
        for name, spec in type(setup.plant).parameters.items():
            plan = write_plan(model, spec)
            planned[(model_name, name)] = plan
            if plan is None:
                continue
            for value in (0.5, 1.25, 7.0):
                expected, written = copy.deepcopy(model), copy.deepcopy(model)
                spec.set(expected, value)
                apply_plan(written, plan, value)
                for field in ("body_mass", "body_ipos", "body_pos", "geom_pos", "geom_size", "numeric_data"):
                    np.testing.assert_array_equal(getattr(expected, field), getattr(written, field))
                np.testing.assert_array_equal(expected.opt.gravity, written.opt.gravity)
    arm = build(loaded("arm_pd", 0.01)).model
    assert planned[("two_link_arm", "link1_mass")] == (Write("body_mass", arm.body("link1").id, 1.0),)
    assert Write("opt.gravity", 2, -1.0) in planned[("two_link_arm", "gravity")]
    assert all(planned[("two_link_arm", name)] for name in ("link1_length", "link2_length", "viscous_friction1"))


def test_a_setter_that_is_not_a_scaled_copy_has_no_plan():
    from fuzzy_sm.plants.base import Parameter

    model = build(loaded("arm_pd", 0.01)).model
    squared = Parameter("m1 squared", lambda m: float(m.body_mass[1]),
                        lambda m, v: m.body_mass.__setitem__(1, v * v))
    timestep = Parameter("the time step", lambda m: float(m.opt.timestep),
                         lambda m, v: setattr(m.opt, "timestep", v))
    assert write_plan(model, squared) is None and write_plan(model, timestep) is None


@pytest.mark.parametrize("changes", [
    {"variations": [{"parameter": "viscous_friction1", "value": "5 + 40*t"}]},  # the friction kernel's constant
    {"disturbances": [{"type": "acceleration", "d": {"d1": "0.5*x1 - 2*t", "d2": "x1_dot"}}]},  # M(q) of the masses
], ids=["varied friction", "masses under an acceleration disturbance"])
@pytest.mark.slow  # each compiles its own wrapped loop (4-6 s cold)
def test_plant_parts_follow_the_parameters_they_read(changes, monkeypatch):
    """A part whose constants are varied parameters reads them at every call, as the Python path's plant
    re-reads the model: the runs are the same bit for bit (with the constants of the run's start they are not)."""
    first, fast, second, slow = run_both(loaded("arm_pd", 0.05, **changes), monkeypatch)
    assert first.status == "ok" and len(first.log.t) == 500
    assert_same_run(first, second)
    assert_same_ends(fast, slow)


def test_a_part_whose_constant_is_computed_from_a_varied_parameter_keeps_the_python_path():
    """The cart-pole's ``M(q)`` takes the total mass, m_c + m_p: not a varied value as it is."""
    loop = build(loaded("cartpole_lqr", 0.01, variations=[{"parameter": "cart_mass", "value": "1 + t"}],
                        disturbances=[{"type": "acceleration", "d": {"d1": "0.1*x1"}}])).loop
    loop.run()
    assert loop.engine.compiled_reason == ("the parameter schedule is not compiled: the disturbances read the "
                                           "parameters it varies (cart_mass): a constant computed from them")


@pytest.mark.slow  # compiles its own loop (seconds cold): the default suite keeps the schedule on a bench below
def test_threaded_batch_members_with_schedules_are_their_runs_alone_bit_for_bit():
    scenarios = [loaded("arm_afsmc", 0.05, seed=seed) for seed in (0, 1, 2)]
    assert batch_module.compiled_batch_reason([build(s).loop for s in scenarios]) is None
    members = batch_module.run_batch([build(s).loop for s in scenarios], nthread=2)
    assert len({m.log.u[-1, 0] for m in members}) == 3  # the seeds draw other masses
    for scenario, member in zip(scenarios, members):
        alone = build(scenario).loop.run()
        assert (member.status, member.message) == (alone.status, alone.message)
        np.testing.assert_array_equal(member.log.x, alone.log.x)
        np.testing.assert_array_equal(member.log.u, alone.log.u)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["arm_afsmc", "arm_smc", "arm_pd"])
def test_the_bundled_scheduled_scenarios_are_the_python_path_bit_for_bit(name, monkeypatch):
    """The whole 3 s of each scenario with time-varying masses."""
    first, fast, second, slow = run_both(loaded(name, 3.0), monkeypatch)
    assert first.status == "ok" and len(first.log.t) == 30000
    assert_same_run(first, second)
    assert_same_ends(fast, slow)
    if hasattr(fast.controller, "theta"):
        np.testing.assert_array_equal(fast.controller.theta, slow.controller.theta)


def test_mujoco_reads_the_masses_the_kernel_wrote():
    """The kernel writes the model's own memory: mj_forward afterwards sees the new mass."""
    loop = build(loaded("arm_pd", 0.01)).loop
    loop.reset()
    part = loop.schedule.compiled(100)
    current, report = loop.schedule.values.copy(), np.zeros(2)
    assert part.function(0, 0.0, np.zeros(4), current, report, *part.args) == -1
    assert (loop.model.body_mass[1], loop.model.body_mass[2]) == tuple(current)
    data = mujoco.MjData(loop.model)
    mujoco.mj_forward(loop.model, data)
    full = np.zeros((2, 2))
    mujoco.mj_fullM(loop.model, data, full)
    loop.plant.refresh(loop.model)
    np.testing.assert_allclose(full, loop.plant.mass_matrix(data.qpos), rtol=1e-12)


# --- a schedule on a bench: sensors with a late sampling instant and an actuator -----------------------------

BENCH = {"sensors": {"position": {"all": {"noise": 1.0e-4, "resolution": 1.0e-4}}, "velocity": {"source": "difference"},
                     "delay": 1, "jitter": 3.0e-4, "seed": 5},
         "actuators": {"saturation": 60, "rate_limit": 20000, "dead_zone": 0.05}}


def test_a_schedule_with_sensors_jitter_and_an_actuator_is_the_python_path_bit_for_bit(monkeypatch):
    """The parameters are also applied in the physics steps before a late sampling instant (on both paths)."""
    scenario = loaded("arm_pd", 0.05, simulation={"control_period": 5.0e-4}, **BENCH)
    first, fast, second, slow = run_both(scenario, monkeypatch)
    assert first.status == "ok" and len(first.log.t) == 100
    assert_same_run(first, second)
    for group in ("x_seen", "u_applied"):
        np.testing.assert_array_equal(getattr(first.log, group), getattr(second.log, group), err_msg=group)
    assert not np.array_equal(first.log.x_seen, first.log.x)  # it saw the measured state, not the true one
    assert_same_ends(fast, slow)


@pytest.mark.slow  # compiles its own loop (seconds cold): the default suite keeps the schedule on a bench below
def test_a_parameter_leaving_its_domain_under_jitter_stops_both_paths_alike(monkeypatch):
    """A mass driven below zero at physics step 151 (the second step of period 30), where the sampling
    instant is late: the same stop, rows and message on both paths."""
    bench = {**BENCH, "sensors": {**BENCH["sensors"], "jitter": 4.5e-4}}
    variations = [{"parameter": "link1_mass", "value": "3.01 - 200*t"}]
    scenario = loaded("arm_pd", 0.05, simulation={"control_period": 5.0e-4}, variations=variations, **bench)
    first, fast, second, slow = run_both(scenario, monkeypatch)
    assert first.status == "invalid"
    assert_same_run(first, second)
