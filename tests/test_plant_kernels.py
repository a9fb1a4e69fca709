"""The plants' compiled kernels and the controllers' compiled steps against their numpy code.

The figures are docs/compiled_kernels.md's (benchmarks/compiled_parts.py prints them).

Each ``plant.compiled_*()`` part is called for one simulation at a time on random
states from the plant's validation ranges and compared with the numpy method on the
same single state (the single-run path of the Python engine). Kernels without
transcendental functions (state maps, disturbance maps, constant actuator maps) are
bit-identical; the others use the numpy method's operations in its order, and differ
only where numba's libm ``sin``/``cos`` differ from numpy's by an ulp: ≤ 1e-12
relative to the largest magnitude the output reaches over the sample.

Each controller's ``compiled_step()`` runs beside its ``compute`` on 200 random
states and references, both advancing their adaptive state: u, the signals and the
state at the end agree to ≤ 1e-12 relative, bit for bit where the step runs the batch
kernel ``compute`` runs.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from fuzzy_sm.compiled import CompiledPart
from fuzzy_sm.fuzzy import kernels
from fuzzy_sm.plants import load
from fuzzy_sm.plants.validation import random_states
from fuzzy_sm.scenario import build, load_scenario_data
from fuzzy_sm.sim.references import ReferenceSample

SAMPLES, TOLERANCE = 500, 1e-12
pytestmark = pytest.mark.skipif(kernels.numba is None, reason="numba is not installed")


@pytest.fixture(scope="module", params=["cartpole", "double_pendulum_cart", "two_link_arm", "continuum3"])
def sample(request):
    """``(plant, qpos, qvel, u, d, x)``: one bundled plant and SAMPLES random single states."""
    return _sample(request.param)


def _sample(name):
    model, plant, _ = load(name)
    qpos, qvel, u, d = random_states(plant, model, np.random.default_rng(7), SAMPLES)
    x = plant.observe(qpos, qvel)
    return plant, qpos, qvel, u, d, x


#: method -> (names of its inputs, the numpy reference giving its outputs, whether bit-identical is required).
CASES = {
    "observe": (("qpos", "qvel"), lambda p, qpos, qvel: (p.observe(qpos, qvel),), True),
    "joint_state": (("x",), lambda p, x: p.joint_state(x), True),
    "mass_matrix": (("qpos",), lambda p, qpos: (p.mass_matrix(qpos),), False),
    "bias_force": (("qpos", "qvel"), lambda p, qpos, qvel: (p.bias_force(qpos, qvel),), False),
    "actuator_force": (("u",), lambda p, u: (p.actuator_force(u),), True),
    "disturbance_to_qacc": (("d",), lambda p, d: (p.disturbance_to_qacc(d),), True),
    "control_affine": (("x",), lambda p, x: p.control_affine(x), False),
    "passive": (("qpos", "qvel"), lambda p, qpos, qvel: (p.passive_force(qpos, qvel),), False),
    "joint_space_model": (("x",), lambda p, x: p.joint_space_model(x) if hasattr(p, "joint_space_model") else (
        p.mass_matrix(p.joint_state(x)[0]), p.bias_force(*p.joint_state(x))), False),
}
#: Terms a plant has no numpy method of (or no compiled form of, by design).
ABSENT = {"cartpole": {"passive", "joint_space_model"}, "double_pendulum_cart": {"passive", "joint_space_model"},
          "two_link_arm": {"control_affine"},
          # its inputs are body wrenches (tested below) and MuJoCo's tendons its passive forces
          "continuum3": {"control_affine", "passive", "actuator_force"}}


def compare(plant, method, inputs, reference, exact):
    """Run ``plant.compiled_<method>()`` on every sample beside ``reference``; the worst relative error."""
    compiled = getattr(plant, f"compiled_{method}")()
    assert isinstance(compiled, CompiledPart), f"{type(plant).__name__}.compiled_{method}() gave no compiled part"
    expected = [np.array([np.asarray(r, dtype=float) for r in column])
                for column in zip(*(reference(plant, *(a[k] for a in inputs)) for k in range(SAMPLES)))]
    got = [np.empty_like(e) for e in expected]
    for k in range(SAMPLES):
        outputs = [g[k] for g in got]
        compiled.function(*(np.ascontiguousarray(a[k]) for a in inputs), *outputs, *compiled.args)
    worst = 0.0
    for g, e in zip(got, expected):
        if exact:
            np.testing.assert_array_equal(g, e, err_msg=f"compiled_{method} is not bit-identical")
        scale = np.maximum(np.abs(e).max(axis=0), 1e-300)
        worst = max(worst, float((np.abs(g - e) / scale).max()))
    return worst


@pytest.mark.parametrize("method", sorted(CASES))
def test_compiled_terms_equal_the_numpy_methods(sample, method):
    plant, qpos, qvel, u, d, x = sample
    names, reference, exact = CASES[method]
    if method in ABSENT[plant.model_name]:
        assert getattr(plant, f"compiled_{method}", lambda: None)() is None
        return
    values = {"qpos": qpos, "qvel": qvel, "u": u, "d": d, "x": x}
    assert compare(plant, method, [values[n] for n in names], reference, exact) <= TOLERANCE


def test_no_compiled_parts_on_the_numpy_backend(sample, monkeypatch):
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")
    assert sample[0].compiled_observe() is None


def test_a_merged_sweep_plant_has_no_compiled_constants(sample):
    plant = copy.copy(sample[0])
    gravity = np.array([9.8, 9.81])  # one value per simulation: each run's own plant gives its part
    if hasattr(plant, "constants"):
        plant.constants = dataclasses.replace(plant.constants, gravity=gravity)
    else:
        plant.gravity = gravity
    assert plant.compiled_bias_force() is None


@pytest.fixture(scope="module")
def continuum():
    """The continuum robot's sample: its inputs are body wrenches, and it maps generalized forces to them."""
    return _sample("continuum3")


