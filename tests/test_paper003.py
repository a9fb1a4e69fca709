"""Paper 003 on the double inverted pendulum: decoupled SMC, the TET2FNN, and what the network adds.

docs/controllers/decoupled_smc.md §3-§7, §11.
"""

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS, cli, readme_table

from fuzzy_sm import runner
from fuzzy_sm.control.decoupled import DecoupledSurface, SurfaceConfig, zero_dynamics
from fuzzy_sm.fuzzy.type2 import GROUPS, TET2FNN, elliptic, preset
from fuzzy_sm.plants import load
from fuzzy_sm.scenario import load_scenario

PRINTED = dict(kind="paper", c1=5, c2=20, c_cart=0.6, phi2=25, phi_cart=5, lambda_max=0.547, switch=0.5)


@pytest.fixture(scope="module")
def linear():
    _, plant, _ = load("double_pendulum_cart")
    return plant.linearize()


@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("mode", ["cart", "pole2"])
def test_printed_surface_has_a_right_half_plane_zero_in_both_modes(linear, mode, sign):
    A, B = linear
    C = DecoupledSurface(SurfaceConfig(**PRINTED, sign=sign)).linear_gain(mode)
    zeros = zero_dynamics(A, B, C, reaching=5.0)
    assert zeros.real.max() > 1.0


def test_printed_surface_zeros_are_the_documented_ones(linear):  # decoupled_smc.md §3.3
    A, B = linear
    zeros = zero_dynamics(A, B, DecoupledSurface(SurfaceConfig(**PRINTED)).linear_gain("cart"), 5.0)
    np.testing.assert_allclose(np.sort(zeros.real), [-5.54, -5.0, -3.27, -0.43, 1.10, 4.70], atol=0.01)


def test_corrected_surface_has_all_zeros_in_the_left_half_plane(linear):
    A, B = linear
    zeros = zero_dynamics(A, B, DecoupledSurface(SurfaceConfig()).linear_gain(), 5.0)
    assert zeros.real.max() < 0
    expected = [-5.0, -4.83, -2.58 + 2.04j, -2.58 - 2.04j, -0.71 + 0.42j, -0.71 - 0.42j]
    np.testing.assert_allclose(np.sort_complex(zeros), np.sort_complex(expected), atol=0.01)


def test_membership_shape_identities():
    theta = np.linspace(-1.2, 1.2, 241)
    inside = np.abs(theta) < 1
    np.testing.assert_allclose(elliptic(theta, 1.0), np.where(inside, 1 - np.abs(theta), 0), atol=1e-15)  # triangle
    np.testing.assert_allclose(elliptic(theta, 2.0), np.sqrt(np.clip(1 - theta**2, 0, None)), atol=1e-15)  # semicircle
    for low, high in ((0.5, 0.7), (1.0, 2.0), (2.0, 8.0)):
        assert np.all(elliptic(theta, high) >= elliptic(theta, low))  # upper >= lower iff lam_up >= lam_lo


def random_network(rng, n_k=1):
    parameters = preset("normalized", 3, 5, n_k)
    for name in GROUPS:
        value = getattr(parameters, name)
        setattr(parameters, name, value + 0.05 * rng.standard_normal(value.shape))
    parameters.omega = rng.standard_normal(parameters.omega.shape)
    parameters.chi = rng.standard_normal(parameters.chi.shape)
    parameters.lam_up = np.maximum(parameters.lam_up, parameters.lam_lo)
    return TET2FNN(parameters)


def richardson(f, x0, h=1e-4):
    """Central difference with one Richardson step: truncation O(h^4)."""
    def central(step):
        return (f(x0 + step) - f(x0 - step)) / (2 * step)
    return (4 * central(h / 2) - central(h)) / 3


@pytest.mark.parametrize("n_k", [1, 2])
def test_gradients_equal_finite_differences_for_every_group(n_k):
    rng = np.random.default_rng(n_k)
    net = random_network(rng, n_k)
    g = rng.standard_normal(n_k)
    for _ in range(3):
        A = rng.uniform(-0.8, 0.8, 3)
        net.forward(A)
        grads = net.gradients(g)
        for name in GROUPS:
            values = getattr(net.p, name)
            for index in np.ndindex(values.shape):
                original = values[index]

                def objective(value, index=index, values=values, original=original):
                    values[index] = value
                    result = float(net.forward(A) @ g)
                    values[index] = original
                    return result

                numeric, analytic = richardson(objective, original), grads[name][index]
                assert abs(numeric - analytic) <= 1e-6 * abs(analytic) + 1e-10, (name, index, numeric, analytic)
        net.forward(A)


