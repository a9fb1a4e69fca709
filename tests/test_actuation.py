"""The scenario's ``actuators:`` section (docs/bench.md, "Actuators"): dead zone, saturation, rate limit and
MuJoCo's own first-order lag between the commanded u and the plant, the log's ``u_applied``, and the
chattering and saturation metrics on the applied force."""

import math

import mujoco
import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

from fuzzy_sm import compiled
from fuzzy_sm.engine import core
from fuzzy_sm.engine.batch import batch_engine
from fuzzy_sm.engine.recording import MetricsRecorder
from fuzzy_sm.log import Log
from fuzzy_sm.metrics import compute, high_frequency_fraction
from fuzzy_sm.scenario import LoadedScenario, Scenario, ScenarioError, build
from fuzzy_sm.sim.actuation import Actuation

KNOBS = {"saturation": 40, "rate_limit": 4000, "lag": 0.004, "dead_zone": 0.5}


def loaded(name="cartpole_lqr", duration=0.3, actuators=None, control_period=None, integrator=None, **changes):
    """A bundled scenario, shortened, without its disturbances (a replay then needs only the commands)."""
    raw = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    raw["simulation"]["duration"] = duration
    raw["disturbances"] = []
    raw.pop("expect", None)
    if control_period is not None:
        raw["simulation"]["control_period"] = control_period
    if integrator is not None:
        raw["simulation"]["integrator"] = integrator
    if actuators is not None:
        raw["actuators"] = actuators
    raw.update(changes)
    return LoadedScenario(Scenario.model_validate(raw), SCENARIOS / f"{name}.yaml", yaml.safe_dump(raw))


def run(scenario):
    setup = build(scenario)
    return setup, setup.loop.run()


def commands(setup, u: np.ndarray) -> np.ndarray:
    """The commands the actuator held, period by period, from the logged commanded u ``(n, n_u)``."""
    actuation = setup.loop.actuation
    actuation.reset(())
    return np.array([actuation.apply(row).copy() for row in u])


def replay(setup, result):
    """The run's commands replayed on a fresh MjData: ``(gear x actuator_force at each period's start, qpos)``.

    ``mj_forward`` at the start of each period gives MuJoCo's actuator force of the period's first step
    (under every integrator; ``mj_step`` recomputes the same forward pass)."""
    model, plant, loop = setup.loop.model, setup.plant, setup.loop
    data = mujoco.MjData(model)
    qpos, qvel = plant.joint_state(loop.initial_state)
    data.qpos[:], data.qvel[:] = qpos, qvel
    held = commands(setup, result.log.u)
    forces, positions = [], []
    for command in held:
        data.ctrl[:] = command / np.asarray(plant.actuator_gear, dtype=float)
        mujoco.mj_forward(model, data)
        forces.append(model.actuator_gear[:, 0] * data.actuator_force)
        positions.append(data.qpos.copy())
        for _ in range(loop.substeps):
            mujoco.mj_step(model, data)
    return np.array(forces), np.array(positions)


# ---------------------------------------------------------------- the laws, exactly


def test_the_dead_zone_law_is_exact():
    actuation = Actuation(1, dead=[1.0])
    u = np.array([[-3.0], [-1.0], [-0.5], [0.0], [0.5], [1.0], [1.25], [3.0]])
    np.testing.assert_array_equal(actuation.apply(u)[:, 0], [-2.0, 0, 0, 0, 0, 0, 0.25, 2.0])


def test_the_rate_limit_starts_at_rest_and_moves_at_most_r_t_per_period():
    actuation = Actuation(2, rate=[10.0, math.inf], control_period=0.01)  # 0.1 per period on input 0 only
    actuation.reset(())
    out = [actuation.apply(np.array([1.0, 5.0])).copy() for _ in range(12)]
    np.testing.assert_allclose([o[0] for o in out], [0.1 * (k + 1) for k in range(10)] + [1.0, 1.0], rtol=1e-12)
    assert all(o[1] == 5.0 for o in out)  # the input without a limit passes unchanged, bit for bit


# ---------------------------------------------------------------- in a run, against MuJoCo


