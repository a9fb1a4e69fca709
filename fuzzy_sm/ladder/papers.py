"""A paper's contenders, and the bundled ladder of each contender's system (``fuzzy-sm ladder --paper``).

A paper's contenders are the bundled scenarios whose ``paper:`` block names it, in
the order of its reproduction page (proposed, comparison, rival, ablation; the
paper's primary system first), each distinct controller once: a scenario whose
``controller:`` section equals an earlier contender's (paper 004's noiseless
reference runs, which only size the noise loads of the others) adds nothing a bench
could separate, and is left out. Each contender climbs the bundled ladder whose
``model:`` is its ``plant.model``.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from .. import bundled
from ..scenario import LoadedScenario, load_scenario
from .definition import LadderError, ladder_for_model, load_ladder
from .execution import ROLE_ORDER


def papers(scenarios_dir: Path | None = None) -> dict[str, list[LoadedScenario]]:
    """Every paper id of the bundled scenarios -> its contenders (module docstring), sorted by id."""
    found: dict[str, list[LoadedScenario]] = {}
    for path in sorted(Path(scenarios_dir or bundled.folder("scenarios")).glob("*.yaml")):
        loaded = load_scenario(path)
        if loaded.config.paper is not None:
            found.setdefault(loaded.config.paper.id, []).append(loaded)
    return {paper_id: _distinct(members) for paper_id, members in sorted(found.items())}


def _distinct(members: list[LoadedScenario]) -> list[LoadedScenario]:
    members = sorted(members, key=lambda s: (s.config.paper.secondary, s.config.paper.as_printed,
                                             ROLE_ORDER.get(s.config.paper.role, 9), s.name))
    kept, controllers = [], []
    for loaded in members:
        controller = yaml.safe_load(loaded.text).get("controller")
        if controller not in controllers:
            kept.append(loaded)
            controllers.append(controller)
    return kept


def groups_of(contenders: list[LoadedScenario], ladder: str | Path | None = None) -> list[tuple]:
    """``(ladder, path, text, contenders)`` groups: one ladder for all (``ladder``), or each model's own.

    Raises :class:`~.definition.LadderError` when a contender's model has no bundled ladder.
    """
    if ladder is not None:
        return [(*load_ladder(ladder), list(contenders))]
    by_ladder: dict[str, list[LoadedScenario]] = {}
    for loaded in contenders:
        model = yaml.safe_load(loaded.text).get("plant", {}).get("model")
        name = ladder_for_model(model) if isinstance(model, str) else None
        if name is None:
            raise LadderError(f"{loaded.path}: plant.model: no bundled ladder is for model {model!r} "
                              f"(bundled: {', '.join(bundled.names('ladders'))}); give one with --ladder")
        by_ladder.setdefault(name, []).append(loaded)
    return [(*load_ladder(name), members) for name, members in by_ladder.items()]
