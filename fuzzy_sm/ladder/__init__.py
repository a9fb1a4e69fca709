"""Robustness ladders: every contender of a paper up a sequence of bench realism levels (docs/ladder.md).

``fuzzy-sm ladder SCENARIO... [--ladder NAME|PATH]`` and ``fuzzy-sm ladder --paper ID|all``
run here: :func:`run_scenarios` and :func:`run_papers`. The parts:

* :mod:`.definition`: the ladder file (``scenarios/ladders/<name>.yaml``), loaded with one-line errors,
  and a level's variant of a scenario;
* :mod:`.papers`: a paper's contenders and the ladder of each one's system;
* :mod:`.execution`: the runs (reused, in parallel, Ctrl-C safe) and the break rules;
* :mod:`.report`: ``ladder.json``, ``ladder.md``, ``ladder.png`` and the reproduction page's
  "Survives a bench" section (:func:`.report.bench_section`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path

from .. import bundled
from ..scenario import LoadedScenario
from .definition import Ladder, LadderError, Level, bundled_ladders, load_ladder
from .execution import LadderResult, Outcome, judge, run_ladders
from .papers import groups_of, papers

__all__ = ["Ladder", "LadderError", "LadderResult", "Level", "Outcome", "bundled_ladders", "groups_of", "judge",
           "load_ladder", "papers", "run_ladders", "run_papers", "run_scenarios"]


def shown_path(path: Path) -> str:
    """A ladder file as a page names it: relative to the repository (or the bundled folder), else as given."""
    path = Path(path).resolve()
    for root in (bundled.source_checkout(), bundled.folder("scenarios").parent):
        if root is not None and root.resolve() in path.parents:
            return path.relative_to(root.resolve()).as_posix()
    return str(path)


def run_scenarios(scenarios: Sequence[LoadedScenario], out: Path, *, ladder: str | Path | None = None,
                  jobs: int = 1, fresh: bool = False, command: str = "fuzzy-sm ladder",
                  on_run: Callable | None = None) -> tuple[list[LadderResult], dict[str, Path]]:
    """Run scenarios up ``ladder`` (default: each one's model's bundled ladder); write the outputs into ``out``.

    The runs go to ``out/runs/``; ``ladder.json``, ``ladder.md`` and ``ladder.png`` to ``out``.
    """
    groups = groups_of(list(scenarios), ladder)
    started = time.perf_counter()
    results = run_ladders(groups, Path(out) / "runs", jobs=jobs, fresh=fresh, on_run=on_run)
    from .report import write

    files = write(results, Path(out), paper=None, command=command, wall_time=time.perf_counter() - started,
                  shown_paths=[shown_path(r.ladder_path) for r in results])
    return results, files


def run_papers(paper_ids: Sequence[str], docs_dir: Path, runs_dir: Path, *, jobs: int = 1, fresh: bool = False,
               on_run: Callable | None = None) -> dict[str, dict[str, Path]]:
    """Every contender of each paper up its system's bundled ladder, all in one pool of ``jobs`` workers;
    each paper's ``ladder.json``, ``ladder.md`` and ``ladder.png`` into ``docs_dir/<id>/``.

    Raises :class:`LadderError` for an unknown paper id (before anything runs).
    """
    found = papers()
    unknown = [p for p in paper_ids if p not in found]
    if unknown:
        raise LadderError(f"--paper: no bundled scenario reproduces paper {unknown[0]!r}; "
                          f"expected one of: {', '.join(found)}, all")
    groups, owner = [], []
    for paper_id in paper_ids:
        mine = groups_of(found[paper_id])
        groups += mine
        owner += [paper_id] * len(mine)
    # A paper's ladder runs under its own folder: two papers on one system never share (or race for) a run folder.
    started = time.perf_counter()
    results = run_ladders(groups, Path(runs_dir), jobs=jobs, fresh=fresh, on_run=on_run, prefixes=owner)
    wall = time.perf_counter() - started
    from .report import write

    written = {}
    for paper_id in paper_ids:
        mine = [r for r, o in zip(results, owner, strict=True) if o == paper_id]
        command = f"fuzzy-sm ladder --paper {'all' if len(paper_ids) > 1 else paper_id} --jobs {jobs}"
        written[paper_id] = write(mine, Path(docs_dir) / paper_id, paper=paper_id, command=command, wall_time=wall,
                                  shown_paths=[shown_path(r.ladder_path) for r in mine])
    return written


# Also callable: fuzzy_sm.ladder(...) is fuzzy_sm.api.ladder(...) (fuzzy_sm/_callable.py says why).
from .._callable import make_callable as _make_callable  # noqa: E402

_make_callable(__name__, "fuzzy_sm.api:ladder")
