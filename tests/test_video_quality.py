"""The video's picture quality (docs/performance.md, "The default video"): ``fast`` and ``fine``."""

import mujoco
import numpy as np
import pytest
import yaml
from conftest import ROOT, SCENARIOS

import fuzzy_sm
from fuzzy_sm.errors import InputError
from fuzzy_sm.render import render_frames
from fuzzy_sm.scenario.schema import VideoConfig


@pytest.mark.slow  # two OpenGL contexts: about 2 s on a quiet 2-core machine, 5 s on a loaded one
def test_fast_draws_the_fine_picture_without_multisampling_and_leaves_the_model_alone():
    model = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "cartpole.xml"))
    samples = model.vis.quality.offsamples
    t, qpos = np.array([0.0, 0.1]), np.array([[0.1, 0.3], [0.2, -0.3]])[:, : model.nq]
    options = dict(fps=10, width=96, height=64, camera="side", workers=1)
    fine = render_frames(model, t, qpos, quality="fine", **options).astype(int)
    fast = render_frames(model, t, qpos, quality="fast", **options).astype(int)
    assert model.vis.quality.offsamples == samples > 0  # the model is not changed
    assert fine.shape == fast.shape == (2, 64, 96, 3)
    differs = np.abs(fine - fast).max(axis=-1) > 0
    assert differs.any()  # only the edges: the same scene, not smoothed
    assert differs.mean() < 0.2
    assert abs(fine.mean() - fast.mean()) < 2.0
    with pytest.raises(InputError, match="quality: expected one of fast, fine, got 'best'"):
        render_frames(model, t, qpos, quality="best", **options)


def test_a_scenario_names_its_quality_and_a_wrong_one_is_one_line():
    assert VideoConfig().quality == "fast" and VideoConfig(quality="fine").quality == "fine"
    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["outputs"]["video"]["quality"] = "best"
    with pytest.raises(InputError) as err:
        fuzzy_sm.load(data)
    assert "outputs.video.quality" in str(err.value) and "\n" not in str(err.value)