def test_the_continuum_input_wrenches_add_to_xfrc(continuum):
    plant, qpos, _, u, _, _ = continuum
    compiled = plant.compiled_input_wrenches()
    start = np.random.default_rng(3).normal(size=(SAMPLES, plant.nbody, 6))
    got = start.copy()
    for k in range(SAMPLES):
        compiled.function(qpos[k], u[k], got[k], *compiled.args)
    expected = np.array([start[k] + plant.input_wrenches(qpos[k], u[k]) for k in range(SAMPLES)])
    assert float((np.abs(got - expected) / np.abs(expected).max(axis=0).clip(1e-300)).max()) <= TOLERANCE


def test_the_continuum_inputs_from_generalized_forces(continuum):
    """The kernel is the numpy method's back-substitution (bit for bit but libm's cos), and both solve
    F_coeff(q) u = Q as LAPACK does to ≤ 1e-12 relative."""
    from fuzzy_sm.plants import continuum_equations as eq

    plant, _, _, _, d, x = continuum
    compiled, Q = plant.compiled_inputs_from_generalized(), d * 10.0
    got = np.empty_like(Q)
    for k in range(SAMPLES):
        compiled.function(x[k], Q[k], got[k], *compiled.args)
    expected = np.array([plant.inputs_from_generalized(x[k], Q[k]) for k in range(SAMPLES)])
    assert relative_difference(got, expected) <= TOLERANCE
    np.testing.assert_array_equal(plant.inputs_from_generalized(x, Q), expected)  # a batch gets each run's bits
    F = eq.input_matrix(plant.constants, x[:, :6])
    assert relative_difference(expected, np.linalg.solve(F, Q[..., None])[..., 0]) <= TOLERANCE


# --- the controllers' compiled steps ---------------------------------------------------------------
SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
#: The adaptive state of each controller family, compared after the run.
STATE = ("integral", "theta", "E", "xi", "_sets", "_weights")


def controller_of(name, monkeypatch, **changes):
    """A bundled scenario's controller on the numba backend, reset for a single run (no disturbances built)."""
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numba")
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    data.pop("disturbances", None)
    data["simulation"]["duration"] = 0.1
    data["controller"].update(changes)
    controller = build(load_scenario_data(data, SCENARIOS / f"{name}.yaml")).controller
    controller.reset()
    return controller


def run_side_by_side(compiled_controller, reference, steps, seed=7):
    """``steps`` random states and references through ``compiled_step`` and ``compute``: the worst
    relative differences of u, the signals and the adaptive state, and whether all were bit-identical."""
    part = compiled_controller.compiled_step()
    assert isinstance(part, CompiledPart), f"{type(compiled_controller).__name__} offers no compiled step"
    rng = np.random.default_rng(seed)
    n_states, n_r = reference.plant.n_states, len(reference.plant.output_names)
    scale = np.where(rng.uniform(size=(steps, 1)) < 0.2, 4.0, 1.0)
    states = rng.normal(0.0, 0.5, (steps, n_states)) * scale
    if reference.plant.model_name == "continuum3":  # module lengths stay lengths
        states[:, :3] = rng.uniform(0.1, 0.6, (steps, 3))
    u_c, u_p = np.empty((steps, reference.plant.n_inputs)), np.empty((steps, reference.plant.n_inputs))
    s_c, s_p = np.empty((steps, len(reference.signal_names))), np.empty((steps, len(reference.signal_names)))
    with np.errstate(all="ignore"):
        for k in range(steps):
            r, r_dot, r_ddot = (np.ascontiguousarray(a) for a in rng.uniform(-0.3, 0.3, (3, n_r)))
            part.function(0.01 * k, states[k], r, r_dot, r_ddot, u_c[k], s_c[k], *part.args)
            u_p[k] = reference.compute(0.01 * k, states[k], ReferenceSample(r, r_dot, r_ddot))
            s_p[k] = reference.signals
    pairs = [(u_c, u_p), (s_c, s_p)] + [(np.asarray(getattr(compiled_controller, n), dtype=float),
                                         np.asarray(getattr(reference, n), dtype=float))
                                        for n in STATE if hasattr(reference, n)]
    return max(relative_difference(a, b) for a, b in pairs), all(np.array_equal(a, b, equal_nan=True)
                                                                  for a, b in pairs)


