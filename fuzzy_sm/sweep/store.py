"""Results that are never lost: ``results.csv`` in the sweep's folder, and the checks around it.

Each finished chunk is appended to ``results.csv`` whole or not at all (one row per
run: the swept values, the seed, the status and every metric): a full disk cuts the
file back, Ctrl-C waits for the save, and a line torn by a kill is dropped when the
file is opened again, so that rerunning a sweep skips exactly the runs already there.
A fault of the disk (full, read-only, a file in the way) is a :class:`MachineError`.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
from pathlib import Path

from ..errors import MachineError
from ..files import writable_folder
from ..stops import deferred


class ResultStore:
    """``results.csv``: appended one chunk per write, whole or not at all; a torn last line (killed mid-write)
    is dropped on reopen. A machine fault (a full or read-only disk) is a :class:`MachineError`."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.path = self.folder / "results.csv"
        self.columns: list[str] | None = None
        self.rows: list[dict] = []
        #: Each run's own columns, in the order its chunk gave them (for :meth:`put_in_run_order`).
        self._keys: dict[str, list[str]] = {}
        if self.path.exists():
            self._recover()

    def _recover(self) -> None:
        try:
            raw = self.path.read_bytes()
            if raw and not raw.endswith(b"\n"):  # a write cut short: keep the complete lines only
                raw = raw[: raw.rfind(b"\n") + 1]
                with self.path.open("r+b") as handle:
                    handle.truncate(len(raw))
        except OSError as err:
            raise MachineError.from_os_error(err, self.path) from None
        reader = csv.DictReader(io.StringIO(raw.decode()))
        self.columns = reader.fieldnames
        self.rows = [row for row in reader if None not in row.values() and len(row) == len(self.columns or [])]

    @property
    def done(self) -> set[int]:
        return {int(r["run"]) for r in self.rows}

    def append(self, rows: list[dict]) -> None:
        """Save one chunk's rows; Ctrl-C, SIGTERM or SIGHUP meanwhile waits until they are saved (or not at all,
        on a fault)."""
        if not rows:
            return
        keys = list(dict.fromkeys(k for r in rows for k in r))
        new_columns = [k for k in keys if k not in (self.columns or [])]
        self._keys.update((str(row.get("run")), list(row)) for row in rows)
        rows = [{k: str("" if row.get(k) is None else row.get(k)) for k in keys} for row in rows]
        with deferred():
            try:
                if self.columns is not None and new_columns:
                    # Another scenario (or an invalid run's short row) brought columns the header lacks: widen
                    # the file once, written aside and renamed over it, so that a kill leaves one whole file.
                    columns = self.columns + new_columns
                    earlier = [{k: r.get(k, "") for k in columns} for r in self.rows]
                    self._write(columns, earlier + rows, replace=True)
                    self.columns, self.rows = columns, earlier
                else:
                    self._write(self.columns or keys, rows, replace=False)
                    self.columns = self.columns or keys
            except OSError as err:
                raise MachineError.from_os_error(err, self.path, "cannot save the finished runs") from None
            self.rows += [{k: r.get(k, "") for k in self.columns} for r in rows]

    def put_in_run_order(self) -> None:
        """Rewrite ``results.csv`` with its rows in run order and its columns in their order of first use in
        that order, whatever order the chunks finished in (``--jobs``), so that the file's bytes depend only on the
        runs (docs/reliability.md, "Sweeps and comparisons"). Written aside and renamed over the file; a file
        already in that order is left alone."""
        if not self.rows:
            return
        ordered = sorted(self.rows, key=lambda r: int(r["run"]))
        columns = list(dict.fromkeys(k for r in ordered for k in self._keys.get(
            r["run"], [c for c in self.columns or [] if r.get(c, "") != ""]) if k in (self.columns or [])))
        columns += [c for c in self.columns or [] if c not in columns]  # a column no row's keys name
        if columns == self.columns and ordered == self.rows:
            return
        with deferred():
            try:
                self._write(columns, ordered, replace=True)
            except OSError as err:
                raise MachineError.from_os_error(err, self.path, "cannot put the results in run order") from None
            self.columns, self.rows = columns, [{k: r.get(k, "") for k in columns} for r in ordered]

    def _write(self, columns: list[str], rows: list[dict], replace: bool) -> None:
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=columns, restval="", lineterminator="\n")
        if replace or not self.path.exists() or self.path.stat().st_size == 0:
            writer.writeheader()
        writer.writerows(rows)
        data = buffer.getvalue().encode()
        if replace:
            partial = self.path.with_suffix(".csv.partial")
            try:
                _write_file(partial, data, os.O_TRUNC)
                os.replace(partial, self.path)
            except OSError:
                partial.unlink(missing_ok=True)
                raise
        else:
            _write_file(self.path, data, os.O_APPEND)


def _write_file(path: Path, data: bytes, mode: int) -> None:
    """Write ``data`` to ``path`` (appended or truncated, by ``mode``) and fsync it; on a fault (a full
    disk, say) the file is cut back to its size before, so that it never ends in half a chunk."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | mode, 0o644)
    try:
        size = os.fstat(fd).st_size
        try:
            _write_all(fd, data)
            os.fsync(fd)
        except OSError:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, size)
            raise
    finally:
        os.close(fd)


def _write_all(fd: int, data: bytes) -> None:
    """``os.write`` until every byte is written (a regular file may take fewer on a nearly full disk)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


#: Create a folder and prove it writable before anything is simulated (one check for runs, sweeps, comparisons).
ensure_writable_folder = writable_folder


def _read_json(path: Path) -> dict:
    """A JSON file written by an earlier sweep, or ``{}`` if it is not one (then it counts as another sweep's)."""
    try:
        document = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):
        return {}
    return document if isinstance(document, dict) else {}


read_json = _read_json


def _flatten(document: dict, prefix: str = "") -> dict[str, object]:
    """A metrics document as one row: its numbers and strings, one column per path (``outputs.x1.iae``)."""
    flat = {}
    for key, value in document.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, name + "."))
        elif isinstance(value, (int, float, str)) or value is None:
            flat[name] = value
    return flat
