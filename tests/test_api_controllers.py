"""Controllers as plain Python objects from the Python API (issue 29): a function, a Controller instance,
named controllers in ``compare``, a scenario from a mapping, the log as pandas, installed plugins, and
the one-line error of a controller's wrong ``u``. Every run here is 0.3 s of cart-pole on the Python path."""

import json

import numpy as np
import pytest
import yaml
from conftest import cli

import fuzzy_sm
from fuzzy_sm.control import Controller
from fuzzy_sm.errors import ControllerOutputError, InputError
from fuzzy_sm.scenario import ScenarioError

DURATION = 0.3


@pytest.fixture(scope="module")
def short():
    return fuzzy_sm.load("cartpole_hfsmc").replace({"simulation.duration": DURATION,
                                                    "outputs": {"plot": False, "video": {"enabled": False}}})


def pd(t, x):
    """A plain PD on the pole angle (x1) and its rate (x2): what a user would write first."""
    return [-(40.0 * x[0] + 8.0 * x[1])]


class PD(Controller):
    """The same law as a Controller instance, with an integral as its own state (kept after the run)."""

    title = "PD with a counter"

    def __init__(self, plant, control_period):
        super().__init__(plant, control_period)
        self.calls = 0

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period)

    def reset(self, batch_shape=()):
        self.calls = 0

    def compute(self, t, x, reference):
        self.calls += 1
        return np.array(pd(t, x))


def test_a_function_is_a_controller_and_the_run_says_it_ran_interpreted(short, tmp_path):
    run = fuzzy_sm.simulate(short, controller=pd)
    assert run.status == "ok" and len(run) == round(DURATION / short.control_period)
    x = run.x
    assert np.array_equal(run.u[:, 0], -(40.0 * x[:, 0] + 8.0 * x[:, 1]))  # the function's u, row for row
    assert run.engine["path"] == "interpreted" and "'pd'" in run.engine["reason"]
    assert run.scenario.text == short.text  # the scenario as given; what is recorded names the function:
    run.save(tmp_path / "saved")
    saved = (tmp_path / "saved" / "scenario.yaml").read_text()
    assert saved.startswith("# controller: replaced in Python by the Python function 'pd'")
    recorded = json.loads((tmp_path / "saved" / "run.json").read_text())
    assert recorded["engine"] == run.engine
    # A function taking a third argument gets the reference sample.
    seen = []
    fuzzy_sm.simulate(short, controller=lambda t, x, reference: seen.append(reference.value.shape) or [0.0])
    assert seen[0] == (len(short.plant().output_names),)


def test_a_controller_instance_replaces_the_block_and_keeps_its_state(short):
    controller = PD(short.plant(), short.control_period)
    run = fuzzy_sm.simulate(short, controller=controller)
    assert controller.calls == len(run) and run.status == "ok"
    assert np.array_equal(run.u, fuzzy_sm.simulate(short, controller=pd).u)  # the same law, the same bits
    assert run.engine["path"] == "interpreted" and "PD" in run.engine["reason"]
    with pytest.raises(ScenarioError, match=r"has dt = 0.002 s; this scenario's control period is 0.001 s"):
        fuzzy_sm.simulate(short, controller=PD(short.plant(), 0.002))
    with pytest.raises(InputError, match="PD is a class; pass an instance"):
        fuzzy_sm.simulate(short, controller=PD)


@pytest.mark.parametrize("returned, got", [
    (lambda t, x: [1.0, 2.0], r"shape \(2,\)"),
    (lambda t, x: 1.0, r"shape \(\) \(a scalar\)"),  # refused for a one-input plant too: u is (n_inputs,)
    (lambda t, x: None, "a NoneType, not a numpy array"),
])
def test_a_wrong_u_is_one_line_naming_the_controller_and_the_shape_expected(short, returned, got):
    with pytest.raises(ControllerOutputError, match=got) as caught:
        fuzzy_sm.simulate(short, controller=returned, name="mine")
    line = str(caught.value)
    assert "\n" not in line and line.startswith("the controller function 'mine': returned u of ")
    assert "expected shape (1,) = (n_inputs,)" in line


