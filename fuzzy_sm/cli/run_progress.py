"""Progress of one ``fuzzy-sm run``: its phases, each with its duration (docs/cli.md, "Progress").

A run goes through phases: ``loading`` (the scenario read and built, the folder
checked), ``compiling`` (the closed loop, on a first run on this machine only),
``simulating``, ``metrics``, ``trajectory``, ``plot``, ``video`` and ``writing``
(``log.npz`` and ``run.json``). The runner and the engine say when each begins
(:meth:`RunProgress.stage`, :meth:`RunProgress.phase`); the closed loop reports the
fraction simulated (:meth:`RunProgress.__call__`) and the video its frames
(:meth:`RunProgress.frames`).

Piped (stderr not a terminal), each phase prints one line with its duration when it
ends (once the run has taken a second: a shorter one says only its summary), and a background thread prints a line every interval while one runs (for the
simulation its rate and ETA, for the video the frames done and the ETA). On a
terminal a rich live display shows the current phase, once the run has taken longer
than :data:`~fuzzy_sm.cli.progress.DELAY`. Either way :meth:`RunProgress.finish`
prints one line with every phase's duration. ``--quiet`` shows none of it.
"""

from __future__ import annotations

import math
import threading
import time

from . import progress as _progress
from .progress import DELAY, _say, clock, interval, quiet_by_environment

#: How each phase is named in the summary line and while it runs.
LABELS = {"loading": "loading", "compiling": "compiling the closed loop", "simulating": "simulating",
          "metrics": "computing the metrics", "trajectory": "writing trajectory.csv", "plot": "writing the plot",
          "video": "writing the video", "writing": "writing log.npz and run.json"}
#: What the line said when a phase ends begins with (then ``in <seconds>``), for the phases without a detail.
DONE = {"loading": "loaded", "metrics": "metrics computed", "trajectory": "trajectory written",
        "plot": "plot written", "writing": "log and run.json written"}
#: Seconds between two updates of the live display by the video's frames (rich redraws on its own clock).
FRAME_UPDATE = 0.1


def seconds(value: float) -> str:
    """``0.834`` -> ``"0.83 s"``, ``12.04`` -> ``"12.0 s"``, ``75.2`` -> ``"1:15"``."""
    if value >= 60:
        return clock(value)
    return f"{value:.2f} s" if value < 1 else f"{value:.1f} s"


