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
        self.current, self.since, self.durations = "runs", self.started, []  # the phases: runs, then writing


    def __enter__(self) -> BatchProgress:
        self.started = self.since = time.perf_counter()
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

    def __exit__(self, kind, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self.bar is not None:
            self.bar.stop()
        if kind is None and not self.quiet:  # one line with the phases' durations (docs/cli.md, "Progress")
            self._end_phase(None)
            _say(self.summary())

    def phase(self, label: str) -> None:
        """The runs are done and ``label`` (``"writing the video"``) begins; the phase before it ends.

        The first such phase takes over the generic ``writing the results`` begun when the last run finished.
        """
        if self.current == "writing the results":
            self.current = label
            if self.bar is not None:
                self.bar.update(self.task, description=f"{self.description}: {label}")
            return
        self._end_phase(label)

    def summary(self) -> str:
        """``compare: runs 5.1 s, writing the results 0.80 s; total 5.9 s``."""
        from .run_progress import seconds

        parts = ", ".join(f"{label} {seconds(spent)}" for label, spent in self.durations)
        return f"{self.description}: {parts}; total {seconds(sum(spent for _, spent in self.durations))}"

    def _end_phase(self, then: str | None) -> None:
        """The current phase ends (piped: one line with its duration) and ``then`` begins (None: none)."""
        from .run_progress import seconds

        if self.quiet or self.current is None:
            return
        now = time.perf_counter()
        spent = now - self.since
        self.durations.append((self.current, spent))
        if self.every is not None:
            if self.current == "runs":
                new = self.done - self.first_done
                rate = f" ({60 * new / spent:.3g} runs/min)" if spent > 0 and new else ""
                found = f", {self.first_done} found done" if self.first_done else ""
                _say(f"{self.description}: {new} runs in {seconds(spent)}{rate}{found}")
            else:
                _say(f"{self.description}: {self.current}: {seconds(spent)}")
        self.current, self.since = then, now
        if self.bar is not None and then is not None:
            self.bar.update(self.task, description=f"{self.description}: {then}")

    def _tick(self) -> None:
        wait = min(DELAY, self.every)
        while not self._stop.wait(wait):
            _say(self.line(time.perf_counter() - self.started))
            wait = self.every

    def line(self, elapsed: float) -> str:
        """``compare: 3 of 8 runs done (1.2 runs/min), elapsed 2:30, eta 4:10``."""
        if self.done >= self.total:
            doing = self.current if self.current not in (None, "runs") else "writing the results"
            return f"{self.description}: all {self.total} runs done, {doing}, elapsed {clock(elapsed)}"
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
        if self.done >= self.total and self.current == "runs":
            self._end_phase("writing the results")

    def print(self, text: str) -> None:
        if self.bar is not None and self.console.is_terminal:  # one terminal: above the bar, not through it
            self.bar.console.print(text)
        else:
            self.console.print(text)


def __getattr__(name: str):
    """``RunProgress`` lives in :mod:`fuzzy_sm.cli.run_progress` (which imports this module's helpers)."""
    if name == "RunProgress":
        from .run_progress import RunProgress

        return RunProgress
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
