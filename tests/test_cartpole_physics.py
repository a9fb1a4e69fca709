"""The analytic cart-pole equals MuJoCo (docs/models/cartpole.md §2-§7)."""

import mujoco
import numpy as np
import pytest

from fuzzy_sm.plants import CartPole, ModelStructureError, apply_parameters, load
from fuzzy_sm.plants.validation import cross_check, random_states
from fuzzy_sm.plants.wrenches import WrenchMap

# (m_c, m_p, l, g): the three parameter sets of docs/models/cartpole.md §7, applied to the compiled model.
PARAMETER_SETS = [(1.0, 0.05, 0.5, 9.8), (1.0, 0.05, 0.5, 9.806), (1.3, 0.4, 0.7, 9.81)]
SAMPLES = 2000


def cartpole(mc, mp, l, g):
    model, _, _ = load("cartpole")
    apply_parameters(model, CartPole, {"cart_mass": mc, "pole_mass": mp, "pole_half_length": l, "gravity": g})
    return model, CartPole.from_model(model)


def printed_001(x, u, mc, mp, l, g):
    """Paper 001 eq. (62) exactly as printed (L = half-length)."""
    x1, x2 = x[..., 0], x[..., 1]
    mt = mc + mp
    delta = 4 / 3 * mt - mp * np.cos(x1) ** 2
    f1 = (mt * g * np.sin(x1) - mp * l * x2**2 * np.sin(x1) * np.cos(x1)) / (l * delta)
    b1 = np.cos(x1) / (l * delta)
    f2 = (-4 / 3 * mp * l * x2**2 * np.sin(x1) + mp * g * np.sin(x1) * np.cos(x1)) / delta
    b2 = 4 / 3 / delta
    return f1 + b1 * u, f2 + b2 * u


@pytest.mark.parametrize("params", PARAMETER_SETS)
def test_parameters_are_read_from_the_compiled_model(params):
    _, plant = cartpole(*params)
    mc, mp, l, g = params
    assert (plant.cart_mass, plant.pole_mass, plant.half_length, plant.gravity) == pytest.approx((mc, mp, l, g), rel=1e-15)
    assert plant.pole_inertia == pytest.approx(mp * l**2 / 3, rel=1e-12)  # the uniform rod stays uniform


@pytest.mark.parametrize("params", PARAMETER_SETS)
def test_mujoco_equals_analytic_model(params):
    model, plant = cartpole(*params)
    checks = cross_check(model, plant, samples=SAMPLES, seed=7)
    assert [c.key for c in checks] == ["paper", "lagrange", "mass", "bias", "disturbance", "applyft"]
    for check in checks:
        assert check.worst <= 1e-10, check


@pytest.mark.parametrize("params", PARAMETER_SETS)
def test_mujoco_qacc_equals_printed_formulas_of_seed_001(params):
    model, plant = cartpole(*params)
    data = mujoco.MjData(model)
    qpos, qvel, ctrl, _ = random_states(plant, model, np.random.default_rng(11), SAMPLES)
    worst = 0.0
    for i in range(SAMPLES):
        data.qpos[:], data.qvel[:], data.ctrl[:] = qpos[i], qvel[i], ctrl[i]
        mujoco.mj_forward(model, data)
        theta_acc, cart_acc = printed_001(plant.observe(qpos[i], qvel[i]), ctrl[i, 0], *params)
        worst = max(worst, abs(data.qacc[1] - theta_acc), abs(data.qacc[0] - cart_acc))
    assert worst <= 1e-10


