"""Plant families identified by structure: the cart with an n-link pendulum (docs/models/families.md).

The family plant is cross-checked against MuJoCo on every model it accepts (dm_control's and
Gymnasium's cart models, the bundled ones, and a deliberately awkward three-link chain), agrees
with the bundled plants on the bundled models, and applies the papers' conventions whatever the
file's axis signs and zero angles.
"""

import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest

from fuzzy_sm.plants import CartPole, DoublePendulumCart, ModelStructureError, analytic_plant, load
from fuzzy_sm.plants.families import identify
from fuzzy_sm.plants.families.cart_pendulum import CartPendulum
from fuzzy_sm.plants.validation import cross_check, scaled_error
from fuzzy_sm.registry import FAMILIES

dm_control = pytest.importorskip("dm_control")
gymnasium = pytest.importorskip("gymnasium")
SUITE = Path(dm_control.__file__).parent / "suite"
GYM = Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets"
ROOT = Path(__file__).resolve().parents[1]


def dm_cartpole_xml(poles: int) -> bytes:
    from dm_control.suite import cartpole

    return cartpole._make_model(poles)


def compile_dm(poles: int) -> mujoco.MjModel:
    from dm_control.suite import common

    return mujoco.MjModel.from_xml_string(dm_cartpole_xml(poles).decode(), common.ASSETS)


#: Three links with everything the family allows: a tilted slide (its static base rotated), hinges of both
#: signs with a reference angle, centres of mass off the links' axes, a rotated body welded to a link,
#: inertia from geometry, damping, stiffness, armature, gravity with components in and out of the plane,
#: a <general> motor with gear and gain.
AWKWARD = """
<mujoco model="awkward_chain">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option gravity="0.7 0.3 -9.6"><flag contact="disable"/></option>
  <worldbody>
    <body name="base" pos="0 0 0.5" euler="0 0.3 0">
      <body name="cart" pos="0.1 0 0">
        <joint name="s" type="slide" axis="1 0 0" damping="0.3" armature="0.05" stiffness="2" springref="0.1"/>
        <geom type="box" size="0.2 0.1 0.05" mass="1.3"/>
        <body name="a" pos="0.05 0.02 0.1" euler="0 0.7 0">
          <joint name="h1" type="hinge" axis="0 -1 0" pos="0.01 0 0.02" damping="0.02" armature="0.01" ref="0.2"/>
          <geom type="capsule" fromto="0 0 0 0.1 0 0.5" size="0.03" density="800"/>
          <body name="a_weld" pos="0.1 0 0.5" euler="0.1 0 0.2">
            <geom type="box" size="0.05 0.04 0.03" mass="0.2"/>
          </body>
          <body name="b" pos="0.1 0 0.5">
            <joint name="h2" type="hinge" axis="0 1 0" stiffness="0.5" damping="0.01"/>
            <geom type="capsule" fromto="0 0 0 -0.05 0 0.4" size="0.02" mass="0.15"/>
            <body name="c" pos="-0.05 0 0.4" euler="0 3.0 0">
              <joint name="h3" type="hinge" axis="0 1 0" armature="0.002"/>
              <geom type="sphere" pos="0.03 0 0.2" size="0.04" mass="0.1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><general joint="s" gear="3" gainprm="2.5"/></actuator>
</mujoco>
"""


def simple_cart_pole(axis: str = "0 1 0", pole_to: str = "0 0 0.6", ref: float = 0.0, extra: str = "",
                     inner: str = "") -> str:
    """A plain cart-pole whose hinge sign, pole direction at qpos0 and hinge reference can be changed."""
    return f"""
<mujoco model="variant">
  <compiler angle="radian"/>
  <option gravity="0 0 -9.81"><flag contact="disable"/></option>
  <worldbody>
    <body name="cart"><joint name="slide" type="slide" axis="1 0 0"/><geom type="box" size=".1 .1 .1" mass="1"/>
      <body name="pole"><joint name="hinge" type="hinge" axis="{axis}" ref="{ref}"/>
        <geom type="capsule" fromto="0 0 0 {pole_to}" size="0.02" mass="0.2"/>{inner}</body>
      {extra}
    </body>
  </worldbody>
  <actuator><motor joint="slide" gear="2"/></actuator>
</mujoco>"""


