"""Actuators as the model defines them: ``ctrl = u / gear``, MuJoCo's ctrlrange and forcerange clamps,
and the saturation metrics computed from them (docs/metrics.md §3.1)."""

from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from conftest import ROOT, SCENARIOS

from fuzzy_sm.metrics import METRICS
from fuzzy_sm.plants.actuators import Actuator, actuators_of
from fuzzy_sm.runner import input_actuators, metrics_document, saturation_note
from fuzzy_sm.scenario import build, load_scenario_text

MOTOR = 'gear="1" ctrllimited="false"'


def cartpole_copy(tmp_path: Path, motor: str, name: str = "cartpole_limited.xml") -> Path:
    """The bundled cart-pole with its motor's attributes replaced by ``motor``."""
    text = (ROOT / "models" / "cartpole.xml").read_text()
    assert MOTOR in text
    path = tmp_path / name
    path.write_text(text.replace(MOTOR, motor))
    return path


def lqr_setup(tmp_path: Path, model: Path, duration: float = 0.5):
    """The bundled cart-pole LQR scenario on ``model``, for ``duration`` seconds, without outputs."""
    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["plant"]["model"] = str(model)
    data["simulation"]["duration"] = duration
    for key in ("expect", "paper", "sweep"):
        data.pop(key, None)
    return build(load_scenario_text(yaml.safe_dump(data), tmp_path / "scenario.yaml"))


def logged_joints(setup, log):
    """``(qpos, qvel)`` of every logged sample."""
    return setup.plant.joint_state(log.x)


def forward_forces(model: mujoco.MjModel, qpos, qvel, ctrl):
    """``(actuator_force, qfrc_actuator)`` MuJoCo computes for each row of ``ctrl`` at the states ``qpos, qvel``."""
    data = mujoco.MjData(model)
    forces, generalized = [], []
    for q, v, c in zip(qpos, qvel, ctrl, strict=True):
        data.qpos[:], data.qvel[:], data.ctrl[:] = q, v, c
        mujoco.mj_forward(model, data)
        forces.append(data.actuator_force.copy())
        generalized.append(data.qfrc_actuator.copy())
    return np.array(forces), np.array(generalized)


@pytest.fixture(scope="module")
def saturated_run(tmp_path_factory):
    """The cart-pole LQR on a copy of the model whose motor is limited to |ctrl| <= 2 N."""
    tmp_path = tmp_path_factory.mktemp("saturated")
    setup = lqr_setup(tmp_path, cartpole_copy(tmp_path, 'gear="1" ctrllimited="true" ctrlrange="-2 2"'))
    return setup, setup.loop.run()


def test_applied_force_equals_the_clipped_command(saturated_run):
    setup, result = saturated_run
    log = result.log
    u = log["u"]
    assert np.abs(u).max() > 2  # the controller asks for more than the motor gives
    # What MuJoCo applies in each control period: the logged state with the ctrl the loop wrote.
    forces, generalized = forward_forces(setup.model, *logged_joints(setup, log), u[:, None])
    assert np.array_equal(forces[:, 0], np.clip(u, -2, 2))
    assert np.array_equal(generalized[:, 0], np.clip(u, -2, 2))
    actuator, = input_actuators(setup)
    assert np.array_equal(actuator.applied(u), forces[:, 0])


def test_the_metrics_report_the_saturation(saturated_run):
    setup, result = saturated_run
    metrics = metrics_document(setup, result)
    u = result.log["u"]
    control = metrics["control"]
    assert control["saturated_fraction"] == pytest.approx(np.mean(np.abs(u) > 2), abs=0)
    assert control["saturated_fraction"] > 0
    assert control["max_applied"] == 2.0 and control["max_abs"] == pytest.approx(np.abs(u).max(), abs=0)
    assert metrics["actuators"] == {"u": {"gear": 1.0, "ctrlrange": [-2.0, 2.0]}}
    note = saturation_note(metrics, setup.plant.input_names)
    assert note.startswith("actuator saturation: u in ") and "applied 2" in note


def test_an_unlimited_model_has_no_saturation_metrics(tmp_path):
    setup = lqr_setup(tmp_path, ROOT / "models" / "cartpole.xml", duration=0.05)
    metrics = metrics_document(setup, setup.loop.run())
    assert "saturated_fraction" not in metrics["control"] and "max_applied" not in metrics["control"]
    assert "actuators" not in metrics and saturation_note(metrics, setup.plant.input_names) is None
    assert METRICS["saturated_fraction"].limited and METRICS["max_applied"].limited


def test_ctrl_is_u_over_gear(tmp_path):
    """A gear-10 motor limited to |ctrl| <= 2 applies the forces of a gear-1 motor limited to 20 N:
    the controller's u is a force, and the loop writes ctrl = u / gear."""
    runs = []
    for gear, limit in ((1, 20), (10, 2)):
        motor = f'gear="{gear}" ctrllimited="true" ctrlrange="-{limit} {limit}"'
        setup = lqr_setup(tmp_path, cartpole_copy(tmp_path, motor, f"gear{gear}.xml"), duration=0.3)
        runs.append((setup, setup.loop.run()))
    (one, first), (ten, second) = runs
    assert np.array_equal(ten.plant.actuator_gear, [10.0]) and np.array_equal(one.plant.actuator_gear, [1.0])
    assert 0 < metrics_document(ten, second)["control"]["saturated_fraction"] < 1
    # The same forces up to the rounding of (u / 10) * 10: the same trajectory to ~1e-12.
    np.testing.assert_allclose(second.log.qpos, first.log.qpos, rtol=0, atol=1e-9)
    forces, generalized = forward_forces(ten.model, *logged_joints(ten, second.log), second.log["u"][:, None] / 10)
    assert np.array_equal(forces[:, 0], np.clip(second.log["u"] / 10, -2, 2))
    actuator, = input_actuators(ten)
    assert np.array_equal(actuator.applied(second.log["u"]), generalized[:, 0])


