"""The log of a run: signals recorded at the control rate, in memory or streamed to disk.

A log is eight arrays of ``n`` rows, one row per control instant (``n`` is the
number of samples recorded):

========================  ===============  =========================================
group                     shape            columns
========================  ===============  =========================================
``t``                     ``(n,)``         time [s]
``x``                     ``(n, n_x)``     the paper's state, ``state_names``
``reference``             ``(n, n_r)``     the references, ``reference_names``
``u``                     ``(n, n_u)``     the control, ``input_names``
``disturbance``           ``(n, n_d)``     disturbance and parameter signals, ``disturbance_names``
``signals``               ``(n, n_s)``     the controller's own signals, ``signal_names``
``qpos``                  ``(n, nq)``      MuJoCo's joint positions (for the video)
``x_seen``                ``(n, n_x)``     the state the controller saw (docs/bench.md); width 0
                                           without a ``sensors:`` section, ``<state>_seen`` by name
``u_applied``             ``(n, n_u)``     the force applied, ``input_names`` (width 0 without ``actuators:``)
========================  ===============  =========================================

``u`` is what the controller commanded; ``u_applied`` what the scenario's actuator and
MuJoCo applied during the period's first physics step (docs/bench.md, "Actuators"). A
group of width 0 among :data:`OPTIONAL_GROUPS` is not written to ``log.npz`` (a run
without a ``sensors:`` or ``actuators:`` section writes the file it wrote before the
group existed), and a file without it reads as width 0.

Two classes hold one, with the same reading interface (``len``, ``log[name]`` for
one column, the group attributes, :meth:`iter_trajectory`, :meth:`save`):

* :class:`Log`, every array in memory (a sweep's runs, a run from the Python API);
* :class:`LogFile`, the arrays on disk, read back a column or a block of rows at a
  time, so that a run's memory does not grow with its duration: what a 3000 s run
  holds in RAM is its time column and one column at a time, not its whole log.

A run's outcome, :class:`RunResult`, holds its log, its status (one of
:data:`STATUSES`) and when and why it stopped. This module imports nothing of the
package: it is the bottom layer every reader of a log shares.

A :class:`LogRecorder` takes the rows as the closed loop produces them, in blocks
of a fixed number of rows, and either keeps the blocks (giving a :class:`Log`) or
appends them to raw files in a folder (giving a :class:`LogFile`). Values are
float64 throughout and are never recomputed, so every reader sees the same bits
as the loop wrote: metrics of a streamed log equal those of the same log in memory.
"""

from __future__ import annotations

import shutil
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: The row groups of a log, in the order of ``log.npz`` and of the recorder's files.
GROUPS = ("t", "x", "reference", "u", "disturbance", "signals", "qpos", "x_seen", "u_applied")
#: Groups a log may lack (a log written before they existed, or of width 0): they read as width 0.
OPTIONAL_GROUPS = ("x_seen", "u_applied")
#: The suffix of a seen state's column name (``log["x1_seen"]``).
SEEN = "_seen"
NAME_FIELDS = ("state_names", "reference_names", "input_names", "disturbance_names", "signal_names")
#: Rows read or written at once when a log is streamed (8192 rows of 100 columns: 6.5 MB).
BLOCK_ROWS = 8192
_DTYPE = np.dtype("<f8")


