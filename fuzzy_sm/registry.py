"""One registry per concept: the names a scenario may use, and what each name means.

The module that defines a thing registers it, beside its definition::

    from fuzzy_sm.registry import CONTROLLERS
    CONTROLLERS.register("hfsmc", HierarchicalFuzzySMC, label="hierarchical fuzzy SMC (paper 001)")

Scenario kinds (``DISTURBANCES``, ``REFERENCES``, ``SIGNALS``) register a pydantic
config class, whose ``type`` field takes the name, with its builder in
``details["build"]`` (:func:`register_disturbance` and its siblings check both); the
scenario schema is made from these registries, so a plugin's kind validates like a
built-in one (:mod:`fuzzy_sm.scenario.schema`).

Everything that needs the list of things (the scenario schema's checks, the
command line's messages, ``compare``'s tables, ``sweep``'s metric columns) reads
the registry, so adding a thing is one module and one registration. Users add
theirs the same way, from a plugin (:mod:`fuzzy_sm.plugins`): a file passed with
``--plugin``, or a package installed with a ``fuzzy_sm.plugins`` entry point. A
scenario file itself never names importable code.

A :class:`Registry` reads like a mapping from name to the registered object
(``"hfsmc" in CONTROLLERS``, ``CONTROLLERS["hfsmc"]``, ``sorted(CONTROLLERS)``), in
the order of registration.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from .errors import InputError

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class Entry:
    """A registered thing: its name, the object, a human label and the module that registered it."""

    name: str
    value: Any
    label: str
    module: str
    details: Mapping[str, Any]


class RegistryError(InputError):
    """An invalid registration (a bad name, or a name taken by something else)."""


class Registry(Mapping):
    """Names of one concept (``concept`` is how messages call them: "controller type")."""

    def __init__(self, concept: str):
        self.concept = concept
        self._entries: dict[str, Entry] = {}
        #: Counts the changes (a registration, a removal): what is built from the registry is cached on it.
        self.version = 0

    def register(self, name: str, value: Any, *, label: str = "", replace: bool = False, **details) -> Any:
        """Register ``value`` under ``name`` and return it (usable as a decorator's last step).

        ``details`` are concept-specific fields (a metric's kind, its table label).
        Registering the same object twice is harmless; another object under a taken
        name needs ``replace=True``.
        """
        if not isinstance(name, str) or not _NAME.match(name):
            raise RegistryError(f"a {self.concept} name must be a Python-like identifier, got {name!r}")
        old = self._entries.get(name)
        if old is not None and old.value is not value and not replace:
            raise RegistryError(f"{self.concept} {name!r} is already registered by {old.module}; "
                                "pass replace=True to replace it")
        module = getattr(value, "__module__", None) or "?"
        self._entries[name] = Entry(name, value, label or getattr(value, "title", "") or name, module, dict(details))
        self.version += 1
        return value

    def unregister(self, name: str) -> None:
        if self._entries.pop(name, None) is not None:
            self.version += 1

    def entry(self, name: str) -> Entry:
        try:
            return self._entries[name]
        except (KeyError, TypeError):  # an unhashable name from a hostile file is just unknown
            raise KeyError(name) from None

    def entries(self) -> list[Entry]:
        return list(self._entries.values())

    def unknown(self, name: Any) -> str:
        """The message for a name that is not registered: what is, and how to add one."""
        shown = repr(name) if len(repr(name)) <= 80 else repr(name)[:80] + "..."
        return (f"unknown {self.concept} {shown}; expected one of: {', '.join(sorted(self._entries))} "
                f"(a plugin adds more: --plugin FILE)")

    def __getitem__(self, name: str) -> Any:
        return self.entry(name).value

    def __contains__(self, name: object) -> bool:
        try:
            return name in self._entries
        except TypeError:
            return False

    def __iter__(self) -> Iterator[str]:
        return iter(list(self._entries))

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"<Registry of {len(self)} {self.concept}s: {', '.join(self._entries)}>"


def register_controller(controller: type, name: str | None = None, *, replace: bool = False) -> type:
    """Make a controller class usable as ``controller.type`` in scenarios (and return it).

    ``controller`` subclasses :class:`fuzzy_sm.control.Controller` (its docstring is the
    contract) and has a pydantic ``Config`` whose ``type`` field takes ``name``
    (default: the class name in lower case). See ``docs/examples/my_controller.py``.
    """
    missing = [a for a in ("Config", "from_config", "reset", "compute") if not hasattr(controller, a)]
    if missing:
        raise RegistryError(f"{getattr(controller, '__name__', controller)!r} is not a controller: it has no "
                            f"{', '.join(missing)} (subclass fuzzy_sm.control.Controller)")
    if "type" not in getattr(controller.Config, "model_fields", {}):
        raise RegistryError(f"{controller.__name__}.Config needs a field `type` (the name scenarios give)")
    return CONTROLLERS.register(name or controller.__name__.lower(), controller, replace=replace)


def _register_kind(registry: "Registry", config: type, build, name: str | None, label: str, replace: bool,
                   **details) -> type:
    """Register a scenario kind: ``config`` (a pydantic model whose ``type`` field is ``Literal[name]``) and ``build``."""
    field = getattr(config, "model_fields", {}).get("type")
    if field is None:
        raise RegistryError(f"{getattr(config, '__name__', config)!r} is not a {registry.concept} config: it needs a "
                            "pydantic field `type: Literal[NAME]` (the name scenarios give)")
    if not callable(build):
        raise RegistryError(f"the builder of {registry.concept} {name or config.__name__!r} is not callable")
    if name is None:
        choices = getattr(field.annotation, "__args__", ())
        if len(choices) != 1 or not isinstance(choices[0], str):
            raise RegistryError(f"{config.__name__}.type is not a Literal of one name: pass name=")
        name = choices[0]
    return registry.register(name, config, label=label or (config.__doc__ or "").strip().split("\n")[0],
                             replace=replace, build=build, **details)


def register_disturbance(config: type, build, name: str | None = None, *, label: str = "",
                         replace: bool = False) -> type:
    """Make a disturbance kind usable as ``disturbances[i].type`` in scenarios (and return ``config``).

    ``config`` is a pydantic model (subclass :class:`fuzzy_sm.schema.Strict`) whose ``type``
    field is ``Literal[name]``; ``build(spec, context, where, index)`` returns the runtime
    disturbance (see :class:`fuzzy_sm.scenario.BuildContext` and ``docs/examples/my_disturbance.py``).
    """
    return _register_kind(DISTURBANCES, config, build, name, label, replace)


def register_reference(config: type, build, name: str | None = None, *, label: str = "",
                       replace: bool = False) -> type:
    """Make a reference kind usable as ``reference.<output>.type``; ``build(spec, context, where)`` returns a trajectory."""
    return _register_kind(REFERENCES, config, build, name, label, replace)


def register_signal(config: type, build, name: str | None = None, *, label: str = "", random: bool = True,
                    replace: bool = False) -> type:
    """Make a signal kind usable as ``{type: name, ...}`` wherever a signal goes; ``build(spec, seed, context, where)``
    returns the signal (``seed`` is its own :class:`numpy.random.SeedSequence`)."""
    return _register_kind(SIGNALS, config, build, name, label, replace, random=random)


#: ``controller.type`` -> a :class:`~fuzzy_sm.control.base.Controller` subclass.
CONTROLLERS = Registry("controller type")
#: Metric name -> a :class:`~fuzzy_sm.metrics.Metric` (of the tracked outputs or of the control).
METRICS = Registry("metric")
#: A model's ``<mujoco model="...">`` name -> the :class:`~fuzzy_sm.plants.base.Plant` subclass that realises it.
PLANTS = Registry("plant model")


def register_plant(plant: type, *, replace: bool = False) -> type:
    """Make an analytic plant class the model of MJCF files named ``plant.model_name`` (and return it)."""
    name = getattr(plant, "model_name", None)
    if not isinstance(name, str) or not hasattr(plant, "from_model"):
        raise RegistryError(f"{getattr(plant, '__name__', plant)!r} is not a plant: it needs a `model_name` "
                            "and `from_model` (subclass fuzzy_sm.plants.Plant)")
    return PLANTS.register(name, plant, label=getattr(plant, "__doc__", "") and plant.__doc__.strip().splitlines()[0],
                           replace=replace)


#: Plant family name -> ``identify(model) -> Plant``, which raises ``ModelStructureError(reason)`` for a model
#: of another structure (:mod:`fuzzy_sm.plants.families`, docs/models/families.md).
FAMILIES = Registry("plant family")


def register_family(name: str, identify, *, label: str = "", replace: bool = False):
    """Make ``identify(model) -> Plant`` a plant family, asked for models no named plant realises (and return it).

    ``identify`` reads the compiled model's structure and returns the analytic plant, or raises
    :class:`~fuzzy_sm.plants.base.ModelStructureError` with a one-line reason (what it found, what it needs).
    """
    if not callable(identify):
        raise RegistryError(f"the plant family {name!r} needs a callable identify(model) -> Plant")
    return FAMILIES.register(name, identify, label=label, replace=replace)


#: ``disturbances[i].type`` -> its pydantic config class; ``details["build"]`` makes the runtime disturbance.
DISTURBANCES = Registry("disturbance type")
#: ``reference.<output>.type`` -> its pydantic config class; ``details["build"]`` makes the trajectory.
REFERENCES = Registry("reference type")
#: A signal's ``type`` -> its pydantic config class; ``details["build"]`` makes the signal
#: (a plain expression string is a signal too, and needs no registration).
SIGNALS = Registry("signal type")

__all__ = ["CONTROLLERS", "DISTURBANCES", "FAMILIES", "METRICS", "PLANTS", "REFERENCES", "SIGNALS", "Entry", "Registry",
           "RegistryError", "register_controller", "register_disturbance", "register_family", "register_plant", "register_reference",
           "register_signal"]
