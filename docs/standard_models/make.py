"""Run the published controllers on the standard models and write their results table.

``python docs/standard_models/make.py`` runs every bundled ``scenarios/std_*.yaml`` (the papers'
controllers on dm_control's and Gymnasium's models, docs/standard_models.md) and writes the
table into docs/standard_models.md and docs/results.md, between the marker lines below. Nothing in
the table is typed: each cell comes from a run's metrics (docs/metrics.md) or its logged joint
positions. ``--check`` writes nothing and exits 1 where a file's table differs from the runs'.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
TARGETS = (ROOT / "docs" / "results.md", ROOT / "docs" / "standard_models.md")
BEGIN = "<!-- standard models table: python docs/standard_models/make.py writes it -->"
END = "<!-- end of the standard models table -->"
HEADER = ("| scenario | model | controller | result | IAE per output | largest \\|u\\| commanded | "
          "largest \\|u\\| applied | time in saturation | joint limits reached |")


def scenario_paths() -> list[Path]:
    """The bundled scenarios on standard models, in name order."""
    return sorted(SCENARIOS.glob("std_*.yaml"))


def run(path: Path):
    """``(setup, metrics document, log)`` of one scenario run in-process, as ``fuzzy-sm run`` runs it."""
    from fuzzy_sm import runner
    from fuzzy_sm.scenario import build, load_scenario

    setup = build(load_scenario(path))
    result = setup.loop.run()
    return setup, runner.metrics_document(setup, result), result.log


def limits_reached(model, qpos: np.ndarray) -> list[str]:
    """Names of the limited joints whose logged position ``qpos`` ``(n, nq)`` came within the joint's
    ``margin`` of its range, where MuJoCo's limit constraint acts."""
    import mujoco

    reached = []
    for joint in np.flatnonzero(model.jnt_limited):
        # int(): a numpy integer is not `in` a tuple of MuJoCo's enums (their __eq__ only runs one way)
        if int(model.jnt_type[joint]) not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            continue
        column = qpos[:, model.jnt_qposadr[joint]]
        low, high = model.jnt_range[joint] + np.array([1.0, -1.0]) * model.jnt_margin[joint]
        if len(column) and (column.min() <= low or column.max() >= high):
            reached.append(model.joint(joint).name or f"joint {joint}")
    return reached


def _number(value, digits: int = 4) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def row(path: Path, ran=None) -> str:
    """The table row of one scenario, from its run (``ran``: :func:`run`'s result, else it runs now)."""
    setup, document, log = run(path) if ran is None else ran
    config = setup.scenario.config
    origin = document.get("model", {})
    model = f"{origin.get('package', '?')} {origin.get('name', config.plant.model)}"
    status = document["status"]
    if status == "ok":
        result = f"ok ({document['simulated_time']:g} s)"
    else:
        at = document.get("diverged_at") or document.get("stopped_at")
        result = f"**{status}** at t = {_number(at)} s" + (f": {document['message']}" if document.get("message") else "")
    iae = ", ".join(f"{name} {_number(document['outputs'][name]['iae'], 3)}" for name in setup.plant.output_names)
    control = document["control"]
    reached = limits_reached(setup.model, log.qpos)
    cells = [f"`{path.name}`", model, config.controller["type"], result, iae, _number(control.get("max_abs")),
             _number(control.get("max_applied")), f"{100 * control.get('saturated_fraction', 0.0):.1f} %",
             ", ".join(reached) or "none"]
    return "| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |"


def table() -> list[str]:
    """The whole table, a line per scenario, from fresh runs."""
    columns = HEADER.replace("\\|", "").count("|") - 1
    return [HEADER, "|" + "---|" * columns, *(row(p) for p in scenario_paths())]


def replace_table(text: str, lines: list[str], name: str) -> str:
    """``text`` with the lines between :data:`BEGIN` and :data:`END` replaced by ``lines``."""
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{name}: the marker lines {BEGIN!r} and {END!r} are missing")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + BEGIN + "\n" + "\n".join(lines) + "\n" + END + tail


def table_in(path: Path) -> list[str]:
    """The table lines a file holds between the markers."""
    text = path.read_text()
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip("\n").splitlines()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare the files' tables with fresh runs")
    args = parser.parse_args(argv)
    lines = table()
    if args.check:
        stale = [str(p.relative_to(ROOT)) for p in TARGETS if table_in(p) != lines]
        for name in stale:
            print(f"{name}: the standard models table differs from the runs", file=sys.stderr)
        return 1 if stale else 0
    from fuzzy_sm.files import write_text

    for target in TARGETS:
        write_text(target, replace_table(target.read_text(), lines, target.name))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
