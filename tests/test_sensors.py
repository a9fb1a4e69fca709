"""The sensors: section (docs/bench.md): what the controller sees, on both paths of the engine and in batches."""

import math

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

import fuzzy_sm
from fuzzy_sm import compiled
from fuzzy_sm.engine import core
from fuzzy_sm.engine.batch import NotBatchable, batch_engine, run_batch
from fuzzy_sm.log import GROUPS, Log, LogFile
from fuzzy_sm.scenario import LoadedScenario, Scenario, ScenarioError, build
from fuzzy_sm.sim.sensors import Sensors, jitter_step

T = 0.001  # the control period of the unit tests' estimators [s]


def sensors(nq=2, bias=0.0, noise=0.0, step=0.0, velocity_noise=0.0, source="measured", cutoff=0.0, delay=0,
            jitter=0, seed=7, period=T) -> Sensors:
    full = lambda value, n: np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()  # noqa: E731
    return Sensors(full(bias, nq), full(noise, nq), full(step, nq), full(velocity_noise, nq), source, cutoff, delay,
                   jitter, np.random.SeedSequence(seed), period)


def identity(q, v):
    """A plant's state map that keeps the joint state: x = (q, v)."""
    return np.concatenate([q, v], axis=-1)


def loaded(name="cartpole_hfsmc", duration=1.0, control_period=None, **sections):
    raw = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    raw["simulation"]["duration"] = duration
    if control_period is not None:
        raw["simulation"]["control_period"] = control_period
    raw.pop("expect", None)
    raw.update(sections)
    return LoadedScenario(Scenario.model_validate(raw), SCENARIOS / f"{name}.yaml", yaml.safe_dump(raw))


def python_path(monkeypatch):
    monkeypatch.setattr(core, "compiled_form", lambda engine, min_steps=None: (None, "the test asks for the Python path"))


def same_log(a, b, groups=GROUPS):
    return all(getattr(a, g).tobytes() == getattr(b, g).tobytes() and getattr(a, g).shape == getattr(b, g).shape
               for g in groups)


# --- the measurement, on its own -------------------------------------------------------------------------------

def test_the_noise_has_the_configured_mean_and_std():
    """20 000 draws: the bounds are 5 standard errors, so a std 3 % off or a bias of a third of a std
    off fails (the standard error of a sample std is sigma / sqrt(2 N) = 0.5 %)."""
    n, sigma, bias, sigma_v = 20_000, 0.01, 0.003, 0.2
    sensor = sensors(bias=bias, noise=sigma, velocity_noise=sigma_v)
    q, v = np.array([0.4, -1.2]), np.array([2.0, 0.5])
    seen = np.array([sensor.measure(q, v, identity) for _ in range(n)])
    error_q, error_v = seen[:, :2] - q, seen[:, 2:] - v
    np.testing.assert_allclose(error_q.mean(axis=0), bias, atol=5 * sigma / math.sqrt(n))
    np.testing.assert_allclose(error_q.std(axis=0), sigma, rtol=5 / math.sqrt(2 * n))
    np.testing.assert_allclose(error_v.mean(axis=0), 0.0, atol=5 * sigma_v / math.sqrt(n))
    np.testing.assert_allclose(error_v.std(axis=0), sigma_v, rtol=5 / math.sqrt(2 * n))
    assert abs(np.corrcoef(error_q[:, 0], error_q[:, 1])[0, 1]) < 5 / math.sqrt(n)  # independent joints


def test_quantisation_gives_exact_steps_and_the_nearest_step_without_noise():
    step, bias = 2 * math.pi / 4096, 1e-4
    sensor = sensors(nq=1, bias=bias, step=step)
    rng = np.random.default_rng(3)
    for q in rng.uniform(-7, 7, 2000):
        q_m = sensor.measure(np.array([q]), np.array([0.0]), identity)[0]
        assert q_m == step * np.rint((q + bias) / step)  # the stated law, bit for bit
        assert q_m == step * np.rint(q_m / step)  # a whole number of steps
        assert abs(q_m - (q + bias)) <= step / 2 * (1 + 1e-12)
    readings = {sensor.measure(np.array([q]), np.array([0.0]), identity)[0] for q in np.linspace(0, 10 * step, 1001)}
    assert len(readings) == 11  # 0 .. 10 steps and nothing between


