"""Equal-budget comparisons (fuzzy_sm/fair.py) and the pages' tuned column (fuzzy_sm/reproduce_tuned.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

import fuzzy_sm
from fuzzy_sm import bundled
from fuzzy_sm.errors import InputError
from fuzzy_sm.fair import TUNED_SUFFIX, _at, check_equal_terms, compare_tuned, flat_row, held_out_objective
from fuzzy_sm.reproduce import _by_system, bundled_papers, write_summary
from fuzzy_sm.reproduce_tuned import TunedOrdering, TunedPaper, TunedSystem, contenders_of, tuned_section, tuned_verdict
from fuzzy_sm.scenario import load_scenario, load_scenario_data
from fuzzy_sm.sweep import set_path
from fuzzy_sm.tune import evaluate, held_out_seeds, load_space, space_names, tuning_seeds

SPACES = sorted(bundled.folder("scenarios/tuning").glob("*.yaml"))


@pytest.mark.parametrize("path", SPACES, ids=lambda p: p.stem)
def test_every_bundled_space_names_real_keys_of_its_scenario(path):
    """Every tuned path leads to a number the scenario file sets (no path that a sweep would create anew),
    the published value lies within the bounds, and both bounds make a scenario that builds."""
    space = load_space(path)
    scenario = fuzzy_sm.load(space.scenario_path())
    assert scenario.name == path.stem  # a space is named after the scenario it tunes
    raw = yaml.safe_load(scenario.text)
    for key, bound in space.parameters.items():
        value = _at(raw, key)  # a number, or a per-joint list the tuned number replaces (both joints alike)
        values = value if isinstance(value, list) else [value]
        assert values and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values), \
            f"{path.name}: {key} is not set in {scenario.path.name}"
        for v in values:
            assert bound.low <= v <= bound.high, f"{path.name}: {key} = {v} outside [{bound.low}, {bound.high}]"
    for end in ("low", "high"):  # validated as the tune sets them (building would run the noise's sizing runs)
        data = yaml.safe_load(scenario.text)
        for key, bound in space.parameters.items():
            set_path(data, key, getattr(bound, end))
        changed = load_scenario_data(data, scenario.path)
        for key, bound in space.parameters.items():
            assert _at(yaml.safe_load(changed.text), key) == getattr(bound, end)


def test_every_paper_contender_has_a_space_shared_with_its_rival():
    """Each paper's proposal and comparison on each system are tuned alike: the same objective, seeds and
    the same bounds on every gain both have."""
    names = set(space_names())
    checked = 0
    for paper_id, scenarios in bundled_papers(bundled.folder("scenarios")).items():
        for system, members in _by_system(scenarios):
            contenders, missing = contenders_of(members, names)
            assert not missing, f"paper {paper_id}: no tuning space for {missing}"
            spaces = [load_space(s.name) for s in contenders]
            tuning, held_out = check_equal_terms(spaces)
            assert not set(tuning) & set(held_out)
            for key in set.intersection(*(set(s.parameters) for s in spaces)):
                assert len({s.parameters[key].model_dump_json() for s in spaces}) == 1, (paper_id, key)
            checked += len(contenders)
    assert checked >= 9  # papers 000, 002, 003 and both systems of 004 have two contenders, paper 001 one


def test_spaces_that_differ_in_objective_or_seeds_are_refused():
    first = load_space("arm_vsc")
    other = load_space("arm_fbsa_vsc")
    check_equal_terms([first, other])
    heavier = other.model_copy(update={"objective": other.objective.model_copy(update={"failed": 1.0e3})})
    with pytest.raises(InputError, match="objective: differs"):
        check_equal_terms([first, heavier])
    fewer = other.model_copy(update={"held_out_seeds": 2})
    with pytest.raises(InputError, match="held_out_seeds: differs"):
        check_equal_terms([first, fewer])


def _short(tmp_path: Path, name: str, duration: float = 0.02) -> Path:
    """A bundled arm scenario cut short, its noise load a fixed std (the bundled one sizes it from a 3 s run)."""
    data = yaml.safe_load((bundled.folder("scenarios") / f"{name}.yaml").read_text())
    data["simulation"]["duration"] = duration
    data["outputs"] = {"video": {"enabled": False}, "plot": False, "csv": False}  # the runs' own figures: not tested here
    data.pop("expect", None)
    data.pop("paper", None)
    for joint in data["disturbances"][0]["torque"].values():
        joint.pop("rms_of")
        joint["std"] = 20.0
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _space(tmp_path: Path, name: str) -> Path:
    data = yaml.safe_load((bundled.folder("scenarios/tuning") / f"{name}.yaml").read_text())
    data.update(scenario=f"{name}.yaml", seeds=1, held_out_seeds=2, batch=2)
    path = tmp_path / f"space_{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def tuned_arm(tmp_path_factory):
    """arm_vsc against arm_fbsa_vsc, 0.02 s each, tuned with 2 trials on one seed, judged on two held-out seeds."""
    folder = tmp_path_factory.mktemp("fair")
    scenarios = [_short(folder, n) for n in ("arm_vsc", "arm_fbsa_vsc")]
    spaces = [_space(folder, n) for n in ("arm_vsc", "arm_fbsa_vsc")]
    out = folder / "out"
    result = fuzzy_sm.compare(scenarios, out, tune=spaces, budget=2)
    return result, scenarios, spaces, out


def test_compare_tune_puts_untuned_and_tuned_side_by_side_on_held_out_seeds(tuned_arm):
    result, scenarios, spaces, out = tuned_arm
    names = [r.setup.scenario.name for r in result.comparison.results]
    assert names == ["arm_vsc", "arm_vsc" + TUNED_SUFFIX, "arm_fbsa_vsc", "arm_fbsa_vsc" + TUNED_SUFFIX]
    space = load_space(spaces[0])
    tuning, held_out = tuning_seeds(space), held_out_seeds(space)
    assert result.tuning_seeds == tuning and result.held_out_seeds == held_out
    assert len(held_out) == 2 and not set(tuning) & set(held_out)
    for name in names:  # every column ran on the held-out seeds, none on a tuning seed
        assert sorted(p.name for p in (out / name).glob("seed_*")) == sorted(f"seed_{s}" for s in held_out)
    for c in result.contenders:
        assert c.result.evaluations == 2  # the same budget for both
        assert (out / "tune" / c.untuned.name / "study.db").is_file()
    table = (out / "comparison.md").read_text()
    assert "untuned and tuned on equal budget" in table and "2 trials" in table
    assert "arm_fbsa_vsc_tuned" in table and "held-out seeds" in table
    summary = json.loads((out / "tuned.json").read_text())
    assert summary["budget"] == 2 and summary["held_out_seeds"] == held_out
    assert [c["scenario"] for c in summary["contenders"]] == ["arm_vsc", "arm_fbsa_vsc"]


def test_held_out_objective_is_the_tunes_own_evaluation(tuned_arm):
    """The objective the table reports from the held-out runs equals fuzzy_sm.tune.evaluate on those seeds."""
    result, scenarios, spaces, _ = tuned_arm
    contender = result.contenders[0]
    assert contender.objectives[0] == evaluate(contender.untuned, contender.space, result.held_out_seeds)
    documents = next(r.runs for r in result.comparison.results if r.setup.scenario.name == "arm_vsc")
    assert held_out_objective(documents, contender.space) == contender.objectives[0]


@pytest.mark.slow  # a second tune and comparison, both read back from the folders
def test_compare_tune_again_reuses_the_tunes(tuned_arm):
    result, scenarios, spaces, out = tuned_arm
    again = fuzzy_sm.compare(scenarios, out, tune=spaces, budget=2)
    assert [c.best for c in again.contenders] == [c.best for c in result.contenders]
    assert [c.objectives for c in again.contenders] == [c.objectives for c in result.contenders]


def test_compare_tune_refuses_a_missing_space_before_tuning(tmp_path):
    scenario = _short(tmp_path, "arm_vsc")
    with pytest.raises(InputError, match="one tuning space per scenario"):
        compare_tuned([load_scenario(scenario)], [], 2, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_flat_row_names_metrics_as_sweep_columns():
    assert flat_row({"status": "ok", "outputs": {"x1": {"iae": 0.5}}, "control": {"isv": 3.0}}) == {
        "status": "ok", "outputs.x1.iae": 0.5, "control.isv": 3.0}


def _ordering(label, untuned, tuned):
    """An ordering whose paper ranks the proposal lower (0 vs 16), with our held-out values."""
    holds = lambda pair: pair[0] < pair[1]  # noqa: E731
    return TunedOrdering(label, "p", "c", (0.0, 16.0), untuned, tuned, holds(untuned), holds(tuned))


def test_an_ordering_that_survives_tuning():
    orderings = [_ordering("overshoot", (1.0, 17.0), (0.5, 3.0))]
    assert [o.fate for o in orderings] == ["survives tuning"]
    assert tuned_verdict(orderings) == ("survives tuning", "1 of 1 orderings hold with both contenders tuned")


def test_an_ordering_that_tuning_reverses():
    orderings = [_ordering("overshoot of s1", (1.0, 17.0), (4.0, 2.0)),
                 _ordering("overshoot of s2", (1.0, 17.0), (1.0, 2.0))]
    verdict, detail = tuned_verdict(orderings)
    assert verdict == "reversed by tuning"
    assert detail == "1 of 2 orderings hold with both contenders tuned; reversed by tuning: overshoot of s1"


def test_orderings_that_hold_only_when_tuned_fail_either_way_or_partly():
    appears = _ordering("IAE", (5.0, 1.0), (1.0, 2.0))
    fails = _ordering("ISV", (5.0, 1.0), (5.0, 1.0))
    survives = _ordering("ITAE", (1.0, 2.0), (1.0, 2.0))
    assert tuned_verdict([appears, survives])[0] == "holds only when tuned"
    assert tuned_verdict([fails])[0] == "fails either way"
    verdict, detail = tuned_verdict([appears, fails, survives])
    assert verdict == "partly holds" and "holds only when tuned: IAE" in detail and "fails either way: ISV" in detail
    assert tuned_verdict([])[0] == "no ordering to judge"


def test_the_tuned_section_and_the_summary_carry_the_tuned_column(tmp_path):
    orderings = [_ordering("overshoot", (1.0, 17.0), (4.0, 2.0))]
    verdict, detail = tuned_verdict(orderings)
    contender = {"scenario": "p", "trials": 24, "runs": 48, "simulated_seconds": 144.0, "objective": (1.0, 0.5),
                 "best": {"controller.K1": 12.5}, "kept_published": False}
    system = TunedSystem("two-link arm", [contender], [], orderings, verdict, detail, [1, 2], [3, 4], tmp_path)
    paper = TunedPaper("004", 24, [system], 61.0)
    text = "\n".join(tuned_section(paper))
    assert "## Tuned on equal budget" in text and "### Verdict on the two-link arm: reversed by tuning" in text
    assert "| as published | holds | tuned on equal budget | holds | fate |" in text
    assert "| overshoot | p | c | 0 vs 16 | 1 vs 17 | yes | 4 vs 2 | no | reversed by tuning |" in text
    assert "`controller.K1` = 12.5" in text and "24 trials" in text
    (tmp_path / "004.json").write_text(json.dumps({"paper": "004", "title": "t", "verdict": "reproduced", "detail": "",
                                                    "claims": [1, 1], "orderings": [1, 1], "tuned": paper.summary()}))
    readme = write_summary(tmp_path).read_text()
    assert "| tuned on equal budget |" in readme and "| reversed by tuning |" in readme


def test_a_tuned_section_is_kept_beside_its_page_and_shown_while_its_ground_holds(tmp_path):
    """reproduce without --tuned shows what a --tuned run kept; a changed scenario or space makes it out of date."""
    from fuzzy_sm.reproduce_tuned import TunedPaper
    from fuzzy_sm.tuned_sections import save_section, section_fingerprint, stored_section
    from fuzzy_sm.scenario import load_scenario

    folder = bundled.folder("scenarios")
    scenarios = [load_scenario(folder / "arm_vsc.yaml"), load_scenario(folder / "arm_fbsa_vsc.yaml")]
    fingerprint = section_fingerprint(scenarios)
    paper = TunedPaper("004", 24, [], 12.0, [], 10.0)
    save_section(paper, fingerprint, tmp_path)
    kept = stored_section("004", fingerprint, tmp_path)
    assert kept.markdown() == paper.markdown() and kept.summary() == paper.summary()
    assert stored_section("003", fingerprint, tmp_path) is None  # nothing kept for that paper
    changed = [scenarios[0].__class__(scenarios[0].config, scenarios[0].path, scenarios[0].text + "\n# edited\n"),
               scenarios[1]]
    assert section_fingerprint(changed) != fingerprint
    stale = stored_section("004", section_fingerprint(changed), tmp_path)
    assert stale.summary() is None and "out of date" in " ".join(stale.markdown())
    spaces = tmp_path / "spaces"
    spaces.mkdir()
    (spaces / "arm_vsc.yaml").write_text("name: arm_vsc\n")
    assert section_fingerprint(scenarios, spaces) != section_fingerprint(scenarios, tmp_path / "none")
