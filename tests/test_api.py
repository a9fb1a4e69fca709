"""The Python API (issue 13): load, replace, simulate in memory, save; bit-identical to ``fuzzy-sm run``."""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import ROOT, cli

import fuzzy_sm
from fuzzy_sm.errors import MachineError, VideoError
from fuzzy_sm.log import GROUPS, NAME_FIELDS, Log
from fuzzy_sm.scenario import ScenarioError


@pytest.fixture(scope="module")
def short():
    """Paper 001's bundled run, 2 s of it (every test here runs it or a variant)."""
    return fuzzy_sm.load("cartpole_hfsmc").replace({"simulation.duration": 2})


@pytest.fixture(scope="module")
def short_run(short):
    return fuzzy_sm.simulate(short)


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def test_simulate_is_bit_identical_to_the_command_line(tmp_path, short, short_run):
    heavier = short.replace({"plant.pole_mass": 0.1})
    run = fuzzy_sm.simulate(heavier)
    file = tmp_path / "heavier.yaml"
    file.write_text(heavier.text)  # the changed scenario, as a user would save it
    done = cli("run", file, "--out", tmp_path / "cli", "--no-video")
    assert done.returncode == 0, done.stderr
    written = Log.load(tmp_path / "cli" / "log.npz")
    for group in GROUPS:
        assert _same_bits(getattr(run.log, group), getattr(written, group)), group
    for field in NAME_FIELDS:
        assert getattr(run.log, field) == getattr(written, field)
    assert run.metrics == json.loads((tmp_path / "cli" / "metrics.json").read_text())
    assert run.metrics != short_run.metrics  # the heavier pole did change the run


def test_save_writes_what_the_command_line_writes(tmp_path, short_run):
    (tmp_path / "short.yaml").write_text(short_run.scenario.text)
    assert cli("run", tmp_path / "short.yaml", "--out", tmp_path / "cli", "--no-video").returncode == 0
    files = short_run.save(tmp_path / "api")
    assert set(files) == {"scenario", "metrics", "trajectory", "plot", "phase", "log"}
    for name in ("scenario.yaml", "metrics.json", "trajectory.csv"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    ours, theirs = (json.loads((tmp_path / d / "run.json").read_text()) for d in ("api", "cli"))
    assert ours == theirs
    assert isinstance(short_run.log, Log)  # saving leaves the run's log in memory
    other = fuzzy_sm.simulate(short_run.scenario.replace({"name": "other", "simulation.duration": 0.1}))
    with pytest.raises(fuzzy_sm.errors.InputError, match="holds a run of scenario 'cartpole_hfsmc'"):
        other.save(tmp_path / "api")  # the folder checks of `fuzzy-sm run`


def test_a_run_exposes_its_arrays_names_and_status(short_run):
    run, n = short_run, 2000
    assert run.t.shape == (n,) and run.x.shape == (n, 4) and run.u.shape == (n, 1)
    assert run.reference.shape == (n, 2) and run.qpos.shape == (n, 2)
    assert run.state_names == ("x1", "x2", "x3", "x4") and "S" in run.names and "S" in run
    assert _same_bits(run["x3"], run.x[:, 2]) and run["S"].shape == (n,)
    assert run.status == "ok" and run.message is None and run.metrics["status"] == "ok"
    with pytest.raises(KeyError, match="'nope': no such signal in this run; expected one of: t, x1"):
        run["nope"]


def test_replace_changes_dotted_paths_and_top_level_keys_and_nothing_else(short):
    changed = short.replace({"plant.pole_mass": np.float64(0.1), "initial_state[0]": "-pi/8"}, seed=3)
    assert changed.config.plant.parameters == {"pole_mass": 0.1} and changed.config.seed == 3
    assert changed.config.initial_state[0] == pytest.approx(-np.pi / 8)
    assert yaml.safe_load(changed.text)["plant"]["pole_mass"] == 0.1 and changed.path == short.path
    assert short.config.seed == 0 and short.config.plant.parameters == {}
    reseeded = fuzzy_sm.simulate(short, seed=3)  # as `fuzzy-sm run --seed 3`: the text stays the file's
    assert reseeded.metrics["seed"] == 3 and reseeded.scenario.text == short.text


@pytest.mark.parametrize("changes, message", [
    ({"plant.pole_mass": -1}, "plant.pole_mass: expected a positive number, got -1.0"),
    ({"simulation.duration": "soon"}, "simulation.duration: expected a number or a constant expression"),
    ({"initial_state[9]": 0}, "initial_state[9]: no item 9 there"),
    ({"plant.typo": 1}, "plant.typo: unknown plant parameter; expected one of: cart_mass, pole_mass"),
])
def test_a_bad_change_is_the_one_line_error_of_the_file(short, changes, message):
    with pytest.raises(ScenarioError) as caught:
        short.replace(changes)
    text = str(caught.value)
    assert text.startswith(f"{short.path}: ") and message in text and "\n" not in text


def test_relative_paths_resolve_from_the_original_file(tmp_path, root):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "heavy.xml").write_text((root / "models" / "cartpole.xml").read_text())
    text = (root / "scenarios" / "cartpole_lqr.yaml").read_text()
    data = yaml.safe_load(text)
    data["plant"]["model"] = "models/heavy.xml"
    (tmp_path / "mine.yaml").write_text(yaml.safe_dump(data))
    changed = fuzzy_sm.load(tmp_path / "mine.yaml").replace({"simulation.duration": 0.5})
    run = fuzzy_sm.simulate(changed)
    assert run.setup.model_path == tmp_path / "models" / "heavy.xml" and run.status == "ok"