@pytest.mark.parametrize("source", ["difference", "filtered"])
def test_the_velocity_estimator_matches_its_transfer_function_on_sines(source):
    """Gain and phase of the estimate of sin(w k T), fitted after the transient, against H(e^{jwT})
    (docs/bench.md, "Velocities"): backward difference, or the filtered derivative with f_c = 20 Hz."""
    cutoff = 20.0
    omega_c = 2 * math.pi * cutoff
    a, c = 1 / (1 + omega_c * T), omega_c / (1 + omega_c * T)
    for frequency in (0.5, 5.0, 20.0, 80.0):
        w = 2 * math.pi * frequency
        sensor = sensors(nq=1, source=source, cutoff=cutoff if source == "filtered" else 0.0)
        k = np.arange(10_000)
        estimate = np.array([sensor.measure(np.array([math.sin(w * j * T)]), np.array([0.0]), identity)[1] for j in k])
        keep = k >= 2000  # the filter's transient a^k is below 1e-35 by then
        basis = np.column_stack([np.sin(w * k[keep] * T), np.cos(w * k[keep] * T)])
        (s, co), *_ = np.linalg.lstsq(basis, estimate[keep], rcond=None)
        measured = complex(s, co)  # estimate = Im(measured e^{j w k T}) for an input Im(e^{j w k T})
        z = np.exp(1j * w * T)
        expected = (1 - 1 / z) / T if source == "difference" else c * (1 - 1 / z) / (1 - a / z)
        assert abs(measured) == pytest.approx(abs(expected), rel=1e-9), frequency
        assert np.angle(measured) == pytest.approx(np.angle(expected), abs=1e-9), frequency
        if frequency < 1:  # far below the sampling rate: the continuous s, or s w_c / (s + w_c)
            analogue = 1j * w if source == "difference" else 1j * w * omega_c / (1j * w + omega_c)
            assert abs(measured - analogue) < 5e-3 * abs(analogue), frequency


def test_the_estimators_start_at_rest():
    for source in ("difference", "filtered"):
        sensor = sensors(nq=1, source=source, cutoff=10.0)
        assert sensor.measure(np.array([0.3]), np.array([5.0]), identity)[1] == 0.0


def test_a_delay_of_d_periods_shows_period_0_first_then_the_measurement_d_periods_old():
    for d in (0, 1, 3):
        sensor = sensors(nq=1, delay=d)
        seen = [sensor.measure(np.array([float(k)]), np.array([0.0]), identity)[0] for k in range(10)]
        assert seen == [0.0] * d + [float(k) for k in range(10 - d)]


def test_jitter_draws_whole_steps_uniformly_from_0_to_m_and_the_tables_are_the_draws_one_by_one():
    assert [jitter_step(u, 4) for u in (0.0, 0.1999, 0.2, 0.99999999, 1 - 2**-53)] == [0, 0, 1, 4, 4]
    one, table = sensors(jitter=4), sensors(jitter=4)
    late = [one.sampling_step() for _ in range(5000)]
    assert np.array_equal(table.tables(5000, 2, 2)[2], late)
    counts = np.bincount(late, minlength=5)
    assert len(counts) == 5 and np.all(np.abs(counts - 1000) < 5 * math.sqrt(1000 * 0.8))
    noisy, drawn = sensors(noise=0.1, velocity_noise=0.1), sensors(noise=0.1, velocity_noise=0.1)
    z_q, z_v, _ = drawn.tables(50, 2, 2)
    seen = np.array([noisy.measure(np.zeros(2), np.zeros(2), identity) for _ in range(50)])
    np.testing.assert_array_equal(seen, np.column_stack([0.1 * z_q, 0.1 * z_v]))


