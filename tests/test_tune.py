"""fuzzy-sm tune: the space file, the objective, an improving search, same seed same trials, resume (docs/tuning.md).

The searches run the cart-pole LQR baseline for 1 s with a deliberately heavy input
weight (R = 1, a sluggish regulator): a lighter input weight is known to lower the
IAE, so even eight trials must improve the objective. The scenario has nothing
random in it, so every trial is one run.
"""

import csv
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml
from conftest import ROOT, cli

import fuzzy_sm
from fuzzy_sm import tune as tuning
from fuzzy_sm.errors import Interrupted

pytest.importorskip("optuna")

SPACE = {
    "name": "lqr_small",
    "parameters": {"controller.Q[0]": {"low": 1, "high": 10000}, "controller.R": {"low": 1.0e-4, "high": 1}},
    "objective": {"terms": [{"metric": "outputs.x1.iae", "weight": 1}, {"metric": "outputs.x3.iae", "weight": 1},
                            {"metric": "control.isv", "weight": 1.0e-4}], "failed": 1.0e6},
    "seeds": 1, "held_out_seeds": 1, "batch": 4,
}
BUDGET = 8  # two batches of 4


def write(path, document) -> str:
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return str(path)


@pytest.fixture(scope="module")
def sluggish(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tune")
    scenario = fuzzy_sm.load("cartpole_lqr").replace({"simulation.duration": 1.0, "controller.R": 1.0})
    (folder / "sluggish.yaml").write_text(scenario.text)
    return folder / "sluggish.yaml", write(folder / "space.yaml", SPACE)


@pytest.fixture(scope="module")
def tuned(sluggish, tmp_path_factory):
    scenario, space = sluggish
    out = tmp_path_factory.mktemp("tuned") / "out"
    return fuzzy_sm.tune(scenario, space, BUDGET, out=out, seed=3, progress=False)


def values(folder):
    with open(folder / "trials.csv") as handle:
        return [{k: v for k, v in row.items()} for row in csv.DictReader(handle)]


def test_a_small_tune_improves_the_objective_and_writes_its_folder(tuned):
    assert tuned.evaluations == BUDGET and len(tuned.trials) == BUDGET
    assert tuned.best_objective < 0.8 * tuned.untuned_objective
    assert tuned.best["controller.R"] < 0.5  # the known direction: a lighter input weight regulates faster
    assert tuned.simulated_seconds == pytest.approx(1.0 * BUDGET)  # deterministic: one 1 s run per trial
    assert {p.name for p in tuned.folder.iterdir()} >= {"study.db", "best.yaml", "trials.csv", "convergence.png",
                                                         "slices.png", "summary.md", "tune.json"}
    rows = values(tuned.folder)
    assert [float(r["objective"]) for r in rows] == [t.objective for t in tuned.trials]
    summary = tuned.summary
    assert summary["budget"] == {"trials": BUDGET, "runs": BUDGET, "simulated_seconds": tuned.simulated_seconds}
    assert summary["untuned"]["values"] == {"controller.Q[0]": 100, "controller.R": 1.0}
    assert summary["untuned"]["engine"]["path"] == "interpreted"  # which path its runs took, and why
    assert summary["untuned"]["engine"]["reason"].startswith("a short run")
    best = fuzzy_sm.load(tuned.folder / "best.yaml")  # runs from the tune's folder
    assert best.name == tuned.scenario.name == "cartpole_lqr_tuned"
    assert yaml.safe_load(best.text)["controller"]["R"] == tuned.best["controller.R"]
    assert best.text.startswith("# Tuned by fuzzy-sm tune") and "expect" not in yaml.safe_load(best.text)


def test_a_trial_objective_does_not_depend_on_its_batch(tuned):
    """The best trial ran in a batch of four; alone, on the same seeds, it gives the same bits."""
    assert tuning.evaluate(tuned.scenario, tuned.space, "tuning") == tuned.best_objective
    assert tuning.evaluate(tuned.scenario, tuned.space, tuning.tuning_seeds(tuned.space)) == tuned.best_objective


def test_an_interrupted_tune_continues_to_the_trials_of_an_uninterrupted_one(tuned, sluggish, tmp_path):
    scenario, space = sluggish
    runs = []

    def interrupt_in_the_second_batch(n):
        runs.append(n)
        if len(runs) == 3:  # the untuned run, the first batch, then Ctrl-C during the second
            raise KeyboardInterrupt

    loaded = fuzzy_sm.load(scenario).loaded
    with pytest.raises(Interrupted, match="4 of 8 trials are kept"):
        tuning.tune_scenario(loaded, space, BUDGET, out=tmp_path, seed=3, on_runs=interrupt_in_the_second_batch)
    resumed = fuzzy_sm.tune(scenario, space, BUDGET, out=tmp_path, seed=3, progress=False)
    assert values(tmp_path) == values(tuned.folder)
    assert resumed.best == tuned.best and resumed.best_objective == tuned.best_objective


@pytest.mark.slow  # a second study: the default suite keeps the interrupted one
def test_a_larger_budget_continues_the_study_and_a_smaller_one_reads_its_first_trials(tuned, sluggish, tmp_path):
    scenario, space = sluggish
    first = fuzzy_sm.tune(scenario, space, 6, out=tmp_path, seed=3, progress=False)  # batch 1 half done
    assert [t.values for t in first.trials] == [t.values for t in tuned.trials[:6]]
    more = fuzzy_sm.tune(scenario, space, BUDGET, out=tmp_path, seed=3, progress=False)
    assert values(tmp_path) == values(tuned.folder) and more.best == tuned.best


def test_another_seed_draws_other_trials_and_a_folder_refuses_another_tune(tuned, sluggish, tmp_path):
    scenario, space = sluggish
    other = fuzzy_sm.tune(scenario, space, 4, seed=4, progress=False)  # in memory: nothing written
    assert other.folder is None and other.files == {}
    assert [t.values for t in other.trials] != [t.values for t in tuned.trials[:4]]
    with pytest.raises(tuning.TuneError, match="holds another tune"):
        fuzzy_sm.tune(scenario, space, 4, out=tuned.folder, seed=4, progress=False)


def test_the_objective_of_runs_and_its_aggregates():
    space = tuning.TuningSpace.model_validate({**SPACE, "objective": {**SPACE["objective"],
                                                                       "aggregate": {"quantile": 0.5}}})
    row = {"status": "ok", "outputs.x1.iae": 0.5, "outputs.x3.iae": 0.25, "control.isv": 1000.0}
    assert tuning.run_objective(row, space) == 0.5 + 0.25 + 0.1
    assert tuning.run_objective({**row, "status": "diverged"}, space) == 1.0e6
    assert tuning.run_objective({**row, "outputs.x3.iae": None}, space) == 1.0e6  # a metric that never came
    assert tuning.run_objective({**row, "control.isv": float("nan")}, space) == 1.0e6
    assert tuning.aggregate([1.0, 3.0, 2.0], space) == 2.0
    for how, expected in (("mean", 2.0), ("max", 3.0)):
        chosen = space.model_copy(update={"objective": space.objective.model_copy(update={"aggregate": how})})
        assert tuning.aggregate([1.0, 3.0, 2.0], chosen) == expected


def test_seeds_are_the_spaces_own_and_held_out_seeds_are_others():
    space = tuning.TuningSpace.model_validate({**SPACE, "seeds": 3, "held_out_seeds": 2})
    seeds, held_out = tuning.tuning_seeds(space), tuning.held_out_seeds(space)
    assert len(seeds) == 3 and len(held_out) == 2 and not set(seeds) & set(held_out)
    assert seeds == tuning.tuning_seeds(tuning.TuningSpace.model_validate({**SPACE, "seeds": 5}))[:3]
    with pytest.raises(ValueError, match="both a tuning and a held-out seed"):
        tuning.TuningSpace.model_validate({**SPACE, "seeds": [1, 2], "held_out_seeds": [2]})


@pytest.mark.parametrize("change, message", [
    ({"parameters": {"controller.R": {"low": 1, "high": 0.1}}}, "parameters.controller.R: expected low < high"),
    ({"parameters": {"controller.R": {"low": -1, "high": 1, "log": True}}}, "log: true needs low > 0"),
    ({"objective": {"terms": []}}, "objective.terms: "),
    ({"sampler": "random"}, "sampler: "),
    ({"batch": 0}, "batch: "),
    ({"budget": 3}, "budget: unknown key"),
])
def test_a_bad_space_is_one_line_naming_the_file_and_field(tmp_path, change, message):
    path = write(tmp_path / "bad.yaml", {**SPACE, **change})
    with pytest.raises(tuning.TuneError) as caught:
        tuning.load_space(path)
    text = str(caught.value)
    assert text.startswith(f"{path}: ") and message in text and "\n" not in text, text


def test_bundled_spaces_load_by_name_and_name_fields_of_their_scenarios():
    from fuzzy_sm.tune.outputs import get_path

    assert {"arm_vsc", "cartpole_lqr"} <= set(tuning.space_names())
    for name in tuning.space_names():
        space = tuning.load_space(name)
        assert space.path == ROOT / "scenarios" / "tuning" / f"{name}.yaml"
        raw = yaml.safe_load(space.scenario_path().read_text())
        assert all(get_path(raw, path) is not None for path in space.parameters), name
    with pytest.raises(tuning.TuneError, match="no bundled tuning space of that name.*arm_vsc"):
        tuning.load_space("arm_vcs")


def test_a_field_the_scenario_cannot_take_is_refused_before_anything_runs(sluggish, tmp_path):
    scenario, _ = sluggish
    for parameters, expected in (({"controller.Rr": {"low": 0.1, "high": 1}}, "parameters.controller.Rr: the "
                                  "scenario cartpole_lqr cannot take it (controller.Rr: unknown key)"),
                                 ({"controller.Q[7]": {"low": 0.1, "high": 1}}, "parameters.controller.Q[7]: ")):
        space = write(tmp_path / "typo.yaml", {**SPACE, "parameters": parameters})
        with pytest.raises(tuning.TuneError) as caught:
            fuzzy_sm.tune(scenario, space, 2, progress=False)
        assert str(caught.value).startswith(f"{space}: {expected}"), caught.value
    with pytest.raises(tuning.TuneError, match="budget: expected a whole number of trials >= 1, got 0"):
        fuzzy_sm.tune(scenario, sluggish[1], 0, progress=False)


def test_the_command_line_refuses_bad_input_in_one_line(sluggish, tmp_path, capsys):
    from fuzzy_sm.cli import main

    scenario, _ = sluggish
    metric = write(tmp_path / "metric.yaml", {**SPACE, "objective": {"terms": [{"metric": "outputs.x9.iae"}]}})
    for space, expected in (("arm_vcs", "arm_vcs: no bundled tuning space"),
                            (metric, f"{metric}: objective.terms[0].metric: no metric 'outputs.x9.iae'")):
        code = main(["tune", str(scenario), "--space", space, "--budget", "2", "--out", str(tmp_path / "out"),
                     "--quiet"])
        error = capsys.readouterr().err
        assert code == 2 and len(error.strip().splitlines()) == 1 and error.startswith(expected), error


def test_parameter_draws_are_the_seeds_own_and_enter_every_run(sluggish):
    """With draws, a deterministic scenario runs once per seed, each run the scenario with that seed's draw."""
    scenario, _ = sluggish
    space = tuning.TuningSpace.model_validate({**SPACE, "draws": {"plant.pole_mass": {"uniform": [0.05, 0.15]}}})
    seeds = [11, 12]
    draws = [tuning.draws_for(space, seed) for seed in seeds]
    assert draws == [tuning.draws_for(space, seed) for seed in seeds] and draws[0] != draws[1]
    base = fuzzy_sm.load(scenario)
    alone = [tuning.run_objective({"status": run.status, **_flat(run.metrics)}, space)
             for run in (fuzzy_sm.simulate(base.replace(d), seed=s) for d, s in zip(draws, seeds))]
    assert tuning.evaluate(base, space, seeds) == sum(alone) / 2


def _flat(document, prefix=""):
    flat = {}
    for key, value in document.items():
        flat.update(_flat(value, f"{prefix}{key}.") if isinstance(value, dict) else {f"{prefix}{key}": value})
    return flat


def test_without_optuna_the_tune_says_how_to_install_it(monkeypatch, sluggish):
    monkeypatch.setitem(sys.modules, "optuna", None)  # import optuna raises ImportError
    with pytest.raises(tuning.TuneError, match=r'pip install "fuzzy_sm\[tune\]"'):
        fuzzy_sm.tune(sluggish[0], sluggish[1], 2, progress=False)


def test_cma_es_without_its_package_says_how_to_install_it(monkeypatch, sluggish, tmp_path):
    monkeypatch.setitem(sys.modules, "cmaes", None)
    space = write(tmp_path / "cma.yaml", {**SPACE, "sampler": "cmaes"})
    with pytest.raises(tuning.TuneError, match=r"sampler: cmaes needs the cmaes package"):
        fuzzy_sm.tune(sluggish[0], space, 2, progress=False)


@pytest.mark.slow  # two worker processes start and run the batches (about 10 s)
def test_batches_run_in_processes_give_the_same_trials(tuned, sluggish):
    in_processes = fuzzy_sm.tune(sluggish[0], sluggish[1], BUDGET, seed=3, jobs=2, progress=False)
    assert [(t.values, t.objective) for t in in_processes.trials] == [(t.values, t.objective) for t in tuned.trials]


@pytest.mark.slow  # two CMA-ES tunes of 12 trials (about 20 s)
def test_cma_es_improves_and_resumes_to_the_trials_of_the_same_seed(sluggish, tmp_path):
    """The CMA-ES state travels in the stored trials: a study stopped after 6 trials continues identically."""
    pytest.importorskip("cmaes")
    space = write(tmp_path / "cma.yaml", {**SPACE, "sampler": "cmaes"})
    whole = fuzzy_sm.tune(sluggish[0], space, 12, seed=1, progress=False)
    fuzzy_sm.tune(sluggish[0], space, 6, seed=1, out=tmp_path / "out", progress=False)
    resumed = fuzzy_sm.tune(sluggish[0], space, 12, seed=1, out=tmp_path / "out", progress=False)
    assert [t.values for t in whole.trials] == [t.values for t in resumed.trials]
    assert len({tuple(t.values.values()) for t in whole.trials}) == 12
    assert whole.best_objective < whole.untuned_objective


@pytest.mark.slow  # a tune in a child process, killed (SIGKILL) and resumed: about 30 s
def test_a_killed_tune_resumes_to_the_trials_of_an_uninterrupted_one(tuned, sluggish, tmp_path):
    scenario, space = sluggish
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "fuzzy_sm", "tune", str(scenario), "--space", space, "--budget", str(BUDGET),
               "--seed", "3", "--out", str(out), "--quiet"]
    child = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and child.poll() is None:
            if (out / "study.db").exists() and _stored(out) >= 4:  # the first batch is saved: kill the second
                break
            time.sleep(0.05)
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait()
    assert _stored(out) < BUDGET
    done = cli("tune", scenario, "--space", space, "--budget", BUDGET, "--seed", 3, "--out", out, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert values(out) == values(tuned.folder)


def _stored(folder) -> int:
    import sqlite3

    try:
        with sqlite3.connect(f"file:{folder / 'study.db'}?mode=ro", uri=True, timeout=1) as db:
            return db.execute("select count(*) from trials where state = 'COMPLETE'").fetchone()[0]
    except sqlite3.Error:
        return 0
