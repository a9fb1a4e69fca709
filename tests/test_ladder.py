"""Robustness ladders (docs/ladder.md): loading with one-line errors, runs up a ladder, breaks, reuse, the page section."""

import json
import shutil
from pathlib import Path

import pytest
import yaml

from fuzzy_sm import bundled
from fuzzy_sm.cli import main
from fuzzy_sm.errors import Interrupted
from fuzzy_sm.ladder import LadderError, bundled_ladders, groups_of, judge, load_ladder, papers, run_scenarios
from fuzzy_sm.ladder import execution
from fuzzy_sm.ladder.definition import Breaks, Level, level_text
from fuzzy_sm.ladder.report import bench_section
from fuzzy_sm.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]

TINY = """name: tiny
description: two rungs of the scenario as published, the metric of interest and one bound
metric: {path: outputs.x1.iae, label: x1 IAE}
levels:
  - {name: ideal}
  - {name: again, label: the same again}
breaks:
  above: {control.max_abs: %s}
"""


def short(folder: Path, source: str, name: str, duration: float) -> Path:
    """A bundled scenario cut to ``duration`` seconds, without its paper and expect blocks."""
    data = yaml.safe_load((ROOT / "scenarios" / f"{source}.yaml").read_text())
    data.update(name=name)
    data["simulation"]["duration"] = duration
    for key in ("paper", "expect"):
        data.pop(key, None)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    """Two short contenders (one holds the pole, one is paper 001's printed design, which falls at 0.745 s)
    up the tiny ladder, run once for the module."""
    folder = tmp_path_factory.mktemp("ladder")
    holds = short(folder, "cartpole_lqr", "short_lqr", 0.3)
    falls = short(folder, "cartpole_hfsmc_printed", "short_printed", 1.0)
    (folder / "tiny.yaml").write_text(TINY % 1.0e6)
    seen = []
    results, files = run_scenarios([load_scenario(holds), load_scenario(falls)], folder / "out",
                                   ladder=folder / "tiny.yaml", on_run=lambda *a: seen.append(a))
    return folder, results[0], files, seen


