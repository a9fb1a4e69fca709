"""Loading a scenario: YAML from a file, text or data, bounded (:mod:`fuzzy_sm.yaml_input`), validated, with
one-line errors."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml
from pydantic import ValidationError

from .. import yaml_input

from .errors import ScenarioError, _shown
from .schema import ScenarioFields, union_tags, validate_scenario


@dataclass
class LoadedScenario:
    config: ScenarioFields  # an instance of the Scenario model (fuzzy_sm.scenario.schema.scenario_model)
    path: Path
    text: str

    @property
    def name(self) -> str:
        return self.config.name


def _field(loc: tuple) -> str:
    """``disturbances[0].d.d1`` from pydantic's location, without the names pydantic gives
    the members of tagged unions (a field right after such a tag is kept: a reference's
    ``acceleration`` field follows the ``expression`` tag) and of plain unions
    (``function-before[_number(), float]``, ``list[...]``: every one has a bracket)."""
    parts: list[str] = []
    tags = union_tags()
    previous_was_tag = False
    for item in loc:
        if isinstance(item, int):
            parts.append(f"[{item}]")
            previous_was_tag = False
        elif "[" in item:
            continue
        elif item in tags and not previous_was_tag:
            previous_was_tag = True
        else:  # a key typed with a newline or a control character is shown escaped: one line
            parts.append(("." if parts else "") + (item if item.isprintable() else repr(item)))
            previous_was_tag = False
    return "".join(parts)




def _message(error: dict) -> str:
    message = error["msg"]
    if error["type"] == "extra_forbidden":
        return "unknown key"
    if error["type"] == "missing":
        return "required key is missing"
    if error["type"] in ("union_tag_invalid", "signal") and error["loc"][:1] in (("disturbances",), ("reference",),
                                                                                ("variations",)):
        return message + " (a plugin adds more: --plugin FILE)"  # an unknown type of a registered kind
    message = message.removeprefix("Value error, ")
    if error["type"] in ("float_parsing", "float_type", "int_parsing", "int_type") and "input" in error:
        message += f", got {_shown(error['input'])}"
    return message


def _validation_error(file, err: ValidationError, prefix: str = "") -> ScenarioError:
    first = err.errors()[0]
    field = _field(tuple(first["loc"]))
    if prefix:
        field = prefix + ("." + field if field and not field.startswith("[") else field)
    return ScenarioError(file, field, _message(first))


def _unprintable_key(tree, where: str = "") -> str | None:
    """The field of the first mapping key with a control character in it, if any.

    Keys become field names of one-line messages (plant parameters, channels, joints):
    a newline in one would split the line. Walked without recursion (YAML nests deep)
    and each node once (a YAML alias can make a node contain itself: ``a: &x [*x]``).
    """
    stack, seen = [(tree, where)], set()
    while stack:
        node, where = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
        for key, value in items:
            if isinstance(key, str) and not key.isprintable():
                return (where + "." if where else "") + repr(key)
            stack.append((value, f"{where}[{key}]" if isinstance(key, int) and isinstance(node, list)
                          else (where + "." if where else "") + str(key)))
    return None


def load_scenario(path: str | Path, seed: int | None = None) -> LoadedScenario:
    """Read and validate a scenario file's structure (raises :class:`ScenarioError`)."""
    path = Path(path)
    try:
        found = path.is_file()
    except OSError as err:  # a name the file system cannot look up (too long): bad input, not a fault
        raise ScenarioError(path, "", f"cannot look up the file: {err.strerror or err}") from None
    if not found:
        raise ScenarioError(path, "", "file not found")
    try:
        text = yaml_input.read_text(path)  # refused above its size limit before it is read
    except UnicodeDecodeError as err:
        raise ScenarioError(path, "", f"not UTF-8 text (byte {err.start})") from None
    except yaml_input.YamlRefused as err:
        raise ScenarioError(path, err.where, str(err)) from None
    return load_scenario_text(text, path, seed)


def load_scenario_text(text: str, path: str | Path, seed: int | None = None) -> LoadedScenario:
    """Validate scenario YAML ``text`` as if read from ``path``; ``seed`` overrides its seed (text kept as is).

    Raises :class:`~fuzzy_sm.scenario.ScenarioError` (one line: ``PATH: FIELD: message``).
    """
    path = Path(path)
    try:
        data = yaml_input.safe_load(text)  # sizes, node counts and depths bounded (fuzzy_sm.yaml_input)
    except yaml_input.YamlRefused as err:
        raise ScenarioError(path, err.where, str(err)) from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "yaml"
        reason = " ".join(str(getattr(err, "problem", None) or err).split())
        raise ScenarioError(path, where, f"not valid YAML ({reason})") from None
    except ValueError as err:  # PyYAML's own int(): more digits than Python converts (4300)
        raise ScenarioError(path, "yaml", f"not a usable value: {' '.join(str(err).split())[:120]}") from None
    except RecursionError:
        raise ScenarioError(path, "yaml", "nested too deeply") from None
    if not isinstance(data, dict):
        raise ScenarioError(path, "", "expected a YAML mapping of scenario keys at the top level")
    where = _unprintable_key(data)
    if where is not None:
        raise ScenarioError(path, where, "a key with an unprintable character (a newline, tab, NUL)")
    if seed is not None:
        data["seed"] = seed
    try:
        config = validate_scenario(data)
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