def test_load_takes_names_and_paths_and_says_what_is_bundled(root):
    assert fuzzy_sm.load(root / "scenarios" / "cartpole_lqr.yaml").name == "cartpole_lqr"
    assert "cartpole_hfsmc" in fuzzy_sm.bundled_scenarios()
    with pytest.raises(ScenarioError, match="^cartpole_hfmsc: no bundled scenario of that name, and no such file; "
                                            "expected one of: arm"):
        fuzzy_sm.load("cartpole_hfmsc")
    with pytest.raises(ScenarioError, match="file not found"):
        fuzzy_sm.load("no/such.yaml")


def test_plot_video_and_save_video(tmp_path, short_run):
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    figure = short_run.plot()
    assert isinstance(figure, Figure) and len(figure.axes) >= 4
    plt.close(figure)
    frames = short_run.video(fps=5, width=64, height=48)
    # t = 0, 0.2, ..., 1.8: the last sample is at 1.999 s
    assert frames.dtype == np.uint8 and frames.shape == (10, 48, 64, 3) and frames.any()
    path = short_run.save_video(tmp_path / "v.mp4", fps=5, width=64, height=48)
    assert path.stat().st_size > 0


def test_a_video_that_cannot_be_made_raises(tmp_path, monkeypatch, short_run):
    from fuzzy_sm import render

    def broken(*args, **kwargs):
        raise RuntimeError("EGL is not available")

    monkeypatch.setattr(render, "render_frames", broken)
    monkeypatch.setattr(render, "render_video", broken)
    monkeypatch.setenv("FUZZY_SM_GL_CHOSEN_BY_USER", "1")  # the user's backend: no fallback
    with pytest.raises(VideoError, match="EGL is not available") as caught:
        short_run.video()
    assert isinstance(caught.value, MachineError)
    with pytest.raises(VideoError, match="video.mp4: rendering with MUJOCO_GL=.* failed"):
        short_run.save(tmp_path / "out", video=True)
    assert (tmp_path / "out" / "run.json").is_file() and not (tmp_path / "out" / "video.mp4").exists()


@pytest.mark.slow  # a comparison and a sweep (7 s)
def test_compare_and_sweep_take_scenarios_changed_in_python(tmp_path, short):
    light = short.replace({"name": "light", "simulation.duration": 1})
    heavy = light.replace({"name": "heavy", "plant.pole_mass": 0.2})
    comparison = fuzzy_sm.compare([light, heavy], tmp_path / "compare")
    documents = [r.metrics for r in comparison.results]
    assert documents == [fuzzy_sm.simulate(s).metrics for s in (light, heavy)]
    assert comparison.files["table"].is_file() and documents[0] != documents[1]
    result = fuzzy_sm.sweep(light, {"plant.pole_mass": "values(0.05,0.1)"}, out=tmp_path / "sweep")
    assert [float(r["plant.pole_mass"]) for r in result.rows] == [0.05, 0.1]
    assert all(r["status"] == "ok" for r in result.rows) and result.files["summary"].is_file()
    assert callable(fuzzy_sm.sweep) and fuzzy_sm.sweep.parse_vary  # still the module of `fuzzy-sm sweep`


def _import_fuzzy_sm(env_changes: dict) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM",
                                                              "FUZZY_SM_GL_CHOSEN_BY_USER")}
    env.update(env_changes, PYTHONPATH=str(ROOT))
    code = ("import json, os, fuzzy_sm, mujoco\n"
            "print(json.dumps({k: os.environ.get(k) for k in ('MUJOCO_GL', 'FUZZY_SM_GL_CHOSEN_BY_USER')}))")
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.mark.slow  # subprocesses (5 s)
def test_importing_the_package_chooses_the_gl_backend_unless_the_user_did():
    assert _import_fuzzy_sm({}) == {"MUJOCO_GL": "egl", "FUZZY_SM_GL_CHOSEN_BY_USER": "0"}
    assert _import_fuzzy_sm({"MUJOCO_GL": "osmesa"}) == {"MUJOCO_GL": "osmesa", "FUZZY_SM_GL_CHOSEN_BY_USER": "1"}
    # A child of a process that imported fuzzy_sm inherits our choice, still ours (it may fall back).
    inherited = {"MUJOCO_GL": "egl", "FUZZY_SM_GL_CHOSEN_BY_USER": "0"}
    assert _import_fuzzy_sm(inherited) == inherited


@pytest.mark.slow  # subprocesses (5 s)
def test_the_example_script_shows_the_changed_parameter(tmp_path):
    script = ROOT / "docs" / "examples" / "change_a_parameter.py"
    done = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, timeout=300,
                          cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert done.returncode == 0, done.stderr
    effort = dict(re.findall(r"^(pole [\d.]+ kg): ok, control effort ISV = ([\d.e+-]+)", done.stdout, re.M))
    assert set(effort) == {"pole 0.05 kg", "pole 0.2 kg"} and effort["pole 0.05 kg"] != effort["pole 0.2 kg"]
    assert (tmp_path / "pole_mass.png").stat().st_size > 0 and (tmp_path / "pole_0.2kg.mp4").stat().st_size > 0


def test_the_readme_python_block_runs(tmp_path, monkeypatch, capsys):
    """The first Python block of docs/python_api.md (the README's "Python API" section until issue 29)."""
    page = (ROOT / "docs" / "python_api.md").read_text()
    section = page[page.index("# Python API"):]
    block = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(block, "docs/python_api.md", "exec"), {})
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and all(line.startswith("ok (3000, 4) ") for line in lines)
    assert (tmp_path / "heavier.png").is_file() and (tmp_path / "runs" / "heavier" / "run.json").is_file()
