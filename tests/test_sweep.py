"""Robustness sweeps: designs, the batch engine (bit for bit), results that survive a kill, Ray."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from conftest import ROOT, SCENARIOS, cli

from fuzzy_sm import runner
from fuzzy_sm.engine.batch import NotBatchable, batch_engine, run_batch, stack
from fuzzy_sm.engine.recording import MetricsRecorder
from fuzzy_sm.scenario import LoadedScenario, Scenario, build, load_scenario
from fuzzy_sm.sweep import (
    ResultStore,
    Spec,
    SweepConfig,
    SweepError,
    design,
    execute_chunk,
    parse_vary,
    plan,
    run_seeds,
    run_sweep,
    variant,
)


def test_vary_syntax():
    assert parse_vary("plant.pole_mass=uniform(0.03,0.2)") == ("plant.pole_mass", Spec(uniform=(0.03, 0.2)))
    path, spec = parse_vary("controller.learning_rates.w = logspace(0.05, 50, 7)")
    assert path == "controller.learning_rates.w" and spec.grid()[0] == pytest.approx(0.05) and len(spec.grid()) == 7
    assert parse_vary("initial_state[0]=values(-pi/6, 0.1)")[1].values == [pytest.approx(-np.pi / 6), 0.1]
    for bad in ("plant.pole_mass", "plant.pole_mass=gauss(1,2)", "x=uniform(1)", "x=linspace(0,1)"):
        with pytest.raises(SweepError, match="--vary"):
            parse_vary(bad)


def test_grid_designs_are_cartesian_and_random_designs_seeded():
    config = SweepConfig(vary={"a": Spec(values=[1, 2, 3]), "b": Spec(linspace=(0, 1, 2))})
    rows = design(config, 0)
    assert [(r["a"], r["b"]) for r in rows] == [(1, 0), (1, 1), (2, 0), (2, 1), (3, 0), (3, 1)]
    config = SweepConfig(vary={"m": Spec(uniform=(0.03, 0.2)), "k": Spec(loguniform=(1, 100))}, runs=50)
    first, again, other = design(config, 7), design(config, 7), design(config, 8)
    assert first == again and first != other
    assert all(0.03 <= r["m"] <= 0.2 and 1 <= r["k"] <= 100 for r in first)
    assert run_seeds(7, 5) == run_seeds(7, 5) and len(set(run_seeds(7, 5))) == 5


def test_latin_hypercube_fills_every_stratum():
    config = SweepConfig(vary={"a": Spec(uniform=(0, 1)), "b": Spec(normal=(0, 1))}, runs=20, method="lhs")
    rows = design(config, 3)
    strata = sorted(int(r["a"] * 20) for r in rows)
    assert strata == list(range(20))  # one sample per stratum of each axis
    from statistics import NormalDist

    assert sorted(int(NormalDist().cdf(r["b"]) * 20) for r in rows) == list(range(20))


def variants(name, path_values, duration=1.0, seed=None):
    raw = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    raw["simulation"]["duration"] = duration
    out = []
    for overrides in path_values:
        data = variant(raw, overrides, raw.get("seed", 0) if seed is None else seed)
        out.append(LoadedScenario(Scenario.model_validate(data), SCENARIOS / f"{name}.yaml", yaml.safe_dump(data)))
    return out


@pytest.mark.parametrize("name, path, values", [
    ("cartpole_hfsmc", "plant.pole_mass", [0.03, 0.05, 0.2]),
    ("cartpole_afhtsmc", "controller.learning_rates.w", [0.05, 20.0]),
    ("dip_tet2fnn", "controller.compensator.initial", [30.0, 50.0]),
    ("arm_fbsa_vsc", "disturbances[0].scale", [0.5, 2.0]),  # per-run random noise, stacked generators
    ("arm_afsmc", "controller.c1", [40.0, 30.0]),  # time-varying masses: per-simulation model fields
])
def test_a_batch_member_equals_the_same_run_alone_bit_for_bit(name, path, values):
    loaded = variants(name, [{path: v} for v in values], duration=0.6 if name != "arm_afsmc" else 0.05)
    batched = run_batch([build(s).loop for s in loaded], nthread=2)
    for scenario, member in zip(loaded, batched):
        alone = build(scenario).loop.run()
        assert member.status == alone.status
        assert np.array_equal(member.log.x, alone.log.x) and np.array_equal(member.log.u, alone.log.u)
    if name == "cartpole_afhtsmc":  # the guard D_hat <= -D_min saturates the top surface's gain part of the time
        assert (batched[0].log["D_hat"] > -0.2).any()


def test_stopped_members_are_frozen_and_the_others_still_equal_their_runs_alone():
    # run 1 leaves its limits at 23 ms (stepped on with u = 0, MuJoCo warned 1 ms later), run 2 makes
    # MuJoCo unstable at 6 ms, run 3 falls past its limits at 0.138 s; runs 0 and 4 go on to the end
    loaded = variants("cartpole_lqr", [{}, {"disturbances[0].scale": 50}, {"disturbances[0].scale": 5000},
                                       {"initial_state[0]": 1.5}, {"plant.pole_mass": 0.2}], duration=0.6)
    engine = batch_engine([build(s).loop for s in loaded], nthread=2)
    batched = engine.run(MetricsRecorder(5, engine.n_control, engine.plant, engine.controller))
    assert [r.status for r in batched] == ["ok", "diverged", "diverged", "diverged", "ok"]
    assert "MuJoCo became unstable at t = 0.0060 s: Nan, Inf or huge value in QACC" in batched[2].message
    for scenario, member in zip(loaded, batched):
        alone = build(scenario).loop.run()
        assert (member.status, member.diverged_at, member.message) == (alone.status, alone.diverged_at, alone.message)
        assert np.array_equal(member.log.x, alone.log.x) and np.array_equal(member.log.u, alone.log.u)
    # frozen where they stopped: not one step after it, so no warning after it either
    time_now = engine.backend.batch.bind("time")
    assert time_now[0] == time_now[4] == pytest.approx(0.6)
    assert (time_now[1], time_now[3]) == (pytest.approx(0.023), pytest.approx(0.138))
    assert engine.backend.batch.warning[:, :, 1].sum(axis=-1).tolist() == [0, 0, 1, 0, 0]


def test_a_sweep_member_equals_the_scenario_run_alone_with_its_seed(tmp_path):
    base = load_scenario(SCENARIOS / "arm_vsc.yaml")
    config = SweepConfig(vary={"plant.link1_mass": Spec(uniform=(2.5, 3.5))}, runs=3)
    text = base.text.replace("duration: 3", "duration: 0.5")
    short = LoadedScenario(Scenario.model_validate(yaml.safe_load(text)), base.path, text)
    the_plan = plan([short], config, "member")
    rows = execute_chunk(text, str(base.path), [(r[0], r[2], r[3]) for r in the_plan.rows])
    assert {r["engine"] for r in rows} == {"batch"}
    for row, (_, _, seed, overrides) in zip(rows, the_plan.rows):
        data = variant(yaml.safe_load(text), overrides, seed)
        alone = LoadedScenario(Scenario.model_validate(data), base.path, yaml.safe_dump(data))
        setup = build(alone)
        document = runner.metrics_document(setup, setup.loop.run())
        assert row["outputs.x1.iae"] == document["outputs"]["x1"]["iae"]  # the same bits
        assert row["control.tau2.isv"] == document["control"]["tau2"]["isv"]
        assert row["seed"] == seed


def test_what_cannot_batch_says_why():
    short = variants("cartpole_lqr", [{}], duration=0.01) + variants("cartpole_lqr", [{}], duration=0.02)
    with pytest.raises(NotBatchable, match="differ in duration"):
        batch_engine([build(s).loop for s in short])
    with pytest.raises(NotBatchable, match="not a number"):
        stack(["a", "b"])


def test_time_varying_parameters_batch_and_reach_each_simulation():
    # paper 002's masses are redrawn every millisecond from each run's own generator: the batch holds
    # them as per-simulation model fields, and the members still equal their runs alone
    loaded = variants("arm_afsmc", [{}], duration=0.02, seed=1) + variants("arm_afsmc", [{"controller.c1": 30.0}],
                                                                          duration=0.02, seed=2)
    loops = [build(s).loop for s in loaded]
    engine = batch_engine(loops)
    assert "body_mass" in engine.backend.fields
    batched = engine.run(MetricsRecorder(2, engine.n_control, engine.plant, engine.controller))
    masses = engine.backend.batch.expand("body_mass")
    for i, (scenario, member) in enumerate(zip(loaded, batched)):
        alone_loop = build(scenario).loop
        alone = alone_loop.run()
        assert np.array_equal(member.log.x, alone.log.x) and np.array_equal(member.log.u, alone.log.u)
        assert np.array_equal(masses[i], alone_loop.model.body_mass)
    assert not np.array_equal(masses[0], masses[1])  # each run drew its own masses


def test_a_member_whose_parameter_leaves_its_domain_stops_as_invalid_and_the_others_go_on():
    # run 1 draws a negative link mass within a few milliseconds: alone it ends as invalid; in the batch too,
    # at the same time with the same message and samples, while run 0 goes on to the end
    loaded = variants("arm_afsmc", [{}, {"variations[0].value.low": -3.0}], duration=0.02)
    batched = run_batch([build(s).loop for s in loaded])
    assert [r.status for r in batched] == ["ok", "invalid"] and "must stay positive" in batched[1].message
    for scenario, member in zip(loaded, batched):
        alone = build(scenario).loop.run()
        assert (member.status, member.stopped_at, member.message) == (alone.status, alone.stopped_at, alone.message)
        assert np.array_equal(member.log.x, alone.log.x) and np.array_equal(member.log.u, alone.log.u)


def test_a_push_at_a_point_in_the_body_frame_batches_bit_for_bit():
    push = {"type": "body_force", "body": "pole", "force": [0.5, 0, 0.2], "torque": [0, 0.05, 0], "point": [0, 0, 0.3],
            "frame": "body", "window": [0.1, 0.15], "name": "shove"}
    loaded = variants("cartpole_lqr", [{"disturbances": [push]}, {"disturbances": [dict(push, force=[-0.4, 0, 0.1])]}],
                      duration=0.4)
    batched = run_batch([build(s).loop for s in loaded])
    for scenario, member in zip(loaded, batched):
        alone = build(scenario).loop.run()
        assert member.status == alone.status == "ok"
        assert np.array_equal(member.log.x, alone.log.x) and np.array_equal(member.log.u, alone.log.u)
    assert not np.array_equal(batched[0].log.x, batched[1].log.x)


def test_unbatchable_chunks_run_one_by_one(monkeypatch):
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")  # on the Python path (compiled runs run on threads, unbatched)
    text = (SCENARIOS / "cartpole_lqr.yaml").read_text().replace("duration: 30", "duration: 0.05")
    rows = execute_chunk(text, str(SCENARIOS / "cartpole_lqr.yaml"),
                         [(0, 1, {}), (1, 2, {"simulation.control_period": 0.002})])
    assert [r["engine"] for r in rows] == ["one by one"] * 2 and [r["status"] for r in rows] == ["ok", "ok"]


def test_result_store_drops_a_torn_last_line(tmp_path):
    store = ResultStore(tmp_path)
    store.append([{"run": 0, "status": "ok", "x": 1.5}, {"run": 1, "status": "ok", "x": 2.5}])
    with (tmp_path / "results.csv").open("a") as handle:
        handle.write("2,ok,3.")  # killed in the middle of a write
    again = ResultStore(tmp_path)
    assert again.done == {0, 1}
    again.append([{"run": 2, "status": "ok", "x": 3.5}])
    assert ResultStore(tmp_path).done == {0, 1, 2}


def test_result_store_widens_its_header_for_new_columns(tmp_path):
    store = ResultStore(tmp_path)
    store.append([{"run": 0, "status": "invalid", "message": "bad mass"}])  # an invalid run has no metrics
    store.append([{"run": 1, "status": "ok", "x": 2.5}, {"run": 2, "status": "ok", "x": 3.5, "y": 1}])
    again = ResultStore(tmp_path)
    assert again.columns == ["run", "status", "message", "x", "y"]
    assert [(r["run"], r["x"], r["y"]) for r in again.rows] == [("0", "", ""), ("1", "2.5", ""), ("2", "3.5", "1")]
    assert not (tmp_path / "results.csv.partial").exists()


@pytest.mark.slow  # a CLI sweep (4 s)
def test_a_drawn_value_the_scenario_cannot_take_is_recorded_as_invalid(tmp_path):
    path = short_sweep(tmp_path, duration=0.1)
    out = tmp_path / "out"
    done = cli("sweep", path, "--runs", "20", "--vary", "plant.pole_mass=normal(0.05,0.05)", "--out", out, "--chunk", "5")
    assert done.returncode == 0, done.stderr
    rows = ResultStore(out).rows
    invalid = [r for r in rows if r["status"] == "invalid"]
    assert len(rows) == 20 and invalid  # this seed draws two negative masses
    assert all(float(r["plant.pole_mass"]) <= 0 and "plant.pole_mass: expected a positive number" in r["message"]
               for r in invalid)
    assert all(r["outputs.x1.iae"] for r in rows if r["status"] == "ok")
    text = (out / "summary.md").read_text()
    assert f"{len(invalid)} runs were not run" in text and f"| cartpole_lqr | 20 | {20 - len(invalid)} | 100 % |" in text
    assert "drew values that make an invalid scenario" in done.stdout


def test_a_time_that_never_came_counts_as_never_not_as_a_divergence(tmp_path):
    from fuzzy_sm.sweep import ordering_text, summary

    store = ResultStore(tmp_path)
    store.append([{"run": 0, "scenario": "a", "k": 1.0, "status": "ok", "controller.transition_time": 1.5},
                  {"run": 1, "scenario": "b", "k": 1.0, "status": "ok", "controller.transition_time": None},
                  {"run": 2, "scenario": "a", "k": 2.0, "status": "diverged", "controller.transition_time": None},
                  {"run": 3, "scenario": "b", "k": 2.0, "status": "ok", "controller.transition_time": 2.0}])

    class Named:
        def __init__(self, name):
            self.name = name

    the_plan = type("P", (), {"name": "t", "scenarios": [Named("a"), Named("b")],
                              "config": SweepConfig(vary={"k": Spec(values=[1, 2])}), "rows": [0] * 4})()
    text = ordering_text(store, the_plan, "controller.transition_time")
    assert "| 1 | 1.5 | never | yes |" in text and "| 2 | diverged | 2 | - |" in text
    assert "1 of 1 design points" in text
    assert "| b | 2 | 2 | 100 % | 2 / 2 / 2 (1 never) |" in summary(store, the_plan, ["controller.transition_time"])


def short_sweep(tmp_path, runs=6, duration=0.5):
    text = (SCENARIOS / "cartpole_lqr.yaml").read_text().replace("duration: 30", f"duration: {duration}")
    path = tmp_path / "cartpole_lqr.yaml"
    path.write_text(text)
    return path


@pytest.mark.slow  # a CLI sweep (4 s)
def test_cli_sweep_writes_results_summary_and_plot(tmp_path):
    path = short_sweep(tmp_path)
    done = cli("sweep", path, "--runs", "6", "--vary", "plant.pole_mass=uniform(0.03,0.2)",
               "--vary", "disturbances[0].scale=values(0.5,2)", "--out", tmp_path / "out", "--chunk", "5")
    assert done.returncode == 0, done.stderr
    store = ResultStore(tmp_path / "out")
    assert store.done == set(range(12))
    assert {r["disturbances[0].scale"] for r in store.rows} == {"0.5", "2.0"}
    assert (tmp_path / "out" / "summary.md").read_text().count("| cartpole_lqr |") == 1
    assert (tmp_path / "out" / "sweep.png").stat().st_size > 0
    meta = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert meta["runs"] == 12


def test_cli_sweep_bad_input_is_one_line(tmp_path):
    path = short_sweep(tmp_path)
    for args, expected in ((["--vary", "plant.pole_mas=uniform(0.03,0.2)", "--runs", "2"], "plant.pole_mas: unknown plant parameter"),
                           (["--vary", "plant.pole_mass=uniform(0.03)"], "--vary"),
                           ([], "nothing to vary")):
        done = cli("sweep", path, *args, "--out", tmp_path / "bad")
        assert done.returncode == 2, done.stderr
        assert len(done.stderr.strip().splitlines()) == 1 and expected in done.stderr, done.stderr


@pytest.mark.slow  # 12 s: a killed sweep subprocess, resumed
def test_a_killed_sweep_resumes_and_runs_every_run_exactly_once(tmp_path):
    path = short_sweep(tmp_path, duration=2.0)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "fuzzy_sm", "sweep", str(path), "--runs", "24",
               "--vary", "plant.pole_mass=uniform(0.03,0.2)", "--out", str(out), "--chunk", "4"]
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    results = out / "results.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not results.exists() or len(ResultStore(out).done) < 4):
        time.sleep(0.2)
    os.kill(process.pid, signal.SIGKILL)  # kill -9 midway
    process.wait()
    first = ResultStore(out).done
    assert 4 <= len(first) < 24
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"ran {24 - len(first)} runs, reused {len(first)}" in done.stdout
    runs = [int(r["run"]) for r in ResultStore(out).rows]
    assert sorted(runs) == list(range(24))  # every run exactly once


def _chunk_that_fails_on_run_3(text, path, rows, nthread=0):
    if any(run == 3 for run, _, _ in rows):
        raise RuntimeError("a worker failed")
    return execute_chunk(text, path, rows, nthread)


def test_a_failing_worker_loses_nothing_the_others_finished(tmp_path, monkeypatch):
    import fuzzy_sm.sweep as sweeps

    path = short_sweep(tmp_path, duration=0.3)
    the_plan = plan([load_scenario(path)], SweepConfig(vary={"plant.pole_mass": Spec(uniform=(0.03, 0.2))},
                                                       runs=8, chunk=2), "failing")
    monkeypatch.setattr(sweeps.execution, "execute_chunk", _chunk_that_fails_on_run_3)  # the workers are forked
    with pytest.raises(RuntimeError, match="a worker failed"):
        run_sweep(the_plan, tmp_path / "out", jobs=2)
    done = ResultStore(tmp_path / "out").done
    assert {0, 1} <= done and not done & {2, 3}


@pytest.mark.slow  # 7 s: two sweeps in subprocesses
def test_a_changed_definition_does_not_resume_silently(tmp_path):
    path = short_sweep(tmp_path, duration=0.2)
    out = tmp_path / "out"
    assert cli("sweep", path, "--runs", "2", "--vary", "plant.pole_mass=uniform(0.03,0.2)", "--out", out).returncode == 0
    done = cli("sweep", path, "--runs", "3", "--vary", "plant.pole_mass=uniform(0.03,0.2)", "--out", out)
    assert done.returncode == 2 and "holds another sweep" in done.stderr


@pytest.mark.slow  # starts a local Ray
def test_ray_backend_gives_the_local_numbers(tmp_path):
    ray = pytest.importorskip("ray")
    path = short_sweep(tmp_path, duration=0.3)
    loaded = load_scenario(path)
    config = SweepConfig(vary={"plant.pole_mass": Spec(uniform=(0.03, 0.2))}, runs=6, chunk=3)
    the_plan = plan([loaded], config, "ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = run_sweep(the_plan, tmp_path / "ray", backend="ray")
    finally:
        ray.shutdown()
    local = run_sweep(the_plan, tmp_path / "local")
    by_run = lambda store: {int(r["run"]): r for r in store.rows}  # noqa: E731
    assert by_run(remote).keys() == by_run(local).keys() == set(range(6))
    for run, row in by_run(remote).items():
        assert row["outputs.x1.iae"] == by_run(local)[run]["outputs.x1.iae"]


def test_the_bundled_sweep_file_is_valid_and_its_results_are_committed(root):
    from fuzzy_sm.sweep import fingerprint, load_sweep_file

    name, config, scenarios = load_sweep_file(root / "sweeps" / "paper000_gamma_w.yaml")
    the_plan = plan(scenarios, config, name)
    assert len(the_plan.rows) == 2 * 7 * 3
    folder = root / "docs" / "sweeps" / "paper000_gamma_w"
    # the committed results belong to the scenarios as they are now, and are complete
    assert json.loads((folder / "sweep.json").read_text())["fingerprint"] == fingerprint(the_plan)
    assert ResultStore(folder).done == set(range(42))
    summary = (folder / "summary.md").read_text()
    assert "| cartpole_afhtsmc | 21 |" in summary and "design points" in summary


def two_scenario_sweep(tmp_path):
    for name in ("cartpole_lqr", "cartpole_hsmc"):
        text = (SCENARIOS / f"{name}.yaml").read_text().replace("duration: 30", "duration: 0.3")
        (tmp_path / f"{name}.yaml").write_text(text)
    sweep_file = tmp_path / "pair.yaml"
    sweep_file.write_text("name: pair\nscenarios: [cartpole_lqr.yaml, cartpole_hsmc.yaml]\n"
                          "vary: {plant.pole_mass: {values: [0.05, 0.1]}}\nmetrics: [outputs.x1.iae]\n")
    return sweep_file


@pytest.mark.slow  # a CLI sweep (4 s)
def test_a_paper_report_shows_its_published_sweep_and_knows_when_it_is_stale(tmp_path):
    from fuzzy_sm.reproduce import _sweep_section

    sweep_file, results, figures = two_scenario_sweep(tmp_path), tmp_path / "published", tmp_path / "docs" / "000"
    figures.mkdir(parents=True)
    assert "not run yet" in "\n".join(_sweep_section(sweep_file, results, tmp_path, figures))
    assert cli("sweep", sweep_file, "--out", results).returncode == 0
    text = "\n".join(_sweep_section(sweep_file, results, tmp_path, figures))
    assert "fuzzy-sm sweep pair.yaml --jobs 2 --out published" in text
    assert "of 2 design points" in text and "| 0.05 |" in text and "![sweep pair](000/sweep_pair.png)" in text
    assert (figures / "sweep_pair.png").stat().st_size > 0
    # a comment or description does not change a run; a parameter does
    lqr = tmp_path / "cartpole_lqr.yaml"
    lqr.write_text("# edited\n" + lqr.read_text())
    assert "design points" in "\n".join(_sweep_section(sweep_file, results, tmp_path, figures))
    lqr.write_text(lqr.read_text().replace("duration: 0.3", "duration: 0.4"))
    assert "out of date" in "\n".join(_sweep_section(sweep_file, results, tmp_path, figures))


def test_chunks_give_every_worker_several_batches_of_at_most_64():
    from fuzzy_sm.sweep import _chunk_size

    loaded = load_scenario(SCENARIOS / "cartpole_hfsmc.yaml")
    assert _chunk_size(loaded, None, 200, 2) == 25  # eight chunks for two processes
    assert _chunk_size(loaded, None, 1000, 2) == 63  # 16 chunks, eight per process, the last of 55
    assert _chunk_size(loaded, None, 100_000, 2) == 64
    assert _chunk_size(loaded, None, 3, 1) == 1
    assert _chunk_size(loaded, 7, 1000, 2) == 7
