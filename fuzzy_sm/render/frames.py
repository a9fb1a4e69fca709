"""The frames of a video, each made from the log alone: one run's, or several runs' tiled side by side.

A frame source has a length (its frames), a ``shape`` ``(height, width, 3)`` and
``render(k, out)``, which draws frame ``k`` into ``out`` (uint8, that shape) from the
logged positions: frames are independent of one another, so any process holding the
source can draw any subset of them (docs/performance.md, "Video"). Sources are built
from a plain *spec* (``("run", {...})`` or ``("tiled", {...})``), which a parent
process pickles for its render workers.

This module imports nothing of ``fuzzy_sm``: a render worker loads it by file path
(:func:`worker_main`), so that it starts with MuJoCo and numpy only, not the whole
package. Errors creating an OpenGL context are :class:`NoContext`; the package turns
them into :class:`fuzzy_sm.errors.NoRendererError`.
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np

#: A worker's exit status when it cannot create a rendering context.
NO_CONTEXT_STATUS = 4


class NoContext(Exception):
    """No OpenGL context could be created with this process's ``MUJOCO_GL``."""


#: A video's picture (docs/performance.md, "The default video"): ``fast`` (the default) draws without
#: multisampling, which costs Mesa's CPU renderer about three times the rest of a frame; ``fine`` draws
#: with the model's own ``visual/quality/offsamples`` (4 by default), the picture of the first release.
QUALITIES = ("fast", "fine")


def make_renderer(model: mujoco.MjModel, height: int, width: int, quality: str = "fast") -> mujoco.Renderer:
    """A ``mujoco.Renderer`` of ``model``'s offscreen buffer grown to ``(height, width)``; :class:`NoContext`.

    ``quality`` (:data:`QUALITIES`): ``fast`` creates the renderer with ``offsamples`` 0 and then
    gives the model its own value back, so the model (and its physics) is not changed.
    """
    if quality not in QUALITIES:
        raise ValueError(f"quality: expected one of {', '.join(QUALITIES)}, got {quality!r}")
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    samples = model.vis.quality.offsamples
    if quality == "fast":
        model.vis.quality.offsamples = 0  # read once, when the offscreen buffer is made
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # the GL context fails with many exception types (ImportError, GLError, ...)
        backend = os.environ.get("MUJOCO_GL") or "(unset)"
        raise NoContext(f"rendering with MUJOCO_GL={backend} failed: {' '.join(str(err).split())}") from None
    finally:
        model.vis.quality.offsamples = samples


def frame_indices(t: np.ndarray, fps: float) -> np.ndarray:
    """Index of the log sample at or before each frame time ``k / fps``, up to the last sample."""
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    n_frames = int(math.floor(t[-1] * fps + 1e-9)) + 1
    times = np.arange(n_frames) / fps
    return np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, len(t) - 1)


def _draw_pose(model, data, renderer, qpos: np.ndarray, camera: str | None, out: np.ndarray) -> None:
    """Render ``model`` at ``qpos`` into ``out``: positions, then ``mj_forward`` for every derived pose."""
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    renderer.update_scene(data, camera=camera if camera is not None else -1)
    renderer.render(out=out)


class RunFrames:
    """One run's frames: ``qpos`` ``(frames, nq)``, the logged positions of each frame, drawn at ``height x width``."""

    def __init__(self, model: mujoco.MjModel, qpos: np.ndarray, *, width: int, height: int, camera: str | None,
                 quality: str = "fast"):
        self.model, self.qpos, self.camera, self.quality = model, np.asarray(qpos), camera, quality
        self.shape = (height, width, 3)
        self.renderer = None

    def open(self) -> "RunFrames":
        """Create the renderer (:class:`NoContext` if none can be made); :meth:`close` frees it."""
        self.data = mujoco.MjData(self.model)
        self.renderer = make_renderer(self.model, self.shape[0], self.shape[1], self.quality)
        return self

    @classmethod
    def of_log(cls, model, t, qpos, *, fps: int, width: int, height: int, camera: str | None,
               quality: str = "fast") -> "RunFrames":
        """The frames at ``fps`` of a log (times ``t`` ``(samples,)``, positions ``qpos`` ``(samples, nq)``)."""
        return cls(model, np.asarray(qpos)[frame_indices(np.asarray(t), fps)], width=width, height=height,
                   camera=camera, quality=quality)

    def spec(self) -> tuple[str, dict]:
        return "run", dict(model=self.model, qpos=self.qpos, width=self.shape[1], height=self.shape[0],
                           camera=self.camera, quality=self.quality)

    def __len__(self) -> int:
        return len(self.qpos)

    def render(self, k: int, out: np.ndarray) -> None:
        _draw_pose(self.model, self.data, self.renderer, self.qpos[k], self.camera, out)

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None


class Text:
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

    def width(self, text: str) -> int:
        return int(len(text) * (self.size_px * 0.62 + 1)) + 6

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