def test_saturation_dead_zone_and_rate_limit_reach_mujoco_as_stated():
    setup, result = run(loaded(actuators={"saturation": 40, "rate_limit": 4000, "dead_zone": 0.5}))
    assert result.status == "ok"
    u, applied = result.log.u[:, 0], result.log.u_applied[:, 0]
    assert np.abs(u).max() > 40 and np.abs(applied).max() == 40.0  # LQR asks ~100 N at the start
    steps = np.abs(np.diff(np.concatenate([[0.0], applied])))
    assert steps.max() <= 4000 * 0.001 * (1 + 1e-12) and steps.max() == pytest.approx(4.0)
    expected, previous = [], 0.0  # the laws of docs/bench.md, written out one period at a time
    for value in u:
        value = value - 0.5 if value > 0.5 else value + 0.5 if value < -0.5 else 0.0
        value = min(max(value, -40.0), 40.0)
        previous = previous + min(max(value - previous, -4000 * 0.001), 4000 * 0.001)
        expected.append(previous)
    np.testing.assert_array_equal(commands(setup, result.log.u)[:, 0], expected)
    np.testing.assert_array_equal(applied, expected)  # gear 1 and no clamps of the model: the command itself
    forces, positions = replay(setup, result)
    np.testing.assert_array_equal(applied, forces[:, 0])  # u_applied is MuJoCo's gear x actuator_force
    np.testing.assert_array_equal(result.log.qpos, positions)  # and the run is that replay


@pytest.mark.parametrize("integrator, tolerance", [("Euler", 1e-12), ("implicit", 1e-12), ("implicitfast", 1e-12),
                                                    ("RK4", 1e-7)])
def test_the_lag_is_mujocos_first_order_filter_and_follows_the_exact_response(integrator, tolerance):
    tau, period = 0.02, 0.005  # five physics steps a period: the response within the period counts
    setup, result = run(loaded(actuators={"lag": tau}, control_period=period, integrator=integrator))
    assert setup.model.na == 1 and result.status == "ok"
    command, applied = result.log.u[:, 0], result.log.u_applied[:, 0]
    # The exact response of tau a' = c - a to the held commands, sampled at the periods' starts.
    decay = math.exp(-period / tau)
    exact = np.zeros_like(applied)
    for k in range(1, len(exact)):
        exact[k] = command[k - 1] + (exact[k - 1] - command[k - 1]) * decay
    assert applied[0] == 0.0  # the activation starts at rest (reset)
    np.testing.assert_allclose(applied, exact, rtol=0, atol=tolerance * np.abs(command).max())
    forces, positions = replay(setup, result)
    np.testing.assert_array_equal(applied, forces[:, 0])
    np.testing.assert_array_equal(result.log.qpos, positions)


def test_a_lagged_run_restarts_its_activation():
    setup = build(loaded(actuators={"lag": 0.01, "rate_limit": 3000}))
    first, second = setup.loop.run(), setup.loop.run()
    for group in ("x", "u", "u_applied"):
        np.testing.assert_array_equal(getattr(first.log, group), getattr(second.log, group))


def test_saturation_model_takes_the_models_ctrlrange_times_gear():
    setup, result = run(loaded("std_gym_inverted_double_pendulum_lqr", duration=0.5,
                               actuators={"saturation": "model"}))
    assert setup.loop.actuation.high.tolist() == [500.0] and setup.loop.actuation.low.tolist() == [-500.0]
    assert np.abs(result.log.u_applied).max() <= 500.0


def test_every_knob_off_is_the_run_without_the_section_bit_for_bit():
    _, plain = run(loaded())
    _, empty = run(loaded(actuators={}))
    assert plain.log.u_applied.shape == (300, 0) and empty.log.u_applied.shape == (300, 1)
    for group in ("x", "u", "qpos"):
        np.testing.assert_array_equal(getattr(plain.log, group), getattr(empty.log, group))
    np.testing.assert_array_equal(empty.log.u_applied, empty.log.u)  # gear 1, no clamps: what was commanded


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize("actuators, where, said", [
    ({"saturation": "model"}, "actuators.saturation", "no ctrlrange or forcerange"),
    ({"lag": -0.01}, "actuators.lag", "expected a positive number"),
    ({"dead_zone": -1}, "actuators.dead_zone", "expected a number >= 0"),
    ({"rate_limit": {"tau9": 3}}, "actuators.rate_limit.tau9", "not an input of the plant; expected all or one of: u"),
    ({"saturation": "lots"}, "actuators.saturation", "lots"),
    ({"jitter": 1}, "actuators.jitter", ""),
])
def test_a_bad_actuators_section_is_one_line_naming_the_field(actuators, where, said, tmp_path):
    from fuzzy_sm.scenario import load_scenario

    raw = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    raw["actuators"] = actuators
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as err:
        build(load_scenario(path))
    line = str(err.value)
    assert "\n" not in line and line.startswith(f"{path}: {where}") and said in line, line


def test_the_continuum_robot_refuses_a_lag():
    with pytest.raises(ScenarioError, match="actuators.lag: the plant's inputs are not the model's motors"):
        build(loaded("continuum_vsc", actuators={"lag": 0.01}))


# ---------------------------------------------------------------- batches and the compiled path


