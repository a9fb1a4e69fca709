"""Every bundled scenario keeps the values its `expect:` block pins (our own measurements, not the papers')."""

import pytest
from conftest import SCENARIOS

from fuzzy_sm import runner
from fuzzy_sm.compare import lookup
from fuzzy_sm.scenario import build, load_scenario

BUNDLED = sorted(SCENARIOS.glob("*.yaml"))
# The 100 s paper-000 runs take ~10 s each, the continuum robot's 3 s runs ~15 s (those with noise
# run their reference first): slow; everything else runs in the default suite.
HEAVY = {"cartpole_afhtsmc.yaml", "cartpole_afhsmc.yaml", "continuum_vsc.yaml", "continuum_fbsa_vsc.yaml",
         "continuum_vsc_noiseless.yaml", "continuum_fbsa_vsc_noiseless.yaml"}
# The published controllers on dm_control's and Gymnasium's models (std_*.yaml, docs/standard_models.md):
# compiled in the slow suite, 3-30 s each on the Python path the default suite takes: slow.
HEAVY |= {p.name for p in SCENARIOS.glob("std_*.yaml")}
# The three arm scenarios whose masses are redrawn every millisecond: 3 s each on the Python path, compiled
# in the slow suite.
HEAVY |= {"arm_afsmc.yaml", "arm_smc.yaml", "arm_pd.yaml"}


def test_every_bundled_scenario_pins_its_results():
    for path in BUNDLED:
        assert load_scenario(path).config.expect, path.name


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.slow) if p.name in HEAVY else p for p in BUNDLED],
                         ids=lambda p: p.stem)
def test_expected_values_hold(path):
    loaded = load_scenario(path)
    setup = build(loaded)
    document = runner.metrics_document(setup, setup.loop.run())
    for expected in loaded.config.expect:
        value = lookup(document, tuple(expected.metric.split(".")))
        if isinstance(expected.value, str) or expected.value is None:
            assert value == expected.value, expected.metric
        else:
            assert value == pytest.approx(expected.value, rel=expected.rel_tolerance, abs=expected.tolerance), expected.metric