@dataclass(frozen=True)
class LogLayout:
    """The names of a log's columns, and so the width of each group (``nq`` for ``qpos``)."""

    state_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    input_names: tuple[str, ...]
    disturbance_names: tuple[str, ...]
    signal_names: tuple[str, ...]
    nq: int
    #: Whether the log holds the state the controller saw (``x_seen``, as wide as ``x``; else width 0).
    seen: bool = False
    #: Whether the log has the applied force (``u_applied``, one column per input).
    applied: bool = False

    def widths(self) -> dict[str, int]:
        """Columns per group; ``t`` is one."""
        return {"t": 1, "x": len(self.state_names), "reference": len(self.reference_names),
                "u": len(self.input_names), "disturbance": len(self.disturbance_names),
                "signals": len(self.signal_names), "qpos": self.nq,
                "x_seen": len(self.state_names) if self.seen else 0,
                "u_applied": len(self.input_names) if self.applied else 0}

    def seen_names(self) -> tuple[str, ...]:
        """Names of the ``x_seen`` columns: ``x1_seen``, ... (none without sensors)."""
        return tuple(name + SEEN for name in self.state_names) if self.seen else ()

    def applied_names(self) -> tuple[str, ...]:
        """The columns of ``u_applied`` by name: ``<input>_applied`` (none without it)."""
        return tuple(f"{name}_applied" for name in self.input_names) if self.applied else ()

    def row_bytes(self) -> int:
        return 8 * sum(self.widths().values())

    def trajectory_names(self) -> list[str]:
        """Columns of ``trajectory.csv``: t, x1..xn, u, the references, disturbances, signals, the applied force."""
        return ["t", *self.state_names, *self.input_names, *self.reference_names,
                *self.disturbance_names, *self.signal_names, *self.seen_names(), *self.applied_names()]

    def locate(self, name: str) -> tuple[str, int]:
        """``(group, column)`` of a named signal; raises ``KeyError``."""
        if name == "t":
            return "t", 0
        for group, names in (("x", self.state_names), ("u", self.input_names),
                             ("reference", self.reference_names), ("disturbance", self.disturbance_names),
                             ("signals", self.signal_names), ("x_seen", self.seen_names()),
                             ("u_applied", self.applied_names())):
            if name in names:
                return group, names.index(name)
        raise KeyError(name)

    def names_of(self) -> dict[str, tuple[str, ...]]:
        return {field: getattr(self, field) for field in NAME_FIELDS}


_TRAJECTORY_GROUPS = ("t", "x", "u", "reference", "disturbance", "signals", "x_seen", "u_applied")


class _Reading:
    """The reading interface both logs share, on top of ``_blocks(group)`` and ``layout``."""

    layout: LogLayout

    def __getattr__(self, name):  # the name tuples, as attributes
        if name in NAME_FIELDS:
            return getattr(self.layout, name)
        raise AttributeError(name)

    def __getitem__(self, name: str) -> np.ndarray:
        """One column ``(n,)`` by name (a state, input, reference, disturbance or controller signal)."""
        group, column = self.layout.locate(name)
        if group == "t":
            return self.t
        return self._column(group, column)

    def difference(self, name: str, other: str | np.ndarray) -> np.ndarray:
        """``log[name] - other`` ``(n,)``, ``other`` a column's name (a tracking error) or an array ``(n,)``.

        An array is overwritten with the result (the caller's temporary, such as a reference's rate).
        """
        if isinstance(other, str):
            return self[name] - self[other]
        return np.subtract(self[name], other, out=other)

    def __contains__(self, name: str) -> bool:
        try:
            self.layout.locate(name)
        except KeyError:
            return False
        return True

    def columns(self) -> tuple[list[str], np.ndarray]:
        """Names and values ``(n, n_columns)`` of the whole trajectory table (in memory: short logs only)."""
        blocks = list(self.iter_trajectory())
        width = len(self.layout.trajectory_names())
        return self.layout.trajectory_names(), np.concatenate(blocks) if blocks else np.zeros((0, width))

    def iter_trajectory(self, rows: int = BLOCK_ROWS, every: int = 1) -> Iterator[np.ndarray]:
        """The trajectory table in blocks, ``(m, n_columns)`` each, of at most ``rows`` samples read.

        ``every = k`` keeps the samples ``0, k, 2k, ...`` only (``trajectory.csv`` at a
        lower rate: docs/outputs.md, "Outputs"); the values are the log's, never interpolated.
        """
        readers = [self._blocks(group, rows) for group in _TRAJECTORY_GROUPS]
        start = 0
        for parts in zip(*readers, strict=True):
            block = np.column_stack(parts)
            yield block if every == 1 else block[-start % every::every]
            start += len(block)

    def save(self, path: Path) -> None:
        """Every array and name, exactly, in a plain ``.npz`` (``Log.load`` and ``numpy.load`` read it back).

        Deflated at level 1, as small as levels 6 and 9 on a log and twice as fast to write:
        a float64 signal's low mantissa bits do not repeat (docs/outputs.md, "Outputs", measured by
        ``benchmarks/folder_sizes.py --log-choices``).
        """
        with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1,
                             allowZip64=True) as archive:
            widths = self.layout.widths()
            for group in GROUPS:
                if group in OPTIONAL_GROUPS and not widths[group]:
                    continue
                shape = (len(self),) if group == "t" else (len(self), widths[group])
                with archive.open(f"{group}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array_header_1_0(
                        member, {"descr": _DTYPE.str, "fortran_order": False, "shape": shape})
                    for block in self._blocks(group, BLOCK_ROWS):
                        member.write(np.ascontiguousarray(block, dtype=_DTYPE).tobytes())
            for name_field, names in self.layout.names_of().items():
                with archive.open(f"{name_field}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array(member, np.array(names, dtype=str))


@dataclass
class Log(_Reading):
    """A log with every array in memory (shapes in the module docstring)."""

    t: np.ndarray
    x: np.ndarray
    reference: np.ndarray
    u: np.ndarray
    disturbance: np.ndarray
    signals: np.ndarray
    qpos: np.ndarray
    state_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    input_names: tuple[str, ...]
    disturbance_names: tuple[str, ...]
    signal_names: tuple[str, ...]
    #: ``(n, n_x)`` or ``(n, 0)``: given last and by name (``None``: width 0, a log without sensors).
    x_seen: np.ndarray | None = None
    #: ``(n, n_u)`` with an ``actuators:`` section, else ``(n, 0)`` (the default).
    u_applied: np.ndarray | None = None

    _ARRAYS = GROUPS
    _NAMES = NAME_FIELDS

    def __post_init__(self):
        if self.x_seen is None:
            self.x_seen = np.zeros((len(self.t), 0))
        if self.u_applied is None:
            self.u_applied = np.zeros((len(self.t), 0))

    @property
    def layout(self) -> LogLayout:
        return LogLayout(self.state_names, self.reference_names, self.input_names, self.disturbance_names,
                         self.signal_names, self.qpos.shape[1] if self.qpos.ndim == 2 else 0,
                         seen=self.x_seen.ndim == 2 and self.x_seen.shape[1] > 0,
                         applied=self.u_applied.shape[-1] > 0)

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, name: str) -> np.ndarray:
        group, column = self.layout.locate(name)
        return self.t if group == "t" else getattr(self, group)[:, column]

    def _column(self, group: str, column: int) -> np.ndarray:
        return getattr(self, group)[:, column]

    def _blocks(self, group: str, rows: int) -> Iterator[np.ndarray]:
        values = getattr(self, group)
        for start in range(0, len(self), rows):
            yield values[start:start + rows]

    @classmethod
    def load(cls, path) -> "Log":
        """A whole ``log.npz`` in memory (see :meth:`LogFile.open` to stream a long one)."""
        with np.load(path) as data:
            return cls(**{k: data[k] for k in GROUPS if k in data.files},
                       **{k: tuple(str(v) for v in data[k]) for k in NAME_FIELDS})

    def truncated(self, n: int) -> "Log":
        return Log(**{k: getattr(self, k)[:n] for k in GROUPS}, **{k: getattr(self, k) for k in NAME_FIELDS})


