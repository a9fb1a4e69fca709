"""What a sweep is, and which runs it makes: the schema and the design.

The schema is a ``sweep:`` block (:class:`SweepConfig`), a sweep file of its own
(:class:`SweepFile`, :func:`load_sweep_file`) and ``--vary`` on the command line
(:func:`parse_vary`). The design turns a definition into runs: every run's values
(:func:`design`), its own seed (:func:`run_seeds`), its scenario with those values set
by path (:func:`set_path`, :func:`variant`), and the whole list, checked before anything
runs (:func:`plan`), with what its results depend on (:func:`fingerprint`).

Nothing here imports the scenario module at import time (it imports this one): the
functions that build scenarios import it when they run.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from pydantic import ValidationError

from .. import yaml_input
from ..errors import InputError
from ..schema import GRID_KINDS, RANDOM_KINDS, Spec, SweepConfig  # the `sweep:` block of a scenario

_SWEEP_KEY = 0x5EE9  # spawn key of the sweep's own draws (the runs' seeds are spawned separately)


class SweepError(InputError):
    """A problem with a sweep definition, printed as one line."""


class SweepFile(SweepConfig):
    name: str
    description: str = ""
    scenarios: list[str]


def load_sweep_file(path: Path) -> tuple[str, SweepConfig, list]:
    """A sweep file: its name, its definition and its scenarios (paths relative to the file)."""
    from ..scenario import ScenarioError, _validation_error, load_scenario

    path = Path(path)
    try:
        document = yaml_input.safe_load(yaml_input.read_text(path))
    except OSError as err:
        raise SweepError(f"{path}: cannot read the sweep file ({err.strerror})") from None
    except UnicodeDecodeError as err:
        raise SweepError(f"{path}: not UTF-8 text (byte {err.start})") from None
    except yaml_input.YamlRefused as err:
        raise SweepError(f"{path}: {err.where}: {err}") from None
    except yaml.YAMLError as err:
        raise SweepError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from None
    try:
        definition = SweepFile.model_validate(document)
    except ValidationError as err:
        raise _validation_error(path, err) from None
    try:
        scenarios = [load_scenario((path.parent / s).resolve()) for s in definition.scenarios]
    except ScenarioError as err:
        raise SweepError(f"{path}: scenarios: {err}") from None
    except (OSError, RuntimeError, ValueError) as err:  # a name too long, a symlink loop, a NUL
        raise SweepError(f"{path}: scenarios: cannot look up a scenario: {err}") from None
    config = SweepConfig(**definition.model_dump(exclude={"name", "description", "scenarios"}))
    return definition.name, config, scenarios


def is_sweep_file(path: Path) -> bool:
    try:
        document = yaml_input.safe_load(yaml_input.read_text(path))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return False
    return isinstance(document, dict) and "scenarios" in document


_CALL = re.compile(r"^\s*([A-Za-z0-9_.\[\]]+)\s*=\s*([a-z]+)\((.*)\)\s*$")


def parse_vary(text: str) -> tuple[str, Spec]:
    """``plant.pole_mass=uniform(0.03,0.2)`` -> ``("plant.pole_mass", Spec(uniform=(0.03, 0.2)))``."""
    from ..schema import _number

    match = _CALL.match(text)
    if not match:
        raise SweepError(f"--vary {text!r}: expected PATH=KIND(ARGS), e.g. plant.pole_mass=uniform(0.03,0.2)")
    path, kind, body = match.groups()
    if kind not in GRID_KINDS + RANDOM_KINDS:
        raise SweepError(f"--vary {text!r}: unknown kind {kind!r}; expected one of {', '.join(GRID_KINDS + RANDOM_KINDS)}")
    try:
        args = [_number(a.strip()) for a in body.split(",") if a.strip()]
        if kind in ("linspace", "logspace") and len(args) == 3:
            args[2] = int(args[2])
        return path, Spec(**{kind: args})
    except (ValueError, ValidationError) as err:
        message = err.errors()[0]["msg"] if isinstance(err, ValidationError) else str(err)
        raise SweepError(f"--vary {text!r}: {message.removeprefix('Value error, ')}") from None


def design(config: SweepConfig, seed: int) -> list[dict[str, float]]:
    """Every run's values: the grid's cartesian product, times ``runs`` random draws per point."""
    grid = [(p, s) for p, s in config.vary.items() if s.kind in GRID_KINDS]
    random_ = [(p, s) for p, s in config.vary.items() if s.kind in RANDOM_KINDS]
    points = list(itertools.product(*(s.grid() for _, s in grid))) or [()]
    if random_ and config.runs is None:
        raise SweepError("random draws need `runs` (how many)")
    draws = config.runs if random_ else 1
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(_SWEEP_KEY,)))
    total = len(points) * draws
    if random_:
        if config.method == "lhs":  # one point in each of `total` strata of every axis, strata shuffled
            unit = np.column_stack([(rng.permutation(total) + rng.uniform(size=total)) / total for _ in random_])
        else:
            unit = rng.uniform(size=(total, len(random_)))
        unit = np.clip(unit, 1e-12, 1 - 1e-12)
        drawn = np.column_stack([s.from_unit(unit[:, i]) for i, (_, s) in enumerate(random_)])
    rows = []
    for n in range(total):
        row = dict(zip((p for p, _ in grid), (float(v) for v in points[n // draws]), strict=True))
        if random_:
            row.update({p: float(drawn[n, i]) for i, (p, _) in enumerate(random_)})
        rows.append(row)
    return rows


def run_seeds(seed: int, n: int) -> list[int]:
    """The runs' seeds, spawned from the scenario's (SeedSequence)."""
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(seed).spawn(n)]


_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def set_path(data: dict, path: str, value) -> None:
    """Set ``controller.bounds.d_min`` or ``initial_state[0]`` in a scenario's raw mapping."""
    steps = [m.group(1) if m.group(1) is not None else int(m.group(2)) for m in _STEP.finditer(path)]
    if not steps or "".join(f".{s}" if isinstance(s, str) else f"[{s}]" for s in steps).lstrip(".") != path:
        raise SweepError(f"{path}: expected a path such as plant.pole_mass or disturbances[0].scale")
    target = data
    for step, following in zip(steps[:-1], steps[1:]):
        if isinstance(step, int):
            if not isinstance(target, list) or step >= len(target):
                raise SweepError(f"{path}: no item {step} there")
            target = target[step]
        else:
            if not isinstance(target, dict):
                raise SweepError(f"{path}: {step!r} is not inside a mapping")
            target = target.setdefault(step, [] if isinstance(following, int) else {})
    last = steps[-1]
    if isinstance(last, int):
        if not isinstance(target, list) or last >= len(target):
            raise SweepError(f"{path}: no item {last} there")
        target[last] = value
    else:
        if not isinstance(target, dict):
            raise SweepError(f"{path}: {last!r} is not inside a mapping")
        target[last] = value


