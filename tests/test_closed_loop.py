"""Closed-loop runs in MuJoCo: the bundled paper-001 scenarios (docs/controllers/hierarchical_smc.md §13)."""

import json

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS, cli, readme_table

from fuzzy_sm import runner
from fuzzy_sm.log import Log
from fuzzy_sm.scenario import load_scenario


def _main_job(tmp_path_factory, *options):
    out = tmp_path_factory.mktemp("cartpole_hfsmc")
    done = cli("run", SCENARIOS / "cartpole_hfsmc.yaml", "--out", out, *options)
    assert done.returncode == 0, done.stderr
    return out, json.loads((out / "metrics.json").read_text()), Log.load(out / "log.npz"), done.stdout


@pytest.fixture(scope="module")
def bundled_run(tmp_path_factory):
    """The README's main job, `fuzzy-sm run scenarios/cartpole_hfsmc.yaml`, without its video: every number of it.

    The 30 s video is most of the run's cost (docs/performance.md); the slow suite runs the command exactly as the
    README writes it (:func:`bundled_run_with_video`), and tests/test_gl_backends.py draws with both backends here.
    """
    return _main_job(tmp_path_factory, "--no-video")


@pytest.fixture(scope="module")
def bundled_run_with_video(tmp_path_factory):
    """The README's main job exactly as a user runs it, video included; its log at full rate."""
    return _main_job(tmp_path_factory)


def _assert_the_run_outputs(out, stdout, names):
    for name in names:
        assert (out / name).stat().st_size > 0, name
    header = (out / "trajectory.csv").read_text().split("\n", 1)[0].split(",")
    assert header[:6] == ["t", "x1", "x2", "x3", "x4", "u"]
    assert {"s1", "s2", "S", "w_hat", "norm_theta_f1", "d1", "d2"} <= set(header)
    assert "IAE" in stdout


def test_bundled_run_writes_every_output_but_the_video_it_was_told_to_skip(bundled_run):
    out, _, _, stdout = bundled_run
    _assert_the_run_outputs(out, stdout, ("metrics.json", "trajectory.csv", "plot.png", "scenario.yaml", "run.json"))
    assert not (out / "video.mp4").exists() and json.loads((out / "run.json").read_text())["video"] is False


@pytest.mark.slow  # the 30 s video (12 s of both cores); the default suite checks the rest without it
def test_bundled_run_writes_every_output(bundled_run_with_video):
    out, metrics, trajectory, stdout = bundled_run_with_video
    _assert_the_run_outputs(out, stdout, ("metrics.json", "trajectory.csv", "plot.png", "video.mp4", "scenario.yaml"))
    assert "video" in stdout


def test_bundled_trajectory_is_every_20th_sample_at_50_hz(bundled_run):
    out, _, log, _ = bundled_run
    csv = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
    assert len(log) == 30_000 and len(csv) == 1500
    np.testing.assert_allclose(csv["t"], np.arange(1500) * 0.02, rtol=0, atol=1e-12)
    for name in csv.dtype.names:  # the log's own samples, to the CSV's 10 significant digits
        np.testing.assert_allclose(csv[name], log[name][::20], rtol=1e-9, atol=1e-300, err_msg=name)


@pytest.mark.slow  # the folder's size includes its video
def test_bundled_run_folder_is_under_6_mb_and_the_readme_says_its_sizes(bundled_run_with_video, root):
    out, _, _, _ = bundled_run_with_video
    sizes = {p.name: p.stat().st_size for p in out.iterdir()}
    assert sum(sizes.values()) < 6e6, sizes
    rows = readme_table(root, "log.npz", page="docs/outputs.md")  # its sizes table: benchmarks/folder_sizes.py
    for name in ("log.npz", "trajectory.csv"):  # the bits of the run, not of the video encoder or the plotter
        shown = float(rows[name][0].split()[0])
        assert abs(sizes[name] / 1e6 - shown) <= 0.011, (name, sizes[name], shown)


