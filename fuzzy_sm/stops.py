"""SIGTERM and SIGHUP behave as Ctrl-C: the work in progress stops the way Ctrl-C stops it.

Containers, batch schedulers and ``timeout`` stop a process with SIGTERM, a closed
terminal with SIGHUP; by default either kills Python at once, leaving a run without
its partial outputs. ``fuzzy-sm`` installs :func:`stop_on_signals`, which turns them
into the ``KeyboardInterrupt`` that every command already handles (partial outputs
kept and marked ``interrupted``, finished chunks and trials kept), and then exits
with ``128 + the signal's number`` (:func:`exit_code`: 143 for SIGTERM, 129 for
SIGHUP, 130 for Ctrl-C), as a shell reports a process a signal ended
(docs/reliability.md, "Signals").
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

from .errors import EXIT_INTERRUPTED

#: The signals that stop a command as Ctrl-C does (SIGHUP does not exist on every OS).
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))

_received: list[int] = []


def _raise_interrupt(number: int, frame) -> None:
    _received.append(number)
    raise KeyboardInterrupt


@contextlib.contextmanager
def stop_on_signals(finally_ignore: bool = False) -> Iterator[None]:
    """In the block, SIGTERM and SIGHUP raise ``KeyboardInterrupt`` in the main thread, remembering which came.

    After it the handlers are restored, or, with ``finally_ignore`` (a command's own process, about to
    exit), every stopping signal is ignored: the work is done, and a signal arriving while Python shuts
    down would only turn a finished command's exit status into a killed one.
    """
    _received.clear()  # a caller in Python may run several commands: each exits by its own signal
    previous = {number: signal.signal(number, _raise_interrupt) for number in STOP_SIGNALS if number != signal.SIGINT}
    try:
        yield
    finally:
        for number in STOP_SIGNALS if finally_ignore else ():
            signal.signal(number, signal.SIG_IGN)
        for number, handler in previous.items() if not finally_ignore else ():
            signal.signal(number, handler)


def default_in_worker() -> None:
    """A worker process's own handling: SIGTERM and SIGHUP end it (its parent ends its workers with SIGTERM)."""
    for number in STOP_SIGNALS:
        if number != signal.SIGINT:
            signal.signal(number, signal.SIG_DFL)


def received() -> int | None:
    """The last stopping signal other than Ctrl-C's that this process received, or ``None``."""
    return _received[-1] if _received else None


def exit_code() -> int:
    """What an interrupted command exits with: ``128 + signal`` (130 for Ctrl-C)."""
    number = received()
    return 128 + int(number) if number is not None else EXIT_INTERRUPTED


def described() -> str:
    """``" (SIGTERM)"`` after a stop by a signal other than Ctrl-C, else ``""``: for the one-line messages."""
    number = received()
    return f" ({signal.Signals(number).name})" if number is not None else ""


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold Ctrl-C, SIGTERM and SIGHUP until the block ends, then act on the first: the block's writes are whole.

    Only the main thread receives signals (and may set their handlers); elsewhere this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[tuple[int, object]] = []
    previous = {number: signal.signal(number, lambda n, frame: caught.append((n, frame))) for number in STOP_SIGNALS}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        if caught:
            number, frame = caught[0]
            handler = previous[number]
            if callable(handler):
                handler(number, frame)  # the default Ctrl-C handler and ours raise KeyboardInterrupt
            elif handler == signal.SIG_DFL:
                signal.raise_signal(number)


__all__ = ["STOP_SIGNALS", "default_in_worker", "deferred", "described", "exit_code", "received", "stop_on_signals"]
