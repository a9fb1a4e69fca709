"""The planar two-hinge arm family (docs/models/planar_arm.md): identified by structure, checked against MuJoCo.

Every model the family accepts is cross-checked over random states (mass matrix,
bias, passive forces, qacc, wrench map): Gymnasium's reacher, our bundled arm, and
random arms whose frames, offsets, axis signs, reference angles, damping, stiffness,
armature, gravity and passengers are all drawn at random. On the bundled arm the
family equals the hand-written :class:`~fuzzy_sm.plants.TwoLinkArm` to 1e-12.
"""

import importlib.util
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from fuzzy_sm.control import AFSMC, FBSAVSC, VSC, ArmSMC
from fuzzy_sm.control.arm_smc import AFSMCInitial, AFSMCRates
from fuzzy_sm.control.linear import ComputedTorquePD
from fuzzy_sm.plants.base import axis_inertia
from fuzzy_sm.plants import MODELS_DIR, ModelStructureError, TwoLinkArm, plant_class
from fuzzy_sm.plants.families.planar_arm import PlanarArm, identify_planar_arm
from fuzzy_sm.plants.validation import cross_check
from fuzzy_sm.sim.references import ReferenceSample

EXACT = 1e-9  # the family's bound wherever MuJoCo realises the model exactly (every check here)


def _package_file(package: str, *parts: str) -> Path:
    spec = importlib.util.find_spec(package)  # locates the package without importing it
    if spec is None:
        pytest.skip(f"{package} is not installed")
    return Path(spec.submodule_search_locations[0]).joinpath(*parts)


@pytest.fixture(scope="module")
def reacher():
    model = mujoco.MjModel.from_xml_path(str(_package_file("gymnasium", "envs", "mujoco", "assets", "reacher.xml")))
    return model, identify_planar_arm(model)


@pytest.fixture(scope="module")
def bundled():
    model = mujoco.MjModel.from_xml_path(str(MODELS_DIR / "two_link_arm.xml"))
    return model, identify_planar_arm(model), TwoLinkArm.from_model(model)


def _assert_exact(model, plant, samples=400, seed=0):
    checks = cross_check(model, plant, samples=samples, seed=seed)
    assert {c.key for c in checks} >= {"paper", "lagrange", "mass", "bias", "passive", "disturbance", "applyft"}
    worst = {c.key: c.worst for c in checks}
    assert all(c.passed and c.worst <= EXACT for c in checks), worst


# --- Gymnasium's reacher -------------------------------------------------------------------
def test_reacher_is_accepted_with_its_parameters_read_from_the_model(reacher):
    model, plant = reacher
    assert isinstance(plant, PlanarArm)
    np.testing.assert_array_equal(plant.actuator_gear, [200.0, 200.0])
    assert plant.armature1 == plant.armature2 == 1.0
    np.testing.assert_array_equal(plant.damping[plant.arm_dofs], [1.0, 1.0])
    # the arm turns about +z and gravity is -z: none of it acts in the plane of motion
    assert (plant.gravity_cos1, plant.gravity_sin1, plant.gravity_cos2, plant.gravity_sin2) == (0.0, 0.0, 0.0, 0.0)
    # the target's two slides are passengers; the jointless fingertip rides on link 2
    target = [model.joint(name).dofadr[0] for name in ("target_x", "target_y")]
    assert plant.passenger_dofs.tolist() == target and plant.arm_dofs.tolist() == [0, 1]
    found = plant.describe()
    assert "\n" not in found and "link 2 = body1 + fingertip" in found and "gear [200.0, 200.0]" in found
    assert "passenger joints: 'target_x', 'target_y'" in found
    # link 2 by hand: the capsule body1 (COM 0.05 m out) and the fingertip sphere (0.11 m), about the elbow axis
    masses = np.array([model.body("body1").mass[0], model.body("fingertip").mass[0]])
    spins = [axis_inertia(model, model.body(name).id, np.array([0.0, 0.0, 1.0])) for name in ("body1", "fingertip")]
    assert plant.B == pytest.approx(sum(spins) + masses @ np.array([0.05, 0.11]) ** 2, rel=1e-12)


