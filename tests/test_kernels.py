"""Compiled controller laws against their numpy references (docs/performance.md, "Compiled controller laws").

* per step, on the same inputs: ≤ 1e-12 relative (to the magnitude the signal reaches
  over the sample, so that a difference of estimates near zero is measured against
  the estimates' size);
* over a whole run of a bundled scenario: ≤ 1e-9 relative (each logged column against
  its largest magnitude in the run);
* a batch member is bit-identical to the same simulation alone, whatever the batch size.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from fuzzy_sm.fuzzy import kernels
from fuzzy_sm.fuzzy.type2 import GROUPS
from fuzzy_sm.scenario import build, load_scenario_data
from fuzzy_sm.sim.references import ReferenceSample

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
BUNDLED = sorted(SCENARIOS.glob("*.yaml"))
STEP_TOLERANCE, RUN_TOLERANCE = 1e-12, 1e-9
pytestmark = pytest.mark.skipif(kernels.numba is None, reason="numba is not installed")


def scenario(name, duration=None, disturbances=True, **controller):
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    if not disturbances:  # a controller alone needs none (and the arm's noise levels take a whole run)
        data.pop("disturbances", None)
    if duration is not None:
        data["simulation"]["duration"] = duration
    data["controller"].update(controller)
    return load_scenario_data(data, SCENARIOS / f"{name}.yaml")


def controllers(name, monkeypatch, **controller):
    """The scenario's controller on both backends (numba, numpy), reset for a single run."""
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numba")
    compiled = build(scenario(name, 1.0, disturbances=False, **controller)).controller
    assert compiled.backend == "numba"
    reference = copy.deepcopy(compiled)
    reference.backend = "numpy"
    compiled.reset(), reference.reset()
    return compiled, reference


def random_steps(controller, rng, n, n_states):
    """Random states and references, some far out (shoulders, projection), for ``n`` steps."""
    scale = np.where(rng.uniform(size=(n, 1)) < 0.2, 6.0, 1.0)
    x = rng.normal(0.0, 1.0, (n, n_states)) * scale
    outputs = len(controller.plant.output_names)
    references = [ReferenceSample(*rng.uniform(-0.5, 0.5, (3, outputs))) for _ in range(n)]
    return x, references


def relative_to_scale(a, b):
    """``|a - b|`` over the magnitude each column reaches in ``b``."""
    scale = np.maximum(np.abs(b).max(axis=0), 1e-300)
    return float((np.abs(a - b) / scale).max())


def synchronise(compiled, reference):
    """Restart the compiled controller's adaptive state from the reference's."""
    if hasattr(reference, "approximators"):
        compiled.approximators.theta[...] = reference.approximators.theta
        compiled.approximators.norms = reference.approximators.norms.copy()
        compiled.w_hat = reference.w_hat
    for name in ("integral", "theta", "E"):
        if hasattr(reference, name):
            getattr(compiled, name)[...] = getattr(reference, name)
    if hasattr(reference, "net"):  # the TET2FNN: its parameter groups (views of the compiled packs) and Xi
        for name in GROUPS:
            getattr(compiled.net.p, name)[...] = getattr(reference.net.p, name)
        compiled.xi = reference.xi


