"""Disturbances as body wrenches: exactness, windows, pushes and impulses."""

import mujoco
import numpy as np
import pytest

from fuzzy_sm.plants import load
from fuzzy_sm.plants.wrenches import WrenchMap
from fuzzy_sm.sim.disturbances import (
    AccelerationDisturbance,
    BodyWrench,
    DisturbanceSet,
    Window,
    impulse,
)
from fuzzy_sm.sim.expressions import Expression
from fuzzy_sm.sim.signals import ExpressionSignal

# A spatial chain whose wrench map depends on the configuration: a hinge about z,
# a slide along the rotating link, then a hinge about the link's own axis.
SPATIAL_CHAIN = """
<mujoco>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="base">
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.02 0.03"/>
      <body name="carriage" pos="0.2 0 0">
        <joint name="extend" type="slide" axis="1 0 0"/>
        <inertial pos="0 0.05 0" mass="0.5" diaginertia="0.004 0.005 0.006"/>
        <body name="tip" pos="0.1 0 0">
          <joint name="roll" type="hinge" axis="1 0 0"/>
          <inertial pos="0 0 0.1" mass="0.3" diaginertia="0.002 0.003 0.001"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def generalized_force_of(model, data, wrenches):
    total = np.zeros(model.nv)
    for body in range(1, model.nbody):
        mujoco.mj_applyFT(model, data, wrenches[body, :3], wrenches[body, 3:], data.xipos[body], body, total)
    return total


def test_wrench_map_is_exact_on_a_configuration_dependent_chain():
    model = mujoco.MjModel.from_xml_string(SPATIAL_CHAIN)
    data = mujoco.MjData(model)
    wrench_map = WrenchMap(model)
    assert not wrench_map.constant
    rng = np.random.default_rng(0)
    for _ in range(200):
        data.qpos[:] = rng.uniform(-2, 2, model.nq)
        data.qvel[:] = rng.uniform(-3, 3, model.nv)
        data.xfrc_applied[:] = 0
        mujoco.mj_forward(model, data)
        qacc = data.qacc.copy()
        tau = rng.uniform(-10, 10, model.nv)
        wrenches = wrench_map.wrenches(tau, data)
        np.testing.assert_allclose(generalized_force_of(model, data, wrenches), tau, rtol=0, atol=1e-10)
        data.xfrc_applied[:] = wrenches
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        np.testing.assert_allclose(data.qacc - qacc, np.linalg.solve(full, tau), rtol=0, atol=1e-10)


def test_cartpole_wrench_map_is_constant():
    model, _, _ = load("cartpole")
    assert WrenchMap(model).constant


def cartpole_set(disturbances, timestep=1e-3):
    model, plant, _ = load("cartpole")
    return model, plant, mujoco.MjData(model), DisturbanceSet(model, plant, disturbances, timestep)


def test_acceleration_disturbance_shifts_qacc_by_d_and_clears_outside_its_window():
    names = ("x1", "x2", "x3", "x4")
    d = AccelerationDisturbance({0: ExpressionSignal(Expression("0.75*x1**2*sin(t)", ("t",) + names)),
                                 1: ExpressionSignal(Expression("x3*x4", ("t",) + names))}, Window(0.5, 1.0))
    model, plant, data, dset = cartpole_set([d])
    rng = np.random.default_rng(1)
    for step in (499, 500, 999, 1000):
        data.qpos[:], data.qvel[:] = rng.uniform(-1, 1, 2), rng.uniform(-2, 2, 2)
        data.xfrc_applied[:] = 123.0  # stale values must be overwritten
        x = plant.observe(data.qpos, data.qvel)
        t = step * 1e-3
        values = dset.apply(step, t, x, data.qpos, data)
        mujoco.mj_forward(model, data)
        with_d = data.qacc.copy()
        data.xfrc_applied[:] = 0
        mujoco.mj_forward(model, data)
        if 500 <= step < 1000:
            expected = np.array([0.75 * x[0] ** 2 * np.sin(t), x[2] * x[3]])
            np.testing.assert_allclose(values, expected, rtol=1e-15)
            np.testing.assert_allclose(with_d - data.qacc, plant.disturbance_to_qacc(expected), atol=1e-10)
        else:
            assert not values.any()
            np.testing.assert_array_equal(with_d, data.qacc)


def test_body_force_at_a_point_adds_its_moment():
    model, plant, data, _ = cartpole_set([])
    pole = model.body("pole").id
    push = BodyWrench(pole, np.array([2.0, 0, 0]), np.zeros(3), point=np.array([0, 0, 1.0]))
    _, _, _, dset = cartpole_set([push])
    data.qpos[:] = [0.0, 0.4]
    mujoco.mj_forward(model, data)
    dset.apply(0, 0.0, plant.observe(data.qpos, data.qvel), data.qpos, data)
    tip = data.xpos[pole] + data.xmat[pole].reshape(3, 3) @ [0, 0, 1.0]
    expected_torque = np.cross(tip - data.xipos[pole], [2.0, 0, 0])
    np.testing.assert_allclose(data.xfrc_applied[pole], np.r_[2.0, 0, 0, expected_torque], atol=1e-14)
    # and it is what a force at the tip does: compare generalized forces with mj_applyFT at the tip
    direct = np.zeros(model.nv)
    mujoco.mj_applyFT(model, data, np.array([2.0, 0, 0]), np.zeros(3), tip, pole, direct)
    np.testing.assert_allclose(generalized_force_of(model, data, data.xfrc_applied), direct, atol=1e-12)


def test_impulse_integrates_to_the_requested_impulse():
    model, plant, data, _ = cartpole_set([])
    cart = model.body("cart").id
    kick = impulse(cart, np.array([0.3, 0, 0]), np.zeros(3), time=0.2, duration=0.0104, timestep=1e-3)
    _, _, _, dset = cartpole_set([kick])
    total = np.zeros(6)
    for step in range(1000):
        dset.apply(step, step * 1e-3, np.zeros(4), data.qpos, data)
        total += data.xfrc_applied[cart] * 1e-3
    np.testing.assert_allclose(total, [0.3, 0, 0, 0, 0, 0], rtol=1e-12)
    assert kick.window.first == 200 and kick.window.stop == 210


def test_impulse_changes_momentum_in_mujoco():
    # Without gravity nothing else acts along x: an impulse J on the cart changes the
    # horizontal momentum of cart and pole together by exactly J.
    model, plant, _, _ = cartpole_set([])
    model.opt.gravity[:] = 0
    data = mujoco.MjData(model)
    kick = impulse(model.body("cart").id, np.array([0.5, 0, 0]), np.zeros(3), time=0.0, duration=0.005, timestep=1e-3)
    dset = DisturbanceSet(model, plant, [kick], 1e-3)
    for step in range(50):
        dset.apply(step, step * 1e-3, plant.observe(data.qpos, data.qvel), data.qpos, data)
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    jac = np.zeros((3, model.nv))
    momentum = 0.0
    for body in (model.body("cart").id, model.body("pole").id):
        mujoco.mj_jacBodyCom(model, data, jac, None, body)
        momentum += model.body_mass[body] * (jac @ data.qvel)[0]
    assert momentum == pytest.approx(0.5, rel=1e-9)


def test_a_configuration_dependent_wrench_map_in_a_batch_equals_each_simulation_alone():
    # The spatial chain's map is rebuilt from each simulation's own kinematics (the batch's
    # bound fields and Jacobians), bit for bit what one MjData gives
    from types import SimpleNamespace

    from fuzzy_sm.engine.backends import BatchBackend
    from fuzzy_sm.sim.disturbances import JointTorque

    model = mujoco.MjModel.from_xml_string(SPATIAL_CHAIN)
    names = ("a", "b", "c")
    plant = SimpleNamespace(disturbance_names=(), state_names=names)
    texts = ("1.5", "-0.7*a", "0.3")
    signals = {dof: ExpressionSignal(Expression(text, ("t",) + names)) for dof, text in enumerate(texts)}
    torque = JointTorque(signals, {0: "yaw", 1: "extend", 2: "roll"})
    batch_set = DisturbanceSet(model, plant, [torque], 1e-3)
    assert not batch_set.map.constant
    backend = BatchBackend([model] * 3)
    rng = np.random.default_rng(2)
    qpos, qvel = rng.uniform(-2, 2, (3, model.nq)), rng.uniform(-1, 1, (3, model.nv))
    backend.reset(qpos, qvel)
    batch_set.reset((3,))
    values = batch_set.apply(0, 0.0, qpos, backend.qpos, backend.kinematics, backend.xfrc)
    for i in range(3):
        alone_set = DisturbanceSet(model, plant, [JointTorque(signals, torque.names)], 1e-3)
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:] = qpos[i], qvel[i]
        alone = alone_set.apply(0, 0.0, qpos[i], data.qpos, data)
        assert np.array_equal(backend.xfrc[i], data.xfrc_applied) and np.array_equal(values[i], alone)
        assert np.abs(data.xfrc_applied).max() > 0