def test_reacher_matches_mujoco(reacher):
    _assert_exact(*reacher)


def test_reacher_observe_picks_the_arm_and_joint_state_parks_the_target(reacher):
    model, plant = reacher
    x = np.array([[0.3, -1.2, 2.0, -0.5], [1.0, 2.0, 3.0, 4.0]])
    qpos, qvel = plant.joint_state(x)
    assert qpos.shape == (2, model.nq) and qvel.shape == (2, model.nv)
    np.testing.assert_array_equal(qpos[:, 2:], np.broadcast_to(model.qpos0[2:], (2, 2)))
    np.testing.assert_array_equal(qvel[:, 2:], 0.0)
    np.testing.assert_array_equal(plant.observe(qpos, qvel), x)
    # state_derivative goes through MuJoCo-wide vectors and back: the arm's own model, whose h holds the damping
    mass, h = plant.joint_space_model(x[0])
    u = np.array([0.2, -0.4])
    expected = np.linalg.solve(mass, u - h)
    np.testing.assert_allclose(plant.state_derivative(x[0], u), np.r_[x[0, 2:], expected], rtol=1e-13, atol=0)


# --- random arms: every frame, offset and sign drawn -------------------------------------------
def _quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _v(values) -> str:
    return " ".join(f"{x:.17g}" for x in np.ravel(values))


def _rotation(quat) -> np.ndarray:
    matrix = np.empty(9)
    mujoco.mju_quat2Mat(matrix, quat)
    return matrix.reshape(3, 3)


def _inertial(rng) -> str:
    return (f'<inertial pos="{_v(rng.uniform(-0.5, 0.5, 3))}" quat="{_v(_quat(rng))}" '
            f'mass="{rng.uniform(0.2, 3):.17g}" diaginertia="{_v(rng.uniform(0.1, 0.2, 3))}"/>')


def random_arm(rng, passenger_first: bool, tilted: bool) -> str:
    """An MJCF arm: rotated frames, hinge points off the body origins, an elbow axis of either sign,
    reference angles, a jointless bracket and tip, damping, stiffness, armature, a limited elbow,
    gravity at a random angle to the plane, and a passenger on two slides (before or after the arm)."""
    axis = rng.normal(size=3) if tilted else np.array([0.0, -1.0, 0.0])
    axis /= np.linalg.norm(axis)
    base, upper, lower = _quat(rng), _quat(rng), _quat(rng)
    upper_frame = _rotation(base) @ _rotation(upper)
    lower_frame = upper_frame @ _rotation(lower)
    sign = rng.choice([-1.0, 1.0])
    u = lambda low, high, n=3: _v(rng.uniform(low, high, n))  # noqa: E731
    arm = f"""
    <body name="base" pos="{u(-1, 1)}" quat="{_v(base)}">
      <body name="upper" quat="{_v(upper)}">
        <joint name="shoulder" type="hinge" axis="{_v(upper_frame.T @ axis)}" pos="{u(-.3, .3)}" ref="{u(-1, 1, 1)}"
               damping="{u(0, 2, 1)}" armature="{u(0, 1, 1)}" stiffness="{u(0, 3, 1)}" springref="0.3"/>
        {_inertial(rng)}
        <body name="bracket" pos="{u(-.3, .3)}" quat="{_v(_quat(rng))}">{_inertial(rng)}</body>
        <body name="lower" pos="{u(-1, 1)}" quat="{_v(lower)}">
          <joint name="elbow" type="hinge" axis="{_v(sign * lower_frame.T @ axis)}" pos="{u(-.3, .3)}"
                 ref="{u(-1, 1, 1)}" range="-2.5 2.5" damping="{u(0, 2, 1)}" armature="{u(0, 1, 1)}"/>
          {_inertial(rng)}
          <body name="tip" pos="{u(-.5, .5)}">{_inertial(rng)}</body>
        </body>
      </body>
    </body>"""
    passenger = f"""
    <body name="marker" pos="{u(-1, 1)}" quat="{_v(_quat(rng))}">
      <joint name="mx" type="slide" axis="{u(-1, 1)}" ref="{u(-.1, .1, 1)}" damping="{u(0, 1, 1)}"
             armature="{u(0, 1, 1)}"/>
      <joint name="my" type="slide" axis="{u(-1, 1)}" stiffness="{u(0, 2, 1)}" springref="0.2"/>
      <inertial pos="0 0 0" mass="{u(0.1, 1, 1)}" diaginertia="0.01 0.01 0.01"/>
      <body name="rider" pos="0.1 0 0"><inertial pos="0 0 0" mass="0.3" diaginertia="0.01 0.01 0.01"/></body>
    </body>"""
    return f"""<mujoco model="random_arm">
  <option gravity="{u(-10, 10)}" integrator="RK4"><flag contact="disable"/></option>
  <worldbody>{passenger + arm if passenger_first else arm + passenger}</worldbody>
  <actuator>
    <motor joint="shoulder" gear="{u(0.5, 50, 1)}"/>
    <motor joint="elbow" gear="{u(0.5, 50, 1)}" ctrlrange="-3 2"/>
  </actuator>
</mujoco>"""