# --- the section --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("section, field, words", [
    ({"position": {"all": {"noise": -0.1}}}, "sensors.position.all.noise", "greater than or equal to 0"),
    ({"position": {"hinge_9": {"noise": 0.1}}}, "sensors.position.hinge_9", "no joint 'hinge_9'"),
    ({"velocity": {"cutoff": 30}}, "sensors.velocity", "cutoff is only for source: filtered"),
    ({"velocity": {"source": "filtered"}}, "sensors.velocity", "needs a cutoff"),
    ({"velocity": {"source": "difference", "noise": {"all": 0.1}}}, "sensors.velocity", "only for source: measured"),
    ({"velocity": {"noise": {"wheel": 0.1}}}, "sensors.velocity.noise.wheel", "no joint 'wheel'"),
    ({"jitter": 0.001}, "sensors.jitter", "less than the control period (0.001 s)"),
    ({"position": {"all": {"counts_per_revolution": 1024}}}, "sensors.position.all.counts_per_revolution",
     "'slider' is a slide"),
    ({"position": {"hinge": {"resolution": 0.1, "counts_per_revolution": 8}}}, "sensors.position.hinge",
     "not both"),
    ({"delay": 1.5}, "sensors.delay", "integer"),
    ({"velocity": {"source": "kalman"}}, "sensors.velocity.source", "measured"),
])
def test_a_wrong_section_is_one_line_naming_the_field(section, field, words):
    with pytest.raises(ScenarioError) as caught:
        fuzzy_sm.load("cartpole_hfsmc").replace({"sensors": section})
    message = str(caught.value)
    assert f"{field}:" in message and words in message and "\n" not in message, message


def test_the_command_line_refuses_a_wrong_section_with_exit_2(tmp_path, capsys):
    from fuzzy_sm.cli import main

    raw = yaml.safe_load((SCENARIOS / "cartpole_hfsmc.yaml").read_text())
    raw["sensors"] = {"jitter": 0.5}
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(raw))
    code = main(["run", str(tmp_path / "bad.yaml"), "--out", str(tmp_path / "out"), "--no-video"])
    said = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(said) == 1, said
    assert "bad.yaml: sensors.jitter: expected less than the control period (0.001 s), got 0.5" in said[0]


def test_a_named_joint_overrides_all_field_by_field():
    setup = build(loaded(sensors={"position": {"all": {"noise": 0.1, "bias": 0.2, "resolution": 0.01},
                                               "hinge": {"counts_per_revolution": 4096, "bias": 0.0}}}))
    measured = setup.loop.sensors
    names = [setup.model.joint(i).name for i in range(setup.model.njnt)]
    hinge, slider = names.index("hinge"), names.index("slider")
    assert measured.noise.tolist() == [0.1, 0.1]
    assert measured.bias[hinge] == 0.0 and measured.bias[slider] == 0.2
    assert measured.step[hinge] == 2 * math.pi / 4096 and measured.step[slider] == 0.01
    assert setup.stochastic


def test_a_scenario_without_the_section_dumps_as_before():
    """Its sweeps' fingerprints are those of the dump: an absent section leaves no key."""
    plain = fuzzy_sm.load("cartpole_hfsmc")
    assert "sensors" not in plain.config.model_dump() and "sensors" not in plain.config.model_dump_json()
    assert "sensors" in plain.replace({"sensors.delay": 1}).config.model_dump()


# --- the engine's Python path ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def plain_run():
    return build(loaded()).loop.run()


def test_every_knob_off_is_the_run_without_sensors_bit_for_bit(plain_run):
    run = build(loaded(sensors={"position": {"all": {"noise": 0.0}}})).loop.run()
    assert same_log(run.log, plain_run.log, [g for g in GROUPS if g != "x_seen"])
    assert plain_run.log.x_seen.shape == (1000, 0)
    assert np.array_equal(run.log.x_seen, run.log.x)  # it saw the true state


def test_a_delay_of_k_periods_shifts_the_seen_state_by_exactly_k_samples():
    for k in (1, 4):
        log = build(loaded(sensors={"delay": k})).loop.run().log
        assert np.array_equal(log.x_seen[k:], log.x[:-k])
        assert np.array_equal(log.x_seen[:k], np.repeat(log.x[:1], k, axis=0))


