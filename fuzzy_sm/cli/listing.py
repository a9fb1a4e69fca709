"""``fuzzy-sm list`` and ``fuzzy-sm --version``: what this installation has, read from the registries."""

from __future__ import annotations

import re
import subprocess

from .. import bundled
from ..errors import EXIT_OK
from .common import _console

#: What ``fuzzy-sm list`` can list.
KINDS = ("scenarios", "ladders", "models", "controllers", "disturbances", "references", "signals", "metrics", "papers")


def version_text() -> str:
    """The version, MuJoCo's, and the git commit of a source checkout when there is one.

    MuJoCo's version is read from its installed metadata, not by importing it (a second's import:
    docs/performance.md, "Import time").
    """
    from importlib.metadata import PackageNotFoundError, version

    from .._version import __version__

    try:
        mujoco_version = version("mujoco")
    except PackageNotFoundError:
        mujoco_version = "not installed"
    text = f"fuzzy-sm {__version__} (MuJoCo {mujoco_version})"
    root = bundled.source_checkout()
    if root is not None and (root / ".git").exists():
        try:
            done = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"], capture_output=True,
                                  text=True, timeout=5)
            if done.returncode == 0 and done.stdout.strip():
                text += f", commit {done.stdout.strip()}"
        except (OSError, subprocess.TimeoutExpired):
            pass  # no git here: the version alone
    return text


# Markup a docstring or description may carry, shown as its text: ``code``, `code`, :role:`~a.b.name`,
# [text](link), **bold**, *emphasis* (never the `*` of an expression such as 1.5*x2**2: word characters beside it).
_MARKUP = [(re.compile(r":[a-z]+(?::[a-z]+)?:`~?(?:[^`<]*?\.)?([^`.<]+)`"), r"\1"), (re.compile(r"``(.+?)``"), r"\1"),
           (re.compile(r"`([^`]+)`"), r"\1"), (re.compile(r"\[([^\]]+)\]\([^)]+\)"), r"\1"),
           (re.compile(r"(?<![\w*])\*\*(\S(?:.*?\S)?)\*\*(?![\w*])"), r"\1"),
           (re.compile(r"(?<![\w*])\*(\S(?:[^*]*?\S)?)\*(?![\w*])"), r"\1")]


def plain(text: str) -> str:
    """``text`` without its RST and Markdown markup, on one line."""
    text = " ".join(text.split())
    for pattern, replacement in _MARKUP:
        text = pattern.sub(replacement, text)
    return text


def _first_line(text: str | None) -> str:
    """The first paragraph of a docstring or description, on one line, without markup (cut when shown)."""
    return plain((text or "").strip().split("\n\n")[0])


def _cut(text: str, width: int) -> str:
    """``text`` in ``width`` characters: whole, or cut at a word and ended with "…"."""
    if len(text) <= width:
        return text
    cut = text[:width - 1]
    space = cut.rfind(" ")
    if space >= width // 2:  # at a word, unless that loses half the room
        cut = cut[:space]
    return cut.rstrip(" ,;:") + "…"


def _shared_words(text: str, other: str) -> int:
    """How many leading characters ``text`` shares with ``other``, up to a word's end."""
    n = 0
    for a, b in zip(text, other):
        if a != b:
            break
        n += 1
    if n == len(text) or n == len(other) or (text[n:n + 1] == " " and other[n:n + 1] == " "):
        return n
    return max(text.rfind(" ", 0, n), 0)


def shorten(text: str, width: int, others=()) -> str:
    """``text`` in ``width`` characters, cut at a word with "…"; where its beginning is that of one of
    ``others`` (two variants of one scenario) for longer than the cut keeps, the shared middle gives way
    to "…" so that what tells them apart shows: "Classical VSC of paper 004 … under a band-limited…"."""
    if len(text) <= width:
        return text
    shared = max((_shared_words(text, other) for other in others if other != text), default=0)
    if shared < width - 20:  # the difference shows in the cut anyway
        return _cut(text, width)
    head = text[:width * 2 // 5]
    head = head[:head.rfind(" ")] if " " in head else head
    return _cut(f"{head.rstrip(' ,;:')} … {text[shared:].lstrip(' ,;:')}", width)


def _bundled_scenarios():
    """Every bundled scenario, validated once for both the scenarios and the papers (each is read in full)."""
    from ..api import scenarios_folder
    from ..scenario import load_scenario

    folder = scenarios_folder()
    return [load_scenario(folder / f"{name}.yaml") for name in bundled.names("scenarios")]


def rows(kind: str, scenarios=None) -> list[tuple[str, str]]:
    """``(name, one-line description)`` of every thing of a kind (``scenarios``: the bundled ones, loaded)."""
    from .. import plants
    from ..registry import CONTROLLERS, DISTURBANCES, METRICS, PLANTS, REFERENCES, SIGNALS
    from ..scenario.builtins import load_builtins

    load_builtins()  # the registries' built-in entries (the command line has loaded them; Python may not have)
    if kind in ("scenarios", "papers") and scenarios is None:
        scenarios = _bundled_scenarios()
    if kind == "scenarios":
        return [(loaded.name, _first_line(loaded.config.description)) for loaded in scenarios]
    if kind == "ladders":
        from ..ladder import bundled_ladders, load_ladder

        return [(name, _first_line(load_ladder(name)[0].description)) for name in bundled_ladders()]
    if kind == "models":
        return [(name, _first_line(PLANTS[name].__doc__) if name in PLANTS else "") for name in plants.bundled_models()]
    if kind == "papers":
        from ..reproduce import group_papers

        return [(paper_id, f"{members[0].config.paper.title} ({', '.join(s.name for s in members)})")
                for paper_id, members in group_papers(scenarios).items()]
    registry = {"controllers": CONTROLLERS, "disturbances": DISTURBANCES, "references": REFERENCES,
                "signals": SIGNALS, "metrics": METRICS}[kind]
    described = []
    for entry in registry.entries():
        if kind == "metrics":
            description = f"{entry.value.kind} metric: {entry.value.label}"
        else:
            doc = " ".join((getattr(entry.value, "__doc__", "") or "").split())
            # A label that is the docstring's first line (a kind's default) reads better as its first paragraph.
            whole = entry.label == entry.name or doc.startswith(" ".join(entry.label.split()))
            description = getattr(entry.value, "__doc__", "") if whole else entry.label
        described.append((entry.name, _first_line(description)))
    return described


def command_list(args) -> int:
    from rich.table import Table

    console = _console()
    kinds = [args.kind] if args.kind else KINDS
    scenarios = _bundled_scenarios() if {"scenarios", "papers"} & set(kinds) else None
    for kind in kinds:
        found = rows(kind, scenarios)
        name_width = max((len(name) for name, _ in found), default=1)
        room = max(console.width - name_width - 1, 30)  # the descriptions' column: what the console leaves
        descriptions = [description for _, description in found]
        table = Table(title=kind, title_justify="left", show_header=False, box=None, pad_edge=False)
        table.add_column("name", no_wrap=True, min_width=name_width)
        table.add_column("description", no_wrap=True, overflow="ellipsis")
        for name, description in found:
            table.add_row(name, shorten(description, room, descriptions))
        console.print(table, markup=False)
    return EXIT_OK
