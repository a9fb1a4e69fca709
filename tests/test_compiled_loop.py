"""The compiled closed loop (docs/engine.md, "The compiled path") against the Python path of the same engine."""

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

from fuzzy_sm import compiled
from fuzzy_sm.engine import batch as batch_module
from fuzzy_sm.engine import core
from fuzzy_sm.engine.batch import run_threaded
from fuzzy_sm.scenario import LoadedScenario, Scenario, build

pytestmark = pytest.mark.skipif(not compiled.available(), reason=str(compiled.UNAVAILABLE))


@pytest.fixture(autouse=True)
def compile_short_runs(monkeypatch):
    """These short runs take the compiled path (a run takes it from ``COMPILE_MIN_STEPS`` steps on)."""
    from fuzzy_sm.engine import compiled as engine_compiled

    monkeypatch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 0)


def loaded(name, duration, **changes):
    raw = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    raw["simulation"]["duration"] = duration
    for key, value in changes.items():
        raw[key] = value
    return LoadedScenario(Scenario.model_validate(raw), SCENARIOS / f"{name}.yaml", yaml.safe_dump(raw))


def python_path(monkeypatch):
    monkeypatch.setattr(core, "compiled_form", lambda engine, min_steps=None: (None, "the test asks for the Python path"))


def run_both(scenario, monkeypatch):
    """``(compiled result, its loop, Python-path result, its loop)`` of two builds of one scenario."""
    fast = build(scenario).loop
    first = fast.run()
    assert fast.engine.compiled_reason is None
    with monkeypatch.context() as patch:
        python_path(patch)
        slow = build(scenario).loop
        second = slow.run()
    assert slow.engine.compiled_reason == "the test asks for the Python path"
    return first, fast, second, slow


def assert_same_run(a, b):
    assert (a.status, a.diverged_at, a.message, a.physics_steps) == (b.status, b.diverged_at, b.message,
                                                                    b.physics_steps)
    for group in ("t", "x", "reference", "u", "disturbance", "signals", "qpos"):
        np.testing.assert_array_equal(getattr(a.log, group), getattr(b.log, group), err_msg=group)


@pytest.mark.parametrize("name", [  # one loop compiled in the default suite (the cheapest), the others in the slow one
    "cartpole_lqr", pytest.param("cartpole_hfsmc", marks=pytest.mark.slow),
    pytest.param("cartpole_afhtsmc", marks=pytest.mark.slow)])
def test_a_compiled_run_is_the_python_path_bit_for_bit(name, monkeypatch):
    first, fast, second, slow = run_both(loaded(name, 0.5), monkeypatch)
    assert first.status == "ok" and len(first.log.t) == 500
    assert_same_run(first, second)
    if hasattr(fast.controller, "approximators"):  # the adaptive state is left where the Python path leaves it
        np.testing.assert_array_equal(fast.controller.approximators.theta, slow.controller.approximators.theta)
        np.testing.assert_array_equal(fast.controller.approximators.norms, slow.controller.approximators.norms)
        assert float(fast.controller.w_hat) == float(slow.controller.w_hat)
        np.testing.assert_array_equal(fast.controller.signals, slow.controller.signals)


@pytest.mark.parametrize("initial_state, message", [
    ([1.5, 0, 0, 0], "x1 = -1.577 left its limits [-1.571, 1.571] at t = 0.1380 s"),
    ([0.1, 1e200, 0, 0], "MuJoCo became unstable at t = 0.0010 s"),
])
def test_stops_are_the_python_path_s_with_its_messages(initial_state, message, monkeypatch):
    first, _, second, _ = run_both(loaded("cartpole_lqr", 0.6, initial_state=initial_state), monkeypatch)
    assert first.status == "diverged" and first.message.startswith(message), first.message
    assert_same_run(first, second)


def test_ctrl_c_keeps_every_row_recorded(monkeypatch):
    loop = build(loaded("cartpole_lqr", 5.0)).loop

    def progress(fraction):
        if fraction >= 0.4:
            raise KeyboardInterrupt

    result = loop.run(progress=progress)
    assert loop.engine.compiled_reason is None
    assert result.status == "interrupted" and result.message.startswith("interrupted at t = ")
    rows = len(result.log.t)
    assert 0 < rows < 5000 and result.physics_steps == rows
    assert result.message == f"interrupted at t = {result.log.t[-1]:.4f} s"


def test_threaded_batch_members_are_their_runs_alone_bit_for_bit(monkeypatch):
    scenarios = [loaded("cartpole_hfsmc", 0.4, initial_state=[angle, 0, 0, 0]) for angle in (-0.5, 0.2, 3.0)]
    seen = []
    members = batch_module.run_batch([build(s).loop for s in scenarios], nthread=2, progress=seen.append)
    assert [m.status for m in members] == ["ok", "ok", "diverged"]
    assert seen and seen[-1] == 1.0
    for scenario, member in zip(scenarios, members):
        alone = build(scenario).loop.run()
        assert (member.status, member.message) == (alone.status, alone.message)
        np.testing.assert_array_equal(member.log.x, alone.log.x)
        np.testing.assert_array_equal(member.log.u, alone.log.u)
        np.testing.assert_array_equal(member.log["S"], alone.log["S"])


def test_a_cancelled_threaded_batch_raises_and_keeps_nothing():
    loops = [build(loaded("cartpole_lqr", 20.0)).loop for _ in range(2)]

    def progress(fraction):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_threaded(loops, 2, progress)


def test_why_a_run_is_not_compiled_is_said_in_one_line(monkeypatch):
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")
    loop = build(loaded("cartpole_lqr", 0.01)).loop
    loop.run()
    assert loop.engine.compiled_reason == "FUZZY_SM_BACKEND=numpy selects the Python path"
    monkeypatch.delenv("FUZZY_SM_BACKEND")
    loop.controller.compiled_step = lambda: None  # an ablation's controller without a compiled law
    loop.run()
    assert loop.engine.compiled_reason == "the LQR has no compiled form (compiled_step)"


def test_a_short_run_takes_the_python_path_even_when_its_loop_is_compiled(monkeypatch):
    """The path is the run's own (its steps), never the cache's: the same scenario gets the same bits everywhere."""
    from fuzzy_sm.engine import compiled as engine_compiled

    monkeypatch.setattr(engine_compiled, "COMPILE_MIN_STEPS", 10_000)  # the default, which the fixture lowers
    loop = build(loaded("cartpole_lqr", 0.01)).loop
    loop.engine.compile_min_steps = 0
    loop.run()  # its loop compiled (or loaded) ...
    assert loop.engine.compiled_reason is None
    loop.engine.compile_min_steps = None
    loop.run()  # ... and still a 10-step run is a short run
    assert loop.engine.compiled_reason.startswith("a short run (10 physics steps)")
