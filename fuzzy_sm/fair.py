"""Equal-budget comparisons: tune every contender alike, then judge them on held-out seeds (docs/tuning.md).

``fuzzy-sm compare A B --tune SPACE_A SPACE_B --budget N`` (and
``fuzzy_sm.compare([A, B], tune=[SPACE_A, SPACE_B], budget=N)``):

1. the spaces must share the objective, the tuning seeds and the held-out seeds (a
   comparison on equal terms); anything else is one line naming the space and the field;
2. each contender is tuned with the same budget ``N`` (trials, each one run per tuning
   seed) and the same sampler seed, into ``DIR/tune/<name>/`` (:func:`fuzzy_sm.tune.tune_scenario`:
   a folder already there is resumed or reused); where no trial beats the published gains on
   the tuning seeds, the published gains are the contender's tuned ones (tuning never makes a
   contender worse on the seeds it sees, whoever it is);
3. every contender runs untuned and tuned (``<name>_tuned``) on the held-out seeds, never
   used in tuning, as one :func:`fuzzy_sm.compare.compare` into ``DIR``: the table and
   the plot show the untuned and the tuned runs side by side;
4. ``DIR/comparison.md`` starts with the budget spent (trials, runs, simulated seconds per
   contender), the seeds, the tuned gains beside the untuned ones and each run's objective
   on the held-out seeds; ``DIR/tuned.json`` holds the same as data.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from .compare import Comparison, compare, lookup, seeds_text
from .errors import InputError
from .scenario import LoadedScenario, load_scenario_data

TUNED_SUFFIX = "_tuned"


@dataclass
class Contender:
    """One contender of an equal-budget comparison: its space, the tune's result and both scenarios."""

    space: object  # fuzzy_sm.tune.TuningSpace
    untuned: LoadedScenario
    tuned: LoadedScenario  # named <name>_tuned
    result: object  # fuzzy_sm.tune.Outcome
    objectives: tuple[float, float] = (float("nan"), float("nan"))  # (untuned, tuned) on the held-out seeds

    @property
    def kept_published(self) -> bool:
        """No trial beat the published gains on the tuning seeds: they stand as the tuned ones."""
        return not improved(self.result)

    @property
    def best(self) -> dict:
        """The tuned gains by key path (the published values where they were kept)."""
        if not self.kept_published:
            return dict(self.result.best)
        data = yaml.safe_load(self.untuned.text)
        return {path: _at(data, path) for path in self.result.best}


@dataclass
class TunedComparison:
    """The held-out comparison of untuned and tuned contenders, and what tuning each one cost."""

    comparison: Comparison  # columns: a, a_tuned, b, b_tuned, ...
    contenders: list[Contender]
    budget: int
    tuning_seeds: list[int]
    held_out_seeds: list[int]
    table: str  # the markdown of DIR/comparison.md
    files: dict[str, Path]

    def metrics(self, name: str, tuned: bool) -> dict:
        """The held-out metrics (aggregated over seeds where stochastic) of one contender, untuned or tuned."""
        wanted = name + (TUNED_SUFFIX if tuned else "")
        return next(r.metrics for r in self.comparison.results if r.setup.scenario.name == wanted)


def improved(outcome) -> bool:
    """Whether a tune's best trial beat the published gains on the tuning seeds."""
    return outcome.best_objective < outcome.untuned_objective


def check_equal_terms(spaces: Sequence) -> tuple[list[int], list[int]]:
    """The shared ``(tuning seeds, held-out seeds)`` of the spaces; an :class:`InputError` where they differ.

    Contenders compared on equal budget are tuned on the same objective and seeds and
    judged on the same held-out seeds, which the tuning never saw.
    """
    from .tune.space import held_out_seeds, tuning_seeds

    first = spaces[0]
    for space in spaces[1:]:
        for field, mine, theirs in (("objective", space.objective.model_dump(), first.objective.model_dump()),
                                    ("seeds", tuning_seeds(space), tuning_seeds(first)),
                                    ("held_out_seeds", held_out_seeds(space), held_out_seeds(first))):
            if mine != theirs:
                raise InputError(f"{_where(space)}: {field}: differs from {_where(first)}'s; an equal-budget "
                                 "comparison needs the same objective, tuning seeds and held-out seeds")
    tuning, held_out = tuning_seeds(first), held_out_seeds(first)
    shared = set(tuning) & set(held_out)
    if shared:
        raise InputError(f"{_where(first)}: held_out_seeds: seed {min(shared)} is also a tuning seed")
    return tuning, held_out


