"""Analytic plants, one module per system, and the bundled MJCF models they realise.

The analytic plant of a model is chosen by the model's ``<mujoco model="...">``
name, so ``fuzzy-sm validate my_edited_cartpole.xml`` checks an edited copy
against the same equations. A model that no named plant realises (a foreign file,
or an edit beyond what the named plant allows) is identified by its structure
instead, by the plant families (:mod:`fuzzy_sm.plants.families`, docs/models/families.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import mujoco

from .. import bundled
from ..registry import PLANTS  # filled by the plant modules below as they are imported
from .base import ModelStructureError, Parameter, Plant, model_name
from .cartpole import CartPole
from .continuum import Continuum3
from .double_pendulum import DoublePendulumCart
from .families import identify as identify_family
from .sources import ModelNotFoundError, ModelOrigin, model_files, package_model, package_models
from .two_link_arm import TwoLinkArm

#: The bundled MJCF files (``models/`` of the repository, carried by the wheel: :mod:`fuzzy_sm.bundled`).
MODELS_DIR = bundled.folder("models")


def bundled_models() -> list[str]:
    return bundled.names("models")


def locate_model(reference: str | Mapping[str, str], relative_to: Path | None = None) -> Path:
    """Resolve a model reference: a bundled model name (``cartpole``), a path to an MJCF file,
    or a package's model (``{"dm_control": "cartpole"}``, :func:`~fuzzy_sm.plants.sources.package_model`).

    Relative paths are tried against ``relative_to`` (the scenario's folder), then
    the current directory. A reference the file system cannot even look up (a
    name too long, ``~nobody/...``) raises :class:`ModelNotFoundError` with the reason.
    """
    if isinstance(reference, Mapping):
        return model_origin(reference).path
    shown = reference if reference.isprintable() else repr(reference)  # a NUL or newline stays visible, one line
    shown = shown if len(shown) <= 80 else f"{shown[:80]}... ({len(shown)} characters)"
    if not reference.endswith(".xml") and "/" not in reference:
        path = MODELS_DIR / f"{reference}.xml"
        if _is_file(path, shown):
            return path
        raise ModelNotFoundError(f"no bundled model {shown!r} "
                                 f"(bundled: {', '.join(bundled_models()) or f'none in {MODELS_DIR}'})")
    try:
        path = Path(reference).expanduser()
    except RuntimeError as err:  # ~user of an unknown user
        raise ModelNotFoundError(f"{shown}: {err}") from None
    candidates = [path] if path.is_absolute() else [p / path for p in (relative_to, Path.cwd()) if p is not None]
    for candidate in candidates:
        if _is_file(candidate, shown):
            return candidate.resolve()
    raise ModelNotFoundError(f"MJCF file not found: {shown}")


def model_origin(reference: str | Mapping[str, str]) -> ModelOrigin | None:
    """The package a model reference reads its file from (``None`` for a bundled name or a path)."""
    if not isinstance(reference, Mapping):
        return None
    (package, name), = reference.items()
    return package_model(package, name)


def _is_file(path: Path, shown: str) -> bool:
    """``path.is_file()``, with the OS's reason (a file name too long) as a :class:`ModelNotFoundError`."""
    try:
        return path.is_file()
    except OSError as err:
        raise ModelNotFoundError(f"{shown}: {err.strerror or err}") from None


def plant_class(model: mujoco.MjModel) -> type[Plant]:
    """The class of :func:`analytic_plant`'s plant (its ``from_model`` builds it again, after parameter edits)."""
    return type(analytic_plant(model))


def analytic_plant(model: mujoco.MjModel) -> Plant:
    """The named plant of the model's ``<mujoco model=...>`` name if it realises the model, else the plant of
    the first family that identifies the model's structure; else ModelStructureError with both reasons."""
    name = model_name(model)
    named = None
    if name in PLANTS:
        try:
            return PLANTS[name].from_model(model)
        except ModelStructureError as err:
            named = f"not the {name!r} plant ({' '.join(str(err).split())})"
    try:
        return identify_family(model)
    except ModelStructureError as err:
        named = named or f"no plant is named {name!r} (named: {', '.join(sorted(PLANTS))}; --plugin FILE adds more)"
        raise ModelStructureError(f"{err}; {named}") from None


def load(reference: str, relative_to: Path | None = None, parameters: dict[str, float] | None = None):
    """Compile a model, apply named parameter overrides, and build its analytic plant.

    Returns ``(model, plant, path)``.
    """
    path = locate_model(reference, relative_to)
    model = mujoco.MjModel.from_xml_path(str(path))
    plant = analytic_plant(model)
    if parameters:
        apply_parameters(model, type(plant), parameters)
        plant = type(plant).from_model(model)
    return model, plant, path


def apply_parameters(model: mujoco.MjModel, cls: type[Plant], parameters: dict[str, float]) -> None:
    for name, value in parameters.items():
        if name not in cls.parameters:
            raise KeyError(name)
        spec = cls.parameters[name]
        problem = spec.problem(value)
        if problem is not None:
            raise ValueError(f"{name}: {problem}")
        spec.set(model, float(value))


__all__ = [
    "CartPole",
    "Continuum3",
    "DoublePendulumCart",
    "TwoLinkArm",
    "MODELS_DIR",
    "ModelNotFoundError",
    "ModelOrigin",
    "ModelStructureError",
    "PLANTS",
    "Parameter",
    "Plant",
    "analytic_plant",
    "apply_parameters",
    "bundled_models",
    "load",
    "locate_model",
    "model_files",
    "model_name",
    "model_origin",
    "package_models",
    "plant_class",
]
