"""Paper 004's continuum robot: the analytic plant against MuJoCo, the printed matrices, the generator.

Tolerances and checks as docs/models/continuum3.md ("Cross-checks") states them:
mass matrix within 1e-10, bias and passive forces within 1e-9, the actuators'
wrenches against ``F_coeff u`` within 1e-10, ``qacc`` within 1e-10 relative, over
500 random states with ``s`` in [0.1, 0.6] m and ``theta`` in [-1.5, 1.5] rad.
"""

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from fuzzy_sm.plants import MODELS_DIR, load
from fuzzy_sm.plants import continuum_equations as eq
from fuzzy_sm.plants.continuum import MUJOCO_TO_PAPER, PAPER_TO_MUJOCO
from fuzzy_sm.plants.validation import cross_check, random_states


@pytest.fixture(scope="module")
def robot():
    model, plant, _ = load("continuum3")
    return model, plant


@pytest.fixture(scope="module")
def checks(robot):
    model, plant = robot
    return {c.key: c for c in cross_check(model, plant, samples=500, seed=1)}


def test_every_cross_check_passes_at_the_documented_tolerance(checks):
    limits = {"mass": 1e-10, "bias": 1e-9, "passive": 1e-9, "inputs": 1e-10, "lagrange": 1e-10,
              "disturbance": 1e-10, "applyft": 1e-10, "paper": 1e-9}
    assert set(checks) == set(limits)
    for key, limit in limits.items():
        assert checks[key].worst <= limit, (key, checks[key].worst)
        assert checks[key].tolerance <= limit


def test_parameters_come_from_the_compiled_model(robot):
    model, plant = robot
    p = plant.constants
    assert p.masses == pytest.approx((0.6, 0.4, 0.2), abs=1e-13)
    assert p.inertias == pytest.approx((0.02, 0.015, 0.01))
    assert (p.k1, p.k2) == ((400.0, 300.0, 200.0), (380.0, 280.0, 190.0))
    assert (p.c1, p.c2) == ((6.0, 4.0, 3.0), (5.0, 3.5, 2.5))
    assert p.rest == (0.3, 0.3, 0.3) and p.width == 1.0 and p.gravity == pytest.approx(9.81)
    edited, _, _ = load("continuum3", parameters={"stiffness2_3": 150.0, "mass2": 0.5, "inertia1": 0.03})
    changed = type(plant).from_model(edited).constants
    assert changed.k2[2] == 150.0 and changed.masses[1] == pytest.approx(0.5) and changed.inertias[0] == 0.03


def paper_states(model, plant, n=500, seed=3):
    qpos, qvel, _, _ = random_states(plant, model, np.random.default_rng(seed), n)
    return qpos[:, PAPER_TO_MUJOCO], qvel[:, PAPER_TO_MUJOCO]


def test_printed_inertia_matrix_differs_from_the_chain_in_row_3_column_4_only(robot):
    model, plant = robot
    p = plant.constants
    q, _ = paper_states(model, plant)
    printed, chain = eq.printed_inertia_matrix(p, q), eq.inertia_matrix(p, q)
    # The chain's D also holds MuJoCo's slide-link inertias (1e-14): compare without them.
    ideal = eq.inertia_matrix(eq.Constants(**{**p.__dict__, "link_inertias": (0.0, 0.0, 0.0)}), q)
    difference = printed - ideal
    typo = p.masses[2] * (q[:, 2] - q[:, 1]) * np.sin(q[:, 4])  # printed m3 s3 sin(theta2), chain m3 s2 sin(theta2)
    assert np.max(np.abs(difference[:, 2, 3] - typo)) < 1e-15
    difference[:, 2, 3] = 0.0
    assert np.max(np.abs(difference)) < 1e-15
    assert np.max(np.abs(chain - ideal)) < 1e-13
    assert not np.allclose(printed, np.swapaxes(printed, -1, -2))  # as printed, D is not even symmetric
    assert np.allclose(chain, np.swapaxes(chain, -1, -2), rtol=0, atol=0)


