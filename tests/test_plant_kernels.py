"""The plants' compiled kernels against their numpy methods (docs/performance.md, "Compiled closed loop").

Each ``plant.compiled_*()`` part is called for one simulation at a time on random
states from the plant's validation ranges and compared with the numpy method on the
same single state (the single-run path of the Python engine). Kernels without
transcendental functions (state maps, disturbance maps, constant actuator maps) are
bit-identical; the others use the numpy method's operations in its order, and differ
only where numba's libm ``sin``/``cos`` differ from numpy's by an ulp: ≤ 1e-12
relative to the largest magnitude the output reaches over the sample.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from fuzzy_sm.fuzzy import kernels
from fuzzy_sm.plants import load
from fuzzy_sm.compiled import CompiledPart
from fuzzy_sm.plants.validation import random_states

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
    """Back-substitution through F_coeff's blocks against LAPACK's solve: ≤ 1e-12 relative."""
    plant, _, _, _, d, x = continuum
    compiled, Q = plant.compiled_inputs_from_generalized(), d * 10.0
    got = np.empty_like(Q)
    for k in range(SAMPLES):
        compiled.function(x[k], Q[k], got[k], *compiled.args)
    expected = np.array([plant.inputs_from_generalized(x[k], Q[k]) for k in range(SAMPLES)])
    assert float((np.abs(got - expected) / np.abs(expected).max(axis=0)).max()) <= TOLERANCE
