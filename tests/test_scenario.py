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
    # The scenario-format page's example is a complete, valid scenario.
    text = (root / "docs" / "scenarios.md").read_text()
    start = text.index("```yaml\n") + len("```yaml\n")
    example = textwrap.dedent(text[start : text.index("```", start)])
    path = tmp_path / "example.yaml"
    path.write_text(example)
    build(load_scenario(path))


# --- issue 12: input that used to end in a traceback is one line and exit 2 --------------------
def cli_in_process(path, tmp_path, capsys) -> tuple[int, list[str]]:
    """``fuzzy-sm run PATH`` as the command line runs it, in this process: exit code and stderr lines."""
    from fuzzy_sm.cli import main

    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--no-video"])
    return code, [line for line in capsys.readouterr().err.splitlines() if line.strip()]


def variant_of(scenario, tmp_path, edit):
    data = yaml.safe_load((SCENARIOS / scenario).read_text())
    edit(data)
    path = tmp_path / f"variant_{scenario}"
    path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=10**6))
    return path


def set_text(*keys, text):
    """An edit that writes raw YAML text for one value (what safe_dump cannot produce, such as 5000 digits)."""
    marker = "__RAW_VALUE__"

    def edit(data):
        set_key(*keys, value=marker)(data)
    edit.raw = (marker, text)
    return edit


DEEP_UNARY, DEEP_SUM = "-" * 995 + "x1", "1+" * 999 + "1"


@pytest.mark.parametrize("scenario, edit, field, message", [
    *[("cartpole_hfsmc.yaml", set_key("simulation", key, value=value), f"simulation.{key}", "finite")
      for key in ("duration", "timestep", "control_period") for value in (float("inf"), float("nan"))],
    ("arm_vsc.yaml", set_key("disturbances", 0, "torque", "j1", "sample_time", value=float("inf")),
     "disturbances[0].torque.j1.sample_time", "finite"),
    ("cartpole_hfsmc.yaml", set_key("controller", "k", value=10**400), "controller.k", "too large"),
    ("cartpole_hfsmc.yaml", set_text("controller", "k", text="1" * 5000), "yaml", "not a usable value"),
    ("cartpole_hfsmc.yaml", set_key("controller", "k", value="1" * 400 + "*2"), "controller.k", "too large"),
    ("cartpole_hfsmc.yaml", set_key("disturbances", 0, "d", "d1", value="1" * 400 + "*x1"),
     "disturbances[0].d.d1", "too large"),
    ("cartpole_hfsmc.yaml", set_key("disturbances", 0, "d", "d1", value=DEEP_UNARY), "disturbances[0].d.d1",
     "nested deeper than 100"),
    ("cartpole_hfsmc.yaml", set_key("controller", "k", value=DEEP_SUM), "controller.k", "nested deeper than 100"),
    ("cartpole_hfsmc.yaml", set_key("initial_state", 0, value="(" * 500 + "1" + ")" * 500), "initial_state[0]",
     "nested"),
    ("dip_tet2fnn.yaml", set_key("controller", "network", "sets", value=1.0e12), "controller.network.sets",
     "less than or equal to 100"),
    ("cartpole_hfsmc.yaml", lambda d: d["controller"]["fuzzy"]["sets"].extend(d["controller"]["fuzzy"]["sets"] * 20),
     "controller.fuzzy.sets", "at most 100"),
    ("cartpole_hfsmc.yaml", lambda d: d["controller"]["fuzzy"]["sets"].extend(d["controller"]["fuzzy"]["sets"] * 2),
     "controller", "ceiling of 20000 rules"),
    ("cartpole_afhtsmc.yaml", set_key("controller", "surface", "q", value=0), "controller.surface.q",
     "greater than or equal to 1"),
    ("cartpole_hfsmc.yaml", set_key("controller", "type", value=[1, 2]), "controller", "unknown controller type [1, 2]"),
    ("cartpole_hfsmc.yaml", set_key("controller", value=[1, 2]), "controller", "valid dictionary"),
    ("cartpole_hfsmc.yaml", lambda d: d["controller"].pop("type"), "controller", "type: required key is missing"),
    ("cartpole_hfsmc.yaml", set_key("plant", "model", value="m" * 300 + ".xml"), "plant.model", "too long"),
    ("arm_vsc.yaml", set_key("disturbances", 0, "torque", "j1", "rms_of", "scenario", value="s" * 300 + ".yaml"),
     "disturbances[0].torque.j1.rms_of.scenario", "too long"),
    ("cartpole_hfsmc.yaml", set_key("name", value=".."), "name", "plain file name"),
    ("cartpole_hfsmc.yaml", set_key("name", value="."), "name", "plain file name"),
    ("cartpole_hfsmc.yaml", set_key("name", value="n" * 101), "name", "at most 100 characters"),
    ("dip_lqr.yaml", set_key("controller", "Q", value=float("inf")), "controller.Q", "finite"),
    ("dip_lqr.yaml", set_key("controller", "Q", value=-1), "controller", "LQR design failed"),
    ("dip_lqr.yaml", set_key("controller", "R", value=[[1, 2], [3]]), "controller", "expected a number"),
    ("arm_pd.yaml", set_key("variations", 0, "value", value={"type": "random_steps", "low": -1e308, "high": 1e308,
                                                              "period": 0.001}),
     "variations[0].value", "wider than a float"),
    ("cartpole_hfsmc.yaml", set_key("disturbances", 0, "d", "d1",
                                    value={"type": "white_noise", "power": 1, "bandwidth": 1e-320}),
     "disturbances[0].d.d1", "not finite"),
    ("cartpole_hfsmc.yaml", set_key("plant", "a\nb", value=1), "plant.'a\\nb'", "unprintable character"),
])
def test_once_a_traceback_now_one_line_and_exit_2(tmp_path, capsys, scenario, edit, field, message):
    path = variant_of(scenario, tmp_path, edit)
    if hasattr(edit, "raw"):
        path.write_text(path.read_text().replace(*edit.raw))
    code, lines = cli_in_process(path, tmp_path, capsys)
    assert code == 2 and len(lines) == 1, lines
    assert lines[0].startswith(f"{path}: {field}: ") and message in lines[0], lines[0]
    assert len(lines[0]) < 400


