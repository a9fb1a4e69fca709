"""The "Tuned on equal budget" section of a reproduction page, kept beside the page.

``fuzzy-sm reproduce --tuned`` (:mod:`fuzzy_sm.reproduce_tuned`) writes the section's lines and
summary into ``docs/reproduction/<id>/tuned.json`` with a fingerprint of what they rest on (the
paper's scenario texts and its contenders' tuning spaces). A later ``fuzzy-sm reproduce``
without ``--tuned`` shows the kept section again while the fingerprint holds, and says the
results are out of date once a scenario or a space changed, so a page never shows tuned results
that contradict its scenarios (docs/tuning.md, "The tuned column of the reproduction pages").
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .files import write_text
from .scenario import LoadedScenario

#: Where a page's tuned results are kept, in the paper's folder of the reproduction pages.
TUNED_FILE = "tuned.json"


def section_fingerprint(scenarios: Sequence[LoadedScenario], spaces_dir: Path | None = None) -> str:
    """What a paper's tuned section rests on: its scenarios' texts and its contenders' tuning spaces."""
    from . import bundled

    folder = Path(spaces_dir) if spaces_dir is not None else bundled.folder("scenarios/tuning")
    digest = hashlib.sha256()
    for loaded in sorted(scenarios, key=lambda s: s.name):
        digest.update(f"{loaded.name}\0{loaded.text}\0".encode())
        space = folder / f"{loaded.name}.yaml"
        if space.is_file():
            digest.update(space.read_bytes())
    return digest.hexdigest()


@dataclass
class StoredSection:
    """A page's tuned section as a ``--tuned`` run left it (:data:`TUNED_FILE`), with the interface of
    :class:`fuzzy_sm.reproduce_tuned.TunedPaper` (``markdown()``, ``summary()``)."""

    lines: list[str]
    stored_summary: dict | None

    def markdown(self) -> list[str]:
        return list(self.lines)

    def summary(self) -> dict | None:
        return self.stored_summary


def save_section(paper, fingerprint: str, docs_dir: Path) -> Path:
    """Keep the section of a ``--tuned`` run (a :class:`~fuzzy_sm.reproduce_tuned.TunedPaper`) beside its page,
    written atomically."""
    document = {"paper": paper.paper_id, "fingerprint": fingerprint,
                "command": f"fuzzy-sm reproduce --paper {paper.paper_id} --tuned",
                "markdown": paper.markdown(), "summary": paper.summary()}
    folder = Path(docs_dir) / paper.paper_id
    folder.mkdir(parents=True, exist_ok=True)
    return write_text(folder / TUNED_FILE, json.dumps(document, indent=2) + "\n")


def stored_section(paper_id: str, fingerprint: str, docs_dir: Path) -> StoredSection | None:
    """The section a ``--tuned`` run kept for the page, ``None`` where there is none; where a scenario or a
    tuning space changed since (the fingerprint differs), a section saying that the results are out of date."""
    try:
        document = json.loads((Path(docs_dir) / paper_id / TUNED_FILE).read_text())
    except (OSError, ValueError, RecursionError):  # RecursionError: JSON nested deeper than Python's stack
        return None
    if not isinstance(document, dict) or document.get("fingerprint") != fingerprint:
        return StoredSection(["## Tuned on equal budget", "",
                              f"The tuned results in `{paper_id}/{TUNED_FILE}` are out of date (a scenario or a tuning "
                              f"space changed since they were run): run `fuzzy-sm reproduce --paper {paper_id} --tuned`.",
                              ""], None)
    return StoredSection(list(document["markdown"]), document.get("summary"))


__all__ = ["TUNED_FILE", "StoredSection", "save_section", "section_fingerprint", "stored_section"]
