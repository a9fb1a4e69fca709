"""Papers 002 and 004 on the two-link arm, in MuJoCo (docs/controllers/arm_smc.md §8, vsc.md §8)."""

import pytest
from conftest import SCENARIOS, readme_table

from fuzzy_sm.compare import compare
from fuzzy_sm.scenario import build, load_scenario

# Our own measured values (seeds 0-9, MuJoCo 4.0.1): a later change must not alter them silently.
GOLDEN_002 = {  # name: {joint: (IAE, ITAE, ISV)} means over the seeds
    "arm_afsmc": {1: (0.05392, 0.01327, 4.671e4), 2: (0.07897, 0.02974, 6064.0)},
    "arm_smc": {1: (0.05844, 0.05611, 1.183e4), 2: (0.08920, 0.09405, 2996.0)},
}
GOLDEN_004 = {"arm_vsc": (17.36, 1.692), "arm_fbsa_vsc": (0.128, 0.474), "arm_vsc_noiseless": (17.1, 1.175)}


@pytest.fixture(scope="module")
def paper002(tmp_path_factory):
    scenarios = [load_scenario(SCENARIOS / f"{name}.yaml") for name in ("arm_smc", "arm_afsmc")]
    comparison = compare(scenarios, tmp_path_factory.mktemp("paper002"), seeds=10, jobs=2)  # the command of docs/results.md
    return {r.setup.scenario.name: r for r in comparison.results}


@pytest.fixture(scope="module")
def paper004(tmp_path_factory):
    scenarios = [load_scenario(SCENARIOS / f"{n}.yaml") for n in ("arm_vsc", "arm_fbsa_vsc", "arm_vsc_noiseless")]
    comparison = compare(scenarios, tmp_path_factory.mktemp("paper004"))
    return {r.setup.scenario.name: r for r in comparison.results}


def means(result, joint):
    output, torque = f"x{joint}", f"tau{joint}"
    m = result.metrics
    return (m["outputs"][output]["iae"]["mean"], m["outputs"][output]["itae"]["mean"],
            m["control"][torque]["isv"]["mean"])


@pytest.mark.slow  # ten seeds of two controllers
def test_every_seed_is_stable_and_tracks(paper002):
    for result in paper002.values():
        assert result.seeds == list(range(10))
        assert all(run["status"] == "ok" for run in result.runs)
    # arm_smc.md §8: |e| over [1, 3] s
    for run in paper002["arm_afsmc"].runs:
        assert max(run["outputs"][o]["late_max_error"] for o in ("x1", "x2")) < 0.01
    for run in paper002["arm_smc"].runs:
        assert max(run["outputs"][o]["late_max_error"] for o in ("x1", "x2")) < 0.06


@pytest.mark.slow  # ten seeds of two controllers
def test_afsmc_beats_smc_on_iae_and_itae_for_both_joints(paper002):
    for joint in (1, 2):
        afsmc, smc = means(paper002["arm_afsmc"], joint), means(paper002["arm_smc"], joint)
        assert afsmc[0] < smc[0], f"IAE joint {joint}"
        assert afsmc[1] < smc[1] / 2, f"ITAE joint {joint}"


@pytest.mark.slow  # ten seeds of two controllers
def test_paper002_golden_metrics(paper002):
    for name, joints in GOLDEN_002.items():
        for joint, expected in joints.items():
            assert means(paper002[name], joint) == pytest.approx(expected, rel=1e-3), (name, joint)


@pytest.mark.slow  # ten seeds of two controllers
def test_afsmc_adaptive_states_stay_in_their_documented_ranges(paper002):
    log = paper002["arm_afsmc"].log  # seed 0
    E1, E2 = log["E_hat1"], log["E_hat2"]
    assert (E1[1:] <= E1[:-1]).all() and (E2[1:] <= E2[:-1]).all()  # E_hat is non-increasing (rho non-decreasing)
    assert -450 <= E1[-1] <= -300 and -150 <= E2[-1] <= -100  # arm_smc.md §8