class LogFile(_Reading):
    """A log on disk: raw row-major float64 files of a :class:`LogRecorder`, or a finished ``log.npz``.

    ``t`` is read once and kept; every other access reads from the file: a column
    ``(n,)`` block by block, a group attribute (``log.u``) whole.
    """

    def __init__(self, layout: LogLayout, n: int, folder: Path | None = None, npz: Path | None = None):
        if (folder is None) == (npz is None):
            raise ValueError("give the recorder's folder or a log.npz")
        self.layout, self._n, self.folder, self.npz = layout, n, folder, npz
        self._widths = layout.widths()
        self.t = self._group("t")

    @classmethod
    def open(cls, path: Path) -> "LogFile":
        """A finished ``log.npz``, streamed (raises ``OSError``/``ValueError``/``KeyError`` when it is not whole)."""
        with zipfile.ZipFile(path) as archive:
            names = {}
            for name_field in NAME_FIELDS:
                with archive.open(f"{name_field}.npy") as member:
                    names[name_field] = tuple(str(v) for v in np.lib.format.read_array(member))
            with archive.open("qpos.npy") as member:
                shape = _read_header(member)[0]
            seen = applied = False
            if "x_seen.npy" in archive.namelist():  # a log written before x_seen existed has none
                with archive.open("x_seen.npy") as member:
                    seen = _read_header(member)[0][1] > 0
            if "u_applied.npy" in archive.namelist():
                with archive.open("u_applied.npy") as member:
                    applied = _read_header(member)[0][1] > 0
        layout = LogLayout(**names, nq=shape[1], seen=seen, applied=applied)
        return cls(layout, shape[0], npz=Path(path))

    def __len__(self) -> int:
        return self._n

    def __getattr__(self, name):
        if name in GROUPS[1:]:  # a whole group, e.g. log.u (n, n_u)
            return self._group(name)
        return super().__getattr__(name)

    def _group(self, group: str) -> np.ndarray:
        """A whole group, filled block by block into one array (a list of blocks, then a copy, would need twice)."""
        out = np.empty((self._n,) if group == "t" else (self._n, self._widths[group]))
        start = 0
        for block in self._blocks(group, BLOCK_ROWS):
            out[start:start + len(block)] = block
            start += len(block)
        return out

    def difference(self, name: str, other: str | np.ndarray) -> np.ndarray:
        """:meth:`_Reading.difference`, subtracted block by block as the file is read: the result is the only
        column held (the same bits: each element is the same subtraction)."""
        (group, column), start = self.layout.locate(name), 0
        if group == "t" or (isinstance(other, str) and self.layout.locate(other)[0] == "t"):
            return super().difference(name, other)
        out = other if not isinstance(other, str) else np.empty(self._n)
        if isinstance(other, str):
            other_group, other_column = self.layout.locate(other)
            pairs = ((block, block) for block in self._blocks(group, BLOCK_ROWS)) if other_group == group else \
                zip(self._blocks(group, BLOCK_ROWS), self._blocks(other_group, BLOCK_ROWS), strict=True)
            for block, other_block in pairs:
                rows = slice(start, start + len(block))
                np.subtract(block[:, column], other_block[:, other_column], out=out[rows])
                start += len(block)
            return out
        for block in self._blocks(group, BLOCK_ROWS):
            rows = slice(start, start + len(block))
            np.subtract(block[:, column], out[rows], out=out[rows])
            start += len(block)
        return out

    def _column(self, group: str, column: int) -> np.ndarray:
        out = np.empty(self._n)
        start = 0
        for block in self._blocks(group, BLOCK_ROWS):
            out[start:start + len(block)] = block[:, column]
            start += len(block)
        return out

    def _blocks(self, group: str, rows: int) -> Iterator[np.ndarray]:
        width = self._widths[group]
        if self._n == 0:
            return
        if width == 0 and group in OPTIONAL_GROUPS:  # not in the file: nothing to read
            for start in range(0, self._n, rows):
                yield np.zeros((min(rows, self._n - start), 0))
            return
        with self._open(group) as stream:
            for start in range(0, self._n, rows):
                m = min(rows, self._n - start)
                raw = stream.read(m * width * 8)
                if len(raw) != m * width * 8:
                    raise ValueError(f"the log's {group} ends after {start} rows, not {self._n}")
                block = np.frombuffer(raw, dtype=_DTYPE)
                yield block if group == "t" else block.reshape(m, width)

    def _open(self, group: str):
        if self.folder is not None:
            return open(self.folder / f"{group}.f64", "rb")
        archive = zipfile.ZipFile(self.npz)
        member = archive.open(f"{group}.npy")
        shape, fortran, dtype = _read_header(member)
        if fortran or dtype != _DTYPE or shape[0] != self._n:
            member.close()
            archive.close()
            raise ValueError(f"{self.npz.name}: {group} is not a C-order float64 array of {self._n} rows")
        return _Closing(member, archive)

    def verify(self) -> None:
        """Read every array to its end, so that a zip member's CRC is checked (raises when the file is not whole)."""
        for group in GROUPS[1:]:
            for _ in self._blocks(group, 1 << 16):
                pass

    def to_memory(self) -> Log:
        return Log(t=self.t, **{g: getattr(self, g) for g in GROUPS[1:]}, **self.layout.names_of())


