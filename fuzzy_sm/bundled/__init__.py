"""Where the bundled models, scenarios and sweeps are, however the package is installed.

The repository keeps them at its top: ``models/``, ``scenarios/`` (with the tuning
spaces in ``scenarios/tuning/``), ``sweeps/`` and the published results of the
sweeps, ``docs/sweeps/``. A wheel carries the same
folders as ``fuzzy_sm/bundled/<folder>`` (``pyproject.toml`` maps each one,
``[tool.setuptools.package-dir]``), side by side as in the repository, so the
relative references inside the files (``../sweeps/...`` in a scenario,
``../scenarios/...`` in a sweep) hold in both. This module is the one place that
knows where they are (docs/quickstart.md, "Installing"):

* an installed wheel (``pip install .``, or the wheel itself):
  ``importlib.resources.files("fuzzy_sm.bundled") / "models"``;
* a source checkout (``PYTHONPATH``, or ``pip install -e .``, whose ``fuzzy_sm`` is
  the checkout's own folder, where nothing is copied): the repository's folders.

The package must be installed as files (pip always unpacks a wheel): MuJoCo reads
a model from a path, so a zipped install is not supported.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from ..errors import InputError

#: What a bundled name of each kind is the stem of.
SUFFIXES = {"models": ".xml", "scenarios": ".yaml", "sweeps": ".yaml", "ladders": ".yaml"}
#: The folder of a kind where it is not the kind's own name: the robustness ladders sit beside the scenarios.
FOLDERS = {"ladders": "scenarios/ladders"}


class NotBundled(InputError):
    """A bare name that is neither a file here nor a bundled file: ``NAME: message`` listing the bundled names."""

    def __init__(self, shown: str, message: str):
        self.shown, self.message = shown, message
        super().__init__(f"{shown}: {message}")


def source_checkout() -> Path | None:
    """The repository's root when the package runs from a source checkout, else ``None`` (an installed wheel)."""
    root = Path(__file__).resolve().parents[2]
    return root if (root / "pyproject.toml").is_file() and (root / "models").is_dir() else None


def folder(name: str) -> Path:
    """The bundled folder ``name`` (``models``, ``scenarios``, ``scenarios/ladders``, ``sweeps`` or ``docs/sweeps``).

    The wheel's copy when there is one, else the source checkout's; when neither
    exists (a broken install) the place the wheel should have it, so that a
    message says where nothing was found.
    """
    packaged = resources.files(__name__).joinpath(name)
    if isinstance(packaged, Path) and packaged.is_dir():
        return packaged
    root = source_checkout()
    if root is not None and (root / name).is_dir():
        return root / name
    return Path(str(packaged))


def names(kind: str) -> list[str]:
    """The bundled names of a kind (``models``, ``scenarios``, ``sweeps`` or ``ladders``), sorted: the files' stems."""
    return sorted(p.stem for p in folder(FOLDERS.get(kind, kind)).glob(f"*{SUFFIXES[kind]}"))


def is_bare_name(reference: str | os.PathLike) -> bool:
    """A name, not a path: no folder and no ``.yaml``/``.yml``/``.xml`` suffix (``cartpole_hfsmc``)."""
    text = os.fspath(reference)
    return bool(text) and "/" not in text and "\\" not in text and "\0" not in text \
        and not text.endswith((".yaml", ".yml", ".xml"))


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except (OSError, ValueError):  # a name too long to look up: no such file
        return False


def resolve(reference: str | os.PathLike, kinds: tuple[str, ...] = ("scenarios",)) -> Path:
    """The file a command names: a path that exists, else the bundled file of that name.

    Parameters
    ----------
    reference : str or path-like
        What the user typed: a path, or a bundled name (``cartpole_hfsmc``).
    kinds : tuple of str
        Where a bare name is looked up, in order (``scenarios``, ``sweeps``).

    Returns
    -------
    pathlib.Path
        The existing file, the bundled file, or for anything else the path as given
        (its reader says what is wrong with it: not found, not a scenario).

    Raises
    ------
    NotBundled
        An :class:`~fuzzy_sm.errors.InputError`: a bare name that is neither a file
        here nor bundled; one line listing the bundled names.
    """
    path = Path(reference)
    if not is_bare_name(reference) or _is_file(path):
        return path
    for kind in kinds:
        candidate = folder(FOLDERS.get(kind, kind)) / f"{path.name}{SUFFIXES[kind]}"
        if _is_file(candidate):
            return candidate
    text = os.fspath(reference)
    shown = text if text.isprintable() else repr(text)  # a newline or NUL stays visible: one line
    shown = shown if len(shown) <= 80 else f"{shown[:80]}... ({len(shown)} characters)"
    def listed(kind: str) -> str:
        found = ", ".join(names(kind)) or f"none, {folder(FOLDERS.get(kind, kind))} is missing"
        return found if len(kinds) == 1 else f"{kind} {found}"

    wanted = " or ".join(kind[:-1] for kind in kinds)
    raise NotBundled(shown, f"no bundled {wanted} of that name, and no such file; expected one of: "
                            f"{'; '.join(listed(kind) for kind in kinds)} (or the path of a file)")


__all__ = ["FOLDERS", "SUFFIXES", "NotBundled", "folder", "is_bare_name", "names", "resolve", "source_checkout"]
