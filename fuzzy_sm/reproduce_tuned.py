"""``fuzzy-sm reproduce --tuned``: does a paper's ordering survive when its baseline is tuned as hard as its proposal?

For each paper and each system it is checked on (``paper.system``), the *contenders*
(the scenarios of role ``proposed`` or ``comparison``, not ``as_printed``) that have a
bundled tuning space of their own name (``scenarios/tuning/<scenario>.yaml``) are
compared on equal budget (:func:`fuzzy_sm.fair.compare_tuned`: the same number of
trials, objective and tuning seeds for each), and every one of the paper's claims and
orderings on them is measured twice on the held-out seeds: with the gains as published
(the bundled scenario) and with the tuned gains. The page gets a "Tuned on equal budget"
section: the tuned column beside the published one, the budget spent, and a verdict.

Fate of one ordering (the paper's metric, its proposed controller against its comparison,
both ranked as the paper ranks them or not), by rule:

* **survives tuning**: it holds with the published gains and with the tuned ones;
* **reversed by tuning**: it holds with the published gains, not with the tuned ones;
* **holds only when tuned**: it fails with the published gains, holds with the tuned ones;
* **fails either way**: it holds with neither.

Verdict of a system, from its orderings' fates, the first rule that applies:

1. no ordering: **no ordering to judge** (the tuned claims are still shown);
2. any ordering reversed by tuning: **reversed by tuning** (the detail names them);
3. every ordering survives: **survives tuning**;
4. none holds, published or tuned: **fails either way**;
5. otherwise: **holds only when tuned** where every ordering holds tuned, else **partly holds**.

The section is kept beside the page (:mod:`fuzzy_sm.tuned_sections`), so a later
``fuzzy-sm reproduce`` without ``--tuned`` shows it again while what it rests on is unchanged.

:data:`DEFAULT_BUDGET` trials per contender keep ``fuzzy-sm reproduce --paper all --tuned``
within the time docs/tuning.md states (measured there, with the command).
"""

from __future__ import annotations

import resource
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .compare import seeds_text
from .reproduce import ClaimResult, _by_system, _format, _number, _slug, evaluate_claims, find_orderings
from .scenario import LoadedScenario

#: Trials per contender (each trial one run per tuning seed), the same for every contender of a paper.
DEFAULT_BUDGET = 24

CONTENDER_ROLES = ("proposed", "comparison")


@dataclass
class TunedOrdering:
    """One ordering of the paper, measured with the published and with the tuned gains (held-out seeds)."""

    label: str
    proposed: str
    comparison: str
    paper: tuple[float, float]
    untuned: tuple[float | None, float | None]
    tuned: tuple[float | None, float | None]
    holds_untuned: bool
    holds_tuned: bool

    @property
    def fate(self) -> str:
        return {(True, True): "survives tuning", (True, False): "reversed by tuning",
                (False, True): "holds only when tuned", (False, False): "fails either way"}[
            (self.holds_untuned, self.holds_tuned)]


@dataclass
class TunedSystem:
    """The equal-budget comparison of one system's contenders and what it says of the paper's claims."""

    system: str | None
    contenders: list[dict]  # scenario, trials, runs, simulated seconds, held-out objectives, best gains
    claims: list[tuple[ClaimResult, ClaimResult]]  # (published gains, tuned gains), held-out seeds
    orderings: list[TunedOrdering]
    verdict: str
    detail: str
    tuning_seeds: list[int]
    held_out_seeds: list[int]
    folder: Path
    stochastic: bool = True  # False: every contender is deterministic, one run each whatever the seed


@dataclass
class TunedPaper:
    """The "Tuned on equal budget" section of a paper's page: one :class:`TunedSystem` per system."""

    paper_id: str
    budget: int
    systems: list[TunedSystem]
    wall_seconds: float
    skipped: list[str] = field(default_factory=list)  # contenders without a bundled tuning space
    cpu_seconds: float = 0.0  # this process's and its finished workers' CPU time: what a busy machine does not inflate

    def markdown(self) -> list[str]:
        return tuned_section(self)

    def summary(self) -> dict:
        return {"budget": self.budget, "wall_seconds": round(self.wall_seconds, 1),
                "cpu_seconds": round(self.cpu_seconds, 1),
                "systems": [{"system": s.system, "verdict": s.verdict, "detail": s.detail,
                             "orderings": [sum(o.holds_tuned for o in s.orderings), len(s.orderings)]}
                            for s in self.systems],
                "verdict": self.systems[0].verdict if self.systems else "no contender to tune"}


