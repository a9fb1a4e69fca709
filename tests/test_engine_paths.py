"""Every run records which form of the closed loop ran it; a plugin's controller is compiled like a bundled one
(or says once why not); a plugin's disturbance the engine cannot apply is refused when the scenario is built."""

import json
import math
import sys

import numpy as np
import pytest
import yaml
from conftest import ROOT, SCENARIOS, cli

import fuzzy_sm
from fuzzy_sm import plugins, runner
from fuzzy_sm.compare import engine_notes, markdown_table, with_engine
from fuzzy_sm.compiled import CompiledPart
from fuzzy_sm.engine import paths
from fuzzy_sm.fuzzy.kernels import njit
from fuzzy_sm.provenance import read_stamp, recorded_engine
from fuzzy_sm.registry import CONTROLLERS, DISTURBANCES
from fuzzy_sm.scenario import ScenarioError, build, load_scenario
from fuzzy_sm.sim.disturbances import DisturbanceSet

EXAMPLE = ROOT / "docs" / "examples"


@pytest.fixture
def super_twisting():
    """The example plugin loaded (its registration undone after the test)."""
    loaded = list(plugins._loaded)
    plugins.load_plugin(EXAMPLE / "super_twisting.py")
    yield CONTROLLERS["super_twisting"]
    CONTROLLERS.unregister("super_twisting")
    plugins._loaded[:] = loaded


@pytest.fixture
def fresh_stderr(monkeypatch):
    """What was said once in this process is forgotten for the test."""
    monkeypatch.setattr(paths, "_said", set())


def short(path, duration, tmp_path, disturbed=True, **changes):
    data = yaml.safe_load(path.read_text())
    data["simulation"]["duration"] = duration
    if not disturbed:
        data.pop("disturbances", None)
    data["outputs"] = {"plot": False, "video": {"enabled": False}}
    for key, value in changes.items():
        data["controller"][key] = value
    out = tmp_path / path.name
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_scenario(out)


def test_run_json_and_the_python_run_record_the_path_and_older_run_json_stays_readable(tmp_path, monkeypatch):
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")
    run = fuzzy_sm.simulate(fuzzy_sm.load(SCENARIOS / "cartpole_lqr.yaml").replace(
        {"simulation.duration": 0.05, "outputs.plot": False, "outputs.csv": False}))
    assert run.engine == {"path": "interpreted", "reason": "FUZZY_SM_BACKEND=numpy selects the Python path"}
    run.save(tmp_path / "run")
    stamp = read_stamp(tmp_path / "run")
    assert stamp["engine"] == run.engine and recorded_engine(stamp) == run.engine
    older = {k: v for k, v in stamp.items() if k != "engine"}  # a run.json written before runs recorded it
    (tmp_path / "run" / "run.json").write_text(json.dumps(older))
    assert recorded_engine(read_stamp(tmp_path / "run")) is None
    assert runner.finished(run.setup, tmp_path / "run", video=False) is not None  # still vouches for its folder
    assert runner.engine_text(run.engine) == "interpreted: FUZZY_SM_BACKEND=numpy selects the Python path"


def test_the_comparison_table_has_the_path_and_its_summary_the_reasons():
    base = {"status": "ok", "diverged_at": None, "outputs": {}, "control": {}}
    documents = [with_engine(base, {"path": "compiled", "reason": None}),
                 with_engine(base, {"path": "interpreted", "reason": "the X has no compiled form (compiled_step)"}),
                 with_engine(base, None)]  # a reused folder of an older version
    table = markdown_table(["a", "b", "c"], documents)
    assert "| engine path | compiled | interpreted | - |" in table
    notes = engine_notes(["a", "b", "c"], documents)
    assert "- b: interpreted: the X has no compiled form (compiled_step)" in notes and "- a" not in notes


def test_sweep_rows_record_each_runs_path():
    from fuzzy_sm.sweep.execution import execute_chunk

    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["simulation"]["duration"] = 0.05
    rows = execute_chunk(yaml.safe_dump(data), str(SCENARIOS / "cartpole_lqr.yaml"), [(0, 0, {}), (1, 1, {})])
    assert [r["engine_path"] for r in rows] == ["interpreted"] * 2
    assert all(r["engine_reason"].startswith("a short run") for r in rows)  # the default suite's threshold


