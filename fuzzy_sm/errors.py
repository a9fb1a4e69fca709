"""The project's own error types, and the exit code each one means on the command line.

Every failure a user can cause or meet is one of these, printed as one line (no
traceback) by ``fuzzy-sm``:

* :class:`InputError` (exit 2): bad input, ``FILE: FIELD: what was expected``;
* :class:`MachineError` (exit 1): a fault of the machine, ``PATH: the OS's reason``;
* :class:`DependencyError` (exit 1): installed packages that do not work together, with the fix.

A run that diverges, leaves its model's domain or is interrupted is not an error:
it is a result (``status`` in ``metrics.json``), with exit codes 3 and 130.
"""

from __future__ import annotations

import os

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class FuzzySmError(Exception):
    """Base of the project's errors; ``exit_code`` is what ``fuzzy-sm`` returns for it."""

    exit_code = EXIT_FAILURE


class InputError(FuzzySmError, ValueError):
    """Bad input: a scenario, sweep, model or command-line value that cannot be used."""

    exit_code = EXIT_BAD_INPUT


class ControllerOutputError(InputError):
    """A controller whose ``u`` is not what the closed loop takes: one value per plant input.

    Checked once per run, on the first control period (docs/examples/README.md, "Your
    controller as a Python function"): the line names the controller, the shape it returned
    and the shape expected, ``(n_inputs,)`` for a single run (a scalar is refused, also for a
    one-input plant: ``u`` is always an array). Bad input (exit 2), not a result.
    """


class MachineError(FuzzySmError):
    """A fault of the machine (read-only or full disk, permissions), with the path and the OS's reason."""

    exit_code = EXIT_FAILURE

    @classmethod
    def from_os_error(cls, err: OSError, path=None, doing: str = "") -> "MachineError":
        """``PATH: [doing: ]reason`` from an :class:`OSError` (its own file name when ``path`` is not given)."""
        where = path if path is not None else (err.filename or "")
        reason = err.strerror or (os.strerror(err.errno) if err.errno else str(err)) or type(err).__name__
        text = f"{where}: " if where != "" else ""
        return cls(text + (f"{doing}: " if doing else "") + reason)


class DependencyError(FuzzySmError):
    """Installed packages that do not work together (dm_control with a MuJoCo it does not support), with the fix.

    One line naming both versions and the pip command that installs the pair this package is
    tested with (docs/dependencies.md); ``fuzzy-sm doctor`` shows the same line.
    """

    exit_code = EXIT_FAILURE


class Interrupted(FuzzySmError):
    """Ctrl-C: what was finished (and, for ``run``, the partial run) is kept; the same command resumes."""

    exit_code = EXIT_INTERRUPTED


class DomainError(FuzzySmError, ValueError):
    """A run left its model's domain (a parameter schedule drove a mass to zero, say).

    Raised by the simulation layer mid-run and turned by the closed loop into a
    result, ``status: invalid`` with the time and this message, never a traceback.
    """

    exit_code = EXIT_DIVERGED


class VideoError(MachineError):
    """No video could be made here: no OpenGL backend renders, or no ffmpeg encodes.

    ``fuzzy-sm run`` reports it as one line and exits 1 after writing every other
    output (0 for :class:`NoRendererError`); the Python API raises it.
    """


class NoRendererError(VideoError):
    """No OpenGL backend can create a rendering context on this machine.

    Not a failure of a run: every output but the video is made, and the command
    line says so in one line and exits 0 (docs/quickstart.md, "System requirements").
    """
