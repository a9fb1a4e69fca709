"""Pieces of the arm controllers of papers 002 and 004: each test fails if a sign is flipped."""

import math

import numpy as np
import pytest

from fuzzy_sm.control import AFSMC, FBSAVSC, VSC, ArmSMC
from fuzzy_sm.control.arm_smc import AFSMCInitial, AFSMCRates
from fuzzy_sm.fuzzy import Mamdani, Triangular, seven_set_saturation
from fuzzy_sm.plants import load
from fuzzy_sm.sim.references import ReferenceSample

DT = 1e-4


@pytest.fixture(scope="module")
def plant():
    return load("two_link_arm")[1]


def paper002_reference(t=0.0):
    w1, w2 = math.pi / 2, math.pi
    return ReferenceSample(np.array([1.2 * math.sin(w1 * t), 1.6 * math.sin(w2 * t)]),
                           np.array([1.2 * w1 * math.cos(w1 * t), 1.6 * w2 * math.cos(w2 * t)]),
                           np.array([-1.2 * w1**2 * math.sin(w1 * t), -1.6 * w2**2 * math.sin(w2 * t)]))


X0 = np.array([math.pi / 12, math.pi / 12, 0.0, 0.0])


def smc(plant, f_hat="printed"):
    controller = ArmSMC(plant, DT, 40, 3, 5.0, 70, 1.0, f_hat)
    controller.reset()
    return controller


def test_smc_initial_torque_is_the_documented_spike(plant):
    # docs/controllers/arm_smc.md §3: tau(0) = f_hat + 5 (-40 e_dot(0) - 3 e(0)) - 70 = [305.1, 932.4] N m
    tau = smc(plant).compute(0.0, X0, paper002_reference())
    np.testing.assert_allclose(tau, [305.1, 932.4], atol=0.05)


def test_smc_surface_includes_the_error_integral(plant):
    controller = smc(plant)
    reference = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    x = np.array([0.1, -0.2, 0.0, 0.0])
    controller.compute(0.0, x, reference)
    np.testing.assert_allclose(controller.integral, DT * x[:2])  # Euler step of int e after the torque
    controller.compute(DT, x, reference)
    s = controller.signals[:2]
    np.testing.assert_allclose(s, 40 * x[:2] + 3 * DT * x[:2])


def test_smc_hitting_term_pushes_against_the_surface(plant):
    controller = smc(plant, f_hat="zero")
    reference = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    # a velocity error alone: s = e_dot; tau = 5 (-40 e_dot) - 70 sat(s)
    tau = controller.compute(0.0, np.array([0, 0, 0.5, -0.01]), reference)
    np.testing.assert_allclose(tau, [5 * (-40 * 0.5) - 70 * 0.5, 5 * (-40 * -0.01) - 70 * -0.01])


def test_smc_f_hat_readings(plant):
    reference = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    x = np.array([0.3, 0.2, 0.0, 0.0])  # at rest, s = 40 e
    zero, printed = smc(plant, "zero").compute(0, x, reference), smc(plant, "printed").compute(0, x, reference)
    np.testing.assert_allclose(printed - zero, [2.0, 1.0])
    model = smc(plant, "nominal_model").compute(0, x, reference) - zero
    np.testing.assert_allclose(model, plant.gravity_force(x[:2]))
    np.testing.assert_allclose(smc(plant, "half_model").compute(0, x, reference) - zero, 0.5 * model)


def afsmc(plant):
    controller = AFSMC(plant, DT, 40, 3, 1.0, 20.0, None, AFSMCRates(), AFSMCInitial())
    controller.reset()
    return controller


def test_afsmc_sets_cross_at_one_half(plant):
    controller = afsmc(plant)
    mu = [mf(0.0) for mf in controller.basis.partitions[0]]
    np.testing.assert_allclose(mu, [0.5, 0.5])
    xi = controller.basis(np.array([[-10.0], [0.0], [10.0]]))
    np.testing.assert_allclose(xi.sum(axis=-1), 1.0)
    assert xi[0, 0] > 0.5 > xi[2, 0]  # the rule at -U dominates for negative s


def test_afsmc_adaptive_laws_have_the_stabilising_signs(plant):
    controller = afsmc(plant)
    reference = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    x = np.array([0.2, -0.05, 0.0, 0.0])  # s = 40 e: joint 1 positive, joint 2 negative
    tau = controller.compute(0.0, x, reference)
    s = 40 * x[:2]
    xi = controller.basis(s[:, None])
    # tau = theta^T xi + E sat(s): theta = 0, E = [-300, -100] -> restoring, against s
    np.testing.assert_allclose(tau, [-300.0, -100.0 * -1.0])
    # theta' = -alpha1 s xi, E' = -alpha2 |s|
    np.testing.assert_allclose(controller.theta, -DT * np.array([15, 1.5])[:, None] * s[:, None] * xi)
    np.testing.assert_allclose(controller.E, [-300 - DT * 45 * 8.0, -100 - DT * 6 * 2.0])


