"""What a robustness ladder is: the file format, loading with one-line errors, and a level's scenario.

A ladder (``scenarios/ladders/<name>.yaml``, docs/ladder.md) is a sequence of
realism levels for one system. Each level holds the ``sensors:`` and ``actuators:``
sections of the scenario format that replace a contender's own: a level without one runs
the contender without it, so the first level (``ideal``, no sections) is the
scenario as published. ``breaks:`` says when a controller counts as broken on a
level: a run whose status is not ``ok`` always is, and so is one whose metric is
above (or below) a bound of ``breaks.above`` (``breaks.below``).

Nothing here imports the scenario module at import time (the runs' layer sits above
it, but the loader must stay cheap for ``fuzzy-sm list``).
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .. import bundled, yaml_input
from ..errors import InputError

#: A level's name becomes a folder name: letters, digits, ``_`` and ``-`` only.
_LEVEL_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")
#: The keys a level may set in a contender's scenario (the protocol of issue #19).
SECTIONS = ("sensors", "actuators")


class LadderError(InputError):
    """A problem with a ladder file, or with a level applied to a contender: one line."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Level(_Strict):
    """One rung: its name (a folder name), a label for the figure, and the sections it sets."""

    name: str
    label: str | None = None
    sensors: dict[str, Any] | None = None
    actuators: dict[str, Any] | None = None

    @field_validator("name")
    @classmethod
    def _folder_name(cls, value: str) -> str:
        if not _LEVEL_NAME.match(value):
            raise ValueError(f"expected letters, digits, '_' or '-' (it names a folder), got {value!r}")
        return value

    @property
    def shown(self) -> str:
        return self.label or self.name


class Metric(_Strict):
    """The metric of interest: a path into ``metrics.json`` and how the figure shows it."""

    path: str
    label: str
    log: bool = True  # a logarithmic axis: errors grow by orders of magnitude up a ladder


class Breaks(_Strict):
    """When a run counts as broken besides a status other than ``ok``: metric paths and their bounds."""

    above: dict[str, float] = Field(default_factory=dict)
    below: dict[str, float] = Field(default_factory=dict)


class Ladder(_Strict):
    name: str
    description: str = ""
    #: The bundled model (``plant.model``) whose contenders this ladder is for (``fuzzy-sm ladder --paper``).
    model: str | None = None
    metric: Metric
    levels: list[Level] = Field(min_length=1)
    breaks: Breaks = Field(default_factory=Breaks)

    @model_validator(mode="after")
    def _distinct_levels(self) -> "Ladder":
        names = [level.name for level in self.levels]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"levels: two levels named {twice[0]!r} (their run folders would collide)")
        return self


def _field(loc: tuple) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else ("." if i else "") + str(p) for i, p in enumerate(loc))


def load_ladder(reference: str | Path) -> tuple[Ladder, Path, str]:
    """A ladder by bundled name (``cartpole``) or path: ``(ladder, path, text)``.

    Raises
    ------
    LadderError
        One line, ``FILE: FIELD: what was expected`` (exit 2 on the command line).
    """
    path = resolve(reference)
    try:
        text = yaml_input.read_text(path)  # refused above its size limit before it is read
    except yaml_input.YamlRefused as err:
        raise LadderError(f"{path}: {err.where}: {err}") from None
    except FileNotFoundError:
        raise LadderError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise LadderError(f"{path}: cannot read the ladder file ({getattr(err, 'strerror', None) or err})") from None
    try:
        document = yaml_input.safe_load(text)
    except yaml_input.YamlRefused as err:
        raise LadderError(f"{path}: {err.where}: {err}") from None
    except yaml.YAMLError as err:
        raise LadderError(f"{path}: not valid YAML ({' '.join(str(err).split())[:120]})") from None
    if not isinstance(document, dict):
        raise LadderError(f"{path}: expected a YAML mapping with name, metric, levels and breaks")
    try:
        ladder = Ladder.model_validate(document)
    except ValidationError as err:
        first = err.errors()[0]
        where = _field(tuple(first["loc"]))
        message = {"extra_forbidden": "unknown key", "missing": "required key is missing"}.get(
            first["type"], first["msg"].removeprefix("Value error, "))
        raise LadderError(f"{path}: {where}: {message}" if where else f"{path}: {message}") from None
    return ladder, path, text


def resolve(reference: str | Path) -> Path:
    """The ladder file a command names: a path that exists, else the bundled ladder of that name."""
    return bundled.resolve(reference, ("ladders",))


def bundled_ladders() -> list[str]:
    return bundled.names("ladders")


def ladder_for_model(model: str) -> str | None:
    """The bundled ladder whose ``model:`` is ``model``, or ``None``."""
    for name in bundled_ladders():
        ladder, _, _ = load_ladder(name)
        if ladder.model == model:
            return name
    return None


def level_text(text: str, level: Level) -> str:
    """The YAML of a contender's scenario ``text`` on ``level``: its sensors and actuators replaced.

    The run writes no plot, trajectory or video (a ladder reads only ``metrics.json``),
    so the level's variant costs its simulation alone.
    """
    data = yaml.safe_load(text)
    for section in SECTIONS:
        data.pop(section, None)
        if getattr(level, section) is not None:
            data[section] = getattr(level, section)
    outputs = dict(data.get("outputs") or {})
    outputs.update({"plot": False, "csv": False, "video": {**dict(outputs.get("video") or {}), "enabled": False}})
    data["outputs"] = outputs
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def fingerprint(ladder_text: str, scenario_texts: list[str]) -> str:
    """What a ladder's results depend on: the ladder file and its contenders' scenario texts, in order.

    The code version is left out on purpose, as for a published sweep: every commit
    would otherwise mark the pages' ladders stale.
    """
    digest = hashlib.sha256(ladder_text.encode())
    for text in scenario_texts:
        digest.update(b"\0scenario\0" + text.encode())
    return digest.hexdigest()[:16]
