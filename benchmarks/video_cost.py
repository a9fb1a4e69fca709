"""What a video costs: a bare render against our frame, where the rest goes, and a 30 s video's wall time.

    python benchmarks/video_cost.py [--frames 300] [--workers 2] [--repeat 2] [--overlap]
                                    [--quality fast|fine] [--against REV] [--qualities]

The log is the bundled ``cartpole_hfsmc`` run (30 s, simulated here once), its video
as the scenario has it (640x360 at 30 fps, camera ``side``, EGL through Mesa unless
``MUJOCO_GL`` says otherwise), drawn at ``--quality`` (default ``fast``, the scenario's
default ``outputs.video.quality``). Printed, each with its goal beside it (docs/performance.md,
"Video" and "The default video"):

1. a bare ``mujoco.Renderer.render()`` of the model at the video's size (the scene
   updated once, rendered ``--frames`` times), per frame, and its CPU time without
   multisampling and without the skybox (where Mesa's time goes; both change the picture);
2. the serial path's frame, stage by stage: set ``qpos`` + ``mj_forward``, scene update,
   render (GL draw + read pixels), the label overlay of a tiled video, handing the frame to
   ffmpeg, and ffmpeg's own CPU time (the encoding) per frame;
3. the whole 30 s video (``render_video``, in a fresh process as a CLI run makes it)
   drawn here (``workers=1``, the path before worker processes) and by ``--workers``
   processes: wall time, CPU time of that process and of its children (workers and
   ffmpeg), per-frame cost against the bare render, and whether both MP4s hold the same
   bytes; then, in separate runs (sampling memory costs CPU), the peak memory of the
   process tree for a 10 s and a 30 s video (flat in length is the goal);
4. with ``--overlap``: a run's simulation followed by its video, against the video
   drawn while the next simulation runs (what ``compare`` could gain by overlapping);
5. with ``--against REV``: the same 30 s video drawn by the package as it was at commit
   ``REV`` of this repository (its ``fuzzy_sm/`` extracted with ``git archive``, run in a
   fresh process), against the video of today's default path. The engine issue's goal, "a 30 s
   video in at most half today's wall time", is judged against the package as it was when
   the issue was filed (``--against d0df08a``: the first release, whose ``sim/loop.py`` and
   ``sim/batch.py`` the issue describes), not against today's faster serial path;
6. with ``--qualities``: the 30 s video by ``--workers`` processes at each picture quality,
   ``fine`` and ``fast`` alternating ``--repeat`` times: median wall and CPU, and the MP4's size.

Wall times on a shared machine vary with its load; the CPU times beside them do not
much. Each wall figure is the best of ``--repeat``.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import fuzzy_sm  # sets MUJOCO_GL before mujoco is imported
from fuzzy_sm import render
from fuzzy_sm.render.frames import RunFrames, Text

import mujoco  # noqa: E402  (after fuzzy_sm: MUJOCO_GL)

SCENARIO = "cartpole_hfsmc"
GOAL_FRAME_RATIO, GOAL_WALL_RATIO = 1.1, 0.5


def cpu_seconds(who: int) -> float:
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def the_run():
    """The bundled run's setup and log (30 s at 1 kHz)."""
    scenario = fuzzy_sm.load(SCENARIO)
    run = fuzzy_sm.simulate(scenario)
    video = scenario.config.outputs.video
    return run, dict(fps=video.fps, width=video.width, height=video.height, camera=run.setup.camera)


