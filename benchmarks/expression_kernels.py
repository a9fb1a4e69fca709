"""What compiled expressions, disturbances and references cost: compilation (cold and warm) and per step.

    python benchmarks/expression_kernels.py [SCENARIO ...]

For each bundled scenario with disturbances (or those named), two fresh child processes
build the scenario and make the compiled forms of its disturbance set and reference
(:meth:`DisturbanceSet.compiled`, :meth:`Reference.compiled`), then call each once:
the first with an empty kernel cache (cold: the generated modules are written and
numba compiles them, with the helpers and plant kernels they call), the second with the
cache the first left (warm: numba loads the machine code). Each measures the seconds
from the first ``compiled()`` call to the end of the first calls, after numba's own
start-up in the process (``start``: loading one small cached function, in the warm
process; a run pays it once for all its compiled parts, the controller's included). In
this process, it then times one physics step's disturbances: ``DisturbanceSet.apply``
(Python) against the compiled ``disturb`` called from Python (an upper bound of its
cost: inside the compiled loop there is no Python call), in microseconds (best of 5).
The cold figure includes numba's first compilation in the process where the scenario's
controller has no compiled law that compiled before it (LQR, HSMC). The figures of docs/compiled_expressions.md come from here.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STEPS = 30_000

CHILD = """
import json, sys, time
from pathlib import Path
from fuzzy_sm.scenario import build, load_scenario, rms_references
import numpy as np
loaded = load_scenario(Path(sys.argv[1]))
setup = build(loaded, {field: 0.5 for field in rms_references(loaded.config)})
loop = setup.loop
loop.disturbances.reset(())
started = time.perf_counter()
from fuzzy_sm.sim import expression_kernels
expression_kernels.sign(0.0)  # numba's own start-up: loading (or compiling) one small cached function
ready = time.perf_counter()
part = loop.disturbances.compiled(loop.plant, loop.n_control * loop.substeps)
reference = loop.reference.compiled()
if part is not None:
    model = loop.model
    xfrc, values = np.zeros((model.nbody, 6)), np.zeros(len(loop.disturbances.log_names))
    x = np.zeros(loop.plant.n_states)
    part.function(0, 0.0, x, np.zeros(model.nq), np.zeros(model.nv), xfrc, values, 0, 0, *part.args)
if reference is not None:
    n = len(loop.reference.signals)
    reference.function(0, 0.0, np.zeros(n), np.zeros(n), np.zeros(n), *reference.args)
print(json.dumps({"startup": ready - started, "seconds": time.perf_counter() - ready,
                  "reason": loop.disturbances.compiled_reason}))
"""


def compile_seconds(path: Path, cache: str) -> dict:
    environment = dict(os.environ, FUZZY_SM_KERNEL_CACHE=cache, NUMBA_CACHE_DIR=cache,
                       PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    done = subprocess.run([sys.executable, "-c", CHILD, str(path)], capture_output=True, text=True, env=environment)
    if done.returncode != 0:
        raise SystemExit(f"{path}: the measuring process failed: {done.stderr.strip().splitlines()[-1:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def per_step(path: Path) -> tuple[float, float] | None:
    """``(apply µs, compiled µs)`` for one physics step at the scenario's initial state."""
    import mujoco

    from fuzzy_sm.scenario import build, load_scenario, rms_references

    loaded = load_scenario(path)
    loop = build(loaded, {field: 0.5 for field in rms_references(loaded.config)}).loop
    dset, plant, model = loop.disturbances, loop.plant, loop.model
    dset.reset(())
    part = dset.compiled(plant, STEPS)
    if part is None:
        return None
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = plant.joint_state(loop.initial_state)
    x = np.ascontiguousarray(plant.observe(data.qpos, data.qvel))
    xfrc, values = np.zeros((model.nbody, 6)), np.zeros(len(dset.log_names))
    f, args, m, d = part.function, part.args, model._address, data._address
    qpos, qvel = data.qpos, data.qvel
    n = 2000
    python = min(timeit.repeat(lambda: [dset.apply(k, k * 1e-3, x, qpos, data) for k in range(n)], number=1, repeat=5))
    compiled = min(timeit.repeat(lambda: [f(k, k * 1e-3, x, qpos, qvel, xfrc, values, m, d, *args) for k in range(n)],
                                 number=1, repeat=5))
    return python / n * 1e6, compiled / n * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", help="scenario files (default: every bundled one with disturbances)")
    paths = [Path(p) for p in parser.parse_args().scenarios] or sorted(
        p for p in (ROOT / "scenarios").glob("*.yaml") if "\ndisturbances:" in p.read_text())
    print(f"{'scenario':28} {'start s':>7} {'cold s':>7} {'warm s':>7} {'apply us':>9} {'compiled us':>12}  note")
    for path in paths:
        with tempfile.TemporaryDirectory(prefix="fuzzy_sm_bench_") as cache:
            cold, warm = compile_seconds(path, cache), compile_seconds(path, cache)
        timing = per_step(path)
        cells = ("-", "-") if timing is None else (f"{timing[0]:9.2f}", f"{timing[1]:12.2f}")
        print(f"{path.stem:28} {warm['startup']:7.2f} {cold['seconds']:7.2f} {warm['seconds']:7.2f} {cells[0]:>9} "
              f"{cells[1]:>12}  {cold['reason'] or ''}")


if __name__ == "__main__":
    main()