def test_a_batch_member_is_the_run_alone_bit_for_bit():
    variants = [loaded(actuators={**KNOBS, "rate_limit": r, "lag": tau}) for r, tau in ((4000, 0.004), (2000, 0.01))]
    setups = [build(v) for v in variants]
    engine = batch_engine([s.loop for s in setups])
    recorder = MetricsRecorder(2, engine.n_control, engine.plant, engine.controller, applied=True)
    together = engine.run(recorder)
    for variant, member in zip(variants, together, strict=True):
        _, alone = run(variant)
        for group in ("x", "u", "u_applied"):
            np.testing.assert_array_equal(getattr(member.log, group), getattr(alone.log, group), err_msg=group)


@pytest.mark.skipif(not compiled.available(), reason=str(compiled.UNAVAILABLE))
@pytest.mark.slow  # compiles its own loop: the default suite keeps test_compiled_schedules' bench run
def test_the_compiled_path_is_the_python_path_bit_for_bit_with_every_knob(monkeypatch):
    from fuzzy_sm.engine import compiled as engine_compiled

    monkeypatch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 0)
    scenario = loaded(actuators={**KNOBS, "saturation": {"all": 40}}, control_period=0.002, integrator="Euler")
    fast = build(scenario).loop
    first = fast.run()
    assert fast.engine.compiled_reason is None
    monkeypatch.setattr(core, "compiled_form", lambda engine, min_steps=None: (None, "Python"))
    slow = build(scenario).loop
    second = slow.run()
    assert slow.engine.compiled_reason == "Python" and first.status == second.status == "ok"
    for group in ("x", "u", "qpos", "u_applied"):
        np.testing.assert_array_equal(getattr(first.log, group), getattr(second.log, group), err_msg=group)
    np.testing.assert_array_equal(fast.actuation.held, slow.actuation.held)  # the rate limit's state, left alike


# ---------------------------------------------------------------- metrics and the log


def test_high_frequency_fraction_of_a_known_signal():
    t = np.arange(1000) * 0.001  # 1 s at 1 kHz: 5 Hz and 100 Hz fall on FFT bins
    u = 3 + np.sin(2 * np.pi * 5 * t) + 0.1 * np.sin(2 * np.pi * 100 * t)
    assert high_frequency_fraction(t, u, 20.0) == pytest.approx(0.01 / 1.01, rel=1e-9)
    assert high_frequency_fraction(t, np.full(1000, 2.0), 20.0) == 0.0
    assert high_frequency_fraction(t, u, 500.0) is None  # at the Nyquist frequency: nothing above is sampled


def test_control_metrics_read_the_applied_force_and_saturation_the_command():
    from fuzzy_sm.plants.actuators import Actuator

    t = np.arange(5) * 0.5
    u = np.array([[0.0], [3.0], [-3.0], [1.0], [0.0]])
    applied = np.clip(u, -2, 2)
    log = Log(t, np.zeros((5, 1)), np.zeros((5, 1)), u, np.zeros((5, 0)), np.zeros((5, 0)), np.zeros((5, 1)),
              ("x1",), ("r1",), ("u",), (), (), u_applied=applied)
    metrics = compute(log, ("x1",), ("r1",), {"x1": 0.01}, actuators=[Actuator("u", 1.0, 1.0, bound=(-2.0, 2.0))])
    control = metrics["control"]
    assert control["max_abs"] == 2.0 and control["total_variation_rate"] == (2 + 4 + 3 + 1) / 2.0
    assert control["total_variation_rate"] == control["chattering"]
    assert control["saturated_fraction"] == 2 / 5  # the command beyond the bound, twice


def test_the_applied_force_round_trips_through_log_npz_and_an_old_log_still_reads(tmp_path):
    _, result = run(loaded(actuators={"saturation": 40}))
    result.log.save(tmp_path / "log.npz")
    back = Log.load(tmp_path / "log.npz")
    np.testing.assert_array_equal(back.u_applied, result.log.u_applied)
    assert back["u_applied"].tolist() == result.log.u_applied[:, 0].tolist()
    _, plain = run(loaded())
    plain.log.save(tmp_path / "plain.npz")
    import zipfile

    assert "u_applied.npy" not in zipfile.ZipFile(tmp_path / "plain.npz").namelist()
    assert Log.load(tmp_path / "plain.npz").u_applied.shape == (300, 0)