def bare_render(model, options: dict, frames: int, samples: int | None = None,
                skybox: bool = True, quality: str = "fine") -> tuple[float, float]:
    """Wall and CPU seconds (every thread: Mesa draws on several) per ``Renderer.render()`` of one scene.

    ``samples`` (multisampling, ``visual.quality.offsamples``) and ``skybox`` change the
    picture: they show where Mesa's time goes. ``quality``: as ``make_renderer`` has it
    (``fine``: the model's own multisampling).
    """
    height, width = options["height"], options["width"]
    if samples is not None:
        model = _copy(model)
        model.vis.quality.offsamples = samples
    renderer = render.frames.make_renderer(model, height, width, quality)
    try:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera=options["camera"] if options["camera"] is not None else -1)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = skybox
        renderer.render()
        start, cpu = time.perf_counter(), time.process_time()
        for _ in range(frames):
            renderer.render()
        return (time.perf_counter() - start) / frames, (time.process_time() - cpu) / frames
    finally:
        renderer.close()


def _copy(model) -> mujoco.MjModel:
    """A copy of ``model`` to change (through a temporary ``.mjb``)."""
    with tempfile.TemporaryDirectory() as folder:
        path = str(Path(folder) / "model.mjb")
        mujoco.mj_saveModel(model, path, None)
        return mujoco.MjModel.from_binary_path(path)


def stages(run, options: dict, frames: int) -> dict[str, float]:
    """Seconds per frame of each stage of the serial path, over the first ``frames`` frames."""
    mediapy = render._mediapy()
    quality = options["quality"]
    source = RunFrames.of_log(run.setup.model, run.t, run.qpos, fps=options["fps"], width=options["width"],
                              height=options["height"], camera=options["camera"], quality=quality).open()
    frames = min(frames, len(source))
    text, label = Text(), SCENARIO
    spent = dict.fromkeys(["qpos + mj_forward", "scene update", "render (draw + read pixels)",
                           "overlay (a tiled video's label)", "hand to ffmpeg (pipe write)"], 0.0)
    names = list(spent)
    out = np.empty(source.shape, dtype=np.uint8)
    camera = options["camera"] if options["camera"] is not None else -1
    children = cpu_seconds(resource.RUSAGE_CHILDREN)
    with tempfile.TemporaryDirectory() as folder:
        with mediapy.VideoWriter(str(Path(folder) / "v.mp4"), shape=out.shape[:2], fps=options["fps"],
                                 ffmpeg_args=list(render.ENCODER_ARGS[quality])) as writer:
            for k in range(frames):
                marks = [time.perf_counter()]
                source.data.qpos[:] = source.qpos[k]
                mujoco.mj_forward(source.model, source.data)
                marks.append(time.perf_counter())
                source.renderer.update_scene(source.data, camera=camera)
                marks.append(time.perf_counter())
                source.renderer.render(out=out)
                marks.append(time.perf_counter())
                overlaid = out.copy()
                text.draw(overlaid, label, 4, 4)
                marks.append(time.perf_counter())
                writer.add_image(out)
                marks.append(time.perf_counter())
                for name, a, b in zip(names, marks, marks[1:], strict=False):
                    spent[name] += b - a
    source.close()
    spent = {name: value / frames for name, value in spent.items()}
    spent["ffmpeg encoding (its CPU time)"] = (cpu_seconds(resource.RUSAGE_CHILDREN) - children) / frames
    return spent


def tree_memory_mb(root: int) -> float:
    """Proportional set size (shared pages split between their users: Mesa's and MuJoCo's libraries are
    mapped by every worker) of ``root`` and every process below it, in MB (Linux ``/proc``)."""
    parents = {}
    for entry in filter(str.isdigit, os.listdir("/proc")):
        try:
            parents[int(entry)] = int(Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()[1])
        except OSError:  # ended meanwhile
            continue
    below, changed = {root}, True
    while changed:
        changed = False
        for pid, parent in parents.items():
            if parent in below and pid not in below:
                below.add(pid)
                changed = True
    total = 0
    for pid in below:
        try:
            for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
                if line.startswith("Pss:"):
                    total += int(line.split()[1]) * 1024
        except OSError:
            continue
    return total / 1e6


