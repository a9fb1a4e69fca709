"""``fuzzy-sm run`` and ``fuzzy-sm compare``."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..errors import EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK
from .common import _console, metrics_table
from .progress import BatchProgress
from .run_progress import RunProgress


def command_run(args) -> int:
    from .. import bundled, runner
    from ..scenario import load_scenario

    console = _console()
    started = getattr(args, "started", None) or time.perf_counter()  # the loading phase's start (docs/cli.md)
    loaded = load_scenario(bundled.resolve(args.scenario), seed=args.seed)
    progress = RunProgress(f"simulating {loaded.name}", loaded.config.simulation.duration, quiet=args.quiet,
                           name=loaded.name, started=started)
    try:
        outputs = runner.run(loaded, args.out, video=not args.no_video, progress=progress, on_stage=progress.stage,
                             force=args.force, on_frame=progress.frames)
        progress.finish()  # one line of the phases' durations, before the summary table
    finally:
        progress.close()
    result = outputs.result
    if result.status == "interrupted":
        print(f"{args.scenario}: {result.message}; partial outputs kept in {outputs.out_dir}", file=sys.stderr)
        return EXIT_INTERRUPTED
    console.print(metrics_table(outputs.metrics))
    note = runner.saturation_note(outputs.metrics, outputs.setup.plant.input_names)
    if note:
        console.print(note, soft_wrap=True)  # one line, however narrow the terminal
    steps_per_second = result.physics_steps / result.wall_time if result.wall_time > 0 else float("nan")
    console.print(f"simulated {outputs.metrics['simulated_time']:.3f} s in {result.wall_time:.2f} s "
                  f"({steps_per_second:,.0f} physics steps/s, {runner.engine_text(result.engine)})",
                  soft_wrap=True, markup=False)
    for kind, path in outputs.files.items():
        extra = f" ({outputs.video_frames} frames, MUJOCO_GL={outputs.video_backend})" if kind == "video" else ""
        console.print(f"  {kind:<10} {path}{extra}")
    code = EXIT_OK
    for text in [w for w in result.warnings if w not in (result.message or "")]:  # also in run.json
        print(f"{args.scenario}: MuJoCo warned: {text}", file=sys.stderr)
    for stage, why in outputs.failed_stages.items():  # the other outputs are written; run.json names the stage
        print(f"{args.scenario}: the {stage} stage failed ({why}); every other output is in {outputs.out_dir}",
              file=sys.stderr)
        code = EXIT_FAILURE
    if outputs.no_renderer:  # a machine without OpenGL: everything but the video, and said once
        print(no_video_note(outputs.video_error), file=sys.stderr)
    elif outputs.video_error:
        print(f"{args.scenario}: outputs.video: {outputs.video_error}", file=sys.stderr)
        code = EXIT_FAILURE
    if result.status in ("diverged", "invalid"):
        what = "diverged" if result.diverged else "left its model's domain"
        print(f"{args.scenario}: {what}: {result.message}; partial outputs kept in {outputs.out_dir}", file=sys.stderr)
        return EXIT_DIVERGED
    return code


def command_compare(args) -> int:
    from .. import bundled
    from ..compare import compare
    from ..scenario import ScenarioError, build, load_scenario

    console = _console()
    try:
        scenarios = [load_scenario(bundled.resolve(path), seed=args.seed) for path in args.scenarios]
        stochastic = [build(loaded).stochastic for loaded in scenarios]  # every file is checked before any run
    except ScenarioError as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        print("fuzzy-sm compare: two scenarios share a name (their output folders would collide)", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.out or Path("runs") / ("compare_" + "_vs_".join(names))
    if (args.tune is None) != (args.budget is None):
        print("fuzzy-sm compare: --tune and --budget go together (tuning spaces, and trials per contender)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.tune is not None and args.seeds is not None:
        print("fuzzy-sm compare: --seeds: with --tune the runs use the spaces' held-out seeds", file=sys.stderr)
        return EXIT_BAD_INPUT
    from ..sweep import ensure_writable_folder

    ensure_writable_folder(out)  # a read-only disk, a file in the way: one line before any run
    if args.tune is not None:
        return _compare_tuned(args, scenarios, out, console)

    def finished(name, seed, metrics, reused):
        state = f"diverged at {metrics['diverged_at']:.3f} s" if metrics["status"] == "diverged" else "ok"
        progress.advance(reused=reused)
        progress.print(f"  {name}{'' if seed is None else f' seed {seed}'}: {state}" + (" (reused)" if reused else ""))

    console.print(f"running {len(scenarios)} scenarios into {out}/" + (f" over seeds 0-{args.seeds - 1}" if args.seeds else ""))
    total = sum(args.seeds if args.seeds and drawn else 1 for drawn in stochastic)
    with BatchProgress(console, "compare", total, quiet=args.quiet) as progress:
        comparison = compare(scenarios, out, video=not args.no_video, seeds=args.seeds, jobs=args.jobs,
                             fresh=args.fresh, on_run=finished, on_stage=progress.phase)
    _print_comparison(console, names, comparison)
    for kind, path in comparison.files.items():
        console.print(f"  {kind:<10} {path}")
    if comparison.no_renderer:
        print(no_video_note(comparison.no_renderer), file=sys.stderr)
    return EXIT_OK


def _print_comparison(console, names, comparison) -> None:
    from rich.markup import escape
    from rich.table import Table

    from ..compare import engine_notes, table_cells

    table = Table(title=" vs ".join(names), title_justify="left")
    table.add_column("metric")
    for name in names:
        table.add_column(name, justify="right")
    documents = [r.metrics for r in comparison.results]
    for row in table_cells(names, documents):
        table.add_row(*(escape(c) for c in row))
    console.print(table)
    notes = engine_notes(names, documents).strip()
    if notes:  # the reasons the table's "engine path" row leaves out
        console.print(notes, soft_wrap=True, markup=False)


def _compare_tuned(args, scenarios, out: Path, console) -> int:
    """``compare --tune``: each scenario tuned on equal budget, then untuned and tuned on held-out seeds."""
    from ..fair import compare_tuned

    def finished(name, seed, metrics, reused):
        state = f"diverged at {metrics['diverged_at']:.3f} s" if metrics["status"] == "diverged" else "ok"
        console.print(f"  {name}{'' if seed is None else f' seed {seed}'}: {state}" + (" (reused)" if reused else ""))

    console.print(f"tuning {len(scenarios)} scenarios with {args.budget} trials each into {out}/tune/")
    def advanced(name, done, budget, best):
        if not args.quiet:
            console.print(f"  tune {name}: {done} of {budget} trials, best objective {best:.4g}")

    tuned = compare_tuned(scenarios, args.tune, args.budget, out, seed=args.tune_seed, jobs=args.jobs,
                          video=not args.no_video, fresh=args.fresh, on_run=finished, on_batch=advanced)
    console.print(tuned.table.split("\n\n| metric |")[0], markup=False)
    _print_comparison(console, [r.setup.scenario.name for r in tuned.comparison.results], tuned.comparison)
    for kind, path in tuned.files.items():
        console.print(f"  {kind:<10} {path}")
    if tuned.comparison.no_renderer:
        print(no_video_note(tuned.comparison.no_renderer), file=sys.stderr)
    return EXIT_OK


def no_video_note(reason: str) -> str:
    """The one line said when no OpenGL backend renders here (docs/quickstart.md, "System requirements")."""
    return (f"fuzzy-sm: no video: {reason.rstrip('.')}; every other output is written "
            "(`fuzzy-sm doctor` shows what to install, `--no-video` skips this)")

