"""Plugins: a controller, a metric and a disturbance kind of a user's own, from a file outside the package,
with no edit to it."""

import json

import pytest
import yaml
from conftest import ROOT, cli

from fuzzy_sm import plugins, register_controller
from fuzzy_sm.errors import InputError
from fuzzy_sm.registry import CONTROLLERS, DISTURBANCES, METRICS, REFERENCES, SIGNALS, RegistryError
from fuzzy_sm.scenario import ScenarioError, build, load_scenario

EXAMPLE = ROOT / "docs" / "examples"


def short_example(tmp_path, duration=0.3, example="my_controller"):
    """A copy of ``docs/examples/<example>.yaml`` cut to ``duration`` seconds, without plots or video."""
    data = yaml.safe_load((EXAMPLE / f"{example}.yaml").read_text())
    data["simulation"]["duration"] = duration
    data["outputs"] = {"plot": False, "video": {"enabled": False}}
    path = tmp_path / f"{example}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture
def clean_registries():
    """Registrations a test makes in this process are undone after it."""
    before = [(registry, set(registry)) for registry in (CONTROLLERS, METRICS, DISTURBANCES, REFERENCES, SIGNALS)]
    loaded = list(plugins._loaded)
    yield
    for registry, names in before:
        for name in set(registry) - names:
            registry.unregister(name)
    plugins._loaded[:] = loaded


def test_a_user_controller_and_metric_run_from_the_cli_with_a_plugin_file(tmp_path):
    scenario = short_example(tmp_path)
    out = tmp_path / "out"
    done = cli("run", scenario, "--plugin", EXAMPLE / "my_controller.py", "--out", out, "--no-video")
    assert done.returncode == 0, done.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert metrics["outputs"]["x1"]["mean_abs_error"] > 0  # the plugin's metric, beside the built-in ones
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert "s1" in header and "s2" in header  # the plugin controller's own signals are logged


def test_without_the_plugin_the_type_is_unknown_in_one_line_naming_the_option(tmp_path):
    done = cli("run", short_example(tmp_path), "--out", tmp_path / "out", "--no-video")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "unknown controller type 'boundary_layer_smc'" in lines[0] and "--plugin" in lines[0]


def test_a_user_controller_from_python(tmp_path, clean_registries):
    plugins.load_plugin(EXAMPLE / "my_controller.py")
    assert "boundary_layer_smc" in CONTROLLERS and "mean_abs_error" in METRICS
    result = build(load_scenario(short_example(tmp_path))).loop.run()
    assert result.status == "ok" and len(result.log) == 3000
    plugins.load_plugin(EXAMPLE / "my_controller.py")  # a second load is harmless


def test_a_plugin_that_fails_to_load_is_one_line(tmp_path, clean_registries):
    broken = tmp_path / "broken.py"
    broken.write_text("raise RuntimeError('no\\nluck')\n")
    with pytest.raises(InputError, match=r"broken.py: --plugin: loading it failed: RuntimeError: no luck"):
        plugins.load_plugin(broken)
    done = cli("run", short_example(tmp_path), "--plugin", broken, "--out", tmp_path / "out")
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr
    with pytest.raises(InputError, match="file not found"):
        plugins.load_plugin(tmp_path / "missing.py")
    with pytest.raises(InputError, match="neither a .py file nor a module"):
        plugins.load_plugin("no_such_module_here")


def test_registrations_are_checked(clean_registries):
    class NotAController:
        pass

    with pytest.raises(RegistryError, match="is not a controller"):
        register_controller(NotAController)
    with pytest.raises(RegistryError, match="already registered"):
        CONTROLLERS.register("lqr", NotAController)
    with pytest.raises(RegistryError, match="identifier"):
        CONTROLLERS.register("no spaces", NotAController)


def test_a_scenario_never_names_code(tmp_path):
    data = yaml.safe_load(short_example(tmp_path).read_text())
    data["controller"]["type"] = "docs.examples.my_controller.BoundaryLayerSMC"
    path = tmp_path / "dotted.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match="unknown controller type"):
        load_scenario(path)


def test_worker_processes_load_the_plugins_of_the_run(tmp_path):
    """A worker started fresh (not forked) has only the built-in types until it loads the run's plugins."""
    code = ("from fuzzy_sm.registry import CONTROLLERS\n"
            "from fuzzy_sm.sweep.execution import _start_worker\n"
            "assert 'boundary_layer_smc' not in CONTROLLERS\n"
            f"_start_worker(None, ({str(EXAMPLE / 'my_controller.py')!r},))\n"
            "assert 'boundary_layer_smc' in CONTROLLERS\n")
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr


def test_a_comparison_in_two_processes_runs_plugin_controllers(tmp_path):
    first = short_example(tmp_path)
    data = yaml.safe_load(first.read_text())
    data["name"], data["controller"]["k"] = "stiffer", [80, 40]
    second = tmp_path / "stiffer.yaml"
    second.write_text(yaml.safe_dump(data, sort_keys=False))
    done = cli("compare", first, second, "--jobs", "2", "--no-video", "--out", tmp_path / "out",
               "--plugin", EXAMPLE / "my_controller.py")
    assert done.returncode == 0, done.stderr
    assert "x1: mean \\|e\\|" in (tmp_path / "out" / "comparison.md").read_text()  # the plugin's metric, in the table