class _Closing:
    """A zip member that also closes its archive."""

    def __init__(self, member, archive):
        self.member, self.archive = member, archive

    def read(self, size: int) -> bytes:
        return self.member.read(size)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.member.close()
        self.archive.close()


def _read_header(member) -> tuple[tuple[int, ...], bool, np.dtype]:
    version = np.lib.format.read_magic(member)
    if version == (1, 0):
        return np.lib.format.read_array_header_1_0(member)
    return np.lib.format.read_array_header_2_0(member)


class LogRecorder:
    """Takes a log's rows from the closed loop, a block of :data:`BLOCK_ROWS` rows at a time.

    The loop asks :meth:`row` for the buffer row of its next sample and writes the
    groups' buffers there (``recorder.x[i] = x``); a full block is kept in memory
    (``folder=None``) or appended to one raw float64 file per group in ``folder``.
    :meth:`finish` gives the :class:`Log` or :class:`LogFile` of the rows written.
    """

    def __init__(self, layout: LogLayout, folder: Path | None = None, block_rows: int = BLOCK_ROWS):
        self.layout, self.folder, self.block_rows = layout, folder, block_rows
        widths = layout.widths()
        self.t = np.zeros(block_rows)
        for group in GROUPS[1:]:
            setattr(self, group, np.zeros((block_rows, widths[group])))
        self._filled, self._rows = 0, 0
        self._kept: list[dict[str, np.ndarray]] = []
        self._files = None
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
            self._files = {g: open(folder / f"{g}.f64", "wb") for g in GROUPS
                           if widths[g] or g not in OPTIONAL_GROUPS}

    def row(self) -> int:
        """The buffer row of the next sample (a full block is saved first)."""
        if self._filled == self.block_rows:
            self._flush()
        self._filled += 1
        return self._filled - 1

    def rows(self, m: int) -> tuple[int, int]:
        """``(first buffer row, count)`` of the next ``count <= m`` samples, within one block.

        A compiled loop writes a chunk of rows at once (a full block is saved first).
        """
        if self._filled == self.block_rows:
            self._flush()
        count = min(m, self.block_rows - self._filled)
        self._filled += count
        return self._filled - count, count

    def _flush(self) -> None:
        m = self._filled
        if m == 0:
            return
        if self._files is None:
            self._kept.append({g: getattr(self, g)[:m].copy() for g in GROUPS})
        else:
            for group, stream in self._files.items():
                stream.write(getattr(self, group)[:m].tobytes())
        self._rows += m
        self._filled = 0

    def finish(self, recorded: int) -> Log | LogFile:
        """The log of the first ``recorded`` samples (the last row asked for may be dropped)."""
        self._filled -= self._rows + self._filled - recorded
        self._flush()
        if self._files is None:
            widths = self.layout.widths()
            arrays = {g: np.concatenate([b[g] for b in self._kept]) if self._kept
                      else np.zeros((0,) if g == "t" else (0, widths[g])) for g in GROUPS}
            self._kept = []
            return Log(**arrays, **self.layout.names_of())
        self.close()
        return LogFile(self.layout, self._rows, folder=self.folder)

    def close(self) -> None:
        """Close the files (idempotent); the folder stays until :meth:`discard`."""
        if self._files is not None:
            for stream in self._files.values():
                stream.close()
            self._files = None

    def discard(self) -> None:
        """Close and delete the folder of raw files."""
        self.close()
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)


