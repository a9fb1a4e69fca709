"""Evaluating gains: every trial on every seed, as chunks of the sweep engine, and the objective (docs/tuning.md).

A batch of trials times the evaluation seeds is one list of runs of one scenario,
each run the scenario with the trial's values (and the seed's parameter draws) set
by path and the seed as its ``seed``. They run as sweep chunks
(:func:`~fuzzy_sm.sweep.execute_chunk`: stepped together on ``mujoco.batch`` where
their structure allows it, here or in ``jobs`` processes), and a batch member is
bit-identical to the same run alone, so a trial's objective never depends on the
batch it ran in. A deterministic scenario (nothing random in it) gives the same run
for every seed: it runs once per trial, on the first seed.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import yaml

from .space import TuneError, TuningSpace, draws_for, finite, held_out_seeds, tuning_seeds


@dataclass
class Evaluation:
    """One trial's outcome: its objective, the per-seed values, the runs' rows and the seconds simulated."""

    objective: float
    per_seed: list[float]
    rows: list[dict]  # per seed run: the sweep row (status, seed, every metric by path)
    simulated_seconds: float

    @property
    def statuses(self) -> list[str]:
        return [str(r.get("status")) for r in self.rows]


def run_objective(row: dict, space: TuningSpace) -> float:
    """The objective of one run (a row of sweep results): ``sum(weight * metric)``, else ``failed``.

    A run that did not end ok (diverged, invalid, interrupted), or a term that has no
    finite value (a settling time that never came, a NaN), gives ``objective.failed``.
    """
    failed = float(space.objective.failed)
    if row.get("status") != "ok":
        return failed
    total = 0.0
    for term in space.objective.terms:
        value = row.get(term.metric)
        if not finite(value):
            return failed
        total += float(term.weight) * float(value)
    return total if math.isfinite(total) else failed


def aggregate(values: Sequence[float], space: TuningSpace) -> float:
    """The seeds' values as one number: their mean, max or a quantile (numpy's linear interpolation)."""
    how = space.objective.aggregate
    if how == "mean":
        return float(sum(values) / len(values))  # summed in seed order: the same bits wherever it runs
    if how == "max":
        return float(max(values))
    return float(np.quantile(np.asarray(values, dtype=float), how.quantile))


def resolve_seeds(space: TuningSpace, seeds: Sequence[int] | str) -> list[int]:
    if isinstance(seeds, str):
        if seeds not in ("tuning", "held_out"):
            raise TuneError(f"seeds: expected a list of seeds, 'tuning' or 'held_out', got {seeds!r}")
        return tuning_seeds(space) if seeds == "tuning" else held_out_seeds(space)
    chosen = [int(s) for s in seeds]
    if not chosen:
        raise TuneError("seeds: expected at least one seed")
    return chosen


def is_stochastic(loaded) -> bool:
    """Whether a seed changes the scenario's runs (a random disturbance or signal, parameter draws aside)."""
    from ..scenario import build

    return bool(build(loaded).stochastic)


