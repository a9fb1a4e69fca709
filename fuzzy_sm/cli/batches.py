"""``fuzzy-sm reproduce`` and ``fuzzy-sm sweep``: many runs, with progress and resumable results."""

from __future__ import annotations

import sys
from pathlib import Path

from .. import bundled
from ..errors import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK, FuzzySmError
from .common import _console
from .progress import BatchProgress


def default_reproduction_folder() -> Path:
    """``docs/reproduction/`` of a source checkout (its committed pages); else ``reproduction/`` here.

    An installed wheel has no repository to rewrite, and its own folder is no place
    for a user's results (docs/quickstart.md, "Installing").
    """
    root = bundled.source_checkout()
    return root / "docs" / "reproduction" if root is not None else Path("reproduction")


def command_reproduce(args) -> int:
    from ..reproduce import bundled_papers, run_paper, write_report, write_summary
    from ..scenario import ScenarioError, build

    console = _console()
    scenarios_dir = args.scenarios or bundled.folder("scenarios")
    docs = args.docs or default_reproduction_folder()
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
    if args.docs is None:
        console.print(f"writing the reproduction pages into {docs}/ (--docs chooses)")
    written = []
    for paper_id in chosen:
        with BatchProgress(console, f"paper {paper_id}", totals[paper_id], quiet=args.quiet) as progress:
            def finished(name, seed, metrics, reused, progress=progress):
                progress.advance(reused=reused)
                if seed is None or seed == 0:
                    state = "diverged" if metrics["status"] == "diverged" else "ok"
                    progress.print(f"  {name}: {state}" + (" (reused)" if reused else ""))

            report = run_paper(paper_id, papers[paper_id], args.runs or Path("runs") / "reproduce", jobs=args.jobs,
                               fresh=args.fresh, on_run=finished)
        if args.ladder:  # the page's "Survives a bench" section: the ladder rerun where it is stale, else reused
            from ..ladder import run_papers

            run_papers([paper_id], docs, (args.runs or Path("runs")) / "ladder", jobs=args.jobs, fresh=args.fresh)
        if args.tuned:
            report.tuned = _tuned(args, paper_id, papers[paper_id], console)
        written.append(write_report(report, docs))
        console.print(f"paper {paper_id}: [bold]{report.verdict}[/] ({report.detail})")
    # The summary page says what wrote it: the papers chosen. --tuned and --ladder are left out, since they only
    # recompute the sections stored beside each page, which a plain reproduce shows the same when they are current.
    command = f"fuzzy-sm reproduce --paper {args.paper}"
    written.append(write_summary(docs, command))
    for path in written:
        console.print(f"  wrote {path}")
    return EXIT_OK


def _tuned(args, paper_id: str, scenarios, console):
    """``reproduce --tuned``: the paper's contenders tuned on equal budget (fuzzy_sm/reproduce_tuned.py)."""
    from ..reproduce_tuned import DEFAULT_BUDGET, tune_paper

    budget = args.budget or DEFAULT_BUDGET
    console.print(f"paper {paper_id}: tuning its contenders with {budget} trials each")
    def advanced(name, done, total, best):
        if not args.quiet:
            console.print(f"  tune {name}: {done} of {total} trials, best objective {best:.4g}")

    tuned = tune_paper(paper_id, scenarios, args.runs or Path("runs") / "reproduce", budget=budget, jobs=args.jobs,
                       fresh=args.fresh, on_batch=advanced,
                       spaces_dir=args.scenarios / "tuning" if args.scenarios else None)
    for system in tuned.systems:
        where = f" on the {system.system}" if system.system else ""
        console.print(f"paper {paper_id}, tuned on equal budget{where}: [bold]{system.verdict}[/] ({system.detail})")
    return tuned


def command_sweep(args) -> int:
    from .. import sweep as sweeps
    from ..scenario import ScenarioError, load_scenario

    console = _console()
    try:
        files = [bundled.resolve(f, ("scenarios", "sweeps")) for f in args.files]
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
    from ..sweep import ResultStore

    earlier = len(ResultStore(folder).done) if (folder / "results.csv").exists() and not args.fresh else 0
    with BatchProgress(console, f"sweep {name}", len(the_plan.rows), quiet=args.quiet, done=earlier) as progress:
        def chunk_done(done, total, elapsed):
            progress.advance(done=done)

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
    console.print(f"ran {len(the_plan.rows) - earlier} runs, reused {earlier} from an earlier invocation"
                  + (f"; {invalid} runs drew values that make an invalid scenario (see summary)" if invalid else ""))
    for kind, path in (("results", store.path), ("summary", folder / "summary.md"), ("plot", figure)):
        console.print(f"  {kind:<8} {path}")
    return EXIT_OK