@pytest.mark.parametrize("name, changes", [
    ("cartpole_hfsmc", {}),
    ("cartpole_afhtsmc", {}),  # terminal surfaces, reaching term, 7^4 triangles clipped to a range
    # an active ball (rescaling) and an active floor, on every step
    ("cartpole_hfsmc", {"bounds": {"f": 0.05, "b": 3.0, "rho": 0.01, "b_floor": 4.9, "d_min": 0.2, "w": 1e-3}}),
    ("arm_afsmc", {}),
    ("arm_vsc_noiseless", {}),  # arm_vsc's noise is sized by a whole run of this one
    ("arm_fbsa_vsc", {}),
    ("dip_tet2fnn", {}),
    ("dip_smc", {}),
    ("dip_paper_dsmc", {}),
    ("dip_tet2fnn", {"surface": {"kind": "paper"}, "network": {"learning_rate": 0.5}}),  # bounds acting
])
def test_compiled_law_equals_numpy_reference_per_step(name, changes, monkeypatch):
    compiled, reference = controllers(name, monkeypatch, **changes)
    rng = np.random.default_rng(7)
    x, refs = random_steps(reference, rng, 300, reference.plant.n_states)
    u_c, u_n, s_c, s_n = [], [], [], []
    with np.errstate(all="ignore"):
        for xk, rk in zip(x, refs):
            u_c.append(compiled.compute(0.0, xk, rk))
            u_n.append(reference.compute(0.0, xk, rk))
            s_c.append(compiled.signals)
            s_n.append(reference.signals)
            synchronise(compiled, reference)  # the same inputs every step
    assert relative_to_scale(np.array(u_c), np.array(u_n)) <= STEP_TOLERANCE
    assert relative_to_scale(np.array(s_c), np.array(s_n)) <= STEP_TOLERANCE
    assert np.isfinite(np.array(u_c)).all()


@pytest.mark.parametrize("name", ["cartpole_afhtsmc", "arm_afsmc", "arm_fbsa_vsc", "dip_tet2fnn"])
def test_a_batch_member_is_bit_identical_to_the_same_simulation_alone(name, monkeypatch):
    compiled, _ = controllers(name, monkeypatch)
    rng = np.random.default_rng(3)
    n_steps, n_states = 40, compiled.plant.n_states
    states = rng.normal(0.0, 0.8, (n_steps, 5, n_states))
    outputs = len(compiled.plant.output_names)
    refs = [ReferenceSample(*rng.uniform(-0.3, 0.3, (3, outputs))) for _ in range(n_steps)]
    alone = copy.deepcopy(compiled)
    with np.errstate(all="ignore"):
        for batch_size in (5, 2):
            compiled.reset((batch_size,))
            batch = [(compiled.compute(0.0, states[k, :batch_size], refs[k]), compiled.signals)
                     for k in range(n_steps)]
            for member in range(batch_size):
                alone.reset()
                for k in range(n_steps):
                    u = alone.compute(0.0, states[k, member], refs[k])
                    np.testing.assert_array_equal(u, batch[k][0][member])
                    np.testing.assert_array_equal(alone.signals, batch[k][1][member])


@pytest.mark.parametrize("changes", [
    {},
    # the ball rescales and the floor clips on every step (the projection's branch of the held-back step)
    {"bounds": {"f": 0.05, "b": 3.0, "rho": 0.01, "b_floor": 4.9, "d_min": 0.2, "w": 1e-3}},
])
def test_reading_theta_mid_run_applies_the_held_back_step_and_changes_no_later_number(changes, monkeypatch):
    # The compiled law applies each adaptive step in its next pass over theta; reading theta applies it at
    # once (AdaptiveApproximators.settle), and must give the reference's theta and leave later steps alone.
    compiled, reference = controllers("cartpole_hfsmc", monkeypatch, **changes)
    read = copy.deepcopy(compiled)
    rng = np.random.default_rng(13)
    x, refs = random_steps(reference, rng, 60, reference.plant.n_states)
    with np.errstate(all="ignore"):
        for k, (xk, rk) in enumerate(zip(x, refs)):
            u = compiled.compute(0.0, xk, rk)
            reference.compute(0.0, xk, rk)
            np.testing.assert_array_equal(read.compute(0.0, xk, rk), u)
            np.testing.assert_array_equal(read.signals, compiled.signals)
            if k % 3 == 0:
                assert read.approximators.pending[0] != 0.0
                theta = read.approximators.theta  # applies the held-back step
                assert read.approximators.pending[0] == 0.0
                assert relative_to_scale(theta, reference.approximators.theta) <= STEP_TOLERANCE
                assert relative_to_scale(read.approximators.norms, reference.approximators.norms) <= STEP_TOLERANCE
                np.testing.assert_array_equal(theta[2:4].min(axis=-1) >= reference.approximators.floor[2:4], True)
    np.testing.assert_array_equal(read.approximators.theta, compiled.approximators.theta)
    np.testing.assert_array_equal(read.approximators.norms, compiled.approximators.norms)


