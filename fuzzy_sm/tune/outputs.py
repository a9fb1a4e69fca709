"""What a tune writes: ``best.yaml``, ``trials.csv``, ``convergence.png``, ``slices.png``, ``summary.md``, ``tune.json``.

Every file is written atomically (:mod:`fuzzy_sm.files`). ``best.yaml`` is the
scenario with the tuned gains, named ``<name>_tuned``, its ``expect:`` pins removed
(they pin the scenario as bundled) and its relative file references rewritten to
hold from the tune's folder, under a comment block saying how the gains were found.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

import yaml

from ..files import atomic_path, write_text
from .search import Trial
from .space import TuningSpace


def get_path(data, path: str):
    """The value at a key path of a scenario's raw mapping (``controller.K1``, ``initial_state[0]``), or ``None``."""
    from ..sweep.definition import _STEP

    node = data
    for match in _STEP.finditer(path):
        key = match.group(1) if match.group(1) is not None else int(match.group(2))
        try:
            node = node[key]
        except (KeyError, IndexError, TypeError):
            return None
    return node


def tuned_data(loaded, best: dict[str, float], out_dir: Path | None = None) -> dict:
    """The scenario's raw mapping with the best values set, renamed ``<name>_tuned``, without its ``expect:`` pins.

    With ``out_dir``, relative file references (the MJCF path, ``rms_of`` scenarios)
    are rewritten to hold from there.
    """
    from ..scenario import rms_references
    from ..sweep import set_path

    data = yaml.safe_load(loaded.text)
    for path, value in best.items():
        set_path(data, path, value)
    data["name"] = f"{loaded.name}_tuned"
    data.pop("expect", None)
    if out_dir is None:
        return data
    source = Path(loaded.path).resolve().parent

    def moved(reference: str) -> str:
        return os.path.relpath(source / reference, Path(out_dir).resolve())

    model = get_path(data, "plant.model")
    if isinstance(model, str) and (model.endswith(".xml") or "/" in model) and not Path(model).is_absolute() \
            and (source / model).is_file():
        data["plant"]["model"] = moved(model)
    for field, reference in rms_references(loaded.config).items():
        set_path(data, f"{field}.scenario", moved(reference.scenario))
    return data


def objective_text(space: TuningSpace) -> str:
    terms = " + ".join(f"{t.weight:g} x {t.metric}" for t in space.objective.terms)
    how = space.objective.aggregate
    aggregate = how if isinstance(how, str) else f"the {how.quantile:g} quantile"
    return f"{terms} per run ({space.objective.failed:g} for a run that did not end ok), {aggregate} over the seeds"


