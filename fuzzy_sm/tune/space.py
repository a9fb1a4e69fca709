"""What a tune searches and minimises: the tuning space file, validated, and its seeds (docs/tuning.md).

A space names scenario fields by path (as ``sweep``'s ``vary`` does) with their
bounds, the objective (a weighted sum of metrics of ``metrics.json``, a value for a
failed run, and how the seeds are aggregated), the tuning and the held-out seeds,
the sampler and how many trials are evaluated together. Bundled spaces live in
``scenarios/tuning/`` and are looked up by name, like scenarios.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import yaml
from pydantic import Field, PrivateAttr, ValidationError, field_validator, model_validator

from .. import bundled, yaml_input
from ..errors import InputError
from ..schema import Number, Spec, Strict

#: Roots of the derived seeds: the tuning and the held-out seeds are two streams that never depend on
#: the scenario, so every contender of a comparison is tuned and judged on the same seeds.
_TUNING_KEY, _HELD_OUT_KEY = 0x7E5E, 0x4E1D
_SEED_ROOT = 0x5EED_F5A1


class TuneError(InputError):
    """A problem with a tuning space or a tune's arguments, printed as one line (exit 2)."""


class Bound(Strict):
    """The range of one tuned field; log-uniform by default when ``low > 0``."""

    low: Number
    high: Number
    log: bool | None = None

    @model_validator(mode="after")
    def _ordered(self):
        if not self.low < self.high:
            raise ValueError(f"expected low < high, got low = {self.low}, high = {self.high}")
        if self.log and self.low <= 0:
            raise ValueError(f"log: true needs low > 0, got low = {self.low}")
        return self

    @property
    def logarithmic(self) -> bool:
        return self.low > 0 if self.log is None else self.log


class Term(Strict):
    metric: str  # a path of metrics.json, as sweep's results.csv names its columns: outputs.x1.iae
    weight: Number = 1.0


class Quantile(Strict):
    quantile: Annotated[Number, Field(ge=0, le=1)]


class Objective(Strict):
    """Minimised: per run ``sum(weight * metric)``, or ``failed`` for a run that did not end ok."""

    terms: Annotated[list[Term], Field(min_length=1)]
    failed: Number = 1.0e6
    aggregate: Literal["mean", "max"] | Quantile = "mean"


Seeds = Annotated[int, Field(ge=1, le=10_000)] | Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=1)]


class TuningSpace(Strict):
    """A tuning space file (docs/tuning.md, "The space file"); :func:`load_space` reads one."""

    name: str
    scenario: str | None = None  # the scenario it is meant for: a bundled name or a path relative to the file
    description: str = ""
    parameters: Annotated[dict[str, Bound], Field(min_length=1)]
    objective: Objective
    draws: dict[str, Spec] = Field(default_factory=dict)  # parameter draws, one per seed (a robust objective)
    seeds: Seeds = 4
    held_out_seeds: Seeds = 4
    sampler: Literal["tpe", "cmaes"] = "tpe"
    batch: Annotated[int, Field(ge=1, le=1024)] = 8
    _path: Path | None = PrivateAttr(default=None)

    @field_validator("draws")
    @classmethod
    def _random_draws(cls, draws):
        for path, spec in draws.items():
            if spec.kind not in ("uniform", "loguniform", "normal"):
                raise ValueError(f"{path}: a draw is uniform, loguniform or normal, not {spec.kind}")
        return draws

    @model_validator(mode="after")
    def _disjoint(self):
        overlap = set(self.parameters) & set(self.draws)
        if overlap:
            raise ValueError(f"{sorted(overlap)[0]} is both tuned and drawn")
        shared = set(tuning_seeds(self)) & set(held_out_seeds(self))
        if shared:
            raise ValueError(f"seed {min(shared)} is both a tuning and a held-out seed")
        return self

    @property
    def path(self) -> Path | None:
        """The file it was read from (``None`` when built in Python)."""
        return self._path

    def scenario_path(self) -> Path | None:
        """The scenario the space names (``scenario:``), resolved from the file's folder or by bundled name."""
        if self.scenario is None:
            return None
        if bundled.is_bare_name(self.scenario):
            return bundled.resolve(self.scenario)
        return (self._path.parent if self._path else Path.cwd()) / self.scenario


def _derived(count_or_list: int | list[int], key: int) -> list[int]:
    if isinstance(count_or_list, list):
        return [int(s) for s in count_or_list]
    children = np.random.SeedSequence(_SEED_ROOT, spawn_key=(key,)).spawn(count_or_list)
    return [int(child.generate_state(1)[0]) for child in children]


def tuning_seeds(space: TuningSpace) -> list[int]:
    """The seeds a tune evaluates every trial on: ``seeds`` as listed, or that many derived ones."""
    return _derived(space.seeds, _TUNING_KEY)


def held_out_seeds(space: TuningSpace) -> list[int]:
    """The evaluation seeds never used in tuning (for ``compare --tune``): listed, or derived."""
    return _derived(space.held_out_seeds, _HELD_OUT_KEY)


def draws_for(space: TuningSpace, seed: int) -> dict[str, float]:
    """The parameter draws of one evaluation seed: the same for every trial (its own stream of the seed)."""
    if not space.draws:
        return {}
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(_TUNING_KEY,)))
    unit = np.clip(rng.uniform(size=len(space.draws)), 1e-12, 1 - 1e-12)
    return {path: float(spec.from_unit(unit[i : i + 1])[0]) for i, (path, spec) in enumerate(space.draws.items())}


def load_space(name_or_path: str | os.PathLike | TuningSpace) -> TuningSpace:
    """Read and validate a tuning space: a bundled one by name (``arm_vsc``) or a YAML file.

    Raises
    ------
    TuneError
        No such space, or a file that is not a valid space: ``FILE: FIELD: what was expected``.
    """
    if isinstance(name_or_path, TuningSpace):
        return name_or_path
    path = _locate(name_or_path)
    try:
        document = yaml_input.safe_load(yaml_input.read_text(path))
    except OSError as err:
        raise TuneError(f"{path}: cannot read the tuning space ({err.strerror or err})") from None
    except yaml_input.YamlRefused as err:
        raise TuneError(f"{path}: {err.where}: {err}") from None
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        raise TuneError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from None
    if not isinstance(document, dict):
        raise TuneError(f"{path}: expected a mapping of a tuning space (name, parameters, objective, ...)")
    try:
        space = TuningSpace.model_validate(document)
    except ValidationError as err:
        from ..scenario import _validation_error

        error = _validation_error(path, err)
        raise TuneError(str(error)) from None
    space._path = path
    return space


def _locate(reference: str | os.PathLike) -> Path:
    text = os.fspath(reference)
    if not bundled.is_bare_name(text) or Path(text).is_file():
        return Path(text)
    candidate = bundled.folder("scenarios/tuning") / f"{text}.yaml"
    if candidate.is_file():
        return candidate
    names = sorted(p.stem for p in bundled.folder("scenarios/tuning").glob("*.yaml"))
    shown = text if text.isprintable() and len(text) <= 80 else repr(text[:80])
    raise TuneError(f"{shown}: no bundled tuning space of that name, and no such file; expected one of: "
                    f"{', '.join(names) or 'none'} (or the path of a file)")


def space_names() -> list[str]:
    """The bundled tuning spaces' names (``scenarios/tuning/*.yaml``), sorted."""
    return sorted(p.stem for p in bundled.folder("scenarios/tuning").glob("*.yaml"))


def finite(value) -> bool:
    """A number that can enter an objective (not ``None``, not a string, not NaN or infinite)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