def test_amygdala_and_orbitofrontal_gradients_are_opposite():
    net = random_network(np.random.default_rng(5))
    net.forward(np.array([0.2, -0.4, 0.7]))
    grads = net.gradients()
    np.testing.assert_array_equal(grads["chi"], -grads["omega"])
    assert np.abs(grads["omega"]).max() > 0


def test_network_is_batch_first():
    net = random_network(np.random.default_rng(6))
    inputs = np.random.default_rng(7).uniform(-1, 1, (4, 3))
    batched = net.forward(inputs)
    singles = [net.forward(a) for a in inputs]
    np.testing.assert_allclose(batched, np.array(singles), rtol=1e-14)


def test_paper_table2_preset_fires_almost_nowhere():
    net = TET2FNN(preset("paper_table2"), clamp=False)
    u = net.forward(np.array([0.3, -0.2, 0.5]))
    assert net.last.S_up == 0 and net.last.S_lo == 0 and u[0] == 0.0  # guarded: no NaN
    net.learn(0.5, dict.fromkeys(GROUPS, 0.01))
    assert all(np.isfinite(getattr(net.p, g)).all() for g in GROUPS)


@pytest.fixture(scope="module")
def dip_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper003")
    runs = {}
    for name in ("dip_smc", "dip_tet2fnn", "dip_compensator_only"):
        runs[name] = runner.run(load_scenario(SCENARIOS / f"{name}.yaml"), out / name, video=False)
    return runs


def rmse(outputs, state):
    return outputs.metrics["outputs"][state]["rmse"]


def test_corrected_smc_settles_with_the_reproduced_rmse(dip_runs):  # docs/reproduction/003.md
    smc = dip_runs["dip_smc"]
    assert smc.result.status == "ok"
    assert rmse(smc, "x1") == pytest.approx(0.0576, rel=0.1) and rmse(smc, "x3") == pytest.approx(0.0364, rel=0.1)
    assert max(smc.metrics["outputs"][o]["late_max_error"] for o in ("x1", "x3")) < 0.1  # settled


def test_tet2fnn_settles_and_adds_next_to_nothing(dip_runs):
    network, ablation = dip_runs["dip_tet2fnn"], dip_runs["dip_compensator_only"]
    for outputs in (network, ablation):
        assert outputs.result.status == "ok"
        assert max(outputs.metrics["outputs"][o]["late_max_error"] for o in ("x1", "x3")) < 0.1
    for state in ("x1", "x3"):  # docs/reproduction/003.md: identical to the 4th decimal
        assert rmse(network, state) == pytest.approx(rmse(ablation, state), abs=2e-4)
    assert np.abs(network.result.log["u_nn"]).max() < 0.5  # the network's share of a 50 N control


def test_tet2fnn_run_is_fast_enough(dip_runs):
    assert dip_runs["dip_tet2fnn"].result.wall_time < 20  # "well under a minute" for 10 s


def test_printed_dsmc_falls_with_exit_code_3(tmp_path):
    done = cli("run", SCENARIOS / "dip_paper_dsmc.yaml", "--out", tmp_path, "--no-video")
    assert done.returncode == 3
    (line,) = done.stderr.strip().splitlines()
    assert "fallen" in line and "diverged" in line


def test_printed_dsmc_falls_from_the_reduced_state_too(tmp_path):
    data = yaml.safe_load((SCENARIOS / "dip_paper_dsmc.yaml").read_text())
    data["initial_state"] = ["15*pi/180", 0, "2.5*pi/180", 0, 0, 0]
    data["outputs"]["video"]["enabled"] = False
    path = tmp_path / "reduced.yaml"
    path.write_text(yaml.safe_dump(data))
    assert runner.run(load_scenario(path), tmp_path / "out").result.status == "diverged"


def test_readme_paper003_table(dip_runs, root):
    rows = readme_table(root, "Table 3: SMC", page="docs/results.md")
    for label, name in (("ours: SMC (corrected surface)", "dip_smc"), ("ours: TET2FNN + compensator", "dip_tet2fnn"),
                        ("ours: compensator alone (network off)", "dip_compensator_only")):
        r1, r2 = rmse(dip_runs[name], "x1"), rmse(dip_runs[name], "x3")
        assert rows[label] == [f"{r1:.4f}", f"{r2:.4f}", f"{(r1 + r2) / 2:.4f}"], label