def test_an_expression_that_tries_to_run_code_runs_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for attempt in ("__import__('os').system('touch PWNED')", "().__class__.__bases__", "lambda: 1",
                    "[x1 for x1 in (1,)]", "x1.real"):
        path = variant_of("cartpole_hfsmc.yaml", tmp_path, set_key("disturbances", 0, "d", "d1", value=attempt))
        code, lines = cli_in_process(path, tmp_path, capsys)
        assert code == 2 and len(lines) == 1 and "disturbances[0].d.d1" in lines[0], lines
    assert not list(tmp_path.rglob("PWNED"))


def test_a_huge_constant_power_is_not_a_number(tmp_path, capsys):
    for power in ("9**9**9", "10**10**10"):
        path = variant_of("cartpole_hfsmc.yaml", tmp_path, set_key("controller", "k", value=power))
        code, lines = cli_in_process(path, tmp_path, capsys)
        expected = (f"{path}: controller.k: expected a number or a constant expression such as "
                    f"'pi/6': {power!r} is not a finite number")
        assert code == 2 and lines == [expected], lines


def test_every_bundled_scenario_dumps_without_a_serializer_warning():
    # A validated signal kind (random_steps in arm_smc's variations) reaches the signal union's discriminator as a
    # model when the scenario is dumped (the tuner's fingerprint): pydantic warned on the console in every tune.
    import warnings

    import fuzzy_sm

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in fuzzy_sm.bundled_scenarios():
            fuzzy_sm.load(name).loaded.config.model_dump_json()
