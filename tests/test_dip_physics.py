"""The double inverted pendulum on a cart equals its analytic models (docs/models/double_pendulum.md §2-§7)."""

import mujoco
import numpy as np
import pytest

from fuzzy_sm.plants import DoublePendulumCart, apply_parameters, load
from fuzzy_sm.plants.validation import cross_check
from fuzzy_sm.plants.wrenches import WrenchMap

# (m_c, m1, m2, l1, l2, g): the nominal set and others, applied to the compiled model.
PARAMETER_SETS = [(1.0, 1.0, 1.0, 1.0, 1.0, 9.8), (2.0, 0.5, 1.5, 0.8, 1.2, 9.81), (0.7, 2.5, 0.4, 1.6, 0.5, 9.8)]
NAMES = ("cart_mass", "pole1_mass", "pole2_mass", "pole1_length", "pole2_length", "gravity")


def dip(params):
    model, _, _ = load("double_pendulum_cart")
    apply_parameters(model, DoublePendulumCart, dict(zip(NAMES, params)))
    return model, DoublePendulumCart.from_model(model)


@pytest.mark.parametrize("params", PARAMETER_SETS)
def test_printed_tension_form_equals_the_lagrangian(params):
    _, plant = dip(params)
    point_masses = DoublePendulumCart(*(getattr(plant, a) for a in ("cart_mass", "m1", "m2", "l1", "l2", "gravity")))
    rng = np.random.default_rng(0)
    n = 10_000
    x = np.column_stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(-2 * np.pi, 2 * np.pi, n),
                         rng.uniform(-np.pi, np.pi, n), rng.uniform(-2 * np.pi, 2 * np.pi, n),
                         rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)])
    u = rng.uniform(-50, 50, (n, 1))
    f, b = point_masses.control_affine(x)  # batch-first: all states at once
    M = point_masses.absolute_mass_matrix(x[:, 0], x[:, 2])
    r = point_masses.absolute_forces(x[:, 0], x[:, 2], x[:, 1], x[:, 3])
    lagrangian = np.linalg.solve(M, (r + np.column_stack([0 * u[:, 0], 0 * u[:, 0], u[:, 0]]))[..., None])[..., 0]
    np.testing.assert_allclose(f + b * u, lagrangian, rtol=0, atol=1e-9)


@pytest.mark.parametrize("params", PARAMETER_SETS)
def test_mujoco_equals_the_analytic_models(params):
    model, plant = dip(params)
    checks = {c.key: c for c in cross_check(model, plant, samples=2000, seed=3)}
    assert checks["paper"].worst <= 1e-5  # the printed point masses vs tip inertia 1e-9 (docs/models/double_pendulum.md §4)
    for key in ("lagrange", "mass", "bias", "disturbance", "applyft"):
        assert checks[key].worst <= 1e-10, checks[key]


def test_linearisation_and_open_loop_eigenvalues():
    _, plant = dip(PARAMETER_SETS[0])
    A, B = plant.linearize()
    expected = np.zeros((6, 6))
    expected[0, 1] = expected[2, 3] = expected[4, 5] = 1
    expected[1, [0, 2]] = 39.2, -9.8
    expected[3, [0, 2]] = -19.6, 19.6
    expected[5, 0] = -19.6
    np.testing.assert_allclose(A, expected, atol=1e-6)
    np.testing.assert_allclose(B[:, 0], [0, -1, 0, 0, 0, 1], atol=1e-6)
    eigenvalues = np.sort(np.linalg.eigvals(A).real)
    np.testing.assert_allclose(eigenvalues, [-6.8099, -3.5250, 0, 0, 3.5250, 6.8099], atol=1e-4)


def test_state_mapping_uses_the_relative_second_hinge():
    model, plant = dip(PARAMETER_SETS[0])
    data = mujoco.MjData(model)
    x = np.array([0.3, 0.1, -0.2, 0.4, 0.5, -0.6])
    data.qpos[:], data.qvel[:] = plant.joint_state(x)
    np.testing.assert_allclose(data.qpos, [0.5, 0.3, -0.5])
    np.testing.assert_allclose(plant.observe(data.qpos, data.qvel), x)
    mujoco.mj_forward(model, data)
    tip = data.xipos[model.body("pole2").id]
    np.testing.assert_allclose(tip[[0, 2]], [0.5 + np.sin(0.3) + np.sin(-0.2), np.cos(0.3) + np.cos(-0.2)], atol=1e-12)


def test_disturbance_wrenches_follow_the_documented_layout():
    model, plant = dip(PARAMETER_SETS[0])
    tau = np.array([0.7, -1.3, 0.4])
    wrenches = WrenchMap(model).wrenches(tau)
    cart, pole1, pole2 = (model.body(n).id for n in ("cart", "pole1", "pole2"))
    # docs/models/double_pendulum.md §5: cart [tau_c, 0...], pole2 a y-torque tau_2, pole1 a y-torque tau_1 - tau_2
    np.testing.assert_allclose(wrenches[cart], [0.7, 0, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(wrenches[pole2], [0, 0, 0, 0, 0.4, 0], atol=1e-15)
    np.testing.assert_allclose(wrenches[pole1], [0, 0, 0, 0, -1.7, 0], atol=1e-15)


def rk4_trajectory(plant, x0, u_of_t, dt, steps):
    """The analytic RK4 of the Lagrangian form, with u held over each step like MuJoCo's ctrl."""
    x, trajectory = np.array(x0, dtype=float), []
    for k in range(steps):
        trajectory.append(x.copy())
        u = np.atleast_1d(u_of_t(k * dt))
        k1 = plant.state_derivative(x, u)
        k2 = plant.state_derivative(x + dt / 2 * k1, u)
        k3 = plant.state_derivative(x + dt / 2 * k2, u)
        k4 = plant.state_derivative(x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(trajectory)


def mujoco_trajectory(model, plant, x0, u_of_t, dt, steps):
    model.opt.timestep, model.opt.integrator = dt, mujoco.mjtIntegrator.mjINT_RK4
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = plant.joint_state(np.asarray(x0, dtype=float))
    trajectory = []
    for k in range(steps):
        trajectory.append(plant.observe(data.qpos, data.qvel))
        data.ctrl[:] = u_of_t(k * dt)
        mujoco.mj_step(model, data)
    return np.array(trajectory)


def test_two_seconds_open_loop_mujoco_equals_analytic_rk4():
    # docs/models/double_pendulum.md §7: a chaotic trajectory; MuJoCo and an RK4 of the model stay together
    model, plant = dip(PARAMETER_SETS[0])
    x0, u = (0.2, 0, -0.1, 0, 0, 0), (lambda t: 5 * np.sin(3 * t))
    analytic = rk4_trajectory(plant, x0, u, 1e-3, 2000)
    simulated = mujoco_trajectory(model, plant, x0, u, 1e-3, 2000)
    assert np.abs(analytic[-1, 0] - x0[0]) > 0.5  # it really went somewhere
    np.testing.assert_allclose(simulated, analytic, rtol=0, atol=1e-5)