def _where(space) -> str:
    return str(space.path) if getattr(space, "path", None) else space.name


def renamed(loaded: LoadedScenario, name: str) -> LoadedScenario:
    """The same scenario under another name (its run folder), read from its own text."""
    data = yaml.safe_load(loaded.text)
    data["name"] = name
    return load_scenario_data(data, loaded.path)


def flat_row(document: dict, prefix: str = "") -> dict:
    """A ``metrics.json`` document as one row keyed by metric path (``outputs.x1.iae``), as a sweep's results."""
    row = {}
    for key, value in document.items():
        if isinstance(value, dict):
            row.update(flat_row(value, f"{prefix}{key}."))
        else:
            row[prefix + key] = value
    return row


def held_out_objective(documents: Sequence[dict], space) -> float:
    """The space's objective over one scenario's held-out runs (``metrics.json`` per seed)."""
    from .tune.evaluation import aggregate, run_objective

    return aggregate([run_objective(flat_row(d), space) for d in documents], space)


def compare_tuned(scenarios: Sequence[LoadedScenario], spaces: Sequence, budget: int, out_dir: Path, *,
                  seed: int = 0, jobs: int = 1, video: bool = False, fresh: bool = False,
                  on_run: Callable[[str, int | None, dict, bool], None] | None = None,
                  on_batch: Callable[[str, int, int, float], None] | None = None) -> TunedComparison:
    """Tune every scenario with its space on the same budget, then compare untuned and tuned on held-out seeds.

    Parameters
    ----------
    scenarios : sequence of LoadedScenario
        The contenders, two or more, with different names.
    spaces : sequence of TuningSpace, str or path
        One per scenario, in the same order (a bundled space's name, a file, or a loaded space).
    budget : int
        Trials per contender (each trial one run per tuning seed), the same for all.
    out_dir : pathlib.Path
        The comparison's folder: the tunes in ``tune/<name>/``, the held-out runs in ``<name>/``
        and ``<name>_tuned/``.
    seed : int
        The sampler's seed, the same for every contender.
    on_run, on_batch : callable, optional
        ``on_run(name, seed, metrics, reused)`` as each held-out run finishes;
        ``on_batch(name, trials_done, budget, best_objective)`` as each contender's tune advances.

    Raises
    ------
    fuzzy_sm.errors.InputError
        Not one space per scenario, spaces that do not share objective and seeds, a budget below 1.
    fuzzy_sm.errors.Interrupted
        Ctrl-C: the finished trials and runs are kept; the same call resumes.
    """
    from .tune import load_space, tune_scenario

    if len(spaces) != len(scenarios):
        raise InputError(f"--tune: expected one tuning space per scenario ({len(scenarios)}), got {len(spaces)}")
    if budget < 1:
        raise InputError(f"--budget: expected at least 1 trial, got {budget}")
    spaces = [load_space(s) for s in spaces]
    tuning, held_out = check_equal_terms(spaces)
    out_dir = Path(out_dir)
    contenders = []
    for loaded, space in zip(scenarios, spaces, strict=True):
        advance = (lambda done, total, best, name=loaded.name: on_batch(name, done, total, best)) if on_batch else None
        result = tune_scenario(loaded, space, budget, out=out_dir / "tune" / loaded.name, seed=seed, jobs=jobs,
                               on_batch=advance)
        best = result.loaded if improved(result) else loaded
        contenders.append(Contender(space, loaded, renamed(best, loaded.name + TUNED_SUFFIX), result))
    runs = [s for c in contenders for s in (c.untuned, c.tuned)]
    comparison = compare(runs, out_dir, video=video, seeds=held_out, jobs=jobs, fresh=fresh, on_run=on_run)
    documents = {r.setup.scenario.name: (r.runs or [r.metrics]) for r in comparison.results}
    for c in contenders:
        c.objectives = (held_out_objective(documents[c.untuned.name], c.space),
                        held_out_objective(documents[c.tuned.name], c.space))
    tuned = TunedComparison(comparison, contenders, budget, tuning, held_out, "", dict(comparison.files))
    tuned.table = budget_block(tuned) + "\n" + comparison.table
    names = " vs ".join(c.untuned.name for c in contenders)
    tuned.files["table"].write_text(f"# {names}, untuned and tuned on equal budget\n\n{tuned.table}")
    tuned.files["tuned"] = out_dir / "tuned.json"
    tuned.files["tuned"].write_text(json.dumps(summary(tuned), indent=2) + "\n")
    return tuned