@pytest.fixture(scope="module")
def foreign():
    """The foreign models the family must accept, compiled once."""
    return {
        "dm_control cartpole": mujoco.MjModel.from_xml_path(str(SUITE / "cartpole.xml")),
        "dm_control cartpole, 2 poles": compile_dm(2),
        "gymnasium inverted_pendulum": mujoco.MjModel.from_xml_path(str(GYM / "inverted_pendulum.xml")),
        "gymnasium inverted_double_pendulum": mujoco.MjModel.from_xml_path(str(GYM / "inverted_double_pendulum.xml")),
        "bundled cartpole": load("cartpole")[0],
        "bundled double_pendulum_cart": load("double_pendulum_cart")[0],
        "awkward three-link chain": mujoco.MjModel.from_xml_string(AWKWARD),
    }


NAMES = ["dm_control cartpole", "dm_control cartpole, 2 poles", "gymnasium inverted_pendulum",
         "gymnasium inverted_double_pendulum", "bundled cartpole", "bundled double_pendulum_cart",
         "awkward three-link chain"]
LINKS = dict(zip(NAMES, [1, 2, 1, 2, 1, 2, 3]))


@pytest.mark.parametrize("name", NAMES)
def test_the_family_equals_mujoco_on_every_model_it_accepts(foreign, name):
    model = foreign[name]
    plant = CartPendulum.from_model(model)
    assert plant.n == LINKS[name] and plant.n_states == 2 * LINKS[name] + 2
    checks = cross_check(model, plant, samples=300, seed=3)
    assert {c.key for c in checks} == {"paper", "lagrange", "mass", "bias", "disturbance", "applyft", "passive"}
    for check in checks:
        assert check.worst <= 1e-10, (name, check.key, check.worst)


def test_what_the_awkward_chain_carries_reaches_the_equations(foreign):
    plant = CartPendulum.from_model(foreign["awkward three-link chain"])
    assert np.all(plant.damping[:3]) and np.all(plant.armature[[0, 1, 3]]) and list(plant.stiffness) == [2, 0, 0.5, 0]
    assert list(plant.signs) == [1, -1, -1]  # against the first hinge's axis
    assert plant.actuator_gear == pytest.approx([7.5])  # gear 3 x gain 2.5: ctrl = u / 7.5
    assert plant.masses[0] > 0.2  # the welded box is part of link 1
    assert abs(plant.upright[2]) > 2  # link 3 points down at qpos0 (turned by 3 rad)


@pytest.mark.parametrize("name", NAMES[:4])
def test_validate_passes_on_the_installed_foreign_files(name, tmp_path, capsys):
    if name == "dm_control cartpole, 2 poles":  # written beside copies of the suite's include files
        shutil.copytree(SUITE / "common", tmp_path / "common")
        path = tmp_path / "cartpole_2_poles.xml"
        path.write_bytes(dm_cartpole_xml(2))
    else:
        path = {"dm_control cartpole": SUITE / "cartpole.xml",
                "gymnasium inverted_pendulum": GYM / "inverted_pendulum.xml",
                "gymnasium inverted_double_pendulum": GYM / "inverted_double_pendulum.xml"}[name]
    from fuzzy_sm.cli import main

    assert main(["validate", str(path), "--samples", "200"]) == 0  # in this process: the command's code, faster
    out = capsys.readouterr().out
    assert "CartPendulum" in out and f"cart + {LINKS[name]}-link pendulum" in out and "FAIL" not in out


