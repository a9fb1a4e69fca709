"""The hierarchical SMC core (docs/controllers/hierarchical_smc.md §5-§9; its tests, §13)."""

import math

import mujoco
import numpy as np
import pytest

from fuzzy_sm.control import HierarchicalFuzzySMC, HierarchicalSMC, zero_dynamics_polynomial
from fuzzy_sm.control.hierarchical import (
    InitialParameters,
    LearningRates,
    ProjectionBounds,
)
from fuzzy_sm.fuzzy import FuzzyBasis, Gaussian, Sigmoid
from fuzzy_sm.plants import load
from fuzzy_sm.sim.references import ReferenceSample

SIGMA = 1 / math.sqrt(2)
SETS_001 = [Sigmoid(-2, -5), Gaussian(-1.5, SIGMA), Gaussian(-0.5, SIGMA), Gaussian(0.5, SIGMA),
            Gaussian(1.5, SIGMA), Sigmoid(2, 5)]
DT = 1e-3


@pytest.fixture(scope="module")
def cartpole():
    model, plant, _ = load("cartpole")
    return model, plant


def hfsmc(plant, a1=-1.1, c=(4, 1), k=10.0):
    controller = HierarchicalFuzzySMC(plant, DT, list(c), a1, k, 0.03, FuzzyBasis([SETS_001] * 4), LearningRates(),
                       InitialParameters(), ProjectionBounds())
    controller.reset()
    return controller


def random_reference(rng):
    return ReferenceSample(rng.uniform(-0.2, 0.2, 2), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2))


def compact_law(x, ref, f, b, eta, a1, c, k, eps):
    """Compact form (18), linear: u = -[a1 (c1 e1' + f1 - r1'') + (c2 e2' + f2 - r2'') + k S + eta sat(S/eps)] / D."""
    e = x[[0, 2]] - ref.value
    e_dot = x[[1, 3]] - ref.rate
    s = e_dot + np.array(c) * e
    S = a1 * s[0] + s[1]
    q = np.array(c) * e_dot + f - ref.acceleration
    return -(a1 * q[0] + q[1] + k * S + eta * np.clip(S / eps, -1, 1)) / (a1 * b[0] + b[1])


def test_layered_law_equals_compact_form_when_the_guard_is_inactive(cartpole):
    _, plant = cartpole
    rng = np.random.default_rng(0)
    controller = hfsmc(plant)
    checked = 0
    for _ in range(200):
        controller.reset()
        # random learned parameters, b rows positive as the projection guarantees
        theta = controller.approximators.theta
        theta[0:2] = rng.normal(0, 3, theta[0:2].shape)
        theta[2:4] = rng.uniform(0.5, 6, theta[2:4].shape)
        theta[4:6] = rng.uniform(0, 2, theta[4:6].shape)
        controller.w_hat = np.array(rng.uniform(0, 2))
        x, ref = rng.uniform(-1, 1, 4), random_reference(rng)
        xi = controller.basis(x)
        f, b, rho = (theta[0:2] @ xi), (theta[2:4] @ xi), (theta[4:6] @ xi)
        eta = controller.w_hat + 1.1 * rho[0] + rho[1]
        if -1.1 * b[0] + b[1] > -0.2:
            continue  # guard active: the forms differ by design
        u = controller.compute(0.0, x, ref)[0]
        assert u == pytest.approx(compact_law(x, ref, f, b, eta, -1.1, (4, 1), 10.0, 0.03), rel=1e-11, abs=1e-11)
        checked += 1
    assert checked > 50


def test_model_based_law_drives_the_top_surface_as_designed(cartpole):
    # With exact f, b and d = 0 the linear law gives dS/dt = -k S - eta sat(S/eps) (hierarchical_smc.md eq. (19)).
    model, plant = cartpole
    controller = HierarchicalSMC(plant, DT, [4, 1], -1.1, 10.0, 0.03, d_min=0.0, switching_gain=0.7)
    controller.reset()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    zero = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    for _ in range(100):
        x = np.r_[rng.uniform(-0.6, 0.6), rng.uniform(-1, 1, 3)]
        u = controller.compute(0.0, x, zero)
        S = controller.signals[controller.signal_names.index("S")]
        data.qpos[:], data.qvel[:] = plant.joint_state(x)
        data.ctrl[:] = u
        mujoco.mj_forward(model, data)
        x_dot = np.array([x[1], data.qacc[1], x[3], data.qacc[0]])
        S_dot = -1.1 * (4 * x_dot[0] + x_dot[1]) + (1 * x_dot[2] + x_dot[3])
        assert S_dot == pytest.approx(-10 * S - 0.7 * np.clip(S / 0.03, -1, 1), rel=1e-9, abs=1e-9)


