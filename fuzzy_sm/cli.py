"""``fuzzy-sm``: run scenarios, validate models, check the installation.

Exit codes (:mod:`fuzzy_sm.errors`): 0 success, 1 a failure of the machine (no
renderer, a read-only or full disk: one line with the path and the OS's reason),
2 bad input (one line ``FILE: FIELD: what was expected``, no traceback), 3 the run
diverged or left its model's domain (a result, not an error: its partial outputs
are on disk), 130 interrupted (Ctrl-C; finished work is kept).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

# MuJoCo chooses its OpenGL backend when it is first imported: the package's
# __init__ has chosen it already (fuzzy_sm/_gl.py), before any module of ours imports mujoco.
from ._gl import chosen_by_user
from .errors import (
    EXIT_BAD_INPUT,
    EXIT_DIVERGED,
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    FuzzySmError,
    MachineError,
)


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors are bad input too
        self.print_usage(sys.stderr)
        print(f"fuzzy-sm: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _console():
    from rich.console import Console

    console = Console(highlight=False)
    if not console.is_terminal:  # piped or captured: rich would assume 80 columns and cut the tables
        console = Console(highlight=False, width=110)
    return console


def _format(value, digits=4) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def metrics_table(document: dict):
    """The run's metrics: a row per tracked output, a column per metric registered with a ``column``."""
    from rich.markup import escape
    from rich.table import Table

    from .metrics import metrics_of

    columns = [(name, m.column) for name, m in metrics_of("output") if m.column]
    table = Table(title=f"{document['scenario']}: {document['status']}", title_justify="left")
    table.add_column("output", justify="left")
    for _, heading in columns:
        table.add_column(escape(heading), justify="right")
    for name, m in document["outputs"].items():
        table.add_row(name, *(_format(m.get(key)) for key, _ in columns))
    control = document["control"]
    table.caption = "control: " + ", ".join(
        f"{m.label} = {_format(control.get(name))}" + (f" {m.unit}" if m.unit else "")
        for name, m in metrics_of("control"))
    table.caption_justify = "left"
    return table


class _LazyProgress:
    """A progress bar that appears only once a run has taken more than ``delay`` seconds."""

    def __init__(self, console, description: str, delay: float = 1.0):
        self.console, self.description, self.delay = console, description, delay
        self.started = time.perf_counter()
        self.progress = None
        self.task = None

    def __call__(self, fraction: float) -> None:
        if self.progress is None:
            if time.perf_counter() - self.started < self.delay or not self.console.is_terminal:
                return
            from rich.progress import (
                BarColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self.progress = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                                     TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                                     console=self.console, transient=True)
            self.progress.start()
            self.task = self.progress.add_task(self.description, total=1.0)
        self.progress.update(self.task, completed=fraction)

    def stage(self, name: str) -> None:
        if self.progress is not None:
            self.progress.update(self.task, description=f"{self.description}: {name}")

    def close(self) -> None:
        if self.progress is not None:
            self.progress.stop()


def command_run(args) -> int:
    from . import runner
    from .scenario import load_scenario

    console = _console()
    loaded = load_scenario(args.scenario, seed=args.seed)
    progress = _LazyProgress(console, f"simulating {loaded.name}")
    try:
        outputs = runner.run(loaded, args.out, video=not args.no_video, progress=progress, on_stage=progress.stage,
                             force=args.force)
    finally:
        progress.close()
    result = outputs.result
    if result.status == "interrupted":
        print(f"{args.scenario}: {result.message}; partial outputs kept in {outputs.out_dir}", file=sys.stderr)
        return EXIT_INTERRUPTED
    console.print(metrics_table(outputs.metrics))
    steps_per_second = result.physics_steps / result.wall_time if result.wall_time > 0 else float("nan")
    console.print(f"simulated {outputs.metrics['simulated_time']:.3f} s in {result.wall_time:.2f} s "
                  f"({steps_per_second:,.0f} physics steps/s)")
    for kind, path in outputs.files.items():
        extra = f" ({outputs.video_frames} frames, MUJOCO_GL={outputs.video_backend})" if kind == "video" else ""
        console.print(f"  {kind:<10} {path}{extra}")
    code = EXIT_OK
    if outputs.video_error:
        print(f"{args.scenario}: outputs.video: {outputs.video_error}", file=sys.stderr)
        code = EXIT_FAILURE
    if result.status in ("diverged", "invalid"):
        what = "diverged" if result.diverged else "left its model's domain"
        print(f"{args.scenario}: {what}: {result.message}; partial outputs kept in {outputs.out_dir}", file=sys.stderr)
        return EXIT_DIVERGED
    return code