def ordering_fates(untuned: list, tuned: list) -> list[TunedOrdering]:
    """The orderings found with the published and with the tuned gains, paired (the same metric and contenders)."""
    return [TunedOrdering(a.label, a.proposed, a.comparison, a.paper, a.ours, b.ours, bool(a.holds), bool(b.holds))
            for a, b in zip(untuned, tuned, strict=True)]


def tuned_verdict(orderings: Sequence[TunedOrdering]) -> tuple[str, str]:
    """``(verdict, detail)`` of one system by the rules of the module docstring."""
    if not orderings:
        return "no ordering to judge", "no metric is reported for both the proposal and its comparison"
    held = sum(o.holds_tuned for o in orderings)
    detail = f"{held} of {len(orderings)} orderings hold with both contenders tuned"
    fates = {fate: [o.label for o in orderings if o.fate == fate] for fate in
             ("survives tuning", "reversed by tuning", "holds only when tuned", "fails either way")}
    detail += "".join(f"; {fate}: {', '.join(labels)}" for fate, labels in fates.items()
                      if labels and fate != "survives tuning")
    if fates["reversed by tuning"]:
        return "reversed by tuning", detail
    if len(fates["survives tuning"]) == len(orderings):
        return "survives tuning", detail
    if len(fates["fails either way"]) == len(orderings):
        return "fails either way", detail
    return ("holds only when tuned" if held == len(orderings) else "partly holds"), detail


def contenders_of(members: Sequence[LoadedScenario], space_names: set[str]) -> tuple[list, list[str]]:
    """``(contenders with a bundled space, names of contenders without one)`` of one system."""
    eligible = [s for s in members if s.config.paper.role in CONTENDER_ROLES and not s.config.paper.as_printed]
    return [s for s in eligible if s.name in space_names], [s.name for s in eligible if s.name not in space_names]


def tune_paper(paper_id: str, scenarios: Sequence[LoadedScenario], runs_dir: Path, *, budget: int = DEFAULT_BUDGET,
               seed: int = 0, jobs: int = 1, fresh: bool = False, on_run: Callable | None = None,
               on_batch: Callable | None = None, spaces_dir: Path | None = None) -> TunedPaper:
    """Tune each system's contenders on equal budget into ``runs_dir/<paper>/tuned/<system>/`` and judge them.

    A contender's space is ``<spaces_dir>/<scenario>.yaml`` (default: the bundled ``scenarios/tuning/``).
    """
    from .fair import compare_tuned
    from .tune.space import space_names

    started, cpu = time.perf_counter(), _cpu_seconds()
    names = set(space_names()) if spaces_dir is None else {p.stem for p in Path(spaces_dir).glob("*.yaml")}
    systems, skipped = [], []
    for system, members in _by_system(scenarios):
        contenders, missing = contenders_of(members, names)
        skipped += missing
        if not contenders:
            continue
        folder = Path(runs_dir) / paper_id / "tuned" / (_slug(system) if system else "all")
        spaces = [s.name if spaces_dir is None else Path(spaces_dir) / f"{s.name}.yaml" for s in contenders]
        result = compare_tuned(contenders, spaces, budget, folder, seed=seed, jobs=jobs,
                               fresh=fresh, on_run=on_run, on_batch=on_batch)
        systems.append(judge_system(system, contenders, result, folder))
    return TunedPaper(paper_id, budget, systems, time.perf_counter() - started, skipped, _cpu_seconds() - cpu)