@pytest.fixture(scope="module")
def random_arms():
    rng = np.random.default_rng(16)
    models = [mujoco.MjModel.from_xml_string(random_arm(rng, passenger_first=i % 2 == 1, tilted=i % 3 != 0))
              for i in range(6)]
    return [(model, identify_planar_arm(model)) for model in models]


def test_random_arms_match_mujoco(random_arms):
    signs = set()
    for i, (model, plant) in enumerate(random_arms):
        _assert_exact(model, plant, samples=250, seed=i)
        signs.add(plant.sign)
    assert signs == {-1.0, 1.0}  # both elbow axis signs were exercised


def test_the_cross_check_catches_a_wrong_arm_or_passenger_term(random_arms):
    model, plant = random_arms[1]  # its passenger comes first: the arm's dofs are not 0 and 1
    assert plant.arm_dofs.tolist() == [2, 3]
    for name, change in (("kc", 1e-6), ("gravity_sin2", 1e-6), ("armature2", 1e-6)):
        wrong = PlanarArm(**{**plant.__dict__, name: getattr(plant, name) + change})
        failed = {c.key for c in cross_check(model, wrong, samples=50) if not c.passed}
        assert failed & {"mass", "bias", "lagrange"}, name
    wrong = PlanarArm(**{**plant.__dict__, "passenger_mass": plant.passenger_mass * (1 + 1e-6)})
    assert "mass" in {c.key for c in cross_check(model, wrong, samples=50) if not c.passed}


def test_the_cross_check_samples_inside_every_actuator_limit():
    xml = ARM.format(a1="0 0 1", a2="0 0 1", g1="", m2="j2", extra="", more="")
    xml = xml.replace('<joint name="j1" axis="0 0 1"/>', '<joint name="j1" axis="0 0 1" actuatorfrcrange="-0.6 0.6"/>')
    xml = xml.replace('<motor joint="j1"/>', '<motor joint="j1" gear="2" forcerange="-4 4"/>')
    xml = xml.replace('<motor joint="j2"/>', '<motor joint="j2" ctrlrange="-0.5 2"/>')
    model = mujoco.MjModel.from_xml_string(xml)
    plant = identify_planar_arm(model)
    # torques u: the elbow's ctrlrange 0.5 x gear 1 (the shoulder's actuatorfrcrange allows 0.6 N m)
    assert plant.validation_ranges["ctrl"] == pytest.approx(0.5)
    _assert_exact(model, plant, samples=100)


def test_parameters_are_found_by_structure_and_refresh_follows_them():
    model = mujoco.MjModel.from_xml_string(random_arm(np.random.default_rng(5), passenger_first=True, tilted=True))
    plant = identify_planar_arm(model)
    mass = PlanarArm.parameters["link2_mass"]
    before = mass.get(model)
    mass.set(model, 2 * before)
    PlanarArm.parameters["damping1"].set(model, 0.75)
    assert mass.get(model) == model.body("lower").mass[0] == 2 * before
    plant.refresh(model)
    assert plant.damping[plant.arm_dofs[0]] == 0.75
    _assert_exact(model, plant, samples=100)


