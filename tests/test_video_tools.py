"""Video on any machine: no OpenGL at all is a note, not a failure; mediapy reads our MP4s; doctor's report."""

import ctypes.util
import json
import os
import subprocess
import sys

import pytest
import yaml
from conftest import ROOT, SCENARIOS

from fuzzy_sm.cli.checks import INSTALL_HINTS

#: EGL through glvnd finds no vendor library at all: EGL fails here whatever the machine has.
NO_EGL = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"}
GL_VARIABLES = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "FUZZY_SM_GL_CHOSEN_BY_USER")


def child_env(**changes) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in GL_VARIABLES}
    env.update(changes, PYTHONPATH=str(ROOT))
    return env


def child(args, env, cwd):
    return subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd,
                          timeout=300)


def tiny(tmp_path, name, duration=0.5):
    """The LQR cart-pole, short, with a small video."""
    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["simulation"]["duration"], data["name"] = duration, name
    data["outputs"]["video"].update(width=64, height=48, fps=10)
    data.pop("expect", None)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def no_gl(tmp_path_factory) -> dict:
    """An environment where no backend renders: the user's MUJOCO_GL=egl, with EGL broken (no fallback)."""
    return child_env(MUJOCO_GL="egl", **NO_EGL)


def assert_everything_but_the_video(folder):
    assert not (folder / "video.mp4").exists()
    for name in ("scenario.yaml", "metrics.json", "trajectory.csv", "plot.png", "log.npz", "run.json"):
        assert (folder / name).is_file(), name
    assert json.loads((folder / "run.json").read_text())["video"] is False


@pytest.mark.slow  # subprocess runs (3-4 s)
def test_a_run_without_opengl_writes_everything_but_the_video_and_says_so_once(tmp_path, no_gl):
    done = child(["-m", "fuzzy_sm", "run", tiny(tmp_path, "a"), "--out", tmp_path / "a"], no_gl, tmp_path)
    assert done.returncode == 0, done.stderr
    (line,) = done.stderr.splitlines()
    assert line.startswith("fuzzy-sm: no video: rendering with MUJOCO_GL=egl failed: ") and "Traceback" not in line
    assert "every other output is written" in line
    assert_everything_but_the_video(tmp_path / "a")


@pytest.mark.slow  # 6 s: a whole comparison in a subprocess (the single run without OpenGL stays)
def test_a_comparison_without_opengl_says_so_once_for_all_its_videos(tmp_path, no_gl):
    # Without OSMesa here, the default backend: EGL fails, the OSMesa fallback is tried (in a child) and fails too.
    fallback = ctypes.util.find_library("OSMesa") is None
    env = child_env(**NO_EGL) if fallback else no_gl
    done = child(["-m", "fuzzy_sm", "compare", tiny(tmp_path, "a"), tiny(tmp_path, "b"), "--out", tmp_path / "out"],
                 env, tmp_path)
    assert done.returncode == 0, done.stderr
    (line,) = done.stderr.splitlines()
    assert line.startswith("fuzzy-sm: no video: ") and "Traceback" not in line
    if fallback:
        assert line.startswith("fuzzy-sm: no video: rendering failed with MUJOCO_GL=egl (") and ") and osmesa (" in line
    for name in ("a", "b"):
        assert_everything_but_the_video(tmp_path / "out" / name)
    assert (tmp_path / "out" / "comparison.md").is_file() and not (tmp_path / "out" / "comparison.mp4").exists()


@pytest.mark.slow  # a simulation, a save and a comparison in a subprocess (6 s)
def test_the_api_without_opengl_simulates_saves_and_compares(tmp_path, no_gl):
    code = f"""
import json, fuzzy_sm
from pathlib import Path
from fuzzy_sm.errors import NoRendererError
tmp = Path({str(tmp_path)!r})
a, b = fuzzy_sm.load(tmp / "a.yaml"), fuzzy_sm.load(tmp / "b.yaml")
run = fuzzy_sm.simulate(a)
files = sorted(run.save(tmp / "saved"))
try:
    run.save(tmp / "with_video", video=True)
    raised = None
except NoRendererError as err:
    raised = str(err)
comparison = fuzzy_sm.compare([a, b], tmp / "compared", video=True)
print(json.dumps({{"status": run.metrics["status"], "files": files, "raised": raised,
                  "no_renderer": comparison.no_renderer, "compared": sorted(comparison.files)}}))
"""
    tiny(tmp_path, "a"), tiny(tmp_path, "b")
    done = child(["-c", code], no_gl, tmp_path)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.splitlines()[-1])
    assert result["status"] == "ok" and "video" not in result["files"] and "metrics" in result["files"]
    assert result["raised"].startswith(f"{tmp_path / 'with_video' / 'video.mp4'}: rendering with MUJOCO_GL=egl failed")
    assert result["no_renderer"].startswith("rendering with MUJOCO_GL=egl failed") and "video" not in result["compared"]
    assert_everything_but_the_video(tmp_path / "with_video")