def _cpu_seconds() -> float:
    """User and system CPU seconds of this process and of its children that have ended (the worker pools)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def judge_system(system: str | None, contenders: Sequence[LoadedScenario], result, folder: Path) -> TunedSystem:
    """The claims and orderings of one system with the published and the tuned gains, and its verdict."""
    untuned = [c for s in contenders for c in evaluate_claims(s, result.metrics(s.name, False))]
    tuned = [c for s in contenders for c in evaluate_claims(s, result.metrics(s.name, True))]
    orderings = ordering_fates(find_orderings(contenders, untuned), find_orderings(contenders, tuned))
    verdict, detail = tuned_verdict(orderings)
    from .fair import runs_of

    rows = [{"scenario": c.untuned.name, "trials": c.result.evaluations, "runs": runs_of(c.result),
             "simulated_seconds": c.result.simulated_seconds, "objective": c.objectives, "best": c.best,
             "kept_published": c.kept_published}
            for c in result.contenders]
    stochastic = any(r.seeds for r in result.comparison.results)
    return TunedSystem(system, rows, list(zip(untuned, tuned, strict=True)), orderings, verdict, detail,
                       result.tuning_seeds, result.held_out_seeds, folder, stochastic)


def tuned_section(paper: TunedPaper) -> list[str]:
    """The markdown lines of the page's "Tuned on equal budget" section."""
    lines = ["## Tuned on equal budget", "",
             f"Written by `fuzzy-sm reproduce --paper {paper.paper_id} --tuned` (this time {paper.wall_seconds:.0f} s, "
             f"{paper.cpu_seconds:.0f} s of CPU, reusing any finished tune or run): "
             f"every contender tuned with {paper.budget} trials, the same objective and the same tuning seeds "
             "(its space: `scenarios/tuning/<scenario>.yaml`), then run with the published and with the tuned "
             "gains on held-out seeds never used in tuning. Fates and verdicts follow the rules of docs/tuning.md.", ""]
    if not paper.systems:
        return lines + ["No contender of this paper has a bundled tuning space.", ""]
    for s in paper.systems:
        where = f" on the {s.system}" if s.system else ""
        lines += [f"### Verdict{where}: {s.verdict}", "", s.detail + ".", "",
                  (f"Tuning seeds {seeds_text(s.tuning_seeds)}; held-out seeds {seeds_text(s.held_out_seeds)}."
                   if s.stochastic else "The contenders are deterministic: one run each, whatever the seed."), "",
                  "| contender | trials | runs | simulated [s] | objective, published gains | objective, tuned |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| {c['scenario']} | {c['trials']} | {c['runs']} | {c['simulated_seconds']:.4g} | "
                  f"{c['objective'][0]:.4g} | {c['objective'][1]:.4g} |" for c in s.contenders]
        lines += [""]
        if s.orderings:
            lines += ["| metric | proposed | comparison | paper | as published | holds | tuned on equal budget | "
                      "holds | fate |", "|---|---|---|---|---|---|---|---|---|"]
            lines += [f"| {o.label} | {o.proposed} | {o.comparison} | {_format(o.paper[0])} vs {_format(o.paper[1])} | "
                      f"{_format(o.untuned[0])} vs {_format(o.untuned[1])} | {'yes' if o.holds_untuned else 'no'} | "
                      f"{_format(o.tuned[0])} vs {_format(o.tuned[1])} | {'yes' if o.holds_tuned else 'no'} | "
                      f"{o.fate} |" for o in s.orderings]
            lines += [""]
        if s.claims:
            lines += ["| claim | scenario | paper (SI) | as published | within tolerance | tuned on equal budget | "
                      "within tolerance |", "|---|---|---|---|---|---|---|"]
            lines += [f"| {a.label} | {a.scenario} | {_format(a.reported_si)} | {_format(a.ours)} | "
                      f"{'yes' if a.reproduced else 'no'} | {_format(b.ours)} | {'yes' if b.reproduced else 'no'} |"
                      for a, b in s.claims]
            lines += [""]
        for c in s.contenders:
            gains = ", ".join(f"`{path}` = {_format(_float(value))}" for path, value in c["best"].items())
            kept = " (the published gains: no trial beat them on the tuning seeds)" if c["kept_published"] else ""
            lines += [f"Tuned gains of {c['scenario']}{kept}: {gains}.", ""]
    if paper.skipped:
        lines += [f"Not tuned (no bundled tuning space): {', '.join(paper.skipped)}.", ""]
    return lines


def _float(value):
    number = _number(value)
    return value if number is None else number

