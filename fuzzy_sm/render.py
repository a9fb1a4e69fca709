"""Headless MP4 video of a run: offscreen MuJoCo rendering streamed to ffmpeg.

Frames (uint8 ``(height, width, 3)``) are taken at the video's frame rate from the control-rate log (the sample
at or before each frame time), not at every physics step, and written one by one
to the encoder, so memory does not grow with the length of the run.

OpenGL backend: MuJoCo picks it from ``MUJOCO_GL`` when ``mujoco`` is first
imported. ``import fuzzy_sm`` sets ``MUJOCO_GL=egl`` (Mesa renders it on the CPU)
unless the user set it (:mod:`fuzzy_sm._gl`); if EGL cannot render here, the video
is rendered again in a child process with ``MUJOCO_GL=osmesa``. A user's own ``MUJOCO_GL`` is always honoured.
When no backend can create a context (a headless machine without Mesa's EGL or
OSMesa), :class:`~fuzzy_sm.errors.NoRendererError` is raised, and remembered: the
process does not try again for every run (README, "System requirements").
"""

from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

import mujoco
import numpy as np

from ._ffmpeg import ffmpeg_executable
from ._gl import chosen_by_user
from .errors import NoRendererError, VideoError

FALLBACK_BACKEND = "osmesa"
#: The child's exit status when it cannot create a rendering context either.
_NO_RENDERER_STATUS = 4
#: Set once no backend could render in this process: every later video fails at once with it.
_no_renderer: NoRendererError | None = None


def _mediapy():
    import mediapy

    executable = ffmpeg_executable()
    if executable is None:
        raise VideoError("no ffmpeg found (install imageio-ffmpeg, or put ffmpeg on PATH)")
    mediapy.set_ffmpeg(executable)
    return mediapy


