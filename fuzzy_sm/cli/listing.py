"""``fuzzy-sm list`` and ``fuzzy-sm --version``: what this installation has, read from the registries."""

from __future__ import annotations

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


def _first_line(text: str | None) -> str:
    return " ".join((text or "").strip().split("\n\n")[0].split())[:110]


def rows(kind: str) -> list[tuple[str, str]]:
    """``(name, one-line description)`` of every thing of a kind."""
    from .. import plants
    from ..scenario.builtins import load_builtins

    load_builtins()  # the registries' built-in entries (the command line has loaded them; Python may not have)
    from ..api import bundled_scenarios, load
    from ..registry import CONTROLLERS, DISTURBANCES, METRICS, PLANTS, REFERENCES, SIGNALS

    if kind == "scenarios":
        return [(name, _first_line(load(name).config.description)) for name in bundled_scenarios()]
    if kind == "ladders":
        from ..ladder import bundled_ladders, load_ladder

        return [(name, _first_line(load_ladder(name)[0].description)) for name in bundled_ladders()]
    if kind == "models":
        return [(name, _first_line(PLANTS[name].__doc__) if name in PLANTS else "") for name in plants.bundled_models()]
    if kind == "papers":
        from ..api import scenarios_folder
        from ..reproduce import bundled_papers

        return [(paper_id, f"{members[0].config.paper.title} ({', '.join(s.name for s in members)})")
                for paper_id, members in bundled_papers(scenarios_folder()).items()]
    registry = {"controllers": CONTROLLERS, "disturbances": DISTURBANCES, "references": REFERENCES,
                "signals": SIGNALS, "metrics": METRICS}[kind]
    described = []
    for entry in registry.entries():
        if kind == "metrics":
            description = f"{entry.value.kind} metric: {entry.value.label}"
        else:
            description = entry.label if entry.label != entry.name else _first_line(getattr(entry.value, "__doc__", ""))
        described.append((entry.name, description))
    return described


def command_list(args) -> int:
    from rich.table import Table

    console = _console()
    for kind in [args.kind] if args.kind else KINDS:
        found = rows(kind)
        table = Table(title=kind, title_justify="left", show_header=False, box=None, pad_edge=False)
        table.add_column("name", no_wrap=True, min_width=max((len(name) for name, _ in found), default=1))
        table.add_column("description", no_wrap=True, overflow="ellipsis")
        for name, description in found:
            table.add_row(name, description)
        console.print(table, markup=False)
    return EXIT_OK