def test_printed_potential_gradient_equals_the_chains(robot):
    model, plant = robot
    q, _ = paper_states(model, plant)
    p = plant.constants
    assert np.max(np.abs(eq.printed_potential_gradient(p, q) - eq.potential_gradient(p, q))) < 1e-12


def test_input_matrix_has_determinant_one_and_maps_back(robot):
    model, plant = robot
    q, q_dot = paper_states(model, plant)
    F = eq.input_matrix(plant.constants, q)
    assert np.max(np.abs(np.linalg.det(F) - 1.0)) < 1e-12
    Q = np.random.default_rng(4).normal(0, 10, q.shape)
    x = np.concatenate([q, q_dot], axis=-1)
    u = plant.inputs_from_generalized(x, Q)
    assert np.max(np.abs(np.einsum("...ij,...j->...i", F, u) - Q)) < 1e-10


def test_batch_first_shapes_and_orders(robot):
    model, plant = robot
    q, q_dot = paper_states(model, plant, n=12)
    qpos, qvel = q[:, MUJOCO_TO_PAPER], q_dot[:, MUJOCO_TO_PAPER]
    x = plant.observe(qpos, qvel)
    assert np.array_equal(x[:, :6], q) and np.array_equal(x[:, 6:], q_dot)
    back = plant.joint_state(x)
    assert np.array_equal(back[0], qpos) and np.array_equal(back[1], qvel)
    assert plant.mass_matrix(qpos.reshape(3, 4, 6)).shape == (3, 4, 6, 6)
    assert plant.input_wrenches(qpos, np.ones((12, 6))).shape == (12, model.nbody, 6)
    single = plant.mass_matrix(qpos[5])
    assert np.array_equal(single, plant.mass_matrix(qpos)[5])


def test_input_wrenches_through_mujoco_are_f_coeff_u(robot):
    """mj_forward with the wrenches in xfrc_applied moves qacc by D^-1 F_coeff(q) u."""
    model, plant = robot
    data = mujoco.MjData(model)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(50):
        data.qpos[:] = plant.joint_state(np.concatenate([rng.uniform([0.1] * 3 + [-1.5] * 3, [0.6] * 3 + [1.5] * 3),
                                                          np.zeros(6)]))[0]
        data.qvel[:] = 0.0
        data.xfrc_applied[:] = 0.0
        mujoco.mj_forward(model, data)
        before = data.qacc.copy()
        u = rng.normal(0, 10, 6)
        data.xfrc_applied[:] = plant.input_wrenches(data.qpos, u)
        mujoco.mj_forward(model, data)
        tau = plant.mass_matrix(data.qpos) @ (data.qacc - before)
        worst = max(worst, np.max(np.abs(tau - plant.actuator_force(u, data.qpos))))
    assert worst < 1e-10


def test_the_checked_in_mjcf_is_what_the_generator_writes():
    from fuzzy_sm.plants import continuum_mjcf

    assert (MODELS_DIR / "continuum3.xml").read_text() == continuum_mjcf.to_xml(), (
        "models/continuum3.xml is stale: run python -m fuzzy_sm.plants.continuum_mjcf")


def test_the_generator_builds_any_number_of_modules():
    from fuzzy_sm.plants import continuum_mjcf

    p = continuum_mjcf.ContinuumParameters(masses=(0.5, 0.4), inertias=(0.01, 0.01), stiffness=((300, 300),) * 2,
                                           damping=((3, 3),) * 2, rest_length=(0.25, 0.25))
    model = mujoco.MjModel.from_xml_string(continuum_mjcf.to_xml(p))
    assert model.nv == 4 and model.ntendon == 2 * 5 and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "module2_tip") > 0


def test_importing_fuzzy_sm_does_not_import_dm_control():
    code = "import sys, fuzzy_sm, fuzzy_sm.plants; print('dm_control' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
