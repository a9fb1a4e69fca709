"""A video's frames drawn by worker processes, one renderer each, and handed over in order.

Frame ``k`` is drawn by worker ``k mod W`` (docs/performance.md, "Video"). Each worker
is a fresh interpreter (``MUJOCO_GL`` is in its environment before it imports MuJoCo)
that loads :mod:`fuzzy_sm.render.frames` by file path, reads the frame source's spec
from a temporary file, and writes its frames raw to its stdout pipe; the parent reads
them round-robin into one buffer and hands each to ``sink`` (the ffmpeg writer, or an
array). A pipe holds about one frame, so each worker is at most one or two frames
ahead: memory does not grow with the video's length.

POSIX only (the pipes are waited on with ``select``); elsewhere a video is drawn in
its caller's process. A worker that fails ends the video with one line naming it and its reason; a worker
that stays silent for :data:`STALL_SECONDS` is ended too. Ctrl-C (or any error) in the
parent kills every worker before the exception goes on.
"""

from __future__ import annotations

import os
import pickle
import select
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from . import frames as frame_sources

#: Seconds without a frame from the worker whose turn it is before the video is given up.
STALL_SECONDS = 300.0
#: A fresh interpreter that runs :func:`fuzzy_sm.render.frames.worker_main` without importing ``fuzzy_sm``.
_BOOT = ("import importlib.util as u, sys\n"
         "spec = u.spec_from_file_location('fuzzy_sm_render_worker', sys.argv[1])\n"
         "module = u.module_from_spec(spec)\n"
         "spec.loader.exec_module(module)\n"
         "sys.exit(module.worker_main(sys.argv[2], int(sys.argv[3]), int(sys.argv[4])))\n")


class WorkerError(Exception):
    """A render worker failed; ``no_context`` when it could not create an OpenGL context."""

    def __init__(self, message: str, no_context: bool = False):
        super().__init__(message)
        self.no_context = no_context


def worker_environment() -> dict[str, str]:
    """This process's environment for a worker: its ``MUJOCO_GL``, and Mesa's CPU renderer on one thread.

    ``LP_NUM_THREADS=1`` (unless set already): the workers share the cores between
    them instead of each spreading over all of them.
    """
    env = dict(os.environ)
    env.setdefault("LP_NUM_THREADS", "1")
    return env


def stream(source, workers: int, sink: Callable[[int, np.ndarray], None]) -> int:
    """Draw every frame of ``source`` (a :mod:`~fuzzy_sm.render.frames` source) in ``workers`` processes.

    ``sink(k, frame)`` receives the frames in order, ``frame`` uint8 ``source.shape``
    (the same buffer each time: copy what is kept). Returns the number of frames.
    Raises :class:`WorkerError` when a worker fails.
    """
    n_frames = len(source)
    workers = max(1, min(workers, n_frames))
    frame = np.empty(source.shape, dtype=np.uint8)
    with tempfile.TemporaryDirectory(prefix="fuzzy_sm_video_") as folder:
        spec_file = Path(folder) / "frames.pkl"
        with open(spec_file, "wb") as stream_:
            pickle.dump(source.spec(), stream_, protocol=pickle.HIGHEST_PROTOCOL)
        processes, logs = [], []
        try:
            for index in range(workers):
                logs.append(open(Path(folder) / f"worker_{index}.err", "w+b"))  # noqa: SIM115 (closed below)
                processes.append(subprocess.Popen(
                    [sys.executable, "-c", _BOOT, frame_sources.__file__, str(spec_file), str(index), str(workers)],
                    stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=logs[-1], bufsize=0,
                    env=worker_environment(), cwd=folder))  # a MUJOCO_LOG.TXT of MuJoCo's lands here, not in yours
                _widen_pipe(processes[-1].stdout.fileno(), frame.nbytes)
            view = memoryview(frame).cast("B")
            for k in range(n_frames):
                index = k % workers
                _read_frame(processes[index], view, lambda stalled: _failure(index, processes[index], logs[index],
                                                                             stalled))
                sink(k, frame)
            for index, process in enumerate(processes):
                if process.wait(timeout=STALL_SECONDS) != 0:
                    raise _failure(index, process, logs[index])
        finally:
            for process in processes:
                if process.poll() is None:
                    process.kill()
                process.wait()
                process.stdout.close()
            for log in logs:
                log.close()
    return n_frames


def _widen_pipe(fd: int, size: int) -> None:
    """Let the pipe hold a whole frame where Linux allows it (its default is 64 KiB; never made smaller)."""
    try:
        import fcntl

        limit = int(Path("/proc/sys/fs/pipe-max-size").read_text())
        if size > fcntl.fcntl(fd, fcntl.F_GETPIPE_SZ):
            fcntl.fcntl(fd, fcntl.F_SETPIPE_SZ, min(size, limit))
    except (ImportError, OSError, ValueError, AttributeError):  # not Linux, or not allowed: the default pipe works too
        pass


def _read_frame(process: subprocess.Popen, view: memoryview, failure: Callable[[bool], WorkerError]) -> None:
    """Fill ``view`` from ``process``'s stdout; ``failure(stalled)`` is raised if it ends or stalls first."""
    got, stdout = 0, process.stdout
    while got < len(view):
        ready, _, _ = select.select([stdout], [], [], STALL_SECONDS)
        if not ready:
            process.kill()
            raise failure(True)
        count = stdout.readinto(view[got:])
        if not count:
            raise failure(False)
        got += count


def _failure(index: int, process: subprocess.Popen, log, stalled: bool = False) -> WorkerError:
    """The one-line error of worker ``index``: its last line on stderr, or how it ended."""
    if stalled:
        return WorkerError(f"video worker {index + 1} failed: no frame in {STALL_SECONDS:g} s")
    try:
        status = process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        status = process.wait()
    log.flush()
    log.seek(0)
    lines = log.read().decode(errors="replace").strip().splitlines()
    if status == frame_sources.NO_CONTEXT_STATUS and lines:
        return WorkerError(lines[-1], no_context=True)
    if status is not None and status < 0:
        reason = f"killed by signal {-status}"
    elif lines:
        reason = lines[-1]
    else:
        reason = f"exit status {status}" if status else "stopped before its last frame"
    return WorkerError(f"video worker {index + 1} failed: {reason}")
