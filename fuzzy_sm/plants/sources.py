"""Where a model's MJCF comes from: a bundled name, a path, or a model shipped by an installed package.

A scenario names a package's model as ``plant: {model: {dm_control: cartpole}}`` or
``{model: {gymnasium: inverted_double_pendulum}}`` (docs/scenarios.md, "Models from installed packages").
The file is read by path from the installed package, never copied, so that its
``<include>`` files (dm_control's ``./common/*.xml``) resolve beside it, and no module
of the package is imported to find it (Gymnasium's environments import rendering
libraries; only the package's folder is looked up). :class:`ModelOrigin` says which
package and version a run's model came from, for ``metrics.json`` and ``run.json``.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path


class ModelNotFoundError(FileNotFoundError):
    """A model reference that names no file: one line saying what was looked for and what exists."""


@dataclass(frozen=True)
class Package:
    """An installed package whose MJCF models a scenario may name."""

    #: The import name (the key of the scenario's mapping) and the distribution name (for its version).
    module: str
    distribution: str
    #: The folder of the package that holds its models.
    folder: str
    #: The optional extra of fuzzy-sm that installs it, or ``None`` for a dependency.
    extra: str | None = None

    @property
    def install(self) -> str:
        """How to get the package, said when it is missing: within the range fuzzy_sm declares (docs/dependencies.md)."""
        from .._versions import install_hint

        if self.extra:
            return f"pip install 'fuzzy-sm[{self.extra}]' (an optional extra)"
        return install_hint(self.distribution, "a dependency of fuzzy-sm")


#: The packages a scenario may name models of, by the key it uses.
PACKAGES = {
    "dm_control": Package("dm_control", "dm-control", "suite"),
    "gymnasium": Package("gymnasium", "gymnasium", "envs/mujoco/assets", extra="gymnasium"),
}


@dataclass(frozen=True)
class ModelOrigin:
    """The package a model was read from: its key, version, the model's name and file inside it."""

    package: str
    version: str
    name: str
    path: Path

    def as_dict(self) -> dict:
        """What ``metrics.json`` and ``run.json`` record (the file relative to the package: no machine's paths)."""
        root = package_folder(self.package)
        return {"package": self.package, "version": self.version, "name": self.name,
                "file": self.path.relative_to(root).as_posix() if root in self.path.parents else self.path.name}


def package_folder(package: str) -> Path:
    """The installed folder of ``package`` (a key of :data:`PACKAGES`), found without importing it.

    Raises :class:`ModelNotFoundError` naming what to install when it is missing.
    """
    spec = PACKAGES[package]
    try:
        found = importlib.util.find_spec(spec.module)
    except (ImportError, ValueError):
        found = None
    locations = list(found.submodule_search_locations or []) if found is not None else []
    if not locations:
        raise ModelNotFoundError(f"{package} is not installed; {spec.install}")
    return Path(locations[0])


def package_version(package: str) -> str:
    """The installed version of ``package`` (``unknown`` for a copy pip did not install)."""
    try:
        return importlib.metadata.version(PACKAGES[package].distribution)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def package_models(package: str) -> list[str]:
    """The names of the MJCF models ``package`` ships in its models folder, sorted."""
    folder = package_folder(package) / PACKAGES[package].folder
    return sorted(p.stem for p in folder.glob("*.xml"))


def package_model(package: str, name: str) -> ModelOrigin:
    """The model ``name`` of an installed ``package``: ``<package>/<folder>/<name>.xml``.

    Raises
    ------
    ModelNotFoundError
        The package is unknown or not installed (the message says what to install), or
        it has no such model (the message lists the models it has).
    """
    if package not in PACKAGES:
        raise ModelNotFoundError(f"no package {package!r} of models; expected one of: {', '.join(PACKAGES)}")
    folder = package_folder(package) / PACKAGES[package].folder
    plain = bool(name) and name.isprintable() and "/" not in name and "\\" not in name and name not in (".", "..")
    path = folder / f"{name}.xml"
    if not plain or not _is_file(path):
        shown = name if len(name) <= 80 else f"{name[:80]}... ({len(name)} characters)"
        version = package_version(package)
        raise ModelNotFoundError(f"{package} {version} has no model {shown!r} (it has: "
                                 f"{', '.join(package_models(package)) or f'none in {folder}'})")
    return ModelOrigin(package, package_version(package), name, path)


def _is_file(path: Path) -> bool:
    """Whether ``path`` is a file; a name the file system cannot look up (too long) is not one."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def model_files(path: Path) -> list[Path]:
    """The MJCF file ``path`` and every file it ``<include>``s, recursively (what a run's results depend on).

    Include paths are relative to the including file's folder, as MuJoCo resolves them;
    a file that cannot be read or parsed is listed as it is (MuJoCo reports its problem).
    """
    files, pending = [], [Path(path)]
    while pending:
        current = pending.pop()
        if current in files:
            continue
        files.append(current)
        try:
            tree = ElementTree.parse(current)
        except (OSError, ElementTree.ParseError):
            continue
        for include in tree.getroot().iter("include"):
            child = include.get("file")
            if child and (current.parent / child).is_file():
                pending.append((current.parent / child).resolve())
    return files


__all__ = ["PACKAGES", "ModelNotFoundError", "ModelOrigin", "Package", "model_files", "package_folder",
           "package_model", "package_models", "package_version"]
