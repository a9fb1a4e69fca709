"""Robustness sweeps: many variants of a scenario, on ``mujoco.batch`` locally or on Ray across machines.

A sweep varies scenario fields by path (``plant.pole_mass``, ``controller.bounds.d_min``,
``disturbances[0].scale``, ``initial_state[0]``) over grids (``values``, ``linspace``,
``logspace``) and random draws (``uniform``, ``loguniform``, ``normal``; plain random
or a Latin hypercube). Every run gets its own seed, spawned from the scenario's seed
(:class:`numpy.random.SeedSequence`), so a sweep member is exactly the scenario run
alone with that seed and those values (a test checks it bit for bit).

Runs are grouped into chunks of identical structure, and each chunk runs as one
batch (:func:`~fuzzy_sm.engine.batch.run_batch`; one by one, where batching is not
possible). Results are never lost: each finished chunk is appended to
``results.csv`` whole or not at all (one row per run: the swept values, the seed,
the status and every metric; a full disk cuts the file back, Ctrl-C waits for the
save), and rerunning an interrupted or killed sweep skips the runs already there.
Ctrl-C discards only the chunks in progress (exit 130); pool workers leave Ctrl-C
to the parent, which ends them. Ray ships chunks as scenario text and seeds, never
MuJoCo objects.

A sweep's folder holds ``sweep.json`` (its name, its definition, its scenarios and
their :func:`fingerprint`: a folder holding another sweep's results is refused, not
resumed), ``results.csv`` and, written by ``fuzzy-sm sweep``, ``summary.md`` and
``sweep.png``.

The package, along its jobs: :mod:`.definition` (the schema and the design of runs),
:mod:`.store` (``results.csv``, never lost), :mod:`.execution` (running chunks: here,
in processes, on Ray) and :mod:`.report` (summaries and plots). Each module imports
only those named before it; the names used elsewhere are re-exported here.
"""

from __future__ import annotations

from .definition import (
    GRID_KINDS,
    RANDOM_KINDS,
    Plan,
    Spec,
    SweepConfig,
    SweepError,
    SweepFile,
    design,
    fingerprint,
    is_sweep_file,
    load_sweep_file,
    parse_vary,
    plan,
    run_seeds,
    set_path,
    variant,
)
from .execution import _chunk_size, execute_chunk, run_sweep, worker_pool  # noqa: F401 (_chunk_size: for the tests)
from .report import default_metrics, ordering_text, paired, plot, summary
from .store import ResultStore, _write_all, ensure_writable_folder, read_json  # noqa: F401 (_write_all: for the tests)

__all__ = [
    "GRID_KINDS", "RANDOM_KINDS", "Plan", "ResultStore", "Spec", "SweepConfig", "SweepError", "SweepFile",
    "default_metrics", "design", "ensure_writable_folder", "execute_chunk", "read_json",
    "fingerprint", "is_sweep_file", "load_sweep_file", "ordering_text", "paired", "parse_vary", "plan", "plot",
    "run_seeds", "run_sweep", "set_path", "summary", "variant", "worker_pool",
]


# Also callable: fuzzy_sm.sweep(...) is fuzzy_sm.api.sweep(...) (fuzzy_sm/_callable.py says why).
from .._callable import make_callable as _make_callable  # noqa: E402

_make_callable(__name__, "fuzzy_sm.api:sweep")
