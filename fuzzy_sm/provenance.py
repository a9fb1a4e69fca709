"""What a run's results depend on, so that finished runs can be reused and stale ones are not.

A run folder is *finished* when its ``run.json`` holds the fingerprint of the run
that wrote it: the scenario text, the seed, the files the scenario reads (the MJCF
model, other scenarios whose runs size its noise), and the code version (a hash of
every source file of the package and of the bundled models, with the MuJoCo and
numpy versions). Any change to any of them makes the folder stale.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

import mujoco
import numpy as np

from . import bundled
from ._version import __version__

PACKAGE = Path(__file__).resolve().parent


@functools.cache
def code_version() -> str:
    digest = hashlib.sha256()
    digest.update(f"{__version__} mujoco {mujoco.__version__} numpy {np.__version__}".encode())
    # Named as in the repository (fuzzy_sm/..., models/...), so that a wheel and a source checkout of the
    # same code have the same version wherever their bundled models are (fuzzy_sm.bundled).
    files = [(p.relative_to(PACKAGE.parent).as_posix(), p) for p in sorted(PACKAGE.rglob("*.py"))]
    files += [(f"models/{p.name}", p) for p in sorted(bundled.folder("models").glob("*.xml"))]
    for name, path in files:
        digest.update(name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


#: The packages whose versions a run's numbers depend on, as ``run.json`` names them (docs/dependencies.md).
VERSIONED = ("mujoco", "numpy", "numba", "dm-control", "control")


@functools.cache
def versions() -> dict[str, str | None]:
    """The installed versions of Python and of :data:`VERSIONED` (``None``: not installed), for ``run.json``."""
    import platform

    from ._versions import installed

    return {"fuzzy_sm": __version__, "python": platform.python_version(), **{name: installed(name) for name in VERSIONED}}


def fingerprint(text: str, seed: int, files: list[Path]) -> str:
    digest = hashlib.sha256(text.encode())
    digest.update(f"seed {seed}".encode())
    for path in sorted(set(files)):
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def read_stamp(folder: Path) -> dict | None:
    """``run.json`` of ``folder`` as a mapping; ``None`` if it is missing, unreadable, not JSON or not an object."""
    try:
        stamp = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError, RecursionError):
        return None
    return stamp if isinstance(stamp, dict) else None


def recorded_engine(stamp: dict | None) -> dict | None:
    """The path a folder's run took, ``{"path": "compiled" | "interpreted", "reason": ...}``, from its ``run.json``
    (:func:`read_stamp`); ``None`` for a ``run.json`` written before runs recorded it, or a malformed entry."""
    engine = stamp.get("engine") if isinstance(stamp, dict) else None
    if isinstance(engine, dict) and engine.get("path") in ("compiled", "interpreted"):
        reason = engine.get("reason")
        return {"path": engine["path"], "reason": reason if isinstance(reason, str) else None}
    return None
