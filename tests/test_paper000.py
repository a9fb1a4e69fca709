"""Paper 000 in MuJoCo: AFHTSMC against AFHSMC, 100 s of tracking (docs/controllers/hierarchical_smc.md §13)."""

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS, readme_table

# Two 100 s runs of 2401-rule controllers: part of the slow suite (`pytest -m slow`, run by .ci/run).
pytestmark = pytest.mark.slow

from fuzzy_sm import runner
from fuzzy_sm.compare import compare
from fuzzy_sm.scenario import build, load_scenario


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper000")
    scenarios = [load_scenario(SCENARIOS / f"cartpole_{name}.yaml") for name in ("afhtsmc", "afhsmc")]
    comparison = compare(scenarios, out)  # what the command of docs/results.md runs
    return {r.setup.scenario.name.removeprefix("cartpole_"): r for r in comparison.results}, comparison


def test_both_100_s_runs_finish_without_nan(pair):
    runs, _ = pair
    for result in runs.values():
        assert result.status == "ok"
        assert len(result.log) == 100_000
        assert np.isfinite(result.log.x).all() and np.isfinite(result.log.u).all()


def test_terminal_surface_settles_below_001_and_the_linear_one_does_not(pair):
    runs, _ = pair
    terminal, linear = runs["afhtsmc"].metrics["controller"], runs["afhsmc"].metrics["controller"]
    assert terminal["transition_time_0.01"] == pytest.approx(5.15, abs=0.05)  # docs/reproduction/000.md: 5.153 s
    assert linear["transition_time_0.01"] is None  # docs/reproduction/000.md: not settled
    assert terminal["transition_time_0.05"] == pytest.approx(4.18, abs=0.02)
    assert linear["transition_time_0.05"] == pytest.approx(5.09, abs=0.02)
    assert terminal["late_max_abs_S"] < linear["late_max_abs_S"]
    t, S = runs["afhtsmc"].log.t, runs["afhtsmc"].log["S"]
    assert np.abs(S[t > 6]).max() < 0.01


def test_late_tracking_errors_match_the_reproduction(pair):
    runs, _ = pair
    terminal, linear = runs["afhtsmc"].metrics["outputs"], runs["afhsmc"].metrics["outputs"]
    assert terminal["x1"]["late_max_error"] == pytest.approx(2.1e-3, rel=0.05)
    assert terminal["x3"]["late_max_error"] == pytest.approx(1.05e-2, rel=0.05)
    assert linear["x1"]["late_max_error"] == pytest.approx(2.7e-3, rel=0.05)
    assert linear["x3"]["late_max_error"] == pytest.approx(1.7e-2, rel=0.05)
    for outputs in (terminal, linear):  # the bounds of hierarchical_smc.md §13
        assert outputs["x1"]["late_max_error"] < 5e-3 and outputs["x3"]["late_max_error"] < 3e-2


def test_guard_activity_and_force_ranges_match_the_reproduction(pair):
    runs, _ = pair
    assert runs["afhtsmc"].metrics["controller"]["guard_active_fraction"] == pytest.approx(0.04, abs=0.01)
    assert runs["afhsmc"].metrics["controller"]["guard_active_fraction"] == pytest.approx(0.40, abs=0.01)
    u = runs["afhtsmc"].log.u[:, 0]
    assert (u.min(), u.max()) == pytest.approx((-191.3, 90.0), abs=0.1)
    u = runs["afhsmc"].log.u[:, 0]
    assert (u.min(), u.max()) == pytest.approx((-137.5, 79.2), abs=0.1)


def test_comparison_outputs_are_written(pair):
    _, comparison = pair
    assert comparison.files["plot"].stat().st_size > 0
    table = comparison.files["table"].read_text()
    assert "| transition time, last \\|S\\| > 0.01 [s] | 5.153 | not settled |" in table.replace("|S|", "\\|S\\|")


def variant(tmp_path, name, duration, edit):
    data = yaml.safe_load((SCENARIOS / f"cartpole_{name}.yaml").read_text())
    data["simulation"]["duration"] = duration
    data["outputs"]["video"]["enabled"] = False
    edit(data)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_scenario(path)


@pytest.mark.parametrize("name", ["afhtsmc", "afhsmc"])
def test_without_the_guard_seed_000_diverges(tmp_path, name):
    # hierarchical_smc.md §7: without D_min the estimate D_hat crosses zero and the run diverges
    loaded = variant(tmp_path, name, 4.0, lambda d: d["controller"]["bounds"].update(d_min=0))
    result = runner.run(loaded, tmp_path / "out", video=False).result
    assert result.status == "diverged" and result.diverged_at < 3.0


def test_afhtsmc_without_the_terminal_factor_in_its_laws_diverges(tmp_path):
    # hierarchical_smc.md §9.2: without phi_r in the adaptive laws the AFHTSMC scenario diverges
    setup = build(variant(tmp_path, "afhtsmc", 6.0, lambda d: None))
    for surface in (setup.controller.surface1, setup.controller.surface2):
        surface.factor = lambda e_dot: 1.0
    result = setup.loop.run()
    assert result.status == "diverged" and 3.5 < result.diverged_at < 5.0


def test_readme_results_are_those_of_the_runs(pair, root):
    runs, _ = pair
    terminal, linear = runs["afhtsmc"].metrics, runs["afhsmc"].metrics

    def cells(document):
        c, o = document["controller"], document["outputs"]
        settle = c["transition_time_0.01"]
        return [
            f"{c['transition_time_0.05']:.3f} s", "not settled" if settle is None else f"{settle:.3f} s",
            f"{c['late_max_abs_S']:.2g}" if c["late_max_abs_S"] < 0.01 else f"{c['late_max_abs_S']:.3g}",
            f"{o['x1']['late_max_error']:.2e} rad", f"{o['x3']['late_max_error']:.2e} m",
            f"{o['x3']['settling_time']:.2f} s", f"{document['control']['max_abs']:.1f} N",
            f"{100 * c['guard_active_fraction']:.1f} % of the time",
        ]

    rows = readme_table(root, "transition time, last \\|S\\| > 0.05", page="docs/results.md")
    measured = list(zip(*(cells(terminal), cells(linear))))
    assert len(rows) == len(measured)
    for (label, row), (ours_terminal, ours_linear) in zip(rows.items(), measured):
        assert row[1:] == [ours_terminal, ours_linear], label