def _number(value) -> str:
    return "-" if value is None else f"{value:.4g}" if isinstance(value, float) else str(value)


def budget_block(tuned: TunedComparison) -> str:
    """The markdown saying what tuning cost each contender, on which seeds, and what it found."""
    lines = [f"Every contender tuned with the same budget: {tuned.budget} trials, the same objective and "
             f"tuning seeds ({seeds_text(tuned.tuning_seeds)}); every column below ran on the held-out seeds "
             f"{seeds_text(tuned.held_out_seeds)}, never used in tuning (a deterministic scenario runs once).", "",
             "| contender | trials | runs | simulated [s] | objective, untuned | objective, tuned |",
             "|---|---|---|---|---|---|"]
    for c in tuned.contenders:
        r = c.result
        lines.append(f"| {c.untuned.name} | {r.evaluations} | {runs_of(r)} | {r.simulated_seconds:.4g} | "
                     f"{c.objectives[0]:.4g} | {c.objectives[1]:.4g} |")
    lines += ["", "| contender | gain | untuned | tuned |", "|---|---|---|---|"]
    for c in tuned.contenders:
        untuned = yaml.safe_load(c.untuned.text)
        kept = " (published kept: no trial beat it)" if c.kept_published else ""
        for path, value in c.best.items():
            lines.append(f"| {c.untuned.name} | `{path}` | {_number(_at(untuned, path))} | {_number(value)}{kept} |")
    return "\n".join(lines) + "\n"


def runs_of(outcome) -> int:
    """The runs a tune spent: its trials times the runs per trial (one for a deterministic scenario)."""
    return int(outcome.summary["budget"]["runs"])


def _at(data: dict, path: str):
    """The value at a space's key path (``controller.K[0]``) in a scenario's raw data, or ``None``."""
    import re

    steps = [m.group(1) if m.group(1) is not None else int(m.group(2))
             for m in re.finditer(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]", path)]
    for step in steps:
        if isinstance(step, int):
            if not isinstance(data, list) or step >= len(data):
                return None
            data = data[step]
        elif isinstance(data, dict) and step in data:
            data = data[step]
        else:
            return None
    return data


def summary(tuned: TunedComparison) -> dict:
    """``tuned.json``: the budget, the seeds, and per contender its best gains and held-out objectives."""
    return {"budget": tuned.budget, "tuning_seeds": tuned.tuning_seeds, "held_out_seeds": tuned.held_out_seeds,
            "contenders": [{"scenario": c.untuned.name, "space": c.space.name, "best": c.best,
                            "kept_published": c.kept_published,
                            "trials": c.result.evaluations, "runs": runs_of(c.result),
                            "simulated_seconds": c.result.simulated_seconds,
                            "tune_objective": {"untuned": c.result.untuned_objective, "best": c.result.best_objective},
                            "held_out_objective": {"untuned": c.objectives[0], "tuned": c.objectives[1]},
                            "status": {"untuned": lookup(tuned.metrics(c.untuned.name, False), ("status",)),
                                       "tuned": lookup(tuned.metrics(c.untuned.name, True), ("status",))}}
                           for c in tuned.contenders]}