def one_video(folder: str, duration: float, workers: int, options: dict, path: str, memory: bool) -> dict:
    """In a fresh process: ``render_video`` of the first ``duration`` s; wall and CPU time, or (``memory``)
    the peak memory of the process tree, sampled every 0.2 s (the sampling costs CPU: not timed then)."""
    model = mujoco.MjModel.from_binary_path(str(Path(folder) / "model.mjb"))
    with np.load(Path(folder) / "log.npz") as data:
        t, qpos = data["t"], data["qpos"]
    keep = t <= duration + 1e-9
    peak, stop = [tree_memory_mb(os.getpid())], threading.Event()

    def sample():
        while not stop.wait(0.2):
            peak.append(tree_memory_mb(os.getpid()))

    sampler = threading.Thread(target=sample, daemon=True)
    if memory:
        sampler.start()
    start, cpu = time.perf_counter(), time.process_time()
    n = render.render_video(model, t[keep], qpos[keep], Path(path), workers=workers, **options)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    stop.set()
    if memory:
        sampler.join()
    return dict(frames=n, wall=wall, cpu_self=cpu, cpu_children=cpu_seconds(resource.RUSAGE_CHILDREN),
                memory_start_mb=peak[0], memory_peak_mb=max(peak))


def save_log(run, folder: Path) -> None:
    """The run's log and model in ``folder``, where a child process reads them."""
    folder.mkdir(parents=True, exist_ok=True)
    if not (folder / "log.npz").exists():
        np.savez(folder / "log.npz", t=run.t, qpos=run.qpos)
        mujoco.mj_saveModel(run.setup.model, str(folder / "model.mjb"), None)