def test_the_super_twisting_plugin_runs_compiled_and_agrees_with_its_interpreted_run_to_the_bit(
        super_twisting, fresh_stderr, tmp_path, monkeypatch, capsys):
    """The one case of the default suite that compiles a loop for a plugin (2 s of simulated time, without the
    disturbances, whose kernel the loop would compile too: the slow suite runs the whole scenario)."""
    loaded = short(EXAMPLE / "super_twisting.yaml", 2.0, tmp_path, disturbed=False)
    compiled_setup = build(loaded)
    compiled_setup.loop.engine.compile_min_steps = 0  # the default suite raises the threshold: lowered here
    compiled = compiled_setup.loop.run()
    assert compiled.engine == {"path": "compiled", "reason": None}
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")
    interpreted_setup = build(loaded)
    interpreted = interpreted_setup.loop.run()
    assert interpreted.engine["path"] == "interpreted"
    assert compiled.status == interpreted.status == "ok" and len(compiled.log) == 2000
    for group in ("x", "u", "signals"):
        np.testing.assert_array_equal(getattr(compiled.log, group), getattr(interpreted.log, group))
    np.testing.assert_array_equal(compiled_setup.controller.v, interpreted_setup.controller.v)  # the state left
    assert capsys.readouterr().err == ""  # nothing to say about a plugin that compiles


class NoAttribute:
    """Stands for the mistake: a step reading an attribute numba does not know."""


@njit
def _untypable_step(t, x, r, r_dot, r_ddot, u, signals, gains):
    u[0] = gains.no_such_thing * x[0]


def _uncompilable(base):
    class UntypableSTA(base):
        """The example's law, with a compiled step numba cannot type."""

        def compiled_step(self):
            return CompiledPart(_untypable_step, (np.ones(2),))

    return UntypableSTA


def test_a_plugin_controller_that_cannot_compile_runs_interpreted_and_says_why_once(
        super_twisting, fresh_stderr, tmp_path, capsys):
    loaded = short(EXAMPLE / "super_twisting.yaml", 0.05, tmp_path)
    setup = build(loaded)
    cls = _uncompilable(super_twisting)
    setup.loop.controller.__class__ = cls
    setup.loop.engine.compile_min_steps = 0
    first, second = setup.loop.run(), setup.loop.run()
    assert first.engine["path"] == second.engine["path"] == "interpreted"
    assert first.engine["reason"].startswith("the UntypableSTA's compiled_step does not compile: TypingError")
    said = capsys.readouterr().err.strip().splitlines()
    assert len(said) == 1 and "UntypableSTA" in said[0] and "Python path" in said[0]
    assert first.status == "ok" and math.isfinite(first.log.u[-1, 0])


def test_a_numpy_only_plugin_controller_says_once_that_it_has_no_compiled_step(fresh_stderr, tmp_path, capsys):
    loaded = list(plugins._loaded)
    try:
        plugins.load_plugin(EXAMPLE / "my_controller.py")
        setup = build(short(EXAMPLE / "my_controller.yaml", 0.002, tmp_path))
        results = [setup.loop.run() for _ in range(2)]
    finally:
        plugins._loaded[:] = loaded
    assert {r.engine["reason"] for r in results} == {"the BoundaryLayerSMC has no compiled form (compiled_step)"}
    said = capsys.readouterr().err.strip().splitlines()
    assert len(said) == 1 and said[0].startswith("fuzzy-sm: the BoundaryLayerSMC has no compiled form")


PUSH_PLUGIN = '''
from typing import Literal

import numpy as np

from fuzzy_sm import register_disturbance
from fuzzy_sm.schema import Strict


class BigPushConfig(Strict):
    type: Literal["big_push"]
    force: float


class BigPush:
    """Not one of the engine's runtime disturbances: it would act on nothing."""

    def __init__(self, force):
        self.force, self.name = force, "big_push"


register_disturbance(BigPushConfig, lambda spec, context, where, index: BigPush(spec.force))
'''