def evaluate_trials(loaded, space: TuningSpace, trials: Sequence[dict[str, float]], seeds: Sequence[int], *,
                    jobs: int = 1, stochastic: bool | None = None, pool=None,
                    on_runs: Callable[[int], None] | None = None) -> list[Evaluation]:
    """Every trial's :class:`Evaluation` on ``seeds`` (values by key path), run as sweep chunks.

    Parameters
    ----------
    loaded : fuzzy_sm.scenario.LoadedScenario
    trials : sequence of dict
        Per trial, key path -> value (``{}``: the scenario as given).
    seeds : sequence of int
        The evaluation seeds, in the order the aggregate sums them.
    jobs : int
        Chunks in this many processes (``pool``: an open :func:`~fuzzy_sm.sweep.worker_pool` of them).
    stochastic : bool, optional
        Whether seeds change a run (default: asked of the built scenario); when not, and
        the space has no draws, each trial runs once, on the first seed.
    """
    from ..sweep import _chunk_size, execute_chunk

    if stochastic is None:
        stochastic = is_stochastic(loaded)
    used = list(seeds) if stochastic or space.draws else list(seeds)[:1]
    rows = []
    for t, values in enumerate(trials):
        for s, seed in enumerate(used):
            rows.append((t * len(used) + s, seed, {**draws_for(space, seed), **values}))
    # One chunk per process (a batch steps together), within the sweep's cap of 64 runs and 256 MB of logs.
    size = min(_chunk_size(loaded, None, 10**9, 1), math.ceil(len(rows) / jobs))
    chunks = [rows[i : i + size] for i in range(0, len(rows), size)]
    results: dict[int, dict] = {}
    if jobs > 1 and len(chunks) > 1:
        from concurrent.futures import as_completed

        from ..sweep import worker_pool
        from ..sweep.execution import _single_threaded

        with (contextlib.nullcontext(pool) if pool is not None else worker_pool(jobs, _single_threaded)) as workers:
            futures = [workers.submit(execute_chunk, loaded.text, str(loaded.path), chunk, 1) for chunk in chunks]
            for future in as_completed(futures):
                done = future.result()
                results.update((r["run"], r) for r in done)
                if on_runs:
                    on_runs(len(done))
    else:
        for chunk in chunks:
            done = execute_chunk(loaded.text, str(loaded.path), chunk, 0)
            results.update((r["run"], r) for r in done)
            if on_runs:
                on_runs(len(done))
    out = []
    for t in range(len(trials)):
        mine = [results[t * len(used) + s] for s in range(len(used))]
        per_seed = [run_objective(r, space) for r in mine]
        seconds = sum(float(r["simulated_time"]) for r in mine if finite(r.get("simulated_time")))
        out.append(Evaluation(aggregate(per_seed, space), per_seed, mine, seconds))
    return out


def check_space(loaded, space: TuningSpace) -> None:
    """Refuse, before anything runs, a space whose paths the scenario cannot take (a misspelt gain).

    The scenario is built with every tuned field at its range's middle (geometric for a
    log range) and every drawn field at its first seed's draw.
    """
    from pydantic import ValidationError

    from ..scenario import LoadedScenario, ScenarioError, _validation_error, build, validate_scenario
    from ..sweep import SweepError, variant

    where = space.path or space.name
    middle = {path: (math.sqrt(b.low * b.high) if b.logarithmic else 0.5 * (b.low + b.high))
              for path, b in space.parameters.items()}
    base = yaml.safe_load(loaded.text)
    drawn = draws_for(space, tuning_seeds(space)[0])
    for path, value in {**drawn, **middle}.items():
        field = f"{'draws' if path in drawn else 'parameters'}.{path}"
        try:
            data = variant(base, {path: value}, loaded.config.seed)
            build(LoadedScenario(validate_scenario(data), loaded.path, yaml.safe_dump(data, sort_keys=False)))
        except SweepError as err:
            raise TuneError(f"{where}: {field}: {err}") from None
        except (ValidationError, ScenarioError) as err:
            error = _validation_error(loaded.path, err) if isinstance(err, ValidationError) else err
            reason = f"{error.field}: {error.message}" if error.field else error.message
            raise TuneError(f"{where}: {field}: the scenario {loaded.name} cannot take it ({reason})") from None


def check_metrics(rows_columns: set[str], space: TuningSpace) -> None:
    """Refuse an objective term that names no metric of the scenario's ``metrics.json``."""
    for i, term in enumerate(space.objective.terms):
        if term.metric not in rows_columns:
            known = sorted(c for c in rows_columns if c.startswith(("outputs.", "control.", "controller.")))
            raise TuneError(f"{space.path or space.name}: objective.terms[{i}].metric: no metric {term.metric!r} "
                            f"in the scenario's metrics; expected one of: {', '.join(known)}")