def test_top_surface_derivative_by_finite_differences_in_mujoco(cartpole):
    model, plant = cartpole
    controller = HierarchicalSMC(plant, DT, [4, 1], -1.1, 10.0, 0.03, d_min=0.0)
    controller.reset()
    data = mujoco.MjData(model)
    zero = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    h = 1e-6
    model.opt.timestep = h
    x = np.array([0.3, -0.2, 0.1, 0.4])
    u = controller.compute(0.0, x, zero)
    S0 = controller.signals[controller.signal_names.index("S")]
    data.qpos[:], data.qvel[:] = plant.joint_state(x)
    data.ctrl[:] = u
    mujoco.mj_step(model, data)
    x1 = plant.observe(data.qpos, data.qvel)
    S1 = -1.1 * (4 * x1[0] + x1[1]) + (x1[2] + x1[3])
    assert (S1 - S0) / h == pytest.approx(-10 * S0, rel=1e-4)


def test_guard_keeps_the_estimated_gain_beyond_d_min(cartpole):
    _, plant = cartpole
    controller = hfsmc(plant)
    controller.approximators.theta[2] = 1.0  # b_hat1 = 1
    controller.approximators.theta[3] = 1.1  # b_hat2 = 1.1: D_hat = -1.1 + 1.1 = 0
    x = np.array([0.1, 0.0, 0.0, 0.0])
    zero = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    u = controller.compute(0.0, x, zero)[0]
    names = controller.signal_names
    assert controller.signals[names.index("D_hat")] == pytest.approx(0.0, abs=1e-12)
    f = np.zeros(2)
    b = np.array([1.0, 1.1])
    u_eq = -(np.array([4, 1]) * x[[1, 3]] + f) / b
    S = -1.1 * (4 * 0.1)
    cross = 0.0 * u_eq.sum() - (np.array([-1.1, 1]) * b * u_eq).sum()
    expected = u_eq.sum() - (cross + 10 * S + 0.0) / -0.2
    assert np.isfinite(u) and u == pytest.approx(expected, rel=1e-12)


def test_adaptive_laws_move_parameters_with_the_printed_signs(cartpole):
    _, plant = cartpole
    controller = hfsmc(plant)
    x = np.array([-0.3, 0.2, 0.1, -0.1])
    zero = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    xi = controller.basis(x)
    before = controller.approximators.theta.copy()
    u = controller.compute(0.0, x, zero)[0]
    S = controller.signals[controller.signal_names.index("S")]
    A = np.array([-1.1, 1.0])
    rates = np.r_[0.5 * S * A, 0.5 * S * A * u, 0.5 * abs(S) * np.abs(A)]
    step = controller.approximators.theta - before
    expected = DT * rates[:, None] * xi
    zero_start = [0, 1, 4, 5]  # f and rho rows start at 0, so their step is exact; b rows start at 5
    np.testing.assert_allclose(step[zero_start], expected[zero_start], rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(step[2:4], expected[2:4], rtol=0, atol=1e-15)
    assert np.sign(step[2:4].sum(axis=1)).tolist() == np.sign(rates[2:4]).tolist()
    assert controller.w_hat == pytest.approx(DT * 0.2 * abs(S), rel=1e-15)


def test_controller_is_batch_first(cartpole):
    _, plant = cartpole
    rng = np.random.default_rng(3)
    xs = rng.uniform(-0.5, 0.5, (4, 4))
    zero = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    batch = hfsmc(plant)
    batch.reset((4,))
    singles = [hfsmc(plant) for _ in range(4)]
    for step in range(3):
        u = batch.compute(step * DT, xs, zero)
        for i, single in enumerate(singles):
            np.testing.assert_allclose(u[i], single.compute(step * DT, xs[i], zero), rtol=1e-13)
            np.testing.assert_allclose(batch.signals[i], single.signals, rtol=1e-13, atol=1e-300)
        xs = xs + 0.01


@pytest.mark.parametrize("c", [(4, 1), (2, 1)])
def test_zero_dynamics_are_stable_only_for_negative_a1(c):
    hurwitz = lambda a1: np.all(np.roots(zero_dynamics_polynomial(a1, *c, 0.5, 9.8)).real < 0)  # noqa: E731
    assert hurwitz(-1.1)
    assert not hurwitz(+1.1)
    for a1 in (0.1, 0.5, 2.0, 5.0):
        assert not hurwitz(a1)  # the coefficient of s is -g < 0 for every a1 > 0


def test_zero_dynamics_roots_are_the_documented_ones():  # hierarchical_smc.md §6
    roots = np.sort_complex(np.roots(zero_dynamics_polynomial(-1.1, 4, 1, 0.5, 9.8)))
    np.testing.assert_allclose(roots, np.sort_complex([-4.99, -1.81 + 1.12j, -1.81 - 1.12j]), atol=0.01)
