"""Both plant families' controllers' models carry the forces MuJoCo applies (docs/models/families.md §4).

The nominal model a controller is given is the family's: the mass matrix with the armature, the bias
and MuJoCo's ``qfrc_passive`` (joint damping, and stiffness about ``springref``), for the cart family's
``control_affine`` and the planar arm's ``joint_space_model`` alike. Each is cross-checked against
MuJoCo (``mj_fullM``, ``qfrc_bias``, ``qfrc_passive`` and ``mj_forward``'s ``qacc`` against the
controllers' form, ``paper`` in :func:`~fuzzy_sm.plants.validation.cross_check`) on models whose
passive forces are large: a held-out vertical arm with damping, stiffness and armature and a cart
chain (the families' own test files run the same checks on every other model they accept), and the
arm's ``h`` against ``qfrc_bias - qfrc_passive`` on the held-out arm, Gymnasium's reacher and a
random arm. The one switch ``passive``
(``controller.nominal: {passive: 0}``) gives a controller the model without them, in both families the
same way. Computed-torque PD on the held-out arm shows what the passive terms are worth in closed loop.
"""

from __future__ import annotations

import copy
from pathlib import Path

import mujoco
import numpy as np
import pytest
from test_families import AWKWARD, simple_cart_pole
from test_planar_arm_family import random_arm

from fuzzy_sm.plants import ModelStructureError
from fuzzy_sm.plants.families import identify
from fuzzy_sm.plants.families.cart_pendulum import CartPendulum
from fuzzy_sm.plants.families.chain import PASSIVE
from fuzzy_sm.plants.families.planar_arm import PlanarArm
from fuzzy_sm.plants.validation import cross_check
from fuzzy_sm.scenario import ScenarioError, build, load_scenario_text

gymnasium = pytest.importorskip("gymnasium")
GYM = Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets"
EXACT = 1e-9

#: A held-out vertical arm (no file of the repository has its numbers): two capsules under gravity in the
#: arm's plane, every hinge with damping, armature and a spring about a springref that is not its zero.
VERTICAL_ARM = """<mujoco model="held_out_vertical_arm">
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"><flag contact="disable"/></option>
  <worldbody>
    <body name="upper" pos="0 0 1">
      <joint name="shoulder" type="hinge" axis="0 1 0" damping="{d1}" armature="0.1" stiffness="{k1}" springref="0.3"/>
      <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.04" mass="1.2" contype="0" conaffinity="0"/>
      <body name="lower" pos="0.5 0 0">
        <joint name="elbow" type="hinge" axis="0 1 0" damping="{d2}" armature="0.05" stiffness="{k2}" springref="-0.2"/>
        <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.03" mass="0.8" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="shoulder" gear="10"/><motor joint="elbow" gear="10"/></actuator>
</mujoco>"""
DAMPED = dict(d1=1.5, d2=0.8, k1=2, k2=1)


def _vertical(**passive) -> str:
    return VERTICAL_ARM.format(**(DAMPED | passive))


def _model(name: str) -> mujoco.MjModel:
    if name == "held-out vertical arm":
        return mujoco.MjModel.from_xml_string(_vertical())
    if name == "random arm":
        return mujoco.MjModel.from_xml_string(random_arm(np.random.default_rng(5), passenger_first=True, tilted=True))
    if name == "awkward three-link chain":
        return mujoco.MjModel.from_xml_string(AWKWARD)
    return mujoco.MjModel.from_xml_path(str(GYM / f"{name.split()[1]}.xml"))


#: The models of the whole cross-check here; every other model the families accept gets the same checks, the
#: controllers' form (``paper``) included, in tests/test_planar_arm_family.py and tests/test_families.py.
MODELS = ["held-out vertical arm", "awkward three-link chain"]


@pytest.mark.parametrize("name", MODELS)
def test_the_controllers_model_is_mujocos_with_the_passive_forces(name):
    """M vs mj_fullM, bias vs qfrc_bias, passive vs qfrc_passive, and the controllers' form of qacc (``paper``:
    the arm's M^-1 (u - h), the cart's f + b u) vs mj_forward, on states where the passive forces are large."""
    model = _model(name)
    plant = identify(model)
    checks = {c.key: c for c in cross_check(model, plant, samples=100, seed=4)}
    assert set(checks) >= {"paper", "lagrange", "mass", "bias", "passive"}
    assert all(c.worst <= EXACT for c in checks.values()), {k: c.worst for k, c in checks.items()}
    # not a vacuous check: the file's damping and springs push hard at these states
    qvel, qpos = np.full(model.nv, 3.0), model.qpos0 + 1.0
    assert np.abs(plant.joint_passive_force(qpos, qvel)).max() > 0.1


