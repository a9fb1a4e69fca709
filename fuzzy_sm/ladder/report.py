"""A ladder's outputs: ``ladder.json``, ``ladder.md``, ``ladder.png``, and a reproduction page's section.

``ladder.json`` holds, per system, the ladder (levels, metric of interest, break
rules), its fingerprint (the ladder file and the contenders' scenario texts:
:func:`~.definition.fingerprint`) and every contender's outcome on every level.
:func:`bench_section` turns a paper's ``docs/reproduction/<id>/ladder.json`` into
the "Survives a bench" section of its page, and shows no result as current whose
fingerprint no longer matches the bundled ladder and scenarios (docs/ladder.md).
"""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from ..files import atomic_path, write_text
from .definition import Ladder
from .execution import LadderResult


def _value(value: float | None) -> str:
    return "-" if value is None else f"{value:.3g}"


def _cell(outcome) -> str:
    if not outcome.broken:
        return _value(outcome.value)
    shown = "" if outcome.value is None or outcome.status != "ok" else _value(outcome.value) + " "
    return f"{shown}✗ {outcome.why}".replace("|", "\\|")


def system_document(result: LadderResult, shown_path: str) -> dict:
    ladder = result.ladder
    contenders = []
    for c, name in enumerate(result.contenders):
        at = result.breaks_at(c)
        contenders.append({
            "scenario": name, "role": result.roles[c],
            "breaks_at": None if at is None else ladder.levels[at].name,
            "why": None if at is None else result.outcomes[c][at].why,
            "levels": [{"level": ladder.levels[i].name, "status": o.status, "diverged_at": o.diverged_at,
                        "value": o.value, "broken": o.broken, "why": o.why}
                       for i, o in enumerate(result.outcomes[c])]})
    return {"ladder": ladder.name, "ladder_file": shown_path, "description": ladder.description,
            "fingerprint": result.fingerprint, "metric": ladder.metric.model_dump(),
            "levels": [{"name": level.name, "label": level.shown,
                        **{s: getattr(level, s) for s in ("sensors", "actuators") if getattr(level, s) is not None}}
                       for level in ladder.levels],
            "breaks": {"status": "not ok", **ladder.breaks.model_dump()},
            "contenders": contenders, "notes": result.notes}


def markdown(document: dict) -> str:
    """The tables of ``ladder.json``: a row per contender, a column per level, the level where it breaks."""
    lines = []
    for system in document["systems"]:
        labels = [level["label"] for level in system["levels"]]
        lines += [f"Ladder `{system['ladder']}` ({system['ladder_file']}); cells: {system['metric']['label']} "
                  f"(`{system['metric']['path']}`), ✗ where the controller breaks.", "",
                  "| controller | role | " + " | ".join(labels) + " | breaks at |",
                  "|---|---|" + "---|" * len(labels) + "---|"]
        for contender in system["contenders"]:
            cells = [_cell(_Shown(**level)) for level in contender["levels"]]
            at = next((level["label"] for level in system["levels"] if level["name"] == contender["breaks_at"]),
                      "survives every level")
            lines.append(f"| {contender['scenario']} | {contender['role'] or '-'} | " + " | ".join(cells) + f" | {at} |")
        lines += [""] + [f"- {note}" for note in system["notes"]] + ([""] if system["notes"] else [])
    return "\n".join(lines).rstrip() + "\n"


class _Shown:
    """A level's outcome as ``ladder.json`` holds it, for :func:`_cell`."""

    def __init__(self, level, status, diverged_at, value, broken, why):
        self.status, self.value, self.broken, self.why = status, value, broken, why


