"""The Python API: load a scenario, change it, simulate it in memory, look at the run.

>>> import fuzzy_sm
>>> scenario = fuzzy_sm.load("cartpole_hfsmc")                          # a bundled scenario, or a path
>>> lighter = scenario.replace({"plant.pole_mass": 0.03, "simulation.duration": 5})
>>> run = fuzzy_sm.simulate(lighter)                                     # nothing is written
>>> run.metrics["outputs"]["x1"]["settling_time"], run.x.shape           # doctest: +SKIP

:func:`simulate` gives exactly the numbers of ``fuzzy-sm run`` (bit for bit: the
same code runs, only the log stays in memory), and :meth:`Run.save` writes the
same folder. :func:`compare` and :func:`sweep` run what ``fuzzy-sm compare`` and
``fuzzy-sm sweep`` run. Errors are the project's own
(:mod:`fuzzy_sm.errors`): a bad scenario or value raises
:class:`~fuzzy_sm.scenario.ScenarioError` with the one line the command line
prints, a fault of the machine :class:`~fuzzy_sm.errors.MachineError`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from . import bundled
from . import compare as _comparing
from . import ladder as _laddering
from . import sweep as _sweeping
from . import tune as _tuning
from .api_compare import compare_controllers, single
from .api_run import Run
from .api_scenario import Scenario, ScenarioLike, in_python, load
from .scenario import ScenarioError, build, load_scenario_text
from .scenario.python_controller import with_controller

__all__ = ["Run", "Scenario", "SweepResult", "TuneResult", "bundled_scenarios", "compare", "ladder", "load",
           "scenarios_folder", "simulate", "sweep", "tune"]


def scenarios_folder() -> Path:
    """The folder of the bundled scenarios: the repository's ``scenarios/`` or a wheel's (:mod:`fuzzy_sm.bundled`)."""
    return bundled.folder("scenarios")


def bundled_scenarios() -> list[str]:
    """Names of the bundled scenarios, for :func:`load` (sorted)."""
    return bundled.names("scenarios")


@in_python
def simulate(scenario: ScenarioLike, seed: int | None = None, *, controller=None, name: str | None = None) -> Run:
    """Build and run a scenario in memory; nothing is written.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or mapping
        A scenario, or what :func:`load` takes.
    seed : int, optional
        Overrides the scenario's ``seed`` as ``fuzzy-sm run --seed`` does: the text
        is kept, and ``metrics["seed"]`` and a saved ``run.json`` record the seed.
    controller : fuzzy_sm.control.Controller or callable, optional
        Replaces the scenario's ``controller:`` block (the block must still be valid; its
        ``nominal`` parameters make :meth:`Scenario.plant`). Either

        * a function ``u = f(t, x)``: ``t`` float [s], ``x`` float64 ``(n_states,)`` in
          ``plant.state_names`` order, ``u`` anything that makes a float array ``(n_inputs,)``
          (a list will do; a scalar is refused, even for one input). A function taking a third
          positional argument without a default, ``f(t, x, reference)``, also gets the reference
          sample (``reference.value``, ``.rate``, ``.acceleration``, each ``(n_outputs,)``).
          It runs on the Python path and ``run.engine`` says so, with the reason
          (:mod:`fuzzy_sm.control.function`);
        * a :class:`~fuzzy_sm.control.Controller` instance made for this scenario's plant and
          control period (``MySMC(scenario.plant(), scenario.control_period)``); it is reset
          before the run, and keeps its final state after it. A ``compiled_step`` runs compiled.

        ``run.setup.scenario.text`` (what a saved ``scenario.yaml`` holds, and its fingerprint) then
        starts with a comment line naming it; ``run.scenario`` is the scenario as given. The first period's ``u`` is checked: another shape raises
        :class:`~fuzzy_sm.errors.ControllerOutputError`.
    name : str, optional
        What messages and plots call a function ``controller`` (default its ``__qualname__``).

    Returns
    -------
    Run
        The run, whatever its ``status`` (``ok``, ``diverged``, ``invalid``,
        ``interrupted`` by Ctrl-C): a diverged run is a result, not an error.

    Raises
    ------
    fuzzy_sm.scenario.ScenarioError
        A scenario that cannot be built, or a controller instance made for another plant or period.
    fuzzy_sm.errors.ControllerOutputError
        The controller's first ``u`` is not an array of shape ``(n_inputs,)``.

    Examples
    --------
    >>> def bang(t, x):                                     # doctest: +SKIP
    ...     return [-10.0 * np.sign(x[1] + 2.0 * x[0])]
    >>> run = fuzzy_sm.simulate("cartpole_hfsmc", controller=bang)  # doctest: +SKIP
    >>> run.engine                                          # doctest: +SKIP
    {'path': 'interpreted', 'reason': "the controller is the Python function 'bang', ..."}
    """
    loaded = load(scenario).loaded
    if seed is not None:
        loaded = load_scenario_text(loaded.text, loaded.path, seed=seed)
    setup = build(loaded)
    if controller is not None:
        setup = with_controller(setup, controller, name)
    return Run(setup, setup.loop.run(), Scenario(loaded))  # the scenario as given; setup.scenario names the controller


@in_python
def compare(scenarios: Sequence[ScenarioLike] | ScenarioLike, out: str | Path | None = None, *,
            controllers: Mapping[str, object] | None = None, video: bool = False,
            seeds: int | None = None, jobs: int = 1, fresh: bool = False,
            on_run: Callable[[str, int | None, dict, bool], None] | None = None,
            tune: Sequence | None = None, budget: int | None = None, tune_seed: int = 0):
    """Run several scenarios, or one scenario under several controllers, and write their comparison,
    as ``fuzzy-sm compare`` does.

    Parameters
    ----------
    scenarios : sequence of Scenario, str, pathlib.Path or mapping; or one of them with ``controllers``
        Two or more scenarios (what :func:`load` takes), with different names. With
        ``controllers``: the one scenario they all run on.
    out : str or pathlib.Path, optional
        The folder (default ``runs/compare_<a>_vs_<b>/``): each run in ``out/<name>/``,
        and ``comparison.md``, ``comparison.csv``, ``comparison.png`` (and
        ``comparison.mp4`` with ``video``).
    controllers : mapping of str to controller, optional
        Two or more named contenders on the one scenario, in the table's order: each name is
        its column and run folder (a scenario name: letters, digits, ``_ - .``). A value is

        * ``None``: the scenario's own ``controller:`` block;
        * a mapping: a ``controller:`` block of its own (``{"type": "lqr", "Q": [...], "R": 0.01}``),
          validated as in a file;
        * a function ``u = f(t, x[, reference])`` or a :class:`~fuzzy_sm.control.Controller`
          instance, as :func:`simulate`'s ``controller``. These run in this process (never in
          the ``jobs`` workers: Python code is not in a scenario's text) and are always rerun
          (never reused from ``out``); ``engine path`` in the table says ``interpreted`` for a
          function, with the reason below the table.

        ``fuzzy_sm.compare("cartpole_hfsmc", controllers={"mine": my_smc, "hfsmc": None})``.
        Not with ``tune``.
    video : bool
        Render each run's video and the tiled comparison video. Where no OpenGL
        backend renders, nothing is rendered, every other file is written and the
        result's ``no_renderer`` says why.
    seeds : int, optional
        Run stochastic scenarios over seeds ``0 .. seeds-1`` and report mean ± std.
    jobs : int
        Independent runs in this many processes.
    fresh : bool
        Rerun runs whose folders are already up to date (they are reused otherwise).
    on_run : callable, optional
        ``on_run(name, seed, metrics, reused)`` as each run finishes.
    tune : sequence of str, pathlib.Path or TuningSpace, optional
        One tuning space per scenario: tune each with ``budget`` trials first (into
        ``out/tune/<name>/``), then compare untuned and tuned (``<name>_tuned``) on the
        spaces' held-out seeds (docs/tuning.md, "Equal budgets"; ``seeds`` must be unset).
    budget : int, optional
        With ``tune``: trials per contender, the same for all.
    tune_seed : int
        With ``tune``: the sampler's seed, the same for all.

    Returns
    -------
    fuzzy_sm.compare.Comparison or fuzzy_sm.fair.TunedComparison
        ``results`` (per scenario: ``metrics`` as in its metrics.json, ``log``, ``status``, ``engine``
        the path its run took), ``table`` (the markdown table), ``files`` (kind -> path) and ``no_renderer`` (why no
        video was made, or ``None``). With ``tune``: a ``TunedComparison``, whose
        ``comparison`` is that, beside ``contenders`` (each one's tune result and
        held-out objectives), ``budget`` and the seeds.

    Raises
    ------
    fuzzy_sm.scenario.ScenarioError
        A scenario that cannot be built, or two with the same name.
    fuzzy_sm.errors.MachineError
        ``out`` cannot be written.
    fuzzy_sm.errors.Interrupted
        Ctrl-C; the finished runs are kept and reused by the same call.
    """
    if controllers is not None:
        return compare_controllers(scenarios, controllers, out, tuned=tune is not None or budget is not None,
                                   video=video, seeds=seeds, jobs=jobs, fresh=fresh, on_run=on_run)
    if single(scenarios):
        raise ScenarioError(load(scenarios).path, "", "compare takes two or more scenarios, or one scenario "
                            "with controllers={name: controller, ...}")
    loaded = [load(s).loaded for s in scenarios]
    names = [s.name for s in loaded]
    if len(set(names)) != len(names):
        raise ScenarioError(loaded[0].path, "name", "two scenarios share a name (their output folders would collide)")
    folder = Path(out) if out is not None else Path("runs") / ("compare_" + "_vs_".join(names))
    if tune is not None or budget is not None:
        from . import fair

        if tune is None or budget is None or seeds is not None:
            raise ScenarioError(loaded[0].path, "tune", "tune and budget go together, and the held-out seeds "
                                "of the spaces replace seeds")
        return fair.compare_tuned(loaded, list(tune), budget, folder, seed=tune_seed, jobs=jobs, video=video,
                                  fresh=fresh, on_run=on_run)
    return _comparing.compare(loaded, folder, video=video, seeds=seeds, jobs=jobs, fresh=fresh, on_run=on_run)


@in_python
def ladder(scenarios: Sequence[ScenarioLike], ladder: str | Path | None = None, *, out: str | Path | None = None,
           jobs: int = 1, fresh: bool = False) -> list[_laddering.LadderResult]:
    """Run scenarios up a robustness ladder, as ``fuzzy-sm ladder SCENARIO...`` does (docs/ladder.md).

    Parameters
    ----------
    scenarios : sequence of Scenario, str or pathlib.Path
        The contenders (what :func:`load` takes), with different names.
    ladder : str or pathlib.Path, optional
        A bundled ladder's name (``cartpole``) or a ladder file; default: each scenario's
        model's bundled ladder.
    out : str or pathlib.Path, optional
        The folder (default ``runs/ladder_<names>/``): ``ladder.json``, ``ladder.md``,
        ``ladder.png``, and the runs in ``runs/``.
    jobs : int
        Independent runs in this many processes.
    fresh : bool
        Rerun runs whose folders are already up to date (they are reused otherwise).

    Returns
    -------
    list of fuzzy_sm.ladder.LadderResult
        One per ladder: ``outcomes[c][l]`` (status, metric of interest, broken, why)
        and ``breaks_at(c)``, the first level where contender ``c`` breaks.

    Raises
    ------
    fuzzy_sm.errors.InputError
        A bad ladder, a level that makes a contender invalid, two scenarios with one name.
    fuzzy_sm.errors.Interrupted
        Ctrl-C; the finished runs are kept and reused by the same call.
    """
    loaded = [load(s).loaded for s in scenarios]
    names = [s.name for s in loaded]
    if len(set(names)) != len(names):
        raise ScenarioError(loaded[0].path, "name", "two scenarios share a name (their run folders would collide)")
    folder = Path(out) if out is not None else Path("runs") / ("ladder_" + "_".join(names))
    return _laddering.run_scenarios(loaded, folder, ladder=ladder, jobs=jobs, fresh=fresh)[0]


@dataclass
class SweepResult:
    """What :func:`sweep` ran: ``rows`` (one dict per run: the swept values, ``status``
    and every metric, as in ``results.csv``), the ``summary`` text and the files written."""

    rows: list[dict]
    summary: str
    files: dict[str, Path]


@in_python
def sweep(scenarios: ScenarioLike | Sequence[ScenarioLike], vary: Mapping[str, str] | None = None, *,
          out: str | Path | None = None, runs: int | None = None, method: str | None = None,
          metrics: Sequence[str] | None = None, jobs: int = 1, fresh: bool = False,
          on_chunk: Callable[[int, int, float], None] | None = None) -> SweepResult:
    """A robustness sweep, as ``fuzzy-sm sweep``: many variants of one or more scenarios.

    Parameters
    ----------
    scenarios : Scenario, str, pathlib.Path, or a sequence of them
        What :func:`load` takes; several scenarios are swept over the same design.
    vary : mapping of str to str, optional
        Dotted path -> ``KIND(ARGS)``, as ``--vary``: ``{"plant.pole_mass":
        "uniform(0.03,0.2)", "controller.bounds.d_min": "values(0.1,0.3)"}``.
        Default: the first scenario's ``sweep:`` block.
    out : str or pathlib.Path, optional
        The sweep folder (default ``runs/sweeps/<name>/``): ``results.csv``,
        ``sweep.json``, ``summary.md``, ``sweep.png``.
    runs : int, optional
        Random draws (per grid point).
    method : {"random", "lhs"}, optional
        Plain random draws or a Latin hypercube.
    metrics : sequence of str, optional
        Paths into ``metrics.json`` to summarise and plot (``outputs.x1.iae``).
    jobs : int
        Chunks in this many processes.
    fresh : bool
        Discard the folder's earlier results (they are resumed otherwise).
    on_chunk : callable, optional
        ``on_chunk(done, total, elapsed_seconds)`` after each chunk.

    Returns
    -------
    SweepResult

    Raises
    ------
    fuzzy_sm.errors.InputError
        A bad path or distribution, no ``sweep:`` block and no ``vary``, or a
        folder holding another sweep (:class:`~fuzzy_sm.sweep.SweepError`).
    fuzzy_sm.errors.Interrupted
        Ctrl-C; finished chunks are kept and the same call runs the rest.
    """
    many = isinstance(scenarios, Sequence) and not single(scenarios)
    loaded = [load(s).loaded for s in (scenarios if many else [scenarios])]
    name = "_".join(s.name for s in loaded)
    config = loaded[0].config.sweep
    if vary:
        specs = dict(_sweeping.parse_vary(f"{path}={spec}") for path, spec in vary.items())
        base = config.model_dump(exclude={"vary"}) if config else {}
        config = _sweeping.SweepConfig(**base, vary={k: v.model_dump(exclude_none=True) for k, v in specs.items()})
    if config is None:
        raise _sweeping.SweepError(f"{loaded[0].path}: no `sweep:` block and no vary: nothing to vary")
    updates = {k: v for k, v in (("runs", runs), ("method", method), ("metrics", list(metrics or []))) if v}
    config = config.model_copy(update=updates)
    plan = _sweeping.plan(loaded, config, name)
    folder = Path(out) if out is not None else Path("runs") / "sweeps" / name
    store = _sweeping.run_sweep(plan, folder, jobs=jobs, fresh=fresh, on_chunk=on_chunk)
    chosen = config.metrics or _sweeping.default_metrics(store.columns or [])
    text = _sweeping.summary(store, plan, chosen)
    if chosen:
        text += "\n" + _sweeping.ordering_text(store, plan, chosen[0])
    (folder / "summary.md").write_text(text)
    files = {"results": store.path, "summary": folder / "summary.md",
             "plot": _sweeping.plot(store, plan, chosen, folder / "sweep.png")}
    return SweepResult(store.rows, text, files)


@dataclass
class TuneResult:
    """What :func:`tune` found.

    Attributes
    ----------
    best : dict of str to float
        The best trial's values, by key path (``{"controller.K1": 12.5, ...}``).
    best_objective, untuned_objective : float
        The objective of the best trial, and of the scenario as given, on the same tuning seeds.
    scenario : fuzzy_sm.Scenario
        The scenario with the best values, named ``<name>_tuned``, without ``expect:`` pins
        (its ``path`` is the original's, so relative references still resolve).
    folder : pathlib.Path or None
        The tune's folder (``None`` when nothing was written).
    evaluations : int
        Trials evaluated (the budget); each is one run per tuning seed (one in all for a
        deterministic scenario).
    simulated_seconds : float
        Seconds of simulated time of every trial's runs (the untuned evaluation aside).
    space : fuzzy_sm.tune.TuningSpace
        The space searched.
    trials : list of fuzzy_sm.tune.Trial
        Every trial: number, batch, values, objective, per-seed objectives.
    summary : dict
        The document of ``tune.json``.
    files : dict of str to pathlib.Path
        Each file written (``study``, ``trials``, ``best``, ``convergence``, ``slices``, ``summary``, ``tune``).
    """

    best: dict[str, float]
    best_objective: float
    untuned_objective: float
    scenario: Scenario
    folder: Path | None
    evaluations: int
    simulated_seconds: float
    space: _tuning.TuningSpace
    trials: list = field(repr=False)
    summary: dict = field(repr=False)
    files: dict[str, Path] = field(repr=False)


@in_python
def tune(scenario: ScenarioLike, space: _tuning.TuningSpace | str | Path, budget: int, *,
         out: str | Path | None = None, seed: int = 0, jobs: int = 1, progress: bool = True, force: bool = False,
         on_batch: Callable[[int, int, float], None] | None = None) -> TuneResult:
    """Search the gains a tuning space names to minimise its objective, as ``fuzzy-sm tune``.

    Parameters
    ----------
    scenario : Scenario, str or pathlib.Path
        What :func:`load` takes.
    space : fuzzy_sm.tune.TuningSpace, str or pathlib.Path
        A bundled space's name (``scenarios/tuning/<name>.yaml``), a space file, or a loaded space.
    budget : int
        Trials (each is one run per tuning seed); every contender of a comparison gets the same.
    out : str or pathlib.Path, optional
        The tune's folder: ``study.db`` (the Optuna study), ``best.yaml``, ``trials.csv``,
        ``convergence.png``, ``slices.png``, ``summary.md``, ``tune.json``. A folder holding
        this tune's study continues it. Default: nothing written, the study in memory.
    seed : int
        The sampler's seed: the same seed gives the same trials and the same best gains.
    jobs : int
        Each batch's runs in this many processes.
    progress : bool
        A line on stderr after each batch (trials done, best objective).
    force : bool
        Discard a study of another tune (or this one's) in ``out`` and start again.
    on_batch : callable, optional
        ``on_batch(trials_done, budget, best_objective)`` after each batch.

    Returns
    -------
    TuneResult

    Raises
    ------
    fuzzy_sm.tune.TuneError
        A bad space or budget, a field the scenario cannot take, a metric it does not
        have, Optuna not installed, or ``out`` holding another tune.
    fuzzy_sm.errors.MachineError
        ``out`` cannot be written.
    fuzzy_sm.errors.Interrupted
        Ctrl-C: the finished batches are kept in ``out``'s study; the same call continues.
    """
    loaded = load(scenario).loaded

    def report(done: int, total: int, best: float) -> None:
        if progress:
            print(f"tune {loaded.name}: {done}/{total} trials, best objective {best:.6g}", file=sys.stderr)
        if on_batch:
            on_batch(done, total, best)

    outcome = _tuning.tune_scenario(loaded, space, budget, out=out, seed=seed, jobs=jobs, force=force,
                                    on_batch=report)
    return TuneResult(outcome.best, outcome.best_objective, outcome.untuned_objective, Scenario(outcome.loaded),
                      outcome.folder, outcome.evaluations, outcome.simulated_seconds, outcome.space, outcome.trials,
                      outcome.summary, outcome.files)