def test_metrics_document_has_the_promised_shape(bundled_run):
    _, metrics, _, _ = bundled_run
    assert metrics["scenario"] == "cartpole_hfsmc" and metrics["status"] == "ok" and metrics["diverged_at"] is None
    assert set(metrics["outputs"]) == {"x1", "x3"}
    for output in metrics["outputs"].values():
        assert set(output) == {"iae", "itae", "ise", "rmse", "settling_time", "overshoot", "late_max_error"}
    assert set(metrics["control"]) == {"isv", "max_abs", "chattering", "total_variation_rate",
                                       "high_frequency_fraction"}
    assert metrics["controller"]["transition_time"] == metrics["controller"]["transition_time_0.05"]
    assert metrics["controller"]["transition_time"] == pytest.approx(0.825, abs=1e-9)
    assert metrics["controller"]["guard_active_fraction"] == 0.0  # never acts in paper 001 (hierarchical_smc.md §7)


def test_regulation_meets_the_issue_bounds(bundled_run):
    _, _, tr, _ = bundled_run
    t = tr["t"]
    assert np.abs(tr["x1"][t >= 5]).max() < 0.01
    assert np.abs(tr["x3"][t >= 10]).max() < 0.05
    assert np.abs(tr["u"][t >= 0.1]).max() <= 50


def last_exit(t, z, band):
    outside = np.flatnonzero(np.abs(z) > band)
    return t[outside[-1]] if outside.size else 0.0


def test_reference_numbers_of_the_bundled_run(bundled_run):
    # The table of docs/results.md and docs/reproduction/001.md: a later change must not alter them silently.
    _, metrics, tr, _ = bundled_run
    t = tr["t"]
    assert last_exit(t, tr["S"], 0.05) == pytest.approx(0.83, abs=0.01)
    assert last_exit(t, tr["S"], 0.01) == pytest.approx(2.25, abs=0.01)
    assert metrics["outputs"]["x1"]["settling_time"] == pytest.approx(2.10, abs=0.01)
    assert metrics["outputs"]["x3"]["settling_time"] == pytest.approx(3.20, abs=0.01)
    assert last_exit(t, tr["x3"], 0.02) == pytest.approx(2.76, abs=0.01)
    assert (tr["x1"].min(), tr["x1"].max()) == pytest.approx((-0.524, 0.056), abs=1e-3)
    assert tr["x3"].max() == pytest.approx(0.406, abs=1e-3)
    assert t[np.argmax(tr["x3"])] == pytest.approx(0.44, abs=0.01)
    assert (tr["u"].min(), tr["u"].max()) == pytest.approx((-13.4, 46.1), abs=0.05)
    assert tr["u"][0] == pytest.approx(46.08, abs=0.01)
    assert last_exit(t, tr["u"], 1.0) == pytest.approx(0.67, abs=0.01)
    assert (tr["D_hat"].min(), tr["D_hat"].max()) == pytest.approx((-0.500, -0.409), abs=1e-3)
    assert (tr["s1"].min(), tr["s1"].max()) == pytest.approx((-2.094, 1.54), abs=0.005)
    assert (tr["s2"].min(), tr["s2"].max()) == pytest.approx((-0.23, 2.30), abs=0.005)
    assert abs(tr["x1"][-1]) < 1e-9  # docs/reproduction/001.md: |x1(30)| ~ 1e-10
    assert np.abs(tr["x3"][t >= 20]).max() <= 1.6e-4