def test_the_seen_noise_in_a_run_has_the_configured_std(plain_run):
    """2000 samples: 5 standard errors of a sample std are 8 %; the cart-pole's positions are x1 (the pole) and x3."""
    run = build(loaded(duration=2.0, sensors={"position": {"all": {"noise": 0.002}}})).loop.run()
    for state in ("x1", "x3"):
        error = run.log[state + "_seen"] - run.log[state]
        assert error.std() == pytest.approx(0.002, rel=5 / math.sqrt(2 * len(error))), state
        assert abs(error.mean()) < 5 * 0.002 / math.sqrt(len(error))
    assert not np.array_equal(run.log.u[:len(plain_run.log)], plain_run.log.u)  # the controller saw the noise


def test_jitter_is_seeded_reproducible_and_changes_the_trajectory():
    def run(**section):
        return build(loaded(control_period=0.005, sensors={"jitter": 0.004, **section})).loop.run()

    first, again, other = run(), run(), run(seed=11)
    plain = build(loaded(control_period=0.005)).loop.run()
    assert same_log(first.log, again.log)
    assert not np.array_equal(first.log.x, other.log.x) and not np.array_equal(first.log.x, plain.log.x)
    assert np.array_equal(first.log.t, plain.log.t)  # the log keeps the nominal instants k T
    assert np.array_equal(first.log.x_seen, first.log.x)  # seen at the sampling instant, the row's x


def test_the_log_keeps_x_seen_in_the_run_folder(tmp_path):
    loaded_scenario = loaded(duration=0.2, sensors={"position": {"all": {"noise": 0.01}}},
                             outputs={"video": {"enabled": False}, "plot": False, "csv": {"rate": "full"}})
    scenario = fuzzy_sm.Scenario(loaded_scenario)
    run = fuzzy_sm.simulate(scenario)
    run.save(tmp_path / "out")
    for log in (Log.load(tmp_path / "out" / "log.npz"), LogFile.open(tmp_path / "out" / "log.npz")):
        assert np.array_equal(log.x_seen, run.log.x_seen) and log.x_seen.shape == (200, 4)
        assert np.array_equal(log["x2_seen"], run.log.x_seen[:, 1])
    header = (tmp_path / "out" / "trajectory.csv").read_text().splitlines()[0]
    assert header.split(",")[-4:] == ["x1_seen", "x2_seen", "x3_seen", "x4_seen"]


# --- batches and sweeps --------------------------------------------------------------------------------------

def test_a_batch_member_is_the_run_alone_bit_for_bit_while_the_noise_varies(monkeypatch):
    python_path(monkeypatch)
    scenarios = [loaded(duration=0.5, seed=i, sensors={"position": {"all": {"noise": level}}, "delay": 1,
                                                        "velocity": {"source": "filtered", "cutoff": 30.0 + level}})
                 for i, level in enumerate((0.0, 0.001, 0.004))]
    engine = batch_engine([build(s).loop for s in scenarios])
    assert engine.backend.shape == (3,)  # one mujoco.batch, the noise a batch axis
    together = run_batch([build(s).loop for s in scenarios])
    for scenario, member in zip(scenarios, together, strict=True):
        alone = build(scenario).loop.run()
        assert member.status == alone.status == "ok"
        assert same_log(member.log, alone.log, ("t", "x", "u", "reference"))  # what a sweep keeps


def test_jittered_runs_do_not_share_a_mujoco_batch():
    loops = [build(loaded(duration=0.1, control_period=0.005, seed=i, sensors={"jitter": 0.003})).loop
             for i in range(2)]
    with pytest.raises(NotBatchable, match="jitter"):
        batch_engine(loops)


def test_a_sweep_varies_the_noise_and_each_member_is_its_run_alone(tmp_path, monkeypatch):
    python_path(monkeypatch)
    scenario = fuzzy_sm.Scenario(loaded(duration=0.3))
    result = fuzzy_sm.sweep(scenario, {"sensors.position.all.noise": "values(0,0.01)"}, out=tmp_path / "out",
                            metrics=["outputs.x1.iae"])
    assert len(result.rows) == 2
    iae = []
    for row in result.rows:
        alone = fuzzy_sm.simulate(scenario.replace({"sensors.position.all.noise": float(row["sensors.position.all.noise"]),
                                                    "seed": int(row["seed"])}))
        assert float(row["outputs.x1.iae"]) == alone.metrics["outputs"]["x1"]["iae"]
        iae.append(alone.metrics["outputs"]["x1"]["iae"])
    assert iae[0] != iae[1]  # the noise reached the controller


