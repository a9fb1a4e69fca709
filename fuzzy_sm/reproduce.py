"""``fuzzy-sm reproduce``: every paper's claims set beside our physics, regenerated, never typed.

For each paper (a seed ``000`` ... ``004``), the bundled scenarios whose ``paper:``
block names it are run (or reused, see :mod:`fuzzy_sm.compare`), and
``docs/reproduction/<id>.md`` is written: what the paper claims (each number from a
scenario's ``paper:`` block, with the table or figure it comes from), what we
measure (from the runs), their ratio, the orderings between the paper's controller
and its rival, a verdict, the interpretations the reconstruction had to choose, and
the comparison plot. ``docs/reproduction/README.md`` summarises every paper.

Verdicts, by rule (not by hand):

* **the paper's design fails in physics**: a scenario marked ``as_printed`` (the
  paper's own design, uncorrected) diverged; the rest is then judged "with the
  corrections";
* **reproduced**: every claim within its tolerance and every ordering held;
* **ordering only**: every ordering held, some values not within tolerance;
* **not reproduced**: an ordering is reversed (or a claim fails with no ordering to
  judge); the detail says which.

An *ordering* is a metric that the paper reports for two controllers (the proposed
one and its comparison): it holds when our runs rank them the same way.

A paper checked on more than one system (``paper.system``; paper 004 on its own
continuum robot and, as a ``secondary`` check, on the two-link arm) gets one
verdict per system, each from that system's claims and orderings only; the
page's headline is the primary system's.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .compare import compare, format_value, lookup
from .scenario import LoadedScenario, ScenarioError, load_scenario

ROLE_ORDER = {"proposed": 0, "comparison": 1, "rival": 2, "ablation": 3}


def bundled_papers(scenarios_dir: Path) -> dict[str, list[LoadedScenario]]:
    """The bundled scenarios with a ``paper:`` block, grouped by paper id, in report order."""
    return group_papers(load_scenario(path) for path in sorted(Path(scenarios_dir).glob("*.yaml")))


def group_papers(scenarios: Iterable[LoadedScenario]) -> dict[str, list[LoadedScenario]]:
    """The scenarios with a ``paper:`` block, grouped by paper id, in report order (:func:`bundled_papers`)."""
    papers: dict[str, list[LoadedScenario]] = {}
    for loaded in scenarios:
        if loaded.config.paper is not None:
            papers.setdefault(loaded.config.paper.id, []).append(loaded)
    for paper_id, members in papers.items():
        members.sort(key=lambda s: (s.config.paper.secondary, s.config.paper.as_printed,
                                    ROLE_ORDER[s.config.paper.role], s.name))
        first = members[0].config.paper
        for other in members[1:]:
            for key in ("title", "citation"):
                if getattr(other.config.paper, key) != getattr(first, key):
                    raise ScenarioError(other.path, f"paper.{key}", f"differs from {members[0].path.name}'s for paper {paper_id}")
    return dict(sorted(papers.items()))


def _number(value):
    """A metric as a number (the mean over seeds where aggregated), or ``None``."""
    if isinstance(value, dict):
        value = value.get("mean")
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


@dataclass
class ClaimResult:
    scenario: str
    label: str
    source: str
    metric: str
    reported: str  # as the paper prints it, with its scale
    reported_si: float | str | None
    ours: object  # the metric from the run (aggregated over seeds where stochastic)
    ratio: float | None
    reproduced: bool
    kind: str
    unit: str


@dataclass
class Ordering:
    metric: str
    label: str
    proposed: str
    comparison: str
    paper: tuple[float, float]
    ours: tuple[float | None, float | None]
    holds: bool


@dataclass
class SystemVerdict:
    """The verdict on one of the systems a paper is checked on."""

    system: str
    secondary: bool
    scenarios: list[str]
    verdict: str
    detail: str
    corrected: str | None


@dataclass
class PaperReport:
    paper_id: str
    title: str
    citation: str
    scenarios: list[str]
    roles: dict[str, str]
    claims: list[ClaimResult]
    orderings: list[Ordering]
    verdict: str
    detail: str
    corrected: str | None
    statuses: dict[str, str]
    interpretations: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    seeds: int | None = None
    plot: str | None = None
    table: str = ""
    sweeps: list[tuple[Path, Path, Path]] = field(default_factory=list)  # (sweep file, results folder, repository)
    systems: list[SystemVerdict] = field(default_factory=list)  # one per system, where the paper names them
    plots: list[tuple[str | None, str]] = field(default_factory=list)  # (system, comparison plot), primary first
    #: ``reproduce --tuned``: a :class:`fuzzy_sm.reproduce_tuned.TunedPaper` (its ``markdown()`` and ``summary()``)
    tuned: object | None = None
    #: What the tuned section rests on (:func:`fuzzy_sm.reproduce_tuned.section_fingerprint`).
    fingerprint: str = ""
    #: The scenarios of the paper's design as printed that diverged: the verdict "with the corrections",
    #: and the claims it counts, leave theirs out (:func:`verdict`).
    failed_as_printed: list[str] = field(default_factory=list)


def _scaled(value: float, scale: float) -> str:
    if scale == 1:
        return f"{value:g}"
    exponent = round(math.log10(scale))
    if math.isclose(10.0**exponent, scale):
        return f"{value:g} ×10^{exponent}"
    return f"{value:g} × {scale:g}"


def evaluate_claims(loaded: LoadedScenario, metrics: dict) -> list[ClaimResult]:
    results = []
    for claim in loaded.config.paper.claims:
        ours = lookup(metrics, tuple(claim.metric.split(".")))
        number = _number(ours)
        if claim.equals is not None:
            reported, target = claim.equals, claim.equals
            reproduced, ratio, kind = ours == claim.equals, None, "equals"
        elif claim.value is not None:
            target = claim.value * claim.scale
            reported = _scaled(claim.value, claim.scale)
            ratio = number / target if number is not None and target != 0 else None
            allowed = claim.abs_tolerance * claim.scale if claim.abs_tolerance is not None else claim.tolerance * abs(target)
            reproduced = number is not None and abs(number - target) <= allowed
            kind = "value"
        else:
            bound = claim.at_most if claim.at_most is not None else claim.at_least
            target = bound * claim.scale
            reported = ("≤ " if claim.at_most is not None else "≥ ") + _scaled(bound, claim.scale)
            ratio = None
            reproduced = number is not None and (number <= target if claim.at_most is not None else number >= target)
            kind = "bound"
        results.append(ClaimResult(loaded.name, claim.label, claim.source, claim.metric, reported, target, ours,
                                   ratio, bool(reproduced), kind, claim.unit))
    return results


def find_orderings(scenarios: Sequence[LoadedScenario], claims: list[ClaimResult]) -> list[Ordering]:
    """Metrics the paper reports as values for both its proposed controller and its comparison."""
    role = {s.name: s.config.paper.role for s in scenarios}
    system = {s.name: s.config.paper.system for s in scenarios}
    printed = {s.name for s in scenarios if s.config.paper.as_printed}
    values = [c for c in claims if c.kind == "value" and c.scenario not in printed]
    orderings = []
    for mine in (c for c in values if role[c.scenario] == "proposed"):
        for theirs in (c for c in values if role[c.scenario] == "comparison" and c.metric == mine.metric
                       and system[c.scenario] == system[mine.scenario]):
            ours = (_number(mine.ours), _number(theirs.ours))
            paper = (mine.reported_si, theirs.reported_si)
            holds = None not in ours and math.copysign(1, paper[0] - paper[1]) == math.copysign(1, ours[0] - ours[1])
            orderings.append(Ordering(mine.metric, mine.label, mine.scenario, theirs.scenario, paper, ours, holds))
    return orderings


def verdict(claims: list[ClaimResult], orderings: list[Ordering],
            failed_as_printed: list[str]) -> tuple[str, str, str | None]:
    """``(verdict, detail, verdict with the corrections)``; the last only when the printed design failed."""
    def judge(claims, orderings):
        held = sum(o.holds for o in orderings)
        if all(c.reproduced for c in claims) and held == len(orderings):
            return "reproduced", f"{len(claims)} of {len(claims)} claims within tolerance" + (
                f", {held} of {len(orderings)} orderings held" if orderings else "")
        if orderings and held == len(orderings):
            kept = sum(c.reproduced for c in claims)
            return "ordering only", f"{held} of {len(orderings)} orderings held; {kept} of {len(claims)} values within tolerance"
        reversed_ = [o.label for o in orderings if not o.holds]
        detail = f"{held} of {len(orderings)} orderings held" if orderings else "no ordering to judge"
        if reversed_:
            detail += "; reversed: " + ", ".join(reversed_)
        failed = [c.label for c in claims if not c.reproduced]
        if failed and not reversed_:
            detail += "; not within tolerance: " + ", ".join(failed)
        return "not reproduced", detail

    corrected = [c for c in claims if c.scenario not in failed_as_printed]
    if failed_as_printed:
        second, detail = judge(corrected, orderings)
        return "the paper's design fails in physics", (
            f"{', '.join(failed_as_printed)} (as printed) diverged; with the corrections: {second} ({detail})"), second
    headline, detail = judge(claims, orderings)
    return headline, detail, None


def run_paper(paper_id: str, scenarios: Sequence[LoadedScenario], runs_dir: Path, *, jobs: int = 1,
              fresh: bool = False, on_run: Callable | None = None) -> PaperReport:
    seeds = max((s.config.paper.seeds or 0 for s in scenarios), default=0) or None
    by_name, tables, plots = {}, [], []
    for system, members in _by_system(scenarios):  # one comparison per system: their outputs differ
        comparison = compare(members, Path(runs_dir) / paper_id, seeds=seeds, jobs=jobs, fresh=fresh, on_run=on_run)
        by_name.update({r.setup.scenario.name: r for r in comparison.results})
        plot = Path(comparison.files["plot"])
        if system is not None:  # the next comparison writes the same file
            plot = Path(shutil.copyfile(plot, plot.with_name(f"comparison_{_slug(system)}.png")))
        tables.append((f"### {system}\n\n" if system else "") + comparison.table.rstrip())
        plots.append((system, str(plot)))
    claims = [c for s in scenarios for c in evaluate_claims(s, by_name[s.name].metrics)]
    orderings = find_orderings(scenarios, claims)
    statuses = {s.name: by_name[s.name].status for s in scenarios}
    failed = [s.name for s in scenarios if s.config.paper.as_printed and statuses[s.name] == "diverged"]
    systems = system_verdicts(scenarios, claims, orderings, failed)
    if systems:
        primary = systems[0]
        headline, detail, corrected = primary.verdict, primary.detail, primary.corrected
    else:
        headline, detail, corrected = verdict(claims, orderings, failed)
    first = scenarios[0].config.paper
    interpretations = list(dict.fromkeys(i for s in scenarios for i in s.config.paper.interpretations))
    notes = list(dict.fromkeys(n for s in scenarios for n in s.config.paper.notes))
    sweeps = list(dict.fromkeys(
        ((s.path.parent / w.file).resolve(), (s.path.parent / w.results).resolve(), s.path.parent.parent.resolve())
        for s in scenarios for w in s.config.paper.sweeps))
    report = PaperReport(paper_id, first.title, first.citation, [s.name for s in scenarios],
                         {s.name: s.config.paper.role + (", as printed" if s.config.paper.as_printed else "")
                          for s in scenarios}, claims, orderings, headline, detail, corrected, statuses, interpretations,
                         notes, seeds, plots[0][1], "\n\n".join(tables), sweeps, systems, plots)
    from .tuned_sections import section_fingerprint

    report.fingerprint = section_fingerprint(scenarios)
    report.failed_as_printed = failed
    return report


def _by_system(scenarios: Sequence[LoadedScenario]) -> list[tuple[str | None, list[LoadedScenario]]]:
    """The scenarios grouped by ``paper.system``, the primary systems first, each in report order."""
    groups: dict[str | None, list[LoadedScenario]] = {}
    for s in sorted(scenarios, key=lambda s: s.config.paper.secondary):  # stable: report order within a system
        groups.setdefault(s.config.paper.system, []).append(s)
    return list(groups.items())


def _slug(system: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in system.lower()).strip("_")


def system_verdicts(scenarios: Sequence[LoadedScenario], claims: list[ClaimResult], orderings: list[Ordering],
                    failed: list[str]) -> list[SystemVerdict]:
    """One verdict per ``paper.system``, the primary systems first; empty when no scenario names one."""
    groups: dict[tuple[bool, str], list[str]] = {}
    for s in scenarios:
        if s.config.paper.system is not None:
            groups.setdefault((s.config.paper.secondary, s.config.paper.system), []).append(s.name)
    results = []
    for (secondary, system), names in sorted(groups.items(), key=lambda item: item[0][0]):
        mine = set(names)
        headline, detail, corrected = verdict([c for c in claims if c.scenario in mine],
                                              [o for o in orderings if o.proposed in mine],
                                              [name for name in failed if name in mine])
        results.append(SystemVerdict(system, secondary, names, headline, detail, corrected))
    return results


def _format(value, digits=4) -> str:
    if isinstance(value, dict) and "mean" in value:
        return format_value(value, digits)
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return "-" if value is None else str(value)


def write_report(report: PaperReport, docs_dir: Path) -> Path:
    docs_dir = Path(docs_dir)
    figures = docs_dir / report.paper_id
    figures.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(report.plot, figures / "comparison.png")
    for system, plot in report.plots[1:]:
        shutil.copyfile(plot, figures / f"comparison_{_slug(system)}.png")
    lines = [
        f"# Paper {report.paper_id}: {report.title}",
        "",
        f"{report.citation}.",
        "",
        "This page is written by `fuzzy-sm reproduce --paper " + report.paper_id + "`; every number on it comes from",
        "that run or from a scenario's `paper:` block. Do not edit it by hand.",
        "",
        f"## Verdict: {report.verdict}",
        "",
        (f"On the {report.systems[0].system}, the paper's own system: " if report.systems else "") + report.detail + ".",
        "",
        *[line for v in report.systems[1:] for line in (
            f"### {'Secondary check' if v.secondary else 'Also'} on the {v.system}: {v.verdict}", "", v.detail + ".", "")],
        "## Scenarios",
        "",
        "| scenario | role | status |",
        "|---|---|---|",
        *[f"| `scenarios/{name}.yaml` | {report.roles[name]}{_system_of(report, name)} | {report.statuses[name]} |"
          for name in report.scenarios],
        "",
    ]
    if report.seeds:
        lines += [f"Stochastic scenarios ran over seeds 0-{report.seeds - 1}: their values are mean ± std.", ""]
    lines += ["## What the paper claims, and what we measure", ""]
    if report.claims:
        lines += ["| claim | source | scenario | paper | paper (SI) | ours | ratio | within tolerance |",
                  "|---|---|---|---|---|---|---|---|"]
        for c in report.claims:
            si = _format(c.reported_si) + (f" {c.unit}" if c.unit and not isinstance(c.reported_si, str) else "")
            lines.append(f"| {c.label} | {c.source} | {c.scenario} | {c.reported} | {si} | {_format(c.ours)} | "
                         f"{_format(c.ratio, 3)} | {'yes' if c.reproduced else 'no'} |")
    else:
        lines.append("The paper reports no numbers for these scenarios.")
    lines += [""]
    if report.orderings:
        lines += ["## Orderings: the paper's controller against its comparison", "",
                  "| metric | proposed | comparison | paper | ours | holds |", "|---|---|---|---|---|---|"]
        for o in report.orderings:
            lines.append(f"| {o.label} | {o.proposed} | {o.comparison} | {_format(o.paper[0])} vs {_format(o.paper[1])} | "
                         f"{_format(o.ours[0])} vs {_format(o.ours[1])} | {'yes' if o.holds else 'no'} |")
        lines += [""]
    tuned = _tuned_section(report, docs_dir)
    if tuned is not None:
        lines += tuned.markdown()
    if report.notes:
        lines += ["## Notes", "", *[f"- {n}" for n in report.notes], ""]
    if report.interpretations:
        lines += ["## Interpretations the reconstruction had to choose", "",
                  *[f"- {i}" for i in report.interpretations], ""]
    lines += ["## All metrics", "", report.table.rstrip(), "",
              "## Plot", "", f"![comparison]({report.paper_id}/comparison.png)", ""]
    for system, _ in report.plots[1:]:
        lines += [f"On the {system}:", "", f"![comparison on the {system}]({report.paper_id}/comparison_{_slug(system)}.png)", ""]
    for sweep_file, results, repository in report.sweeps:
        lines += _sweep_section(sweep_file, results, repository, figures)
    from .ladder.report import bench_section  # "Survives a bench": read from <id>/ladder.json, never rerun here

    bench = bench_section(report.paper_id, docs_dir)
    if bench is not None:
        lines.append(bench)
    path = docs_dir / f"{report.paper_id}.md"
    path.write_text("\n".join(lines))
    # The claims counted as the verdict (and the console) counts them: with the corrections, those of the
    # diverged as-printed scenarios apart.
    counted = [c for c in report.claims if c.scenario not in report.failed_as_printed]
    printed = [c for c in report.claims if c.scenario in report.failed_as_printed]
    summary = {"paper": report.paper_id, "title": report.title, "verdict": report.verdict, "detail": report.detail,
               "corrected": report.corrected,
               "claims": [sum(c.reproduced for c in counted), len(counted)],
               "orderings": [sum(o.holds for o in report.orderings), len(report.orderings)]}
    if printed:
        summary["claims_as_printed"] = [sum(c.reproduced for c in printed), len(printed)]
    if tuned is not None and tuned.summary() is not None:
        summary["tuned"] = tuned.summary()
    if report.systems:
        summary["systems"] = [{"system": v.system, "secondary": v.secondary, "verdict": v.verdict, "detail": v.detail}
                              for v in report.systems]
    (docs_dir / f"{report.paper_id}.json").write_text(json.dumps(summary, indent=2) + "\n")
    return path


def _tuned_section(report: PaperReport, docs_dir: Path):
    """The page's "Tuned on equal budget" section: this ``--tuned`` run's (kept beside the page), else the
    one a ``--tuned`` run kept, while what it rests on is unchanged (:mod:`fuzzy_sm.tuned_sections`)."""
    from .tuned_sections import save_section, stored_section

    if report.tuned is not None:
        save_section(report.tuned, report.fingerprint, docs_dir)
        return report.tuned
    return stored_section(report.paper_id, report.fingerprint, docs_dir) if report.fingerprint else None


def _system_of(report: PaperReport, name: str) -> str:
    found = next((v for v in report.systems if name in v.scenarios), None)
    return "" if found is None else f", the {found.system}" + (" (secondary check)" if found.secondary else "")


def _sweep_section(sweep_file: Path, results: Path, repository: Path, figures: Path) -> list[str]:
    """The published results of a robustness sweep, read (not rerun) from its folder.

    A sweep of thousands of runs does not belong in every ``reproduce``: its results
    folder is committed, and its fingerprint (the sweep definition and the exact
    scenario texts) tells whether it still belongs to these scenarios.
    """
    from . import sweep as sweeps

    def shown(path: Path) -> str:
        try:
            return str(path.relative_to(repository))
        except ValueError:
            return str(path)

    name, config, scenarios = sweeps.load_sweep_file(sweep_file)
    the_plan = sweeps.plan(scenarios, config, name)
    command = f"fuzzy-sm sweep {shown(sweep_file)} --jobs 2 --out {shown(results)}"
    lines = [f"## Robustness sweep `{name}`", "", f"Results read from `{shown(results)}/`, written by `{command}`.", ""]
    meta = results / "sweep.json"
    stamp = sweeps.read_json(meta) if meta.exists() else {}  # {} for a file that is not a sweep's
    store = sweeps.ResultStore(results) if (results / "results.csv").exists() else None
    if stamp.get("fingerprint") != sweeps.fingerprint(the_plan) or store is None or len(store.done) < len(the_plan.rows):
        state = "not run yet" if not stamp else "out of date or unfinished (the scenarios or the sweep changed)"
        return lines + [f"These results are {state}: run the command above.", ""]
    metrics = config.metrics or sweeps.default_metrics(store.columns or [])
    ordering = sweeps.ordering_text(store, the_plan, metrics[0]).replace("## ", "### ", 1)
    shutil.copyfile(results / "sweep.png", figures / f"sweep_{name}.png")
    return lines + [ordering.rstrip(), "", f"![sweep {name}]({figures.name}/sweep_{name}.png)", ""]


def write_summary(docs_dir: Path, command: str = "fuzzy-sm reproduce --paper all") -> Path:
    """``docs/reproduction/README.md`` from every paper's summary (so one paper can be redone alone).

    ``command`` is the command that writes it, as the page says; the rows of papers it did not rerun
    are read from their own summaries (``NNN.json``), as their last runs left them.
    """
    docs_dir = Path(docs_dir)
    rows = [json.loads(p.read_text()) for p in sorted(docs_dir.glob("[0-9][0-9][0-9].json"))]
    rerun = "" if " --paper all" in command else " (the other papers' rows are read from their last runs' summaries)"
    lines = ["# Reproduction: the papers' claims against MuJoCo physics", "",
             f"Written by `{command}`{rerun}; each paper's page says how its verdict follows from its",
             "claims (the numbers of its scenarios' `paper:` blocks) and our runs.", "",
             "| paper | title | verdict | with the corrections | claims within tolerance | orderings held | "
             "tuned on equal budget | report |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        tuned = r.get("tuned", {}).get("verdict", "-")  # reproduce --tuned (fuzzy_sm/reproduce_tuned.py)
        lines.append(f"| {r['paper']} | {r['title']} | **{r['verdict']}** | {r.get('corrected') or '-'} | "
                     f"{_claims_cell(r)} | {r['orderings'][0]} of {r['orderings'][1]} | "
                     f"{tuned} | [{r['paper']}.md]({r['paper']}.md) |")
    lines += ["", "Verdicts: *reproduced* (every claim within tolerance, every ordering held), *ordering only*",
              "(every ordering held, some values not), *not reproduced* (an ordering reversed), *the paper's design",
              "fails in physics* (its design as printed diverged; the rest is judged with the corrections).",
              "*Tuned on equal budget* (`fuzzy-sm reproduce --paper all --tuned`): whether the orderings survive when",
              "every contender is tuned with the same budget, objective and seeds, judged on held-out seeds",
              "(*survives tuning*, *reversed by tuning*, *holds only when tuned*, *partly holds*, *fails either way*;",
              "the rules are in docs/tuning.md, \"Equal budgets\").", ""]
    path = docs_dir / "README.md"
    path.write_text("\n".join(lines))
    return path


def _claims_cell(row: dict) -> str:
    """"4 of 4", and "(as printed: 0 of 1)" beside it where the design as printed diverged (:func:`write_report`)."""
    cell = f"{row['claims'][0]} of {row['claims'][1]}"
    if "claims_as_printed" in row:
        cell += f" (as printed: {row['claims_as_printed'][0]} of {row['claims_as_printed'][1]})"
    return cell
