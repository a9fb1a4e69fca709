"""What a sweep says: the summary (success rates, metric quantiles), the paired ordering of two
scenarios, and the plots, all read from a :class:`~fuzzy_sm.sweep.store.ResultStore` and its
:class:`~fuzzy_sm.sweep.definition.Plan`.

A run whose drawn values make an invalid scenario is reported apart (it is not a
controller's failure); a settling or transition time that never came counts as
``inf`` ("never"), not as a missing value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .definition import Plan
from .store import ResultStore


def _float(value) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def default_metrics(columns: Sequence[str]) -> list[str]:
    preferred = ["controller.transition_time"] + [c for c in columns if c.startswith("outputs.") and c.endswith(".iae")][:2]
    return [m for m in preferred if m in columns] or [c for c in columns if c.startswith("outputs.")][:1]


def summary(store: ResultStore, p: Plan, metrics: Sequence[str]) -> str:
    """Markdown: success rate and metric quantiles (5 %, 50 %, 95 %) per scenario."""
    lines = [f"# Sweep {p.name}", "", f"{len(store.rows)} of {len(p.rows)} runs; varied: "
             + ", ".join(f"`{k}` ({s.kind}{list(s.args)})" for k, s in p.config.vary.items()), "",
             "| scenario | runs | ok | success | " + " | ".join(f"{m} (5 / 50 / 95 %)" for m in metrics) + " |",
             "|---|---|---|---|" + "---|" * len(metrics)]
    for loaded in p.scenarios:
        rows = [r for r in store.rows if r["scenario"] == loaded.name]
        ok = [r for r in rows if r["status"] == "ok"]
        cells = []
        for m in metrics:
            values = [v for v in (_metric_value(store, r, m) for r in ok) if v is not None]
            finite = [v for v in values if v != math.inf]
            cell = " / ".join(f"{q:.4g}" for q in np.percentile(finite, [5, 50, 95])) if finite else "-"
            cells.append(cell + (f" ({len(values) - len(finite)} never)" if len(finite) < len(values) else ""))
        valid = [r for r in rows if r["status"] != "invalid"]
        rate = f"{100 * len(ok) / len(valid):.0f} %" if valid else "-"
        lines.append(f"| {loaded.name} | {len(rows)} | {len(ok)} | {rate} | " + " | ".join(cells) + " |")
    invalid = [r for r in store.rows if r["status"] == "invalid"]
    if invalid:  # drawn values the scenario cannot take (a negative mass): not a controller's failure
        lines += ["", f"{len(invalid)} runs were not run: their drawn values make an invalid scenario "
                  f"(success rates leave them out); the first: {invalid[0]['message']}"]
    return "\n".join(lines) + "\n"


def _metric_value(store: ResultStore, row: dict, metric: str) -> float | None:
    """A finished run's metric; ``inf`` for a settling or transition time that never came (an empty cell)."""
    if row["status"] != "ok":
        return None
    value = _float(row.get(metric))
    never = metric in (store.columns or []) and row.get(metric) == "" and _never_comes(metric)
    return math.inf if never else value


def _never_comes(metric: str) -> bool:
    """Whether an empty ``metric`` is a time that never came (``inf``: not settled), not a missing value."""
    from ..metrics import METRICS  # the registry, filled by the metrics module

    name = metric.rsplit(".", 1)[-1]
    if name in METRICS:
        return METRICS[name].missing is not None  # e.g. settling_time, "not settled"
    return name.startswith("transition_time")  # the sliding-mode controllers' own settling times of |S|


def paired(store: ResultStore, p: Plan, metric: str) -> list[dict] | None:
    """For two scenarios swept over the same design: the metric of both at every design point."""
    if len(p.scenarios) != 2:
        return None
    params = list(p.config.vary)
    a, b = (s.name for s in p.scenarios)
    table: dict[tuple, dict] = {}
    for row in store.rows:
        key = tuple(row[k] for k in params)
        entry = table.setdefault(key, dict(zip(params, (_float(v) for v in key), strict=True)))
        entry[row["scenario"]] = _metric_value(store, row, metric)
        entry[row["scenario"] + ":status"] = row["status"]
    points = [e for e in table.values() if a + ":status" in e and b + ":status" in e]
    for e in points:
        va, vb = e.get(a), e.get(b)
        e["holds"] = None if va is None or vb is None else va < vb
    return sorted(points, key=lambda e: tuple(e[k] for k in params))


def _cell(entry: dict, scenario: str) -> str:
    value = entry.get(scenario)
    if value is not None:
        return "never" if value == math.inf else f"{value:.4g}"
    return "invalid" if entry[scenario + ":status"] == "invalid" else "diverged"


