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
    with pytest.raises(VideoError, match=r"^video worker 2 failed: killed by signal 9$"):
        # 100 frames: more than the pipes hold, so the worker is still drawing when it is killed
        render.render_video(model, t, qpos, tmp_path / "killed.mp4", fps=50, camera="side", workers=2, **SIZE)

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


def workers_in_session(session: int) -> list[int]:
    """Render workers still alive in a process session (Linux ``/proc``)."""
    found = []
    for entry in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            command = Path(f"/proc/{entry}/cmdline").read_bytes()
        except OSError:
            continue
        if int(stat[3]) == session and stat[0] != "Z" and b"fuzzy_sm_render_worker" in command:
            found.append(int(entry))
    return found


@pytest.mark.slow  # a 20 s run and part of its video
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_ctrl_c_while_workers_draw_the_video_exits_130_with_no_video_and_no_worker_left(tmp_path):
    import subprocess
    import sys
    import time

    import yaml
    from conftest import ROOT, SCENARIOS

    from fuzzy_sm.files import PARTIAL_PREFIX

    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["simulation"]["duration"] = 20.0  # 601 frames at 640x360: drawn by two workers
    data.pop("expect", None)
    scenario, out = tmp_path / "lqr.yaml", tmp_path / "out"
    scenario.write_text(yaml.safe_dump(data, sort_keys=False))
    process = subprocess.Popen([sys.executable, "-m", "fuzzy_sm", "run", str(scenario), "--out", str(out)],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    deadline = time.monotonic() + 240
    while not (out / f"{PARTIAL_PREFIX}video.mp4").exists():  # the first frames have reached ffmpeg
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.05)
    assert len(workers_in_session(process.pid)) == 2
    os.killpg(process.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole process group
    _, stderr = process.communicate(timeout=60)
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert process.returncode == 130 and len(lines) == 1 and "interrupted while writing the outputs" in lines[0], stderr
    assert not (out / "video.mp4").exists() and not (out / "run.json").exists()
    assert not [p for p in out.iterdir() if p.name.startswith(PARTIAL_PREFIX)]
    assert workers_in_session(process.pid) == []
