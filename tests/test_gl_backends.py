"""Both offscreen OpenGL backends, for real: EGL and OSMesa each draw a run's frames and write a video.

Each backend is chosen by ``MUJOCO_GL`` before MuJoCo is imported, so every case runs in a child
process. A backend that does not render here skips with the reason and the package to install, except
where ``FUZZY_SM_REQUIRE_GL`` names it (``.ci/run`` installs both and names both): there it fails.
"""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, require_backend

BACKENDS = ("egl", "osmesa")
#: Two backends draw the same picture when at most this fraction of pixels differ by more than
#: PIXEL_LEVELS in any channel. Both are Mesa's llvmpipe here and measured identical (0 pixels differ,
#: 10 frames of 320x240); the tolerance leaves room for another Mesa build's rounding of edges.
DIFFERENT_PIXELS, PIXEL_LEVELS = 0.005, 8

FRAMES = """
import os, sys
import numpy as np
from fuzzy_sm.plants import load
from fuzzy_sm.render import render_frames
import mujoco
assert os.environ["MUJOCO_GL"] == sys.argv[1]
model, _, _ = load("cartpole")
t = np.arange(0.0, 1.0, 0.01)
qpos = np.stack([0.2 * t, 0.3 * np.sin(3 * t)], axis=-1)
np.save(sys.argv[2], render_frames(model, t, qpos, fps=10, width=320, height=240, camera="side", workers=1))
"""


def _child(args, backend, cwd):
    env = {"MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend, "PYTHONPATH": str(ROOT), "FUZZY_SM_QUIET": "1"}
    import os

    env = {**{k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}, **env}
    return subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd,
                          timeout=300)


@pytest.fixture(scope="module")
def frames(tmp_path_factory) -> dict:
    """The same ten frames of a cart-pole drawn by each backend that renders here (``uint8 (10, 240, 320, 3)``)."""
    folder = tmp_path_factory.mktemp("frames")
    drawn = {}
    for backend in BACKENDS:
        done = _child(["-c", FRAMES, backend, folder / f"{backend}.npy"], backend, folder)
        if done.returncode == 0:
            drawn[backend] = np.load(folder / f"{backend}.npy")
        else:
            drawn[backend] = done.stderr.strip().splitlines()[-1:] or [f"exit {done.returncode}"]
    return drawn


@pytest.mark.parametrize("backend", BACKENDS)
def test_each_backend_draws_a_run(frames, backend):
    require_backend(backend)
    drawn = frames[backend]
    assert isinstance(drawn, np.ndarray), f"MUJOCO_GL={backend} rendered nothing: {drawn}"
    assert drawn.shape == (10, 240, 320, 3) and drawn.dtype == np.uint8
    # a picture, not a blank: the cart and pole move between frames, and the frame is not one colour
    assert drawn[0].std() > 5 and np.abs(drawn[0].astype(int) - drawn[-1]).max() > 0


def test_both_backends_draw_the_same_picture(frames):
    for backend in BACKENDS:
        require_backend(backend)
    egl, osmesa = (frames[b].astype(np.int16) for b in BACKENDS)
    differing = (np.abs(egl - osmesa).max(axis=-1) > PIXEL_LEVELS).mean()
    assert differing <= DIFFERENT_PIXELS, f"{differing:.2%} of the pixels differ by more than {PIXEL_LEVELS} levels"


@pytest.mark.slow  # a CLI run with its video in a child process per backend (8-10 s each)
@pytest.mark.parametrize("backend", BACKENDS)
def test_a_run_writes_a_video_that_reads_back_with_each_backend(tmp_path, backend):
    import mediapy
    import yaml

    require_backend(backend)
    data = yaml.safe_load((ROOT / "scenarios" / "cartpole_lqr.yaml").read_text())
    data["simulation"]["duration"], data["name"] = 0.5, f"video_{backend}"
    data["outputs"]["video"].update(width=64, height=48, fps=10)
    data.pop("expect", None)
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    done = _child(["-m", "fuzzy_sm", "run", path, "--out", tmp_path / "out"], backend, tmp_path)
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "out" / "run.json").read_text())["video"] is True
    import fuzzy_sm  # noqa: F401  (gives mediapy the bundled ffmpeg)

    video = mediapy.read_video(tmp_path / "out" / "video.mp4")
    assert video.shape == (5, 48, 64, 3)
