"""The Python API's scenarios: :func:`load` (a bundled name, a file or a mapping) and :class:`Scenario`.

Everything the API reads goes through :func:`load`, which first loads the installed
plugins (the ``fuzzy_sm.plugins`` entry points, once per process, exactly as ``fuzzy-sm``
does at start: :func:`fuzzy_sm.plugins.load_installed`). Errors are those of a file
(``SOURCE: FIELD: what was expected``), and an unknown type advises
``fuzzy_sm.load_plugin(FILE)``, Python's way, instead of the command line's ``--plugin FILE``
(:func:`python_hints`).
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np
import yaml

from . import bundled, plugins
from . import sweep as _sweeping
from .errors import InputError
from .scenario import LoadedScenario, ScenarioError, build, load_scenario, load_scenario_data

#: What errors call a scenario given as a mapping, unless ``load(mapping, source=...)`` names it.
MAPPING = "<mapping>"


@contextlib.contextmanager
def python_hints() -> Iterator[None]:
    """Errors raised inside advise the Python API's ways (``fuzzy_sm.load_plugin(FILE)``), not the CLI's flags."""
    try:
        yield
    except InputError as err:
        _to_python(err)
        raise


def in_python(function):
    """``function`` with :func:`python_hints` around every call (the API's public functions)."""

    @functools.wraps(function)
    def wrapped(*args, **kwargs):
        with python_hints():
            return function(*args, **kwargs)

    return wrapped


def _to_python(err: InputError) -> None:
    """``err``'s text with the command line's ``--plugin FILE`` as ``fuzzy_sm.load_plugin(FILE)`` (in place)."""
    cli, python = "--plugin FILE", "fuzzy_sm.load_plugin(FILE)"
    if err.args and isinstance(err.args[0], str) and cli in err.args[0]:
        err.args = (err.args[0].replace(cli, python), *err.args[1:])
        if isinstance(getattr(err, "message", None), str):
            err.message = err.message.replace(cli, python)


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

    @property
    def control_period(self) -> float:
        """``T`` [s]: ``simulation.control_period``, else the physics time step (what a controller's ``dt`` is)."""
        sim = self.config.simulation
        return float(sim.control_period or sim.timestep)

    def plant(self):
        """The controller's model of the plant: what a registered controller's ``from_config`` receives.

        The analytic plant (:class:`fuzzy_sm.plants.Plant`: ``state_names``, ``input_names``,
        ``output_names``, its dynamics) built from the scenario's model with the ``controller:``
        block's ``nominal`` parameters, for a :class:`~fuzzy_sm.control.Controller` of one's own:
        ``fuzzy_sm.simulate(scenario, controller=MySMC(scenario.plant(), scenario.control_period))``.
        Each call builds a fresh one.

        Raises
        ------
        fuzzy_sm.scenario.ScenarioError
            A scenario that cannot be built.
        """
        with python_hints():
            return build(self.loaded).controller.plant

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
        with python_hints():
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


#: What the API's functions take as a scenario (what :func:`load` takes).
ScenarioLike = Scenario | LoadedScenario | str | Path | Mapping


def load(name_or_path: ScenarioLike | Mapping, *, source: str | Path | None = None) -> Scenario:
    """Read and validate a scenario: a bundled one by name, a YAML file, or a mapping of its keys.

    Parameters
    ----------
    name_or_path : str, pathlib.Path or mapping
        A bundled scenario's name (``"cartpole_hfsmc"``, see :func:`bundled_scenarios`):
        a string without a folder separator and without a ``.yaml``/``.yml`` suffix
        (a file of that name in the current folder wins, as on the command line:
        :func:`fuzzy_sm.bundled.resolve`); or the path of a scenario file (any
        :class:`~pathlib.Path`, or a string with a separator or that suffix); or a
        mapping of what such a file holds (``{"name": ..., "plant": {...}, ...}``; numpy
        scalars and arrays are accepted), validated exactly as the file's text would be.
        A :class:`Scenario` is returned as it is.
    source : str or pathlib.Path, optional
        Only with a mapping: what errors call it (default ``<mapping>``) and the file its
        relative paths (``plant.model``, ``rms_of.scenario``) resolve beside (default:
        the current folder). ``source="experiments/mine.yaml"`` reads as that file would.

    Returns
    -------
    Scenario

    Raises
    ------
    fuzzy_sm.scenario.ScenarioError
        No such bundled scenario or file, or a file or mapping that is not a valid scenario:
        one line, ``SOURCE: FIELD: what was expected`` (``<mapping>: simulation.duration:
        Input should be greater than 0``), as ``fuzzy-sm run`` prints for a file.
    fuzzy_sm.errors.InputError
        An installed plugin (a ``fuzzy_sm.plugins`` entry point) that fails to load.
    """
    with python_hints():
        plugins.load_installed()  # once per process, as the command line does at start
        if source is not None and not isinstance(name_or_path, Mapping):
            raise InputError(f"{source}: source: names a mapping only; a file or bundled name is its own source")
        if isinstance(name_or_path, Scenario):
            return name_or_path
        if isinstance(name_or_path, LoadedScenario):
            return Scenario(name_or_path)
        if isinstance(name_or_path, Mapping):
            where = Path(source) if source is not None else Path(MAPPING)
            return Scenario(load_scenario_data(_plain(dict(name_or_path)), where))
        if isinstance(name_or_path, Path):
            return Scenario(load_scenario(name_or_path))
        if not isinstance(name_or_path, str):
            raise InputError(f"{name_or_path!r:.80}: expected a bundled scenario's name, a path or a mapping of "
                             f"scenario keys, got {type(name_or_path).__name__}")
        try:
            path = bundled.resolve(name_or_path)  # a file that exists, else a bundled name
        except bundled.NotBundled as err:
            raise ScenarioError(name_or_path, "", err.message) from None
        return Scenario(load_scenario(path))


__all__ = ["MAPPING", "Scenario", "ScenarioLike", "in_python", "load", "python_hints"]