def ordering_text(store: ResultStore, p: Plan, metric: str) -> str:
    points = paired(store, p, metric)
    if not points:
        return ""
    a, b = (s.name for s in p.scenarios)
    params = list(p.config.vary)
    held = sum(e["holds"] is True for e in points)
    judged = sum(e["holds"] is not None for e in points)
    lines = [f"## Where `{metric}` of {a} is below {b}'s", "",
             f"{held} of {judged} design points (where both runs finished; {len(points)} points in all).", "",
             "| " + " | ".join(params) + f" | {a} | {b} | {a} lower |", "|" + "---|" * (len(params) + 3)]
    if len(points) <= 60:
        for e in points:
            cells = [f"{e[k]:.4g}" for k in params] + [
                _cell(e, a), _cell(e, b),
                "-" if e["holds"] is None else ("yes" if e["holds"] else "no")]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot(store: ResultStore, p: Plan, metrics: Sequence[str], path: Path) -> Path:
    """Each metric against each swept value (failures marked), and success rates over the first two."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = list(p.config.vary)
    names = [s.name for s in p.scenarios]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    heat = len(params) >= 2
    n_rows = len(metrics) + (1 if heat else 0)
    width = max(len(params), (len(names) + (1 if len(names) == 2 else 0)) if heat else 1)
    fig, axes = plt.subplots(n_rows, width, figsize=(4.6 * width, 3.3 * n_rows), squeeze=False)
    for row, metric in enumerate(metrics):
        _metric_row(axes[row], store, p, metric, names, colors)
    if heat:
        _success_maps(fig, axes[-1], store, params[:2], names)
    points = paired(store, p, metrics[0]) if metrics else None
    if points and len(params) >= 2 and heat:  # where the first scenario is the lower one, over the first two axes
        _ordering_map(axes[-1], points, params[:2], names, metrics[0])
    fig.suptitle(f"sweep {p.name}: {len(store.rows)} runs", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.3 / fig.get_size_inches()[1]))
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _metric_row(axes, store: ResultStore, p: Plan, metric: str, names: list[str], colors: list) -> None:
    """One row of the figure: ``metric`` against each swept value, every scenario, diverged runs marked on top."""
    params = list(p.config.vary)
    for column, param in enumerate(params):
        ax = axes[column]
        for i, name in enumerate(names):
            rows = [r for r in store.rows if r["scenario"] == name and r["status"] != "invalid"]
            x = np.array([_float(r[param]) for r in rows], dtype=float)
            y = np.array([_float(r.get(metric)) if r["status"] == "ok" else np.nan for r in rows], dtype=float)
            ax.scatter(x, y, s=18, color=colors[i % len(colors)], label=name, alpha=0.8)
            failed = np.array([r["status"] != "ok" for r in rows])
            if failed.any():
                top = np.nanmax(y) if np.isfinite(y).any() else 1.0
                ax.scatter(x[failed], np.full(failed.sum(), top), marker="x", color=colors[i % len(colors)],
                           s=40, label=f"{name}: diverged")
        if p.config.vary[param].logarithmic:
            ax.set_xscale("log")
        ax.set_xlabel(param)
        ax.set_ylabel(metric)
        ax.grid(True, alpha=0.3)
        if column == 0:
            ax.legend(fontsize=7)
    for column in range(len(params), len(axes)):
        axes[column].axis("off")


def _success_maps(fig, axes, store: ResultStore, axis_params: list[str], names: list[str]) -> None:
    """The last row: each scenario's success rate over the first two swept values (binned, for random draws)."""
    px, py = axis_params
    for column, name in enumerate(names):
        ax = axes[column]
        rows = [r for r in store.rows if r["scenario"] == name and r["status"] != "invalid"]
        xs = sorted({_float(r[px]) for r in rows})
        ys = sorted({_float(r[py]) for r in rows})
        if len(xs) > 12 or len(ys) > 12:  # random draws: bin them
            xs = list(np.quantile([_float(r[px]) for r in rows], np.linspace(0, 1, 9)))
            ys = list(np.quantile([_float(r[py]) for r in rows], np.linspace(0, 1, 9)))
            index = lambda v, edges: min(int(np.searchsorted(edges, v, side="right")) - 1, len(edges) - 2)  # noqa: E731
            shape = (len(ys) - 1, len(xs) - 1)
        else:
            index = lambda v, values: values.index(v)  # noqa: E731
            shape = (len(ys), len(xs))
        ok, count = np.zeros(shape), np.zeros(shape)
        for r in rows:
            i, j = index(_float(r[py]), ys), index(_float(r[px]), xs)
            count[i, j] += 1
            ok[i, j] += r["status"] == "ok"
        with np.errstate(invalid="ignore"):
            image = ax.imshow(ok / count, origin="lower", vmin=0, vmax=1, cmap="RdYlGn", aspect="auto")
        ax.set_xticks(range(shape[1]), [f"{v:.3g}" for v in xs[: shape[1]]], rotation=45, fontsize=7)
        ax.set_yticks(range(shape[0]), [f"{v:.3g}" for v in ys[: shape[0]]], fontsize=7)
        ax.set_xlabel(px)
        ax.set_ylabel(py)
        ax.set_title(f"{name}: success rate", fontsize=9)
        fig.colorbar(image, ax=ax, fraction=0.046)
    for column in range(len(names), len(axes)):
        axes[column].axis("off")


def _ordering_map(axes, points: list[dict], axis_params: list[str], names: list[str], metric: str) -> None:
    """Beside the success maps, for a grid: where the first scenario's ``metric`` is the lower one."""
    px, py = axis_params
    xs, ys = sorted({e[px] for e in points}), sorted({e[py] for e in points})
    if len(xs) <= 12 and len(ys) <= 12 and len(axes) > len(names):
        ax = axes[len(names)]
        ax.axis("on")
        grid = np.full((len(ys), len(xs)), np.nan)
        for e in points:
            if e["holds"] is not None:
                grid[ys.index(e[py]), xs.index(e[px])] = 1.0 if e["holds"] else 0.0
        ax.imshow(grid, origin="lower", vmin=0, vmax=1, cmap="coolwarm_r", aspect="auto")
        ax.set_xticks(range(len(xs)), [f"{v:.3g}" for v in xs], rotation=45, fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{v:.3g}" for v in ys], fontsize=7)
        ax.set_xlabel(px)
        ax.set_ylabel(py)
        ax.set_title(f"blue: {names[0]} lower\n({metric})", fontsize=8)