def variant(base: dict, overrides: dict[str, float], seed: int) -> dict:
    data = json.loads(json.dumps(base))  # a deep copy of plain data
    for path, value in overrides.items():
        set_path(data, path, value)
    data["seed"] = seed
    data.pop("expect", None)  # our pins are for the scenario as bundled
    return data


@dataclass
class Plan:
    name: str
    config: SweepConfig
    scenarios: list  # LoadedScenario
    rows: list[tuple[int, int, int, dict]]  # (run, scenario index, seed, overrides)


def plan(scenarios: Sequence, config: SweepConfig, name: str) -> Plan:
    """Every run of the sweep, with a check, before anything runs, that its paths lead to valid scenarios.

    A variant whose drawn values the scenario cannot take (a negative mass from a
    normal draw) is recorded as ``invalid`` when its chunk runs; but when none of the
    first few variants builds, the sweep itself is wrong (a misspelt path) and is refused.
    """
    from ..scenario import LoadedScenario, ScenarioError, _validation_error, build, validate_scenario

    rows, run = [], 0
    for index, loaded in enumerate(scenarios):
        values = design(config, loaded.config.seed)
        seeds = run_seeds(loaded.config.seed, len(values))
        base = yaml.safe_load(loaded.text)
        first_error = None
        for overrides, seed in list(zip(values, seeds, strict=True))[:5]:
            data = variant(base, overrides, seed)
            try:
                build(LoadedScenario(validate_scenario(data), loaded.path, yaml.safe_dump(data)))
                break
            except ValidationError as err:
                first_error = first_error or _validation_error(loaded.path, err)
            except ScenarioError as err:
                first_error = first_error or err
        else:
            raise first_error
        for overrides, seed in zip(values, seeds, strict=True):
            rows.append((run, index, seed, overrides))
            run += 1
    return Plan(name, config, list(scenarios), rows)


def fingerprint(p: Plan) -> str:
    """What a sweep's results depend on: its definition and every scenario as validated.

    A scenario's comments, description, ``paper:`` and ``expect:`` blocks do not
    change a run, nor do the ceilings on its size (``simulation.max_steps``,
    ``max_substeps``: they decide only whether it may run) or the video's picture
    (``outputs.video.quality``: no number of a sweep comes from it), so editing them keeps a
    published sweep current. Keys added to the format later (:data:`LATER_KEYS`) count
    only where a scenario sets them off their default, so a scenario without them keeps
    the fingerprint it had before they existed.
    """
    digest = hashlib.sha256(p.config.model_dump_json(exclude={"chunk"}).encode())
    for loaded in p.scenarios:
        unchanging = {"description": True, "paper": True, "expect": True,
                      "simulation": {"max_steps": True, "max_substeps": True},
                      "outputs": {"video": {"quality": True}}}
        for section, key in LATER_KEYS:
            owner = getattr(loaded.config, section)
            if key is None and owner is None:
                unchanging[section] = True
            elif key is not None and getattr(owner, key) == type(owner).model_fields[key].default:
                unchanging.setdefault(section, {})[key] = True
        digest.update(loaded.config.model_dump_json(exclude=unchanging).encode())
    return digest.hexdigest()[:16]


#: ``(section, key)`` of the scenario keys added after sweeps were first published (``key`` None: the whole
#: section, off when absent): the ``actuators:`` section and ``metrics.chatter_frequency``.
LATER_KEYS = (("actuators", None), ("metrics", "chatter_frequency"))
