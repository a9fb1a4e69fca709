"""Headless MP4 video of a run: offscreen MuJoCo rendering streamed to ffmpeg.

Frames are taken at the video's frame rate from the control-rate log (the sample
at or before each frame time), not at every physics step, and written one by one
to the encoder, so memory does not grow with the length of the run.

OpenGL backend: MuJoCo picks it from ``MUJOCO_GL`` when ``mujoco`` is first
imported. The CLI sets ``MUJOCO_GL=egl`` (Mesa renders it on the CPU) unless the
user set it; if EGL cannot render here, the video is rendered again in a child
process with ``MUJOCO_GL=osmesa``. A user's own ``MUJOCO_GL`` is always honoured.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import mujoco
import numpy as np

FALLBACK_BACKEND = "osmesa"


def ffmpeg_executable() -> str | None:
    """The ffmpeg binary shipped by imageio-ffmpeg (pinned in pyproject: engine notes' version trap)."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        import shutil

        return shutil.which("ffmpeg")


def _mediapy():
    import mediapy

    executable = ffmpeg_executable()
    if executable is None:
        raise RuntimeError("no ffmpeg found (install imageio-ffmpeg, or put ffmpeg on PATH)")
    mediapy.set_ffmpeg(executable)
    return mediapy


def frame_indices(t: np.ndarray, fps: float) -> np.ndarray:
    """Index of the log sample at or before each frame time ``k / fps``, up to the last sample."""
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    n_frames = int(math.floor(t[-1] * fps + 1e-9)) + 1
    times = np.arange(n_frames) / fps
    return np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, len(t) - 1)


def render_video(model: mujoco.MjModel, t: np.ndarray, qpos: np.ndarray, path: Path, *, fps: int,
                 width: int, height: int, camera: str | None) -> int:
    """Render ``qpos`` samples at ``fps`` into an MP4 at ``path``; returns the number of frames."""
    mediapy = _mediapy()
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    data = mujoco.MjData(model)
    indices = frame_indices(t, fps)
    renderer = mujoco.Renderer(model, height=height, width=width)
    try:
        with mediapy.VideoWriter(str(path), shape=(height, width), fps=fps) as writer:
            for index in indices:
                data.qpos[:] = qpos[index]
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=camera if camera is not None else -1)
                writer.add_image(renderer.render())
    finally:
        renderer.close()
    return len(indices)


def render_video_anywhere(model, t, qpos, path, *, fps, width, height, camera) -> tuple[int, str]:
    """:func:`render_video` with the current backend, falling back to OSMesa in a child process.

    Returns ``(frames, backend)``.
    """
    backend = os.environ.get("MUJOCO_GL", "")
    chosen_by_user = os.environ.get("FUZZY_SM_GL_CHOSEN_BY_USER") == "1"
    try:
        return render_video(model, t, qpos, path, fps=fps, width=width, height=height, camera=camera), backend or "default"
    except Exception as err:  # GL context creation fails with many exception types
        if chosen_by_user or backend == FALLBACK_BACKEND:
            raise RuntimeError(f"rendering with MUJOCO_GL={backend or '(unset)'} failed: {err}") from None
        first_error = err
    with tempfile.TemporaryDirectory() as tmp:
        model_file, arrays = Path(tmp) / "model.mjb", Path(tmp) / "frames.npz"
        mujoco.mj_saveModel(model, str(model_file), None)
        np.savez(arrays, t=t, qpos=qpos)
        command = [sys.executable, "-m", "fuzzy_sm.render", str(model_file), str(arrays), str(path),
                   str(fps), str(width), str(height), camera or ""]
        env = dict(os.environ, MUJOCO_GL=FALLBACK_BACKEND, PYOPENGL_PLATFORM=FALLBACK_BACKEND)
        done = subprocess.run(command, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        detail = (done.stderr.strip().splitlines() or ["?"])[-1]
        raise RuntimeError(f"rendering failed with MUJOCO_GL={backend} ({first_error}) and {FALLBACK_BACKEND} ({detail})")
    return int(done.stdout.strip() or 0), FALLBACK_BACKEND


def _main(argv: list[str]) -> int:
    model_file, arrays, path, fps, width, height, camera = argv
    model = mujoco.MjModel.from_binary_path(model_file)
    with np.load(arrays) as data:
        frames = render_video(model, data["t"], data["qpos"], Path(path), fps=int(fps), width=int(width),
                              height=int(height), camera=camera or None)
    print(frames)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
