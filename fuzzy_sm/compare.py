"""Side by side: run several scenarios and put their metrics and signals next to each other.

``fuzzy-sm compare A.yaml B.yaml ... --out DIR [--seeds N] [--jobs J]`` runs every
scenario into ``DIR/<name>/`` (the same outputs as ``fuzzy-sm run``), then writes

* ``DIR/comparison.md`` and ``DIR/comparison.csv``: one metrics table, a column per
  scenario;
* ``DIR/comparison.png``: every tracked output, the top sliding surface and the
  control of all runs overlaid on one time axis (:func:`fuzzy_sm.plots.plot_comparison`).

With ``--seeds N`` a *stochastic* scenario (one that draws random numbers: random
masses, noise loads) runs once per seed ``0 .. N-1`` into ``DIR/<name>/seed_<k>/``
and its column reports ``mean ± std`` over the seeds (``metrics_over_seeds.json``
holds every value); deterministic scenarios run once. ``--jobs J`` runs the
independent runs in J processes. A run that diverges is part of the comparison
(marked as such), not a failure of it.

Ctrl-C keeps every finished run folder (the same command resumes, reusing them)
and never leaves the run in progress looking finished; nothing is written outside
``DIR``.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import runner
from .errors import InputError, Interrupted, NoRendererError
from .locks import folder_lock
from .log import Log
from .provenance import read_stamp, recorded_engine
from .scenario import LoadedScenario, Setup, build, load_scenario_text


@dataclass
class Row:
    label: str
    path: tuple[str, ...]  # keys into metrics.json
    digits: int = 4
    missing: str = "-"  # shown for null: "not settled" where null means that


def metric_rows(documents: Sequence[dict]) -> list[Row]:
    """The table's rows: what every document has, in a reader's order (the metrics' ``rank``)."""
    from .metrics import metrics_of
    from .registry import METRICS

    def present(name, m):  # a metric of actuator limits only where some run's inputs have them
        return not m.limited or any(name in d.get("control", {}) for d in documents)

    def ranked(kind):
        return sorted(((name, m) for name, m in metrics_of(kind) if m.row and present(name, m)),
                      key=lambda item: item[1].rank)

    rows = [Row("status", ("status",)), Row("diverged at [s]", ("diverged_at",))]
    if any(isinstance(d.get("engine"), dict) for d in documents):  # which form of the loop ran it (compiled or not)
        rows.append(Row("engine path", ("engine", "path")))
    for output in documents[0]["outputs"]:
        rows += [Row(f"{output}: {m.row}", ("outputs", output, name), missing=m.missing or "-")
                 for name, m in ranked("output")]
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
    control = documents[0]["control"]
    # several inputs: one entry each (a metric's own value may be a dict too: mean and std over seeds)
    inputs = [k for k, v in control.items() if isinstance(v, dict) and k not in METRICS]
    for name, m in ranked("control"):
        if m.input_row:
            rows += [Row(m.input_row.format(input=k), ("control", k, name), missing=m.missing or "-") for k in inputs
                     if not m.limited or any(name in d["control"].get(k, {}) for d in documents)]
    for name, m in ranked("control"):
        summed = " (sum)" if inputs and m.input_row and m.combine == "sum" else ""
        rows.append(Row(m.row + summed, ("control", name), missing=m.missing or "-"))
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
    if isinstance(value, dict) and "mean" in value:  # aggregated over seeds
        if value["mean"] is None:
            return missing
        return f"{value['mean']:.{digits}g} ± {value['std']:.2g}"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def aggregate(documents: Sequence[dict]) -> dict:
    """The documents of one scenario's seeds merged: numbers become ``{"mean", "std", "values"}``."""
    first = documents[0]
    if isinstance(first, dict):
        return {key: aggregate([d.get(key) for d in documents]) for key in first}
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in documents):
        values = [float(v) for v in documents]
        return {"mean": float(np.mean(values)), "std": float(np.std(values)), "values": values}
    if all(v is None or isinstance(v, (int, float)) for v in documents) and any(v is not None for v in documents):
        values = [None if v is None else float(v) for v in documents]  # e.g. some seeds never settled
        return {"mean": None, "std": None, "values": values}
    if first is not None and all(v == first for v in documents):
        return first
    if all(isinstance(v, str) for v in documents):  # status: "ok" x 9, "diverged" x 1
        counts = {v: documents.count(v) for v in dict.fromkeys(documents)}
        return ", ".join(f"{v} x{n}" if len(counts) > 1 else v for v, n in counts.items())
    return None