def command_compare(args) -> int:
    from rich.markup import escape
    from rich.table import Table

    from .compare import compare, table_cells
    from .scenario import ScenarioError, build, load_scenario

    console = _console()
    try:
        scenarios = [load_scenario(path, seed=args.seed) for path in args.scenarios]
        for loaded in scenarios:
            build(loaded)  # every file is checked before the first run starts
    except ScenarioError as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        print("fuzzy-sm compare: two scenarios share a name (their output folders would collide)", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.out or Path("runs") / ("compare_" + "_vs_".join(names))
    from .sweep import ensure_writable_folder

    ensure_writable_folder(out)  # a read-only disk, a file in the way: one line before any run

    def finished(name, seed, metrics, reused):
        state = f"diverged at {metrics['diverged_at']:.3f} s" if metrics["status"] == "diverged" else "ok"
        console.print(f"  {name}{'' if seed is None else f' seed {seed}'}: {state}" + (" (reused)" if reused else ""))

    console.print(f"running {len(scenarios)} scenarios into {out}/" + (f" over seeds 0-{args.seeds - 1}" if args.seeds else ""))
    comparison = compare(scenarios, out, video=not args.no_video, seeds=args.seeds, jobs=args.jobs, fresh=args.fresh,
                         on_run=finished)
    table = Table(title=" vs ".join(names), title_justify="left")
    table.add_column("metric")
    for name in names:
        table.add_column(name, justify="right")
    for row in table_cells(names, [r.metrics for r in comparison.results]):
        table.add_row(*(escape(c) for c in row))
    console.print(table)
    for kind, path in comparison.files.items():
        console.print(f"  {kind:<10} {path}")
    return EXIT_OK


def command_reproduce(args) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from .reproduce import bundled_papers, run_paper, write_report, write_summary
    from .scenario import ScenarioError, build

    console = _console()
    root = Path(__file__).resolve().parents[1]
    scenarios_dir = args.scenarios or root / "scenarios"
    docs = args.docs or root / "docs" / "reproduction"
    try:
        papers = bundled_papers(scenarios_dir)
        chosen = sorted(papers) if args.paper == "all" else [args.paper]
        for paper_id in chosen:
            if paper_id not in papers:
                print(f"fuzzy-sm reproduce: --paper: no bundled scenario reproduces paper {paper_id!r}; "
                      f"expected one of: {', '.join(sorted(papers))}, all", file=sys.stderr)
                return EXIT_BAD_INPUT
        totals = {}
        for paper_id in chosen:
            runs = 0
            for loaded in papers[paper_id]:
                seeds = max((s.config.paper.seeds or 0 for s in papers[paper_id]), default=0)
                runs += seeds if seeds and build(loaded).stochastic else 1
            totals[paper_id] = runs
    except ScenarioError as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                        console=console, disable=not console.is_terminal)
    written = []
    with progress:
        for paper_id in chosen:
            task = progress.add_task(f"paper {paper_id}", total=totals[paper_id])

            def finished(name, seed, metrics, reused, task=task):
                progress.advance(task)
                if seed is None or seed == 0:
                    state = "diverged" if metrics["status"] == "diverged" else "ok"
                    progress.console.print(f"  {name}: {state}" + (" (reused)" if reused else ""))

            report = run_paper(paper_id, papers[paper_id], args.runs or Path("runs") / "reproduce", jobs=args.jobs,
                               fresh=args.fresh, on_run=finished)
            written.append(write_report(report, docs))
            progress.console.print(f"paper {paper_id}: [bold]{report.verdict}[/] ({report.detail})")
    written.append(write_summary(docs))
    for path in written:
        console.print(f"  wrote {path}")
    return EXIT_OK


