"""One writer per output folder: an advisory lock that ``run``, ``compare``, ``sweep``, ``tune`` and ``ladder`` hold.

Two processes writing one folder at once break both (each removes or renames the
other's files). So every command that writes a folder first takes an exclusive
``flock`` on ``.fuzzy-sm.lock`` in it, and writes its process id and command
there; a second writer is refused at once, in one line naming the holder
(:class:`FolderInUse`, exit 2), before it touches anything (docs/reliability.md,
"One writer per folder").

* The kernel releases a ``flock`` when its process dies, however it dies
  (``kill -9`` included): a lock file left by a dead process is simply taken over.
* The holder removes the file when it is done. A process that opened the file just
  before it was removed may then lock a file no longer in the folder; it checks that
  the file it locked is the one at the path, and tries again if not.
* The lock is re-entrant within a process (a comparison's runs, a reproduction's
  comparisons), and a forked worker shares its parent's lock.
* Where the file system offers no ``flock`` (some network mounts), the command goes
  on unlocked rather than not at all.
"""

from __future__ import annotations

import errno
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError, MachineError

try:
    import fcntl
except ImportError:  # not a POSIX system: no advisory locks, commands go on unlocked
    fcntl = None

#: The lock file's name in every folder a command writes (not a run file: a folder check never removes it).
LOCK_NAME = ".fuzzy-sm.lock"

#: Folders this process holds (resolved path -> nesting depth); a forked worker inherits its parent's.
_held: dict[str, int] = {}


class FolderInUse(InputError):
    """Another process is writing the folder (exit 2): the message names its process id and command."""


def holder(folder: Path) -> str:
    """Who holds ``folder``'s lock, as its lock file says (``"another process"`` if it says nothing usable)."""
    try:
        text = (Path(folder) / LOCK_NAME).read_text(errors="replace")
    except OSError:
        text = ""
    pid, _, command = text.strip().partition(" ")
    return f"process {pid} ({command or 'fuzzy-sm'})" if pid.isdigit() else "another process"


@contextmanager
def folder_lock(folder: Path, command: str = "fuzzy-sm") -> Iterator[Path]:
    """Hold ``folder``'s lock for the block (the folder is created first); see the module docstring.

    Raises :class:`FolderInUse` when another process holds it, and
    :class:`~fuzzy_sm.errors.MachineError` when the lock file cannot be made.
    """
    folder = Path(folder)
    key = _key(folder)
    if key in _held:
        _held[key] += 1
        try:
            yield folder
        finally:
            _held[key] -= 1
        return
    fd = _acquire(folder, command)
    _held[key] = 1
    try:
        yield folder
    finally:
        del _held[key]
        if fd is not None:
            _release(folder / LOCK_NAME, fd)


def _key(folder: Path) -> str:
    try:
        return str(folder.resolve())
    except (OSError, RuntimeError, ValueError):  # a symlink loop, a NUL: _acquire says what is wrong
        return str(folder.absolute())


def _acquire(folder: Path, command: str) -> int | None:
    """The locked lock file's descriptor, or ``None`` where locks are not available."""
    if fcntl is None:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise MachineError.from_os_error(err, folder, "cannot create the folder") from None
    except ValueError as err:  # a path no file system takes (an embedded NUL)
        raise InputError(f"{str(folder)!r}: not a usable folder name ({err})") from None
    path = folder / LOCK_NAME
    for _ in range(100):  # each retry follows a holder's removal of the file: a few at most
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise MachineError.from_os_error(err, folder, "cannot create the folder's lock file") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(fd)
            if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise FolderInUse(f"{folder}: in use by {holder(folder)}, which is writing it; wait for it to "
                                  "finish, or give this command another --out") from None
            return None  # no flock on this file system: go on unlocked
        if _same_file(fd, path):
            break
        os.close(fd)  # the holder removed the file we opened: lock the one at the path now
        time.sleep(0.001)
    else:
        raise MachineError(f"{path}: cannot take the folder's lock: the file keeps being replaced")
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()} {command}\n".encode())
    except OSError:
        pass  # the holder's name is a courtesy to the refused; the lock itself is held
    return fd


def _same_file(fd: int, path: Path) -> bool:
    try:
        here, there = os.fstat(fd), os.stat(path)
    except OSError:
        return False
    return (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino)


def _release(path: Path, fd: int) -> None:
    # Removed while still locked, so that no one locks the file between our removal and our unlock.
    try:
        if os.getpid() == _owner_pid(fd):
            path.unlink(missing_ok=True)
    except OSError:
        pass
    finally:
        os.close(fd)


def _owner_pid(fd: int) -> int | None:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        pid = os.read(fd, 32).split(b" ")[0]
        return int(pid)
    except (OSError, ValueError):
        return None


__all__ = ["LOCK_NAME", "FolderInUse", "folder_lock", "holder"]