@pytest.mark.parametrize("text, expected", [
    ("name: x\nmetric: {path: a, label: b}\nlevels: [{name: ideal}]\nbogus: 1\n", "bogus: unknown key"),
    ("name: x\nlevels: [{name: ideal}]\n", "metric: required key is missing"),
    ("name: x\nmetric: {path: a, label: b}\nlevels: []\n", "levels: List should have at least 1 item"),
    ("name: x\nmetric: {path: a, label: b}\nlevels: [{name: ideal}, {name: ideal}]\n", "two levels named 'ideal'"),
    ("name: x\nmetric: {path: a, label: b}\nlevels: [{name: ../up}]\n", "levels[0].name: expected letters"),
    ("name: x\nmetric: {path: a, label: b}\nlevels: [{name: a}]\nbreaks: {above: {m: high}}\n", "breaks.above.m"),
    ("name: [x\n", "not valid YAML"),
    ("- a list\n", "expected a YAML mapping"),
])
def test_a_bad_ladder_is_one_line_naming_the_file_and_the_field(tmp_path, text, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(LadderError) as caught:
        load_ladder(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: ") and expected in message and "\n" not in message


def test_the_command_line_says_a_bad_ladder_in_one_line_and_exits_2(tmp_path, capsys):
    (tmp_path / "bad.yaml").write_text("name: x\nlevels: [{name: ideal}]\n")
    assert main(["ladder", "cartpole_lqr", "--ladder", str(tmp_path / "bad.yaml"), "--out", str(tmp_path)]) == 2
    error = capsys.readouterr().err.strip()
    assert error == f"{tmp_path / 'bad.yaml'}: metric: required key is missing"
    assert main(["ladder", "cartpole_lqr", "--ladder", "no_such_ladder"]) == 2
    assert "expected one of: cartpole," in capsys.readouterr().err
    assert main(["ladder", "--paper", "999"]) == 2
    assert "no bundled scenario reproduces paper '999'" in capsys.readouterr().err
    assert not list(tmp_path.glob("runs"))  # nothing ran


def test_a_level_that_makes_a_contender_invalid_fails_before_any_run(tmp_path):
    (tmp_path / "broken.yaml").write_text(
        "name: broken\nmetric: {path: a, label: b}\nlevels: [{name: ideal}, {name: odd, sensors: {bogus: 1}}]\n")
    with pytest.raises(LadderError, match=r"broken.yaml: levels\[1\] \(odd\) on cartpole_lqr: .*(bogus|sensors)"):
        run_scenarios([load_scenario(bundled.resolve("cartpole_lqr"))], tmp_path / "out", ladder=tmp_path / "broken.yaml")
    assert not (tmp_path / "out").exists()


def test_a_level_replaces_the_contenders_sections_and_writes_only_metrics():
    text = "name: s\nsensors: {delay: 1}\nactuators: {lag: 0.1}\noutputs: {video: {fps: 10}}\n"
    ideal = yaml.safe_load(level_text(text, Level(name="ideal")))
    assert "sensors" not in ideal and "actuators" not in ideal
    assert ideal["outputs"] == {"video": {"fps": 10, "enabled": False}, "plot": False, "csv": False}
    noisy = yaml.safe_load(level_text(text, Level(name="n", sensors={"jitter": 0.0})))
    assert noisy["sensors"] == {"jitter": 0.0} and "actuators" not in noisy


def test_judge_breaks_on_status_and_on_the_bounds_and_says_what_it_could_not_measure():
    ladder = load_ladder(bundled.resolve("cartpole", ("ladders",)))[0].model_copy(
        update={"breaks": Breaks(above={"control.x": 10.0}, below={"control.y": 1.0})})
    assert judge(ladder, {"status": "diverged", "diverged_at": 0.5}) == (True, "diverged at 0.5 s", [])
    assert judge(ladder, {"status": "ok", "control": {"x": 11.0, "y": 2.0}})[:2] == (True, "control.x = 11 > 10")
    assert judge(ladder, {"status": "ok", "control": {"x": 9.0, "y": 0.5}})[:2] == (True, "control.y = 0.5 < 1")
    assert judge(ladder, {"status": "ok", "control": {"x": 9.0}}) == (False, None, ["control.y"])


def test_contenders_run_up_the_ladder_and_the_table_says_where_each_breaks(bench):
    folder, result, files, seen = bench
    assert result.contenders == ["short_lqr", "short_printed"]
    assert [result.breaks_at(0), result.breaks_at(1)] == [None, 0]  # the printed design falls on the first level
    falls = result.outcomes[1][0]
    assert falls.status == "diverged" and falls.why == "diverged at 0.745 s"
    holds = result.outcomes[0]
    assert holds[0].value == holds[1].value > 0  # the same scenario twice: the same bits
    assert len(seen) == 4 and not any(outcome.reused for *_, outcome in seen)
    document = json.loads(files["json"].read_text())
    assert document["systems"][0]["contenders"][1]["breaks_at"] == "ideal"
    table = files["table"].read_text()
    assert "| short_printed | - | ✗ diverged at 0.745 s | ✗ diverged at 0.745 s | ideal |" in table
    assert "| short_lqr | - |" in table and "survives every level" in table
    assert files["plot"].read_bytes()[:4] == b"\x89PNG"
    run = folder / "out" / "runs" / "tiny" / "again" / "short_lqr"
    assert {p.name for p in run.iterdir()} == {"scenario.yaml", "metrics.json", "log.npz", "run.json"}


def test_a_second_call_reuses_every_run_and_a_tighter_bound_breaks_the_holder(bench):
    folder, first, _, _ = bench
    (folder / "tighter.yaml").write_text(TINY.replace("name: tiny", "name: tiny") % 1.0e-3)
    seen = []
    shutil.copy(folder / "tighter.yaml", folder / "tiny.yaml")  # the same ladder name: its runs are reused
    results, _ = run_scenarios([load_scenario(folder / "short_lqr.yaml")], folder / "out", ladder=folder / "tiny.yaml",
                               on_run=lambda *a: seen.append(a))
    assert len(seen) == 2 and all(outcome.reused for *_, outcome in seen)
    assert results[0].breaks_at(0) == 0 and results[0].outcomes[0][0].why.startswith("control.max_abs = ")
    assert results[0].outcomes[0][0].value == first.outcomes[0][0].value
    (folder / "tiny.yaml").write_text(TINY % 1.0e6)


def test_ctrl_c_keeps_the_finished_runs_and_the_same_call_resumes(tmp_path, monkeypatch):
    path = short(tmp_path, "cartpole_lqr", "short_lqr", 0.2)
    (tmp_path / "tiny.yaml").write_text(TINY % 1.0e6)
    real, calls = execution._run_rung, []

    def stopped_on_the_second(*args):
        calls.append(args)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(execution, "_run_rung", stopped_on_the_second)
    with pytest.raises(Interrupted, match="1 of 2 ladder runs are finished and kept"):
        run_scenarios([load_scenario(path)], tmp_path / "out", ladder=tmp_path / "tiny.yaml")
    monkeypatch.setattr(execution, "_run_rung", real)
    seen = []
    run_scenarios([load_scenario(path)], tmp_path / "out", ladder=tmp_path / "tiny.yaml", on_run=lambda *a: seen.append(a))
    assert [outcome.reused for *_, outcome in seen] == [True, False]


def test_every_bundled_ladder_loads_and_every_paper_contender_has_one():
    for name in bundled_ladders():
        ladder, path, _ = load_ladder(name)
        assert path.parent == bundled.folder("scenarios") / "ladders"
        assert ladder.model in bundled.names("models") and ladder.levels[0].sensors is None
        assert ladder.breaks.above  # a bound on chattering besides divergence
    found = papers()
    assert sorted(found) == ["000", "001", "002", "003", "004"]
    assert [g[0].name for g in groups_of(found["004"])] == ["continuum3", "two_link_arm"]
    assert "continuum_vsc_noiseless" not in [s.name for s in found["004"]]  # the same controller as continuum_vsc


def _ladder_json(docs: Path, paper_id: str, fingerprint: str) -> None:
    system = {"ladder": "cartpole", "ladder_file": "scenarios/ladders/cartpole.yaml", "fingerprint": fingerprint,
              "metric": {"path": "outputs.x1.iae", "label": "x1 IAE", "log": True},
              "levels": [{"name": "ideal", "label": "ideal"}, {"name": "noise", "label": "noise",
                                                               "sensors": {"delay": 1}}],
              "breaks": {"status": "not ok", "above": {"control.total_variation_rate": 1.5e4}, "below": {}},
              "contenders": [{"scenario": "cartpole_hfsmc", "role": "proposed", "breaks_at": "noise",
                              "why": "diverged at 2 s",
                              "levels": [{"level": "ideal", "status": "ok", "diverged_at": None, "value": 0.13,
                                          "broken": False, "why": None},
                                         {"level": "noise", "status": "diverged", "diverged_at": 2.0, "value": None,
                                          "broken": True, "why": "diverged at 2 s"}]}],
              "notes": []}
    (docs / paper_id).mkdir(parents=True, exist_ok=True)
    (docs / paper_id / "ladder.json").write_text(json.dumps({"paper": paper_id, "command": "fuzzy-sm ladder --paper 001 "
                                                             "--jobs 2", "wall_time_s": 12.0, "systems": [system]}))


def test_the_page_section_shows_a_current_ladder_and_refuses_a_stale_one(tmp_path):
    from fuzzy_sm.ladder.report import _current_fingerprints

    assert bench_section("001", tmp_path) is None  # no ladder.json: no section
    _ladder_json(tmp_path, "001", _current_fingerprints("001")["cartpole"])
    section = bench_section("001", tmp_path)
    assert section.startswith("## Survives a bench")
    assert "`cartpole_hfsmc` (proposed): breaks at **noise** (diverged at 2 s)" in section
    assert "| cartpole_hfsmc | proposed | 0.13 | ✗ diverged at 2 s | noise |" in section
    assert "![robustness ladder](001/ladder.png)" in section and "`sensors: {delay: 1}`" in section
    _ladder_json(tmp_path, "001", "0123456789abcdef")  # a scenario or the ladder changed since
    stale = bench_section("001", tmp_path)
    assert "out of date" in stale and "fuzzy-sm ladder --paper 001" in stale and "|" not in stale


def test_every_level_of_every_bundled_ladder_makes_a_valid_scenario_of_its_contenders():
    """Each ladder's levels built on one contender of its system (the sections' own checks: joint names,
    encoders on hinges, a lag only where the inputs are MuJoCo motors), on contenders quick to build (no noise
    sized by another run)."""
    from fuzzy_sm.ladder.execution import plan_rungs

    cheap = {"cartpole": "cartpole_hsmc", "double_pendulum_cart": "dip_smc", "two_link_arm": "arm_vsc_noiseless",
             "continuum3": "continuum_vsc_noiseless"}
    assert sorted(cheap) == sorted(bundled_ladders())
    groups = [(*load_ladder(name), [load_scenario(bundled.resolve(scenario))]) for name, scenario in cheap.items()]
    for ladder, _, _, (contender,) in groups:
        assert groups_of([contender])[0][0].name == ladder.name  # the ladder --paper gives it
    rungs = plan_rungs(groups, Path("unused"))
    assert len(rungs) == sum(len(ladder.levels) for ladder, *_ in groups)
    top = [r for r in rungs if r.level == len(groups[r.group][0].levels) - 1]
    assert len(top) == 4 and all(r.setup.loop.sensors is not None and r.setup.loop.actuation is not None for r in top)