@pytest.mark.parametrize("name", ["held-out vertical arm", "gymnasium reacher", "random arm"])
def test_the_arms_h_is_mujocos_bias_less_its_passive_force(name):
    """``joint_space_model``'s ``h`` is ``qfrc_bias - qfrc_passive`` at the arm's dofs, and ``M^-1 (u - h)``
    is ``mj_forward``'s ``qacc`` there (ctrl = u / gear; a passenger moves on without touching the arm)."""
    model = _model(name)
    plant, data = identify(model), mujoco.MjData(model)
    rng, arm = np.random.default_rng(8), plant.arm_dofs
    full = np.zeros((model.nv, model.nv))
    for _ in range(50):
        data.qpos[:] = [rng.uniform(low, high) for low, high in plant.validation_ranges["qpos"]]
        data.qvel[:] = rng.uniform(-10, 10, model.nv)
        u = rng.uniform(-1, 1, 2) * plant.validation_ranges["ctrl"]
        data.ctrl[:] = u / plant.actuator_gear
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        mass, h = plant.joint_space_model(plant.observe(data.qpos, data.qvel))
        np.testing.assert_allclose(mass, full[np.ix_(arm, arm)], rtol=EXACT, atol=EXACT)
        np.testing.assert_allclose(h, (data.qfrc_bias - data.qfrc_passive)[arm], rtol=EXACT, atol=EXACT)
        np.testing.assert_allclose(np.linalg.solve(mass, u - h), data.qacc[arm], rtol=EXACT, atol=EXACT)


def _switched_off(model: mujoco.MjModel) -> mujoco.MjModel:
    off = copy.deepcopy(model)
    PASSIVE.set(off, 0.0)
    return off


def test_passive_zero_drops_exactly_the_damping_and_springs_in_both_families():
    """The one switch, the same in both families: the armature stays in M, the damping and springs leave."""
    rng = np.random.default_rng(1)
    arm_model = _model("held-out vertical arm")
    arm, arm_off = identify(arm_model), identify(_switched_off(arm_model))
    assert PASSIVE.get(arm_model) == 1.0 and PASSIVE.get(_switched_off(arm_model)) == 0.0
    assert PlanarArm.parameters["passive"] is CartPendulum.parameters["passive"] is PASSIVE
    x = rng.uniform(-2, 2, (20, 4))
    (mass, h), (mass_off, h_off) = arm.joint_space_model(x), arm_off.joint_space_model(x)
    np.testing.assert_array_equal(mass, mass_off)  # armature 0.1 and 0.05 in both
    assert arm_off.armature1 == 0.1 and not np.any(arm_off.damping) and not np.any(arm_off.stiffness)
    np.testing.assert_array_equal(h_off, arm.bias_force(*arm.joint_state(x)))  # C q' + G alone
    np.testing.assert_allclose(h - h_off, -arm.joint_passive_force(*arm.joint_state(x)), rtol=1e-12, atol=1e-12)

    cart_model = _model("awkward three-link chain")
    cart, cart_off = identify(cart_model), identify(_switched_off(cart_model))
    x = rng.uniform(-1, 1, (20, cart.n_states))
    (f, b), (f_off, b_off) = cart.control_affine(x), cart_off.control_affine(x)
    np.testing.assert_array_equal(b, b_off)
    qpos, qvel = cart.joint_state(x)
    np.testing.assert_array_equal(cart.mass_matrix(qpos), cart_off.mass_matrix(qpos))
    drop = np.linalg.solve(cart.mass_matrix(qpos), cart.joint_passive_force(qpos, qvel)[..., None])[..., 0]
    np.testing.assert_allclose(f - f_off, (cart._paper_from_joints @ drop[..., None])[..., 0], rtol=1e-10, atol=1e-10)
    assert np.abs(f - f_off).max() > 0.1


#: Where each family's model gets MuJoCo's passive forces that no family models: (arm edit, cart edit).
UNMODELLED = {
    # MJCF's damping and stiffness take the polynomial's higher coefficients after the linear one
    "polynomial damping": (('damping="0.8"', 'damping="0.8 0.1"'),
                           ('axis="0 1 0" ref', 'axis="0 1 0" damping="0.8 0.1" ref')),
    "polynomial stiffness": (('stiffness="1"', 'stiffness="1 0.2"'),
                             ('axis="0 1 0" ref', 'axis="0 1 0" stiffness="1 0.2" ref')),
    "actuator damping or armature": (('gear="10"/></actuator>', 'gear="10" damping="0.3"/></actuator>'),
                                     ('gear="2"/>', 'gear="2" armature="0.3"/>')),
}