@pytest.fixture(scope="module")
def our_video(tmp_path_factory):
    """An MP4 written by our renderer (10 frames of the cart-pole)."""
    import numpy as np

    from fuzzy_sm import render
    from fuzzy_sm.errors import NoRendererError
    from fuzzy_sm.plants import load

    path = tmp_path_factory.mktemp("video") / "ours.mp4"
    model, _, _ = load("cartpole")
    t = np.arange(0, 1, 0.01)
    qpos = np.stack([0.2 * t, 0.3 * np.sin(t)], axis=-1)
    try:
        frames, _ = render.render_video_anywhere(model, t, qpos, path, fps=10, width=64, height=48, camera="side")
    except NoRendererError as err:
        pytest.skip(f"no OpenGL backend renders here: {err}")
    assert frames == 10
    return path


@pytest.mark.slow  # subprocess runs (3-4 s)
def test_mediapy_reads_our_video_once_fuzzy_sm_is_imported_and_is_not_imported_by_it(our_video):
    read = f"video = mediapy.read_video({str(our_video)!r}); shape = [list(video.shape), video.metadata.fps]\n"
    after = ("import sys, json, fuzzy_sm\n"
             "lazy = 'mediapy' not in sys.modules\n"  # importing mediapy costs more than the rest of fuzzy_sm
             "import mediapy, imageio_ffmpeg\n"
             "ours = mediapy._config.ffmpeg_name_or_path == imageio_ffmpeg.get_ffmpeg_exe()\n" + read +
             "mediapy.set_ffmpeg('/opt/my/ffmpeg')\n"  # a user's choice is kept
             "fuzzy_sm._ffmpeg.point_mediapy_at_ffmpeg()\n"
             "print(json.dumps([lazy, ours, shape, str(mediapy._config.ffmpeg_name_or_path)]))")
    before = "import json, mediapy, fuzzy_sm\n" + read + "print(json.dumps(shape))"
    results = []
    for code in (after, before):
        done = child(["-c", code], child_env(), our_video.parent)
        assert done.returncode == 0, done.stderr
        results.append(json.loads(done.stdout))
    assert results == [[True, True, [[10, 48, 64, 3], 10.0], "/opt/my/ffmpeg"], [[10, 48, 64, 3], 10.0]]


def test_doctor_prints_whole_reasons_and_an_install_hint_for_each_failing_backend(monkeypatch, capsys):
    from fuzzy_sm.cli import checks

    reasons = {"egl": (True, "renders"),
               "osmesa": (False, "OpenGL.error.NullFunctionError: a reason much longer than a line of the terminal, "
                                 "with [brackets] that are not markup, ending in its last words")}
    monkeypatch.setattr(checks, "_probe_backend", lambda backend: reasons[backend])
    assert checks.command_doctor(None) == 0
    lines = capsys.readouterr().out.splitlines()
    index = lines.index(f"  osmesa     no: {reasons['osmesa'][1]}")  # whole, never cut
    assert lines[index + 1] == f"             to install it (Debian, Ubuntu): {INSTALL_HINTS['osmesa']}"
    assert "  egl        ok: renders" in lines and INSTALL_HINTS["egl"] not in "".join(lines)
    ffmpeg = next(line for line in lines if line.startswith("ffmpeg "))
    assert "ffmpeg version" in ffmpeg  # the binary mediapy is given, and its version
    assert "  mediapy    ok: writes and reads back an MP4 (4 frames of 48x32)" in lines
    reasons["egl"] = (False, "no EGL vendor")
    assert checks.command_doctor(None) == 1
    lines = capsys.readouterr().out.splitlines()
    assert f"             to install it (Debian, Ubuntu): {INSTALL_HINTS['egl']}" in lines
    assert any("every command still runs and writes every output but the video" in line for line in lines)


def test_the_tiled_comparison_video_falls_back_in_a_child_process_too(tmp_path, monkeypatch):
    # OSMesa may be missing here, so the child is sent to the backend this machine has (the tests' EGL):
    # what is checked is the mechanism, the tiles pickled for the child and the video it writes.
    import numpy as np

    from fuzzy_sm import render
    from fuzzy_sm.errors import NoRendererError
    from fuzzy_sm.plants import load

    def no_context(*args, **kwargs):
        raise NoRendererError("rendering with MUJOCO_GL=osmesa failed: no context here")

    monkeypatch.setattr(render, "render_tiled", no_context)  # in this process only
    monkeypatch.setattr(render, "FALLBACK_BACKEND", os.environ["MUJOCO_GL"])
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setenv("FUZZY_SM_GL_CHOSEN_BY_USER", "0")
    model, _, _ = load("cartpole")
    t = np.arange(0, 1, 0.01)
    tiles = [{"label": name, "model": model, "t": t, "qpos": np.stack([s * t, 0.3 * np.sin(t)], axis=-1),
              "camera": "side", "diverged_at": None} for name, s in (("a", 0.2), ("b", -0.2))]
    frames, backend = render.render_tiled_anywhere(tiles, tmp_path / "tiled.mp4", fps=5)
    assert (frames, backend) == (5, render.FALLBACK_BACKEND) and (tmp_path / "tiled.mp4").stat().st_size > 0