class RunProgress:
    """The phases of one run (see the module docstring).

    Parameters
    ----------
    description : str
        e.g. ``"simulating cartpole_hfsmc"``: what the simulation's lines begin with.
    duration : float
        The run's simulated duration [s].
    quiet : bool
        Show nothing.
    name : str, optional
        What the other lines begin with (default ``description``), e.g. the scenario's name.
    started : float, optional
        ``time.perf_counter()`` when the command began (the loading phase counts from there).
    """

    def __init__(self, description: str, duration: float, quiet: bool = False, name: str | None = None,
                 started: float | None = None):
        self.description, self.duration = description, float(duration)
        self.name = name or description
        self.quiet = quiet or quiet_by_environment()
        self.started = time.perf_counter() if started is None else started
        self.terminal = _progress.stderr_is_terminal()
        self.every = None if self.quiet or self.terminal else interval()
        self.first = None  # (wall clock, fraction) of the first report: the rate counts from there
        self.fraction = 0.0
        self.frame_count = self.frame_total = 0
        self.current, self.since = "loading", self.started
        self.compile_note = ""
        self.durations: list[tuple[str, float]] = []
        self.progress = self.task = None
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._shown_at = 0.0
        self._thread = None
        if not self.quiet:
            self._thread = threading.Thread(target=self._tick, name="fuzzy-sm run progress", daemon=True)
            self._thread.start()

    # --- what the run tells ------------------------------------------------------------
    def __call__(self, fraction: float) -> None:
        """The closed loop has simulated ``fraction`` (0..1) of the run."""
        if self.quiet:
            return
        now = time.perf_counter()
        with self._lock:
            if self.current not in ("simulating", "compiling"):
                self._begin("simulating", now)
            if self.first is None:
                self.first = (now, fraction)
            self.fraction = max(self.fraction, fraction)
            if self.progress is not None:
                self.progress.update(self.task, completed=fraction)

    def phase(self, text: str | None) -> None:
        """The engine is doing ``text`` before the first period (compiling the closed loop), or is done (None).

        Said at once, delay or not: it is what a first run spends its tens of seconds on.
        """
        if self.quiet:
            return
        with self._lock:
            if text is None:
                if self.current == "compiling":
                    self._begin("simulating", time.perf_counter())
                return
            self.compile_note = text.removeprefix(LABELS["compiling"]).strip()
            if self.current == "simulating" and self.first is None:
                self.current = "compiling"  # nothing simulated yet: the time since the stage began is the compile's
                if self.progress is not None:
                    self._show(text)
            else:
                self._begin("compiling", time.perf_counter(), label=text)
            if self.every is not None:
                _say(f"{self.description}: {text}")
            elif self.progress is None:
                self._start_bar()

    def stage(self, name: str) -> None:
        """Phase ``name`` (a key of :data:`LABELS`) begins; the one before it ends."""
        if not self.quiet:
            with self._lock:
                self._begin(name, time.perf_counter())

    def frames(self, done: int, total: int) -> None:
        """The video has ``done`` of its ``total`` frames (called by its drawing loop, once a frame)."""
        if self.quiet:
            return
        now = time.perf_counter()
        self.frame_count, self.frame_total = done, total
        if self.progress is not None and (now - self._shown_at >= FRAME_UPDATE or done == total):
            self._shown_at = now
            with self._lock:
                if self.current == "video":
                    self.progress.update(self.task, total=total, completed=done)

    def finish(self) -> None:
        """The last phase ends; one line with every phase's duration (before the run's summary table)."""
        if self.quiet:
            return
        with self._lock:
            self._begin(None, time.perf_counter())
            self._stop_display()
            _say(self.summary())

    def close(self) -> None:
        """Stop the ticker and the live display (nothing more is said)."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()
        with self._lock:
            self._stop_display()

    # --- what is said ------------------------------------------------------------------
    def summary(self) -> str:
        """``cartpole_hfsmc: loading 0.91 s, simulating 2.1 s, plot 0.80 s, video 12.0 s, ...; total 16.2 s``."""
        parts = ", ".join(f"{key} {seconds(value)}" for key, value in self.durations)
        total = sum(value for _, value in self.durations)
        return f"{self.name}: {parts}; total {seconds(total)}"

    def line(self, fraction: float, now: float) -> str:
        """``simulating x: 12.0 of 30 s simulated (4.07 simulated s per s), elapsed 0:03, eta 0:04``.

        The rate counts from the first report (the simulation's start, after the scenario was built).
        """
        simulated = fraction * self.duration
        since, at = self.first if self.first is not None else (self.started, 0.0)
        rate = (fraction - at) * self.duration / (now - since) if now > since else math.nan
        eta = (self.duration - simulated) / rate if rate > 0 else math.nan
        rate_text = f"{rate:.3g} simulated s per s" if rate > 0 else "rate not known yet"
        return (f"{self.description}: {simulated:.1f} of {self.duration:g} s simulated ({rate_text}), "
                f"elapsed {clock(now - self.started)}, eta {clock(eta)}")

    def frames_line(self, now: float) -> str:
        """``x: video: 120 of 900 frames (10.0 frames/s), elapsed 0:12, eta 1:18``."""
        done, total, spent = self.frame_count, self.frame_total, now - self.since
        rate = done / spent if spent > 0 and done else math.nan
        eta = (total - done) / rate if rate > 0 else math.nan
        rate_text = f"{rate:.3g} frames/s" if rate > 0 else "rate not known yet"
        if not total:  # the renderer (an OpenGL context, or worker processes) is starting
            return f"{self.name}: video: starting the renderer, elapsed {clock(spent)}"
        return f"{self.name}: video: {done} of {total} frames ({rate_text}), elapsed {clock(spent)}, eta {clock(eta)}"

    def _ended(self, key: str, spent: float) -> str:
        """The line said when phase ``key`` ends after ``spent`` seconds."""
        if key == "compiling":
            note = f" ({self.compile_note.strip('()')})" if self.compile_note else ""
            return f"{self.name}: compiled the closed loop in {seconds(spent)}{note}"
        if key == "simulating":
            simulated = self.fraction * self.duration
            rate = f" ({simulated / spent:.3g} s/s)" if spent > 0 else ""
            return f"{self.name}: simulated {simulated:g} s in {seconds(spent)}{rate}"
        if key == "video":
            return f"{self.name}: video: {self.frame_count} frames in {seconds(spent)}"
        return f"{self.name}: {DONE.get(key, key)} in {seconds(spent)}"

    def _begin(self, key: str | None, now: float, label: str | None = None) -> None:
        """Phase ``key`` (None: none) begins at ``now``; the current one ends, and says so when piped."""
        if self.current is not None:
            spent = now - self.since
            if self.durations and self.durations[-1][0] == self.current:  # simulating, resumed after compiling
                self.durations[-1] = (self.current, self.durations[-1][1] + spent)
            else:
                self.durations.append((self.current, spent))
            if self.every is not None and now - self.started >= min(DELAY, self.every):  # a run done in
                _say(self._ended(self.current, spent))  # under a second says nothing but its summary line
        self.current, self.since = key, now
        if key == "video":
            self.frame_count = self.frame_total = 0
        if self.progress is not None and key is not None:
            self._show(label)

    # --- the display and the ticker ----------------------------------------------------
    def _tick(self) -> None:
        """Piped: a line every interval for the current phase. On a terminal: the live display after the delay."""
        wait = min(DELAY, self.every) if self.every is not None else min(DELAY, 0.2)
        while not self._stop.wait(wait):
            now = time.perf_counter()
            with self._lock:
                if self.current is None:
                    continue
                if self.every is None:
                    if self.progress is None and now - self.started >= DELAY:
                        self._start_bar()
                    wait = 0.2
                    continue
                _say(self._tick_line(now))
                wait = self.every

    def _tick_line(self, now: float) -> str:
        if self.current == "simulating":
            return self.line(self.fraction, now)
        if self.current == "video":
            return self.frames_line(now)
        label = LABELS.get(self.current, self.current)
        if self.current == "compiling" and self.compile_note:
            label = f"{label} {self.compile_note}"
        return f"{self.name}: {label}, elapsed {clock(now - self.since)}"

    def _start_bar(self) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        self.progress = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                                 TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                                 console=Console(stderr=True, highlight=False), transient=True)
        self.progress.start()
        self._show()

    def _show(self, label: str | None = None) -> None:
        """The live display's task for the current phase: a bar of the fraction, of the frames, or a pulse."""
        if self.task is not None:
            self.progress.remove_task(self.task)
        key = self.current
        label = label or (f"{LABELS['compiling']} {self.compile_note}".strip() if key == "compiling" else
                          LABELS.get(key, key))
        description = self.description if key == "simulating" else f"{self.name}: {label}"
        total, completed = {"simulating": (1.0, self.fraction),
                            "video": (self.frame_total or None, self.frame_count)}.get(key, (None, 0))
        self.task = self.progress.add_task(description, total=total, completed=completed)

    def _stop_display(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = self.task = None