def test_acrobot_is_refused_in_one_line(capsys):
    from fuzzy_sm.cli import main

    assert main(["validate", str(SUITE / "acrobot.xml")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "no slide joint (2 hinge joints)" in err and "needs one slide joint carrying a chain of hinges" in err


# --- the bundled models: still their own plants, and the family agrees with them -------------
def test_bundled_models_keep_their_named_plants(foreign):
    assert type(analytic_plant(foreign["bundled cartpole"])) is CartPole
    assert type(analytic_plant(foreign["bundled double_pendulum_cart"])) is DoublePendulumCart
    # Gymnasium's double pendulum is named "cartpole": the named plant refuses it, the family takes it.
    assert type(analytic_plant(foreign["gymnasium inverted_double_pendulum"])) is CartPendulum


def random_paper_states(n_states, count=300, seed=1):
    rng = np.random.default_rng(seed)
    return rng.uniform(-3, 3, (count, n_states)), rng.uniform(-20, 20, (count, 1))


def test_the_family_is_the_cartpole_plant_on_the_bundled_cartpole(foreign):
    model = foreign["bundled cartpole"]
    family, named = CartPendulum.from_model(model), CartPole.from_model(model)
    x, u = random_paper_states(4)
    qpos, qvel = named.joint_state(x)
    for a, b in zip(family.joint_state(x), (qpos, qvel)):
        assert scaled_error(a, b) <= 1e-12
    assert scaled_error(family.observe(qpos, qvel), x) <= 1e-12
    assert scaled_error(family.mass_matrix(qpos), named.mass_matrix(qpos)) <= 1e-12
    assert scaled_error(family.bias_force(qpos, qvel), named.bias_force(qpos, qvel)) <= 1e-12
    assert scaled_error(family.actuator_force(u), named.actuator_force(u)) <= 1e-12
    assert scaled_error(family.disturbance_to_qacc(x[:, :2]), named.disturbance_to_qacc(x[:, :2])) <= 1e-12
    for a, b in zip(family.control_affine(x), named.control_affine(x)):
        assert scaled_error(a, b) <= 1e-12
    assert scaled_error(family.state_derivative(x, u), named.state_derivative(x, u)) <= 1e-12
    assert family.subsystems == named.subsystems and family.output_names == named.output_names


def test_the_family_is_the_double_pendulum_plant_on_the_bundled_model(foreign):
    model = foreign["bundled double_pendulum_cart"]
    family, named = CartPendulum.from_model(model), DoublePendulumCart.from_model(model)
    x, u = random_paper_states(6)
    qpos, qvel = named.joint_state(x)
    for a, b in zip(family.joint_state(x), (qpos, qvel)):
        assert scaled_error(a, b) <= 1e-12
    assert scaled_error(family.observe(qpos, qvel), x) <= 1e-12
    assert scaled_error(family.mass_matrix(qpos), named.mass_matrix(qpos)) <= 1e-12
    assert scaled_error(family.bias_force(qpos, qvel), named.bias_force(qpos, qvel)) <= 1e-12
    assert scaled_error(family.disturbance_to_qacc(x[:, :3]), named.disturbance_to_qacc(x[:, :3])) <= 1e-12
    # The named plant's printed f, b are the point-mass form; its Lagrangian (tips' inertias kept) is MuJoCo's.
    free, forced = named.state_derivative(x, 0 * u), named.state_derivative(x, u)
    f, b = family.control_affine(x)
    assert scaled_error(f, free[:, 1::2]) <= 1e-12
    assert scaled_error(b * u, forced[:, 1::2] - free[:, 1::2]) <= 1e-12
    assert scaled_error(family.state_derivative(x, u), forced) <= 1e-12
    assert family.subsystems == named.subsystems and family.output_names == named.output_names


# --- conventions: the same physical state is the same paper state, whatever the file says ------
VARIANTS = {
    "hinge 0 1 0, pole up": simple_cart_pole("0 1 0", "0 0 0.6"),
    "hinge 0 -1 0, pole up": simple_cart_pole("0 -1 0", "0 0 0.6"),
    "hinge 0 1 0, pole down": simple_cart_pole("0 1 0", "0 0 -0.6"),
    "hinge 0 -1 0, pole along +x, ref 0.5": simple_cart_pole("0 -1 0", "0.6 0 0", ref=0.5),
}


@pytest.fixture(scope="module")
def variants():
    return {name: mujoco.MjModel.from_xml_string(xml) for name, xml in VARIANTS.items()}


def pole_tip_and_paper_acceleration(model, plant, x, u):
    """Where the pole's centre of mass is, and MuJoCo's paper accelerations, for paper state x."""
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = plant.joint_state(x)
    data.ctrl[:] = u / plant.actuator_gear  # the same force on the cart
    mujoco.mj_forward(model, data)
    paper_rates = plant.observe(data.qpos, data.qacc)  # the rates' slots hold the accelerations
    return data.xipos[2].copy(), paper_rates[1::2]


def test_paper_angles_mean_the_same_physical_pole_whatever_the_axis_and_zero(variants):
    rng = np.random.default_rng(5)
    plants = {name: CartPendulum.from_model(model) for name, model in variants.items()}
    for _ in range(50):
        x, force = rng.uniform(-2, 2, 4), rng.uniform(-10, 10)
        seen = [pole_tip_and_paper_acceleration(variants[name], plants[name], x, force) for name in VARIANTS]
        for tip, acceleration in seen[1:]:
            np.testing.assert_allclose(tip, seen[0][0], rtol=0, atol=1e-12)
            np.testing.assert_allclose(acceleration, seen[0][1], rtol=1e-10, atol=1e-10)
    # The cart-pole's convention (positive theta leans toward -x), at upright theta = 0.
    tip, _ = pole_tip_and_paper_acceleration(variants["hinge 0 1 0, pole down"], plants["hinge 0 1 0, pole down"],
                                             np.array([0.3, 0, 0, 0]), 0.0)
    assert tip[0] < 0 and tip[2] > 0


# --- what is refused, in one line ------------------------------------------------------------
REFUSED = {
    "acrobot": (None, "no slide joint (2 hinge joints); the cart-pendulum family needs one slide joint"),
    "two slides": (simple_cart_pole(extra='<body pos="0 0 1"><joint type="slide" axis="0 0 1"/>'
                                          '<geom size=".1" mass="1"/></body>'), "2 slide joints"),
    "slide across the plane": (simple_cart_pole(axis="0.3 1 0"), "not perpendicular to the hinge"),
    "hinges not parallel": (simple_cart_pole(inner='<body pos="0 0 .6"><joint type="hinge" axis="0 1 1"/>'
                                                   '<geom size=".05" mass=".1"/></body>'), "45 deg from parallel"),
    "branch": (simple_cart_pole(extra='<body><joint type="hinge" axis="0 1 0"/><geom size=".1" mass="1"/></body>'),
               "a branch, not a chain"),
    "no gravity in the plane": (simple_cart_pole().replace("0 0 -9.81", "0 -9.81 0"), "no component in the plane"),
    "colliding geoms": (simple_cart_pole().replace('<flag contact="disable"/>', "").replace(
        "<worldbody>", '<worldbody><geom name="floor" type="plane" size="5 5 .1" pos="0 0 -1"/>'), "'floor' and"),
}


@pytest.mark.parametrize("case", REFUSED)
def test_models_of_another_structure_are_refused_with_the_reason(case):
    xml, reason = REFUSED[case]
    model = mujoco.MjModel.from_xml_path(str(SUITE / "acrobot.xml")) if xml is None \
        else mujoco.MjModel.from_xml_string(xml)
    with pytest.raises(ModelStructureError, match=reason.replace("(", r"\(").replace(")", r"\)")) as err:
        identify(model)
    assert "\n" not in str(err.value)


def test_contacts_mujoco_filters_out_do_not_refuse_a_model():
    # Contacts on, but the only geoms are the cart's and the pole's: a body and its parent never collide.
    plant = identify(mujoco.MjModel.from_xml_string(simple_cart_pole().replace('<flag contact="disable"/>', "")))
    assert isinstance(plant, CartPendulum)


def test_the_family_is_registered_in_one_line():
    assert "cart_pendulum" in FAMILIES and FAMILIES.entry("cart_pendulum").module.endswith("cart_pendulum")


# --- the existing controllers run on a family plant ------------------------------------------
@pytest.mark.parametrize("scenario, model, initial", [
    ("cartpole_hfsmc", SUITE / "cartpole.xml", [-np.pi / 6, 0, 0, 0]),
    ("dip_smc", GYM / "inverted_double_pendulum.xml", [15 * np.pi / 180, 0, 2.5 * np.pi / 180, 0, 0, 0])])
def test_bundled_controllers_run_on_foreign_models(scenario, model, initial):
    import fuzzy_sm

    loaded = fuzzy_sm.load(scenario)
    changed = loaded.replace({"plant.model": str(model), "simulation.duration": 0.05,
                              "outputs.video.enabled": False, "outputs.video.camera": None})
    run = fuzzy_sm.simulate(changed)
    assert run.metrics["status"] == "ok" and np.isfinite(run.x).all()
    # The paper state reaches MuJoCo and comes back through the family's mapping unchanged.
    np.testing.assert_allclose(run.x[0], initial, rtol=0, atol=1e-12)


@pytest.mark.slow
def test_readme_figures_of_the_standard_models_are_what_validate_prints(foreign):
    """Exactly where MuJoCo, numpy and dm-control are the lock's versions (docs/validation.md was printed from it), else
    within a factor of 10 and under the tolerance: rounding-level figures (docs/dependencies.md)."""
    from conftest import installed_as_locked, readme_table, same_rounding_figure

    exact = installed_as_locked("mujoco", "numpy", "dm-control", "gymnasium")
    rows = readme_table(ROOT, "qacc vs f + b u", page="docs/validation.md")
    for column, name in enumerate(NAMES[:4]):
        model = foreign[name]
        for check in cross_check(model, CartPendulum.from_model(model), samples=2000, seed=0):
            figure, shown = f"{check.worst:.1e}", rows[check.name][column]
            assert shown == figure if exact else same_rounding_figure(shown, figure, check.tolerance), (
                name, check.name, shown, figure)
            assert rows[check.name][4] == f"{check.tolerance:.0e}"


def test_a_batch_row_gets_the_bits_of_a_single_state(foreign):
    plant = CartPendulum.from_model(foreign["awkward three-link chain"])
    x, u = random_paper_states(plant.n_states, count=64, seed=9)
    qpos, qvel = plant.joint_state(x)
    batched = (plant.mass_matrix(qpos), plant.bias_force(qpos, qvel), *plant.control_affine(x),
               plant.state_derivative(x, u), plant.disturbance_to_qacc(x[:, :4]), plant.observe(qpos, qvel))
    for i in (0, 17, 63):
        alone = (plant.mass_matrix(qpos[i]), plant.bias_force(qpos[i], qvel[i]), *plant.control_affine(x[i]),
                 plant.state_derivative(x[i], u[i]), plant.disturbance_to_qacc(x[i, :4]),
                 plant.observe(qpos[i], qvel[i]))
        for many, one in zip(batched, alone):
            assert np.array_equal(many[i], one)


@pytest.mark.parametrize("name", NAMES[:6])
def test_the_upright_found_is_an_equilibrium_of_the_pendulum(foreign, name):
    # Upright and at rest, with the force that holds the cart still (zero where gravity is across the slide;
    # Gymnasium's double pendulum has gravity 1e-5 along it), nothing accelerates.
    plant = CartPendulum.from_model(foreign[name])
    f, b = plant.control_affine(np.zeros(plant.n_states))
    hold = -f[-1] / b[-1]
    np.testing.assert_allclose(f + b * hold, 0.0, rtol=0, atol=1e-12)
    total_mass = plant.cart_mass + plant.masses.sum()  # the force holds the whole chain against gravity's pull
    assert hold == pytest.approx(-total_mass * plant.gravity_vector[0], rel=1e-9, abs=1e-15)
    x = np.zeros(plant.n_states)
    x[0] = 0.1  # leaning: the first link falls further the way it leans
    assert plant.control_affine(x)[0][0] > 0


def test_named_parameters_edit_the_model_a_family_plant_reads():
    model, plant, _ = load(str(SUITE / "cartpole.xml"), parameters={"cart_mass": 2.5, "gravity": 3.0})
    assert isinstance(plant, CartPendulum) and plant.cart_mass == 2.5 and plant.gravity == pytest.approx(3.0)
    assert max(c.worst for c in cross_check(model, plant, samples=100)) <= 1e-10


def test_two_links_mean_the_same_pose_whatever_the_second_hinge_says():
    # dm_control's two poles, and a copy whose second hinge turns the other way and starts bent by 0.4 rad.
    from dm_control.suite import common

    xml = dm_cartpole_xml(2).decode()
    flipped = xml.replace('<joint name="hinge_2"/>', '<joint name="hinge_2" axis="0 -1 0" ref="0.4"/>')
    assert flipped != xml
    models = [mujoco.MjModel.from_xml_string(text, common.ASSETS) for text in (xml, flipped)]
    plants = [CartPendulum.from_model(model) for model in models]
    rng = np.random.default_rng(11)
    for _ in range(30):
        x, force = rng.uniform(-2, 2, 6), rng.uniform(-5, 5)
        seen = []
        for model, plant in zip(models, plants):
            data = mujoco.MjData(model)
            data.qpos[:], data.qvel[:] = plant.joint_state(x)
            data.ctrl[:] = force / plant.actuator_gear
            mujoco.mj_forward(model, data)
            accelerations = plant.observe(data.qpos, data.qacc)  # the rates' slots hold the accelerations
            seen.append((data.xipos[2:4].copy(), accelerations[1::2]))
        np.testing.assert_allclose(seen[1][0], seen[0][0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(seen[1][1], seen[0][1], rtol=1e-10, atol=1e-10)
