"""The family plants' compiled kernels against their numpy methods, and the standard-model scenarios compiled.

The cart with an n-link pendulum and the planar arm (docs/models/families.md, docs/models/planar_arm.md)
hand out every term the compiled closed loop and the controllers' compiled steps call
(docs/compiled_kernels.md, "Plant kernels"). Each is called for one simulation at a time on
random states of the plant's validation ranges, on the models the families meet: dm_control's
and Gymnasium's files, a three-link chain with everything the family allows, and a random arm
whose passenger comes before it in MuJoCo's dof order and whose file declares friction. Each
agrees with its numpy method to ≤ 1e-12 relative, bit for bit where no ``sin``/``cos`` is called
(and, on this machine's libm, everywhere). Then a short run of every ``std_*`` scenario takes the
compiled path and gives the Python path's bits.
"""

from __future__ import annotations

import copy
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from conftest import SCENARIOS
from test_families import AWKWARD
from test_planar_arm_family import random_arm
from test_plant_kernels import CASES, SAMPLES, TOLERANCE, compare, relative_difference, run_side_by_side

from fuzzy_sm.fuzzy import kernels
from fuzzy_sm.plants.families import identify
from fuzzy_sm.plants.validation import random_states
from fuzzy_sm.scenario import build, load_scenario_data

pytestmark = pytest.mark.skipif(kernels.numba is None, reason="numba is not installed")
dm_control = pytest.importorskip("dm_control")
gymnasium = pytest.importorskip("gymnasium")
SUITE = Path(dm_control.__file__).parent / "suite"
GYM = Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets"
FRICTION = '<custom><numeric name="viscous_friction" data="5 3"/><numeric name="coulomb_friction" data="1.8 1.2"/>' \
           '</custom>'


def _model(name: str) -> mujoco.MjModel:
    if name == "dm_control cartpole":
        return mujoco.MjModel.from_xml_path(str(SUITE / "cartpole.xml"))
    if name.startswith("gymnasium "):
        return mujoco.MjModel.from_xml_path(str(GYM / f"{name.split()[1]}.xml"))
    if name == "awkward three-link chain":
        return mujoco.MjModel.from_xml_string(AWKWARD)
    xml = random_arm(np.random.default_rng(5), passenger_first=True, tilted=True)
    return mujoco.MjModel.from_xml_string(xml.replace('<mujoco model="random_arm">', '<mujoco model="random_arm">'
                                                      + FRICTION))


MODELS = ["dm_control cartpole", "gymnasium inverted_pendulum", "gymnasium inverted_double_pendulum",
          "awkward three-link chain", "gymnasium reacher", "arm with friction, its passenger first"]
#: The terms a family has no numpy method of.
ABSENT = {"cart_pendulum": {"passive", "joint_space_model"}, "planar_arm": {"control_affine"}}
#: The terms that call sin or cos (bit-identical on this machine's libm, 1e-12 allowed by the tests).
TRANSCENDENTAL = {"mass_matrix", "bias_force", "control_affine", "passive", "joint_space_model"}


@pytest.fixture(scope="module", params=MODELS)
def sample(request):
    """``(plant, qpos, qvel, u, d, x)``: one family plant and SAMPLES random single states."""
    model = _model(request.param)
    plant = identify(model)
    qpos, qvel, u, d = random_states(plant, model, np.random.default_rng(11), SAMPLES)
    return plant, qpos, qvel, u, d, plant.observe(qpos, qvel)


@pytest.mark.parametrize("method", sorted(CASES))
def test_family_kernels_equal_the_numpy_methods(sample, method):
    plant, qpos, qvel, u, d, x = sample
    names, reference, exact = CASES[method]
    if method in ABSENT[plant.model_name] or (method == "passive" and plant.passive_force(qpos, qvel) is None):
        assert getattr(plant, f"compiled_{method}", lambda: None)() is None
        return
    values = {"qpos": qpos, "qvel": qvel, "u": u, "d": d, "x": x}
    assert compare(plant, method, [values[n] for n in names], reference, exact or method not in TRANSCENDENTAL) \
        <= TOLERANCE


def test_the_arm_with_friction_and_a_passenger_first_is_what_the_sample_tests():
    plant = identify(_model("arm with friction, its passenger first"))
    assert list(plant.arm_dofs) == [2, 3] and plant.compiled_passive() is not None
    assert identify(_model("gymnasium reacher")).compiled_passive() is None  # no friction declared: none applied