def test_a_user_plant_class_realises_models_of_its_name(tmp_path, clean_registries):
    from fuzzy_sm.plants import CartPole, load
    from fuzzy_sm.registry import PLANTS, register_plant

    class MyCartPole(CartPole):
        """The bundled cart-pole's equations under another model name."""

        model_name = "my_cartpole"

    xml = (ROOT / "models" / "cartpole.xml").read_text()
    path = tmp_path / "mine.xml"
    path.write_text(xml.replace('model="cartpole"', 'model="my_cartpole"', 1))
    register_plant(MyCartPole)
    try:
        model, plant, _ = load(str(path))
        assert isinstance(plant, MyCartPole) and plant.n_states == 4
    finally:
        PLANTS.unregister("my_cartpole")
    with pytest.raises(RegistryError, match="is not a plant"):
        register_plant(object)


def short_disturbance_example(tmp_path, duration=0.3):
    return short_example(tmp_path, duration, example="my_disturbance")


def test_a_user_disturbance_kind_runs_from_the_cli_with_a_plugin_file(tmp_path):
    out = tmp_path / "out"
    done = cli("run", short_disturbance_example(tmp_path), "--plugin", EXAMPLE / "my_disturbance.py", "--out", out,
               "--no-video")
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "metrics.json").read_text())["status"] == "ok"
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert "sine_push1_force" in header  # the plugin's disturbance is logged like a built-in push


def test_without_the_plugin_the_disturbance_type_is_unknown_in_one_line_naming_the_option(tmp_path):
    done = cli("run", short_disturbance_example(tmp_path), "--out", tmp_path / "out", "--no-video")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "disturbances[0]" in lines[0] and "'sine_push'" in lines[0] and "--plugin" in lines[0]


def test_a_user_disturbance_kind_from_python(tmp_path, clean_registries):
    plugins.load_plugin(EXAMPLE / "my_disturbance.py")
    assert "sine_push" in DISTURBANCES
    result = build(load_scenario(short_disturbance_example(tmp_path, duration=1.0))).loop.run()
    assert result.status == "ok" and len(result.log) == 1000
    force = result.log["sine_push1_force"]
    assert 0.45 < force.max() <= 0.5 and force[0] == 0.0  # 0.5 N sin(2 pi t): zero at t = 0, its peak at 0.25 s


def test_a_user_disturbance_kind_is_validated_like_a_built_in_one(tmp_path, clean_registries):
    plugins.load_plugin(EXAMPLE / "my_disturbance.py")
    data = yaml.safe_load(short_disturbance_example(tmp_path).read_text())
    data["disturbances"][0]["frequency"] = -1
    data["disturbances"][0]["colour"] = "red"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ScenarioError, match=r"bad.yaml: disturbances\[0\]\.frequency: .*greater than 0"):
        load_scenario(path)
    data["disturbances"][0]["frequency"] = 1
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ScenarioError, match=r"bad.yaml: disturbances\[0\]\.colour: unknown key"):
        load_scenario(path)
    del data["disturbances"][0]["colour"]
    data["disturbances"][0]["body"] = "wheel"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ScenarioError, match=r"disturbances\[0\]\.body: no body 'wheel'"):
        build(load_scenario(path))


def test_signal_and_reference_kinds_registered_in_python_validate_and_run(tmp_path, clean_registries):
    from typing import Literal

    from fuzzy_sm import register_reference, register_signal
    from fuzzy_sm.schema import Number, Strict
    from fuzzy_sm.sim.references import Constant
    from fuzzy_sm.sim.signals import Signal

    class Ramp(Signal):
        def __init__(self, slope):
            self.slope = slope

        def value(self, step, t, environment):
            return self.slope * t

    class RampConfig(Strict):
        type: Literal["ramp"]
        slope: Number

    class HoldConfig(Strict):
        type: Literal["hold"]
        at: Number

    register_signal(RampConfig, lambda spec, seed, context, where: Ramp(spec.slope), random=False)
    register_reference(HoldConfig, lambda spec, context, where: Constant(spec.at))
    data = yaml.safe_load(short_disturbance_example(tmp_path).read_text())
    data["disturbances"] = [{"type": "acceleration", "d": {"d1": {"type": "ramp", "slope": 0.1}}}]
    data["reference"] = {"x3": {"type": "hold", "at": 0.01}}
    path = tmp_path / "ramp.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    setup = build(load_scenario(path))
    result = setup.loop.run()
    assert result.status == "ok" and not setup.stochastic
    assert result.log["d1"][-1] == pytest.approx(0.1 * 0.299)
    data["disturbances"][0]["d"]["d1"]["slope"] = "steep"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ScenarioError, match=r"ramp.yaml: disturbances\[0\]\.d\.d1\.slope: "):
        load_scenario(path)
    data["disturbances"][0]["d"]["d1"] = {"type": "pink"}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ScenarioError, match=r"d1: expected an expression or a signal \{type: random_steps \| "
                                            r"white_noise \| ramp, \.\.\.\} \(a plugin adds more: --plugin FILE\)"):
        load_scenario(path)


def test_the_plugin_docs_say_what_a_plugin_may_register():
    """The plugins' docstring names every registration the registry offers; the CLI page says disturbances too;
    ``help(fuzzy_sm.register_metric)`` gives the metric function's signature and what each argument is."""
    import fuzzy_sm
    from fuzzy_sm import registry

    offered = [name for name in registry.__all__ if name.startswith("register_")] + ["register_metric"]
    assert [name for name in offered if name not in plugins.__doc__] == []
    assert "disturbance" in (ROOT / "docs" / "cli.md").read_text().split("--plugin FILE_OR_MODULE", 1)[1][:300]
    doc = fuzzy_sm.register_metric.__doc__
    assert "function(t, e, context)" in doc and "MetricContext" in doc
    assert all(f"* ``{arg}``:" in doc for arg in ("t", "e", "context"))