def seeds_text(seeds: Sequence[int]) -> str:
    """``0-9`` for a run of consecutive seeds, else the seeds listed."""
    seeds = list(seeds)
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def table_cells(names: Sequence[str], documents: Sequence[dict]) -> list[list[str]]:
    return [[row.label] + [format_value(lookup(d, row.path), row.digits, row.missing) for d in documents]
            for row in metric_rows(documents)]


def markdown_table(names: Sequence[str], documents: Sequence[dict]) -> str:
    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    lines = ["| metric | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in table_cells(names, documents)]
    return "\n".join(lines) + "\n"


@dataclass
class ScenarioResult:
    """One scenario of a comparison: its setup, the metrics (aggregated over seeds) and the first run's log."""

    setup: Setup
    metrics: dict
    log: Log
    status: str
    diverged_at: float | None
    seeds: list[int] = field(default_factory=list)
    runs: list[dict] = field(default_factory=list)  # metrics.json of every seed
    #: The path the (first) run took, as its ``run.json`` records it (docs/engine.md, "Which path a run took").
    engine: dict | None = None


def _run_one(text: str, path: str, seed: int | None, out_dir: str, video: bool):
    """One run, here or in a worker process: ship scenario text, paths and seeds, return plain data (never
    MuJoCo objects). The text, not the file, is run: a scenario changed in Python has no file of its own.

    Returns ``(metrics, log, status, no_renderer)``; status ``interrupted`` is a run that Ctrl-C
    stopped; ``no_renderer`` is why no OpenGL backend rendered its video, or ``None``. ``metrics``
    carries the path the run took (``engine``, as its ``run.json``: :func:`with_engine`).
    """
    # An earlier stamp must not vouch for outputs that this run, if stopped, leaves half rewritten.
    (Path(out_dir) / "run.json").unlink(missing_ok=True)
    outputs = runner.run(load_scenario_text(text, path, seed=seed), Path(out_dir), video=video)
    return (with_engine(outputs.metrics, outputs.result.engine), outputs.result.log, outputs.result.status,
            outputs.video_error if outputs.no_renderer else None)


def _run_adapted(loaded: LoadedScenario, seed: int | None, out_dir: str, video: bool, adapt: Callable,
                 setup: Setup | None = None):
    """:func:`_run_one` for a scenario whose built setup ``adapt`` changes (a controller made in Python, which
    cannot be shipped to a worker as text): always here, in this process. ``setup``: the adapted one, built
    already, for the run without a seed."""
    (Path(out_dir) / "run.json").unlink(missing_ok=True)
    if setup is None:
        setup = adapt(build(load_scenario_text(loaded.text, loaded.path, seed=seed)))
    outputs = runner.run(setup.scenario, Path(out_dir), video=video, setup=setup)
    return (with_engine(outputs.metrics, outputs.result.engine), outputs.result.log, outputs.result.status,
            outputs.video_error if outputs.no_renderer else None)


def with_engine(metrics: dict, engine: dict | None) -> dict:
    """The run's ``metrics.json`` document with the path its ``run.json`` records beside it (``engine``:
    ``{"path", "reason"}``, both ``None`` for a folder written before runs recorded it), for the table."""
    return {**metrics, "engine": engine or {"path": None, "reason": None}}


def engine_notes(names: Sequence[str], documents: Sequence[dict]) -> str:
    """One line per scenario that ran on the Python path, with the reason (the table shows only the path)."""
    lines = []
    for name, document in zip(names, documents, strict=True):
        engine = document.get("engine") if isinstance(document.get("engine"), dict) else {}
        if engine.get("reason"):
            lines.append(f"- {name}: {engine['path']}: {engine['reason']}")
    return ("\nEngine: the scenarios not on the compiled path, and why:\n\n" + "\n".join(lines) + "\n") if lines else ""


def _inside(folder: Path, root: Path) -> bool:
    """Whether ``folder`` resolves to a folder strictly inside ``root`` (``..`` and links followed)."""
    return Path(root).resolve() in Path(folder).resolve().parents


@dataclass
class Comparison:
    results: list[ScenarioResult]
    table: str
    files: dict[str, Path]
    #: Why no video was made when no OpenGL backend renders here (every other file is written), else ``None``.
    no_renderer: str | None = None


def compare(scenarios: Sequence[LoadedScenario], out_dir: Path, *, video: bool = False,
            seeds: int | Sequence[int] | None = None, jobs: int = 1, fresh: bool = False,
            on_run: Callable[[str, int | None, dict, bool], None] | None = None,
            adapt: Sequence[Callable[[Setup], Setup] | None] | None = None,
            on_stage: Callable[[str], None] | None = None) -> Comparison:
    """Run (or reuse) every scenario, then write the table, the overlay plot and, with ``video``, the tiled MP4.

    ``adapt``: per scenario, ``None`` or a function that changes its built setup before it runs (the Python
    API's controllers made in Python, :func:`fuzzy_sm.scenario.python_controller.with_controller`). Such a
    scenario's runs are made in this process, never in a worker, and never reused (its code is not in its text).

    ``seeds``: a count ``N`` runs every stochastic scenario on seeds ``0 .. N-1``; a list
    runs it on those seeds (the held-out seeds of an equal-budget comparison,
    :mod:`fuzzy_sm.fair`). A run folder that already holds a finished run of the same
    scenario text, seed, dependencies and code version is reused unless ``fresh``. ``on_run(name, seed,
    metrics, reused)`` is called as each run finishes, ``on_stage(label)`` as each output begins (progress).

    Raises :class:`~fuzzy_sm.errors.InputError` before anything runs if a run folder
    would fall outside ``out_dir``, :class:`~fuzzy_sm.errors.MachineError` if ``out_dir``
    cannot be written, and :class:`~fuzzy_sm.errors.Interrupted` on Ctrl-C (a run that
    returns status ``interrupted``, or a ``KeyboardInterrupt`` anywhere), keeping the
    finished runs.
    """
    from .sweep import ensure_writable_folder

    out_dir = Path(out_dir)
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ValueError("two scenarios share a name; their output folders would collide")
    adapt = list(adapt) if adapt is not None else [None] * len(scenarios)
    setups = [build(s) if a is None else a(build(s)) for s, a in zip(scenarios, adapt, strict=True)]
    seed_list = list(range(seeds)) if isinstance(seeds, int) else list(seeds or [])
    tasks = []  # (scenario index, seed, folder)
    for i, (loaded, setup) in enumerate(zip(scenarios, setups, strict=True)):
        if not _inside(out_dir / loaded.name, out_dir):
            raise InputError(f"{loaded.path}: name: {loaded.name!r} would put its runs in "
                             f"{(out_dir / loaded.name).resolve()}, outside the output folder {out_dir}")
        if seed_list and setup.stochastic:
            tasks += [(i, k, out_dir / loaded.name / f"seed_{k}") for k in seed_list]
        else:
            tasks.append((i, None, out_dir / loaded.name))
    ensure_writable_folder(out_dir)
    with folder_lock(out_dir, "fuzzy-sm compare"):  # one writer per folder (fuzzy_sm.locks)
        return _compare(scenarios, setups, tasks, out_dir, video, seed_list, jobs, fresh, on_run, adapt, on_stage)


def _compare(scenarios, setups, tasks, out_dir: Path, video: bool, seed_list: list[int], jobs: int, fresh: bool,
             on_run, adapt: list, on_stage=None) -> "Comparison":
    """:func:`compare` once its folder is checked and locked: run or reuse every task, then write the comparison."""
    from .sweep import worker_pool

    names = [s.name for s in scenarios]
    with_video = video and not seed_list  # one video per scenario, not one per seed
    arguments = [(scenarios[i].text, str(scenarios[i].path), seed, str(folder), with_video)
                 for i, seed, folder in tasks]
    outcomes: list = [None] * len(tasks)

    def interrupted() -> Interrupted:
        # Counted on disk once every worker has stopped: a worker may have finished a run
        # whose result never reached this process.
        kept = sum(runner.finished(setups[i], folder, with_video, seed) is not None for i, seed, folder in tasks)
        return Interrupted(f"{out_dir}: interrupted; {kept} of {len(tasks)} runs are finished and kept "
                           "there (the runs in progress are not); the same command resumes, reusing them")

    no_renderer: list[str] = []  # why the runs' videos were not made, if no OpenGL backend renders

    def keep(n: int, outcome, reused: bool) -> None:
        if outcome[2:3] == ("interrupted",):  # the runner caught Ctrl-C and kept the partial run
            raise KeyboardInterrupt
        outcomes[n] = outcome[:2]
        no_renderer.extend(outcome[3:4] if outcome[3:4] != (None,) else ())
        if on_run:
            on_run(names[tasks[n][0]], tasks[n][1], outcome[0], reused)

    try:
        pending = []
        for n, (i, seed, folder) in enumerate(tasks):
            reused = None if fresh or adapt[i] else runner.finished(setups[i], folder, with_video, seed)
            if reused is not None:
                keep(n, (with_engine(reused[0], recorded_engine(read_stamp(folder))), *reused[1:]), True)
            elif adapt[i]:
                keep(n, _run_adapted(scenarios[i], seed, str(folder), with_video, adapt[i],
                                     setups[i] if seed is None else None), False)
            else:
                pending.append(n)
        if jobs > 1 and len(pending) > 1:
            with worker_pool(jobs) as pool:  # Ctrl-C comes here; the workers' runs in progress are ended
                futures = {pool.submit(_run_one, *arguments[n]): n for n in pending}
                for future in as_completed(futures):
                    keep(futures[future], future.result(), False)
        else:
            for n in pending:
                keep(n, _run_one(*arguments[n]), False)
        return _write_comparison(scenarios, setups, tasks, outcomes, out_dir, video, seed_list, no_renderer[:1],
                                 on_stage or (lambda label: None))
    except KeyboardInterrupt:
        raise interrupted() from None


def _write_comparison(scenarios, setups, tasks, outcomes, out_dir: Path, video: bool,
                      seeds: list[int], no_renderer: list[str], say=lambda label: None) -> "Comparison":
    """The table, the overlay plot and, with ``video``, the tiled MP4, from every task's ``(metrics, log)``.

    ``no_renderer``: why the runs' videos could not be rendered, if they could not (then no tiled MP4 is tried).
    """
    from .plots import plot_comparison

    names = [s.name for s in scenarios]
    results = []
    for i, setup in enumerate(setups):
        mine = [(tasks[n][1], outcomes[n]) for n in range(len(tasks)) if tasks[n][0] == i]
        engine = mine[0][1][0].get("engine")  # the path beside the metrics (with_engine), not part of metrics.json
        documents = [{k: v for k, v in document.items() if k != "engine"} for _, (document, _) in mine]
        seed_list = [seed for seed, _ in mine if seed is not None]
        metrics = aggregate(documents) if seed_list else documents[0]
        if seed_list:
            (out_dir / names[i] / "metrics_over_seeds.json").write_text(json.dumps(metrics, indent=2) + "\n")
        first = documents[0]
        results.append(ScenarioResult(setup, metrics, mine[0][1][1], first["status"], first["diverged_at"],
                                      seed_list, documents, engine))

    say("writing the table")
    documents = [with_engine(r.metrics, r.engine) for r in results]
    table = markdown_table(names, documents)
    files = {"table": out_dir / "comparison.md", "csv": out_dir / "comparison.csv", "plot": out_dir / "comparison.png"}
    stochastic = seeds and any(r.seeds for r in results)
    note = f"\nStochastic scenarios: mean ± std over seeds {seeds_text(seeds)}.\n" if stochastic else ""
    files["table"].write_text(f"# {' vs '.join(names)}\n\n{table}{note}{engine_notes(names, documents)}")
    with files["csv"].open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["metric", *names])
        writer.writerows(table_cells(names, documents))
        if any(isinstance(d.get("engine"), dict) for d in documents):
            writer.writerow(["engine reason", *(format_value(lookup(d, ("engine", "reason"))) for d in documents)])
    runs = [(r.setup.scenario.name, _result_view(r), r.setup.plant, r.setup.controller) for r in results]
    options = scenarios[0].config.metrics
    title = " vs ".join(names) + (f" (seed {seeds[0]} of each stochastic scenario)" if seeds else "")
    say("writing the plot")
    plot_comparison(runs, files["plot"], title, late_window=options.late_window, bands=tuple(options.transition_bands))
    if video and not no_renderer:
        from .render import render_tiled_anywhere

        tiles = [{"label": r.setup.scenario.name + (" (seed 0)" if r.seeds else ""), "model": r.setup.model,
                  "t": r.log.t, "qpos": r.log.qpos, "camera": r.setup.camera,
                  "diverged_at": r.diverged_at if r.status == "diverged" else None} for r in results]
        fps = min(s.config.outputs.video.fps for s in scenarios)
        say("writing the video")
        # the finer picture if any scenario asks for it (docs/performance.md, "The default video")
        quality = "fine" if any(s.config.outputs.video.quality == "fine" for s in scenarios) else "fast"
        try:
            render_tiled_anywhere(tiles, out_dir / "comparison.mp4", fps=fps, quality=quality)
            files["video"] = out_dir / "comparison.mp4"
        except NoRendererError as err:
            no_renderer = [str(err)]
    return Comparison(results, table, files, no_renderer[0] if no_renderer else None)


@dataclass
class _ResultView:
    """What the comparison plot reads of a run."""

    log: Log
    status: str
    diverged_at: float | None

    @property
    def diverged(self) -> bool:
        return self.status == "diverged"


def _result_view(result: ScenarioResult) -> _ResultView:
    return _ResultView(result.log, result.status, result.diverged_at)


# Also callable: fuzzy_sm.compare(...) is fuzzy_sm.api.compare(...) (fuzzy_sm/_callable.py says why).
from ._callable import make_callable as _make_callable  # noqa: E402

_make_callable(__name__, "fuzzy_sm.api:compare")