# --- our bundled arm ------------------------------------------------------------------------------
def test_bundled_arm_keeps_its_own_class(bundled):
    model, _, _ = bundled
    assert plant_class(model) is TwoLinkArm  # the family does not replace it: its numbers do not move


def test_bundled_arm_family_equals_the_two_link_arm(bundled):
    model, family, arm = bundled
    _assert_exact(model, family)
    rng = np.random.default_rng(2)
    qpos, qvel = rng.uniform(-math.pi, math.pi, (500, 2)), rng.uniform(-10, 10, (500, 2))
    u, d = rng.uniform(-50, 50, (500, 2)), rng.uniform(-20, 20, (500, 2))
    close = dict(rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(family.mass_matrix(qpos), arm.mass_matrix(qpos), **close)
    np.testing.assert_allclose(family.bias_force(qpos, qvel), arm.bias_force(qpos, qvel), **close)
    np.testing.assert_array_equal(family.actuator_force(u), arm.actuator_force(u))
    np.testing.assert_array_equal(family.disturbance_to_qacc(d), arm.disturbance_to_qacc(d))
    x = np.concatenate([qpos, qvel], axis=-1)
    np.testing.assert_array_equal(family.observe(qpos, qvel), arm.observe(qpos, qvel))
    for a, b in zip(family.joint_state(x), arm.joint_state(x), strict=True):
        np.testing.assert_array_equal(a, b)
    # paper 002's friction, declared in the file's <custom> data, is the family's passive force too
    np.testing.assert_array_equal(family.passive_force(qpos, qvel), arm.passive_force(qpos, qvel))
    np.testing.assert_allclose(family.qacc(qpos, qvel, u), arm.qacc(qpos, qvel, u), **close)
    np.testing.assert_allclose(family.state_derivative(x, u), arm.state_derivative(x, u), **close)


def test_an_edit_the_arms_own_plant_refuses_is_a_family_member_with_its_friction(root):
    from fuzzy_sm.plants import analytic_plant

    xml = (root / "models" / "two_link_arm.xml").read_text().replace('damping="0" armature="0"',
                                                                      'damping="0.5" armature="0.1"')
    model = mujoco.MjModel.from_xml_string(xml)
    with pytest.raises(ModelStructureError, match="damping must be 0"):
        TwoLinkArm.from_model(model)
    plant = analytic_plant(model)
    assert type(plant) is PlanarArm and "friction data: viscous [5.0, 3.0], coulomb [1.8, 1.2]" in plant.describe()
    assert plant.passive_force(np.array([0.3, 0.2]), np.array([1.0, -1.0])) is not None
    _assert_exact(model, plant, samples=200)


# --- what the family refuses ------------------------------------------------------------------------
def _refusal(model) -> str:
    with pytest.raises(ModelStructureError) as caught:
        identify_planar_arm(model)
    message = str(caught.value)
    assert "\n" not in message and message
    return message


def test_acrobot_is_refused_for_its_single_actuator():
    model = mujoco.MjModel.from_xml_path(str(_package_file("dm_control", "suite", "acrobot.xml")))
    assert "found 1 actuator(s)" in _refusal(model) and "acrobot" in _refusal(model)


def test_cart_models_are_refused_with_what_was_found():
    cartpole = mujoco.MjModel.from_xml_path(str(_package_file("dm_control", "suite", "cartpole.xml")))
    assert "found 1 hinge joint(s) ('hinge_1')" in _refusal(cartpole)
    dip = mujoco.MjModel.from_xml_path(str(MODELS_DIR / "double_pendulum_cart.xml"))
    assert "slide joint 'slider'" in _refusal(dip)


ARM = """<mujoco><default><geom contype="0"/></default><worldbody>
  <body name="a"><joint name="j1" axis="{a1}"/><geom size=".1" {g1}/>
    <body name="b" pos="1 0 0"><joint name="j2" axis="{a2}"/><geom size=".1"/></body></body>{extra}
</worldbody><actuator><motor joint="j1"/><motor joint="{m2}"/></actuator>{more}</mujoco>"""


@pytest.mark.parametrize("change, reason", [
    (dict(a2="1 0 0"), "parallel hinge axes"),
    (dict(m2="j1"), "a motor on 'j1' then on 'j2'"),
    (dict(extra='<body pos="0 2 0"><joint name="j3"/><geom size=".1"/></body>'), "found 3 hinge joint(s)"),
    (dict(extra='<body pos="0 2 0"><joint type="ball"/><geom size=".1"/></body>'), "is a ball joint"),
    (dict(more='<equality><joint joint1="j1" joint2="j2"/></equality>'), "equality constraints"),
    (dict(g1='fluidshape="ellipsoid"', more='<option density="1.2"/>'), "fluid forces"),
    (dict(more='<option><flag actuation="disable"/></option>'), "actuation disabled"),
    # a geom of the arm against one of the world (a link and its parent body are filtered by MuJoCo)
    (dict(g1='contype="1"', extra='<geom size=".1" pos="0 3 0"/>'), "can collide"),
])
def test_structures_outside_the_family_are_refused(change, reason):
    fields = dict(a1="0 0 1", a2="0 0 1", g1="", m2="j2", extra="", more="") | change
    assert reason in _refusal(mujoco.MjModel.from_xml_string(ARM.format(**fields)))


# --- the arm controllers run on the reacher -----------------------------------------------------------
ARM_CONTROLLERS = {
    **{f"smc_{kind}": lambda plant, kind=kind: ArmSMC(plant, 0.01, 40, 3, 5.0, 70, 1.0, kind)
       for kind in ("printed", "zero", "nominal_model", "half_model")},
    "afsmc": lambda plant: AFSMC(plant, 0.01, 40, 3, 1.0, 20.0, None, AFSMCRates(), AFSMCInitial()),
    "vsc": lambda plant: VSC(plant, 0.01, 10, 0.2, 30, 20, 35),
    "fbsa_vsc": lambda plant: FBSAVSC(plant, 0.01, 10, 0.2, 30, 10, 20),
    "computed_torque_pd": lambda plant: ComputedTorquePD(plant, 0.01, 100.0, 20.0),
}


@pytest.mark.parametrize("name", ARM_CONTROLLERS)
def test_every_arm_controller_computes_the_arms_two_torques_on_the_reacher(reacher, name):
    """The target's joints are in MuJoCo's vectors, not in the controllers' model (one batch of three)."""
    _, plant = reacher
    controller = ARM_CONTROLLERS[name](plant)
    controller.reset((3,))
    x = np.array([[0.1, -0.2, 0.3, 0.4], [1.0, 2.0, -1.0, 0.5], [-2.0, 0.7, 0.0, -3.0]])
    goal = ReferenceSample(np.array([0.5, -0.8]), np.zeros(2), np.zeros(2))
    u = controller.compute(0.0, x, goal)
    assert u.shape == (3, 2) and np.all(np.isfinite(u))
    if name == "smc_nominal_model":  # f_hat is the arm's own bias (C x' + G), not the MuJoCo-wide one
        zero = ARM_CONTROLLERS["smc_zero"](plant)
        zero.reset((3,))
        np.testing.assert_allclose(u - zero.compute(0.0, x, goal), plant.joint_space_model(x)[1], rtol=0, atol=1e-12)


def test_the_model_based_vsc_steers_the_reacher_in_mujoco(reacher):
    """The VSC takes the arm's own (M, bias) (``joint_space_model``); its torques reach ctrl as the engine
    writes them, ``u / gear``."""
    model, plant = reacher
    data = mujoco.MjData(model)
    controller = VSC(plant, model.opt.timestep, 10, 0.2, 30, 20, 35)
    controller.reset()
    goal = ReferenceSample(np.array([0.5, -0.8]), np.zeros(2), np.zeros(2))
    for step in range(300):
        u = controller.compute(step * model.opt.timestep, plant.observe(data.qpos, data.qvel), goal)
        data.ctrl[:] = u / plant.actuator_gear
        mujoco.mj_step(model, data)
    assert np.all(np.abs(data.qpos[:2] - goal.value) < 0.02)
    np.testing.assert_array_equal(data.qpos[2:], model.qpos0[2:])  # the target never moved


@pytest.fixture(scope="module")
def reacher_scenario(tmp_path_factory):
    """A VSC scenario on Gymnasium's reacher file: its plant is the family's, found by structure."""
    model_file = _package_file("gymnasium", "envs", "mujoco", "assets", "reacher.xml")
    scenario = tmp_path_factory.mktemp("reacher") / "reacher.yaml"
    scenario.write_text(f"""name: reacher_vsc
plant: {{model: {model_file}}}
controller: {{type: vsc, slope: 10, boundary_layer: 0.2, K1: 30, K2: 20, K3: 35}}
initial_state: [0, 0, 0, 0]
reference: {{x1: {{type: constant, value: 0.5}}, x2: {{type: constant, value: -0.8}}}}
disturbances:
  - {{type: acceleration, d: {{d1: "2*sin(3*t)"}}}}
  - {{type: joint_torque, name: load, torque: {{joint1: "0.5*sin(t)"}}}}
  - {{type: input_load, name: extra, input: {{tau2: "0.1"}}}}
simulation: {{duration: 1.5, timestep: 0.01, integrator: RK4}}
""")
    return scenario


def test_a_scenario_on_the_reacher_runs_through_the_engine(reacher, reacher_scenario):
    """MuJoCo-wide vectors end to end: reset, observe, and every kind of disturbance on the arm's dofs."""
    from fuzzy_sm.api import simulate

    run = simulate(reacher_scenario)
    assert type(run.setup.plant) is PlanarArm
    assert run.status == "ok" and run.qpos.shape[-1] == 4
    np.testing.assert_array_equal(run.qpos[:, 2:], np.broadcast_to(reacher[0].qpos0[2:], (len(run.t), 2)))
    assert np.all(np.abs(run.x[-1, :2] - [0.5, -0.8]) < 0.02)


@pytest.mark.slow  # a sweep and two single runs (~3 s)
def test_a_sweep_over_the_reacher_batches_and_each_member_is_its_single_run(reacher_scenario, tmp_path):
    from fuzzy_sm.api import load, simulate, sweep

    result = sweep(reacher_scenario, vary={"plant.link2_mass": "values(0.02,0.08)"}, out=tmp_path / "sweep")
    assert [row["engine"] for row in result.rows] == ["batch", "batch"]
    for row in result.rows:
        alone = simulate(load(reacher_scenario).replace({"plant.link2_mass": float(row["plant.link2_mass"])}))
        assert float(row["outputs.x1.iae"]) == alone.metrics["outputs"]["x1"]["iae"]
        assert float(row["control.isv"]) == alone.metrics["control"]["isv"]


def test_a_batch_member_gets_the_bits_it_gets_alone(random_arms):
    from fuzzy_sm.engine.batch import stack

    model, plant = random_arms[1]
    heavier = mujoco.MjModel.from_xml_string(random_arm(np.random.default_rng(7), passenger_first=True, tilted=True))
    other = identify_planar_arm(heavier)
    merged = stack([plant, other], "plant")
    rng = np.random.default_rng(3)
    qpos, qvel = rng.uniform(-1, 1, (2, model.nq)), rng.uniform(-5, 5, (2, model.nv))
    for i, alone in enumerate((plant, other)):
        np.testing.assert_array_equal(merged.mass_matrix(qpos)[i], alone.mass_matrix(qpos[i]))
        np.testing.assert_array_equal(merged.bias_force(qpos, qvel)[i], alone.bias_force(qpos[i], qvel[i]))
        np.testing.assert_array_equal(merged.joint_passive_force(qpos, qvel)[i],
                                      alone.joint_passive_force(qpos[i], qvel[i]))


def test_validate_checks_the_reacher_and_refuses_the_acrobot_in_one_line(capsys):
    from fuzzy_sm.cli import main  # in this process: the command's code, without a second interpreter's start

    reacher = _package_file("gymnasium", "envs", "mujoco", "assets", "reacher.xml")
    assert main(["validate", str(reacher), "--samples", "200"]) == 0
    out = capsys.readouterr().out
    assert "PlanarArm" in out and "FAIL" not in out and "planar arm: shoulder 'joint0' -> elbow 'joint1'" in out
    assert main(["validate", str(_package_file("dm_control", "suite", "acrobot.xml"))]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "planar_arm: found 1 actuator(s)" in err
