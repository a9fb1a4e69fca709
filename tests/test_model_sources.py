"""Scenarios naming a package's model: ``plant: {model: {dm_control: cartpole}}`` and ``{gymnasium: ...}``
(docs/scenarios.md, "Models from installed packages"): the file found in the installed package, and one-line errors."""

import importlib.metadata
import importlib.util
from pathlib import Path

import mujoco
import pytest
import yaml
from conftest import SCENARIOS

from fuzzy_sm.plants import locate_model, model_origin, sources
from fuzzy_sm.scenario import ScenarioError, build, load_scenario_text


def installed(module: str) -> Path:
    return Path(importlib.util.find_spec(module).submodule_search_locations[0])


def scenario_text(model) -> str:
    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["plant"]["model"] = model
    for key in ("expect", "paper", "sweep"):
        data.pop(key, None)
    return yaml.safe_dump(data, sort_keys=False)


def build_error(model, tmp_path) -> ScenarioError:
    with pytest.raises(ScenarioError) as caught:
        build(load_scenario_text(scenario_text(model), tmp_path / "scenario.yaml"))
    return caught.value


@pytest.mark.parametrize("package, module, name, relative", [
    ("dm_control", "dm_control", "cartpole", "suite/cartpole.xml"),
    ("gymnasium", "gymnasium", "inverted_double_pendulum", "envs/mujoco/assets/inverted_double_pendulum.xml"),
    ("gymnasium", "gymnasium", "reacher", "envs/mujoco/assets/reacher.xml"),
])
def test_a_package_model_is_the_installed_file(package, module, name, relative):
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"{module} is not installed")
    path = locate_model({package: name})
    assert path == installed(module) / relative
    mujoco.MjModel.from_xml_path(str(path))  # it compiles where it is (dm_control's ./common includes resolve)
    origin = model_origin({package: name})
    assert origin.as_dict() == {"package": package, "version": importlib.metadata.version(module.replace("_", "-")),
                                "name": name, "file": relative}


def test_a_bundled_name_or_a_path_has_no_package():
    assert model_origin("cartpole") is None and model_origin("models/cartpole.xml") is None


def test_the_model_files_include_dm_controls_common_files():
    files = sources.model_files(locate_model({"dm_control": "cartpole"}))
    common = installed("dm_control") / "suite" / "common"
    assert files[0].name == "cartpole.xml"
    assert {common / "skybox.xml", common / "visual.xml", common / "materials.xml"} <= set(files)


def test_an_unknown_model_lists_what_the_package_has(tmp_path):
    error = build_error({"dm_control": "cartpol"}, tmp_path)
    assert error.field == "plant.model.dm_control"
    version = importlib.metadata.version("dm-control")
    assert error.message.startswith(f"dm_control {version} has no model 'cartpol' (it has: acrobot, ")
    assert "cartpole" in error.message and "\n" not in str(error)


@pytest.mark.parametrize("name", ["../suite/cartpole", "suite/cartpole", "", "cart\npole"])
def test_a_model_name_is_a_plain_name(name, tmp_path):
    error = build_error({"dm_control": name}, tmp_path)
    assert error.field == "plant.model" if not name else error.field == "plant.model.dm_control"
    assert "\n" not in str(error)


@pytest.mark.parametrize("model, message", [
    ({"mujoco_menagerie": "franka"},
     "unknown package 'mujoco_menagerie'; expected exactly one of: dm_control, gymnasium"),
    ({"dm_control": "cartpole", "gymnasium": "reacher"}, "2 packages; expected exactly one of"),
    ({}, "0 packages; expected exactly one of"),
    ({"dm_control": 3}, "dm_control: expected the name of one of dm_control's models, got 3"),
    ([1, 2], "expected a bundled model name, an MJCF path, or {<dm_control|gymnasium>: <model name>}"),
])
def test_a_bad_package_mapping_is_one_line(model, message, tmp_path):
    with pytest.raises(ScenarioError) as caught:
        load_scenario_text(scenario_text(model), tmp_path / "scenario.yaml")
    assert caught.value.field == "plant.model" and message in caught.value.message


def test_a_missing_package_says_what_to_install(tmp_path, monkeypatch):
    """Gymnasium is an optional extra: without it, one line names the file, the field and the install."""
    from dataclasses import replace

    monkeypatch.setitem(sources.PACKAGES, "gymnasium", replace(sources.PACKAGES["gymnasium"],
                                                               module="fuzzy_sm_no_such_package"))
    error = build_error({"gymnasium": "inverted_pendulum"}, tmp_path)
    assert str(error) == (f"{tmp_path / 'scenario.yaml'}: plant.model.gymnasium: gymnasium is not installed; "
                          "pip install 'fuzzy-sm[gymnasium]' (an optional extra)")


def test_the_gymnasium_extra_is_declared():
    import tomllib

    project = tomllib.loads((SCENARIOS.parent / "pyproject.toml").read_text())["project"]
    assert any(r.startswith("gymnasium") for r in project["optional-dependencies"]["gymnasium"])


def test_a_package_model_no_plant_accepts_is_refused_in_one_line(tmp_path, capsys):
    """dm_control's acrobot has no slide joint: whatever plant family takes package models, not this one."""
    from fuzzy_sm.cli import main

    path = tmp_path / "acrobot.yaml"
    path.write_text(scenario_text({"dm_control": "acrobot"}))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-video"]) == 2
    line, = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"{path}: plant.model: ")


def test_the_run_records_where_its_model_came_from(tmp_path):
    """metrics.json and run.json carry the package, version and file of a package's model (the
    plumbing, shown on the bundled cart-pole given a package origin: no plant takes a package model yet)."""
    import dataclasses
    import json

    from fuzzy_sm import runner

    data = yaml.safe_load(scenario_text("cartpole"))
    data["simulation"]["duration"] = 0.01
    data["outputs"] = {"plot": False, "video": {"enabled": False}, "csv": False}
    setup = build(load_scenario_text(yaml.safe_dump(data), tmp_path / "scenario.yaml"))
    assert setup.model_origin is None
    assert "model" not in runner.metrics_document(setup, setup.loop.run())
    origin = model_origin({"dm_control": "cartpole"})
    setup = dataclasses.replace(setup, model_origin=origin)
    out = runner.start_folder(setup, tmp_path / "out")
    runner.write_outputs(setup, setup.loop.run(), out, video=False)
    for name in ("metrics.json", "run.json"):
        assert json.loads((out / name).read_text())["model"] == origin.as_dict()


STANDARD = [("dm_control", "cartpole"), ("gymnasium", "inverted_pendulum"),
            ("gymnasium", "inverted_double_pendulum"), ("gymnasium", "reacher")]


@pytest.mark.parametrize("package, name", STANDARD)
def test_validate_takes_a_standard_model_by_package_name_and_by_path(package, name, capsys):
    """``fuzzy-sm validate PACKAGE:NAME`` reads the installed file; its path gives the same family plant."""
    from fuzzy_sm.cli import main

    path = sources.package_model(package, name).path
    for reference in (f"{package}:{name}", str(path)):
        assert main(["validate", reference, "--samples", "40"]) == 0, reference
        shown = capsys.readouterr().out
        assert path.name in shown and "FAIL" not in shown


def test_validate_refuses_dm_controls_acrobot_in_one_line(capsys):
    from fuzzy_sm.cli import main

    assert main(["validate", "dm_control:acrobot"]) == 2
    line, = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("dm_control:acrobot: structure: ") and "no slide joint" in line