# --- the compiled path ---------------------------------------------------------------------------------------

needs_compiler = pytest.mark.skipif(not compiled.available(), reason=str(compiled.UNAVAILABLE))


def compiled_and_python(scenario, monkeypatch):
    from fuzzy_sm.engine import compiled as engine_compiled

    with monkeypatch.context() as patch:
        patch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 0)
        fast = build(scenario).loop
        first = fast.run()
    assert fast.engine.compiled_reason is None
    with monkeypatch.context() as patch:
        python_path(patch)
        second = build(scenario).loop.run()
    return first, second


@needs_compiler
@pytest.mark.slow  # compiles its own loops (5 s cold): the default suite keeps test_compiled_schedules' bench run
def test_the_compiled_path_sees_what_the_python_path_sees_bit_for_bit(monkeypatch):
    every_knob = {"position": {"all": {"noise": 0.001, "bias": 0.002, "resolution": 1e-4},
                               "hinge": {"counts_per_revolution": 4096}},
                  "velocity": {"source": "filtered", "cutoff": 25}, "delay": 2, "jitter": 0.004}
    first, second = compiled_and_python(loaded(control_period=0.005, sensors=every_knob), monkeypatch)
    assert first.status == second.status == "ok" and first.log.x_seen.shape == (200, 4)
    assert same_log(first.log, second.log)


@needs_compiler
@pytest.mark.slow
@pytest.mark.parametrize("name, period", [("cartpole_afhtsmc", 0.004), ("continuum_vsc", 0.0004), ("dip_smc", 0.004)])
def test_the_compiled_path_with_sensors_on_plants_with_loads_and_wrenches(name, period, monkeypatch):
    section = {"position": {"all": {"noise": 5e-4}}, "velocity": {"noise": {"all": 1e-3}}, "delay": 1,
               "jitter": 0.9 * period}
    first, second = compiled_and_python(loaded(name, duration=0.3, control_period=period, sensors=section),
                                        monkeypatch)
    assert first.status == second.status
    assert same_log(first.log, second.log)


def test_an_environment_refuses_a_scenario_with_sensors():
    """An agent observes the true state: the section is refused rather than lost."""
    envs = pytest.importorskip("fuzzy_sm.envs")
    scenario = fuzzy_sm.load("cartpole_hfsmc").replace({"sensors.delay": 1, "simulation.duration": 0.1})
    with pytest.raises(ScenarioError, match="sensors: an environment observes the true state"):
        envs.load(scenario)


@needs_compiler
@pytest.mark.slow  # compiles its loops on threads (5 s cold)
def test_compiled_batch_members_on_threads_are_their_runs_alone(monkeypatch):
    from fuzzy_sm.engine import compiled as engine_compiled
    from fuzzy_sm.engine.batch import compiled_batch_reason

    monkeypatch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 0)
    scenarios = [loaded(duration=0.5, control_period=0.005, seed=i, sensors={
        "position": {"all": {"noise": 0.001 * i}}, "velocity": {"source": "difference"}, "jitter": 0.004})
        for i in range(3)]
    loops = [build(s).loop for s in scenarios]
    assert compiled_batch_reason(loops) is None  # jittered runs batch on threads, each its own MjData
    for scenario, member in zip(scenarios, run_batch(loops), strict=True):
        alone = build(scenario).loop.run()
        assert member.status == alone.status == "ok"
        assert same_log(member.log, alone.log, ("t", "x", "u", "reference"))


def test_without_sensors_log_npz_is_the_file_it_was(plain_run, tmp_path):
    """x_seen of width 0 is not written: the same members, and a file without it reads back as width 0."""
    import zipfile

    plain_run.log.save(tmp_path / "log.npz")
    with zipfile.ZipFile(tmp_path / "log.npz") as archive:
        members = {name.removesuffix(".npy") for name in archive.namelist()}
    assert "x_seen" not in members and {"t", "x", "reference", "u", "disturbance", "signals", "qpos"} <= members
    for log in (Log.load(tmp_path / "log.npz"), LogFile.open(tmp_path / "log.npz")):
        assert log.x_seen.shape == (1000, 0) and "x1_seen" not in log
        assert np.array_equal(log.x, plain_run.log.x)
