"""The search: an Optuna study in the folder's SQLite file, asked and told in batches, resumable (docs/tuning.md).

Optuna's samplers keep their random state in memory only, so a resumed study would
not draw what the uninterrupted one draws. Here every batch is sampled afresh from
what is stored: an in-memory study holding the stored trials of the earlier batches
(in order), a sampler seeded from ``(seed, batch index)``, ``batch`` trials asked of
it. Only evaluated trials reach the SQLite study (``study.db``), each with its batch
and slot: a tune killed mid-batch left nothing of that batch there (or, killed while
saving it, its first slots, which the resumed tune finds identical and keeps), so a
killed and resumed tune asks, evaluates and stores exactly the trials of an
uninterrupted one. A larger budget continues a study: its trials are a prefix.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MachineError
from .evaluation import evaluate_trials
from .space import TuneError, TuningSpace

STUDY_FILE, STUDY_NAME = "study.db", "tune"


def optuna_module():
    """Optuna, quiet (it logs every trial to stderr by default); a one-line error when it is not installed."""
    try:
        import optuna
    except ImportError:
        raise TuneError('fuzzy-sm tune needs Optuna: pip install "fuzzy_sm[tune]" '
                        '(or pip install optuna cmaes)') from None
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    return optuna


@dataclass
class Trial:
    """One stored trial: its number, batch and slot, values by key path, objective and per-seed outcome."""

    number: int
    batch: int
    slot: int
    values: dict[str, float]
    objective: float
    per_seed: list[float]
    statuses: list[str]
    simulated_seconds: float


def distributions(space: TuningSpace) -> dict:
    optuna = optuna_module()
    return {path: optuna.distributions.FloatDistribution(float(b.low), float(b.high), log=b.logarithmic)
            for path, b in space.parameters.items()}


def batch_seed(seed: int, batch: int) -> int:
    """The sampler's seed of one batch: a function of the tune's seed and the batch index alone."""
    return int(np.random.SeedSequence(seed, spawn_key=(batch,)).generate_state(1)[0])


def make_sampler(space: TuningSpace, seed: int):
    optuna = optuna_module()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Optuna's ExperimentalWarning on some samplers' options
        if space.sampler == "tpe":
            return optuna.samplers.TPESampler(seed=seed)
        try:
            import cmaes  # noqa: F401 (Optuna's CMA-ES sampler imports it on first use)
        except ImportError:
            raise TuneError(f"{space.path or space.name}: sampler: cmaes needs the cmaes package: "
                            'pip install "fuzzy_sm[tune]" (or pip install cmaes)') from None
        return optuna.samplers.CmaEsSampler(seed=seed, popsize=space.batch if space.batch > 1 else None)


def open_study(folder: Path, fingerprint: str, force: bool):
    """The folder's study (created when new); another tune's study is refused unless ``force``."""
    optuna = optuna_module()
    path = Path(folder).resolve() / STUDY_FILE
    if force:
        path.unlink(missing_ok=True)
    try:
        study = optuna.create_study(storage=f"sqlite:///{path}", study_name=STUDY_NAME, direction="minimize",
                                    load_if_exists=True)
    except Exception as err:  # sqlalchemy's errors: a file that is not a database, a locked or read-only one
        if isinstance(err, OSError):
            raise MachineError.from_os_error(err, path) from None
        raise MachineError(f"{path}: cannot open the study ({type(err).__name__}: "
                           f"{' '.join(str(err).split())[:200]})") from None
    stamp = study.user_attrs.get("fingerprint")
    if stamp is None:
        study.set_user_attr("fingerprint", fingerprint)
    elif stamp != fingerprint:
        raise TuneError(f"{folder} holds another tune (a different scenario, space or seed); "
                        "use --force (force=True) or another --out")
    return study


def fingerprint(loaded, space: TuningSpace, seed: int) -> str:
    """What a tune's trials depend on: the scenario as validated, the space (but its text and comments) and the seed."""
    unchanging = {"description": True, "paper": True, "expect": True,
                  "simulation": {"max_steps": True, "max_substeps": True}}
    digest = hashlib.sha256(loaded.config.model_dump_json(exclude=unchanging).encode())
    digest.update(space.model_dump_json(exclude={"name", "description", "scenario", "held_out_seeds"}).encode())
    digest.update(json.dumps({"seed": int(seed)}).encode())
    return digest.hexdigest()[:16]


