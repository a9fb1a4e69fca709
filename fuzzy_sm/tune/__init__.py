"""Fair tuning: search a scenario's gains within stated bounds to minimise a stated objective (docs/tuning.md).

``fuzzy-sm tune SCENARIO --space SPACE --budget N`` and :func:`fuzzy_sm.tune` run an
Optuna study (TPE or CMA-ES) over the fields a tuning space names
(:mod:`.space`), each trial evaluated on the space's seeds as chunks of the sweep
engine (:mod:`.evaluation`), batches of trials asked and told so that a killed tune
resumes to the very trials of an uninterrupted one (:mod:`.search`), and the
results written as ``best.yaml``, ``trials.csv``, plots, ``summary.md`` and
``tune.json`` (:mod:`.outputs`). :func:`evaluate` gives the objective of one
scenario on given seeds (the held-out evaluation of ``compare --tune``).

Each module imports only those named before it; this one ties them together.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import Interrupted
from .evaluation import Evaluation, aggregate, check_metrics, check_space, evaluate_trials, is_stochastic, \
    resolve_seeds, run_objective
from .outputs import get_path, tuned_data, write_all
from .search import STUDY_FILE, Trial, best_of, fingerprint, open_study, optuna_module, run_search, stored_trials
from .space import Bound, Objective, TuneError, TuningSpace, draws_for, held_out_seeds, load_space, space_names, \
    tuning_seeds


def _loaded(scenario):
    """A :class:`~fuzzy_sm.scenario.LoadedScenario` from one, a ``fuzzy_sm.Scenario``, a bundled name or a path."""
    from .. import bundled
    from ..scenario import LoadedScenario, load_scenario

    if isinstance(scenario, LoadedScenario):
        return scenario
    if hasattr(scenario, "loaded"):
        return scenario.loaded
    return load_scenario(bundled.resolve(scenario) if isinstance(scenario, str) else Path(scenario))


def evaluate(scenario, space: TuningSpace | str | Path, seeds: Sequence[int] | str = "held_out", *,
             jobs: int = 1) -> float:
    """The objective of one scenario, as given, on ``seeds`` (the space's terms, failure value and aggregate).

    Parameters
    ----------
    scenario : fuzzy_sm.Scenario, LoadedScenario, str or pathlib.Path
    space : TuningSpace, str or pathlib.Path
        A loaded space, or what :func:`load_space` takes.
    seeds : sequence of int, or ``"tuning"`` or ``"held_out"``
        The evaluation seeds (default: the space's held-out seeds).
    jobs : int
        Runs in this many processes.
    """
    loaded, space = _loaded(scenario), load_space(space)
    return evaluate_trials(loaded, space, [{}], resolve_seeds(space, seeds), jobs=jobs)[0].objective


@dataclass
class Outcome:
    """What a tune found (:class:`fuzzy_sm.TuneResult` wraps it with a :class:`fuzzy_sm.Scenario`)."""

    best: dict[str, float]
    best_objective: float
    untuned_objective: float
    loaded: object  # the LoadedScenario of the best gains (named <name>_tuned)
    folder: Path | None
    evaluations: int
    simulated_seconds: float
    space: TuningSpace
    trials: list[Trial]
    summary: dict
    files: dict[str, Path]


def tune_scenario(scenario, space, budget: int, *, out: str | Path | None = None, seed: int = 0, jobs: int = 1,
                  force: bool = False, command: str | None = None,
                  on_batch: Callable[[int, int, float], None] | None = None,
                  on_runs: Callable[[int], None] | None = None) -> Outcome:
    """Run (or continue) a tune; see :func:`fuzzy_sm.tune` for the parameters.

    Raises
    ------
    TuneError
        A bad space, budget or seed, or a folder holding another tune.
    fuzzy_sm.errors.Interrupted
        Ctrl-C: the finished batches are kept in ``study.db``; the same call continues.
    """
    if not isinstance(budget, int) or isinstance(budget, bool) or budget < 1:
        raise TuneError(f"budget: expected a whole number of trials >= 1, got {budget!r}")
    if not isinstance(jobs, int) or jobs < 1:
        raise TuneError(f"jobs: expected a whole number >= 1, got {jobs!r}")
    arguments = (scenario, space, budget, out, seed, jobs, force, command, on_batch, on_runs)
    if out is None:
        return _tune(*arguments)
    from ..locks import folder_lock

    with folder_lock(Path(out), "fuzzy-sm tune"):  # one writer per folder (fuzzy_sm.locks)
        return _tune(*arguments)


def _tune(scenario, space, budget: int, out, seed: int, jobs: int, force: bool, command: str | None, on_batch,
          on_runs) -> Outcome:
    """:func:`tune_scenario` once its folder, if any, is locked."""
    loaded, space = _loaded(scenario), load_space(space)
    optuna = optuna_module()
    check_space(loaded, space)
    seeds = tuning_seeds(space)
    stochastic = is_stochastic(loaded)
    folder = None
    if out is not None:
        from ..files import writable_folder

        folder = writable_folder(Path(out))
        if force:
            for name in ("trials.csv", "best.yaml", "convergence.png", "slices.png", "summary.md", "tune.json"):
                (folder / name).unlink(missing_ok=True)
        study = open_study(folder, fingerprint(loaded, space, seed), force)
    else:
        study = optuna.create_study(direction="minimize")
    started = time.perf_counter()
    try:
        with _pool(jobs) as pool:  # one set of processes for every batch
            untuned = study.user_attrs.get("untuned")
            if untuned is None:
                result = evaluate_trials(loaded, space, [{}], seeds, jobs=jobs, pool=pool, stochastic=stochastic,
                                         on_runs=on_runs)[0]
                if any(r.get("status") != "invalid" for r in result.rows):
                    check_metrics({k for r in result.rows for k in r}, space)
                # The path of the scenario's runs (docs/engine.md, "Which path a run took"); the trials vary
                # numbers only, and their runs take the same.
                ran = next((r for r in result.rows if r.get("engine_path")), {})
                untuned = {"objective": result.objective, "per_seed": result.per_seed, "statuses": result.statuses,
                           "simulated_seconds": result.simulated_seconds,
                           "engine": {"path": ran.get("engine_path") or None, "reason": ran.get("engine_reason") or None}}
                study.set_user_attr("untuned", untuned)
            trials = run_search(study, loaded, space, budget, seed, seeds, jobs=jobs, pool=pool,
                                stochastic=stochastic, on_batch=on_batch, on_runs=on_runs)
    except KeyboardInterrupt:
        kept = len(stored_trials(study))
        where = f"{folder / STUDY_FILE}" if folder else "the study in memory"
        raise Interrupted(f"{where}: interrupted; {kept} of {budget} trials are kept"
                          + (" there; the same command continues" if folder else "")) from None
    best = best_of(trials)
    summary = _summary(loaded, space, trials, best, untuned, seed, seeds, study, started,
                       command or _command(loaded, space, budget, seed, out))
    from ..scenario import load_scenario_data

    tuned = load_scenario_data(tuned_data(loaded, best.values), loaded.path)
    files = write_all(loaded, space, trials, seeds, summary, folder) if folder is not None else {}
    if folder is not None:
        files["study"] = folder / STUDY_FILE
    return Outcome(best.values, best.objective, untuned["objective"], tuned, folder, len(trials),
                   summary["budget"]["simulated_seconds"], space, trials, summary, files)


def _summary(loaded, space: TuningSpace, trials: list[Trial], best: Trial, untuned: dict, seed: int,
             seeds: list[int], study, started: float, command: str) -> dict:
    """The document of ``tune.json``: budget, best, untuned, seeds, objective, wall time, command."""
    import yaml

    base = yaml.safe_load(loaded.text)
    return {
        "scenario": loaded.name, "scenario_path": _shown_path(loaded.path), "space": space.name,
        "space_path": _shown_path(space.path) if space.path else None, "sampler": space.sampler, "seed": seed,
        "batch": space.batch,
        "budget": {"trials": len(trials), "runs": sum(len(t.per_seed) for t in trials),
                   "simulated_seconds": sum(t.simulated_seconds for t in trials)},
        "seeds": seeds, "runs_per_trial": len(trials[0].per_seed), "held_out_seeds": held_out_seeds(space),
        "objective": space.objective.model_dump(mode="json"),
        "best": {"trial": best.number, "objective": best.objective, "values": best.values, "per_seed": best.per_seed},
        "untuned": {**untuned, "values": {p: get_path(base, p) for p in space.parameters}},
        "wall_seconds": float(study.user_attrs.get("wall_seconds", time.perf_counter() - started)),
        "fingerprint": fingerprint(loaded, space, seed),
        "command": command,
    }


def _pool(jobs: int):
    """``jobs`` worker processes (the sweep's pool: Ctrl-C left to this process), or nothing for one job."""
    if jobs <= 1:
        return contextlib.nullcontext(None)
    from ..sweep import worker_pool
    from ..sweep.execution import _single_threaded

    return worker_pool(jobs, _single_threaded)


def default_folder(loaded, space: TuningSpace) -> Path:
    """``runs/<scenario>_tune_<space>/``."""
    return Path("runs") / f"{loaded.name}_tune_{space.name}"


def _shown_path(path) -> str:
    try:
        return os.path.relpath(Path(path).resolve())
    except ValueError:
        return str(path)


def _command(loaded, space: TuningSpace, budget: int, seed: int, out) -> str:
    words = ["fuzzy-sm", "tune", _shown_path(loaded.path), "--space",
             _shown_path(space.path) if space.path else space.name, "--budget", str(budget), "--seed", str(seed)]
    if out is not None:
        words += ["--out", str(out)]
    try:
        as_filed = Path(loaded.path).read_text() == loaded.text
    except (OSError, UnicodeDecodeError):
        as_filed = False
    return shlex.join(words) + ("" if as_filed else " (on the scenario as changed in Python, not as filed)")


__all__ = ["STUDY_FILE", "Bound", "Evaluation", "Objective", "Outcome", "Trial", "TuneError", "TuningSpace", "aggregate",
           "best_of", "default_folder", "draws_for", "evaluate", "evaluate_trials", "fingerprint", "held_out_seeds",
           "load_space", "open_study", "optuna_module", "run_objective", "space_names", "stored_trials",
           "tune_scenario", "tuning_seeds"]


# Also callable: fuzzy_sm.tune(...) is fuzzy_sm.api.tune(...) (fuzzy_sm/_callable.py says why).
from .._callable import make_callable as _make_callable  # noqa: E402

_make_callable(__name__, "fuzzy_sm.api:tune")
