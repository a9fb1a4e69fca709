"""The first run on a machine (empty cache) against a warm start, and where the compiled path pays off.

For each scenario, in fresh processes, on an empty ``NUMBA_CACHE_DIR`` and kernel folder:

* ``cold``: the scenario's first run (its duration as bundled, video off), which compiles its kernels
  and closed loop;
* ``warm``: the same run again (a new process: everything loads from the cache);
* ``python``: the same run on the Python path (``compile_min_steps`` above its steps).

Each row gives the run's wall and CPU time (``time.process_time`` of the process, which counts compile
threads too) from the scenario's build to its end, without the imports. The threshold's figures are
CPU times of the run alone (on a loaded machine wall times are mostly waiting). Then, to choose
``COMPILE_MIN_STEPS``: a warm process's compiled run of ``--short`` physics steps (``t_c`` per step and
its fixed cost) and the Python path's (``t_py``, its fixed cost), each from two run lengths; the
compiled path pays off from ``(fixed_c - fixed_py) / (t_py - t_c)`` steps (the difference of the fixed
costs is loading the loop from disk). Run::

    python benchmarks/cold_start.py cartpole_hfsmc dip_smc

(it makes and removes its own cache folders; prints one table, ``--json`` for a JSON list).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time


def child(name: str, steps: int | None, compiled: bool) -> dict:
    """One run in this process: build and run times (wall, CPU), the path taken."""
    import fuzzy_sm
    from fuzzy_sm.scenario import build

    scenario = fuzzy_sm.load(name)
    if steps is not None:
        timestep = scenario.loaded.config.simulation.timestep
        scenario = scenario.replace({"simulation.duration": round(steps * timestep, 12)})
    wall, cpu = time.perf_counter(), time.process_time()
    loop = build(scenario.loaded).loop
    loop.engine.compile_min_steps = 0 if compiled else 10**15
    built_wall, built_cpu = time.perf_counter(), time.process_time()
    result = loop.run()
    done_wall, done_cpu = time.perf_counter(), time.process_time()
    return {"scenario": name, "compiled": loop.engine.compiled_reason is None, "steps": result.physics_steps,
            "build_wall": built_wall - wall, "run_wall": done_wall - built_wall, "wall": done_wall - wall,
            "cpu": done_cpu - cpu, "run_cpu": done_cpu - built_cpu, "status": result.status}


def measure(name: str, env: dict, steps: int | None = None, compiled: bool = True) -> dict:
    code = [sys.executable, os.path.abspath(__file__), "--child", name, str(steps or 0), str(int(compiled))]
    done = subprocess.run(code, capture_output=True, text=True, env=env, timeout=1200)
    if done.returncode != 0:
        raise SystemExit(done.stderr[-2000:])
    return json.loads(done.stdout.splitlines()[-1])


def scenario_rows(name: str, short: int) -> list[dict]:
    folder = tempfile.mkdtemp(prefix="fuzzy_sm_cold_")
    env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(folder, "numba"),
               FUZZY_SM_KERNEL_CACHE=os.path.join(folder, "kernels"))
    try:
        rows = [dict(measure(name, env), kind="cold"), dict(measure(name, env), kind="warm"),
                dict(measure(name, env, compiled=False), kind="python")]
        rows += [dict(measure(name, env, short), kind="warm short"),
                 dict(measure(name, env, short, compiled=False), kind="python short")]
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    rows.append(threshold(name, *rows[1:]))
    return rows


def threshold(name: str, warm: dict, python: dict, warm_short: dict, python_short: dict) -> dict:
    """Per-step costs and fixed costs of both paths (two run lengths each), and where they cross."""
    def line(long: dict, short: dict) -> tuple[float, float]:  # CPU time: a loaded machine's wall time is noise
        per_step = (long["run_cpu"] - short["run_cpu"]) / (long["steps"] - short["steps"])
        return per_step, short["run_cpu"] - per_step * short["steps"]

    (t_c, fixed_c), (t_py, fixed_py) = line(warm, warm_short), line(python, python_short)
    extra = fixed_c - fixed_py  # what a warm compiled run pays before its first step: loading its loop
    return {"scenario": name, "kind": "threshold", "t_c_us": 1e6 * t_c, "t_py_us": 1e6 * t_py, "fixed_s": extra,
            "break_even_steps": max(extra, 0.0) / (t_py - t_c) if t_py > t_c else None}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", default=["cartpole_hfsmc", "dip_smc"])
    parser.add_argument("--short", type=int, default=1000, help="physics steps of the short runs (default 1000)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        name, steps, compiled = args.child
        print(json.dumps(child(name, int(steps) or None, compiled == "1")))
        return
    rows = [row for name in args.scenarios for row in scenario_rows(name, args.short)]
    if args.json:
        print(json.dumps(rows))
        return
    print("| scenario | run | path | physics steps | build wall [s] | run wall [s] | CPU [s] | run CPU [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for row in rows:
        if row["kind"] == "threshold":
            continue
        path = "compiled" if row["compiled"] else "Python"
        print(f"| {row['scenario']} | {row['kind']} | {path} | {row['steps']} | {row['build_wall']:.2f} | "
              f"{row['run_wall']:.2f} | {row['cpu']:.2f} | {row['run_cpu']:.2f} |")
    print()
    print("| scenario | compiled CPU per step | Python CPU per step | a warm compiled run's extra fixed CPU "
          "| break-even |")
    print("|---|---|---|---|---|")
    for row in rows:
        if row["kind"] == "threshold":
            even = "never" if row["break_even_steps"] is None else f"{row['break_even_steps']:.0f} steps"
            print(f"| {row['scenario']} | {row['t_c_us']:.1f} µs | {row['t_py_us']:.1f} µs | "
                  f"{row['fixed_s']:.3f} s | {even} |")


if __name__ == "__main__":
    main()