ACTUATOR_XML = """
<mujoco>
  <worldbody>
    <body name="cart"><joint name="slider" type="slide" axis="1 0 0" {joint}/><geom size="0.1" mass="1"/>
      <body name="pole"><joint name="hinge" type="hinge" axis="0 1 0"/><geom size="0.1" pos="0 0 0.5" mass="0.1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="slider" {first}/>
    <motor joint="hinge" {second}/>
  </actuator>
</mujoco>
"""


@pytest.mark.parametrize("joint, first, second", [
    ("", 'gear="10" ctrllimited="true" ctrlrange="-1 1"', 'gear="-3"'),
    ("", 'gear="2" forcelimited="true" forcerange="-0.5 1.5"', 'gear="0.5" ctrllimited="true" ctrlrange="-4 1" '
                                                                'forcelimited="true" forcerange="-1 3"'),
    ('actuatorfrclimited="true" actuatorfrcrange="-3 2"', 'gear="5" ctrllimited="true" ctrlrange="-1 1"',
     'gear="-2" ctrllimited="true" ctrlrange="-1 1"'),
])
def test_the_clamps_are_mujocos(joint, first, second):
    """Actuator.applied gives MuJoCo's qfrc_actuator bit for bit, for any gear sign, ctrlrange,
    forcerange and joint actuatorfrcrange, over commands inside and outside the ranges."""
    model = mujoco.MjModel.from_xml_string(ACTUATOR_XML.format(joint=joint, first=first, second=second))
    actuators = actuators_of(model)
    rng = np.random.default_rng(7)
    u = rng.uniform(-30, 30, (300, 2))
    u[:5] = 0.0
    ctrl = u / np.array([a.gear for a in actuators])
    _, generalized = forward_forces(model, np.zeros((300, 2)), np.zeros((300, 2)), ctrl)
    applied = np.stack([a.applied(u[:, i]) for i, a in enumerate(actuators)], axis=-1)
    assert np.array_equal(applied, generalized)
    saturated = np.stack([a.saturated(u[:, i]) for i, a in enumerate(actuators)], axis=-1)
    unclamped = np.abs(generalized - u) <= 1e-12 * np.abs(u)
    assert np.array_equal(saturated[:, 0], ~unclamped[:, 0])
    assert actuators[0].limited and saturated[:, 0].any() and not saturated[:5].any()


def test_clampctrl_disabled_clamps_nothing():
    xml = ACTUATOR_XML.format(joint="", first='ctrllimited="true" ctrlrange="-1 1"', second="")
    xml = xml.replace("<mujoco>", '<mujoco><option><flag clampctrl="disable"/></option>')
    model = mujoco.MjModel.from_xml_string(xml)
    first = actuators_of(model)[0]
    assert not first.limited and first.applied(np.array([5.0]))[0] == 5.0


def test_an_actuator_that_is_not_a_motor_has_no_saturation_model():
    xml = ACTUATOR_XML.format(joint="", first="", second="").replace(
        '<motor joint="hinge" />', '<position joint="hinge" kp="10"/>')
    assert actuators_of(mujoco.MjModel.from_xml_string(xml)) is None
    assert Actuator("a", 1.0, 1.0).applied(np.array([3.0]))[0] == 3.0


def test_validate_holds_on_a_limited_model(tmp_path):
    """The analytic model gets the force MuJoCo's clamps leave of u, so a limited copy still validates."""
    from fuzzy_sm.plants import CartPole
    from fuzzy_sm.plants.validation import cross_check

    path = cartpole_copy(tmp_path, 'gear="4" ctrllimited="true" ctrlrange="-2 2" forcelimited="true" '
                                   'forcerange="-1.5 1"')
    model = mujoco.MjModel.from_xml_path(str(path))
    plant = CartPole.from_model(model)
    assert plant.validation_ranges["ctrl"] > 8  # the samples reach past every clamp
    for check in cross_check(model, plant, samples=200):
        assert check.passed, check


def test_run_prints_the_saturation_and_compare_shows_it(saturated_run, tmp_path, capsys):
    from fuzzy_sm.cli import main
    from fuzzy_sm.compare import metric_rows

    setup, result = saturated_run
    path = tmp_path / "limited.yaml"
    path.write_text(setup.scenario.text)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-video"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("actuator saturation")]
    assert lines == [saturation_note(metrics_document(setup, result), ("u",))]
    limited = metrics_document(setup, result)
    unlimited = {**limited, "control": {k: v for k, v in limited["control"].items()
                                        if k not in ("saturated_fraction", "max_applied")}}
    rows = {"in saturation (fraction of periods)", "max |applied force|"}
    assert rows <= {row.label for row in metric_rows([limited])}
    assert not rows & {row.label for row in metric_rows([unlimited])}