@pytest.mark.slow  # ten seeds of two controllers
def test_readme_paper002_table(paper002, root):
    for name, label in (("arm_afsmc", "AFSMC"), ("arm_smc", "SMC")):
        m = paper002[name].metrics
        lines = [line for line in (root / "docs" / "results.md").read_text().splitlines() if line.startswith(f"| ours: {label} |")]
        assert len(lines) == 2
        for joint, line in zip((1, 2), lines):
            o, c = m["outputs"][f"x{joint}"], m["control"][f"tau{joint}"]
            cells = [f"{o['iae']['mean'] * 100:.2f} ± {o['iae']['std'] * 100:.2f}",
                     f"{o['itae']['mean'] * 100:.2f} ± {o['itae']['std'] * 100:.2f}",
                     f"{c['isv']['mean'] / 1e4:.2f} ± {c['isv']['std'] / 1e4:.2f}"]
            assert line == f"| ours: {label} | {joint} | " + " | ".join(cells) + " |"


@pytest.mark.slow  # three 3 s arm runs on the Python path (11 s): the reproduction's orderings check the same in the slow suite
def test_fbsa_vsc_overshoots_less_than_vsc_on_both_joints(paper004):
    overshoot = {name: tuple(r.metrics["outputs"][o]["overshoot"] for o in ("x1", "x2")) for name, r in paper004.items()}
    for joint in (0, 1):
        assert overshoot["arm_fbsa_vsc"][joint] < overshoot["arm_vsc"][joint]
    assert 10 <= overshoot["arm_vsc"][0] <= 22  # vsc.md §8
    assert max(overshoot["arm_fbsa_vsc"]) <= 1.0
    for name, expected in GOLDEN_004.items():
        assert overshoot[name] == pytest.approx(expected, abs=5e-3), name


@pytest.mark.slow  # three 3 s arm runs on the Python path (11 s): the reproduction's orderings check the same in the slow suite
def test_both_are_stable_under_the_noise_load(paper004):
    for name in ("arm_vsc", "arm_fbsa_vsc"):
        result = paper004[name]
        assert result.status == "ok"
        assert max(result.metrics["outputs"][o]["late_max_error"] for o in ("x1", "x2")) < 0.05
        noise = result.log["noise_j1"]
        assert noise.std() > 1.0  # the load really acted


@pytest.mark.slow  # three 3 s arm runs on the Python path (11 s): the reproduction's orderings check the same in the slow suite
def test_noise_is_40_percent_of_the_undisturbed_control_amplitude(paper004):
    import numpy as np

    reference = paper004["arm_vsc_noiseless"].log
    setup = build(load_scenario(SCENARIOS / "arm_vsc.yaml"))
    (torque,) = setup.loop.disturbances.torques
    for dof, joint in ((0, "tau1"), (1, "tau2")):
        assert torque.channels[dof].std == pytest.approx(0.4 * np.sqrt(np.mean(reference[joint] ** 2)), rel=1e-12)
        assert torque.channels[dof].period == pytest.approx(0.01)


@pytest.mark.slow  # three 3 s arm runs on the Python path (11 s): the reproduction's orderings check the same in the slow suite
def test_readme_paper004_table(paper004, root):
    order = ("arm_vsc", "arm_fbsa_vsc", "arm_vsc_noiseless")
    m = {name: paper004[name].metrics for name in order}
    rows = readme_table(root, "overshoot, joint 1", page="docs/results.md")
    assert rows["overshoot, joint 1"][1:] == [f"{m[n]['outputs']['x1']['overshoot']:.4g} %" for n in order]
    assert rows["overshoot, joint 2"][1:] == [f"{m[n]['outputs']['x2']['overshoot']:.4g} %" for n in order]
    assert rows["max \\|e1\\|, last second"][1:] == [f"{m[n]['outputs']['x1']['late_max_error']:.4g} rad" for n in order]
    assert rows["max \\|u\\|"][1:] == [f"{m[n]['control']['max_abs']:.4g} N m" for n in order]