def command_sweep(args) -> int:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from . import sweep as sweeps
    from .scenario import ScenarioError, load_scenario

    console = _console()
    try:
        files = list(args.files)
        if sweeps.is_sweep_file(files[0]):
            if len(files) > 1:
                raise sweeps.SweepError("give one sweep file, or scenario files")
            name, config, scenarios = sweeps.load_sweep_file(files[0])
        else:
            scenarios = [load_scenario(path) for path in files]
            name = "_".join(s.name for s in scenarios)
            config = scenarios[0].config.sweep
        if args.vary:
            vary = dict(sweeps.parse_vary(v) for v in args.vary)
            base = config.model_dump(exclude={"vary"}) if config else {}
            config = sweeps.SweepConfig(**base, vary={k: v.model_dump(exclude_none=True) for k, v in vary.items()})
        if config is None:
            raise sweeps.SweepError(f"{files[0]}: no `sweep:` block and no --vary: nothing to vary")
        updates = {k: v for k, v in (("runs", args.runs), ("method", args.method), ("chunk", args.chunk)) if v}
        if args.metric:
            updates["metrics"] = args.metric
        config = config.model_copy(update=updates)
        the_plan = sweeps.plan(scenarios, config, name)
    except (ScenarioError, sweeps.SweepError) as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    folder = args.out or Path("runs") / "sweeps" / name
    sweeps.ensure_writable_folder(folder)  # a read-only disk, a file in the way: one line before any run
    progress = Progress(TextColumn("sweep {task.description}"), BarColumn(), MofNCompleteColumn(),
                        TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                        console=console, disable=not console.is_terminal)
    with progress:
        task = progress.add_task(name, total=len(the_plan.rows), rate="")
        def chunk_done(done, total, elapsed):
            rate = (done - start_done[0]) / elapsed if elapsed > 0 else 0.0
            progress.update(task, completed=done, rate=f"{rate:.2f} runs/s")
            if not console.is_terminal:
                console.print(f"  {done} of {total} runs ({rate:.2f} runs/s)")

        from .sweep import ResultStore

        start_done = [len(ResultStore(folder).done) if (folder / "results.csv").exists() and not args.fresh else 0]
        progress.update(task, completed=start_done[0])
        try:
            store = sweeps.run_sweep(the_plan, folder, backend=args.backend, jobs=args.jobs, nthread=args.threads,
                                     address=args.address, fresh=args.fresh, on_chunk=chunk_done)
        except FuzzySmError:
            raise  # bad input, a fault of the disk, Ctrl-C: one line and its exit code, from main
        except Exception as err:  # a bug in a worker: what the others finished is already saved
            reason = " ".join(str(err).split())
            print(f"sweep stopped: {type(err).__name__}: {reason}; {len(ResultStore(folder).done)} finished runs "
                  f"are kept in {folder / 'results.csv'}, and the same command runs the rest", file=sys.stderr)
            return EXIT_FAILURE
    columns = store.columns or []
    metrics = config.metrics or sweeps.default_metrics(columns)
    text = sweeps.summary(store, the_plan, metrics)
    if metrics:
        text += "\n" + sweeps.ordering_text(store, the_plan, metrics[0])
    (folder / "summary.md").write_text(text)
    figure = sweeps.plot(store, the_plan, metrics, folder / "sweep.png")
    console.print(text)
    invalid = sum(r["status"] == "invalid" for r in store.rows)
    console.print(f"ran {len(the_plan.rows) - start_done[0]} runs, reused {start_done[0]} from an earlier invocation"
                  + (f"; {invalid} runs drew values that make an invalid scenario (see summary)" if invalid else ""))
    for kind, path in (("results", store.path), ("summary", folder / "summary.md"), ("plot", figure)):
        console.print(f"  {kind:<8} {path}")
    return EXIT_OK