def relative_difference(a, b) -> float:
    """``|a - b|`` over the largest finite magnitude of each column of ``b``; equal infinities and NaNs agree."""
    with np.errstate(all="ignore"):
        same = (a == b) | (np.isnan(a) & np.isnan(b))
        scale = np.maximum(np.where(np.isfinite(b), np.abs(b), 0.0).max(axis=0), 1e-300)
        return float(np.where(same, 0.0, np.abs(a - b) / scale).max())


#: (scenario, controller changes, bit-identical to compute): bit-identical where the step runs the batch
#: kernel compute runs, on the same inputs (the model-based ones read the plant's compiled terms, ≤ 1e-12).
STEPS = [
    ("arm_afsmc", {}, True),
    ("arm_smc", {}, False),
    ("arm_smc", {"f_hat": "nominal_model"}, False),
    ("arm_smc", {"f_hat": "half_model"}, False),
    ("arm_smc", {"f_hat": "zero"}, False),
    ("arm_vsc_noiseless", {}, False),
    ("arm_fbsa_vsc", {}, False),
    ("arm_pd", {}, False),
    ("continuum_vsc_noiseless", {}, False),
    ("continuum_fbsa_vsc_noiseless", {}, False),
    ("dip_smc", {}, False),
    ("dip_paper_dsmc", {}, False),
    ("dip_tet2fnn", {}, True),
    ("dip_compensator_only", {}, True),
    ("cartpole_hsmc", {}, False),
]


@pytest.mark.parametrize("name, changes, bit_identical", STEPS)
def test_compiled_steps_equal_compute(name, changes, bit_identical, monkeypatch):
    controller = controller_of(name, monkeypatch, **changes)
    reference = copy.deepcopy(controller)
    worst, same = run_side_by_side(controller, reference, 200)
    assert worst <= TOLERANCE
    assert same or not bit_identical


def test_no_compiled_step_on_the_numpy_backend_or_for_an_overridden_hook(monkeypatch):
    controller = controller_of("arm_afsmc", monkeypatch)
    controller.surface = lambda x, reference: None  # an ablation replacing a hook the kernel encodes
    controller.reset()
    assert controller.compiled_step() is None
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")
    for name in ("arm_smc", "arm_pd", "dip_smc"):
        controller = controller_of(name, monkeypatch)
        monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")
        controller.backend = "numpy"
        controller.reset()
        assert controller.compiled_step() is None, name


@pytest.mark.parametrize("changes", [{}, {"surface": {"kind": "terminal"}, "reaching_gain": 2.0},
                                     {"d_min": 0.0, "a1": 1.1}])
def test_the_model_based_hierarchical_step_equals_compute(changes, monkeypatch):
    controller = controller_of("cartpole_hsmc", monkeypatch, **changes)
    reference = copy.deepcopy(controller)
    worst, _ = run_side_by_side(controller, reference, 200)
    assert worst <= TOLERANCE


def test_no_hierarchical_smc_step_for_the_adaptive_fuzzy_subclasses(monkeypatch):
    from fuzzy_sm.control.simo_steps import hierarchical_smc_part

    assert hierarchical_smc_part(controller_of("cartpole_hfsmc", monkeypatch)) is None


@pytest.mark.parametrize("name, duration", [  # the arm's and the continuum's loops compile for 5-10 s: slow suite
    pytest.param("arm_vsc_noiseless", 0.1, marks=pytest.mark.slow),
    pytest.param("continuum_fbsa_vsc_noiseless", 0.2, marks=pytest.mark.slow),
    pytest.param("dip_smc", 0.5, marks=pytest.mark.slow),
    pytest.param("dip_tet2fnn", 0.5, marks=pytest.mark.slow)])
def test_a_compiled_run_with_these_steps_is_the_python_path_bit_for_bit(name, duration, monkeypatch):
    from fuzzy_sm.engine import compiled as engine_compiled
    from fuzzy_sm.engine import core

    monkeypatch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 0)  # a short run takes the compiled path anyway
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    data["simulation"]["duration"] = duration
    scenario = load_scenario_data(data, SCENARIOS / f"{name}.yaml")
    fast = build(scenario).loop
    compiled_run = fast.run()
    assert fast.engine.compiled_reason is None
    monkeypatch.setattr(core, "compiled_form", lambda engine, min_steps=None: (None, "the test asks for Python"))
    python_run = build(scenario).loop.run()
    assert compiled_run.status == python_run.status
    np.testing.assert_array_equal(compiled_run.log.columns()[1], python_run.log.columns()[1])
