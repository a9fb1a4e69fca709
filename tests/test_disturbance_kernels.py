"""Compiled disturbances, signals and references against the Python ones (docs/compiled_expressions.md,
"Disturbances").

Each compiled ``disturb`` is run beside ``DisturbanceSet.apply`` on the states of a
recorded run (MuJoCo stepped under the Python set's wrenches, from the scenario's
initial state): the same ``xfrc_applied`` and logged values at every physics step.
Bit-identical where no expression calls a transcendental function of the C library;
with one (``sin`` ...), ≤ 1e-12 relative to the largest value (numba's libm against
numpy's SIMD functions, an ulp apart at most).
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from fuzzy_sm.fuzzy import kernels
from fuzzy_sm.plants import load
from fuzzy_sm.scenario import build, load_scenario, rms_references
from fuzzy_sm.sim.disturbances import (
    AccelerationDisturbance,
    BodyWrench,
    DisturbanceSet,
    InputLoad,
    JointTorque,
    Window,
    impulse,
)
from fuzzy_sm.sim.expressions import Expression
from fuzzy_sm.sim.references import Constant, ExpressionTrajectory, Reference, Sine
from fuzzy_sm.sim.signals import ExpressionSignal, RandomSteps, Signal, WhiteNoise

pytestmark = pytest.mark.skipif(kernels.numba is None, reason="numba is not installed")

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
STEPS = 300
TRANSCENDENTAL = ("sin", "cos", "tan", "exp", "log", "sqrt", "**")
DISTURBED = sorted(p.stem for p in SCENARIOS.glob("*.yaml") if "\ndisturbances:" in p.read_text())


def compare_over_a_run(model, plant, dset, initial_qpos, initial_qvel, steps=STEPS, exact=True):
    """Step MuJoCo under ``dset.apply`` for ``steps`` physics steps, calling the compiled form on each state."""
    dset.reset(())
    part = dset.compiled(plant, steps)
    assert part is not None, dset.compiled_reason
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = initial_qpos, initial_qvel
    xfrc, values = np.full((model.nbody, 6), np.nan), np.full(len(dset.log_names), np.nan)
    worst, active = 0.0, 0
    for k in range(steps):
        t = k * model.opt.timestep
        x = np.ascontiguousarray(plant.observe(data.qpos, data.qvel))
        expected_values = dset.apply(k, t, x, data.qpos, data).copy()
        part.function(k, t, x, data.qpos, data.qvel, xfrc, values, model._address, data._address, *part.args)
        for got, expected in ((xfrc, data.xfrc_applied), (values, expected_values)):
            if exact:
                np.testing.assert_array_equal(got, expected, err_msg=f"step {k}")
            else:
                scale = max(np.abs(expected).max(), 1e-300)
                worst = max(worst, np.abs(got - expected).max() / scale)
        active += bool(np.any(data.xfrc_applied))
        mujoco.mj_step(model, data)
    assert worst <= 1e-12
    assert active > 0, "the disturbances never acted: the comparison proves nothing"
    return active


@pytest.mark.parametrize("name", DISTURBED)
def test_every_bundled_disturbance_set_compiles_to_the_same_wrenches(name):
    loaded = load_scenario(SCENARIOS / f"{name}.yaml")
    setup = build(loaded, {field: 0.5 for field in rms_references(loaded.config)})  # any noise level will do
    loop = setup.loop
    loop.disturbances.reset(())
    if loop.disturbances.compiled(loop.plant, STEPS) is None and "has no compiled" in loop.disturbances.compiled_reason:
        pytest.skip(loop.disturbances.compiled_reason)  # the plant's own kernels are not written yet
    texts = loaded.path.read_text().split("\ndisturbances:")[1]
    exact = not any(f in texts for f in TRANSCENDENTAL)
    qpos, qvel = loop.plant.joint_state(loop.initial_state)
    compare_over_a_run(loop.model, loop.plant, loop.disturbances, qpos, qvel, exact=exact)


STATE = ("x1", "x2", "x3", "x4")


def expression(text: str) -> ExpressionSignal:
    return ExpressionSignal(Expression(text, ("t",) + STATE))


def cartpole_variants(timestep):
    """Disturbance sets of every kind on the cart-pole (name -> list of disturbances)."""
    seed = np.random.SeedSequence(5)
    cart, pole = 1, 2
    return {
        "two accelerations on one channel, windows, a scale": [
            AccelerationDisturbance({0: expression("1.5*x2**2 - x1*x3"), 1: expression("x1**2*x2")}, Window(0.05, 0.2)),
            AccelerationDisturbance({0: RandomSteps(seed.spawn(1)[0], -2, 3, 0.01)}, Window(0.1, math.inf), scale=0.7),
        ],
        "joint torques and a mapped input load": [
            JointTorque({0: WhiteNoise(seed.spawn(1)[0], 2.0, 0.004), 1: expression("0.3*x4 + t")},
                        {0: "slider", 1: "hinge"}, Window(0.02, 0.25), "noise", 1.5),
            InputLoad({0: expression("max(x2, 0.1) % 0.07")}, {0: "u"}, Window(0.0, 0.1), "load"),
        ],
        "pushes and impulses in the world frame, one modulated": [
            BodyWrench(cart, np.array([3.0, 0.0, 1.0]), np.array([0.0, 0.2, 0.0]), window=Window(0.01, 0.05)),
            impulse(pole, np.array([0.5, 0.0, 0.0]), np.zeros(3), 0.12, 0.01, timestep, name="kick"),
            BodyWrench(pole, np.array([0.0, 0.0, 2.0]), np.array([0.1, 0.0, 0.0]), window=Window(0.0, 0.3),
                       name="shake", scale=0.5, amplitude=expression("sat(x1/0.1) * step(t - 0.05)")),
        ],
        "pushes at a point and in the body frame (kinematics)": [
            BodyWrench(pole, np.array([2.0, 0.0, 0.5]), np.zeros(3), point=np.array([0.0, 0.0, 0.4]), name="tip"),
            BodyWrench(pole, np.array([0.0, 0.0, 1.5]), np.array([0.0, 0.3, 0.0]), frame="body",
                       window=Window(0.05, 0.2), name="along", scale=0.8),
            impulse(pole, np.array([0.4, 0.0, 0.1]), np.array([0.0, 0.05, 0.0]), 0.1, 0.02, timestep,
                    point=np.array([0.01, 0.0, 0.3]), frame="body", name="kick"),
            BodyWrench(cart, np.array([1.0, 0.0, 0.0]), np.zeros(3), point=np.array([0.0, 0.1, 0.0]), frame="body",
                       name="cart", amplitude=RandomSteps(seed.spawn(1)[0], -1, 1, 0.02)),
        ],
    }


@pytest.mark.parametrize("variant", list(cartpole_variants(1e-3)))
def test_every_kind_of_disturbance_compiles_to_the_same_wrenches(variant):
    model, plant, _ = load("cartpole")
    timestep = model.opt.timestep
    dset = DisturbanceSet(model, plant, cartpole_variants(timestep)[variant], timestep)
    compare_over_a_run(model, plant, dset, np.array([0.05, 0.2]), np.array([-0.3, 1.0]),
                       exact="sin" not in variant)


def test_what_cannot_be_compiled_says_why():
    from types import SimpleNamespace

    from test_disturbances import SPATIAL_CHAIN

    chain = mujoco.MjModel.from_xml_string(SPATIAL_CHAIN)
    stub = SimpleNamespace(disturbance_names=(), state_names=("a", "b", "c"))
    dset = DisturbanceSet(chain, stub, [JointTorque({0: expression("1.5")}, {0: "yaw"})], 1e-3)
    assert dset.compiled(stub, STEPS) is None and "depends on the configuration" in dset.compiled_reason
    model, plant, _ = load("cartpole")

    class Plugin(Signal):
        def value(self, step, t, environment):
            return 1.0

    dset = DisturbanceSet(model, plant, [JointTorque({0: Plugin()}, {0: "slider"})], model.opt.timestep)
    assert dset.compiled(plant, STEPS) is None and "Plugin has no compiled form" in dset.compiled_reason
    noisy = JointTorque({0: WhiteNoise(np.random.SeedSequence(1), 1.0, 0.01)}, {0: "slider"})
    dset = DisturbanceSet(model, plant, [noisy], model.opt.timestep)
    assert dset.compiled(plant) is None and "steps" in dset.compiled_reason
    dset.torques[0].scale = np.array([1.0, 2.0])  # a sweep's merged set
    assert dset.compiled(plant, STEPS) is None and "batch" in dset.compiled_reason


@pytest.mark.parametrize("make", [lambda seed: RandomSteps(seed, -7, 0, 0.003),
                                  lambda seed: WhiteNoise.from_power(seed, 0.2, 50.0, mean=0.1)])
@pytest.mark.parametrize("first", [0, 37])
def test_random_signal_tables_hold_what_their_python_calls_draw(make, first):
    """A whole run of ``value`` calls (from the window's first step) equals the table read by the kernel's rule."""
    signal = make(np.random.SeedSequence(42, spawn_key=(3,)))
    signal.prepare(1e-3)
    signal.reset()
    steps = 5000
    expected = np.array([signal.value(k, k * 1e-3, {}) for k in range(first, steps)])
    table = signal.table(first, steps)
    assert len(table) == math.ceil((steps - first) / signal.hold)
    np.testing.assert_array_equal(table[(np.arange(first, steps) - first) // signal.hold], expected)


@pytest.mark.slow  # compiles every reference kind (4 s cold)
def test_compiled_references_match_the_python_ones():
    t = np.round(np.arange(2000) * 0.0137, 12)
    cases = {
        "steps": (Reference([Constant(0.3, 1.5, -0.2), Constant(-1.0)]), True),
        "fixed": (Reference([Constant(0.35), Constant(-0.2)]), True),
        "sines": (Reference([Sine(5.5 * math.pi / 180, 1.0), Sine(1.2, math.pi / 2, 0.3, -0.1)]), True),
        "expressions": (Reference([ExpressionTrajectory(*(Expression(e, ("t",)) for e in
                                                          ("0.5*sin(2*t)", "cos(2*t)", "-2*sin(2*t)"))),
                                   Sine(1e6, 1e308)]), False),
    }
    for name, (reference, exact) in cases.items():
        part = reference.compiled()
        assert part is not None, reference.compiled_reason
        n = len(reference.signals)
        for k, time in enumerate(t):
            r, r_dot, r_ddot = np.empty(n), np.empty(n), np.empty(n)
            part.function(k, float(time), r, r_dot, r_ddot, *part.args)
            expected = reference(float(time))
            for got, want in zip((r, r_dot, r_ddot), expected):
                if exact:
                    np.testing.assert_array_equal(got, want, err_msg=f"{name} at t = {time}")
                else:
                    np.testing.assert_allclose(got, want, rtol=1e-12, atol=0, err_msg=f"{name} at t = {time}")


def test_row_sums_follow_numpys_order():
    """``matvec``'s sums (products, then numpy's pairwise sum) at every length up to the pairwise block."""
    from fuzzy_sm._arrays import matvec
    from fuzzy_sm.sim.disturbance_kernels import MAX_ROW, row_dot

    rng = np.random.default_rng(2)
    for n in list(range(1, 20)) + [31, 64, 100, MAX_ROW]:
        matrix = rng.normal(size=(20, n)) * 10.0 ** rng.uniform(-8, 8, (20, n))
        vector = rng.normal(size=n)
        expected = matvec(matrix, vector)
        np.testing.assert_array_equal([row_dot(row, vector, n) for row in matrix], expected, err_msg=f"n = {n}")