def command_validate(args) -> int:
    import mujoco
    from rich.table import Table

    from .plants import ModelNotFoundError, ModelStructureError, load
    from .plants.validation import cross_check

    try:
        model, plant, path = load(args.model)
    except ModelNotFoundError as err:
        print(f"{args.model}: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as err:
        kind = "structure" if isinstance(err, ModelStructureError) else "MuJoCo"
        print(f"{args.model}: {kind}: {' '.join(str(err).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
    checks = cross_check(model, plant, samples=args.samples, seed=args.seed)
    table = Table(title=f"{path.name}: analytic {type(plant).__name__} vs MuJoCo {mujoco.__version__}, "
                        f"{args.samples} random states", title_justify="left")
    for column in ("check", "worst error", "tolerance", ""):
        table.add_column(column, justify="left" if column == "check" else "right")
    for c in checks:
        table.add_row(c.name, f"{c.worst:.2e}", f"{c.tolerance:.0e}", "[green]ok[/]" if c.passed else "[red]FAIL[/]")
    _console().print(table)
    return EXIT_OK if all(c.passed for c in checks) else EXIT_FAILURE


def _probe_backend(backend: str) -> tuple[bool, str]:
    import subprocess

    code = ("import mujoco\n"
            "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\".1\"/></worldbody></mujoco>')\n"
            "r = mujoco.Renderer(m, 32, 32); d = mujoco.MjData(m); mujoco.mj_forward(m, d)\n"
            "r.update_scene(d); img = r.render(); r.close(); print(img.shape)\n")
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    try:
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        return False, "timed out"
    if done.returncode == 0:
        return True, "renders"
    return False, (done.stderr.strip().splitlines() or ["failed"])[-1][:120]


def command_doctor(args) -> int:
    import mujoco
    import numpy

    from .render import ffmpeg_executable

    console = _console()
    console.print(f"fuzzy_sm     {__import__('fuzzy_sm').__version__}")
    console.print(f"python       {sys.version.split()[0]}")
    console.print(f"mujoco       {mujoco.__version__}")
    console.print(f"numpy        {numpy.__version__}")
    backend = os.environ.get("MUJOCO_GL", "(unset: mujoco was imported first)")
    console.print(f"MUJOCO_GL    {backend} ({'set by you' if chosen_by_user() else 'default; osmesa is the fallback'})")
    working = []
    for backend in ("egl", "osmesa"):
        ok, detail = _probe_backend(backend)
        working += [backend] if ok else []
        console.print(f"  {backend:<10} {'[green]ok[/]' if ok else '[red]no[/]'}: {detail}")
    ffmpeg = ffmpeg_executable()
    console.print(f"ffmpeg       {ffmpeg or '[red]not found[/]'}")
    if not working:
        console.print("[red]no OpenGL backend renders: videos are unavailable (try: apt-get install libosmesa6)[/]")
    return EXIT_OK if working and ffmpeg else EXIT_FAILURE


def make_parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(prog="fuzzy-sm", description=__doc__.split("\n\n")[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_ArgumentParser)
    # Every command takes plugins: files or modules that register controllers, metrics, ... (fuzzy_sm.plugins).
    with_plugins = _ArgumentParser(add_help=False)
    with_plugins.add_argument("--plugin", action="append", default=[], metavar="FILE_OR_MODULE",
                              help="load a plugin that registers controllers or metrics (repeatable)")
    original_add_parser = commands.add_parser
    commands.add_parser = lambda *a, **k: original_add_parser(*a, parents=[with_plugins], **k)

    run = commands.add_parser("run", help="run a scenario: metrics, trajectory, plot and video")
    run.add_argument("scenario", type=Path, help="scenario YAML file")
    run.add_argument("--out", type=Path, default=None, help="output folder (default: runs/<name>/)")
    run.add_argument("--no-video", action="store_true", help="skip the MP4")
    run.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    run.add_argument("--force", action="store_true",
                     help="replace another scenario's run in the output folder (only its run files are removed)")
    run.set_defaults(handler=command_run)

    compare = commands.add_parser("compare", help="run several scenarios and compare them side by side")
    compare.add_argument("scenarios", type=Path, nargs="+", help="scenario YAML files")
    compare.add_argument("--out", type=Path, default=None, help="output folder (default: runs/compare_<a>_vs_<b>/)")
    compare.add_argument("--no-video", action="store_true", help="skip the MP4 of each run")
    compare.add_argument("--seed", type=int, default=None, help="override every scenario's seed")
    compare.add_argument("--seeds", type=int, default=None, metavar="N",
                         help="run stochastic scenarios over seeds 0..N-1, report mean ± std")
    compare.add_argument("--jobs", type=int, default=1, metavar="J", help="run independent runs in J processes")
    compare.add_argument("--fresh", action="store_true", help="rerun even runs whose folders are up to date")
    compare.set_defaults(handler=command_compare)

    reproduce = commands.add_parser("reproduce", help="rerun every paper's scenarios and rewrite docs/reproduction/")
    reproduce.add_argument("--paper", default="all", help="000 ... 004, or all (default)")
    reproduce.add_argument("--jobs", type=int, default=1, metavar="J", help="run independent runs in J processes")
    reproduce.add_argument("--fresh", action="store_true", help="rerun even runs whose folders are up to date")
    reproduce.add_argument("--docs", type=Path, default=None, help="where to write (default: docs/reproduction/)")
    reproduce.add_argument("--runs", type=Path, default=None, help="run folders (default: runs/reproduce/)")
    reproduce.add_argument("--scenarios", type=Path, default=None, help=argparse.SUPPRESS)
    reproduce.set_defaults(handler=command_reproduce)

    sweep = commands.add_parser("sweep", help="a robustness sweep: many variants on mujoco.batch (or Ray)")
    sweep.add_argument("files", type=Path, nargs="+", help="scenario files (with --vary or a sweep: block), or a sweep file")
    sweep.add_argument("--vary", action="append", default=[], metavar="PATH=KIND(ARGS)",
                       help="e.g. plant.pole_mass=uniform(0.03,0.2); kinds: values linspace logspace uniform loguniform normal")
    sweep.add_argument("--runs", type=int, default=None, help="random draws (per grid point)")
    sweep.add_argument("--method", choices=["random", "lhs"], default=None, help="plain random draws or a Latin hypercube")
    sweep.add_argument("--metric", action="append", default=[], help="metric paths to plot (repeatable)")
    sweep.add_argument("--out", type=Path, default=None, help="sweep folder (default: runs/sweeps/<name>/)")
    sweep.add_argument("--chunk", type=int, default=None, help="runs per batch (default: by memory)")
    sweep.add_argument("--backend", choices=["local", "ray"], default="local")
    sweep.add_argument("--address", default=None, help="Ray cluster address (default: start a local Ray)")
    sweep.add_argument("--jobs", type=int, default=1, help="local: chunks in J processes")
    sweep.add_argument("--threads", type=int, default=0, help="mujoco.batch threads (0: all CPUs)")
    sweep.add_argument("--fresh", action="store_true", help="discard the folder's earlier results")
    sweep.set_defaults(handler=command_sweep)

    validate = commands.add_parser("validate", help="compare a model's analytic dynamics with MuJoCo")
    validate.add_argument("model", help="bundled model name (e.g. cartpole) or MJCF path")
    validate.add_argument("--samples", type=int, default=2000, help="random states (default 2000)")
    validate.add_argument("--seed", type=int, default=0)
    validate.set_defaults(handler=command_validate)

    doctor = commands.add_parser("doctor", help="MuJoCo version, working GL backends, ffmpeg")
    doctor.set_defaults(handler=command_doctor)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; every failure ends as one line on stderr and its exit code (module docstring)."""
    args = make_parser().parse_args(argv)
    try:
        from .plugins import load_all

        load_all(args.plugin)
        return args.handler(args)
    except FuzzySmError as err:
        print(err, file=sys.stderr)
        return err.exit_code
    except OSError as err:  # a machine fault no command caught nearer its cause: still one line
        print(MachineError.from_os_error(err), file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:  # commands that keep partial work handle it themselves, nearer the work
        print("fuzzy-sm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