def test_a_registered_controller_with_a_wrong_u_is_one_line_on_the_command_line(tmp_path, capsys, short):
    """The command line's own main, in this process (a subprocess would cost 10 s here)."""
    from fuzzy_sm.cli import main
    from fuzzy_sm.registry import CONTROLLERS

    plugin = tmp_path / "wrong.py"
    plugin.write_text(
        "from typing import Literal\n"
        "import numpy as np\n"
        "from fuzzy_sm import register_controller\n"
        "from fuzzy_sm.control import Controller\n"
        "from fuzzy_sm.schema import Strict\n"
        "class TwoInputs(Controller):\n"
        "    title = 'two inputs for a one-input plant'\n"
        "    class Config(Strict):\n"
        "        type: Literal['two_inputs']\n"
        "    @classmethod\n"
        "    def from_config(cls, config, plant, control_period):\n"
        "        return cls(plant, control_period)\n"
        "    def reset(self, batch_shape=()):\n"
        "        pass\n"
        "    def compute(self, t, x, reference):\n"
        "        return np.zeros(2)\n"
        "register_controller(TwoInputs, 'two_inputs')\n")
    scenario = tmp_path / "s.yaml"
    data = yaml.safe_load(short.text)
    data["controller"] = {"type": "two_inputs"}
    scenario.write_text(yaml.safe_dump(data))
    try:
        code = main(["run", str(scenario), "--plugin", str(plugin), "--out", str(tmp_path / "out"), "--no-video"])
    finally:
        CONTROLLERS.unregister("two_inputs")
    errors = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("fuzzy-sm: the TwoInputs")]
    assert code == 2 and len(errors) == 1, errors  # the other line: it runs interpreted (said once per process)
    assert "the controller TwoInputs: returned u of shape (2,) at t = 0; expected shape (1,)" in errors[0]
    assert not (tmp_path / "out" / "run.json").exists()


def test_load_takes_a_mapping_with_the_one_line_errors_of_a_file(short):
    data = yaml.safe_load(short.text)
    assert fuzzy_sm.load(data).config == short.config
    data["simulation"]["duration"] = np.float64(-1.0)  # numpy values are taken, as in Scenario.replace
    with pytest.raises(ScenarioError) as caught:
        fuzzy_sm.load(data)
    assert str(caught.value).startswith("<mapping>: simulation.duration: ") and "\n" not in str(caught.value)
    with pytest.raises(ScenarioError, match=r"^experiments/mine.yaml: simulation.duration: "):
        fuzzy_sm.load(data, source="experiments/mine.yaml")
    with pytest.raises(InputError, match="expected a bundled scenario's name, a path or a mapping"):
        fuzzy_sm.load(3)


