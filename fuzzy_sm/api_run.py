"""A simulated run in memory (:func:`fuzzy_sm.simulate`): its signals, metrics, plot, video and run folder."""

from __future__ import annotations

import dataclasses
from functools import cached_property
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import runner
from .errors import DependencyError, NoRendererError, VideoError
from .files import atomic_path
from .log import GROUPS, OPTIONAL_GROUPS, RunResult
from .scenario import Setup


class Group(NamedTuple):
    """One group of a run's log (:meth:`Run.groups`): its column names and its values, one row per sample."""

    #: The columns, in order (``("t",)`` for the time).
    names: tuple[str, ...]
    #: float64, ``(n,)`` for ``t``, else ``(n, len(names))``.
    values: np.ndarray


class Run:
    """One closed-loop run, its log in memory.

    Arrays are float64 with one row per control instant, ``n`` rows (fewer than
    the duration's when the run stopped early). Column names are in the
    ``*_names`` attributes, and every named signal is ``run[name]``.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time [s].
    x : ndarray, shape (n, n_states)
        The paper's state, columns ``state_names`` (``x1``, ``x2``, ...).
    u : ndarray, shape (n, n_inputs)
        The control, columns ``input_names``.
    reference : ndarray, shape (n, n_references)
        The references, columns ``reference_names`` (``r1``, ...).
    disturbance : ndarray, shape (n, n_disturbances)
        Disturbance and parameter signals, columns ``disturbance_names``.
    signals : ndarray, shape (n, n_signals)
        The controller's own signals (surfaces, estimates), columns ``signal_names``.
    qpos : ndarray, shape (n, nq)
        MuJoCo's joint positions (what the video shows).
    names : tuple of str
        Every named column, in the order of ``trajectory.csv`` (``t`` first).
    status : {"ok", "diverged", "invalid", "interrupted"}
        How it ended; ``message`` says why it stopped, ``stopped_at`` when.
    engine : dict
        Which form of the closed loop ran it, as ``run.json`` records it:
        ``{"path": "compiled" | "interpreted", "reason": one line, or None when compiled}``
        (docs/engine.md, "Which path a run took").
    metrics : dict
        The document of ``metrics.json`` (:func:`fuzzy_sm.runner.metrics_document`).
    log : fuzzy_sm.log.Log
        The log itself.
    scenario : fuzzy_sm.api.Scenario
        What ran.
    setup : fuzzy_sm.scenario.Setup
        The built plant, controller and closed loop (internal).
    """

    def __init__(self, setup: Setup, result: RunResult, scenario=None):
        self.setup, self.result = setup, result
        self._scenario = scenario  # the fuzzy_sm.Scenario it ran (given by simulate)

    # --- the log ---------------------------------------------------------------
    log = property(lambda self: self.result.log)
    t = property(lambda self: self.log.t)
    x = property(lambda self: self.log.x)
    u = property(lambda self: self.log.u)
    reference = property(lambda self: self.log.reference)
    disturbance = property(lambda self: self.log.disturbance)
    signals = property(lambda self: self.log.signals)
    qpos = property(lambda self: self.log.qpos)
    state_names = property(lambda self: self.log.state_names)
    input_names = property(lambda self: self.log.input_names)
    reference_names = property(lambda self: self.log.reference_names)
    disturbance_names = property(lambda self: self.log.disturbance_names)
    signal_names = property(lambda self: self.log.signal_names)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.log.layout.trajectory_names())

    def __getitem__(self, name: str) -> np.ndarray:
        """One named column, shape ``(n,)``: ``run["x1"]``, ``run["u"]``, ``run["S"]``, ``run["t"]``.

        Raises
        ------
        KeyError
            No column of that name; the message lists the names.
        """
        if name not in self.log:
            raise KeyError(f"{name!r}: no such signal in this run; expected one of: {', '.join(self.names)}")
        return self.log[name]

    def __contains__(self, name: str) -> bool:
        return name in self.log

    def __len__(self) -> int:
        return len(self.log)

    def groups(self) -> dict[str, Group]:
        """Every group of the log (the table of :mod:`fuzzy_sm.log`): ``{group: Group(names, values)}``.

        The groups of ``log.npz``, in its order: ``t``, ``x`` (``state_names``),
        ``reference``, ``u``, ``disturbance``, ``signals``, ``qpos`` (``qpos0``, ... in MuJoCo's
        order), and, where the scenario has them, ``x_seen`` (``sensors:``) and ``u_applied``
        (``actuators:``). ``run.groups()["x"].values[:, 0]`` is ``run["x1"]``.
        """
        layout = self.log.layout
        names = {"t": ("t",), "x": layout.state_names, "reference": layout.reference_names,
                 "u": layout.input_names, "disturbance": layout.disturbance_names, "signals": layout.signal_names,
                 "qpos": tuple(f"qpos{i}" for i in range(layout.nq)), "x_seen": layout.seen_names(),
                 "u_applied": layout.applied_names()}
        return {group: Group(tuple(names[group]), getattr(self.log, group)) for group in GROUPS
                if group not in OPTIONAL_GROUPS or names[group]}

    def to_pandas(self):
        """The log as a :class:`pandas.DataFrame` indexed by time ``t`` [s], one column per named signal.

        The columns of ``trajectory.csv`` after ``t`` (:attr:`names`): states, inputs, references,
        disturbances, the controller's signals (and ``<state>_seen``, ``<input>_applied`` where the
        scenario has them); ``qpos`` is in :meth:`groups`. The values are the log's float64, copied.

        Raises
        ------
        fuzzy_sm.errors.DependencyError
            pandas is not installed: ``pip install 'fuzzy-sm[pandas]'``.
        """
        try:
            import pandas
        except ImportError:
            raise DependencyError("Run.to_pandas needs pandas, which is not installed: "
                                  "pip install 'fuzzy-sm[pandas]' (an optional extra)") from None
        names, values = self.log.columns()
        index = pandas.Index(values[:, 0].copy(), name="t")
        return pandas.DataFrame(values[:, 1:].copy(), index=index, columns=names[1:])

    # --- how it ended ------------------------------------------------------------
    status = property(lambda self: self.result.status)
    message = property(lambda self: self.result.message)
    stopped_at = property(lambda self: self.result.stopped_at)
    diverged_at = property(lambda self: self.result.diverged_at)
    wall_time = property(lambda self: self.result.wall_time)

    @property
    def engine(self) -> dict:
        """``{"path": "compiled" | "interpreted", "reason": ...}``: the form of the loop that ran it (a copy)."""
        return dict(self.result.engine or {"path": None, "reason": None})

    @property
    def scenario(self):
        """The :class:`fuzzy_sm.Scenario` that ran."""
        return self._scenario

    @cached_property
    def metrics(self) -> dict:
        return runner.metrics_document(self.setup, self.result)

    def __repr__(self) -> str:
        return f"<fuzzy_sm.Run {self.setup.scenario.name!r}: {self.status}, {len(self)} samples>"

    # --- pictures ----------------------------------------------------------------
    def plot(self):
        """The figure of ``plot.png``: outputs against references, the controller's signals, the control.

        Returns
        -------
        matplotlib.figure.Figure
            A pyplot figure: ``fig.savefig(...)``, ``plt.show()``, then ``plt.close(fig)``.
        """
        from .plots import run_figure

        return run_figure(self.result, self.setup.plant, self.setup.controller,
                          f"{self.setup.scenario.name}: {self.setup.controller.title}")

    def phase_plot(self):
        """The figure of ``phase.png`` (rate error against error of each tracked output); a pyplot figure."""
        from .plots import phase_figure

        return phase_figure(self.result, self.setup.plant, self.setup.scenario.name)

    def _video_options(self, fps, width, height, quality) -> dict:
        cfg = self.setup.scenario.config.outputs.video
        return dict(fps=fps or cfg.fps, width=width or cfg.width, height=height or cfg.height,
                    camera=self.setup.camera, quality=quality or cfg.quality)

    def video(self, fps: int | None = None, width: int | None = None, height: int | None = None,
              workers: int | None = None, quality: str | None = None) -> np.ndarray:
        """The run rendered offscreen, for ``mediapy.show_video(frames, fps=...)``.

        Parameters
        ----------
        fps, width, height : int, optional
            Default: the scenario's ``outputs.video``.
        workers : int, optional
            Processes drawing the frames (default ``FUZZY_SM_VIDEO_WORKERS``, else
            ``min(2, CPUs)``; 1 draws them here); the frames are the same
            (docs/performance.md, "Video").
        quality : {"fast", "fine"}, optional
            Default: the scenario's ``outputs.video.quality`` (``fast``); ``fine`` draws with the
            model's multisampling (docs/performance.md, "The default video").

        Returns
        -------
        ndarray of uint8, shape (frames, height, width, 3)
            One frame per ``1/fps`` s of simulated time (the sample at or before it).

        Raises
        ------
        fuzzy_sm.errors.VideoError
            No OpenGL backend renders here (``fuzzy-sm doctor`` says which would).
        fuzzy_sm.errors.InputError
            ``workers`` (or ``FUZZY_SM_VIDEO_WORKERS``) is not a whole number >= 1.
        """
        from .render import render_frames_anywhere

        options = self._video_options(fps, width, height, quality)
        if not len(self):
            return np.zeros((0, options["height"], options["width"], 3), dtype=np.uint8)
        frames, _ = render_frames_anywhere(self.setup.model, self.t, self.qpos, workers=workers, **options)
        return frames

    def save_video(self, path: str | Path, fps: int | None = None, width: int | None = None,
                   height: int | None = None, workers: int | None = None, quality: str | None = None) -> Path:
        """Write the video as an MP4 at ``path`` (written under a temporary name, then renamed).

        ``fps``, ``width``, ``height``, ``workers`` and ``quality`` as in :meth:`video`.

        Returns
        -------
        pathlib.Path

        Raises
        ------
        fuzzy_sm.errors.VideoError
            No OpenGL backend renders here, or no ffmpeg encodes.
        fuzzy_sm.errors.InputError
            ``workers`` (or ``FUZZY_SM_VIDEO_WORKERS``) is not a whole number >= 1.
        fuzzy_sm.errors.MachineError
            ``path`` cannot be written.
        """
        from .render import render_video_anywhere

        path = Path(path)
        with atomic_path(path) as temporary:
            render_video_anywhere(self.setup.model, self.t, self.qpos, temporary, workers=workers,
                                  **self._video_options(fps, width, height, quality))
        return path

    # --- the run folder ------------------------------------------------------------
    def save(self, folder: str | Path | None = None, video: bool = False, force: bool = False) -> dict[str, Path]:
        """Write the files ``fuzzy-sm run`` writes (docs/outputs.md, "Outputs"), ``run.json`` last.

        Parameters
        ----------
        folder : str or pathlib.Path, optional
            Default ``runs/<name>/``. Checked first: it must be writable and hold no
            other scenario's run (unless ``force``, which removes only that run's files).
        video : bool
            Also render ``video.mp4`` (when the scenario's video is enabled).
        force : bool
            Replace another scenario's run in ``folder``.

        Returns
        -------
        dict of str to pathlib.Path
            Each kind written (``metrics``, ``trajectory``, ``plot``, ``phase``,
            ``video``, ``log``, ``scenario``) and its path.

        Raises
        ------
        fuzzy_sm.errors.InputError
            ``folder`` holds another scenario's run and ``force`` is false.
        fuzzy_sm.errors.VideoError
            The video could not be made; every other file, ``run.json`` included, is written.
            :class:`~fuzzy_sm.errors.NoRendererError` (a ``VideoError``) when no OpenGL
            backend renders on this machine.
        fuzzy_sm.errors.MachineError
            ``folder`` cannot be written.
        """
        from .locks import folder_lock

        folder = Path(folder) if folder is not None else Path("runs") / self.setup.scenario.name
        with folder_lock(folder, "fuzzy_sm save " + self.setup.scenario.name):  # one writer per folder
            out_dir = runner.start_folder(self.setup, folder, force)
            # A copy: writing may swap a streamed log for the file written, and this run keeps its own.
            outputs = runner.write_outputs(self.setup, dataclasses.replace(self.result), out_dir, video=video,
                                           metrics=self.metrics)
        if outputs.video_error:
            error = NoRendererError if outputs.no_renderer else VideoError
            raise error(f"{out_dir / 'video.mp4'}: {outputs.video_error}")
        return dict(outputs.files)


__all__ = ["Group", "Run"]
