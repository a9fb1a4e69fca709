"""Side by side: run several scenarios and put their metrics and signals next to each other.

``fuzzy-sm compare A.yaml B.yaml ... --out DIR`` runs every scenario into
``DIR/<name>/`` (the same outputs as ``fuzzy-sm run``), then writes

* ``DIR/comparison.md``: one metrics table, a column per scenario;
* ``DIR/comparison.png``: every tracked output, the top sliding surface and the
  control of all runs overlaid on one time axis (:func:`fuzzy_sm.plots.plot_comparison`).

A run that diverges is part of the comparison (marked as such), not a failure of it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from . import runner
from .scenario import LoadedScenario


@dataclass
class Row:
    label: str
    path: tuple[str, ...]  # keys into metrics.json
    digits: int = 4
    missing: str = "-"  # shown for null: "not settled" where null means that


def metric_rows(documents: Sequence[dict]) -> list[Row]:
    """The table's rows: what every document has, in a reader's order."""
    rows = [Row("status", ("status",)), Row("diverged at [s]", ("diverged_at",))]
    outputs = list(documents[0]["outputs"])
    for output in outputs:
        rows += [
            Row(f"{output}: settling time [s]", ("outputs", output, "settling_time"), missing="not settled"),
            Row(f"{output}: max |e|, last window", ("outputs", output, "late_max_error")),
            Row(f"{output}: IAE", ("outputs", output, "iae")),
            Row(f"{output}: RMSE", ("outputs", output, "rmse")),
        ]
    shared = set.intersection(*(set(d.get("controller", {})) for d in documents))
    for key in documents[0].get("controller", {}):  # in the order the controller reports them
        if key not in shared or key == "transition_time":  # the latter repeats the first band's entry
            continue
        if key.startswith("transition_time_"):
            band = key.removeprefix("transition_time_")
            rows.append(Row(f"transition time, last |S| > {band} [s]", ("controller", key), missing="not settled"))
        else:
            label = {"late_max_abs_S": "max |S|, last window",
                     "guard_active_fraction": "guard active (fraction of time)"}.get(key, key)
            rows.append(Row(label, ("controller", key)))
    rows += [Row("max |u|", ("control", "max_abs")), Row("ISV = int u^2 dt", ("control", "isv")),
             Row("chattering [per s]", ("control", "chattering"))]
    return rows


def lookup(document: dict, path: tuple[str, ...]):
    value = document
    for key in path:
        if not isinstance(value, dict) or key not in value:
            return None
        value = value[key]
    return value


def format_value(value, digits=4, missing="-") -> str:
    if value is None:
        return missing
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def markdown_table(names: Sequence[str], documents: Sequence[dict]) -> str:
    lines = ["| metric | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for row in metric_rows(documents):
        cells = [format_value(lookup(d, row.path), row.digits, row.missing) for d in documents]
        lines.append(f"| {row.label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


@dataclass
class Comparison:
    outputs: list[runner.RunOutputs]
    table: str
    files: dict[str, Path]


def compare(scenarios: Sequence[LoadedScenario], out_dir: Path, *, video: bool = False,
            on_run: Callable[[runner.RunOutputs], None] | None = None) -> Comparison:
    from .plots import plot_comparison

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ValueError("two scenarios share a name; their output folders would collide")
    results = []
    for loaded in scenarios:
        outputs = runner.run(loaded, out_dir / loaded.name, video=video)
        results.append(outputs)
        if on_run:
            on_run(outputs)
    table = markdown_table(names, [o.metrics for o in results])
    files = {"table": out_dir / "comparison.md", "plot": out_dir / "comparison.png"}
    files["table"].write_text(f"# {' vs '.join(names)}\n\n{table}")
    runs = [(o.setup.scenario.name, o.result, o.setup.plant, o.setup.controller) for o in results]
    window = scenarios[0].config.metrics.late_window
    plot_comparison(runs, files["plot"], " vs ".join(names), late_window=window,
                    bands=tuple(scenarios[0].config.metrics.transition_bands))
    return Comparison(results, table, files)