@pytest.mark.parametrize("family", ["planar arm", "cart"])
@pytest.mark.parametrize("reason", UNMODELLED)
def test_passive_forces_the_families_do_not_model_are_refused_alike(family, reason):
    edit = UNMODELLED[reason][family == "cart"]
    xml = (_vertical() if family == "planar arm" else simple_cart_pole())
    assert edit[0] in xml
    with pytest.raises(ModelStructureError, match=reason) as caught:
        identify(mujoco.MjModel.from_xml_string(xml.replace(*edit)))
    assert "\n" not in str(caught.value)


SCENARIO = """name: held_out_pd
plant: {{model: {model}}}
controller: {{type: computed_torque_pd, kp: [2500, 2500], kd: [100, 100]{nominal}}}
initial_state: [0, 0, 0, 0]
reference: {{x1: {{type: sine, amplitude: 1.2, omega: "pi/2"}}, x2: {{type: sine, amplitude: 1.6, omega: "pi"}}}}
simulation: {{duration: 2, timestep: 0.001, integrator: RK4}}
metrics: {{late_window: 1}}
"""


def _scenario(tmp_path, xml: str, nominal: str = "", extra: str = ""):
    model = tmp_path / f"arm{abs(hash(xml))}.xml"
    model.write_text(xml)
    return load_scenario_text(SCENARIO.format(model=model, nominal=nominal) + extra, tmp_path / "held_out_pd.yaml")


def test_the_switch_is_a_scenario_field_with_one_line_errors(tmp_path):
    setup = build(_scenario(tmp_path, _vertical(), ", nominal: {passive: 0}"))
    assert not np.any(setup.controller.plant.damping) and np.all(setup.plant.damping)  # the physics keeps them
    assert np.all(build(_scenario(tmp_path, _vertical())).controller.plant.stiffness)
    for nominal, extra, field in ((", nominal: {passive: 0.5}", "", "controller.nominal.passive"),
                                  ("", "variations: [{parameter: passive, value: 0}]\n", "variations[0].parameter")):
        with pytest.raises(ScenarioError) as caught:
            build(_scenario(tmp_path, _vertical(), nominal, extra))
        assert caught.value.field == field and "\n" not in str(caught.value)
    assert "one of 0, 1" in str(pytest.raises(ScenarioError, build, _scenario(
        tmp_path, _vertical(), ", nominal: {passive: 0.5}")).value)


def test_computed_torque_pd_on_the_damped_vertical_arm_tracks_as_on_an_undamped_one(tmp_path):
    """The issue's closed loop: computed-torque PD (paper 002's sines, kp 2500, kd 100) on the held-out arm, the late
    max |e| over [1, 2] s at a 1 ms step. Given the model without the passive forces (``nominal: {passive: 0}``, what
    the family's model was before it carried them) the PD leaves 0.026 rad; with them 3.4e-5 rad, near the 1.3e-5
    rad of the same arm with no damping or springs in its file (what is left is the sample-and-hold of a
    rate-dependent force over one step: at a 0.1 ms step the three are 0.027, 3.5e-6 and 1.9e-6 rad)."""
    from fuzzy_sm.api import simulate

    def late(xml, nominal=""):
        run = simulate(_scenario(tmp_path, xml, nominal))
        assert run.status == "ok"
        return max(run.metrics["outputs"][x]["late_max_error"] for x in ("x1", "x2"))

    before, after = late(_vertical(), ", nominal: {passive: 0}"), late(_vertical())
    undamped = late(_vertical(d1=0, d2=0, k1=0, k2=0))
    assert before > 0.01 and after < 1e-4 and after < 5 * undamped and before > 300 * after, (before, after, undamped)


@pytest.mark.slow  # the loop compiles for ~10 s on an empty numba cache
@pytest.mark.parametrize("nominal", ["", ", nominal: {passive: 0}"])
def test_the_held_out_arm_runs_compiled_with_the_python_paths_bits(tmp_path, monkeypatch, nominal):
    """The compiled PD step reads the arm's compiled ``joint_space_model`` (damping and springs in its ``h``, or
    not): the compiled run's log is the Python path's, bit for bit."""
    from fuzzy_sm.engine import compiled as engine_compiled
    from fuzzy_sm.engine import core

    monkeypatch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 0)
    scenario = _scenario(tmp_path, _vertical(), nominal)
    fast = build(scenario).loop
    compiled_run = fast.run()
    assert fast.engine.compiled_reason is None
    monkeypatch.setattr(core, "compiled_form", lambda engine, min_steps=None: (None, "the test asks for Python"))
    python_run = build(scenario).loop.run()
    assert compiled_run.status == python_run.status == "ok"
    np.testing.assert_array_equal(compiled_run.log.columns()[1], python_run.log.columns()[1])
