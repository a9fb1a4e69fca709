"""Paper 004 on its own robot: VSC and FBSA-VSC on the continuum robot (docs/models/continuum3.md).

The closed loops take ~15 s each: the full runs are slow tests; the default suite
runs short ones (the input wrenches in the single and the batch engine, the noise load).
"""

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS, readme_table

from fuzzy_sm.compare import compare
from fuzzy_sm.engine.batch import run_batch
from fuzzy_sm.plants import continuum_equations as eq
from fuzzy_sm.scenario import LoadedScenario, Scenario, build, load_scenario
from fuzzy_sm.sweep import variant

NAMES = ("continuum_vsc", "continuum_fbsa_vsc", "continuum_vsc_noiseless", "continuum_fbsa_vsc_noiseless")
JOINTS = ("s1", "s2", "s3", "theta1", "theta2", "theta3")
TARGET = np.array([0.35, 0.33, 0.32, 0.3, -0.2, 0.25])


def short(name, overrides=({},), duration=0.05):
    raw = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    raw["simulation"]["duration"] = duration
    raw.pop("expect", None)
    out = []
    for changes in overrides:
        data = variant(raw, changes, raw.get("seed", 0))
        out.append(LoadedScenario(Scenario.model_validate(data), SCENARIOS / f"{name}.yaml", yaml.safe_dump(data)))
    return out


def test_a_batch_member_equals_the_same_run_alone_bit_for_bit():
    loaded = short("continuum_vsc_noiseless", [{}, {"controller.K1": 8.0}])
    batched = run_batch([build(s).loop for s in loaded], nthread=2)
    for scenario, member in zip(loaded, batched):
        alone = build(scenario).loop.run()
        assert member.status == alone.status == "ok"
        assert np.array_equal(member.log.x, alone.log.x) and np.array_equal(member.log.u, alone.log.u)
    assert not np.array_equal(batched[0].log.u, batched[1].log.u)


def test_the_vsc_sends_f_coeff_inverse_of_its_generalized_force():
    (loaded,) = short("continuum_vsc_noiseless", duration=0.1)
    setup = build(loaded)
    result = setup.loop.run()
    x, u = result.log.x, result.log.u
    assert result.status == "ok" and np.all(np.isfinite(x))
    assert 0.3 < x[-1, 0] < 0.36  # s1 starts 5 cm short of its target and moves toward it
    # at t = 0 (rest, e = q0 - q*, no integral yet): Q = h_hat(q0, 0) - K1 sat(S/phi) - K2 S with S = lambda e
    model = setup.loop.controller.plant  # the controller's own, 20 % light
    assert model.constants.masses == pytest.approx((0.48, 0.32, 0.16), abs=1e-12)
    _, h = model.joint_space_model(x[0])
    S = 10.0 * (x[0, :6] - TARGET)
    Q = h - 5.0 * np.clip(S / 0.2, -1, 1) - 20.0 * S
    F = eq.input_matrix(model.constants, x[0, :6])
    assert np.max(np.abs(F @ u[0] - Q)) < 1e-12


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    scenarios = [load_scenario(SCENARIOS / f"{name}.yaml") for name in NAMES]
    comparison = compare(scenarios, tmp_path_factory.mktemp("continuum"), jobs=2)
    return {r.setup.scenario.name: r for r in comparison.results}


@pytest.mark.slow  # four 3 s runs of the continuum robot
def test_both_controllers_are_bounded_and_settle_without_noise(runs):
    for name in ("continuum_vsc_noiseless", "continuum_fbsa_vsc_noiseless"):
        result = runs[name]
        assert result.status == "ok"
        final = np.array([result.log[joint][-1] for joint in JOINTS])
        assert np.max(np.abs(final - TARGET)) < 1e-2, name
        assert max(result.metrics["outputs"][j]["late_max_error"] for j in JOINTS) < 1e-2


@pytest.mark.slow  # four 3 s runs of the continuum robot
def test_both_stay_bounded_under_the_noise_load(runs):
    for name in ("continuum_vsc", "continuum_fbsa_vsc"):
        result = runs[name]
        assert result.status == "ok"
        assert max(result.metrics["outputs"][j]["late_max_error"] for j in JOINTS) < 0.05
        assert result.log["noise_u1"].std() > 0.1  # the load really acted


@pytest.mark.slow  # four 3 s runs of the continuum robot
def test_noise_is_40_percent_of_the_rms_of_u_less_its_final_value(runs):
    reference = runs["continuum_vsc_noiseless"].log
    setup = build(load_scenario(SCENARIOS / "continuum_vsc.yaml"))
    (load,) = setup.loop.disturbances.loads
    for index in range(6):
        u = reference[f"u{index + 1}"]
        assert load.channels[index].std == pytest.approx(0.4 * np.sqrt(np.mean((u - u[-1]) ** 2)), rel=1e-12)
        assert load.channels[index].period == pytest.approx(0.01)


@pytest.mark.slow  # four 3 s runs of the continuum robot
def test_readme_continuum_table(runs, root):
    rows = readme_table(root, "overshoot s1", page="docs/results.md")
    for joint in JOINTS:
        assert rows[f"overshoot {joint}"][1:] == [f"{runs[n].metrics['outputs'][joint]['overshoot']:.3g} %"
                                                 for n in NAMES], joint
    assert rows["final max \\|e\\|"][1:] == [
        f"{np.max(np.abs(np.array([runs[n].log[j][-1] for j in JOINTS]) - TARGET)):.2g}" for n in NAMES]


def test_an_input_load_on_a_motor_plant_is_the_same_force_as_a_joint_torque():
    """Where the inputs are MJCF motors (the cart-pole, gear 1), a load on u is a force on the slider."""
    runs = []
    for load in ({"type": "input_load", "input": {"u": "0.5*sin(10*t)"}},
                 {"type": "joint_torque", "torque": {"slider": "0.5*sin(10*t)"}}):
        raw = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
        raw["simulation"]["duration"] = 0.2
        raw.pop("expect", None)
        raw["disturbances"] = [load]
        loaded = LoadedScenario(Scenario.model_validate(raw), SCENARIOS / "cartpole_lqr.yaml", yaml.safe_dump(raw))
        runs.append(build(loaded).loop.run())
    assert runs[0].status == runs[1].status == "ok"
    assert np.max(np.abs(runs[0].log.x - runs[1].log.x)) < 1e-12
    assert np.array_equal(runs[0].log["load1_u"], runs[1].log["torque1_slider"])
