"""The front door: README commands, CI entry point, CLI helpers."""

import os
import re

import pytest
from conftest import cli


def test_ci_runs_the_readme_test_command(root):
    script = (root / ".ci" / "run").read_text()
    command = re.search(r"command='(.+)'", script).group(1)
    readme = (root / "README.md").read_text()
    assert f"```bash\n{command}\n```" in readme
    assert 'eval "$command"' in script
    assert os.access(root / ".ci" / "run", os.X_OK)


def test_readme_run_command_runs_the_bundled_scenario(root):
    readme = (root / "README.md").read_text()
    assert "```bash\npython3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/fuzzy-sm run scenarios/cartpole_hfsmc.yaml\n```" in readme
    assert (root / "scenarios" / "cartpole_hfsmc.yaml").is_file()


def test_validate_prints_the_worst_errors():
    done = cli("validate", "cartpole", "--samples", "200")
    assert done.returncode == 0, done.stderr
    assert "mj_fullM" in done.stdout and "FAIL" not in done.stdout


def test_validate_reports_an_edited_model_that_breaks_the_structure(tmp_path, root):
    xml = (root / "models" / "cartpole.xml").read_text().replace('type="slide" axis="1 0 0"', 'type="hinge" axis="0 0 1"')
    path = tmp_path / "no_slider.xml"
    path.write_text(xml)
    done = cli("validate", path)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "no slide joint (2 hinge joints)" in done.stderr and "not the 'cartpole' plant" in done.stderr


def test_validate_takes_an_edit_the_named_plant_refuses_as_a_family_member(tmp_path, root):
    # A flipped hinge is no longer the papers' cart-pole file, but it is a cart-pole: docs/models/families.md.
    xml = (root / "models" / "cartpole.xml").read_text().replace('axis="0 -1 0"', 'axis="0 1 0"')
    path = tmp_path / "flipped.xml"
    path.write_text(xml)
    done = cli("validate", path, "--samples", "200")
    assert done.returncode == 0 and "CartPendulum" in done.stdout and "FAIL" not in done.stdout


def test_validate_checks_edited_numbers(tmp_path, root):
    xml = (root / "models" / "cartpole.xml").read_text().replace('mass="1"', 'mass="2.5"')
    path = tmp_path / "heavy_cart.xml"
    path.write_text(xml)
    done = cli("validate", path, "--samples", "200")
    assert done.returncode == 0 and "FAIL" not in done.stdout


def test_doctor_reports_versions_and_backends():
    done = cli("doctor")
    assert "mujoco" in done.stdout and "egl" in done.stdout and "ffmpeg" in done.stdout


def test_renderer_falls_back_to_osmesa_in_a_child_process(tmp_path, monkeypatch):
    import numpy as np

    from conftest import require_backend

    from fuzzy_sm import render
    from fuzzy_sm.plants import load

    require_backend("osmesa")
    model, plant, _ = load("cartpole")

    def broken(*args, **kwargs):
        raise RuntimeError("EGL is not available")

    monkeypatch.setattr(render, "render_video", broken)
    monkeypatch.delenv("FUZZY_SM_GL_CHOSEN_BY_USER", raising=False)
    t = np.arange(0, 1, 0.01)
    qpos = np.stack([0.2 * t, 0.3 * np.sin(t)], axis=-1)
    frames, backend = render.render_video_anywhere(model, t, qpos, tmp_path / "v.mp4", fps=10, width=64,
                                                   height=48, camera="side")
    assert backend == "osmesa" and frames == 10 and (tmp_path / "v.mp4").stat().st_size > 0


@pytest.mark.slow  # two runs and a tiled video in a subprocess (7 s)
def test_compare_puts_a_converging_and_a_diverging_run_side_by_side(tmp_path, root):
    done = cli("compare", root / "scenarios" / "cartpole_hfsmc.yaml", root / "scenarios" / "cartpole_hfsmc_printed.yaml",
               "--out", tmp_path, "--no-video")
    assert done.returncode == 0, done.stderr
    assert "cartpole_hfsmc_printed: diverged at 0.745 s" in done.stdout
    table = (tmp_path / "comparison.md").read_text()
    assert "| status | ok | diverged |" in table
    assert (tmp_path / "comparison.png").stat().st_size > 0
    assert (tmp_path / "cartpole_hfsmc" / "metrics.json").is_file()
    assert (tmp_path / "cartpole_hfsmc_printed" / "metrics.json").is_file()


def test_compare_rejects_bad_input_before_running_anything(tmp_path, root):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\n")
    done = cli("compare", root / "scenarios" / "cartpole_hfsmc.yaml", bad, "--out", tmp_path / "out")
    assert done.returncode == 2 and done.stderr.startswith(f"{bad}: ")
    assert not (tmp_path / "out").exists()


def test_version_names_the_package_and_mujoco():
    import mujoco

    from fuzzy_sm import __version__

    done = cli("--version")
    assert done.returncode == 0 and done.stdout.startswith(f"fuzzy-sm {__version__} (MuJoCo {mujoco.__version__}")


def test_list_reads_the_registries_and_the_bundled_files(root):
    done = cli("list")
    assert done.returncode == 0, done.stderr
    for name in ("cartpole_hfsmc", "two_link_arm", "afhtsmc", "joint_torque", "sine", "white_noise", "iae", "004"):
        assert name in done.stdout, name
    plugin = cli("list", "controllers", "--plugin", root / "docs" / "examples" / "my_controller.py")
    assert "boundary_layer_smc" in plugin.stdout and "white_noise" not in plugin.stdout
