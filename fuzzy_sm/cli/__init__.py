"""``fuzzy-sm``: run scenarios, validate models, check the installation.

Exit codes (:mod:`fuzzy_sm.errors`): 0 success (also where no OpenGL backend renders:
every output but the video, and one line saying so), 1 a failure of the machine (a
video that fails otherwise, a read-only or full disk: one line with the path and the OS's reason),
2 bad input (one line ``FILE: FIELD: what was expected``, no traceback), 3 the run
diverged or left its model's domain (a result, not an error: its partial outputs
are on disk), 130 interrupted (Ctrl-C; finished work is kept), 143 and 129 the same for SIGTERM and SIGHUP
(128 + the signal's number: :mod:`fuzzy_sm.stops`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

#: When this process began a command (the ``loading`` phase of a run's progress counts from here: docs/cli.md).
STARTED = time.perf_counter()

# MuJoCo chooses its OpenGL backend when it is first imported: the package's
# __init__ has chosen it already (fuzzy_sm/_gl.py), before any module of ours imports mujoco.
from importlib import import_module

from .. import stops
from ..errors import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_INTERRUPTED, FuzzySmError, MachineError
from .ladder import add_parser as _add_ladder_parser
from .listing import KINDS, version_text

# Each command's module is imported when that command runs (its handler is named, not imported), so that
# --help and --version import nothing heavy; the modules below import their engine inside their functions.
_HANDLERS = {"command_run": "runs", "command_compare": "runs", "command_reproduce": "batches",
             "command_sweep": "batches", "command_tune": "tuning", "command_ladder": "ladder",
             "command_validate": "checks", "command_doctor": "checks", "command_list": "listing",
             "_probe_backend": "checks", "metrics_table": "common"}


def __getattr__(name: str):
    if name not in _HANDLERS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{_HANDLERS[name]}"), name)


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors are bad input too
        self.print_usage(sys.stderr)
        print(f"fuzzy-sm: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def make_parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(prog="fuzzy-sm", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=argparse.SUPPRESS)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_ArgumentParser)
    # Every command takes plugins: files or modules that register controllers, metrics, ... (fuzzy_sm.plugins).
    with_plugins = _ArgumentParser(add_help=False)
    with_plugins.add_argument("--plugin", action="append", default=[], metavar="FILE_OR_MODULE",
                              help="load a plugin that registers controllers, metrics, disturbances, ... (repeatable)")
    original_add_parser = commands.add_parser
    commands.add_parser = lambda *a, **k: original_add_parser(*a, parents=[with_plugins], **k)
    # Long commands show progress: a bar on a terminal, a line every few seconds on stderr elsewhere (cli/progress.py).
    quietly = _ArgumentParser(add_help=False)
    quietly.add_argument("--quiet", action="store_true",
                         help="show no progress (no bar on a terminal, no progress lines on stderr when piped)")
    with_progress = lambda *a, **k: original_add_parser(*a, parents=[with_plugins, quietly], **k)  # noqa: E731

    run = with_progress("run", help="run a scenario: metrics, trajectory, plot and video")
    run.add_argument("scenario", help="scenario YAML file, or a bundled scenario's name (fuzzy-sm list scenarios)")
    run.add_argument("--out", type=Path, default=None, help="output folder (default: runs/<name>/)")
    run.add_argument("--no-video", action="store_true", help="skip the MP4")
    run.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    run.add_argument("--force", action="store_true",
                     help="replace another scenario's run in the output folder (only its run files are removed)")
    run.set_defaults(handler="command_run")

    compare = with_progress("compare", help="run several scenarios and compare them side by side")
    compare.add_argument("scenarios", nargs="+", help="scenario YAML files or bundled scenarios' names")
    compare.add_argument("--out", type=Path, default=None, help="output folder (default: runs/compare_<a>_vs_<b>/)")
    compare.add_argument("--no-video", action="store_true", help="skip the MP4 of each run")
    compare.add_argument("--seed", type=int, default=None, help="override every scenario's seed")
    compare.add_argument("--seeds", type=int, default=None, metavar="N",
                         help="run stochastic scenarios over seeds 0..N-1, report mean ± std")
    compare.add_argument("--jobs", type=int, default=1, metavar="J", help="run independent runs in J processes")
    compare.add_argument("--fresh", action="store_true", help="rerun even runs whose folders are up to date")
    compare.add_argument("--tune", nargs="+", default=None, metavar="SPACE",
                         help="tune each scenario with its space (bundled name or file, one per scenario) on equal "
                              "budget first, then compare untuned and tuned on the spaces' held-out seeds")
    compare.add_argument("--budget", type=int, default=None, metavar="N", help="with --tune: trials per contender")
    compare.add_argument("--tune-seed", type=int, default=0, metavar="S",
                         help="with --tune: the sampler's seed, the same for every contender (default 0)")
    compare.set_defaults(handler="command_compare")

    reproduce = with_progress("reproduce", help="rerun every paper's scenarios, rewrite its reproduction page")
    reproduce.add_argument("--paper", default="all", help="000 ... 004, or all (default)")
    reproduce.add_argument("--jobs", type=int, default=1, metavar="J", help="run independent runs in J processes")
    reproduce.add_argument("--fresh", action="store_true", help="rerun even runs whose folders are up to date")
    reproduce.add_argument("--docs", type=Path, default=None,
                           help="where to write (default: docs/reproduction/ of a source checkout, else reproduction/)")
    reproduce.add_argument("--runs", type=Path, default=None, help="run folders (default: runs/reproduce/)")
    reproduce.add_argument("--ladder", action="store_true",
                           help="also run each paper's robustness ladder (reusing its runs) for the page's bench section")
    reproduce.add_argument("--scenarios", type=Path, default=None, help=argparse.SUPPRESS)
    reproduce.add_argument("--tuned", action="store_true",
                           help="also tune every paper's contenders on equal budget: the pages' tuned column")
    reproduce.add_argument("--budget", type=int, default=None, metavar="N",
                           help="with --tuned: trials per contender (default: fuzzy_sm.reproduce_tuned.DEFAULT_BUDGET)")
    reproduce.set_defaults(handler="command_reproduce")

    sweep = with_progress("sweep", help="a robustness sweep: many variants on mujoco.batch (or Ray)")
    sweep.add_argument("files", nargs="+",
                       help="scenario files (with --vary or a sweep: block) or a sweep file, or bundled names of them")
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
    sweep.set_defaults(handler="command_sweep")

    tune = with_progress("tune", help="search a scenario's gains within a tuning space's bounds (Optuna)")
    tune.add_argument("scenario", help="scenario YAML file, or a bundled scenario's name")
    tune.add_argument("--space", required=True, metavar="NAME|PATH",
                      help="tuning space: a bundled space's name (scenarios/tuning/) or a YAML file")
    tune.add_argument("--budget", type=int, required=True, metavar="N",
                      help="trials to evaluate (each: one run per tuning seed)")
    tune.add_argument("--seed", type=int, default=0, help="the sampler's seed (default 0): same seed, same gains")
    tune.add_argument("--out", type=Path, default=None, help="tune folder (default: runs/<scenario>_tune_<space>/)")
    tune.add_argument("--jobs", type=int, default=1, metavar="J", help="each batch's runs in J processes")
    tune.add_argument("--force", action="store_true", help="discard the folder's study and start again")
    tune.set_defaults(handler="command_tune")
    _add_ladder_parser(with_progress)

    validate = commands.add_parser("validate", help="compare a model's analytic dynamics with MuJoCo")
    validate.add_argument("model", help="bundled model name (e.g. cartpole), MJCF path, or a package's model "
                          "as PACKAGE:NAME (dm_control:cartpole, gymnasium:reacher)")
    validate.add_argument("--samples", type=int, default=2000, help="random states (default 2000)")
    validate.add_argument("--seed", type=int, default=0)
    validate.set_defaults(handler="command_validate")

    listing = commands.add_parser("list", help="the bundled scenarios, models, papers and the registered types")
    listing.add_argument("kind", nargs="?", choices=KINDS, help="what to list (default: everything)")
    listing.set_defaults(handler="command_list")

    doctor = commands.add_parser("doctor", help="MuJoCo version, working GL backends, ffmpeg")
    doctor.set_defaults(handler="command_doctor")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; every failure ends as one line on stderr and its exit code (module docstring)."""
    own_process = argv is None  # the console script or python -m fuzzy_sm, not a caller in Python
    if argv is None:
        argv = sys.argv[1:]
    if list(argv)[:1] == ["--version"]:  # said before anything heavy is imported or any plugin loaded
        print(version_text())
        return 0
    args = make_parser().parse_args(argv)
    args.started = STARTED if own_process else time.perf_counter()  # a caller in Python: from this call
    try:
        with stops.stop_on_signals(finally_ignore=own_process):  # SIGTERM, SIGHUP as Ctrl-C (fuzzy_sm.stops)
            code = _handle(args)
    except KeyboardInterrupt:  # a second signal while the first one's message was being written
        code = EXIT_INTERRUPTED
    # An interrupted command exits 128 + the signal's number, as a shell reports a process a signal ended.
    return stops.exit_code() if code == EXIT_INTERRUPTED else code


def _handle(args) -> int:
    try:
        from ..plugins import load_all
        from ..scenario.builtins import load_builtins

        load_builtins()  # before any plugin, which may extend them or clash with them (fuzzy_sm/scenario/builtins.py)
        load_all(args.plugin)
        handler = args.handler if callable(args.handler) else __getattr__(args.handler)
        return handler(args)
    except FuzzySmError as err:
        print(err, file=sys.stderr)
        return err.exit_code
    except OSError as err:  # a machine fault no command caught nearer its cause: still one line
        print(MachineError.from_os_error(err), file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:  # commands that keep partial work handle it themselves, nearer the work
        print(f"fuzzy-sm: interrupted{stops.described()}", file=sys.stderr)
        return EXIT_INTERRUPTED


__all__ = ["_probe_backend", "command_compare", "command_ladder", "command_list", "command_doctor", "command_reproduce",
           "command_run", "command_sweep", "command_tune", "command_validate", "main", "make_parser", "metrics_table"]


if __name__ == "__main__":
    sys.exit(main())