@pytest.mark.slow  # 8 s: a 30 s video decoded (the bundled run above checks the video is written)
def test_video_has_duration_times_fps_frames_showing_cart_and_pole(bundled_run_with_video):
    import imageio_ffmpeg
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    out, _, _, _ = bundled_run_with_video
    video = mediapy.read_video(str(out / "video.mp4"))
    assert abs(len(video) - 30 * 30) <= 2
    assert video.shape[1:] == (360, 640, 3)
    for frame in (video[0], video[len(video) // 2], video[-1]):
        r, g, b = (frame[..., i].astype(int) for i in range(3))
        pole = (r > 170) & (g > 80) & (g < 190) & (b < 90)  # the orange pole
        cart = (b > 150) & (r < 90) & (g > 70) & (g < 160)  # the blue cart
        assert pole.sum() > 300 and cart.sum() > 300
        assert frame.std() > 10  # not blank


def test_printed_a1_diverges_exits_3_and_keeps_partial_outputs(tmp_path):
    done = cli("run", SCENARIOS / "cartpole_hfsmc_printed.yaml", "--out", tmp_path)
    assert done.returncode == 3
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "diverged" in lines[0] and "t = 0.7450 s" in lines[0]
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "diverged" and metrics["diverged_at"] == pytest.approx(0.745)
    log = Log.load(tmp_path / "log.npz")
    assert len(log) == 745 and abs(log["x1"][-1]) > 1.5  # everything up to the fall
    assert len(np.genfromtxt(tmp_path / "trajectory.csv", delimiter=",", names=True)) == 38  # 0, 20 ms ... 740 ms
    assert (tmp_path / "plot.png").stat().st_size > 0
    assert (tmp_path / "video.mp4").stat().st_size > 0


def short_variant(tmp_path, duration=2.0, **changes):
    data = yaml.safe_load((SCENARIOS / "cartpole_hfsmc.yaml").read_text())
    data["simulation"]["duration"] = duration
    data["outputs"]["video"]["enabled"] = False
    for key, value in changes.items():
        data[key] = value
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_scenario(path)


def test_same_scenario_and_seed_give_identical_numbers(tmp_path):
    first = runner.run(short_variant(tmp_path), tmp_path / "a")
    second = runner.run(short_variant(tmp_path), tmp_path / "b")
    names, a = first.result.log.columns()
    _, b = second.result.log.columns()
    assert np.array_equal(a, b)
    assert (tmp_path / "a" / "metrics.json").read_text() == (tmp_path / "b" / "metrics.json").read_text()
    assert (tmp_path / "a" / "trajectory.csv").read_bytes() == (tmp_path / "b" / "trajectory.csv").read_bytes()


def test_a_push_moves_the_cart_and_the_controller_recovers(tmp_path):
    push = [{"type": "body_force", "body": "cart", "force": [8, 0, 0], "window": [1.0, 1.1], "name": "shove"}]
    outputs = runner.run(short_variant(tmp_path, 8.0, disturbances=push), tmp_path / "push")
    log = outputs.result.log
    assert outputs.result.status == "ok"
    np.testing.assert_array_equal(log["shove_force"][(log.t >= 1.0) & (log.t < 1.1)], 8.0)
    assert not log["shove_force"][(log.t < 1.0) | (log.t >= 1.1)].any()
    assert abs(log["x1"][-1]) < 0.01  # regulated again after the push


def test_control_period_holds_the_control(tmp_path):
    data = short_variant(tmp_path).config.model_dump()
    assert data  # the variant is valid; now a 5 ms control period over 1 ms physics
    variant = short_variant(tmp_path, simulation={"duration": 2.0, "timestep": 0.001, "control_period": 0.005})
    outputs = runner.run(variant, tmp_path / "zoh")
    assert outputs.result.status == "ok"
    assert len(outputs.result.log) == 400 and outputs.result.physics_steps == 2000
    np.testing.assert_allclose(np.diff(outputs.result.log.t), 0.005)


def test_readme_numbers_are_those_of_the_bundled_run(bundled_run, root):
    _, metrics, tr, _ = bundled_run
    t = tr["t"]
    measured = {
        "x1 settling time, last \\|x1\\| > 0.01": (metrics["outputs"]["x1"]["settling_time"], "{:.3f} s"),
        "x3 settling time, last \\|x3\\| > 0.01": (metrics["outputs"]["x3"]["settling_time"], "{:.3f} s"),
        "top surface, last \\|S\\| > 0.05": (last_exit(t, tr["S"], 0.05), "{:.3f} s"),
        "peak force u(0)": (tr["u"][0], "{:.2f} N"),
        "pole angle x1 range, minimum": (tr["x1"].min(), "{:.3f} rad"),
        "pole angle x1 range, maximum": (tr["x1"].max(), "{:.3f} rad"),
        "cart excursion x3, maximum": (tr["x3"].max(), "{:.3f} m"),
        "\\|x1\\| at 30 s": (abs(tr["x1"][-1]), "{:.1e} rad"),
    }
    rows = readme_table(root, "x1 settling time", page="docs/results.md")
    assert set(rows) == set(measured)
    for label, (value, fmt) in measured.items():
        assert rows[label][0] == fmt.format(value), label


def test_readme_validation_figures_are_what_validate_prints(root):
    """The table of docs/validation.md is what ``fuzzy-sm validate`` prints: exactly, where MuJoCo and numpy are the versions of
    requirements/constraints.txt (its figures were printed from that lock, docs/dependencies.md); with
    any other versions in the declared ranges, within a factor of 10 and under each check's tolerance, because
    these errors are rounding (1e-17 to 1e-8) and a patch release of MuJoCo moves their last digits
    (4.0.1 printed 1.5e-14 where 4.2.0 prints 1.6e-14)."""
    from conftest import installed_as_locked, same_rounding_figure

    from fuzzy_sm.plants import load
    from fuzzy_sm.plants.validation import NAMES, cross_check

    exact = installed_as_locked("mujoco", "numpy")

    rows = readme_table(root, "qacc vs the paper's printed equations", page="docs/validation.md")
    models = ("cartpole", "double_pendulum_cart", "two_link_arm", "continuum3")
    measured = {}
    for column, name in enumerate(models):
        model, plant, _ = load(name)
        for check in cross_check(model, plant, samples=2000, seed=0):
            measured[(check.key, column)] = (f"{check.worst:.1e}", check.tolerance)
    for key, label in NAMES.items():  # a check a plant does not have is "-"
        printed = [measured.get((key, column), ("-", 0.0)) for column in range(4)]
        if exact:
            assert rows[label][:4] == [figure for figure, _ in printed], label
        else:
            for shown, (figure, tolerance) in zip(rows[label][:4], printed):
                assert same_rounding_figure(shown, figure, tolerance), (label, shown, figure)


def test_mujoco_instability_stops_the_run_with_its_time(tmp_path):
    kick = [{"type": "acceleration", "d": {"d2": "1e13*(t >= 0.2)"}}]
    variant = short_variant(tmp_path, 1.0, disturbances=kick)
    done = cli("run", variant.path, "--out", tmp_path / "out")
    assert done.returncode == 3
    (line,) = done.stderr.strip().splitlines()
    assert "MuJoCo became unstable at t = 0.2010 s" in line and "QACC" in line
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["status"] == "diverged" and metrics["diverged_at"] == pytest.approx(0.201)
    assert len(Log.load(tmp_path / "out" / "log.npz")) == 201


def test_non_finite_control_stops_the_run(tmp_path):
    from fuzzy_sm.scenario import build

    setup = build(short_variant(tmp_path, 1.0))
    controller = setup.controller
    compute = controller.compute

    def failing(t, x, reference):
        u = compute(t, x, reference)
        return u * np.nan if t >= 0.3 else u

    controller.compute = failing
    result = setup.loop.run()
    assert result.status == "diverged" and result.diverged_at == pytest.approx(0.3)
    assert "non-finite" in result.message and len(result.log) == 300
    assert np.isfinite(result.log.u).all()


@pytest.mark.slow  # two CLI runs (4 s)
def test_seed_override_is_recorded(tmp_path):
    variant = short_variant(tmp_path, 0.5)
    done = cli("run", variant.path, "--out", tmp_path / "out", "--seed", "42", "--no-video")
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["seed"] == 42
    assert "seed: 42" not in variant.path.read_text()  # the file itself is untouched


def test_model_based_baseline_regulates_too(tmp_path):
    outputs = runner.run(load_scenario(SCENARIOS / "cartpole_hsmc.yaml"), tmp_path, video=False)
    log = outputs.result.log
    assert outputs.result.status == "ok"
    assert np.abs(log["x1"][log.t >= 5]).max() < 0.01 and np.abs(log["x3"][log.t >= 10]).max() < 0.05
