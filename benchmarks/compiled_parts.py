"""The compiled plant kernels and controller steps: how far they agree with their numpy code, and what a step costs.

    python benchmarks/compiled_parts.py [--steps 200] [--calls 2000]

Plants: every ``plant.compiled_*()`` term of the four bundled plants on 500 random
states of the plant's validation ranges, one simulation per call, against the numpy
method on the same single state: how many samples are bit-identical, and the worst
difference relative to the largest magnitude each output reaches over the sample.

Controllers: each ``controller.compiled_step()`` beside ``compute`` on ``--steps``
random states and references, both advancing their adaptive state (the comparison of
tests/test_plant_kernels.py): the worst relative difference of u, the signals and the
state, and whether all were bit-identical. Then the cost per call, in microseconds
(best of 5), on one state near the origin: ``compute`` from Python, and the compiled
step called ``--calls`` times from a compiled loop (as the compiled closed loop calls
it; the Python dispatch of a call is not counted). The figures of docs/compiled_kernels.md.
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import test_plant_kernels as checks  # noqa: E402  (the tests' comparisons, not a copy of them)

from fuzzy_sm.fuzzy.kernels import njit  # noqa: E402
from fuzzy_sm.sim.references import ReferenceSample  # noqa: E402

PLANTS = ("cartpole", "double_pendulum_cart", "two_link_arm", "continuum3")


class _Environment:
    """What the tests' scenario helper asks of pytest's ``monkeypatch``."""

    def setenv(self, name, value):
        os.environ[name] = value


def plant_rows():
    """``(plant, term, bit-identical samples, worst relative difference)`` of every compiled term."""
    for name in PLANTS:
        plant, qpos, qvel, u, d, x = checks._sample(name)
        values = {"qpos": qpos, "qvel": qvel, "u": u, "d": d, "x": x}
        for method, (inputs, reference, _) in sorted(checks.CASES.items()):
            compiled = getattr(plant, f"compiled_{method}", lambda: None)()
            if compiled is None:
                continue
            arrays = [values[n] for n in inputs]
            expected = [np.array(column) for column in zip(*(
                [np.asarray(r, dtype=float) for r in reference(plant, *(a[k] for a in arrays))]
                for k in range(checks.SAMPLES)))]
            got = [np.empty_like(e) for e in expected]
            for k in range(checks.SAMPLES):
                compiled.function(*(np.ascontiguousarray(a[k]) for a in arrays), *(g[k] for g in got),
                                  *compiled.args)
            same = np.logical_and.reduce([(g == e).reshape(checks.SAMPLES, -1).all(axis=1)
                                          for g, e in zip(got, expected)])
            yield name, method, int(same.sum()), max(checks.relative_difference(g, e) for g, e in zip(got, expected))
    yield from continuum_rows()


def continuum_rows():
    """The continuum robot's input wrenches (added to xfrc) and ``F_coeff(q)^-1 Q``, as the rows above."""
    plant, qpos, _, u, d, x = checks._sample("continuum3")
    wrenches, inputs = plant.compiled_input_wrenches(), plant.compiled_inputs_from_generalized()
    got_w, got_u, Q = np.zeros((checks.SAMPLES, plant.nbody, 6)), np.empty_like(d), d * 10.0
    for k in range(checks.SAMPLES):
        wrenches.function(qpos[k], u[k], got_w[k], *wrenches.args)
        inputs.function(x[k], Q[k], got_u[k], *inputs.args)
    expected_w = np.array([plant.input_wrenches(qpos[k], u[k]) for k in range(checks.SAMPLES)])
    expected_u = np.array([plant.inputs_from_generalized(x[k], Q[k]) for k in range(checks.SAMPLES)])
    pairs = (("input_wrenches", got_w, expected_w), ("inputs_from_generalized", got_u, expected_u))
    for method, got, expected in pairs:
        same = (got == expected).reshape(checks.SAMPLES, -1).all(axis=1)
        yield "continuum3", method, int(same.sum()), checks.relative_difference(got, expected)


@njit
def _drive(step, calls, x, r, r_dot, r_ddot, u, signals, args):
    for k in range(calls):
        step(0.001 * k, x, r, r_dot, r_ddot, u, signals, *args)


def step_costs(controller, calls: int) -> tuple[float, float]:
    """Microseconds per call of ``compute`` (from Python) and of the compiled step (from compiled code)."""
    plant = controller.plant
    x = np.random.default_rng(0).normal(0.0, 0.05, plant.n_states)  # near the origin, where the runs end
    if plant.model_name == "continuum3":
        x[:3] = 0.3
    n_r = len(plant.output_names)
    r, r_dot, r_ddot = np.full(n_r, 0.1), np.zeros(n_r), np.zeros(n_r)
    reference = ReferenceSample(r, r_dot, r_ddot)
    python = copy.deepcopy(controller)
    with np.errstate(all="ignore"):
        compute = min(timeit.repeat(lambda: python.compute(0.0, x, reference), number=200, repeat=5)) / 200
        part = controller.compiled_step()
        u, signals = np.zeros(plant.n_inputs), np.zeros(len(controller.signal_names))
        _drive(part.function, 1, x, r, r_dot, r_ddot, u, signals, part.args)  # compile or load from the cache
        compiled = min(timeit.repeat(lambda: _drive(part.function, calls, x, r, r_dot, r_ddot, u, signals, part.args),
                                     number=1, repeat=5)) / calls
    return compute * 1e6, compiled * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=200, help="random steps of the agreement check")
    parser.add_argument("--calls", type=int, default=2000, help="compiled calls per timing")
    args = parser.parse_args()
    print(f"{'plant':<22} {'term':<26} {'bit-identical':>13}  worst relative difference")
    for name, method, same, worst in plant_rows():
        print(f"{name:<22} {method:<26} {f'{same}/{checks.SAMPLES}':>13}  {worst:.1e}")
    print(f"\n{'scenario':<30} {'controller':<26} {'worst rel.':>10} {'bits':>5} {'compute us':>10} "
          f"{'compiled us':>11}")
    environment = _Environment()
    for name, changes, _ in checks.STEPS:
        controller = checks.controller_of(name, environment, **changes)
        label = controller.Config.model_fields["type"].annotation.__args__[0] + "".join(
            f" {k}={v}" for k, v in changes.items())
        worst, same = checks.run_side_by_side(controller, copy.deepcopy(controller), args.steps)
        compute, compiled = step_costs(checks.controller_of(name, environment, **changes), args.calls)
        print(f"{name:<30} {label:<26} {worst:>10.1e} {'yes' if same else 'no':>5} {compute:>10.1f} {compiled:>11.2f}")


if __name__ == "__main__":
    main()
