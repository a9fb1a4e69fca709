"""Controller compute time per step, compiled kernels against the numpy reference, and how far they agree.

    python benchmarks/controller_kernels.py [SCENARIO ...] [--batch 64] [--agreement] [--whole-runs]

For each bundled scenario (or those named), in this one process: ``controller.compute``
on both backends (``numba``, ``numpy``) for a single run (N = 1) and for a batch of N
states, in microseconds per simulation-step (best of 5). With ``--agreement`` it also
compares one step on 300 random inputs (the same state on both backends before each
step), with ``--whole-runs`` it runs each scenario whole on both backends; it prints the worst relative
differences (each column against its largest magnitude over the sample or the run),
the figures docs/performance.md quotes. Compilation happens (or is read from the disk cache) before
timing starts.
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import timeit
from pathlib import Path

import numpy as np

from fuzzy_sm.scenario import build, load_scenario
from fuzzy_sm.sim.references import ReferenceSample

# The agreement check restarts the compiled controller from the reference exactly as the tests do
# (one copy of that bookkeeping: the tests' own, which also carries the TET2FNN's Xi).
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_kernels import synchronise  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def built(path: Path, backend: str):
    os.environ["FUZZY_SM_BACKEND"] = backend
    return build(load_scenario(path))


def compute_time(setup, batch: int, number: int) -> float:
    """Seconds per simulation-step of ``controller.compute`` on ``batch`` states (0: a single run)."""
    controller, plant = setup.controller, setup.plant
    rng = np.random.default_rng(0)
    shape = (batch,) if batch else ()
    x = plant.observe(*plant.joint_state(setup.loop.initial_state)) + rng.normal(0.0, 0.01, shape + (plant.n_states,))
    reference = setup.loop.reference(0.5)
    controller.reset(shape)
    with np.errstate(all="ignore"):
        controller.compute(0.0, x, reference)  # compile or load from the cache
        best = min(timeit.repeat(lambda: controller.compute(0.0, x, reference), number=number, repeat=5))
    return best / number / max(batch, 1)


def step_agreement(setup, steps: int = 300) -> float:
    """Worst relative difference of ``u`` and the signals over ``steps`` random inputs, the same on both backends.

    Each step starts both controllers from the same state (the compiled one is a copy of
    the reference, its adaptive state copied back after every step), so that only one
    step's arithmetic is compared; each column against its largest magnitude over the sample.
    """
    compiled = setup.controller
    if not hasattr(compiled, "backend"):
        return 0.0
    compiled.backend = "numba"
    compiled.reset()
    reference = copy.deepcopy(compiled)
    reference.backend = "numpy"
    reference.reset()  # reset decides which law compute runs
    rng = np.random.default_rng(7)
    plant, outputs = compiled.plant, len(compiled.plant.output_names)
    rows_c, rows_n = [], []
    with np.errstate(all="ignore"):
        for _ in range(steps):
            x = rng.normal(0.0, 1.0, plant.n_states) * (6.0 if rng.uniform() < 0.2 else 1.0)
            r = ReferenceSample(*rng.uniform(-0.5, 0.5, (3, outputs)))
            rows_c.append(np.concatenate([np.ravel(compiled.compute(0.0, x, r)), np.ravel(compiled.signals)]))
            rows_n.append(np.concatenate([np.ravel(reference.compute(0.0, x, r)), np.ravel(reference.signals)]))
            synchronise(compiled, reference)
    compiled_rows, numpy_rows = np.array(rows_c), np.array(rows_n)
    scale = np.maximum(np.abs(numpy_rows).max(axis=0), 1e-300)
    return float((np.abs(compiled_rows - numpy_rows) / scale).max())


def agreement(path: Path) -> float:
    """Worst relative difference of every logged column between the backends over the whole run."""
    columns = []
    for backend in ("numba", "numpy"):
        result = built(path, backend).loop.run()
        columns.append(result.log.columns()[1])
    compiled, reference = columns
    if compiled.shape != reference.shape:
        return float("inf")
    scale = np.maximum(np.abs(reference).max(axis=0), 1e-300)
    return float((np.abs(compiled - reference) / scale).max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="*", type=Path)
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--agreement", action="store_true", help="also compare one step on random inputs")
    parser.add_argument("--whole-runs", action="store_true", help="also compare whole runs of both backends")
    args = parser.parse_args()
    paths = args.scenarios or sorted((ROOT / "scenarios").glob("*.yaml"))
    print(f"{'scenario':<26} {'controller':<14} {'numpy N=1':>10} {'numba N=1':>10} "
          f"{'numpy N=' + str(args.batch):>11} {'numba N=' + str(args.batch):>11}  (us per simulation-step)"
          + ("  max rel. diff per step" if args.agreement else "") + ("  whole run" if args.whole_runs else ""))
    for path in paths:
        times = {}
        for backend in ("numpy", "numba"):
            setup = built(path, backend)
            times[backend] = (compute_time(setup, 0, 2000), compute_time(setup, args.batch, 50))
        line = (f"{path.stem:<26} {type(setup.controller).__name__:<14} {times['numpy'][0] * 1e6:10.2f} "
                f"{times['numba'][0] * 1e6:10.2f} {times['numpy'][1] * 1e6:11.2f} {times['numba'][1] * 1e6:11.2f}")
        if args.agreement:
            line += f"  {step_agreement(setup):.2e}"
        if args.whole_runs:
            line += f"  {agreement(path):.2e}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
