"""Scenario files: bad input is one clear line (file, field, what was expected) and exit code 2."""

import textwrap

import pytest
import yaml
from conftest import SCENARIOS, cli

from fuzzy_sm.scenario import ScenarioError, build, load_scenario

BUNDLED = SCENARIOS / "cartpole_hfsmc.yaml"


def write_variant(tmp_path, edit, name="variant.yaml"):
    data = yaml.safe_load(BUNDLED.read_text())
    edit(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def error_of(path) -> ScenarioError:
    with pytest.raises(ScenarioError) as caught:
        build(load_scenario(path))
    return caught.value


def set_key(*keys, value):
    def edit(data):
        target = data
        for key in keys[:-1]:
            target = target[key]
        target[keys[-1]] = value
    return edit


@pytest.mark.parametrize("edit, field, message", [
    (set_key("controllr", value={}), "controllr", "unknown key"),
    (set_key("controller", "gainz", value=1), "controller.gainz", "unknown key"),
    (set_key("controller", "k", value="ten"), "controller.k", "expected a number"),
    (set_key("controller", "type", value="pid"), "controller", "unknown controller type 'pid'"),
    (set_key("controller", "fuzzy", "sets", 0, "type", value="bell"), "controller.fuzzy.sets[0]", "does not match any of the expected tags"),
    (set_key("plant", "model", value="no_such_model"), "plant.model", "no bundled model 'no_such_model'"),
    (set_key("plant", "model", value="missing/cartpole.xml"), "plant.model", "MJCF file not found"),
    (set_key("plant", "pole_length", value=1.0), "plant.pole_length", "unknown plant parameter; expected one of: cart_mass"),
    (set_key("plant", "pole_mass", value=-1.0), "plant.pole_mass", "expected a positive number"),
    (set_key("disturbances", 0, "d", "d1", value="__import__('os').system('true')"), "disturbances[0].d.d1", "unknown function"),
    (set_key("disturbances", 0, "d", "d1", value="x9 + 1"), "disturbances[0].d.d1", "unknown name 'x9'"),
    (set_key("disturbances", 0, "d", "d3", value="1"), "disturbances[0].d.d3", "unknown channel"),
    (set_key("disturbances", 0, "type", value="earthquake"), "disturbances[0]", "does not match any of the expected tags"),
    (set_key("initial_state", value=[0, 0, 0]), "initial_state", "expected 4 values"),
    (set_key("initial_state", 0, value="-pi/"), "initial_state[0]", "expected a number or a constant expression"),
    (set_key("simulation", "control_period", value=0.0015), "simulation.control_period", "whole multiple"),
    (set_key("simulation", "integrator", value="RK45"), "simulation.integrator", "Input should be"),
    (set_key("simulation", "duration", value=-1), "simulation.duration", "greater than 0"),
    (set_key("outputs", "video", "camera", value="drone"), "outputs.video.camera", "no camera 'drone'"),
    (set_key("reference", value={"x2": {"type": "constant", "value": 1}}), "reference.x2", "not a tracked output"),
    (set_key("limits", value={"x7": 1}), "limits.x7", "not a state"),
    (set_key("name", value="bad name/with slash"), "name", "letters, digits"),
])
def test_bad_input_names_file_field_and_expectation(tmp_path, edit, field, message):
    path = write_variant(tmp_path, edit)
    error = error_of(path)
    assert error.file == str(path)
    assert error.field == field
    assert message in error.message
    assert "\n" not in str(error)


def test_yaml_syntax_error(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: [unclosed\n")
    with pytest.raises(ScenarioError, match=r"broken.yaml: line \d+: not valid YAML"):
        load_scenario(path)


def test_missing_required_key(tmp_path):
    path = write_variant(tmp_path, lambda d: d.pop("simulation"))
    error = error_of(path)
    assert (error.field, error.message) == ("simulation", "required key is missing")


def test_model_path_relative_to_the_scenario(tmp_path, root):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "mine.xml").write_text((root / "models" / "cartpole.xml").read_text())
    path = write_variant(tmp_path, set_key("plant", "model", value="models/mine.xml"))
    setup = build(load_scenario(path))
    assert setup.model_path == (tmp_path / "models" / "mine.xml").resolve()


def test_model_that_does_not_compile(tmp_path):
    (tmp_path / "bad.xml").write_text("<mujoco model='cartpole'><worldbody><body><joint type='hinge'/></body>")
    path = write_variant(tmp_path, set_key("plant", "model", value="bad.xml"))
    error = error_of(path)
    assert error.field == "plant.model" and "MuJoCo cannot compile bad.xml" in error.message


def test_parameter_overrides_reach_the_model_and_the_plant(tmp_path):
    path = write_variant(tmp_path, set_key("plant", value={"model": "cartpole", "pole_mass": 0.1, "gravity": "9.81"}))
    setup = build(load_scenario(path))
    assert setup.model.body("pole").mass[0] == 0.1
    assert setup.plant.pole_mass == 0.1 and setup.plant.gravity == 9.81


def test_numbers_accept_constant_expressions():
    config = load_scenario(BUNDLED).config
    assert config.initial_state[0] == pytest.approx(-0.5235987755982988, rel=1e-15)


@pytest.mark.parametrize("edit, expected", [
    (set_key("controller", "k", value="ten"), "controller.k: expected a number"),
    (set_key("disturbances", 0, "d", "d1", value="open('x')"), "disturbances[0].d.d1: unknown function 'open'"),
])
def test_cli_prints_one_line_and_exits_2(tmp_path, edit, expected):
    path = write_variant(tmp_path, edit)
    done = cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"{path}: {expected}")
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists()  # nothing ran


def test_cli_missing_scenario_file(tmp_path):
    done = cli("run", tmp_path / "nope.yaml")
    assert done.returncode == 2
    assert done.stderr.strip() == f"{tmp_path / 'nope.yaml'}: file not found"


def test_cli_usage_error_is_bad_input():
    done = cli("run")
    assert done.returncode == 2 and "Traceback" not in done.stderr


def test_every_bundled_scenario_is_valid():
    for path in sorted(SCENARIOS.glob("*.yaml")):
        build(load_scenario(path))


def test_documented_example_in_readme_is_valid(root, tmp_path):
    # The README's scenario-format example is a complete, valid scenario.
    text = (root / "README.md").read_text()
    start = text.index("```yaml\n", text.index("## Scenario format")) + len("```yaml\n")
    example = textwrap.dedent(text[start : text.index("```", start)])
    path = tmp_path / "example.yaml"
    path.write_text(example)
    build(load_scenario(path))