def best_yaml(loaded, space: TuningSpace, summary: dict, out_dir: Path) -> Path:
    """Write ``best.yaml``: the tuned scenario under a comment block saying how its gains were found."""
    data = tuned_data(loaded, summary["best"]["values"], out_dir)
    lines = [f"Tuned by fuzzy-sm tune: scenario {loaded.name} ({summary['scenario_path']}), "
             f"space {space.name} ({summary['space_path']})",
             f"sampler {space.sampler}, seed {summary['seed']}, budget {summary['budget']['trials']} trials "
             f"in batches of {space.batch} ({summary['budget']['runs']} runs, "
             f"{summary['budget']['simulated_seconds']:.6g} s simulated)",
             f"objective: {objective_text(space)}",
             f"tuning seeds: {', '.join(str(s) for s in summary['seeds'])}",
             f"untuned {summary['untuned']['objective']:.6g} -> best {summary['best']['objective']:.6g} "
             f"(trial {summary['best']['trial']})"]
    for path, value in summary["best"]["values"].items():
        was = summary["untuned"]["values"].get(path)
        bound = space.parameters[path]
        lines.append(f"  {path} = {value:.6g} (was {was if was is not None else 'its default'}; "
                     f"searched in [{bound.low:g}, {bound.high:g}]{', log-uniform' if bound.logarithmic else ''})")
    lines.append(f"again: {summary['command']}")
    header = "".join(f"# {line}\n" for line in lines)
    return write_text(out_dir / "best.yaml", header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


def trials_csv(trials: list[Trial], space: TuningSpace, seeds: list[int], path: Path) -> Path:
    """One row per trial: number, batch, objective, best so far, the values, each seed's objective, seconds."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    used = seeds[: len(trials[0].per_seed)] if trials else seeds
    writer.writerow(["trial", "batch", "objective", "best_so_far", *space.parameters,
                     *(f"seed_{s}" for s in used), "failed_runs", "simulated_seconds"])
    best = float("inf")
    for t in trials:
        best = min(best, t.objective)
        writer.writerow([t.number, t.batch, repr(t.objective), repr(best),
                         *(repr(t.values[p]) for p in space.parameters), *(repr(v) for v in t.per_seed),
                         sum(s != "ok" for s in t.statuses), repr(t.simulated_seconds)])
    return write_text(path, buffer.getvalue())


def plots(trials: list[Trial], space: TuningSpace, untuned: float, out_dir: Path) -> dict[str, Path]:
    """``convergence.png`` (best objective against trials) and ``slices.png`` (objective against each value)."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    objective = np.array([t.objective for t in trials])
    failed = objective >= space.objective.failed
    files = {}
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(np.arange(1, len(trials) + 1), np.minimum.accumulate(objective), drawstyle="steps-post", label="best so far")
    ax.scatter(np.arange(1, len(trials) + 1)[~failed], objective[~failed], s=8, alpha=0.4, label="trial")
    ax.axhline(untuned, color="k", ls="--", lw=1, label=f"untuned ({untuned:.4g})")
    ok = objective[~failed]
    if ok.size and ok.min() > 0:
        ax.set_yscale("log")
    ax.set(xlabel="evaluations (trials)", ylabel="objective", title=f"{space.name}: {space.sampler}")
    ax.legend(loc="upper right")
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.13, top=0.92)  # fixed margins: tight_layout costs seconds
    with atomic_path(out_dir / "convergence.png") as temporary:
        fig.savefig(temporary, format="png", dpi=110)
    plt.close(fig)
    files["convergence"] = out_dir / "convergence.png"
    n = len(space.parameters)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2), squeeze=False, sharey=True)
    best = min(trials, key=lambda t: (t.objective, t.number))
    for ax, (path, bound) in zip(axes[0], space.parameters.items(), strict=True):
        values = np.array([t.values[path] for t in trials])
        ax.scatter(values[~failed], objective[~failed], s=8, c=np.arange(len(trials))[~failed], cmap="viridis")
        ax.scatter([best.values[path]], [best.objective], marker="*", s=120, color="r")
        if bound.logarithmic:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # a short range labels its minor ticks
        if ok.size and ok.min() > 0:
            ax.set_yscale("log")
        ax.set_xlabel(path)
    axes[0][0].set_ylabel("objective (colour: trial)")
    fig.subplots_adjust(left=0.9 / (3.2 * n), right=1 - 0.1 / (3.2 * n), bottom=0.17, top=0.95, wspace=0.12)
    with atomic_path(out_dir / "slices.png") as temporary:
        fig.savefig(temporary, format="png", dpi=110)
    plt.close(fig)
    files["slices"] = out_dir / "slices.png"
    return files


def summary_markdown(space: TuningSpace, summary: dict) -> str:
    rows = "\n".join(
        f"| `{p}` | {summary['untuned']['values'].get(p, '-')} | {v:.6g} | [{space.parameters[p].low:g}, "
        f"{space.parameters[p].high:g}]{' log' if space.parameters[p].logarithmic else ''} |"
        for p, v in summary["best"]["values"].items())
    budget = summary["budget"]
    return (f"# Tune of {summary['scenario']} on space {space.name}\n\n"
            f"Objective: {objective_text(space)}; tuning seeds {', '.join(map(str, summary['seeds']))}.\n\n"
            f"| | objective |\n|---|---|\n| untuned | {summary['untuned']['objective']:.6g} |\n"
            f"| best (trial {summary['best']['trial']}) | {summary['best']['objective']:.6g} |\n\n"
            f"| parameter | untuned | best | searched |\n|---|---|---|---|\n{rows}\n\n"
            f"Budget: {budget['trials']} evaluations (trials) in batches of {space.batch}, {budget['runs']} runs, "
            f"{budget['simulated_seconds']:.6g} s simulated ({space.sampler} sampler, seed {summary['seed']}); "
            f"{summary['wall_seconds']:.1f} s of wall time.\n\n"
            f"Repeat: `{summary['command']}`\n")


def write_all(loaded, space: TuningSpace, trials: list[Trial], seeds: list[int], summary: dict,
              out_dir: Path) -> dict[str, Path]:
    """Every output of a finished tune; ``tune.json`` last (a folder with it holds a whole tune)."""
    files = {"trials": trials_csv(trials, space, seeds, out_dir / "trials.csv"),
             "best": best_yaml(loaded, space, summary, out_dir)}
    files.update(plots(trials, space, summary["untuned"]["objective"], out_dir))
    files["summary"] = write_text(out_dir / "summary.md", summary_markdown(space, summary))
    files["tune"] = write_text(out_dir / "tune.json", json.dumps(summary, indent=2) + "\n")
    return files
