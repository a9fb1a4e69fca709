"""``fuzzy-sm tune``: search a scenario's gains within a tuning space's bounds (docs/tuning.md).

Exit codes as every command's (:mod:`fuzzy_sm.cli`): 2 for a bad space, budget or
scenario, and when Optuna is not installed (one line saying how to install it: the
command cannot be used as asked, like a missing plugin); 1 for a fault of the disk;
130 for Ctrl-C, which keeps the finished batches in the folder's study (the same
command continues).
"""

from __future__ import annotations

import shlex
import sys

from .. import bundled
from ..errors import EXIT_OK
from .common import _console
from .progress import BatchProgress


def command_tune(args) -> int:
    from .. import tune as tuning
    from ..files import writable_folder
    from ..scenario import load_scenario

    console = _console()
    loaded = load_scenario(bundled.resolve(args.scenario))
    space = tuning.load_space(args.space)
    tuning.optuna_module()  # not installed: one line before anything runs
    folder = args.out or tuning.default_folder(loaded, space)
    writable_folder(folder)
    earlier = 0
    if (folder / tuning.STUDY_FILE).exists() and not args.force:  # another tune's study: refused here, exit 2
        study = tuning.open_study(folder, tuning.fingerprint(loaded, space, args.seed), force=False)
        earlier = min(len(tuning.stored_trials(study)), args.budget)
    words = ["fuzzy-sm", "tune", args.scenario, "--space", args.space, "--budget", str(args.budget),
             "--seed", str(args.seed)] + (["--out", str(args.out)] if args.out else [])
    with BatchProgress(console, f"tune {loaded.name} (trials)", args.budget, quiet=args.quiet,
                       done=earlier) as progress:
        outcome = tuning.tune_scenario(loaded, space, args.budget, out=folder, seed=args.seed, jobs=args.jobs,
                                       force=args.force, command=shlex.join(words),
                                       on_batch=lambda done, total, best: progress.advance(done=done))
    summary = outcome.summary
    console.print(f"{loaded.name} on space {space.name}: objective {summary['untuned']['objective']:.6g} untuned "
                  f"-> {outcome.best_objective:.6g} tuned (trial {summary['best']['trial']} of {outcome.evaluations}; "
                  f"{summary['budget']['runs']} runs, {outcome.simulated_seconds:.6g} s simulated, "
                  f"{summary['wall_seconds']:.1f} s wall)")
    for path, value in outcome.best.items():
        console.print(f"  {path} = {value:.6g} (was {summary['untuned']['values'].get(path)})")
    if earlier:
        console.print(f"reused {earlier} trials from an earlier invocation")
    for kind, path in outcome.files.items():
        console.print(f"  {kind:<12} {path}")
    sys.stdout.flush()
    return EXIT_OK
