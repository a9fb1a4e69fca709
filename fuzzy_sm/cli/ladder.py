"""``fuzzy-sm ladder``: contenders up a robustness ladder, a table and a figure per paper (docs/ladder.md)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .. import bundled
from ..errors import EXIT_BAD_INPUT, EXIT_OK
from .common import _console
from .progress import BatchProgress


def command_ladder(args) -> int:
    from .. import ladder as ladders
    from ..scenario import ScenarioError, load_scenario
    from .batches import default_reproduction_folder

    console = _console()
    if bool(args.scenarios) == bool(args.paper):
        print("fuzzy-sm ladder: give scenarios or --paper ID|all (one of the two)", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.paper and args.ladder:
        print("fuzzy-sm ladder: --ladder: a paper climbs its systems' bundled ladders; give scenarios to choose one",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    try:  # every file is read and every level applied before any run (plan_rungs builds each rung)
        if args.paper:
            found = ladders.papers()
            chosen = list(found) if args.paper == "all" else [args.paper]
            total = sum(len(g[0].levels) * len(g[3]) for p in chosen if p in found for g in ladders.groups_of(found[p]))
        else:
            scenarios = [load_scenario(bundled.resolve(path)) for path in args.scenarios]
            names = [s.name for s in scenarios]
            if len(set(names)) != len(names):
                print("fuzzy-sm ladder: two scenarios share a name (their run folders would collide)", file=sys.stderr)
                return EXIT_BAD_INPUT
            groups = ladders.groups_of(scenarios, args.ladder)
            total = sum(len(g[0].levels) * len(g[3]) for g in groups)
    except ScenarioError as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT

    def finished(name, level, outcome):
        state = "ok" if not outcome.broken else f"breaks: {outcome.why}"
        bar.advance(reused=outcome.reused)
        bar.print(f"  {level}: {name}: {state}" + (" (reused)" if outcome.reused else ""))

    started = time.perf_counter()
    with BatchProgress(console, "ladder", total, quiet=args.quiet) as bar:
        if args.paper:
            docs = args.docs or default_reproduction_folder()
            written = ladders.run_papers(chosen, docs, args.out or Path("runs") / "ladder", jobs=args.jobs,
                                         fresh=args.fresh, on_run=finished)
        else:
            out = args.out or Path("runs") / ("ladder_" + "_".join(names))
            command = "fuzzy-sm ladder " + " ".join(args.scenarios) + (f" --ladder {args.ladder}" if args.ladder else "")
            _, files = ladders.run_scenarios(scenarios, out, ladder=args.ladder, jobs=args.jobs, fresh=args.fresh,
                                             command=command + f" --jobs {args.jobs}", on_run=finished)
            written = {None: files}
    for paper, files in written.items():
        table = Path(files["table"]).read_text().split("\n", 2)[2]  # without its title
        console.print(("" if paper is None else f"paper {paper}\n") + table, markup=False, highlight=False)
        for kind, path in files.items():
            console.print(f"  {kind:<6} {path}")
    console.print(f"ran the ladder in {time.perf_counter() - started:.0f} s (--jobs {args.jobs})")
    return EXIT_OK


def add_parser(with_progress) -> None:
    """The ``ladder`` subcommand, on the parser factory of :func:`fuzzy_sm.cli.make_parser`."""
    ladder = with_progress("ladder", help="run contenders up a robustness ladder of bench realism levels")
    ladder.add_argument("scenarios", nargs="*", help="scenario files or bundled names (or use --paper)")
    ladder.add_argument("--paper", default=None, metavar="ID", help="a paper's contenders (000 ... 004), or all")
    ladder.add_argument("--ladder", default=None, metavar="NAME|PATH",
                        help="the ladder (default: the bundled ladder of each scenario's model)")
    ladder.add_argument("--out", type=Path, default=None,
                        help="output folder (default: runs/ladder_<names>/; with --paper the runs' folder, "
                             "default runs/ladder/)")
    ladder.add_argument("--docs", type=Path, default=None,
                        help="with --paper: where <id>/ladder.* go (default: docs/reproduction/ of a source "
                             "checkout, else reproduction/)")
    ladder.add_argument("--jobs", type=int, default=1, metavar="J", help="run independent runs in J processes")
    ladder.add_argument("--fresh", action="store_true", help="rerun even runs whose folders are up to date")
    ladder.set_defaults(handler=command_ladder)
