"""Running contenders up a ladder: every contender x level, reused when nothing changed, judged (docs/ladder.md).

A *rung* is one contender's scenario on one level (:func:`~.definition.level_text`).
Its run folder is ``RUNS/<ladder>/<level>/<scenario>/``, the folder of an ordinary
``fuzzy-sm run`` (without plot, trajectory or video): a folder that already holds a
finished run of exactly that text, seed and code is reused
(:func:`fuzzy_sm.runner.finished`). Independent rungs run in ``jobs`` processes; a
Ctrl-C keeps every finished rung (the same command resumes) and raises
:class:`~fuzzy_sm.errors.Interrupted`. A run that diverges is a result of the ladder
(the level where that controller breaks), never a failure of it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass, field
from pathlib import Path

from .. import runner
from ..errors import Interrupted
from ..scenario import LoadedScenario, ScenarioError, build, load_scenario_text
from .definition import Ladder, LadderError, fingerprint, level_text

#: The order a paper's contenders are reported in (as on the reproduction pages).
ROLE_ORDER = {"proposed": 0, "comparison": 1, "rival": 2, "ablation": 3}


@dataclass
class Outcome:
    """One rung's result: its status, the metric of interest, and whether (and why) the controller broke."""

    status: str
    diverged_at: float | None
    value: float | None
    broken: bool
    why: str | None
    reused: bool = False


@dataclass
class LadderResult:
    """A ladder run by some contenders: ``outcomes[c][l]`` is contender ``c`` on level ``l``."""

    ladder: Ladder
    ladder_path: Path
    fingerprint: str
    contenders: list[str]
    roles: list[str | None]
    outcomes: list[list[Outcome]]
    notes: list[str] = field(default_factory=list)

    def breaks_at(self, c: int) -> int | None:
        """The first level at which contender ``c`` broke, or ``None`` where it survived every level."""
        return next((level for level, outcome in enumerate(self.outcomes[c]) if outcome.broken), None)


@dataclass
class _Rung:
    group: int
    contender: int
    level: int
    loaded: LoadedScenario
    setup: object
    folder: Path


def _number(value) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value)


def lookup(metrics: dict, path: str):
    value = metrics
    for key in path.split("."):
        if not isinstance(value, dict) or key not in value:
            return None
        value = value[key]
    return value


def judge(ladder: Ladder, metrics: dict) -> tuple[bool, str | None, list[str]]:
    """``(broken, why, unmeasured)`` of one run's ``metrics.json`` under ``ladder.breaks``.

    A status other than ``ok`` breaks; so does a metric above its ``above`` bound or
    below its ``below`` bound. A bound whose metric the run does not report
    (``unmeasured``) judges nothing: the report says so rather than guessing.
    """
    if metrics.get("status") != "ok":
        at = metrics.get("diverged_at") or metrics.get("stopped_at")
        return True, metrics.get("status", "no status") + (f" at {at:.3g} s" if isinstance(at, (int, float)) else ""), []
    unmeasured = []
    for bounds, beyond, word in ((ladder.breaks.above, lambda v, b: v > b, ">"),
                                 (ladder.breaks.below, lambda v, b: v < b, "<")):
        for path, bound in bounds.items():
            value = _number(lookup(metrics, path))
            if value is None:
                unmeasured.append(path)
            elif beyond(value, bound) or not math.isfinite(value):
                return True, f"{path} = {value:.3g} {word} {bound:g}", unmeasured
    return False, None, unmeasured


def _run_rung(text: str, path: str, folder: str) -> dict:
    """One rung, here or in a worker process: scenario text in, ``metrics.json``'s document out."""
    (Path(folder) / "run.json").unlink(missing_ok=True)  # no earlier stamp vouches for a half-rewritten folder
    outputs = runner.run(load_scenario_text(text, path), Path(folder), video=False)
    return outputs.metrics


def plan_rungs(groups: Sequence[tuple[Ladder, Path, str, Sequence[LoadedScenario]]], runs_dir: Path,
               prefixes: Sequence[str] | None = None) -> list[_Rung]:
    """Every rung of every group, each built (so a level that makes a bad scenario fails before any run).

    Group ``g``'s rungs run in ``runs_dir/prefixes[g]/<ladder>/<level>/<scenario>/`` (no prefix by default).

    Raises :class:`~.definition.LadderError`: ``LADDER: levels[i] (name) on SCENARIO: the scenario's error``.
    """
    rungs = []
    for g, (ladder, path, _, contenders) in enumerate(groups):
        for c, contender in enumerate(contenders):
            for index, level in enumerate(ladder.levels):
                try:
                    loaded = load_scenario_text(level_text(contender.text, level), contender.path)
                    setup = build(loaded)
                except ScenarioError as err:
                    raise LadderError(f"{path}: levels[{index}] ({level.name}) on {contender.name}: {err}") from None
                folder = Path(runs_dir) / (prefixes[g] if prefixes else "") / ladder.name / level.name / contender.name
                rungs.append(_Rung(g, c, index, loaded, setup, folder))
    return rungs