def stored_trials(study) -> list[Trial]:
    """The study's trials in batch and slot order (each slot once)."""
    optuna = optuna_module()
    found: dict[tuple[int, int], Trial] = {}
    for frozen in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)):
        a = frozen.user_attrs
        key = (int(a["batch"]), int(a["slot"]))
        found.setdefault(key, Trial(-1, *key, dict(frozen.params), float(frozen.value), list(a["per_seed"]),
                                    list(a["statuses"]), float(a["simulated_seconds"])))
    ordered = [found[k] for k in sorted(found)]
    for number, trial in enumerate(ordered):
        trial.number = number
    return ordered


def _history(study, before_batch: int) -> list:
    optuna = optuna_module()
    frozen = [t for t in study.get_trials(deepcopy=True, states=(optuna.trial.TrialState.COMPLETE,))
              if int(t.user_attrs["batch"]) < before_batch]
    seen, kept = set(), []
    for trial in sorted(frozen, key=lambda t: (t.user_attrs["batch"], t.user_attrs["slot"], t.number)):
        key = (trial.user_attrs["batch"], trial.user_attrs["slot"])
        if key not in seen:
            seen.add(key)
            kept.append(trial)
    return kept


def ask_batch(study, space: TuningSpace, seed: int, batch: int, count: int) -> tuple[object, list]:
    """Sample batch ``batch``'s first ``count`` trials from the stored history; the in-memory study and its trials."""
    optuna = optuna_module()
    memory = optuna.create_study(direction="minimize", sampler=make_sampler(space, batch_seed(seed, batch)))
    memory.add_trials(_history(study, batch))
    dists = distributions(space)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        asked = [memory.ask(dists) for _ in range(count)]
    return memory, asked


def run_search(study, loaded, space: TuningSpace, budget: int, seed: int, seeds: list[int], *, jobs: int = 1,
               pool=None, stochastic: bool, on_batch: Callable[[int, int, float], None] | None = None,
               on_runs: Callable[[int], None] | None = None) -> list[Trial]:
    """Run every batch the budget needs that the study lacks; the first ``budget`` stored trials.

    ``pool``: an open :func:`~fuzzy_sm.sweep.worker_pool` of ``jobs`` processes, kept over the batches.
    """
    from ..stops import deferred

    started = time.perf_counter()
    batches = math.ceil(budget / space.batch)
    for b in range(batches):
        count = min(space.batch, budget - b * space.batch)
        have = {t.slot: t for t in stored_trials(study) if t.batch == b}
        if all(slot in have for slot in range(count)):
            continue
        memory, asked = ask_batch(study, space, seed, b, count)
        for slot, trial in have.items():  # a batch saved in part: its saved slots must be what is drawn again
            if slot < count and trial.values != asked[slot].params:
                raise TuneError(f"the study's batch {b} does not match what this tune draws; use --force")
        missing = [slot for slot in range(count) if slot not in have]
        results = evaluate_trials(loaded, space, [asked[s].params for s in missing], seeds, jobs=jobs, pool=pool,
                                  stochastic=stochastic, on_runs=on_runs)
        with deferred():  # a batch is saved whole (a kill meanwhile leaves its first slots)
            for slot, result in zip(missing, results, strict=True):
                trial = asked[slot]
                for key, value in (("batch", b), ("slot", slot), ("per_seed", result.per_seed),
                                   ("statuses", result.statuses), ("simulated_seconds", result.simulated_seconds)):
                    trial.set_user_attr(key, value)
                memory.tell(trial, result.objective)
                study.add_trial(memory.trials[trial.number])
            study.set_user_attr("wall_seconds", float(study.user_attrs.get("wall_seconds", 0.0))
                                + time.perf_counter() - started)
            started = time.perf_counter()
        if on_batch:
            done = len([t for t in stored_trials(study) if t.number < budget])
            on_batch(min(done, budget), budget, best_of(stored_trials(study)[:budget]).objective)
    return stored_trials(study)[:budget]


def best_of(trials: list[Trial]) -> Trial:
    """The trial of the lowest objective; of equal ones, the first."""
    return min(trials, key=lambda t: (t.objective, t.number))
