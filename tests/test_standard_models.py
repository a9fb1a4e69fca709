"""The published controllers on dm_control's and Gymnasium's models (docs/standard_models.md): the
results table in docs/results.md and docs/standard_models.md is what the runs of scenarios/std_*.yaml give."""

import importlib.util

import mujoco
import numpy as np
import pytest
from conftest import SCENARIOS

ROOT = SCENARIOS.parent


def _make():
    spec = importlib.util.spec_from_file_location("standard_models_make", ROOT / "docs" / "standard_models" / "make.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


make = _make()


def test_both_files_hold_the_same_table_with_a_row_per_scenario():
    readme, page = (make.table_in(path) for path in make.TARGETS)
    assert readme == page
    assert readme[0] == make.HEADER
    names = [line.split("|")[1].strip().strip("`") for line in readme[2:]]
    assert names == [path.name for path in make.scenario_paths()] and len(names) == 6


def test_every_standard_scenario_names_a_package_model():
    import yaml

    for path in make.scenario_paths():
        model = yaml.safe_load(path.read_text())["plant"]["model"]
        assert isinstance(model, dict) and set(model) <= {"dm_control", "gymnasium"}, path.name


def test_a_limit_counts_as_reached_where_the_logged_position_meets_its_range():
    model = mujoco.MjModel.from_xml_string("""
<mujoco><worldbody><body><joint name="s" type="slide" axis="1 0 0" range="-1 1"/><geom size="0.1" mass="1"/>
<body><joint name="h" axis="0 1 0"/><geom size="0.1" mass="1"/></body></body></worldbody></mujoco>""")
    inside = np.array([[0.5, 9.0], [-0.99, -9.0]])  # the hinge is not limited: any angle
    assert make.limits_reached(model, inside) == []
    assert make.limits_reached(model, np.vstack((inside, [[1.0, 0.0]]))) == ["s"]
    model.jnt_margin[0] = 0.05  # MuJoCo's limit acts from margin inside the range on
    assert make.limits_reached(model, np.vstack((inside, [[0.96, 0.0]]))) == ["s"]


@pytest.mark.slow
def test_the_tables_are_what_the_runs_give():
    lines = make.table()
    for path in make.TARGETS:
        assert make.table_in(path) == lines, path.name


def test_lqr_linearises_a_family_plant():
    """The LQR of std_gym_inverted_double_pendulum_lqr.yaml takes A, B from the family plant's own
    linearisation, and its gain makes that linearisation stable (B in N: u is the cart's force)."""
    from fuzzy_sm.control import LQR
    from fuzzy_sm.plants import load
    from fuzzy_sm.plants.families.cart_pendulum import CartPendulum
    from fuzzy_sm.plants.sources import package_model

    _, plant, _ = load(str(package_model("gymnasium", "inverted_double_pendulum").path))
    assert isinstance(plant, CartPendulum) and plant.n == 2 and list(plant.actuator_gear) == [500.0]
    controller = LQR(plant, 1e-3, [1000, 1, 1000, 1, 0.01, 0.01], 0.01)
    f, b = plant.control_affine(np.zeros(6))
    np.testing.assert_allclose(controller.B[1::2, 0], b, rtol=1e-6)  # the input column is b of x'' = f + b u
    assert np.all(np.linalg.eigvals(controller.A - controller.B @ controller.K).real < 0)