def trajectory_difference(name, monkeypatch, duration=None, disturbances=True):
    """Worst relative difference of every logged column between the two backends over a run."""
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numba")
    loop = build(scenario(name, duration, disturbances)).loop  # built once: the arm's noise levels take a run
    runs = []
    for backend in kernels.BACKENDS:
        if hasattr(loop.controller, "backend"):
            loop.controller.backend = backend
        result = loop.run()
        runs.append((result.status, result.log.columns()[1]))
    (status_c, compiled), (status_n, reference) = runs
    assert status_c == status_n and compiled.shape == reference.shape
    return relative_to_scale(compiled, reference)


@pytest.mark.parametrize("name, duration", [("cartpole_hfsmc", 2.0), ("cartpole_afhtsmc", 2.0), ("arm_afsmc", 0.3),
                                            ("arm_fbsa_vsc", 0.3), ("dip_tet2fnn", 2.0)])  # the arm steps at 10 kHz
def test_compiled_and_numpy_runs_agree_over_the_first_seconds(name, duration, monkeypatch):
    # without the arm's noise load, whose level is measured by a whole run of another scenario
    assert trajectory_difference(name, monkeypatch, duration, disturbances=name != "arm_fbsa_vsc") <= RUN_TOLERANCE


@pytest.mark.slow
@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_compiled_and_numpy_runs_agree_over_every_bundled_scenario(path, monkeypatch):
    assert trajectory_difference(path.stem, monkeypatch) <= RUN_TOLERANCE


def test_the_backend_is_chosen_by_name_or_environment(monkeypatch):
    monkeypatch.setenv("FUZZY_SM_BACKEND", "numpy")
    assert kernels.resolve_backend() == "numpy"
    assert kernels.resolve_backend("numba") == "numba"
    monkeypatch.setenv("FUZZY_SM_BACKEND", "fortran")
    with pytest.raises(ValueError, match="unknown controller backend 'fortran'"):
        kernels.resolve_backend()
    monkeypatch.setattr(kernels, "numba", None)
    monkeypatch.delenv("FUZZY_SM_BACKEND")
    assert kernels.resolve_backend() == "numpy"  # the documented fallback without numba
    with pytest.raises(ValueError, match="numba is not installed"):
        kernels.resolve_backend("numba")


def test_a_kernel_compiles_without_a_writable_cache_folder(monkeypatch):
    # A read-only installation with no writable user cache and no NUMBA_CACHE_DIR: numba refuses
    # cache=True at decoration (import) time; the kernel is compiled per process instead.
    from numba.core import caching

    monkeypatch.setattr(caching.CacheImpl, "_locator_classes", [])

    def twice(z):
        return 2.0 * z

    with pytest.raises(RuntimeError, match="no locator available"):
        kernels.numba.njit(cache=True)(twice)
    compiled = kernels.njit(twice)
    assert compiled(1.5) == 3.0
    assert isinstance(compiled._cache, caching.NullCache)


def test_the_kernels_can_be_called_from_compiled_code(monkeypatch):
    # A compiled closed loop can call a law directly (arrays and scalars only): the same bits as the controller.
    compiled, _ = controllers("cartpole_hfsmc", monkeypatch)
    from fuzzy_sm.control.kernels import hierarchical_fuzzy_step

    @kernels.numba.njit
    def steps(xs, r, r_dot, r_ddot, constants, theta, w_hat, norms, pending, bases, u, signals, mu, work):
        out = np.empty(xs.shape[0])
        for k in range(xs.shape[0]):
            hierarchical_fuzzy_step(xs[k:k + 1], r, r_dot, r_ddot, *constants, theta, w_hat, norms, pending,
                                    bases, u, signals, mu, work)
            out[k] = u[0]
        return out

    xs = np.random.default_rng(5).normal(0.0, 0.5, (20, 4))
    reference = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    alone = copy.deepcopy(compiled)
    expected = [alone.compute(0.0, x, reference)[0] for x in xs]
    a = compiled.approximators
    theta, w_hat, norms = a.theta.reshape(1, 6, -1), np.zeros(1), a.norms.reshape(1, 6).copy()
    pending, bases = np.zeros((1, 7)), np.zeros((1, 2, theta.shape[-1]))
    u, signals = np.empty(1), np.empty((1, 18))
    got = steps(xs, *reference, compiled._kernel_args, theta, w_hat, norms, pending, bases, u, signals,
                *compiled._scratch)
    np.testing.assert_array_equal(got, expected)


