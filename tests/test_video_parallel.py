"""A video drawn by worker processes: the serial path's frames and bytes, failures in one line, nothing left behind."""

import os
import signal
from pathlib import Path

import numpy as np
import pytest

from fuzzy_sm import render
from fuzzy_sm.errors import InputError, NoRendererError, VideoError
from fuzzy_sm.files import atomic_path

DURATION, FPS, SIZE = 2.0, 10, dict(width=64, height=48)


@pytest.fixture(scope="module")
def cartpole():
    """The cart-pole and a 2 s log at 100 Hz that moves both joints."""
    from fuzzy_sm.plants import load

    model, _, _ = load("cartpole")
    t = np.arange(0, DURATION, 0.01)
    return model, t, np.stack([0.3 * np.sin(2 * t), 0.8 * np.cos(3 * t)], axis=-1)


def video(cartpole, path, workers, **changes):
    model, t, qpos = cartpole
    options = dict(fps=FPS, camera="side", **SIZE) | changes
    try:
        return render.render_video(model, t, qpos, path, workers=workers, **options)
    except NoRendererError as err:
        pytest.skip(f"no OpenGL backend renders here: {err}")


@pytest.fixture(scope="module")
def both(cartpole, tmp_path_factory):
    """The same video drawn here (``workers=1``) and by two worker processes: ``{workers: path}``."""
    folder = tmp_path_factory.mktemp("videos")
    paths = {workers: folder / f"workers_{workers}.mp4" for workers in (1, 2)}
    for workers, path in paths.items():
        assert video(cartpole, path, workers) == DURATION * FPS
    return paths


def test_the_parallel_video_has_duration_times_fps_frames_equal_to_the_serial_ones(both):
    import mediapy

    serial, parallel = (mediapy.read_video(str(both[workers])) for workers in (1, 2))
    assert parallel.shape == serial.shape == (DURATION * FPS, SIZE["height"], SIZE["width"], 3)
    np.testing.assert_array_equal(parallel, serial)
    assert len({frame.tobytes() for frame in parallel}) > 10  # the frames move
    # ffmpeg is given the same frames in the same order with the same options: the files are the same bytes
    assert both[1].read_bytes() == both[2].read_bytes()


@pytest.mark.slow  # three and two workers: ~3 s
def test_frames_in_memory_and_tiled_videos_are_the_same_drawn_in_parallel(cartpole, tmp_path):
    model, t, qpos = cartpole
    frames = [render.render_frames(model, t, qpos, fps=FPS, camera="side", workers=w, **SIZE) for w in (1, 3)]
    np.testing.assert_array_equal(frames[0], frames[1])
    short = t <= 1.2  # holds its last pose, marked finished, while the other runs on
    tiles = [{"label": "a", "model": model, "t": t, "qpos": qpos, "camera": "side", "diverged_at": None},
             {"label": "b", "model": model, "t": t[short], "qpos": -qpos[short], "camera": "side", "diverged_at": 1.2}]
    paths = [tmp_path / f"tiled_{w}.mp4" for w in (1, 2)]
    counts = [render.render_tiled(tiles, path, fps=FPS, tile_width=96, tile_height=64, workers=w)
              for path, w in zip(paths, (1, 2), strict=True)]
    assert counts == [DURATION * FPS] * 2 and paths[0].read_bytes() == paths[1].read_bytes()


def test_a_failing_worker_is_one_line_and_leaves_no_video(cartpole, tmp_path):
    model, t, qpos = cartpole
    wrong = np.hstack([qpos, qpos])  # four positions for a model with two: every worker fails at its first frame
    path = tmp_path / "video.mp4"
    with pytest.raises(VideoError) as caught, atomic_path(path) as temporary:
        render.render_video(model, t, wrong, temporary, fps=FPS, camera="side", workers=2, **SIZE)
    message = str(caught.value)
    assert message.startswith("video worker 1 failed: ValueError: ") and "broadcast" in message
    assert "\n" not in message and not isinstance(caught.value, NoRendererError)
    assert list(tmp_path.iterdir()) == []


def worker_pids() -> dict[int, int]:
    """The render workers below this process (Linux ``/proc``): ``{worker index: pid}``."""
    found = {}
    for entry in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            command = Path(f"/proc/{entry}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if int(stat[1]) == os.getpid() and stat[0] != "Z" and any(b"fuzzy_sm_render_worker" in a for a in command):
            found[int(command[-3])] = int(entry)  # ... spec_file index workers
    return found


@pytest.mark.slow  # two parallel videos: ~3 s
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_a_worker_killed_midway_is_named_and_ctrl_c_ends_every_worker(cartpole, tmp_path, monkeypatch):
    import mediapy

    model, t, qpos = cartpole
    added = []

    def kill_a_worker(self, image):
        added.append(image.copy())
        if len(added) == 3:
            os.kill(worker_pids()[1], signal.SIGKILL)

    monkeypatch.setattr(mediapy.VideoWriter, "add_image", kill_a_worker)
    with pytest.raises(VideoError, match=r"^video worker 2 failed: killed by signal 9$"):  # 100 frames: more than
        render.render_video(model, t, qpos, tmp_path / "killed.mp4", fps=50, camera="side", workers=2, **SIZE)  # pipes hold

    def interrupt(self, image):
        raise KeyboardInterrupt

    monkeypatch.setattr(mediapy.VideoWriter, "add_image", interrupt)
    path = tmp_path / "interrupted.mp4"
    with pytest.raises(KeyboardInterrupt), atomic_path(path) as temporary:
        render.render_video(model, t, qpos, temporary, fps=FPS, camera="side", workers=2, **SIZE)
    assert worker_pids() == {} and not path.exists() and not list(tmp_path.glob("interrupted*"))


def test_the_number_of_workers_is_a_setting(monkeypatch):
    monkeypatch.delenv(render.WORKERS_VARIABLE, raising=False)
    assert render.video_workers() == min(2, len(os.sched_getaffinity(0)))
    monkeypatch.setenv(render.WORKERS_VARIABLE, "3")
    assert render.video_workers() == 3 and render.video_workers(1) == 1
    for text in ("0", "two", "1.5"):
        monkeypatch.setenv(render.WORKERS_VARIABLE, text)
        with pytest.raises(InputError, match=f"^FUZZY_SM_VIDEO_WORKERS: expected a whole number .* got '{text}'$"):
            render.video_workers()
    with pytest.raises(InputError, match="^workers: expected"):
        render.video_workers(0)
