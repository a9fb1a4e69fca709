"""A scenario from text or data in memory, validated exactly as a scenario file is.

:func:`fuzzy_sm.scenario.load_scenario` reads a file; a scenario changed from
Python (:meth:`fuzzy_sm.api.Scenario.replace`) or shipped to a worker process as
text has no file of its own. It keeps the ``path`` of the file it came from, so
that its relative paths (``plant.model``, ``rms_of.scenario``) resolve from that
file's folder, and its errors name that file.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError

from .scenario import LoadedScenario, Scenario, ScenarioError, _unprintable_key, _validation_error


def load_scenario_text(text: str, path: str | Path, seed: int | None = None) -> LoadedScenario:
    """Validate scenario YAML ``text`` as if read from ``path``; ``seed`` overrides its seed (text kept as is).

    Raises :class:`~fuzzy_sm.scenario.ScenarioError` (one line: ``PATH: FIELD: message``).
    """
    path = Path(path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ScenarioError(path, "yaml", f"not valid YAML ({' '.join(str(err).split())})") from None
    if not isinstance(data, dict):
        raise ScenarioError(path, "", "expected a YAML mapping of scenario keys at the top level")
    where = _unprintable_key(data)
    if where is not None:
        raise ScenarioError(path, where, "a key with an unprintable character (a newline, tab, NUL)")
    if seed is not None:
        data["seed"] = seed
    try:
        config = Scenario.model_validate(data)
    except ValidationError as err:
        raise _validation_error(path, err) from None
    return LoadedScenario(config, path, text)


def load_scenario_data(data: dict, path: str | Path) -> LoadedScenario:
    """Validate a scenario's mapping as if read from ``path``; its text is the YAML of ``data``.

    The text is what is validated (``data`` is dumped, then read back), so the text
    a run folder records is exactly the scenario that ran.
    """
    try:
        text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    except yaml.YAMLError as err:  # a value YAML cannot hold (an object of a class of one's own)
        raise ScenarioError(path, "", f"not a value a scenario can hold: {' '.join(str(err).split())[:120]}") from None
    return load_scenario_text(text, path)