class TiledFrames:
    """Several runs on a common clock at ``fps``, one labelled tile each (``fuzzy-sm compare``).

    ``tiles``: dicts with ``label``, ``model``, ``t``, ``qpos``, ``camera`` and
    ``diverged_at`` (``None`` if the run finished). A run shorter than the video holds
    its last pose, marked DIVERGED (red) or finished. Tiles of one model share a renderer.
    """

    def __init__(self, tiles: list[dict], *, fps: int, tile_width: int, tile_height: int, columns: int | None,
                 quality: str = "fast"):
        n, self.quality = len(tiles), quality
        self.columns = columns or (n if n <= 3 else (2 if n == 4 else 3))
        rows = -(-n // self.columns)
        self.tile_shape = (tile_height, tile_width, 3)
        self.shape = (rows * tile_height, self.columns * tile_width, 3)
        self.fps = fps
        self.tiles = [{**tile, "t": np.asarray(tile["t"]), "qpos": np.asarray(tile["qpos"])} for tile in tiles]
        end = max((tile["t"][-1] for tile in self.tiles if len(tile["t"])), default=0.0)
        self.n_frames = int(math.floor(end * fps + 1e-9)) + 1
        self.renderers: dict[int, mujoco.Renderer] = {}

    def open(self) -> "TiledFrames":
        """Create one renderer per model (:class:`NoContext` if none can be made); :meth:`close` frees them."""
        tile_height, tile_width, _ = self.tile_shape
        try:
            for tile in self.tiles:
                if id(tile["model"]) not in self.renderers:
                    self.renderers[id(tile["model"])] = make_renderer(tile["model"], tile_height, tile_width,
                                                                        self.quality)
        except NoContext:
            self.close()
            raise
        self.text = Text()
        self.datas = [mujoco.MjData(tile["model"]) for tile in self.tiles]
        self.image = np.empty(self.tile_shape, dtype=np.uint8)
        return self

    def spec(self) -> tuple[str, dict]:
        return "tiled", dict(tiles=self.tiles, fps=self.fps, tile_width=self.tile_shape[1],
                             tile_height=self.tile_shape[0], columns=self.columns, quality=self.quality)

    def __len__(self) -> int:
        return self.n_frames

    def render(self, k: int, out: np.ndarray) -> None:
        time = k / self.fps
        tile_height, tile_width, _ = self.tile_shape
        out[:] = 0
        for i, (tile, data) in enumerate(zip(self.tiles, self.datas, strict=True)):
            t = tile["t"]
            if not len(t):
                continue
            index = min(int(np.searchsorted(t, time + 1e-12, side="right")) - 1, len(t) - 1)
            image = self.image
            _draw_pose(tile["model"], data, self.renderers[id(tile["model"])], tile["qpos"][max(index, 0)],
                       tile["camera"], image)
            self.text.draw(image, tile["label"], 4, 4)
            if time > t[-1] + 1e-9:
                bottom = tile_height - self.text.height - 4
                if tile["diverged_at"] is not None:
                    self.text.draw(image, f"DIVERGED at t = {tile['diverged_at']:.3f} s", 4, bottom,
                                   color=(255, 80, 80))
                else:
                    self.text.draw(image, "finished", 4, bottom, color=(180, 180, 180))
            row, column = divmod(i, self.columns)
            out[row * tile_height : (row + 1) * tile_height, column * tile_width : (column + 1) * tile_width] = image
        clock = f"t = {time:6.2f} s"
        self.text.draw(out, clock, self.shape[1] - 10 - self.text.width(clock), 4)

    def close(self) -> None:
        for renderer in self.renderers.values():
            renderer.close()
        self.renderers.clear()


def from_spec(spec: tuple[str, dict]):
    """The frame source a :meth:`RunFrames.spec` or :meth:`TiledFrames.spec` describes."""
    kind, options = spec
    return (RunFrames if kind == "run" else TiledFrames)(**options)


# --- a render worker ------------------------------------------------------------------
def _write_all(fd: int, view: memoryview) -> None:
    while len(view):
        view = view[os.write(fd, view):]


def worker_main(spec_file: str, index: int, workers: int) -> int:
    """Draw frames ``index, index + workers, ...`` of the pickled spec and write each, raw, to stdout.

    A frame is ``height * width * 3`` bytes; the parent reads them in order, so a
    blocked pipe bounds what is in flight. Anything else this process prints goes to
    stderr (file descriptor 1 is pointed there), never into the frame stream. Returns
    the exit status: 0, :data:`NO_CONTEXT_STATUS` or 1, the reason on one stderr line.
    """
    import pickle
    import signal
    import sys

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's: it ends its workers
    frames_fd = os.dup(1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    try:
        with open(spec_file, "rb") as stream:  # written by this package's parent process
            source = from_spec(pickle.load(stream))
        try:
            source.open()
            out = np.empty(source.shape, dtype=np.uint8)
            for k in range(index, len(source), workers):
                source.render(k, out)
                _write_all(frames_fd, memoryview(out).cast("B"))
        finally:
            source.close()
    except NoContext as err:
        print(err, file=sys.stderr)
        return NO_CONTEXT_STATUS
    except BrokenPipeError:  # the parent stopped reading: it has its own reason to report
        return 1
    except Exception as err:  # one line for the parent, which names this worker
        print(f"{type(err).__name__}: {' '.join(str(err).split())}", file=sys.stderr)
        return 1
    return 0
