"""Writing output files so that a folder never holds a half-written or contradicting file.

Every output is written to a hidden temporary name beside its final one and
renamed into place (``os.replace`` is atomic on one file system), so a reader
sees the old file, the new file or none, never a truncated one. A failure of the
machine (read-only, full disk, permissions) becomes a
:class:`~fuzzy_sm.errors.MachineError` naming the path and the OS's reason.
"""

from __future__ import annotations

import os
import shutil
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError, MachineError

#: Prefix of every temporary file or folder of ours: what a folder check may remove as stale.
PARTIAL_PREFIX = ".partial-"


def partial_path(path: Path, shared: bool = False) -> Path:
    """The temporary name ``path`` is written under (same folder, same suffix, so writers pick the format).

    ``shared``: several processes or threads may write ``path`` at once (a cache every worker of a
    sweep fills), so each writes its own temporary file, named after its process and thread.
    """
    if shared:
        return path.with_name(f"{PARTIAL_PREFIX}{os.getpid()}-{threading.get_ident()}-{path.name}")
    return path.with_name(f"{PARTIAL_PREFIX}{path.name}")


@contextmanager
def atomic_path(path: Path, shared: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on any failure it is removed.

    An ``OSError`` of the writer or of the rename becomes a :class:`MachineError` naming ``path``.
    ``shared``: other processes may write the same ``path`` at the same time (:func:`partial_path`).
    """
    path = Path(path)
    temporary = partial_path(path, shared)
    try:
        yield temporary
        os.replace(temporary, path)
    except OSError as err:
        _remove(temporary)
        raise MachineError.from_os_error(err, path, "cannot write") from None
    except BaseException:
        _remove(temporary)
        raise


def write_text(path: Path, text: str, shared: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (``shared``: others may write it at once, :func:`atomic_path`)."""
    with atomic_path(path, shared) as temporary:
        temporary.write_text(text)
    return Path(path)


def _remove(path: Path) -> None:
    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    except OSError:
        pass  # cleaning up after a failure must not hide the failure


def remove(paths) -> None:
    """Remove files and folders (missing ones are fine); a failure is a :class:`MachineError`."""
    for path in paths:
        try:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            elif path.exists() or path.is_symlink():
                path.unlink()
        except OSError as err:
            raise MachineError.from_os_error(err, path, "cannot remove") from None


def writable_folder(folder: Path) -> Path:
    """Create ``folder`` (and its parents) and prove it writable by writing a probe file.

    Checked before a simulation, so that a read-only disk, an existing file in the
    way or a path under a file fails in a second, not after the whole run: a
    :class:`MachineError` naming the path, what failed and the OS's reason.
    """
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise MachineError.from_os_error(err, folder, "cannot create the folder") from None
    except ValueError as err:  # a path no file system takes (an embedded NUL): bad input
        raise InputError(f"{str(folder)!r}: not a usable folder name ({err})") from None
    probe = folder / f"{PARTIAL_PREFIX}probe-{os.getpid()}"
    try:
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644))
        probe.unlink()
    except OSError as err:
        raise MachineError.from_os_error(err, folder, "cannot write there") from None
    return folder


def free_bytes(folder: Path) -> int | None:
    """Free space of ``folder``'s file system (``None`` where the OS does not say)."""
    try:
        return shutil.disk_usage(folder).free
    except OSError:
        return None


def available_memory() -> int | None:
    """Memory the OS says is available to a new allocation (``MemAvailable``), or ``None``."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


__all__ = ["PARTIAL_PREFIX", "atomic_path", "available_memory", "free_bytes", "partial_path", "remove",
           "write_text", "writable_folder"]