def write(results: list[LadderResult], folder: Path, *, paper: str | None, command: str, wall_time: float,
          shown_paths: list[str]) -> dict[str, Path]:
    """``ladder.json``, ``ladder.md`` and ``ladder.png`` into ``folder``, each atomically."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    document = {"paper": paper, "command": command, "wall_time_s": round(wall_time, 1),
                "systems": [system_document(r, p) for r, p in zip(results, shown_paths, strict=True)]}
    title = f"Paper {paper}: " if paper else ""
    files = {"json": write_text(folder / "ladder.json", json.dumps(document, indent=2, ensure_ascii=False) + "\n"),
             "table": write_text(folder / "ladder.md", f"# {title}robustness ladder\n\n" + markdown(document)
                                 + f"\nWritten by `{command}` in {wall_time:.0f} s.\n")}
    files["plot"] = plot(document, folder / "ladder.png", title=f"{title}metric of interest up the ladder")
    return files


def plot(document: dict, path: Path, title: str) -> Path:
    """The metric of interest against the level, one line per controller, ✗ where it breaks.

    A run that did not end ``ok`` has no value to plot: its ✗ sits at the top of the
    axes, and the controller's line is broken there.
    """
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.transforms import blended_transform_factory

    systems = document["systems"]
    figure, axes = plt.subplots(len(systems), 1, figsize=(8, 3.6 * len(systems)), squeeze=False)
    for axis, system in zip(axes[:, 0], systems, strict=True):
        levels = system["levels"]
        top = blended_transform_factory(axis.transData, axis.transAxes)
        for c, contender in enumerate(system["contenders"]):
            color = f"C{c % 10}"
            ys = np.full(len(levels), np.nan)  # a level without a value breaks the line (nan)
            for x, outcome in enumerate(contender["levels"]):
                if outcome["status"] != "ok":
                    axis.plot([x], [0.96], "X", color=color, markersize=11, transform=top, clip_on=False)
                elif outcome["value"] is not None:
                    ys[x] = outcome["value"]
                    if outcome["broken"]:
                        axis.plot([x], [outcome["value"]], "X", color=color, markersize=11)
            axis.plot(range(len(levels)), ys, "o-", color=color, label=contender["scenario"])
        if system["metric"]["log"] and any(v["value"] and v["value"] > 0 for c in system["contenders"] for v in c["levels"]):
            axis.set_yscale("log")
        axis.set_xticks(range(len(levels)), [level["label"] for level in levels], rotation=15)
        axis.set_xlim(-0.3, len(levels) - 0.7)
        axis.set_ylabel(system["metric"]["label"])
        axis.set_title(f"ladder {system['ladder']}: ✗ = breaks (at the top: did not finish ok)", fontsize=9)
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=8, loc="best")
    figure.suptitle(title)
    figure.tight_layout()
    with atomic_path(Path(path)) as temporary:
        figure.savefig(temporary, dpi=110, format="png")
    plt.close(figure)
    return Path(path)


def _current_fingerprints(paper_id: str) -> dict[str, str] | None:
    """``{ladder name: fingerprint}`` of the bundled ladders and contenders of a paper now; ``None`` if none."""
    from .definition import fingerprint
    from .papers import groups_of, papers

    contenders = papers().get(paper_id)
    if not contenders:
        return None
    return {ladder.name: fingerprint(text, [c.text for c in members])
            for ladder, _, text, members in groups_of(contenders)}


def bench_section(paper_id: str, docs_dir: Path) -> str | None:
    """The markdown of a reproduction page's "Survives a bench" section, or ``None`` without a ladder.

    Read from ``docs_dir/<paper_id>/ladder.json`` (written by ``fuzzy-sm ladder --paper``);
    a file whose fingerprints differ from the bundled ladders and scenarios now is
    reported as out of date, not shown.
    """
    path = Path(docs_dir) / paper_id / "ladder.json"
    try:
        document = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(document, dict) or not all(isinstance(s, dict) for s in document.get("systems") or []):
        document = {"systems": [{"ladder": None, "fingerprint": None}]}  # not one we wrote: out of date
    command = f"fuzzy-sm ladder --paper {paper_id} --jobs 2"
    lines = ["## Survives a bench", ""]
    recorded = {s["ladder"]: s["fingerprint"] for s in document.get("systems", [])}
    if _current_fingerprints(paper_id) != recorded:
        return "\n".join(lines + [f"The ladder results in `{paper_id}/ladder.json` are out of date (a scenario or a "
                                  f"ladder changed since they were run): run `{command}`.", ""])
    lines += [f"Every contender climbs the bundled robustness ladder of its system, from the scenario as published "
              f"to a bench's sensors and actuators ([robustness ladders](../ladder.md)); written by `{document['command']}` in "
              f"{document['wall_time_s']:.0f} s.", ""]
    for system in document["systems"]:
        lines += [f"Levels of `{system['ladder']}`:", ""]
        lines += [f"- **{level['label']}**: " + (", ".join(
            f"`{s}: {_flow(level[s])}`" for s in ("sensors", "actuators") if s in level) or "the scenario as published")
            for level in system["levels"]]
        rules = ", ".join([f"`{p}` is above {b:g}" for p, b in system["breaks"]["above"].items()]
                          + [f"`{p}` is below {b:g}" for p, b in system["breaks"]["below"].items()])
        lines += ["", "A controller breaks on a level where its run does not end ok (it diverges or leaves its "
                  "model's domain)" + (f", or where {rules}" if rules else "") + ".", ""]
        for contender in system["contenders"]:
            label = next((lv["label"] for lv in system["levels"] if lv["name"] == contender["breaks_at"]), None)
            verdict = "survives every level" if label is None else f"breaks at **{label}** ({contender['why']})"
            lines.append(f"- `{contender['scenario']}` ({contender['role'] or 'contender'}): {verdict}")
        lines.append("")
    lines += [markdown(document).rstrip(), "", f"![robustness ladder]({paper_id}/ladder.png)", ""]
    return "\n".join(lines)


def _flow(value) -> str:
    return yaml.safe_dump(value, default_flow_style=True, width=1000).strip()


__all__ = ["Ladder", "bench_section", "markdown", "plot", "write"]