def whole_video(run, options: dict, duration: float, workers: int, folder: Path, memory: bool = False) -> dict:
    """:func:`one_video` in a child process (a fresh interpreter, as a CLI run is); and the MP4's digest."""
    import json

    path = folder / f"video_{duration:g}s_{workers}.mp4"
    save_log(run, folder)
    job = json.dumps([str(folder), duration, workers, options, str(path), memory])
    done = subprocess.run([sys.executable, __file__, "--one", job], capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"render_video (workers={workers}) failed: {done.stderr.strip()}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["md5"] = hashlib.md5(path.read_bytes()).hexdigest()
    result["bytes"] = path.stat().st_size
    return result


OLD_VIDEO = """
import json, sys, time
from pathlib import Path
import numpy as np
import fuzzy_sm  # that commit's package: it chooses MuJoCo's GL backend before mujoco is imported
import mujoco
from fuzzy_sm import render
folder, options, path = json.loads(sys.argv[1])
model = mujoco.MjModel.from_binary_path(str(Path(folder) / "model.mjb"))
with np.load(Path(folder) / "log.npz") as data:
    t, qpos = data["t"], data["qpos"]
start = time.perf_counter()
n = render.render_video(model, t, qpos, Path(path), **options)
print(json.dumps({"frames": n, "wall": time.perf_counter() - start}))
"""


def video_at(revision: str, run, options: dict, folder: Path) -> dict:
    """The 30 s video drawn by this repository's package at ``revision``, in a fresh process: frames, wall."""
    import json

    save_log(run, folder)
    options = {key: value for key, value in options.items() if key != "quality"}  # that package had none
    package = folder / f"at_{revision}"
    package.mkdir()
    archive = subprocess.run(["git", "archive", revision, "fuzzy_sm"], cwd=Path(__file__).resolve().parents[1],
                             capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(package)], input=archive, check=True)
    env = dict(os.environ, PYTHONPATH=str(package))
    job = json.dumps([str(folder), options, str(folder / f"video_at_{revision}.mp4")])
    done = subprocess.run([sys.executable, "-c", OLD_VIDEO, job], capture_output=True, text=True, env=env,
                          cwd=str(folder))
    if done.returncode != 0:
        sys.exit(f"the video at {revision} failed: {done.stderr.strip()[-400:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def best(results: list[dict]) -> dict:
    return min(results, key=lambda r: r["wall"])


def qualities(run, options: dict, workers: int, repeat: int, folder: Path) -> dict[str, dict[str, float]]:
    """The 30 s video at each quality, alternating (the machine's load changes): medians of ``repeat``."""
    import statistics

    seen: dict[str, list[dict]] = {"fine": [], "fast": []}
    for _ in range(repeat):
        for quality, results in seen.items():
            results.append(whole_video(run, {**options, "quality": quality}, 30.0, workers, folder))
    return {quality: {key: statistics.median(r[key] for r in results)
                      for key in ("wall", "cpu_self", "cpu_children", "bytes", "frames")}
            for quality, results in seen.items()}


def overlap(options: dict, workers: int) -> tuple[float, float, float, float]:
    """``(simulation, video, one after the other, video while the next simulation runs)`` in seconds."""
    scenario = fuzzy_sm.load(SCENARIO)
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        first = fuzzy_sm.simulate(scenario)
        simulated = time.perf_counter() - start
        start = time.perf_counter()
        first.save_video(Path(folder) / "a.mp4")
        rendered = time.perf_counter() - start
        start = time.perf_counter()
        thread = threading.Thread(target=first.save_video, args=(Path(folder) / "b.mp4",))
        thread.start()
        fuzzy_sm.simulate(scenario)
        thread.join()
        together = time.perf_counter() - start
    return simulated, rendered, simulated + rendered, together


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=300, help="frames timed for the bare render and the stages")
    parser.add_argument("--workers", type=int, default=2, help="processes of the parallel video")
    parser.add_argument("--repeat", type=int, default=2, help="times each whole video is made (best wall kept)")
    parser.add_argument("--overlap", action="store_true", help="also time a video drawn during a simulation")
    parser.add_argument("--against", metavar="REV", help="also draw the 30 s video with the package at commit REV")
    parser.add_argument("--quality", choices=render.QUALITIES, default="fast",
                        help="the picture of today's video (default fast, the scenario default)")
    parser.add_argument("--qualities", action="store_true",
                        help="also time the 30 s video at each quality, alternating")
    parser.add_argument("--one", help=argparse.SUPPRESS)  # a child: one video, its figures as JSON
    args = parser.parse_args(argv)
    if args.one:
        import json

        print(json.dumps(one_video(*json.loads(args.one))))
        return 0
    print(f"MUJOCO_GL={os.environ.get('MUJOCO_GL')}, {render.video_workers()} workers by default, "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")
    run, options = the_run()
    options["quality"] = args.quality
    model = run.setup.model
    print(f"{SCENARIO}: {len(run.t)} samples, video {options['width']}x{options['height']} at {options['fps']} fps")

    bare, bare_cpu = bare_render(model, options, args.frames, quality=args.quality)
    print(f"\n1. bare Renderer.render() at quality {args.quality}: {1e3 * bare:.2f} ms per frame "
          f"({1e3 * bare_cpu:.2f} ms of CPU)")
    if args.quality != "fine":
        bare_cpu = bare_render(model, options, args.frames)[1]
        print(f"   at quality fine (the model's multisampling): {1e3 * bare_cpu:.2f} ms of CPU")
    samples = model.vis.quality.offsamples
    for label, changes in ((f"without multisampling (offsamples {samples} -> 0)", dict(samples=0)),
                           ("without the skybox", dict(skybox=False))):
        cpu = bare_render(model, options, args.frames, **changes)[1]
        print(f"   {label}: {1e3 * cpu:.2f} ms of CPU ({cpu / bare_cpu:.2f} of fine; changes the picture)")
    print("\n2. the serial path, per frame:")
    spent = stages(run, options, args.frames)
    for name, value in spent.items():
        print(f"   {name:36s} {1e3 * value:7.3f} ms")
    serial_frame = sum(v for k, v in spent.items() if not k.startswith(("overlay", "ffmpeg")))
    print(f"   {'a frame (wall, without the overlay)':36s} {1e3 * serial_frame:7.3f} ms  "
          f"= {serial_frame / bare:.2f}x the bare render")

    print(f"\n3. the whole 30 s video (render_video), best of {args.repeat}:")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        table = {workers: best([whole_video(run, options, 30.0, workers, folder) for _ in range(args.repeat)])
                 for workers in (1, args.workers)}
        memory = {(duration, workers): whole_video(run, options, duration, workers, folder, memory=True)
                  for duration in (10.0, 30.0) for workers in (1, args.workers)}
        then = (best([video_at(args.against, run, options, folder / f"then{i}") for i in range(args.repeat)])
                if args.against else None)
        by_quality = qualities(run, options, args.workers, args.repeat, folder) if args.qualities else None
    for workers, r in table.items():
        print(f"   workers={workers}: {r['frames']} frames in {r['wall']:6.2f} s "
              f"({1e3 * r['wall'] / r['frames']:.2f} ms per frame = {r['wall'] / r['frames'] / bare:.2f}x the bare "
              f"render); CPU here {r['cpu_self']:.1f} s (Mesa's threads included), children {r['cpu_children']:.1f} s"
              f" ({1e3 * (r['cpu_self'] + r['cpu_children']) / r['frames']:.1f} ms per frame in all)")
    for (duration, workers), r in memory.items():
        print(f"   memory (PSS) of the process tree, {duration:g} s video, workers={workers}: "
              f"{r['memory_start_mb']:.0f} MB at start, {r['memory_peak_mb']:.0f} MB at most")
    serial, parallel = table[1], table[args.workers]
    frame_ratio = parallel["wall"] / parallel["frames"] / bare
    print(f"\n   per-frame cost / bare render: {frame_ratio:.2f}x (goal <= {GOAL_FRAME_RATIO}x)")
    print(f"   30 s video, {args.workers} workers / serial: {parallel['wall']:.2f} s / {serial['wall']:.2f} s = "
          f"{parallel['wall'] / serial['wall']:.2f} (goal <= {GOAL_WALL_RATIO})")
    print(f"   same bytes as the serial path: {parallel['md5'] == serial['md5']}")
    growth = [memory[30.0, w]["memory_peak_mb"] - memory[10.0, w]["memory_peak_mb"] for w in (1, args.workers)]
    print(f"   peak memory, 30 s video minus 10 s video: {growth[0]:+.0f} MB serial, {growth[1]:+.0f} MB parallel "
          "(goal: flat)")
    if then is not None:
        print(f"\n5. the 30 s video as drawn at {args.against}: {then['frames']} frames in {then['wall']:.2f} s "
              f"({1e3 * then['wall'] / then['frames']:.2f} ms per frame = {then['wall'] / then['frames'] / bare:.2f}x "
              f"the bare render); today's {args.workers} workers / then: {parallel['wall']:.2f} s / "
              f"{then['wall']:.2f} s = {parallel['wall'] / then['wall']:.2f} (goal <= {GOAL_WALL_RATIO})")
    if by_quality is not None:
        print(f"\n6. the 30 s video by {args.workers} workers at each quality, median of {args.repeat} "
              f"(alternating; load average now {os.getloadavg()[0]:.2f}):")
        for quality, r in by_quality.items():
            print(f"   {quality}: {r['wall']:6.2f} s wall, CPU here {r['cpu_self']:.1f} s, children "
                  f"{r['cpu_children']:.1f} s ({1e3 * (r['cpu_self'] + r['cpu_children']) / r['frames']:.1f} ms "
                  f"per frame in all), {r['bytes'] / 1e3:.0f} kB")
        print(f"   fast / fine: {by_quality['fast']['wall'] / by_quality['fine']['wall']:.2f} of the wall time")
    if args.overlap:
        simulated, rendered, sequence, together = overlap(options, args.workers)
        print(f"\n4. simulation {simulated:.2f} s, video {rendered:.2f} s: one after the other {sequence:.2f} s, "
              f"the video during the next simulation {together:.2f} s ({together / sequence:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