def test_mamdani_saturation_properties():
    alpha = seven_set_saturation()
    z = np.linspace(-1, 1, 2001)
    values = alpha(z)
    np.testing.assert_allclose(values, -alpha(-z), atol=1e-12)  # odd
    assert np.all(np.diff(values) > 0)  # monotone
    assert abs(alpha(0.0)) < 1e-12 and alpha(1.0) == pytest.approx(1.0) and alpha(-1.0) == pytest.approx(-1.0)
    assert alpha(0.5) == pytest.approx(0.5) and alpha(-0.5) == pytest.approx(-0.5)
    assert alpha(0.1) == pytest.approx(0.1116, abs=1e-4) and alpha(0.8) == pytest.approx(0.8065, abs=1e-4)
    assert alpha(0.2) == pytest.approx(0.19, abs=0.005)
    assert np.abs(values - z).max() < 0.03
    np.testing.assert_allclose(alpha(np.array([1.5, 7.0, -3.0])), [1, 1, -1])  # saturates beyond 1
    table = alpha.tabulate(-1, 1)
    assert np.abs(table(z) - values).max() < 1e-4
    assert table(np.array([[2.0]])).shape == (1, 1)


def test_mamdani_rejects_rules_to_missing_sets():
    sets = [Triangular(0, 1)]
    with pytest.raises(ValueError, match="does not exist"):
        Mamdani(sets, sets, [(0, 1)], (-1, 1))


def vsc(plant):
    controller = VSC(plant, DT, 10, 0.2, 30, 20, 35)
    controller.reset()
    return controller


def fbsa(plant):
    controller = FBSAVSC(plant, DT, 10, 0.2, 30, 10, 20)
    controller.reset()
    return controller


STEP = ReferenceSample(np.full(2, math.pi / 4), np.zeros(2), np.zeros(2))


def test_vsc_law_and_its_integral_sign(plant):
    controller = vsc(plant)
    x = np.array([0.5, 0.9, 0.3, -0.2])
    e, e_dot = x[:2] - math.pi / 4, x[2:]
    S = e_dot + 10 * e
    mass, bias = plant.mass_matrix(x[:2]), plant.bias_force(x[:2], x[2:])
    expected = mass @ (-10 * e_dot) + bias - 30 * np.clip(S / 0.2, -1, 1) - 20 * S
    np.testing.assert_allclose(controller.compute(0.0, x, STEP), expected, rtol=1e-12)
    np.testing.assert_allclose(controller.integral, DT * S)
    second = controller.compute(DT, x, STEP)
    np.testing.assert_allclose(second - expected, -35 * DT * S, rtol=1e-9)  # -K3 int S


def test_fbsa_backstepping_law_and_estimator_sign(plant):
    controller = fbsa(plant)
    x = np.array([0.7, 0.8, 0.05, -0.02])  # close to the target: |S/phi| < 1
    e, e_dot = x[:2] - math.pi / 4, x[2:]
    S = e_dot + 10 * e
    mass, bias = plant.mass_matrix(x[:2]), plant.bias_force(x[:2], x[2:])
    alpha = seven_set_saturation()(S / 0.2)
    demand = -10 * e_dot - 10 * S - e  # I = q_ddot_d - lambda e_dot - k2 S - e
    # the controller tabulates alpha (interpolation error < 1e-5, times K1 = 30)
    np.testing.assert_allclose(controller.compute(0.0, x, STEP), mass @ demand + bias - 30 * alpha, rtol=1e-12, atol=3e-4)
    zeta = controller.zeta((S / 0.2)[:, None])
    np.testing.assert_allclose(controller.theta, -DT * 20 * S[:, None] * zeta)  # theta' = -gamma S zeta


def test_fbsa_estimator_learns_to_oppose_a_constant_error(plant):
    controller = fbsa(plant)
    x = np.array([math.pi / 4 + 0.01, math.pi / 4, 0.0, 0.0])  # S1 > 0
    for k in range(200):
        controller.compute(k * DT, x, STEP)
    tau_fz = controller.signals[6:8]
    assert tau_fz[0] < 0 and abs(tau_fz[1]) < 1e-12
