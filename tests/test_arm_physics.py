"""The two-link arm equals paper 002's Appendix A in MuJoCo (docs/models/two_link_arm.md §2-§7)."""

import mujoco
import numpy as np
import pytest
from test_dip_physics import mujoco_trajectory, rk4_trajectory

from fuzzy_sm.plants import TwoLinkArm, load
from fuzzy_sm.plants.validation import cross_check
from fuzzy_sm.plants.wrenches import WrenchMap
from fuzzy_sm.sim.signals import RandomSteps
from fuzzy_sm.sim.variations import ParameterSchedule, ParameterVariation


@pytest.fixture
def arm():
    model, plant, _ = load("two_link_arm")
    return model, plant


def random_masses(model, rng):
    model.body_mass[model.body("link1").id] = rng.uniform(2, 4)
    model.body_mass[model.body("link2").id] = rng.uniform(1, 4)
    return TwoLinkArm.from_model(model)


def test_parameters_come_from_the_model(arm):
    _, plant = arm
    assert (plant.m1, plant.m2, plant.l1, plant.l2, plant.gravity) == (3.0, 2.5, 1.0, 0.7, 9.8)
    np.testing.assert_array_equal(plant.viscous, [5, 3])
    np.testing.assert_array_equal(plant.coulomb, [1.8, 1.2])


def test_mass_matrix_bias_and_qacc_with_random_masses(arm):
    # docs/models/two_link_arm.md §7: mj_fullM = M, qfrc_bias = C x' + G, qacc with motors, friction and couples
    model, _ = arm
    rng = np.random.default_rng(0)
    data = mujoco.MjData(model)
    full = np.zeros((2, 2))
    wrench_map = WrenchMap(model)
    worst = dict(mass=0.0, bias=0.0, qacc=0.0)
    for _ in range(2000):
        plant = random_masses(model, rng)
        qpos, qvel, tau = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-10, 10, 2), rng.uniform(-50, 50, 2)
        load_torque = np.array([0.0, -rng.uniform(0, 7)])  # Q = -T_d
        data.qpos[:], data.qvel[:], data.ctrl[:] = qpos, qvel, tau
        data.qfrc_applied[:] = plant.passive_force(qpos, qvel)
        data.xfrc_applied[:] = wrench_map.wrenches(load_torque)
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        appendix_M = plant.mass_matrix(qpos, inertia=False)
        worst["mass"] = max(worst["mass"], np.abs(full - appendix_M).max())
        coriolis = plant.coriolis_matrix(qpos, qvel) @ qvel  # compare C x', never C itself (docs/models/two_link_arm.md §2)
        worst["bias"] = max(worst["bias"], np.abs(data.qfrc_bias - coriolis - plant.gravity_force(qpos)).max())
        printed = np.linalg.solve(appendix_M, tau - coriolis - plant.gravity_force(qpos)
                                  - plant.friction_force(qpos, qvel) + load_torque)
        worst["qacc"] = max(worst["qacc"], (np.abs(data.qacc - printed) / np.maximum(1, np.abs(printed))).max())
    assert worst["mass"] < 1e-10  # the links' inertia 1e-12 adds 2e-12 to M11
    assert worst["bias"] < 1e-10
    assert worst["qacc"] < 1e-9  # relative


def test_validate_checks_pass(arm):
    model, plant = arm
    for check in cross_check(model, plant, samples=1000, seed=5):
        assert check.passed, check


def test_load_torque_couples_match_the_layout_and_mj_applyft(arm):
    # docs/models/two_link_arm.md §5: Q = [0, -T_d2] as a couple -T_d2 a on link2 and +T_d2 a on link1, a = (0, -1, 0)
    model, _ = arm
    data = mujoco.MjData(model)
    data.qpos[:] = [0.4, -0.9]
    mujoco.mj_forward(model, data)
    wrenches = WrenchMap(model).wrenches(np.array([0.0, -3.5]))
    link1, link2 = model.body("link1").id, model.body("link2").id
    np.testing.assert_allclose(wrenches[link2], [0, 0, 0, 0, 3.5, 0], atol=1e-15)   # -T_d2 * a
    np.testing.assert_allclose(wrenches[link1], [0, 0, 0, 0, -3.5, 0], atol=1e-15)  # +T_d2 * a
    applied = np.zeros(2)
    for body in (link1, link2):
        mujoco.mj_applyFT(model, data, wrenches[body, :3], wrenches[body, 3:], data.xipos[body], body, applied)
    np.testing.assert_allclose(applied, [0.0, -3.5], atol=1e-12)


