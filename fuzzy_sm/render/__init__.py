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
process does not try again for every run (docs/quickstart.md, "System requirements").
"""

from __future__ import annotations

import contextlib
import os
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

import mujoco
import numpy as np

from .._ffmpeg import ffmpeg_executable
from .._gl import chosen_by_user
from ..errors import InputError, NoRendererError, VideoError
from . import parallel
from .frames import NO_CONTEXT_STATUS as _NO_RENDERER_STATUS
from .frames import QUALITIES, NoContext, RunFrames, TiledFrames
from .frames import frame_indices as frame_indices  # where it was before the frames had their module

FALLBACK_BACKEND = "osmesa"
#: The environment variable that sets how many processes render a video (:func:`video_workers`).
WORKERS_VARIABLE = "FUZZY_SM_VIDEO_WORKERS"
#: Smaller videos (frames x height x width) are drawn in this process unless a number of workers is asked
#: for: starting the workers (an interpreter, MuJoCo and an OpenGL context each) costs more than they
#: save on fewer than 2 s of a 640x360 video at 30 fps (docs/performance.md, "Video").
PARALLEL_FROM_PIXELS = 60 * 640 * 360
#: ffmpeg's options of each picture quality (:data:`~fuzzy_sm.render.frames.QUALITIES`): x264's
#: ``veryfast`` preset takes about 0.6 of the default ``medium`` preset's CPU for a smaller file here
#: (docs/performance.md, "The default video"); ``fine`` keeps the first release's encoder settings.
ENCODER_ARGS = {"fast": ("-preset", "veryfast"), "fine": ()}
#: Set once no backend could render in this process: every later video fails at once with it.
_no_renderer: NoRendererError | None = None


def _mediapy():
    import mediapy

    executable = ffmpeg_executable()
    if executable is None:
        raise VideoError("no ffmpeg found (install imageio-ffmpeg, or put ffmpeg on PATH)")
    mediapy.set_ffmpeg(executable)
    return mediapy


def video_workers(workers: int | None = None) -> int:
    """How many processes render a video: ``workers``, else ``FUZZY_SM_VIDEO_WORKERS``, else ``min(2, CPUs)``.

    1 renders in this process (docs/performance.md, "Video"). Raises
    :class:`~fuzzy_sm.errors.InputError` for a setting that is not a whole number >= 1.
    """
    if workers is None:
        text = os.environ.get(WORKERS_VARIABLE, "").strip()
        if not text:
            return min(2, _cpu_count())
        try:
            workers = int(text)
        except ValueError:
            workers = 0
        if workers < 1:
            raise InputError(f"{WORKERS_VARIABLE}: expected a whole number of processes >= 1, got {text!r}")
    elif isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers: expected a whole number of processes >= 1, got {workers!r}")
    return workers


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _draw(source, sink, workers: int | None) -> int:
    """Hand every frame of ``source`` to ``sink(k, frame)`` in order, drawn here or by worker processes.

    A video smaller than :data:`PARALLEL_FROM_PIXELS` is drawn here unless ``workers``
    is given: starting a worker costs more than it saves. Returns the number of frames.
    """
    count = video_workers(workers)
    large = len(source) * source.shape[0] * source.shape[1] >= PARALLEL_FROM_PIXELS
    if count > 1 and os.name == "posix" and (workers is not None or large):
        try:
            return parallel.stream(source, count, sink)
        except parallel.WorkerError as err:
            raise (NoRendererError if err.no_context else VideoError)(str(err)) from None
    try:
        source.open()
    except NoContext as err:
        raise NoRendererError(str(err)) from None
    try:
        frame = np.empty(source.shape, dtype=np.uint8)
        for k in range(len(source)):
            source.render(k, frame)
            sink(k, frame)
    finally:
        source.close()
    return len(source)


def _encode(source, path: Path, fps: int, workers: int | None, on_frame=None) -> int:
    """:func:`_draw` into an MP4 at ``path``; ffmpeg starts with the first frame (nothing is written before).

    The encoder's settings are those of ``source.quality`` (:data:`ENCODER_ARGS`). ``on_frame(done, total)``,
    where given, is told after each frame is encoded (progress: it throttles itself).
    """
    mediapy = _mediapy()
    height, width, _ = source.shape
    writer = None

    def add(k: int, frame: np.ndarray) -> None:
        nonlocal writer
        if writer is None:
            writer = mediapy.VideoWriter(str(path), shape=(height, width), fps=fps,
                                         ffmpeg_args=list(ENCODER_ARGS[source.quality])).__enter__()
        writer.add_image(frame)
        if on_frame is not None:
            on_frame(k + 1, len(source))

    try:
        count = _draw(source, add, workers)
    except BaseException:
        if writer is not None:  # the reason is this exception, not what ffmpeg says of a cut-off stream
            with contextlib.suppress(Exception):
                writer.__exit__(None, None, None)
        raise
    if writer is not None:
        writer.__exit__(None, None, None)
    return count


def render_video(model: mujoco.MjModel, t: np.ndarray, qpos: np.ndarray, path: Path, *, fps: int,
                 width: int, height: int, camera: str | None, workers: int | None = None,
                 quality: str = "fast", on_frame=None) -> int:
    """Render ``qpos`` samples at ``fps`` into an MP4 at ``path``; returns the number of frames.

    ``t`` ``(samples,)``, ``qpos`` ``(samples, nq)``: a run's log. ``workers``: see
    :func:`video_workers`; the frames are the same whatever it is. ``quality``: ``fast`` or
    ``fine`` (:data:`~fuzzy_sm.render.frames.QUALITIES`, docs/performance.md, "The default video").
    """
    source = RunFrames.of_log(model, t, qpos, fps=fps, width=width, height=height, camera=camera,
                              quality=_quality(quality))
    return _encode(source, path, fps, workers, on_frame)


def render_frames(model: mujoco.MjModel, t: np.ndarray, qpos: np.ndarray, *, fps: int, width: int, height: int,
                  camera: str | None, workers: int | None = None, quality: str = "fast") -> np.ndarray:
    """The frames of :func:`render_video` in memory: uint8 ``(frames, height, width, 3)``."""
    source = RunFrames.of_log(model, t, qpos, fps=fps, width=width, height=height, camera=camera,
                              quality=_quality(quality))
    out = np.empty((len(source), height, width, 3), dtype=np.uint8)

    def keep(k: int, frame: np.ndarray) -> None:
        out[k] = frame

    _draw(source, keep, workers)
    return out


def _quality(quality: str) -> str:
    """``quality`` if it is one of :data:`~fuzzy_sm.render.frames.QUALITIES`; else :class:`InputError`."""
    if quality not in QUALITIES:
        raise InputError(f"quality: expected one of {', '.join(QUALITIES)}, got {quality!r}")
    return quality


def render_video_anywhere(model, t, qpos, path, *, fps, width, height, camera,
                          workers: int | None = None, quality: str = "fast", on_frame=None) -> tuple[int, str]:
    """:func:`render_video` with the current backend, falling back to OSMesa in a child process.

    ``on_frame(done, total)``: see :func:`_encode` (not told by the fallback child, which draws on its own).

    Returns ``(frames, backend)``; raises :class:`~fuzzy_sm.errors.VideoError` when neither renders.
    """
    video_workers(workers)  # a bad setting is the user's to fix, not a reason to try another backend
    _quality(quality)

    def here():
        return render_video(model, t, qpos, path, fps=fps, width=width, height=height, camera=camera,
                            workers=workers, quality=quality, on_frame=on_frame)

    def job(folder):
        return _single_job(folder, model, t, qpos, path, fps=fps, width=width, height=height, camera=camera,
                           quality=quality)

    count, backend = _anywhere(here, job)
    return int(count), backend


def render_frames_anywhere(model, t, qpos, *, fps, width, height, camera,
                           workers: int | None = None, quality: str = "fast") -> tuple[np.ndarray, str]:
    """:func:`render_frames` with the current backend, falling back to OSMesa in a child process.

    Returns ``(frames, backend)``; raises :class:`~fuzzy_sm.errors.VideoError` when neither renders.
    """
    video_workers(workers)  # a bad setting is the user's to fix, not a reason to try another backend
    _quality(quality)

    def here():
        return render_frames(model, t, qpos, fps=fps, width=width, height=height, camera=camera, workers=workers,
                             quality=quality)

    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "frames.npy"  # where the child process leaves them
        frames, backend = _anywhere(here, lambda folder: _single_job(folder, model, t, qpos, target, fps=fps,
                                                                     width=width, height=height, camera=camera,
                                                                     quality=quality))
        if backend == FALLBACK_BACKEND and not isinstance(frames, np.ndarray):
            frames = np.load(target)
    return frames, backend


def _single_job(folder: Path, model, t, qpos, path, *, fps, width, height, camera, quality) -> list[str]:
    """The fallback child's arguments for one run's frames (written into ``folder``)."""
    model_file, arrays = folder / "model.mjb", folder / "frames.npz"
    mujoco.mj_saveModel(model, str(model_file), None)
    np.savez(arrays, t=t, qpos=qpos)
    return [str(model_file), str(arrays), str(path), str(fps), str(width), str(height), camera or "", quality]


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
            tiles_file, path, fps, quality = argv[1:]
            with open(tiles_file, "rb") as stream:
                tiles = pickle.load(stream)
            print(render_tiled(tiles, Path(path), fps=int(fps), quality=quality))
            return 0
        model_file, arrays, path, fps, width, height, camera, quality = argv
        model = mujoco.MjModel.from_binary_path(model_file)
        options = dict(fps=int(fps), width=int(width), height=int(height), camera=camera or None, quality=quality)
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
def render_tiled(tiles: list[dict], path: Path, *, fps: int = 30, tile_width: int = 480, tile_height: int = 270,
                 columns: int | None = None, workers: int | None = None, quality: str = "fast") -> int:
    """Several runs in one MP4, tiled on a common clock, each labelled (``fuzzy-sm compare``).

    ``tiles``: dicts with ``label``, ``model``, ``t``, ``qpos``, ``camera`` and ``diverged_at``
    (``None`` if the run finished). A run shorter than the video holds its last frame,
    marked DIVERGED (red) or finished. Returns the number of frames. Raises
    :class:`~fuzzy_sm.errors.NoRendererError` when this process's backend cannot render
    (:func:`render_tiled_anywhere` then falls back to OSMesa).
    """
    if _no_renderer is not None:
        raise _no_renderer
    source = TiledFrames(tiles, fps=fps, tile_width=tile_width, tile_height=tile_height, columns=columns,
                         quality=_quality(quality))
    return _encode(source, path, fps, workers)


def render_tiled_anywhere(tiles: list[dict], path: Path, *, fps: int = 30,
                          workers: int | None = None, quality: str = "fast") -> tuple[int, str]:
    """:func:`render_tiled` with the current backend, falling back to OSMesa in a child process.

    Returns ``(frames, backend)``; raises :class:`~fuzzy_sm.errors.NoRendererError` when no
    backend renders, :class:`~fuzzy_sm.errors.VideoError` for any other failure.
    """
    video_workers(workers)  # a bad setting is the user's to fix, not a reason to try another backend

    def job(folder: Path) -> list[str]:
        tiles_file = folder / "tiles.pkl"
        with open(tiles_file, "wb") as stream:  # MjModel pickles; the arrays as plain arrays
            pickle.dump([{**tile, "t": np.asarray(tile["t"]), "qpos": np.asarray(tile["qpos"])} for tile in tiles],
                        stream)
        return ["--tiled", str(tiles_file), str(path), str(fps), quality]

    _quality(quality)
    count, backend = _anywhere(lambda: render_tiled(tiles, path, fps=fps, workers=workers, quality=quality), job)
    return int(count), backend

