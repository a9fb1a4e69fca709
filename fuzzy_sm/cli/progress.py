"""Progress of long commands: a rich bar on a terminal, plain lines on stderr anywhere else.

On a terminal (stderr is a tty) a rich bar appears once the work has taken
longer than :data:`DELAY` seconds. Piped or redirected (CI logs, ``| tee``), a
bar would print nothing until the end, so a plain line goes to stderr instead,
first after the same delay and then every :data:`INTERVAL` seconds: for a run the
simulated time, its rate and the ETA, for a batch the runs done, their rate and
the ETA. ``--quiet``, or the environment variable ``FUZZY_SM_QUIET=1``, turns
both off (the test suite sets it: its checks read stderr's one-line errors). The
interval can be changed with ``FUZZY_SM_PROGRESS_INTERVAL`` (seconds; the first
line then comes after the shorter of the delay and the interval), which the tests
of this module use to see several lines from a short run.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time

from ..errors import InputError

#: Seconds of work before any progress is shown (bar or line).
DELAY = 1.0
#: Seconds between two plain progress lines off a terminal.
INTERVAL = 5.0
#: Environment variable that overrides :data:`INTERVAL` (a positive number of seconds).
INTERVAL_VARIABLE = "FUZZY_SM_PROGRESS_INTERVAL"
#: Environment variable that, set to anything but ``""`` or ``"0"``, is ``--quiet`` for every command.
QUIET_VARIABLE = "FUZZY_SM_QUIET"


def quiet_by_environment() -> bool:
    return os.environ.get(QUIET_VARIABLE, "") not in ("", "0")


def interval() -> float:
    """Seconds between plain lines: :data:`INTERVAL`, or ``FUZZY_SM_PROGRESS_INTERVAL`` when set.

    Raises :class:`~fuzzy_sm.errors.InputError` (one line) when the variable is not a positive number.
    """
    text = os.environ.get(INTERVAL_VARIABLE)
    if text is None:
        return INTERVAL
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{INTERVAL_VARIABLE}: expected a positive number of seconds, got {text!r}")
    return value


def stderr_is_terminal() -> bool:
    return sys.stderr is not None and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()


def clock(seconds: float) -> str:
    """``75.2`` -> ``"1:15"``; ``3725`` -> ``"1:02:05"``; non-finite -> ``"?"``."""
    if not math.isfinite(seconds) or seconds < 0:
        return "?"
    minutes, secs = divmod(int(round(seconds)), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


#: Held while a line is written. A worker pool forks this process while the ticker thread may be
#: printing: a fork waits for the line to be out, so no child starts with stderr's lock held.
_SAYING = threading.Lock()
os.register_at_fork(before=_SAYING.acquire, after_in_parent=_SAYING.release, after_in_child=_SAYING.release)


def _say(line: str) -> None:
    with _SAYING:
        print(line, file=sys.stderr, flush=True)


class _Plain:
    """When the next plain line is due: after the first delay, then every interval."""

    def __init__(self, started: float):
        self.every = interval()
        self.next_at = started + min(DELAY, self.every)

    def due(self, now: float) -> bool:
        if now < self.next_at:
            return False
        self.next_at = now + self.every
        return True


class RunProgress:
    """Progress of one run, fed ``fraction`` (0..1) by the closed loop about 100 times.

    Parameters
    ----------
    description : str
        e.g. ``"simulating cartpole_hfsmc"``.
    duration : float
        The run's simulated duration [s], for the plain lines.
    quiet : bool
        Show nothing.
    """

    def __init__(self, description: str, duration: float, quiet: bool = False):
        self.description, self.duration = description, float(duration)
        self.quiet = quiet or quiet_by_environment()
        self.started = time.perf_counter()
        self.terminal = stderr_is_terminal()
        self.plain = None if self.quiet or self.terminal else _Plain(self.started)
        self.progress = None
        self.task = None
        self.first = None  # (wall clock, fraction) of the first report: the rate counts from there

    def __call__(self, fraction: float) -> None:
        if self.quiet:
            return
        now = time.perf_counter()
        if self.first is None:
            self.first = (now, fraction)
        if self.plain is not None:
            if self.plain.due(now):
                _say(self.line(fraction, now))
            return
        if self.progress is None:
            if now - self.started < DELAY:
                return
            self._start_bar()
        self.progress.update(self.task, completed=fraction)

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

    def _start_bar(self) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        self.progress = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                                 TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                                 console=Console(stderr=True, highlight=False), transient=True)
        self.progress.start()
        self.task = self.progress.add_task(self.description, total=1.0)

    def phase(self, text: str | None) -> None:
        """Before the first period the engine is doing ``text`` (compiling the closed loop), or is done (None).

        Said at once, delay or not: it is what a first run spends its tens of seconds on.
        """
        if self.quiet:
            return
        if text is None:
            if self.progress is not None:
                self.progress.update(self.task, description=self.description)
            return
        if self.plain is not None:
            _say(f"{self.description}: {text}")
            return
        if self.progress is None:
            self._start_bar()
        self.progress.update(self.task, description=f"{self.description}: {text}")

    def stage(self, name: str) -> None:
        """The simulation is over and ``name`` (``"plot"``, ``"video"``) is being written."""
        if self.quiet:
            return
        if self.progress is not None:
            self.progress.update(self.task, description=f"{self.description}: {name}")
        elif self.plain is not None and time.perf_counter() - self.started >= min(DELAY, self.plain.every):
            _say(f"{self.description}: writing the {name}")

    def close(self) -> None:
        if self.progress is not None:
            self.progress.stop()


class BatchProgress:
    """Progress of many runs: a bar on a terminal, or a line every interval from a background thread.

    Use as a context manager; :meth:`advance` as each run finishes, :meth:`print`
    for a result line (it goes to stdout, above the bar when both share the terminal).

    Parameters
    ----------
    console : rich.console.Console
        stdout's console (result lines).
    description : str
        e.g. ``"compare"``, ``"paper 000"``.
    total : int
        Runs to do.
    quiet : bool
        Show no progress (result lines are still printed).
    """

    def __init__(self, console, description: str, total: int, quiet: bool = False, done: int = 0):
        self.console, self.description, self.total = console, description, total
        self.quiet = quiet or quiet_by_environment()
        self.done = self.first_done = done
        self.terminal = stderr_is_terminal()
        self.bar = self.task = None
        self.every = None if self.quiet or self.terminal else interval()
        self._stop = threading.Event()
        self._thread = None
        self.started = time.perf_counter()

    def __enter__(self) -> BatchProgress:
        self.started = time.perf_counter()
        if self.quiet:
            return self
        if self.terminal:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                                console=Console(stderr=True, highlight=False))
            self.bar.start()
            self.task = self.bar.add_task(self.description, total=self.total, completed=self.done)
        else:
            self._thread = threading.Thread(target=self._tick, name="fuzzy-sm progress", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self.bar is not None:
            self.bar.stop()

    def _tick(self) -> None:
        wait = min(DELAY, self.every)
        while not self._stop.wait(wait):
            _say(self.line(time.perf_counter() - self.started))
            wait = self.every

    def line(self, elapsed: float) -> str:
        """``compare: 3 of 8 runs done (1.2 runs/min), elapsed 2:30, eta 4:10``."""
        if self.done >= self.total:
            return f"{self.description}: all {self.total} runs done, writing the results, elapsed {clock(elapsed)}"
        new = self.done - self.first_done
        rate = new / elapsed if elapsed > 0 else math.nan
        eta = (self.total - self.done) / rate if rate > 0 else math.nan
        rate_text = f"{60 * rate:.3g} runs/min" if rate > 0 else "rate not known yet"
        return (f"{self.description}: {self.done} of {self.total} runs done ({rate_text}), "
                f"elapsed {clock(elapsed)}, eta {clock(eta)}")

    def advance(self, done: int | None = None, reused: bool = False) -> None:
        """One more run finished (``reused``: found finished on disk, not counted in the rate), or ``done`` in all."""
        self.done = self.done + 1 if done is None else done
        if reused:
            self.first_done += 1
        if self.bar is not None:
            self.bar.update(self.task, completed=self.done)

    def print(self, text: str) -> None:
        if self.bar is not None and self.console.is_terminal:  # one terminal: above the bar, not through it
            self.bar.console.print(text)
        else:
            self.console.print(text)