def test_friction_opposes_motion(arm):
    _, plant = arm
    force = plant.passive_force(np.zeros(2), np.array([2.0, -1.0]))
    np.testing.assert_allclose(force, [-(5 * 2 + 1.8), -(3 * -1 - 1.2)])


def test_two_seconds_open_loop_mujoco_equals_analytic_rk4(arm):
    # docs/models/two_link_arm.md §7 (2 s, driven): MuJoCo RK4 vs the analytic RK4 from 15 degrees, without friction
    model, _ = arm
    for name in ("viscous_friction", "coulomb_friction"):
        model.numeric(name).data[:] = 0.0
    plant = TwoLinkArm.from_model(model)
    assert plant.passive_force(np.zeros(2), np.ones(2)) is None
    x0, u = (np.pi / 12, np.pi / 12, 0, 0), (lambda t: np.array([40 * np.sin(2 * t), 5 * np.cos(3 * t)]))
    analytic = rk4_trajectory(plant, x0, u, 1e-4, 20_000)
    simulated = mujoco_trajectory(model, plant, x0, u, 1e-4, 20_000)
    assert np.ptp(analytic[:, 0]) > 1.0  # it swung
    np.testing.assert_allclose(simulated, analytic, rtol=0, atol=1e-6)


def test_friction_held_over_a_step_like_the_closed_loop_applies_it(arm):
    # The loop writes the friction into qfrc_applied from the state at the start of each step,
    # and MuJoCo's RK4 holds it over the stages: an analytic RK4 that holds it too agrees exactly.
    model, plant = arm
    model.opt.timestep = 1e-4
    data = mujoco.MjData(model)
    x = np.array([np.pi / 12, np.pi / 12, 0.5, -0.3])
    data.qpos[:], data.qvel[:] = x[:2], x[2:]
    for k in range(5000):
        u = np.array([30 * np.sin(2 * k * 1e-4), 0.0])
        held = plant.passive_force(x[:2], x[2:])  # friction from the state at the start of the step
        stage = lambda y: plant.observe(y[2:], np.linalg.solve(  # noqa: E731
            plant.mass_matrix(y[:2]), plant.actuator_force(u) - plant.bias_force(y[:2], y[2:]) + held))
        k1 = stage(x)
        k2 = stage(x + 0.5e-4 * k1)
        k3 = stage(x + 0.5e-4 * k2)
        k4 = stage(x + 1e-4 * k3)
        x = x + 1e-4 / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        data.ctrl[:] = u
        data.qfrc_applied[:] = plant.passive_force(data.qpos, data.qvel)
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(np.r_[data.qpos, data.qvel], x, rtol=0, atol=1e-8)


def test_time_varying_masses_keep_the_analytic_model_equal_to_mujoco(arm):
    model, plant = arm
    data = mujoco.MjData(model)
    variations = [ParameterVariation("link1_mass", RandomSteps(np.random.SeedSequence(1), 2, 4, 1e-3)),
                  ParameterVariation("link2_mass", RandomSteps(np.random.SeedSequence(2), 1, 4, 1e-3))]
    schedule = ParameterSchedule(model, plant, variations, 1e-4)
    schedule.reset()
    rng = np.random.default_rng(3)
    masses = set()
    for step in range(0, 200, 7):
        x = rng.uniform(-1, 1, 4)
        schedule.apply(step, step * 1e-4, x)
        masses.add(float(model.body_mass[1]))
        assert (plant.m1, plant.m2) == (model.body_mass[1], model.body_mass[2])
        data.qpos[:], data.qvel[:], data.ctrl[:] = x[:2], x[2:], rng.uniform(-20, 20, 2)
        data.qfrc_applied[:] = plant.passive_force(x[:2], x[2:])
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(data.qacc, plant.qacc(x[:2], x[2:], data.ctrl), rtol=1e-10, atol=1e-10)
    assert len(masses) > 10 and all(2 <= m < 4 for m in masses)
    schedule.reset()  # back to the masses the run started from
    assert (model.body_mass[1], model.body_mass[2]) == (3.0, 2.5) and (plant.m1, plant.m2) == (3.0, 2.5)