def test_a_plugin_disturbance_the_engine_cannot_apply_is_refused_at_load(tmp_path):
    plugin = tmp_path / "big_push.py"
    plugin.write_text(PUSH_PLUGIN)
    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["disturbances"] = [{"type": "big_push", "force": 1.0e6}]
    data["simulation"]["duration"] = 0.05
    scenario = tmp_path / "pushed.yaml"
    scenario.write_text(yaml.safe_dump(data, sort_keys=False))
    loaded = list(plugins._loaded)
    try:
        plugins.load_plugin(plugin)
        with pytest.raises(ScenarioError, match=r"pushed.yaml: disturbances\[0\]: the 'big_push' builder of the "
                                                r"plugin .*big_push.py returned a BigPush; expected one of .*BodyWrench"):
            build(load_scenario(scenario))
        setup = build(load_scenario(SCENARIOS / "cartpole_lqr.yaml"))
        with pytest.raises(TypeError, match="not BigPush"):  # nor does the engine's set ignore one
            DisturbanceSet(setup.model, setup.plant, [sys.modules[DISTURBANCES.entry("big_push").module].BigPush(1e6)],
                           1e-3)
    finally:
        DISTURBANCES.unregister("big_push")
        plugins._loaded[:] = loaded


@pytest.mark.slow
def test_the_cli_refuses_such_a_disturbance_in_one_line_with_exit_2(tmp_path):
    plugin = tmp_path / "big_push.py"
    plugin.write_text(PUSH_PLUGIN)
    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["disturbances"] = [{"type": "big_push", "force": 1.0e6}]
    scenario = tmp_path / "pushed.yaml"
    scenario.write_text(yaml.safe_dump(data, sort_keys=False))
    done = cli("run", scenario, "--plugin", plugin, "--out", tmp_path / "out", "--no-video")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "big_push" in lines[0] and "BigPush" in lines[0], done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "out" / "run.json").exists()


@pytest.mark.slow
def test_the_super_twisting_example_from_the_cli_records_compiled_and_equals_its_interpreted_run(tmp_path):
    """The whole example scenario (30 s, with its disturbances), as the docs run it, on both paths."""
    import os

    scenario, plugin = EXAMPLE / "super_twisting.yaml", EXAMPLE / "super_twisting.py"
    compiled = cli("run", scenario, "--plugin", plugin, "--out", tmp_path / "compiled", "--no-video")
    assert compiled.returncode == 0 and compiled.stderr == "", compiled.stderr
    env = {**os.environ, "FUZZY_SM_BACKEND": "numpy"}
    import subprocess
    import sys

    interpreted = subprocess.run([sys.executable, "-m", "fuzzy_sm", "run", str(scenario), "--plugin", str(plugin),
                                  "--out", str(tmp_path / "interpreted"), "--no-video"], capture_output=True,
                                 text=True, cwd=ROOT, env=env, timeout=600)
    assert interpreted.returncode == 0, interpreted.stderr
    stamps = [read_stamp(tmp_path / name) for name in ("compiled", "interpreted")]
    assert stamps[0]["engine"] == {"path": "compiled", "reason": None}
    assert stamps[1]["engine"] == {"path": "interpreted", "reason": "FUZZY_SM_BACKEND=numpy selects the Python path"}
    assert "compiled)" in compiled.stdout  # the summary line says the path
    metrics = [json.loads((tmp_path / name / "metrics.json").read_text()) for name in ("compiled", "interpreted")]
    assert metrics[0] == metrics[1] and metrics[0]["status"] == "ok"
    logs = [np.load(tmp_path / name / "log.npz") for name in ("compiled", "interpreted")]
    for key in logs[0].files:
        np.testing.assert_array_equal(logs[0][key], logs[1][key])


def test_a_metric_that_cannot_be_computed_is_refused_when_registered():
    with pytest.raises(ValueError, match="a metric's function"):
        fuzzy_sm.register_metric("not_a_function", 3.0)
    with pytest.raises(ValueError, match="'output' or 'control'"):
        fuzzy_sm.register_metric("of_nothing", lambda t, e, context: 0.0, kind="state")


def test_the_controller_base_class_states_the_compiled_step_contract():
    from fuzzy_sm.control import Controller

    assert Controller.compiled_step is not None and "compiled_step" in Controller.__doc__
    contract = Controller.compiled_step.__doc__
    assert "function(t, x, r, r_dot, r_ddot, u, signals, *args)" in contract and "in place" in contract
    assert "(n_states,)" in contract and "float64" in contract