def test_paper_000_printed_f1_differs_only_by_its_centripetal_typo():
    # Paper 000 (36) prints m_p L (full length) where the derivation has m_p L/2 (docs/models/cartpole.md §8.2).
    _, plant = cartpole(1.0, 0.05, 0.5, 9.806)
    x = np.random.default_rng(3).uniform(-1, 1, (100, 4))
    f, _ = plant.control_affine(x)
    mt, mp, L, g = 1.05, 0.05, 1.0, 9.806
    delta = 4 / 3 * mt - mp * np.cos(x[:, 0]) ** 2
    printed = (mt * g * np.sin(x[:, 0]) - mp * L * np.sin(x[:, 0]) * np.cos(x[:, 0]) * x[:, 1] ** 2) / (L / 2 * delta)
    centripetal = mp * (L / 2) * np.sin(x[:, 0]) * np.cos(x[:, 0]) * x[:, 1] ** 2 / (L / 2 * delta)
    np.testing.assert_allclose(printed, f[:, 0] - centripetal, rtol=1e-12, atol=1e-14)


def test_linearisation_constants():
    _, plant = cartpole(1.0, 0.05, 0.5, 9.8)
    eps = 1e-7
    f, b = plant.control_affine(np.array([eps, 0, 0, 0]))
    _, b0 = plant.control_affine(np.zeros(4))
    assert f[0] / eps == pytest.approx(15.2444, abs=1e-4)
    assert f[1] / eps == pytest.approx(0.362963, abs=1e-6)
    assert b0 == pytest.approx([1.481481, 0.987654], abs=1e-6)


def test_sign_convention():
    model, plant = cartpole(1.0, 0.05, 0.5, 9.8)
    data = mujoco.MjData(model)
    data.qpos[:] = plant.joint_state(np.array([0.1, 0, 0, 0]))[0]
    mujoco.mj_forward(model, data)
    assert data.xipos[model.body("pole").id, 0] == pytest.approx(-0.5 * np.sin(0.1))  # leans toward -x
    data.qpos[:] = 0
    data.ctrl[0] = 1.0
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.qacc, [0.98765432, 1.48148148], atol=1e-8)  # (b2(0), b1(0)) > 0


def test_state_mapping_round_trip():
    _, plant = cartpole(1.0, 0.05, 0.5, 9.8)
    x = np.random.default_rng(0).normal(size=(10, 4))
    np.testing.assert_array_equal(plant.observe(*plant.joint_state(x)), x)


def test_acceleration_disturbance_uses_cart_force_and_pole_torque_only():
    model, plant = cartpole(1.0, 0.05, 0.5, 9.8)
    tau = plant.mass_matrix(np.array([0.0, 0.3])) @ plant.disturbance_to_qacc(np.array([2.0, -1.0]))
    wrenches = WrenchMap(model).wrenches(tau)
    cart, pole = model.body("cart").id, model.body("pole").id
    # docs/models/cartpole.md §5: xfrc[cart] = [tau_x, 0, 0, 0, 0, 0], xfrc[pole] = [0, 0, 0, 0, -tau_theta, 0]
    np.testing.assert_allclose(wrenches[cart], [tau[0], 0, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(wrenches[pole], [0, 0, 0, 0, -tau[1], 0], atol=1e-15)
    assert not wrenches[0].any()


def test_structure_is_checked():
    xml = open(load("cartpole")[2]).read().replace('axis="0 -1 0"', 'axis="0 1 0"')
    with pytest.raises(ModelStructureError, match="hinge axis"):
        CartPole.from_model(mujoco.MjModel.from_xml_string(xml))
    xml = open(load("cartpole")[2]).read().replace('damping="0" armature="0" frictionloss="0"/>\n        <!--',
                                                   'damping="0.1" armature="0" frictionloss="0"/>\n        <!--')
    with pytest.raises(ModelStructureError, match="damping"):
        CartPole.from_model(mujoco.MjModel.from_xml_string(xml))


def test_edited_inertia_keeps_analytic_model_exact():
    # A non-uniform pole: the analytic plant reads J from the model instead of assuming m l^2 / 3.
    model, _ = cartpole(1.0, 0.05, 0.5, 9.8)
    model.body_inertia[model.body("pole").id, :2] = 0.02
    plant = CartPole.from_model(model)
    assert plant.pole_inertia == 0.02
    for check in cross_check(model, plant, samples=300, seed=1):
        assert check.passed, check
