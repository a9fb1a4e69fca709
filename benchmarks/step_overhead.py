"""Closed-loop step time of a scenario against a bare ``mj_step`` loop of the same model.

    python benchmarks/step_overhead.py [SCENARIO] [--seconds S] [--repeats N]
    python benchmarks/step_overhead.py --all [--seconds S] [--repeats N]
    python benchmarks/step_overhead.py --all --only arm_afsmc arm_smc arm_pd   (those rows only)
    python benchmarks/step_overhead.py --all --only cartpole_hfsmc docs/examples/super_twisting.yaml \
        --plugin docs/examples/super_twisting.py     (a plugin's scenario beside a bundled one)

Both loops run in this one process, alternating, on the same compiled model
(same time step and integrator); the figure to read is the *ratio* of the
medians, which is far steadier than either time on a noisy machine. The closed
loop is the real one of ``fuzzy-sm run`` (state read, reference, controller with
its adaptive update, disturbances as body wrenches, logging, divergence checks),
minus the outputs. With one scenario a breakdown of one control step by component
follows; ``--all`` prints one row per bundled controller (the first bundled scenario
of each model and controller type that runs to its end), with the issue's goal beside it.
``--plugin FILE`` (repeatable) loads plugins first, and ``--only`` takes scenario files as well as
bundled names, so that a plugin's controller is measured in the same process as a bundled one.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
import timeit
from pathlib import Path

import mujoco
import numpy as np
import yaml

from fuzzy_sm.scenario import LoadedScenario, Scenario, build

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
#: The goal of issue 15 for a single run: closed-loop step / bare mj_step.
GOAL = 3.0
#: Bundled scenarios that stop early by design (the printed a1, the printed DSMC) or repeat another's controller.
SKIPPED = {"cartpole_hfsmc_printed", "dip_paper_dsmc", "arm_vsc_noiseless", "dip_compensator_only"}


def load_short(path: Path, seconds: float | None, seed: int | None = None) -> LoadedScenario:
    """The scenario, cut to ``seconds`` of simulated time (``None``: its own duration), with ``seed``."""
    raw = yaml.safe_load(Path(path).read_text())
    if seconds is not None:
        raw["simulation"]["duration"] = min(raw["simulation"]["duration"], seconds)
    if seed is not None:
        raw["seed"] = seed
    return LoadedScenario(Scenario.model_validate(raw), Path(path), yaml.safe_dump(raw, sort_keys=False))


def bundled_controllers() -> list[Path]:
    """One bundled scenario per (model, controller type)."""
    chosen: dict[tuple[str, str], Path] = {}
    for path in sorted(SCENARIOS.glob("*.yaml")):
        if path.stem in SKIPPED:
            continue
        raw = yaml.safe_load(path.read_text())
        chosen.setdefault((str(raw["plant"]["model"]), raw["controller"]["type"]), path)
    return list(chosen.values())


def bare_step_time(model: mujoco.MjModel, steps: int) -> float:
    data = mujoco.MjData(model)
    step = mujoco.mj_step
    started = time.perf_counter()
    for _ in range(steps):
        step(model, data)
    return (time.perf_counter() - started) / steps


def per_call(function, number=3000) -> float:
    return min(timeit.repeat(function, number=number, repeat=5)) / number


def path_of(setup) -> str:
    """Which path the last run took: ``compiled``, or ``python (why)``."""
    reason = setup.loop.engine.compiled_reason
    return "compiled" if reason is None else f"python ({reason})"


def measure(setup, repeats: int) -> tuple[float, float, int]:
    """Medians of the closed-loop and bare step times (s per physics step), and the steps per run.

    The first run is not timed: it loads (or compiles) the compiled loop.
    """
    loop, model = setup.loop, setup.model
    # The path the whole scenario takes: a cut run is shorter than the compiled path's threshold
    # (fuzzy_sm.engine.compiled.COMPILE_MIN_STEPS), the scenario itself is not.
    loop.engine.compile_min_steps = 0
    closed, bare = [], []
    loop.run()
    for _ in range(repeats):
        result = loop.run()
        closed.append(result.wall_time / result.physics_steps)
        bare.append(bare_step_time(model, result.physics_steps))
    return statistics.median(closed), statistics.median(bare), result.physics_steps


def repeater(function):
    """A compiled loop calling ``function(*leading, *args)`` ``n`` times (one part, timed alone)."""
    from fuzzy_sm.fuzzy.kernels import njit

    @njit
    def repeat(n, leading, args):
        for _ in range(n):
            function(*(leading + args))

    return repeat


def compiled_breakdown(setup, calls: int = 2000) -> None:
    """Where one step of the compiled loop goes: each compiled part called alone from numba, best of 5,
    in CPU time of this thread (time a busy machine gives to other work is not counted)."""
    from fuzzy_sm import compiled
    from fuzzy_sm.engine.compiled import compiled_form

    loop, model = setup.loop, setup.model
    loop.reset()
    run, why = compiled_form(loop.engine, 0)  # the path the whole scenario takes (measure() sets it too)
    if run is None:
        return
    data = loop.data
    x, r = run.x, (run.r, run.r_dot, run.r_ddot)
    leading = {
        "observe": (data.qpos, data.qvel, x),
        "passive": (data.qpos, data.qvel, data.qfrc_applied),
        "input_wrenches": (data.qpos, run.u, data.xfrc_applied),
        "control": (0.0, x, *r, run.u, run.signals),
        "reference": (0, 0.5, *r),
        "disturb": (0, 0.0, x, data.qpos, data.qvel, data.xfrc_applied, run.d_values, model._address,
                    data._address),
        # the parameter schedule writes the model's masses: the run below resets them
        "schedule": (0, 0.0, x, run.p_values, run.report),
    }
    steps = [("mj_step (compiled call)", compiled.mj_step, (model._address, data._address), ())]
    steps += [(name, part.function, leading[name], tuple(part.args)) for name, part in run.parts.items() if part]
    print(f"compiled breakdown (us of CPU per call, {loop.substeps} physics step(s) per control period):")
    for name, function, first, args in steps:
        repeat = repeater(function)
        repeat(1, first, args)  # compiled (or loaded) before timing
        best = min(timeit.repeat(lambda: repeat(calls, first, args), number=1, repeat=5,
                                 timer=time.thread_time)) / calls
        print(f"  {name:<32} {best * 1e6:8.2f}")


def breakdown(setup) -> None:
    """Where one control step goes on the Python path (each part timed alone, best of 5)."""
    loop, model = setup.loop, setup.model
    loop.reset()
    data, plant, controller = loop.data, loop.plant, loop.controller
    x = plant.observe(data.qpos, data.qvel)
    r = loop.reference(0.0)
    parts = {
        "mj_step": lambda: mujoco.mj_step(model, data),
        "observe x": lambda: plant.observe(data.qpos, data.qvel),
        "reference": lambda: loop.reference(0.5),
        "controller.compute (all)": lambda: controller.compute(0.0, x, r),
        "disturbances -> xfrc_applied": lambda: loop.disturbances.apply(0, 0.0, x, data.qpos, data),
    }
    basis = getattr(controller, "basis", None)
    if basis is not None and hasattr(controller, "approximators"):
        xi = basis(x)
        parts["  fuzzy basis xi(x)"] = lambda: basis(x)
        parts["  estimates theta^T xi"] = lambda: controller.approximators.estimate(xi)
        parts["  adaptive update + projection"] = lambda: controller.approximators.update(np.zeros(6), xi, 1e-3)
    print("breakdown (us per call):")
    for name, function in parts.items():
        print(f"  {name:<32} {per_call(function) * 1e6:8.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", default=str(SCENARIOS / "cartpole_hfsmc.yaml"))
    parser.add_argument("--all", action="store_true", help="one row per bundled controller")
    parser.add_argument("--seconds", type=float, default=None,
                        help="simulated seconds per run (default: the scenario's own; 1 with --all)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--only", nargs="+", metavar="NAME", default=None,
                        help="with --all: the rows of these bundled scenarios (or scenario files) only")
    parser.add_argument("--plugin", action="append", default=[], metavar="FILE",
                        help="load this plugin first (repeatable): its scenarios can then be measured")
    args = parser.parse_args()
    for plugin in args.plugin:
        from fuzzy_sm import load_plugin

        load_plugin(plugin)
    print(f"machine      {platform.machine()}, {platform.processor() or platform.platform()}, "
          f"python {platform.python_version()}, mujoco {mujoco.__version__}, numpy {np.__version__}")
    if args.all:
        seconds = args.seconds or 1.0
        print(f"runs         {seconds:g} s of each scenario, {args.repeats} runs of each loop, alternating")
        print(f"{'scenario':<20} {'controller':<18} {'mj_step us':>10} {'closed us':>10} {'ratio':>8}  goal"
              f"           path")
        paths = bundled_controllers() if args.only is None else [
            Path(name) if name.endswith((".yaml", ".yml")) else SCENARIOS / f"{name}.yaml" for name in args.only]
        for path in paths:
            setup = build(load_short(path, seconds))
            closed, bare, _ = measure(setup, args.repeats)
            ratio = closed / bare
            print(f"{setup.scenario.name:<20} {setup.scenario.config.controller['type']:<18} {bare * 1e6:10.2f} "
                  f"{closed * 1e6:10.2f} {ratio:7.2f}x  <= {GOAL:g}x {'met    ' if ratio <= GOAL else 'not met'}  "
                  f"{path_of(setup)}")
        return
    setup = build(load_short(Path(args.scenario), args.seconds))
    closed, bare, steps = measure(setup, args.repeats)
    print(f"scenario     {setup.scenario.name} ({setup.controller.title})")
    print(f"steps        {steps} physics steps per run, {args.repeats} runs of each loop")
    print(f"bare mj_step {bare * 1e6:8.2f} us/step (median)")
    print(f"closed loop  {closed * 1e6:8.2f} us/step (median)")
    print(f"ratio        {closed / bare:8.2f}x  (closed loop / bare mj_step; goal <= {GOAL:g}x)")
    print(f"path         {path_of(setup)}")
    compiled_breakdown(setup)
    breakdown(setup)


if __name__ == "__main__":
    main()
