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

import numpy as np
import yaml

from . import bundled
from . import compare as _comparing
from . import ladder as _laddering
from . import sweep as _sweeping
from . import tune as _tuning
from .api_run import Run
from .scenario import LoadedScenario, ScenarioError, build, load_scenario, load_scenario_data, load_scenario_text

__all__ = ["Run", "Scenario", "SweepResult", "TuneResult", "bundled_scenarios", "compare", "ladder", "load",
           "scenarios_folder", "simulate", "sweep", "tune"]


def scenarios_folder() -> Path:
    """The folder of the bundled scenarios: the repository's ``scenarios/`` or a wheel's (:mod:`fuzzy_sm.bundled`)."""
    return bundled.folder("scenarios")


def bundled_scenarios() -> list[str]:
    """Names of the bundled scenarios, for :func:`load` (sorted)."""
    return bundled.names("scenarios")


class Scenario:
    """A validated scenario: what a scenario file says, ready to :func:`simulate`.

    Attributes
    ----------
    name : str
        The scenario's ``name`` (its run folder is ``runs/<name>/``).
    config : fuzzy_sm.scenario.Scenario
        The validated pydantic model of every key (``config.plant.parameters``,
        ``config.simulation.duration``, ...).
    text : str
        The YAML text it was read from, or for a changed copy the YAML of the
        changed data (what ``scenario.yaml`` and the fingerprints of a run record).
    path : pathlib.Path
        The file it was read from; a changed copy keeps its original's, so that
        relative paths in it (``plant.model``, ``rms_of.scenario``) resolve from there.
    """

    def __init__(self, loaded: LoadedScenario):
        self.loaded = loaded  # the internal form every runner takes

    name = property(lambda self: self.loaded.name)
    config = property(lambda self: self.loaded.config)
    text = property(lambda self: self.loaded.text)
    path = property(lambda self: self.loaded.path)

    def __repr__(self) -> str:
        return f"<fuzzy_sm.Scenario {self.name!r} from {self.path}>"

    def replace(self, changes: Mapping[str, object] | None = None, **keyword) -> "Scenario":
        """A validated copy with some values changed; this scenario is unchanged.

        Parameters
        ----------
        changes : mapping of str to value, optional
            Dotted paths, the same as ``fuzzy-sm sweep --vary``: ``"plant.pole_mass"``,
            ``"controller.bounds.d_min"``, ``"disturbances[0].scale"``,
            ``"initial_state[0]"``, ``"simulation.duration"``. A value is anything
            the scenario file could hold there (a number, a string expression such
            as ``"-pi/6"``, a list, a mapping); numpy scalars and arrays are accepted.
        **keyword
            Top-level keys, e.g. ``seed=3`` or ``limits={...}``; applied after ``changes``.

        Returns
        -------
        Scenario
            The changed copy: ``text`` is the YAML of the changed data (comments
            are not kept), ``path`` the original's.

        Raises
        ------
        fuzzy_sm.scenario.ScenarioError
            A path that leads nowhere, or a value the scenario cannot take: the
            one line ``fuzzy-sm run`` would print for the same value in the file.
        """
        data = yaml.safe_load(self.text)
        for dotted, value in {**(changes or {}), **keyword}.items():
            try:
                _sweeping.set_path(data, dotted, _plain(value))
            except _sweeping.SweepError as err:
                raise ScenarioError(self.path, "", str(err)) from None
        changed = load_scenario_data(data, self.path)
        build(changed)  # what only building checks (a negative mass, a model that does not compile) fails here
        return Scenario(changed)


def _plain(value):
    """``value`` with numpy scalars and arrays (and tuples) made plain Python, as YAML holds them."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


ScenarioLike = Scenario | LoadedScenario | str | Path


def load(name_or_path: ScenarioLike) -> Scenario:
    """Read and validate a scenario: a bundled one by name, or a YAML file.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        A bundled scenario's name (``"cartpole_hfsmc"``, see :func:`bundled_scenarios`):
        a string without a folder separator and without a ``.yaml``/``.yml`` suffix
        (a file of that name in the current folder wins, as on the command line:
        :func:`fuzzy_sm.bundled.resolve`); or the path of a scenario file (any
        :class:`~pathlib.Path`, or a string with a separator or that suffix). A
        :class:`Scenario` is returned as it is.

    Returns
    -------
    Scenario

    Raises
    ------
    fuzzy_sm.scenario.ScenarioError
        No such bundled scenario or file, or a file that is not a valid scenario
        (``FILE: FIELD: what was expected``).
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    if isinstance(name_or_path, LoadedScenario):
        return Scenario(name_or_path)
    if not isinstance(name_or_path, str):
        return Scenario(load_scenario(Path(name_or_path)))
    try:
        path = bundled.resolve(name_or_path)  # a file that exists, else a bundled name
    except bundled.NotBundled as err:
        raise ScenarioError(name_or_path, "", err.message) from None
    return Scenario(load_scenario(path))


def simulate(scenario: ScenarioLike, seed: int | None = None) -> Run:
    """Build and run a scenario in memory; nothing is written.

    Parameters
    ----------
    scenario : Scenario, str or pathlib.Path
        A scenario, or what :func:`load` takes.
    seed : int, optional
        Overrides the scenario's ``seed`` as ``fuzzy-sm run --seed`` does: the text
        is kept, and ``metrics["seed"]`` and a saved ``run.json`` record the seed.

    Returns
    -------
    Run
        The run, whatever its ``status`` (``ok``, ``diverged``, ``invalid``,
        ``interrupted`` by Ctrl-C): a diverged run is a result, not an error.

    Raises
    ------
    fuzzy_sm.scenario.ScenarioError
        A scenario that cannot be built.
    """
    loaded = load(scenario).loaded
    if seed is not None:
        loaded = load_scenario_text(loaded.text, loaded.path, seed=seed)
    setup = build(loaded)
    return Run(setup, setup.loop.run(), Scenario(loaded))


def compare(scenarios: Sequence[ScenarioLike], out: str | Path | None = None, *, video: bool = False,
            seeds: int | None = None, jobs: int = 1, fresh: bool = False,
            on_run: Callable[[str, int | None, dict, bool], None] | None = None,
            tune: Sequence | None = None, budget: int | None = None, tune_seed: int = 0):
    """Run several scenarios and write their comparison, as ``fuzzy-sm compare`` does.

    Parameters
    ----------
    scenarios : sequence of Scenario, str or pathlib.Path
        Two or more scenarios (what :func:`load` takes), with different names.
    out : str or pathlib.Path, optional
        The folder (default ``runs/compare_<a>_vs_<b>/``): each run in ``out/<name>/``,
        and ``comparison.md``, ``comparison.csv``, ``comparison.png`` (and
        ``comparison.mp4`` with ``video``).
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
        ``results`` (per scenario: ``metrics``, ``log``, ``status``), ``table``
        (the markdown table), ``files`` (kind -> path) and ``no_renderer`` (why no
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
    many = isinstance(scenarios, Sequence) and not isinstance(scenarios, str)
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
