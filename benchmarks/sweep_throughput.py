"""Sweep throughput: the 1296-rule cart-pole HFSMC closed loop on mujoco.batch, against physics alone.

    python benchmarks/sweep_throughput.py [--nsim 64] [--seconds 2] [--full]

1. Closed-loop environment steps per second of the bundled HFSMC scenario run as a
   batch (``fuzzy_sm.engine.batch.run_batch``: state read, reference, the batched
   controller with its adaptive updates, disturbances as wrenches, logging) against
   physics-only stepping of the same model by ``mujoco.batch`` with the same number
   of simulations and threads, in the same process: the ratio is the figure.
2. With ``--full``: the wall time of a real sweep of 1000 runs x 30 s at 1 kHz
   (``fuzzy-sm sweep`` with pole masses drawn uniformly), on all CPUs with one process
   per CPU; otherwise that time is estimated from the measured throughput, and said so.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
import yaml

from fuzzy_sm.engine.batch import physics_steps_per_second, run_batch
from fuzzy_sm.scenario import LoadedScenario, Scenario, build, load_scenario
from fuzzy_sm.sweep import Spec, SweepConfig, plan, run_sweep

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "cartpole_hfsmc.yaml"


def closed_loop_steps_per_second(nsim: int, seconds: float, nthread: int) -> float:
    raw = yaml.safe_load(SCENARIO.read_text())
    raw["simulation"]["duration"] = seconds
    setups = []
    for mass in np.linspace(0.03, 0.2, nsim):
        data = dict(raw, plant=dict(raw["plant"], pole_mass=float(mass)))
        setups.append(build(LoadedScenario(Scenario.model_validate(data), SCENARIO, yaml.safe_dump(data))))
    loops = [setup.loop for setup in setups]
    started = time.perf_counter()
    run_batch(loops, nthread=nthread)
    return nsim * round(seconds * 1000) / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--nsim", type=int, default=64)
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--full", action="store_true", help="also run 1000 runs x 30 s for real")
    args = parser.parse_args()
    cpus = os.cpu_count() or 1

    model = build(load_scenario(SCENARIO)).model
    steps = round(args.seconds * 1000)
    closed = closed_loop_steps_per_second(args.nsim, args.seconds, args.threads)
    physics = physics_steps_per_second(model, args.nsim, steps, args.threads)
    print(f"machine      {platform.machine()}, {cpus} CPUs, python {platform.python_version()}, "
          f"mujoco {mujoco.__version__}, numpy {np.__version__}")
    print(f"batch        {args.nsim} simulations x {steps} steps, mujoco.batch threads: {args.threads or 'all'}")
    print(f"physics only {physics:12,.0f} env-steps/s")
    print(f"closed loop  {closed:12,.0f} env-steps/s (1296-rule HFSMC, adaptive, disturbances)")
    print(f"ratio        {closed / physics:12.3f}  (closed loop / physics only; target >= 0.5)")
    per_process = closed  # the numpy controller runs on one core: a sweep runs one process per CPU
    estimate = 1000 * 30_000 / (per_process * cpus)
    print(f"1000 x 30 s  {estimate / 60:12.1f} min estimated on {cpus} processes (target <= 3 min)")
    if args.full:
        with tempfile.TemporaryDirectory() as folder:
            config = SweepConfig(vary={"plant.pole_mass": Spec(uniform=(0.03, 0.2))}, runs=1000)
            the_plan = plan([load_scenario(SCENARIO)], config, "benchmark")
            started = time.perf_counter()
            store = run_sweep(the_plan, Path(folder), jobs=cpus)
            wall = time.perf_counter() - started
        ok = sum(r["status"] == "ok" for r in store.rows)
        print(f"1000 x 30 s  {wall / 60:12.1f} min measured ({len(store.rows)} runs, {ok} ok, {cpus} processes)")


if __name__ == "__main__":
    main()