def run_ladders(groups: Sequence[tuple[Ladder, Path, str, Sequence[LoadedScenario]]], runs_dir: Path, *,
                jobs: int = 1, fresh: bool = False, on_run: Callable[[str, str, Outcome], None] | None = None,
                prefixes: Sequence[str] | None = None) -> list[LadderResult]:
    """Run (or reuse) every contender of every group up its ladder; one :class:`LadderResult` per group.

    Parameters
    ----------
    groups : sequence of (Ladder, Path, str, sequence of LoadedScenario)
        A ladder, its file and text (:func:`~.definition.load_ladder`), and the contenders to run up it.
    runs_dir : Path
        Where the rungs' run folders go (``<ladder>/<level>/<scenario>/`` inside).
    jobs : int
        Worker processes for the rungs that are not reused.
    fresh : bool
        Rerun even rungs whose folders are up to date.
    on_run : callable, optional
        ``on_run(scenario, level, outcome)`` as each rung finishes (reused ones first).
    prefixes : sequence of str, optional
        A folder per group inside ``runs_dir`` (a paper's id), so that groups never share a run folder.

    Raises
    ------
    LadderError
        A level that makes a contender an invalid scenario (before anything runs).
    Interrupted
        Ctrl-C; the finished rungs are kept.
    """
    from ..locks import folder_lock
    from ..sweep import ensure_writable_folder

    rungs = plan_rungs(groups, runs_dir, prefixes)
    ensure_writable_folder(Path(runs_dir))
    with folder_lock(Path(runs_dir), "fuzzy-sm ladder"):  # one writer per folder (fuzzy_sm.locks)
        return _run_rungs(groups, rungs, runs_dir, jobs, fresh, on_run)


def _run_rungs(groups, rungs: list[_Rung], runs_dir: Path, jobs: int, fresh: bool, on_run) -> list[LadderResult]:
    """:func:`run_ladders` once its folder is checked and locked: run or reuse every rung."""
    from ..sweep import worker_pool

    documents: list[dict | None] = [None] * len(rungs)
    reused = [False] * len(rungs)
    outcomes: dict[int, Outcome] = {}

    def keep(n: int, document: dict, was_reused: bool) -> None:
        if document.get("status") == "interrupted":  # the runner caught Ctrl-C and kept the partial run
            raise KeyboardInterrupt
        documents[n], reused[n] = document, was_reused
        rung = rungs[n]
        ladder = groups[rung.group][0]
        outcomes[n] = _outcome(ladder, document, was_reused)
        if on_run:
            on_run(rung.loaded.name, ladder.levels[rung.level].name, outcomes[n])

    try:
        pending = []
        for n, rung in enumerate(rungs):
            found = None if fresh else runner.finished(rung.setup, rung.folder, False)
            if found is not None:
                keep(n, found[0], True)
            else:
                pending.append(n)
        arguments = {n: (rungs[n].loaded.text, str(rungs[n].loaded.path), str(rungs[n].folder)) for n in pending}
        if jobs > 1 and len(pending) > 1:
            with worker_pool(jobs) as pool:  # Ctrl-C comes here; the workers' runs in progress are ended
                futures = {pool.submit(_run_rung, *arguments[n]): n for n in pending}
                for future in as_completed(futures):
                    keep(futures[future], future.result(), False)
        else:
            for n in pending:
                keep(n, _run_rung(*arguments[n]), False)
    except KeyboardInterrupt:
        kept = sum(runner.finished(r.setup, r.folder, False) is not None for r in rungs)
        raise Interrupted(f"{runs_dir}: interrupted; {kept} of {len(rungs)} ladder runs are finished and kept there "
                          "(the runs in progress are not); the same command resumes, reusing them") from None
    return _results(groups, rungs, outcomes, documents)


def _outcome(ladder: Ladder, document: dict, reused: bool) -> Outcome:
    broken, why, _ = judge(ladder, document)
    value = _number(lookup(document, ladder.metric.path))
    return Outcome(document.get("status", "?"), document.get("diverged_at"), value, broken, why, reused)


def _results(groups, rungs: list[_Rung], outcomes: dict[int, Outcome], documents: list[dict]) -> list[LadderResult]:
    results = []
    for g, (ladder, path, text, contenders) in enumerate(groups):
        table = [[None] * len(ladder.levels) for _ in contenders]
        unmeasured: set[str] = set()
        for n, rung in enumerate(rungs):
            if rung.group == g:
                table[rung.contender][rung.level] = outcomes[n]
                unmeasured |= set(judge(ladder, documents[n])[2])
        notes = [f"`{p}` is not in these runs' metrics: its bound judged nothing" for p in sorted(unmeasured)]
        if all(o.value is None for row in table for o in row):
            notes.append(f"`{ladder.metric.path}` is not in these runs' metrics")
        roles = [c.config.paper.role if c.config.paper is not None else None for c in contenders]
        results.append(LadderResult(ladder, path, fingerprint(text, [c.text for c in contenders]),
                                    [c.name for c in contenders], roles, table, notes))
    return results