def test_installed_plugins_load_from_python_and_unknown_types_advise_load_plugin(tmp_path, monkeypatch):
    """An entry point of the fuzzy_sm.plugins group (faked here) is loaded by fuzzy_sm.load, as by fuzzy-sm."""
    import importlib.metadata

    from fuzzy_sm import plugins
    from fuzzy_sm.registry import METRICS

    data = yaml.safe_load(fuzzy_sm.load("cartpole_hfsmc").text)
    data["controller"] = {"type": "no_such_controller"}
    with pytest.raises(ScenarioError) as caught:
        fuzzy_sm.load(data)
    assert "fuzzy_sm.load_plugin(FILE)" in str(caught.value) and "--plugin" not in str(caught.value)

    (tmp_path / "fake_fuzzy_sm_plugin.py").write_text(
        "calls = []\n"
        "def register():\n"
        "    from fuzzy_sm import register_metric\n"
        "    calls.append(1)\n"
        "    register_metric('fake_entry_point_metric', lambda *a, **k: 0.0)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    entry = importlib.metadata.EntryPoint("fake", "fake_fuzzy_sm_plugin:register", plugins.ENTRY_POINT_GROUP)
    monkeypatch.setattr(importlib.metadata, "entry_points",
                        lambda group=None: [entry] if group == plugins.ENTRY_POINT_GROUP else [])
    monkeypatch.setattr(plugins, "_installed_done", False)
    try:
        fuzzy_sm.load("cartpole_hfsmc")
        fuzzy_sm.load("cartpole_hfsmc")  # once per process
        import fake_fuzzy_sm_plugin

        assert fake_fuzzy_sm_plugin.calls == [1] and "fake_entry_point_metric" in METRICS
    finally:
        METRICS.unregister("fake_entry_point_metric")


def test_compare_runs_named_controllers_on_one_scenario(short, tmp_path, monkeypatch):
    import fuzzy_sm.plots

    monkeypatch.setattr(fuzzy_sm.plots, "plot_comparison", lambda *a, **k: None)  # 1 s each, tested elsewhere
    own = yaml.safe_load(short.text)["controller"]
    reused = {}
    controllers = {"mine": pd, "hfsmc": None, "block": own}
    for _ in range(2):
        comparison = fuzzy_sm.compare(short, tmp_path / "cmp", controllers=controllers,
                                      on_run=lambda name, seed, metrics, was: reused.setdefault(name, []).append(was))
    assert comparison.table.splitlines()[0] == "| metric | mine | hfsmc | block |"
    mine, hfsmc, block = comparison.results
    assert np.array_equal(mine.log.u, fuzzy_sm.simulate(short, controller=pd).u)
    assert not np.array_equal(mine.log.u, hfsmc.log.u)
    assert np.array_equal(hfsmc.log.u, block.log.u)  # the scenario's own block, given as a mapping
    assert mine.engine["path"] == "interpreted" and "'mine'" in mine.engine["reason"]
    # Python controllers are rerun (their code is not in the scenario's text); the others are reused.
    assert reused == {"mine": [False, False], "hfsmc": [False, True], "block": [False, True]}
    assert (tmp_path / "cmp" / "mine" / "scenario.yaml").read_text().startswith("# controller: replaced in Python")
    with pytest.raises(ScenarioError, match="controllers.bad: expected None"):
        fuzzy_sm.compare(short, tmp_path / "bad", controllers={"ok": None, "bad": 3})
    with pytest.raises(ScenarioError, match="named controllers run on one scenario; got 2"):
        fuzzy_sm.compare([short, short], tmp_path / "bad", controllers={"a": None, "b": pd})


def test_the_log_as_named_groups_and_as_a_pandas_frame(short, monkeypatch):
    import sys

    from fuzzy_sm.errors import DependencyError

    run = fuzzy_sm.simulate(short, controller=pd)
    groups = run.groups()
    assert list(groups) == ["t", "x", "reference", "u", "disturbance", "signals", "qpos"]  # no sensors, no actuators
    assert groups["x"].names == run.state_names and np.array_equal(groups["x"].values[:, 0], run["x1"])
    assert groups["qpos"].values.shape == (len(run), len(groups["qpos"].names))
    monkeypatch.setitem(sys.modules, "pandas", None)  # as if it were not installed
    with pytest.raises(DependencyError, match=r"pip install 'fuzzy-sm\[pandas\]'"):
        run.to_pandas()
    monkeypatch.undo()
    pandas = pytest.importorskip("pandas", reason="pandas is an optional extra: pip install 'fuzzy-sm[pandas]'")
    frame = run.to_pandas()
    assert isinstance(frame, pandas.DataFrame) and frame.index.name == "t"
    assert list(frame.columns) == list(run.names[1:])
    assert np.array_equal(frame.index.to_numpy(), run.t) and np.array_equal(frame["u"].to_numpy(), run["u"])


def _guide_block() -> str:
    """The first Python block of docs/examples/README.md's "Your controller as a Python function"."""
    from conftest import ROOT

    page = (ROOT / "docs" / "examples" / "README.md").read_text()
    section = page.split("# Your controller as a Python function", 1)[1]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def _run_guide_block(code: str, folder, monkeypatch, capsys) -> str:
    import fuzzy_sm.plots

    monkeypatch.setattr(fuzzy_sm.plots, "plot_comparison", lambda *a, **k: None)  # 1 s, tested elsewhere
    exec(compile(code.replace('"runs/mine_vs_hfsmc"', repr(str(folder))), "guide", "exec"), {})
    return capsys.readouterr().out


def test_the_guide_block_runs(tmp_path, monkeypatch, capsys):
    short_and_quiet = '"simulation.duration": 0.4, "outputs": {"plot": False, "video": {"enabled": False}}'
    code = _guide_block().replace('"simulation.duration": 3', short_and_quiet)
    printed = _run_guide_block(code, tmp_path / "cmp", monkeypatch, capsys)
    assert printed.startswith("ok ") and (tmp_path / "cmp" / "mine" / "run.json").exists()


@pytest.mark.slow
def test_the_guide_block_prints_what_the_page_says(tmp_path, monkeypatch, capsys):
    code = _guide_block()
    claimed = code.split("# ok ", 1)[1].split("\n", 1)[0]
    assert _run_guide_block(code, tmp_path / "cmp", monkeypatch, capsys).split() == ["ok", claimed]