def test_a_sweep_varies_a_knob_and_each_member_is_its_run_alone():
    from fuzzy_sm import runner
    from fuzzy_sm.scenario import load_scenario
    from fuzzy_sm.sweep import Spec, SweepConfig, execute_chunk, plan, variant

    base = load_scenario(SCENARIOS / "arm_vsc_noiseless.yaml")  # no rms_of: nothing to measure first
    data = yaml.safe_load(base.text)
    data["simulation"]["duration"] = 0.05
    data["actuators"] = {"saturation": {"all": 60, "tau2": 30}, "lag": {"tau1": 0.005}}
    text = yaml.safe_dump(data)
    short = LoadedScenario(Scenario.model_validate(data), base.path, text)
    config = SweepConfig(vary={"actuators.rate_limit": Spec(values=[500.0, 5000.0])})
    the_plan = plan([short], config, "knob")
    rows = execute_chunk(text, str(base.path), [(r[0], r[2], r[3]) for r in the_plan.rows])
    assert {r["engine"] for r in rows} == {"batch"} and len(rows) == 2
    for row, (_, _, seed, overrides) in zip(rows, the_plan.rows, strict=True):
        alone = variant(yaml.safe_load(text), overrides, seed)
        setup = build(LoadedScenario(Scenario.model_validate(alone), base.path, yaml.safe_dump(alone)))
        document = runner.metrics_document(setup, setup.loop.run())
        for metric in ("total_variation_rate", "high_frequency_fraction", "saturated_fraction", "max_abs"):
            assert row[f"control.tau2.{metric}"] == document["control"]["tau2"][metric], metric  # the same bits
    assert rows[0]["control.tau1.total_variation_rate"] != rows[1]["control.tau1.total_variation_rate"]


def test_an_environment_refuses_the_section_it_would_not_apply(tmp_path):
    from fuzzy_sm import envs

    raw = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    raw["actuators"] = {"rate_limit": 100}
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ScenarioError, match="actuators: an environment's action is MuJoCo's ctrl itself"):
        envs.load(str(path))


def test_a_metric_missing_for_every_input_combines_to_none():
    t = np.zeros(1)  # one row: no spectrum
    log = Log(t, np.zeros((1, 2)), np.zeros((1, 2)), np.ones((1, 2)), np.zeros((1, 0)), np.zeros((1, 0)),
              np.zeros((1, 2)), ("x1", "x2"), ("r1", "r2"), ("tau1", "tau2"), (), ())
    control = compute(log, ("x1", "x2"), ("r1", "r2"), {"x1": 0.01, "x2": 0.01})["control"]
    assert control["high_frequency_fraction"] is None and control["tau1"]["high_frequency_fraction"] is None
    assert control["max_abs"] == 1.0


@pytest.mark.parametrize("name", ["dip_lqr", "arm_pd", "std_gym_inverted_double_pendulum_lqr", "std_gym_reacher_smc"])
def test_every_kind_of_plant_takes_a_lag_and_reads_its_state_as_before(name):
    """The analytic plant is read from the model without the lag; the lagged model adds only activations."""
    plain, lagged = build(loaded(name, duration=0.05)), build(loaded(name, duration=0.05, actuators={"lag": 0.01}))
    assert lagged.model.na == lagged.plant.n_inputs and plain.model.na == 0
    assert (lagged.model.nq, lagged.model.nv) == (plain.model.nq, plain.model.nv)
    result = lagged.loop.run()
    assert result.status == "ok" and np.isfinite(result.log.u_applied).all()
    assert result.log.u_applied[0].tolist() == [0.0] * lagged.plant.n_inputs  # at rest when the run starts
    np.testing.assert_array_equal(result.log.x[0], plain.loop.run().log.x[0])  # the same state map


@pytest.mark.slow
@pytest.mark.skipif(not compiled.available(), reason=str(compiled.UNAVAILABLE))
def test_the_continuum_robot_applies_the_command_itself_on_both_paths_with_the_same_bits(monkeypatch):
    """Inputs as body wrenches: the command of the dead zone, saturation and rate limit is what is applied."""
    from fuzzy_sm.engine import compiled as engine_compiled

    monkeypatch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 0)
    scenario = loaded("continuum_vsc_noiseless", duration=0.2,
                      actuators={"saturation": {"all": 5.0}, "rate_limit": 200, "dead_zone": 0.01})
    fast = build(scenario).loop
    first = fast.run()
    assert fast.engine.compiled_reason is None
    monkeypatch.setattr(core, "compiled_form", lambda engine, min_steps=None: (None, "Python"))
    slow = build(scenario)
    second = slow.loop.run()
    for group in ("x", "u", "qpos", "u_applied"):
        np.testing.assert_array_equal(getattr(first.log, group), getattr(second.log, group), err_msg=group)
    np.testing.assert_array_equal(second.log.u_applied, commands(slow, second.log.u))
    assert np.abs(second.log.u_applied).max() == 5.0 < np.abs(second.log.u).max()


def test_the_run_summary_says_the_metrics_read_the_applied_force():
    from fuzzy_sm.runner import metrics_document, saturation_note

    setup, result = run(loaded(actuators={"saturation": 40}))
    document = metrics_document(setup, result)
    assert document["control_signal"] == "u_applied" and document["actuators"]["u"]["bound"] == [-40.0, 40.0]
    assert saturation_note(document, ("u",)).endswith("of the periods (max applied |u| 40)")
    assert "control_signal" not in metrics_document(*run(loaded()))
