"""Classical baselines that hold each plant, with their bundled scenarios and videos."""

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS, cli

from fuzzy_sm import runner
from fuzzy_sm.control import LQR
from fuzzy_sm.log import Log
from fuzzy_sm.plants import load
from fuzzy_sm.scenario import load_scenario


def _dip_lqr(tmp_path_factory, *options):
    out = tmp_path_factory.mktemp("dip_lqr")
    done = cli("run", SCENARIOS / "dip_lqr.yaml", "--out", out, *options)
    assert done.returncode == 0, done.stderr
    return out, Log.load(out / "log.npz")


@pytest.fixture(scope="module")
def dip_run(tmp_path_factory):
    """``fuzzy-sm run scenarios/dip_lqr.yaml`` without its video (the slow suite draws it: :func:`dip_run_with_video`)."""
    return _dip_lqr(tmp_path_factory, "--no-video")


@pytest.fixture(scope="module")
def dip_run_with_video(tmp_path_factory):
    return _dip_lqr(tmp_path_factory)


def test_dip_lqr_holds_both_poles_within_a_degree_after_5_s(dip_run):
    _, tr = dip_run
    late = tr["t"] >= 5
    assert np.degrees(np.abs(tr["x1"][late]).max()) < 1.0
    assert np.degrees(np.abs(tr["x3"][late]).max()) < 1.0
    assert np.abs(tr["d1"] - 0.0873 * np.sin(tr["t"])).max() < 1e-12  # the disturbance acted throughout


@pytest.mark.slow  # a 10 s video drawn and decoded
def test_dip_video_shows_cart_and_both_poles(dip_run_with_video):
    import imageio_ffmpeg
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    out, _ = dip_run_with_video
    video = mediapy.read_video(str(out / "video.mp4"))
    assert abs(len(video) - 300) <= 2
    for frame in (video[0], video[-1]):
        r, g, b = (frame[..., i].astype(int) for i in range(3))
        assert ((r > 170) & (g > 80) & (g < 190) & (b < 90)).sum() > 100  # orange pole 1
        assert ((g > 140) & (r < 120) & (b < 130)).sum() > 100  # green pole 2
        assert ((b > 150) & (r < 90)).sum() > 200  # blue cart


def test_lqr_gain_stabilises_the_linearisation():
    _, plant, _ = load("double_pendulum_cart")
    controller = LQR(plant, 1e-3, [1000, 1, 1000, 1, 0.01, 0.01], 0.01)
    closed = controller.A - controller.B @ controller.K
    assert np.all(np.linalg.eigvals(closed).real < 0)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(closed)), np.sort_complex(controller.closed_loop_poles))


def arm_variant(tmp_path, seed):
    data = yaml.safe_load((SCENARIOS / "arm_pd.yaml").read_text())
    data["seed"] = seed
    data["outputs"]["video"]["enabled"] = False
    path = tmp_path / f"arm_{seed}.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_scenario(path)


def late_rmse(log, start=1.0):
    late = log.t >= start
    return [float(np.sqrt(np.mean((log[f"x{j}"][late] - log[f"r{j}"][late]) ** 2))) for j in (1, 2)]


@pytest.mark.slow  # 3 s of the arm on the Python path (6 s)
def test_arm_pd_tracks_seed_002_trajectories_under_random_masses(tmp_path):
    outputs = runner.run(arm_variant(tmp_path, 0), tmp_path / "a")
    log = outputs.result.log
    assert outputs.result.status == "ok"
    assert max(late_rmse(log)) < 0.02
    # the masses really jumped every millisecond within paper 002's ranges, and the load acted
    m1, m2 = log["link1_mass"], log["link2_mass"]
    assert 2 <= m1.min() and m1.max() < 4 and 1 <= m2.min() and m2.max() < 4
    assert len(np.unique(m1)) > 2500
    assert -7 <= log["load_j2"].min() and log["load_j2"].max() <= 0


@pytest.mark.slow  # three whole arm runs; determinism per seed is also held by the API and sweep tests
def test_arm_pd_is_deterministic_per_seed(tmp_path):
    first = runner.run(arm_variant(tmp_path, 3), tmp_path / "a").result.log
    again = runner.run(arm_variant(tmp_path, 3), tmp_path / "b").result.log
    other = runner.run(arm_variant(tmp_path, 4), tmp_path / "c").result.log
    assert np.array_equal(first.columns()[1], again.columns()[1])
    assert not np.array_equal(first["link1_mass"], other["link1_mass"])
    assert max(late_rmse(other)) < 0.02


def test_cartpole_lqr_regulates(tmp_path):
    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["outputs"]["video"]["enabled"] = False
    path = tmp_path / "lqr.yaml"
    path.write_text(yaml.safe_dump(data))
    log = runner.run(load_scenario(path), tmp_path / "out").result.log
    assert np.abs(log["x1"][log.t >= 5]).max() < 0.01 and np.abs(log["x3"][log.t >= 10]).max() < 0.05


@pytest.mark.parametrize("model", ["cartpole", "double_pendulum_cart", "two_link_arm"])
def test_validate_passes_for_every_bundled_model(model):
    done = cli("validate", model, "--samples", "300")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "FAIL" not in done.stdout


def test_readme_baseline_numbers_are_those_of_the_runs(dip_run, tmp_path, root):
    _, tr = dip_run
    late = tr["t"] >= 5
    arm = runner.run(arm_variant(tmp_path, 0), tmp_path / "arm").result.log
    rmse = late_rmse(arm)
    expected = [
        ("dip_lqr", "max \\|x1\\| after 5 s", f"{np.degrees(np.abs(tr['x1'][late]).max()):.3f}°"),
        ("dip_lqr", "max \\|x3\\| after 5 s", f"{np.degrees(np.abs(tr['x3'][late]).max()):.3f}°"),
        ("arm_pd (seed 0)", "RMSE of joint 1 after 1 s", f"{rmse[0]:.4f} rad"),
        ("arm_pd (seed 0)", "RMSE of joint 2 after 1 s", f"{rmse[1]:.4f} rad"),
    ]
    table = [line for line in (root / "docs" / "results.md").read_text().splitlines() if line.startswith("| dip_lqr") or line.startswith("| arm_pd")]
    assert len(table) == len(expected)
    for line, (run, quantity, value) in zip(table, expected):
        assert line == f"| {run} | {quantity} | {value} |"