def test_an_overridden_hook_runs_the_numpy_reference(monkeypatch):
    # The kernel encodes the class's hooks; an ablation that replaces one (or a subclass) must still take effect.
    compiled, reference = controllers("cartpole_afhtsmc", monkeypatch)
    assert compiled._compiled and not reference._compiled
    for controller in (compiled, reference):
        for surface in (controller.surface1, controller.surface2):
            surface.factor = lambda e_dot: 1.0
        controller.reset()
    assert not compiled._compiled
    x, r = np.array([0.3, -0.2, 0.1, 0.4]), ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    for _ in range(3):
        np.testing.assert_array_equal(compiled.compute(0.0, x, r), reference.compute(0.0, x, r))

    class Subclass(type(compiled)):
        def adapt(self, S, u, phi1, phi2):
            """No adaptation at all."""

    subclass = copy.deepcopy(compiled)
    subclass.__class__ = Subclass
    subclass.reset()
    assert subclass.backend == "numba" and not subclass._compiled


@pytest.mark.parametrize("name, changes", [
    ("cartpole_hfsmc", [{"k": 10}, {"k": 14}]),
    ("arm_afsmc", [{"c1": 40}, {"c1": 30}]),
    ("arm_vsc_noiseless", [{"K1": 30}, {"K1": 20}]),
    ("arm_fbsa_vsc", [{"gamma": 20}, {"gamma": 5}]),
    ("dip_smc", [{"K": 20}, {"K": 35}]),
    ("dip_tet2fnn", [{"compensator": {"rate": 1.0}}, {"compensator": {"rate": 3.0}}]),
])
def test_a_sweep_batch_that_varies_a_controller_number_gives_each_member_its_bits_alone(name, changes, monkeypatch):
    from fuzzy_sm.engine.batch import stack

    monkeypatch.setenv("FUZZY_SM_BACKEND", "numba")
    members = [build(scenario(name, 1.0, disturbances=False, **change)).controller for change in changes]
    merged = stack(members, "controller")
    merged.reset((len(members),))
    assert merged._compiled
    rng = np.random.default_rng(11)
    states = rng.normal(0.0, 0.5, (20, len(members), merged.plant.n_states))
    r = ReferenceSample(*np.zeros((3, len(merged.plant.output_names))))
    with np.errstate(all="ignore"):
        batched = [merged.compute(0.0, x, r) for x in states]
        for i, member in enumerate(members):
            member.reset()
            for k, x in enumerate(states):
                np.testing.assert_array_equal(member.compute(0.0, x[i], r), batched[k][i])


def test_a_loop_batched_twice_keeps_its_bits():
    # A batch merges its runs' controllers; the compiled law's work arrays belong to each reset,
    # so loops that already served one batch serve the next (one of them twice) unchanged.
    from fuzzy_sm.engine.batch import run_batch

    a, b = (build(scenario("cartpole_hfsmc", 0.05, k=k)).loop for k in (10.0, 12.0))
    alone = [a.run(), b.run()]
    run_batch([a, b], nthread=1)
    again = run_batch([a, a, b], nthread=1)
    for member, reference in zip(again, [alone[0], alone[0], alone[1]]):
        assert np.array_equal(member.log.u, reference.log.u) and np.array_equal(member.log.x, reference.log.x)
