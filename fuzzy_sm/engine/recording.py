"""What the closed loop records, one row per control instant (the groups of :mod:`fuzzy_sm.log`).

Two recorders take the same calls from :class:`~fuzzy_sm.engine.core.Engine`:
:meth:`record` (t, x, the reference, u, the controller's signals, qpos) and then
:meth:`record_disturbance` (the disturbance and parameter signals of the period's first
physics step), with sensors :meth:`record_seen` (the state the controller saw, docs/bench.md),
:meth:`finish` with the rows each simulation keeps, or :meth:`discard`.

* :class:`FullRecorder`, a single run's whole log, in memory or streamed to disk by
  a :class:`~fuzzy_sm.log.LogRecorder` (memory flat in the duration);
* :class:`MetricsRecorder`, a batch's logs in preallocated ``(nsim, n, ...)`` blocks,
  keeping what the metrics read: t, x, the reference, u, the applied force and the controller's
  ``metric_signals`` (a sweep keeps metrics, not trajectories).

With an ``actuators:`` section the engine also calls :meth:`record_applied` after :meth:`record`
(``u_applied``, the force applied during the period's first physics step).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..log import Log, LogFile, LogLayout, LogRecorder


class FullRecorder:
    """Every group of one simulation's log, through a :class:`~fuzzy_sm.log.LogRecorder`."""

    def __init__(self, layout: LogLayout, folder: Path | None = None):
        self.rows = rows = LogRecorder(layout, folder)
        self._t, self._x, self._r, self._u = rows.t, rows.x, rows.reference, rows.u
        self._d, self._s, self._q, self._a = rows.disturbance, rows.signals, rows.qpos, rows.u_applied
        self._seen = rows.x_seen
        self._row = 0
        self._columns = np.arange(self._s.shape[1], dtype=np.int64)

    def record(self, t: float, x, r, u, signals, qpos) -> None:
        self._row = row = self.rows.row()
        self._t[row] = t
        self._x[row] = x
        self._r[row] = r
        self._u[row] = u
        self._s[row] = signals
        self._q[row] = qpos

    def record_disturbance(self, values) -> None:
        self._d[self._row] = values

    def record_applied(self, values) -> None:
        """The force applied during the row's period (``actuators:``, docs/bench.md)."""
        self._a[self._row] = values

    def record_seen(self, seen) -> None:
        self._seen[self._row] = seen

    def seen_rows(self) -> np.ndarray | None:
        """The ``x_seen`` buffer a compiled loop writes from the first row of :meth:`reserve`."""
        return self._seen

    def reserve(self, m: int) -> tuple[int, int, tuple, np.ndarray]:
        """Buffers for up to ``m`` rows a compiled loop writes at once (:mod:`.compiled`).

        ``(first row, count, (t, x, r, u, d, s, q, u_applied) buffers, signal columns kept)``.
        """
        row0, count = self.rows.rows(m)
        self._row = row0 + count - 1
        return row0, count, (self._t, self._x, self._r, self._u, self._d, self._s, self._q, self._a), self._columns

    def finish(self, recorded: np.ndarray) -> list[Log | LogFile]:
        return [self.rows.finish(int(recorded[0]))]

    def discard(self) -> None:
        self.rows.discard()


class MetricsRecorder:
    """A batch's logs, ``(nsim, n_control, ...)`` arrays, with the columns the metrics read."""

    def __init__(self, nsim: int, n: int, plant, controller, applied: bool = False):
        self.plant, self.controller = plant, controller
        self.keep = [controller.signal_names.index(s) for s in controller.metric_signals]
        self.t = np.zeros(n)
        self.x = np.zeros((nsim, n, plant.n_states))
        self.u = np.zeros((nsim, n, plant.n_inputs))
        self.u_applied = np.zeros((nsim, n, plant.n_inputs if applied else 0))
        self.s = np.zeros((nsim, n, len(self.keep)))
        self.reference = np.zeros((n, len(plant.reference_names)))  # one reference for every simulation
        self._k = -1
        self._columns = np.array(self.keep, dtype=np.int64)

    def record(self, t: float, x, r, u, signals, qpos) -> None:
        self._k = k = self._k + 1
        self.t[k] = t
        self.x[:, k], self.u[:, k], self.reference[k] = x, u, r
        if self.keep:
            self.s[:, k] = signals[:, self.keep]

    def record_disturbance(self, values) -> None:
        """Not kept: no metric reads the disturbances."""

    def record_applied(self, values) -> None:
        self.u_applied[:, self._k] = values

    def record_seen(self, seen) -> None:
        """Not kept: no metric reads what the controller saw."""

    def seen_rows(self) -> None:
        """Not kept (:meth:`record_seen`)."""
        return None

    def reserve(self, m: int) -> tuple[int, int, tuple, np.ndarray]:
        """Buffers for the next ``m`` rows of a batch of one run compiled (:meth:`FullRecorder.reserve`);
        ``None`` for the groups not kept (the disturbances, qpos)."""
        if self.x.shape[0] != 1:
            raise ValueError("a compiled loop records one simulation")
        row0 = self._k + 1
        self._k += m
        return row0, m, (self.t, self.x[0], self.reference, self.u[0], None, self.s[0], None,
                         self.u_applied[0]), self._columns

    def finish(self, recorded: np.ndarray) -> list[Log]:
        plant = self.plant
        names = tuple(self.controller.signal_names[i] for i in self.keep)
        logs = []
        for i, m in enumerate(int(m) for m in recorded):
            logs.append(Log(self.t[:m].copy(), self.x[i, :m], self.reference[:m], self.u[i, :m], np.zeros((m, 0)),
                            self.s[i, :m], np.zeros((m, 0)), plant.state_names, plant.reference_names,
                            plant.input_names, (), names, u_applied=self.u_applied[i, :m]))
        return logs

    def discard(self) -> None:
        """Nothing on disk."""


__all__ = ["FullRecorder", "MetricsRecorder"]
