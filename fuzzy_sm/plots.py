"""The plot of a run: tracked outputs against their references, the controller's
internal signals, and the control, on one time axis (the panels a reader of
seed 001 expects: x1, x3, s1 and s2, S, u).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .sim.loop import RunResult  # noqa: E402


def plot_run(result: RunResult, plant, controller, path: Path, title: str) -> Path:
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
            ax.plot(t, log[name], label=label, **style)
        ax.set_title(panel_title, fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right", ncol=min(3, len(lines)))
        if result.diverged and result.diverged_at is not None:
            ax.axvline(result.diverged_at, color="red", lw=1.2, ls=":")
    axes[-1, 0].set_xlabel("t [s]")
    status = f"DIVERGED at t = {result.diverged_at:.3f} s" if result.diverged else "ok"
    fig.suptitle(f"{title} ({status})", fontsize=11, color="red" if result.diverged else "black")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
