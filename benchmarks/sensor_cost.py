"""What a ``sensors:`` section costs a run: the same scenario with and without every sensor knob on.

    python benchmarks/sensor_cost.py [SCENARIO] [--seconds S] [--repeats N]

The two runs alternate in this one process (after one run of each to compile and warm
up), on the compiled path and on the Python path; the figure to read is the *ratio* of
the medians (with sensors / without), steadier than either time on a noisy machine.
The sensors measured: noise and a bias on every joint, an encoder on every hinge, the
filtered velocity estimator, a delay of two periods (docs/bench.md). Jitter is left
out: it moves the sample, not the work.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import yaml

from fuzzy_sm.engine import compiled as engine_compiled
from fuzzy_sm.scenario import LoadedScenario, Scenario, build

ROOT = Path(__file__).resolve().parents[1]
#: Every knob that costs arithmetic each period.
SENSORS = {"position": {"all": {"noise": 0.001, "bias": 0.0005}},
           "velocity": {"source": "filtered", "cutoff": 50}, "delay": 2}


def scenario(name: str, seconds: float, sensors: dict | None) -> LoadedScenario:
    path = ROOT / "scenarios" / f"{name}.yaml"
    raw = yaml.safe_load(path.read_text())
    raw["simulation"]["duration"] = seconds
    raw.pop("expect", None)
    if sensors is not None:
        raw["sensors"] = sensors
    return LoadedScenario(Scenario.model_validate(raw), path, yaml.safe_dump(raw))


def wall(loaded: LoadedScenario) -> float:
    loop = build(loaded).loop
    started = time.perf_counter()
    result = loop.run()
    if result.status != "ok":
        raise SystemExit(f"{loaded.config.name}: {result.status}: {result.message}")
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="cartpole_hfsmc")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    plain, sensed = scenario(args.scenario, args.seconds, None), scenario(args.scenario, args.seconds, SENSORS)
    print(f"{args.scenario}, {args.seconds:g} s simulated, {args.repeats} alternating repeats, "
          f"{platform.processor() or platform.machine()}")
    for path, threshold in (("compiled", 0), ("Python", 10**12)):
        engine_compiled.COMPILE_MIN_STEPS = threshold
        wall(plain), wall(sensed)  # compile, warm up
        times = {"without": [], "with": []}
        for _ in range(args.repeats):
            times["without"].append(wall(plain))
            times["with"].append(wall(sensed))
        without, with_ = statistics.median(times["without"]), statistics.median(times["with"])
        print(f"{path:>8} path: {without:.3f} s without sensors, {with_:.3f} s with: ratio {with_ / without:.3f}")


if __name__ == "__main__":
    main()