@pytest.mark.parametrize("name", ["gymnasium inverted_double_pendulum", "awkward three-link chain"])
def test_the_elimination_of_control_affine_agrees_with_lapack(name):
    """``(f, b)`` solve ``M(q)`` by an elimination the kernel repeats; LAPACK's LU agrees to ≤ 1e-12 relative."""
    model = _model(name)
    plant = identify(model)
    qpos, qvel, _, _ = random_states(plant, model, np.random.default_rng(2), SAMPLES)
    free = plant.joint_passive_force(qpos, qvel) - plant.bias_force(qpos, qvel)
    inputs = np.broadcast_to(plant.actuator_force(np.ones(1)), free.shape)
    lapack = np.linalg.solve(plant.mass_matrix(qpos), np.stack((free, inputs), axis=-1))
    f, b = plant.control_affine(plant.observe(qpos, qvel))
    P = plant._paper_from_joints
    assert relative_difference(f, lapack[..., 0] @ P.T) <= TOLERANCE
    assert relative_difference(b, lapack[..., 1] @ P.T) <= TOLERANCE
    single = np.array([np.concatenate(plant.control_affine(row)) for row in plant.observe(qpos, qvel)])
    np.testing.assert_array_equal(single, np.concatenate((f, b), axis=-1))  # a batch row gets its single bits


def test_a_merged_sweep_plant_has_no_compiled_constants(sample):
    plant = copy.copy(sample[0])
    if plant.model_name == "cart_pendulum":
        plant.masses = np.stack((plant.masses, 1.1 * plant.masses))  # one row per simulation
    else:
        plant.A = np.array([plant.A, 1.1 * plant.A])
    assert plant.compiled_mass_matrix() is None
    assert plant.compiled_observe() is not None  # what did not change stays one simulation's


def test_no_family_kernels_on_the_numpy_backend(sample, monkeypatch):
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")
    assert sample[0].compiled_observe() is None and sample[0].compiled_mass_matrix() is None


# --- the controllers' compiled steps on the family plants ----------------------------------------------
def _controller(name, monkeypatch, controller=None):
    """A std_* scenario's controller (or ``controller`` in its place) on the numba backend, reset for one run."""
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numba")
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    data.pop("disturbances", None)
    data["simulation"]["duration"] = 0.1
    data["controller"] = controller or data["controller"]
    built = build(load_scenario_data(data, SCENARIOS / f"{name}.yaml")).controller
    built.reset()
    return built


@pytest.mark.parametrize("name, controller", [
    ("std_gym_reacher_smc", None),
    ("std_gym_reacher_smc", {"type": "smc", "f_hat": "nominal_model", "mass_estimate": 0.05}),
    ("std_gym_reacher_smc", {"type": "smc", "f_hat": "half_model", "mass_estimate": 0.05}),
    ("std_gym_reacher_smc", {"type": "computed_torque_pd", "kp": 100, "kd": 20}),
    # their steps compile for 6-8 s on an empty numba cache (tests/test_plant_kernels.py runs them on the bundled
    # plants), the family's terms they call are tested above: slow suite
    pytest.param("std_gym_reacher_afsmc", None, marks=pytest.mark.slow),
    pytest.param("std_gym_inverted_double_pendulum_dsmc", None, marks=pytest.mark.slow),
])
def test_compiled_steps_on_the_family_plants_equal_compute(name, controller, monkeypatch):
    """The model-based steps read the family's compiled terms: the reacher's own joint-space model (its
    MuJoCo-wide terms hold the target's joints), the double pendulum's ``(f, b)``."""
    built = _controller(name, monkeypatch, controller)
    worst, _ = run_side_by_side(built, copy.deepcopy(built), 200)
    assert worst <= TOLERANCE


# --- the std_* scenarios on the compiled path -------------------------------------------------------------
STANDARD = sorted(p.stem for p in SCENARIOS.glob("std_*.yaml"))


@pytest.mark.slow  # each loop compiles for 8-12 s on an empty numba cache
@pytest.mark.parametrize("name", STANDARD)
def test_a_standard_scenario_runs_compiled_with_the_python_paths_bits(name, monkeypatch):
    from fuzzy_sm.engine import compiled as engine_compiled
    from fuzzy_sm.engine import core

    monkeypatch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 0)  # a short run takes the compiled path anyway
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    data["simulation"]["duration"] = 0.2
    scenario = load_scenario_data(data, SCENARIOS / f"{name}.yaml")
    fast = build(scenario).loop
    compiled_run = fast.run()
    assert fast.engine.compiled_reason is None
    monkeypatch.setattr(core, "compiled_form", lambda engine, min_steps=None: (None, "the test asks for Python"))
    python = build(scenario).loop
    python_run = python.run()
    assert python.engine.compiled_reason == "the test asks for Python"
    assert compiled_run.status == python_run.status == "ok"
    np.testing.assert_array_equal(compiled_run.log.columns()[1], python_run.log.columns()[1])
