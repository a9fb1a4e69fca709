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


HEAVY = ("mujoco", "numba", "scipy", "matplotlib", "pydantic.main", "pydantic._internal._model_construction")


def imported_in_a_fresh_process(code: str) -> list[str]:
    """The heavy modules (:data:`HEAVY`) in ``sys.modules`` after ``code`` ran in a fresh interpreter."""
    import subprocess
    import sys

    probe = f"{code}\nimport sys\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_import_fuzzy_sm_imports_no_engine():
    """``import fuzzy_sm`` is lazy (docs/performance.md, "Import time"): MuJoCo, numba, scipy, matplotlib and
    pydantic's models load when a name that needs them is first used, not before."""
    assert imported_in_a_fresh_process("import fuzzy_sm; fuzzy_sm.__version__; dir(fuzzy_sm)") == []
    # --help and --version say what they say without the engine (fuzzy_sm/cli/__init__.py); one process for all.
    calls = "".join(f"    try:\n        main({argv!r})\n    except SystemExit:\n        pass\n"
                    for argv in (["--version"], ["--help"], ["run", "--help"], ["list", "--help"]))
    assert imported_in_a_fresh_process("import contextlib, io\nfrom fuzzy_sm.cli import main\n"
                                       f"with contextlib.redirect_stdout(io.StringIO()):\n{calls}") == []


def test_the_callable_modules_are_modules_and_functions(monkeypatch):
    import fuzzy_sm
    import fuzzy_sm.api
    import fuzzy_sm.sweep as sweeps
    from fuzzy_sm import compare
    from fuzzy_sm.api import compare as api_compare

    assert callable(sweeps) and sweeps.parse_vary and sweeps is fuzzy_sm.sweep
    assert callable(compare) and compare is fuzzy_sm.compare and compare.__name__ == "fuzzy_sm.compare"
    assert {"compare", "sweep", "tune", "ladder", "simulate", "register_metric"} <= set(dir(fuzzy_sm))
    assert set(fuzzy_sm.__all__) <= set(dir(fuzzy_sm))
    for name in fuzzy_sm.__all__:
        assert getattr(fuzzy_sm, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        fuzzy_sm.nope  # noqa: B018
    assert api_compare.__module__ == "fuzzy_sm.api"
    for name in ("compare", "sweep", "tune", "ladder"):  # each call is the API function's, arguments and all
        monkeypatch.setattr(fuzzy_sm.api, name, lambda *a, name=name, **k: (name, a, k))
        assert getattr(fuzzy_sm, name)(1, out=2) == (name, (1,), {"out": 2})


def test_a_registration_from_the_front_door_sees_the_built_ins_first():
    """``fuzzy_sm.register_*`` loads the built-in entries before it registers (fuzzy_sm/scenario/builtins.py), so a
    plugin that takes a built-in name is refused when it registers, in a process that imported nothing else."""
    code = ("import fuzzy_sm\nfrom fuzzy_sm.registry import CONTROLLERS, DISTURBANCES, METRICS, PLANTS, SIGNALS\n"
            "register = fuzzy_sm.register_controller\n"
            "assert all(n in r for n, r in [('hfsmc', CONTROLLERS), ('joint_torque', DISTURBANCES), ('iae', METRICS),"
            " ('cartpole', PLANTS), ('white_noise', SIGNALS)])")
    # ... and the probe of test_import_fuzzy_sm_imports_no_engine sees the engine where a name brings it.
    assert "mujoco" in imported_in_a_fresh_process(code)


def test_list_reads_the_registries_and_the_bundled_files(root):
    done = cli("list")
    assert done.returncode == 0, done.stderr
    for name in ("cartpole_hfsmc", "two_link_arm", "afhtsmc", "joint_torque", "sine", "white_noise", "iae", "004"):
        assert name in done.stdout, name
    # Descriptions are plain text, cut at a word with "…", and variants of one scenario still read apart.
    assert "``" not in done.stdout and ":class:" not in done.stdout and "…" in done.stdout
    assert 'd1: "1.5*x2**2"' in done.stdout  # an expression's stars are not markup
    shown = {line.split(maxsplit=1)[0]: line.split(maxsplit=1)[1].strip() for line in done.stdout.splitlines()
             if len(line.split(maxsplit=1)) == 2}
    assert shown["arm_vsc"] != shown["arm_vsc_noiseless"] and shown["continuum_vsc"] != shown["continuum_vsc_noiseless"]
    assert all(len(line.rstrip()) <= 110 for line in done.stdout.splitlines())
    plugin = cli("list", "controllers", "--plugin", root / "docs" / "examples" / "my_controller.py")
    assert "boundary_layer_smc" in plugin.stdout and "white_noise" not in plugin.stdout


def test_listed_descriptions_lose_their_markup_and_are_cut_at_a_word():
    from fuzzy_sm.cli.listing import plain, shorten

    assert plain("Spread over ``duration``; see :class:`~fuzzy_sm.sim.Window` and [a link](https://example.org), **not** *this*") \
        == "Spread over duration; see Window and a link, not this"
    assert plain('``d1: "1.5*x2**2"`` of `t`') == 'd1: "1.5*x2**2" of t'
    text = "Classical VSC of paper 004 stepping the arm from rest to the goal under a band-limited load"
    assert shorten(text, 200) == text
    cut = shorten(text, 40)
    assert len(cut) <= 40 and cut.endswith("…") and text.startswith(cut[:-1]) and text[len(cut) - 1] == " "
    other = "Classical VSC of paper 004 stepping the arm from rest to the goal: no noise"
    a, b = shorten(text, 50, [text, other]), shorten(other, 50, [text, other])
    assert len(a) <= 50 and len(b) <= 50 and a != b and "under a band" in a and "no noise" in b
