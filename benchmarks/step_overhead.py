"""Closed-loop step time of a scenario against a bare ``mj_step`` loop of the same model.

    python benchmarks/step_overhead.py [SCENARIO] [--repeats N]

Both loops run in this one process, alternating, on the same compiled model
(same time step and integrator); the figure to read is the *ratio* of the
medians, which is far steadier than either time on a noisy machine. The closed
loop is the real one of ``fuzzy-sm run`` (state read, reference, controller with
its adaptive update, disturbances as body wrenches, logging, divergence checks),
minus the outputs. A breakdown of one control step by component follows.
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

from fuzzy_sm.scenario import build, load_scenario

ROOT = Path(__file__).resolve().parents[1]


def bare_step_time(model: mujoco.MjModel, steps: int) -> float:
    data = mujoco.MjData(model)
    step = mujoco.mj_step
    started = time.perf_counter()
    for _ in range(steps):
        step(model, data)
    return (time.perf_counter() - started) / steps


def per_call(function, number=3000) -> float:
    return min(timeit.repeat(function, number=number, repeat=5)) / number


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "cartpole_hfsmc.yaml"))
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    setup = build(load_scenario(args.scenario))
    loop, model = setup.loop, setup.model
    closed, bare = [], []
    for _ in range(args.repeats):
        result = loop.run()
        closed.append(result.wall_time / result.physics_steps)
        bare.append(bare_step_time(model, result.physics_steps))
    closed_median, bare_median = statistics.median(closed), statistics.median(bare)

    print(f"scenario     {setup.scenario.name} ({setup.controller.title})")
    print(f"machine      {platform.machine()}, {platform.processor() or platform.platform()}, "
          f"python {platform.python_version()}, mujoco {mujoco.__version__}, numpy {np.__version__}")
    print(f"steps        {result.physics_steps} physics steps per run, {args.repeats} runs of each loop")
    print(f"bare mj_step {bare_median * 1e6:8.2f} us/step (median; min {min(bare) * 1e6:.2f})")
    print(f"closed loop  {closed_median * 1e6:8.2f} us/step (median; min {min(closed) * 1e6:.2f})")
    print(f"ratio        {closed_median / bare_median:8.2f}x  (closed loop / bare mj_step)")

    # Where one control step goes (each part timed alone, best of 5).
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
    if basis is not None:
        xi = basis(x)
        parts["  fuzzy basis xi(x)"] = lambda: basis(x)
        parts["  estimates theta^T xi"] = lambda: controller.approximators.estimate(xi)
        parts["  adaptive update + projection"] = lambda: controller.approximators.update(np.zeros(6), xi, 1e-3)
    print("breakdown (us per call):")
    for name, function in parts.items():
        print(f"  {name:<32} {per_call(function) * 1e6:8.2f}")


if __name__ == "__main__":
    main()