#: How a run ends: it ran its duration, it diverged (a limit, a non-finite control, MuJoCo
#: instability), it left its model's domain (a parameter schedule), or it was interrupted (Ctrl-C).
STATUSES = ("ok", "diverged", "invalid", "interrupted")


@dataclass
class RunResult:
    log: Log | LogFile
    status: str  # one of STATUSES
    diverged_at: float | None = None
    message: str | None = None
    wall_time: float = 0.0
    physics_steps: int = 0
    timings: dict = field(default_factory=dict)
    #: When a run that did not finish stopped (diverged, invalid or interrupted); ``None`` if it finished.
    stopped_at: float | None = None
    #: Which form of the closed loop ran it: ``{"path": "compiled" | "interpreted", "reason": one line or None}``
    #: (docs/engine.md, "Which path a run took"); ``None`` for a result no engine made (a test's).
    engine: dict | None = None
    #: MuJoCo's warnings during the run, each once, in order (``run.json``'s ``mujoco_warnings``).
    warnings: list[str] = field(default_factory=list)

    def __post_init__(self):
        if self.stopped_at is None and self.diverged_at is not None:
            self.stopped_at = self.diverged_at

    @property
    def diverged(self) -> bool:
        return self.status == "diverged"

    @property
    def finished(self) -> bool:
        return self.status == "ok"


__all__ = ["BLOCK_ROWS", "GROUPS", "OPTIONAL_GROUPS", "STATUSES", "Log", "LogFile", "LogLayout", "LogRecorder",
           "RunResult"]
