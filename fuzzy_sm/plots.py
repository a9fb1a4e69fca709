"""The plot of a run: tracked outputs against their references, the controller's
internal signals, and the control, on one time axis (the panels a reader of
paper 001 expects: x1, x3, s1 and s2, S, u).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from . import chunked  # noqa: E402
from .log import RunResult  # noqa: E402

#: Samples a line keeps before it is reduced to its envelope: far more than a figure has pixels.
MAX_LINE_SAMPLES = 40_000


def envelope(*series: np.ndarray, max_samples: int = MAX_LINE_SAMPLES) -> np.ndarray | slice:
    """Indices that keep every series' look at plot resolution: in each of ``max_samples // 2``
    equal buckets of samples, the first sample and those where a series is smallest and largest.

    A long run (300 s at 1 ms is 300,000 samples a line) is drawn from a few tens of
    thousands of points, so a figure's memory does not grow with the run; a short
    run keeps every sample (``slice(None)``).
    """
    n = len(series[0])
    if n <= max_samples:
        return slice(None)
    buckets = max(1, max_samples // (1 + 2 * len(series)))
    edges = np.linspace(0, n, buckets + 1).astype(int)
    keep = [edges[:-1], [n - 1]]
    for values in series:  # non-finite values count as 0, replaced bucket by bucket (no copy of the whole line)
        lows, highs = np.empty(buckets, dtype=int), np.empty(buckets, dtype=int)
        for i, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
            bucket = values[a:b]
            bucket = np.where(np.isfinite(bucket), bucket, 0.0)
            lows[i], highs[i] = bucket.argmin(), bucket.argmax()
        keep += [edges[:-1] + lows, edges[:-1] + highs]
    return np.unique(np.concatenate(keep))


#: Largest magnitude drawn: beyond it matplotlib's axis arithmetic overflows (a diverged run's 1e308).
MAX_DRAWN = 1e100


def drawable(values: np.ndarray) -> np.ndarray:
    """``values`` with magnitudes beyond :data:`MAX_DRAWN` left out (NaN: a gap in the line), so that the
    plot of a run that blew up shows it up to there instead of failing."""
    values = np.asarray(values, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.where(np.abs(values) <= MAX_DRAWN, values, np.nan)


def run_figure(result: RunResult, plant, controller, title: str) -> Figure:
    """The figure of one run: a panel per tracked output (with its reference), per controller panel, per input.

    Returns a pyplot figure (the caller saves, shows or closes it); a diverged run is marked in red.
    """
    log = result.log
    panels: list[tuple[str, list[tuple[str, str, dict]]]] = []
    for output, ref, description in zip(
        plant.output_names, plant.reference_names,
        (plant.state_descriptions[plant.state_names.index(o)] for o in plant.output_names),
    ):
        lines = [(output, output, {"lw": 1.4})]
        if np.any(log[ref] != 0):
            lines.append((ref, f"{ref} (reference)", {"lw": 1.0, "ls": "--", "color": "k"}))
        panels.append((f"{output}: {description}", lines))
    for panel_title, names in controller.plot_panels():
        panels.append((panel_title, [(n, n, {"lw": 1.2}) for n in names if n in log]))
    for name, description in zip(plant.input_names, plant.input_descriptions):
        panels.append((f"{name}: {description}", [(name, name, {"lw": 1.0, "color": "tab:red"})]))

    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 1.9 * len(panels) + 0.8), sharex=True, squeeze=False)
    t = log.t
    for ax, (panel_title, lines) in zip(axes[:, 0], panels):
        for name, label, style in lines:
            values = log[name]  # one column at a time: a long log is never whole in memory
            keep = envelope(values)
            ax.plot(t[keep], drawable(values[keep]), label=label, **style)
        ax.set_title(panel_title, fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right", ncol=min(3, len(lines)))
        if result.diverged and result.diverged_at is not None:
            ax.axvline(result.diverged_at, color="red", lw=1.2, ls=":")
    axes[-1, 0].set_xlabel("t [s]")
    status = f"DIVERGED at t = {result.diverged_at:.3f} s" if result.diverged else "ok"
    fig.suptitle(f"{title} ({status})", fontsize=11, color="red" if result.diverged else "black")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.35 / fig.get_size_inches()[1]))  # room for the title
    return fig


def plot_run(result: RunResult, plant, controller, path: Path, title: str) -> Path:
    """:func:`run_figure` saved to ``path`` (``plot.png`` of a run folder)."""
    fig = run_figure(result, plant, controller, title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_comparison(runs, path: Path, title: str, late_window: float = 10.0, bands=(0.05, 0.01)) -> Path:
    """Several runs overlaid on a common time axis (paper 000's Figures 6-9 for a pair).

    ``runs`` is a list of ``(label, RunResult, plant, controller)``. Rows: every
    tracked output against its reference, ``|S|`` of the top sliding surface on a
    log scale with the transition bands (when every controller has one), and the
    control. Left column: the whole run; right column: its last ``late_window``
    seconds, where the residual errors live.
    """
    plant = runs[0][2]
    rows: list[tuple[str, str, bool]] = [(o, f"{o}: {plant.state_descriptions[plant.state_names.index(o)]}", False)
                                         for o in plant.output_names]
    if all(getattr(c, "top_surface", None) for _, _, _, c in runs):
        rows.append(("|S|", "top sliding surface |S|", True))
    rows += [(u, f"{u}: {d}", False) for u, d in zip(plant.input_names, plant.input_descriptions)]
    end = max((r.log.t[-1] for _, r, _, _ in runs if len(r.log)), default=0.0)
    fig, axes = plt.subplots(len(rows), 2, figsize=(13, 2.3 * len(rows) + 0.8), squeeze=False,
                             gridspec_kw={"width_ratios": [2.2, 1]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for row, (name, row_title, log_scale) in enumerate(rows):
        is_output = name in plant.output_names
        reference = plant.reference_names[plant.output_names.index(name)] if is_output else None
        tracking = is_output and any(np.any(r.log[reference] != 0) for _, r, _, _ in runs if len(r.log))
        for column, ax in enumerate(axes[row]):
            late = column == 1
            for i, (label, result, run_plant, controller) in enumerate(runs):
                log = result.log
                if not len(log):
                    continue
                keep = slice(None) if not late else log.t >= end - late_window
                t = log.t[keep]
                if name == "|S|":
                    values = np.abs(log[controller.top_surface][keep])
                elif late and tracking:  # on the enlarged tail the error says more than the overlaid curves
                    values = log[name][keep] - log[reference][keep]
                else:
                    values = log[name][keep]
                marker = f" (DIVERGED at {result.diverged_at:.3f} s)" if result.diverged else ""
                drawn = envelope(values)
                ax.plot(t[drawn], drawable(values[drawn]), lw=1.0, color=colors[i % len(colors)],
                        label=f"{label}{marker}")
                if tracking and not late and i == 0:
                    reference_values = log[reference][keep]
                    drawn = envelope(reference_values)
                    ax.plot(t[drawn], reference_values[drawn], lw=0.9, ls="--", color="k",
                            label=f"{reference} (reference)")
            if log_scale:
                ax.set_yscale("log")
                for band in bands:
                    ax.axhline(band, color="grey", lw=0.8, ls=":")
            if late and tracking:
                ax.axhline(0, color="k", lw=0.6)
            ax.grid(True, alpha=0.3)
            late_title = f"last {late_window:g} s" + (f": {name} - {reference}" if tracking else "")
            ax.set_title(late_title if late else row_title, fontsize=9, loc="left")
            if not late:
                ax.legend(fontsize=8, loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def phase_figure(result: RunResult, plant, title: str) -> Figure:
    """Phase portraits: the rate error against the error of every tracked output (paper 002's Figs. 9, 11)."""
    log = result.log
    outputs = plant.output_names
    fig, axes = plt.subplots(1, len(outputs), figsize=(4.2 * len(outputs), 3.9), squeeze=False)
    for ax, output, rate, ref in zip(axes[0], outputs, plant.output_rates, plant.reference_names):
        index = plant.output_names.index(output)
        e = log.difference(output, ref)  # one column at a time, and blockwise: a long log is never copied whole
        reference_rate = chunked.gradient(log[ref], log.t) if len(log) > 1 else 0 * e
        e_dot = log.difference(rate, reference_rate)  # into the rate's array: no third column
        keep = envelope(e, e_dot)
        ax.plot(drawable(e[keep]), drawable(e_dot[keep]), lw=0.9)
        ax.plot(drawable(e[:1]), drawable(e_dot[:1]), "o", color="tab:green", label="start")
        ax.plot(drawable(e[-1:]), drawable(e_dot[-1:]), "s", color="tab:red", label="end")
        ax.axhline(0, color="grey", lw=0.6)
        ax.axvline(0, color="grey", lw=0.6)
        ax.set_xlabel(f"e = {output} - {ref}")
        ax.set_ylabel(f"d e / dt ({rate})")
        ax.set_title(plant.state_descriptions[plant.state_names.index(output)], fontsize=9)
        ax.grid(True, alpha=0.3)
        if index == 0:
            ax.legend(fontsize=8)
    fig.suptitle(f"{title}: phase portraits", fontsize=11)
    fig.tight_layout()
    return fig


def plot_phase(result: RunResult, plant, path: Path, title: str) -> Path:
    """:func:`phase_figure` saved to ``path`` (``phase.png`` of a run folder)."""
    fig = phase_figure(result, plant, title)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