def _renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer``; :class:`~fuzzy_sm.errors.NoRendererError` when no GL context can be made."""
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # the GL context fails with many exception types (ImportError, GLError, ...)
        backend = os.environ.get("MUJOCO_GL") or "(unset)"
        raise NoRendererError(f"rendering with MUJOCO_GL={backend} failed: {' '.join(str(err).split())}") from None


def frame_indices(t: np.ndarray, fps: float) -> np.ndarray:
    """Index of the log sample at or before each frame time ``k / fps``, up to the last sample."""
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    n_frames = int(math.floor(t[-1] * fps + 1e-9)) + 1
    times = np.arange(n_frames) / fps
    return np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, len(t) - 1)


class _Frames:
    """The frames of a run at ``fps``, rendered one by one as they are iterated, ``(height, width, 3)`` uint8 each.

    The renderer is created here, so a backend that cannot render fails before
    anything is written; :meth:`close` frees it.
    """

    def __init__(self, model: mujoco.MjModel, t: np.ndarray, qpos: np.ndarray, *, fps: int, width: int,
                 height: int, camera: str | None):
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self.model, self.qpos, self.camera = model, qpos, camera
        self.data = mujoco.MjData(model)
        self.indices = frame_indices(t, fps)
        self.renderer = _renderer(model, height, width)

    def __len__(self) -> int:
        return len(self.indices)

    def __iter__(self):
        for index in self.indices:
            self.data.qpos[:] = self.qpos[index]
            mujoco.mj_forward(self.model, self.data)
            self.renderer.update_scene(self.data, camera=self.camera if self.camera is not None else -1)
            yield self.renderer.render()

    def close(self) -> None:
        self.renderer.close()


def render_video(model: mujoco.MjModel, t: np.ndarray, qpos: np.ndarray, path: Path, *, fps: int,
                 width: int, height: int, camera: str | None) -> int:
    """Render ``qpos`` samples at ``fps`` into an MP4 at ``path``; returns the number of frames."""
    mediapy = _mediapy()
    frames = _Frames(model, t, qpos, fps=fps, width=width, height=height, camera=camera)
    try:
        with mediapy.VideoWriter(str(path), shape=(height, width), fps=fps) as writer:
            for frame in frames:
                writer.add_image(frame)
    finally:
        frames.close()
    return len(frames)


def render_frames(model: mujoco.MjModel, t: np.ndarray, qpos: np.ndarray, *, fps: int, width: int, height: int,
                  camera: str | None) -> np.ndarray:
    """The frames of :func:`render_video` in memory: uint8 ``(frames, height, width, 3)``."""
    frames = _Frames(model, t, qpos, fps=fps, width=width, height=height, camera=camera)
    try:
        out = np.empty((len(frames), height, width, 3), dtype=np.uint8)
        for k, frame in enumerate(frames):
            out[k] = frame
    finally:
        frames.close()
    return out


def render_video_anywhere(model, t, qpos, path, *, fps, width, height, camera) -> tuple[int, str]:
    """:func:`render_video` with the current backend, falling back to OSMesa in a child process.

    Returns ``(frames, backend)``; raises :class:`~fuzzy_sm.errors.VideoError` when neither renders.
    """
    def here():
        return render_video(model, t, qpos, path, fps=fps, width=width, height=height, camera=camera)

    def job(folder):
        return _single_job(folder, model, t, qpos, path, fps=fps, width=width, height=height, camera=camera)

    count, backend = _anywhere(here, job)
    return int(count), backend


def render_frames_anywhere(model, t, qpos, *, fps, width, height, camera) -> tuple[np.ndarray, str]:
    """:func:`render_frames` with the current backend, falling back to OSMesa in a child process.

    Returns ``(frames, backend)``; raises :class:`~fuzzy_sm.errors.VideoError` when neither renders.
    """
    def here():
        return render_frames(model, t, qpos, fps=fps, width=width, height=height, camera=camera)

    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "frames.npy"  # where the child process leaves them
        frames, backend = _anywhere(here, lambda folder: _single_job(folder, model, t, qpos, target, fps=fps,
                                                                     width=width, height=height, camera=camera))
        if backend == FALLBACK_BACKEND and not isinstance(frames, np.ndarray):
            frames = np.load(target)
    return frames, backend


def _single_job(folder: Path, model, t, qpos, path, *, fps, width, height, camera) -> list[str]:
    """The fallback child's arguments for one run's frames (written into ``folder``)."""
    model_file, arrays = folder / "model.mjb", folder / "frames.npz"
    mujoco.mj_saveModel(model, str(model_file), None)
    np.savez(arrays, t=t, qpos=qpos)
    return [str(model_file), str(arrays), str(path), str(fps), str(width), str(height), camera or ""]


def _anywhere(render_here, write_job):
    """``(render_here(), backend)``, or, when this backend cannot render and the user did not choose it,
    ``(what a child process with OSMesa printed, "osmesa")``: the child runs ``python -m fuzzy_sm.render``
    with the arguments ``write_job(folder)`` returns after writing its inputs into a temporary folder.

    Raises :class:`~fuzzy_sm.errors.NoRendererError` (and remembers it) when no backend
    creates a context, :class:`~fuzzy_sm.errors.VideoError` for any other failure.
    """
    global _no_renderer
    if _no_renderer is not None:
        raise _no_renderer
    backend = os.environ.get("MUJOCO_GL", "")
    try:
        return render_here(), backend or "default"
    except Exception as err:  # GL context creation fails with many exception types
        if chosen_by_user() or backend == FALLBACK_BACKEND:
            if isinstance(err, NoRendererError):
                _no_renderer = err
                raise
            raise VideoError(f"rendering with MUJOCO_GL={backend or '(unset)'} failed: {err}") from None
        first_error = err
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "fuzzy_sm.render", *write_job(Path(tmp))]
        env = dict(os.environ, MUJOCO_GL=FALLBACK_BACKEND, PYOPENGL_PLATFORM=FALLBACK_BACKEND)
        done = subprocess.run(command, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        detail = (done.stderr.strip().splitlines() or ["?"])[-1]
        first = str(first_error).removeprefix(f"rendering with MUJOCO_GL={backend} failed: ")
        message = f"rendering failed with MUJOCO_GL={backend} ({first}) and {FALLBACK_BACKEND} ({detail})"
        if isinstance(first_error, NoRendererError) and done.returncode == _NO_RENDERER_STATUS:
            _no_renderer = NoRendererError(message)
            raise _no_renderer
        raise VideoError(message)
    return int(done.stdout.strip() or 0), FALLBACK_BACKEND


def _main(argv: list[str]) -> int:
    """The fallback child: render into ``path``, an MP4, or an ``.npy`` of the frames; or, after
    ``--tiled``, the tiles pickled by :func:`render_tiled_anywhere` (a file this package wrote)."""
    try:
        if argv[0] == "--tiled":
            tiles_file, path, fps = argv[1:]
            with open(tiles_file, "rb") as stream:
                tiles = pickle.load(stream)
            print(render_tiled(tiles, Path(path), fps=int(fps)))
            return 0
        model_file, arrays, path, fps, width, height, camera = argv
        model = mujoco.MjModel.from_binary_path(model_file)
        options = dict(fps=int(fps), width=int(width), height=int(height), camera=camera or None)
        with np.load(arrays) as data:
            if path.endswith(".npy"):
                frames = render_frames(model, data["t"], data["qpos"], **options)
                np.save(path, frames)
                count = len(frames)
            else:
                count = render_video(model, data["t"], data["qpos"], Path(path), **options)
    except NoRendererError as err:  # one line for the parent, which says it once
        print(str(err).removeprefix(f"rendering with MUJOCO_GL={FALLBACK_BACKEND} failed: "), file=sys.stderr)
        return _NO_RENDERER_STATUS
    print(count)
    return 0


# --- several runs side by side -------------------------------------------------------
class _Text:
    """Text drawn onto frames from a glyph atlas rendered once with matplotlib (monospace)."""

    def __init__(self, size_px: int = 15):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.height = size_px + 6
        self._glyphs: dict[str, np.ndarray] = {}
        self._figure_cls, self._canvas_cls = Figure, FigureCanvasAgg
        self.size_px = size_px

    def _glyph(self, char: str) -> np.ndarray:
        if char not in self._glyphs:
            width = int(self.size_px * 0.62) + 1
            figure = self._figure_cls(figsize=(width / 100, self.height / 100), dpi=100, facecolor="black")
            canvas = self._canvas_cls(figure)
            figure.text(0.0, 0.22, char, fontsize=self.size_px * 72 / 100, family="monospace", color="white")
            canvas.draw()
            self._glyphs[char] = np.asarray(canvas.buffer_rgba())[..., 0].astype(float) / 255.0
        return self._glyphs[char]

    def mask(self, text: str) -> np.ndarray:
        return np.hstack([self._glyph(c) for c in text]) if text else np.zeros((self.height, 1))

    def draw(self, frame: np.ndarray, text: str, x: int, y: int, color=(255, 255, 255), box=(0, 0, 0)) -> None:
        alpha = self.mask(text)
        h, w = alpha.shape
        h, w = min(h, frame.shape[0] - y), min(w + 6, frame.shape[1] - x)
        region = frame[y : y + h, x : x + w].astype(float)
        region = 0.45 * region + 0.55 * np.asarray(box, dtype=float)  # a dark box behind the text
        a = np.zeros((h, w))
        a[:, 3 : 3 + min(alpha.shape[1], w - 3)] = alpha[:h, : w - 3]
        region = region * (1 - a[..., None]) + np.asarray(color, dtype=float) * a[..., None]
        frame[y : y + h, x : x + w] = region.astype(np.uint8)


def render_tiled(tiles: list[dict], path: Path, *, fps: int = 30, tile_width: int = 480, tile_height: int = 270,
                 columns: int | None = None) -> int:
    """Several runs in one MP4, tiled on a common clock, each labelled (``fuzzy-sm compare``).

    ``tiles``: dicts with ``label``, ``model``, ``t``, ``qpos``, ``camera`` and ``diverged_at``
    (``None`` if the run finished). A run shorter than the video holds its last frame,
    marked DIVERGED (red) or finished. Returns the number of frames. Raises
    :class:`~fuzzy_sm.errors.NoRendererError` when this process's backend cannot render
    (:func:`render_tiled_anywhere` then falls back to OSMesa).
    """
    if _no_renderer is not None:
        raise _no_renderer
    mediapy = _mediapy()
    n = len(tiles)
    columns = columns or (n if n <= 3 else (2 if n == 4 else 3))
    rows = -(-n // columns)
    width, height = columns * tile_width, rows * tile_height
    end = max((tile["t"][-1] for tile in tiles if len(tile["t"])), default=0.0)
    n_frames = int(math.floor(end * fps + 1e-9)) + 1
    text = _Text()
    renderers, datas = {}, []
    try:
        for tile in tiles:
            model = tile["model"]
            model.vis.global_.offwidth = max(model.vis.global_.offwidth, tile_width)
            model.vis.global_.offheight = max(model.vis.global_.offheight, tile_height)
            if id(model) not in renderers:
                renderers[id(model)] = _renderer(model, tile_height, tile_width)
            datas.append(mujoco.MjData(model))
        with mediapy.VideoWriter(str(path), shape=(height, width), fps=fps) as writer:
            for k in range(n_frames):
                time = k / fps
                frame = np.zeros((height, width, 3), dtype=np.uint8)
                for i, (tile, data) in enumerate(zip(tiles, datas, strict=True)):
                    t = tile["t"]
                    if not len(t):
                        continue
                    index = min(int(np.searchsorted(t, time + 1e-12, side="right")) - 1, len(t) - 1)
                    data.qpos[:] = tile["qpos"][max(index, 0)]
                    mujoco.mj_forward(tile["model"], data)
                    renderer = renderers[id(tile["model"])]
                    renderer.update_scene(data, camera=tile["camera"] if tile["camera"] is not None else -1)
                    image = renderer.render().copy()
                    text.draw(image, tile["label"], 4, 4)
                    over = time > t[-1] + 1e-9
                    if over and tile["diverged_at"] is not None:
                        text.draw(image, f"DIVERGED at t = {tile['diverged_at']:.3f} s", 4, tile_height - text.height - 4,
                                  color=(255, 80, 80))
                    elif over:
                        text.draw(image, "finished", 4, tile_height - text.height - 4, color=(180, 180, 180))
                    row, column = divmod(i, columns)
                    frame[row * tile_height : (row + 1) * tile_height,
                          column * tile_width : (column + 1) * tile_width] = image
                clock = f"t = {time:6.2f} s"
                text.draw(frame, clock, width - 10 - int(len(clock) * (text.size_px * 0.62 + 1)) - 6, 4)
                writer.add_image(frame)
    finally:
        for renderer in renderers.values():
            renderer.close()
    return n_frames


def render_tiled_anywhere(tiles: list[dict], path: Path, *, fps: int = 30) -> tuple[int, str]:
    """:func:`render_tiled` with the current backend, falling back to OSMesa in a child process.

    Returns ``(frames, backend)``; raises :class:`~fuzzy_sm.errors.NoRendererError` when no
    backend renders, :class:`~fuzzy_sm.errors.VideoError` for any other failure.
    """
    def job(folder: Path) -> list[str]:
        tiles_file = folder / "tiles.pkl"
        with open(tiles_file, "wb") as stream:  # MjModel pickles; the arrays as plain arrays
            pickle.dump([{**tile, "t": np.asarray(tile["t"]), "qpos": np.asarray(tile["qpos"])} for tile in tiles],
                        stream)
        return ["--tiled", str(tiles_file), str(path), str(fps)]

    count, backend = _anywhere(lambda: render_tiled(tiles, path, fps=fps), job)
    return int(count), backend


if __name__ == "__main__":  # the fallback child (at the end: it renders tiles too)
    sys.exit(_main(sys.argv[1:]))
