"""Sweep throughput: each bundled controller's closed loop on mujoco.batch, against physics alone.

    python benchmarks/sweep_throughput.py [--nsim 64 1024] [--periods 3000] [--distinct 64] [--threads 0] [--full]
                                          [--sweep-runs 1000] [--only NAME ...]

1. For every bundled controller (the scenarios of ``step_overhead.py --all``) and every
   batch size: environment steps per second (physics steps times simulations) of the
   scenario's closed loop run as a sweep's batch does (:func:`fuzzy_sm.engine.batch.run_batch`:
   on threads through the compiled loop where the runs have a compiled form, else on
   ``mujoco.batch``; the ``path`` column says which) against physics-only stepping of the
   same model by ``mujoco.batch`` with the same number of simulations and threads, in the
   same process: the ratio is the figure, with the issue's goal beside it. On a machine shared
   with other work the ratio depends on which part the other work slowed; the ``closed CPU``
   column, the closed loop's CPU time per env-step (every thread of the process, in µs), is the
   code's own cost and compares two versions of it there. (MuJoCo's pool spends CPU of its own
   while it waits on a busy machine: a ratio of CPU times swung from 0.58 to 1.05 between two
   runs of the unchanged LQR loop, so none is printed.) The members
   are ``--distinct`` runs built with seeds 0, 1, ... (their own random signals); a larger
   batch runs them again round after round on threads (a run on threads is independent
   of the others: its throughput does not depend on how many wait), or repeats them
   within one ``mujoco.batch``.
2. The wall time of 1000 runs x 30 s of the 1296-rule HFSMC, estimated from its
   throughput at 64 simulations (threads on every CPU); with ``--full`` also measured for
   real (``fuzzy-sm sweep`` on one process per CPU, one thread each, pole masses drawn
   uniformly on 0.03..0.2); ``--sweep-runs`` runs fewer and scales the time to 1000, for a
   machine too busy to give the whole sweep its CPUs.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from fuzzy_sm.engine.batch import NotBatchable, batch_engine, compiled_batch_reason, physics_steps_per_second, run_threaded
from fuzzy_sm.engine.recording import MetricsRecorder
from fuzzy_sm.scenario import build, load_scenario
from fuzzy_sm.scenario.noise_levels import measure_levels
from fuzzy_sm.sweep import Spec, SweepConfig, plan, run_sweep

sys.path.insert(0, str(Path(__file__).resolve().parent))
from step_overhead import bundled_controllers, load_short  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
HFSMC = ROOT / "scenarios" / "cartpole_hfsmc.yaml"
#: The goals of issue 15: batched closed loop / physics-only batch, and 1000 x 30 s HFSMC runs on 2 processes.
GOAL, SWEEP_GOAL_MIN = 0.5, 3.0


def batched_run(built, nsim: int, nthread: int):
    """``(a function that runs nsim runs of built as a sweep's batch does, which path)``, built outside the timing."""
    reason = compiled_batch_reason(built)
    if reason is None:
        rounds = -(-nsim // len(built))
        return (lambda: [r for _ in range(rounds) for r in run_threaded(built, nthread)][:nsim]), "compiled, threads"
    engine = batch_engine([built[i % len(built)] for i in range(nsim)], nthread)
    return (lambda: engine.run(MetricsRecorder(engine.backend.nsim, engine.n_control, engine.plant,
                                               engine.controller), keep_interrupted=False)), f"mujoco.batch ({reason})"


def throughput(path: Path, nsims: list[int], periods: int, distinct: int, nthread: int) -> list[tuple]:
    """``(nsim, closed env-steps/s, physics env-steps/s, why not batchable, path, closed-loop CPU s per env-step)``
    per batch size, for one scenario (CPU time of every thread of the process)."""
    simulation = load_short(path, None).config.simulation
    seconds = periods * (simulation.control_period or simulation.timestep)
    levels = measure_levels(load_short(path, seconds), lambda loaded: build(loaded).loop.run())  # rms_of, once
    built = [build(load_short(path, seconds, seed), levels).loop for seed in range(min(distinct, max(nsims)))]
    rows = []
    for nsim in nsims:
        try:
            run, path_taken = batched_run(built[:nsim], nsim, nthread)
        except NotBatchable as err:
            rows.append((nsim, None, None, str(err), "", None))
            continue
        started, cpu = time.perf_counter(), time.process_time()
        results = run()
        wall, cpu = time.perf_counter() - started, time.process_time() - cpu
        steps = sum(r.physics_steps for r in results)
        physics = physics_steps_per_second(built[0].model, nsim, steps // nsim, nthread)
        rows.append((nsim, steps / wall, physics, None, path_taken, cpu / steps))
    return rows


def _cpu_with_workers() -> float:
    """CPU seconds of this process and of its finished children (the sweep's workers)."""
    import resource

    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--nsim", type=int, nargs="+", default=[64, 1024])
    parser.add_argument("--periods", type=int, default=3000,
                        help="control periods per run (each run pays its setup in Python once)")
    parser.add_argument("--distinct", type=int, default=64, help="distinct runs built (seeds 0, 1, ...)")
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--only", nargs="*", help="scenario names (default: every bundled controller)")
    parser.add_argument("--full", action="store_true", help="also run 1000 HFSMC runs x 30 s for real")
    parser.add_argument("--sweep-runs", type=int, default=1000,
                        help="runs of the --full sweep (fewer: its time is also scaled to 1000 runs)")
    args = parser.parse_args()
    cpus = os.cpu_count() or 1
    print(f"machine      {platform.machine()}, {cpus} CPUs, python {platform.python_version()}, "
          f"mujoco {mujoco.__version__}, numpy {np.__version__}")
    print(f"batches      {args.periods} control periods per run, threads: {args.threads or 'all'}, "
          f"{args.distinct} distinct runs")
    print(f"{'scenario':<20} {'controller':<18} {'nsim':>5} {'physics /s':>12} {'closed /s':>12} {'ratio':>7}  goal"
          f"          {'closed CPU':>10}  path")
    hfsmc_64 = None
    for path in bundled_controllers():
        if args.only and path.stem not in args.only:
            continue
        setup_type = load_scenario(path).config.controller["type"]
        for nsim, closed, physics, why, path_taken, cpu in throughput(path, args.nsim, args.periods, args.distinct,
                                                                        args.threads):
            if why:
                print(f"{path.stem:<20} {setup_type:<18} {nsim:5d}  not batchable: {why}")
                continue
            ratio = closed / physics
            print(f"{path.stem:<20} {setup_type:<18} {nsim:5d} {physics:12,.0f} {closed:12,.0f} {ratio:7.3f}  "
                  f">= {GOAL:g} {'met    ' if ratio >= GOAL else 'not met'}  {cpu * 1e6:7.2f} us  {path_taken}")
            if path == HFSMC and nsim == 64:
                hfsmc_64 = closed
    if hfsmc_64:
        estimate = 1000 * 30_000 / hfsmc_64  # the measured rate already uses every CPU
        print(f"1000 x 30 s  {estimate / 60:8.1f} min estimated for HFSMC on {cpus} CPUs "
              f"(goal <= {SWEEP_GOAL_MIN:g} min)")
    if args.full:
        with tempfile.TemporaryDirectory() as folder:
            config = SweepConfig(vary={"plant.pole_mass": Spec(uniform=(0.03, 0.2))}, runs=args.sweep_runs)
            the_plan = plan([load_scenario(HFSMC)], config, "benchmark")
            started, cpu = time.perf_counter(), _cpu_with_workers()
            store = run_sweep(the_plan, Path(folder), jobs=cpus, nthread=1)
            wall, cpu = time.perf_counter() - started, _cpu_with_workers() - cpu
        ok = sum(r["status"] == "ok" for r in store.rows)
        runs = len(store.rows)
        print(f"{runs} x 30 s  {wall / 60:8.2f} min measured ({runs} runs, {ok} ok, {cpus} processes), "
              f"{cpu / 60:.2f} min of CPU in all processes")
        if runs != 1000:
            print(f"1000 x 30 s  {wall * 1000 / runs / 60:8.2f} min scaled from it (goal <= {SWEEP_GOAL_MIN:g} min); "
                  f"its CPU time on {cpus} idle CPUs: {cpu * 1000 / runs / cpus / 60:.2f} min")
        else:
            print(f"             goal <= {SWEEP_GOAL_MIN:g} min: {'met' if wall <= 60 * SWEEP_GOAL_MIN else 'not met'}")


if __name__ == "__main__":
    main()
