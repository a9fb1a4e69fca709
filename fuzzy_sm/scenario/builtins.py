"""The built-in registrations, made at once: every module that registers a built-in thing, imported.

The registries (:mod:`fuzzy_sm.registry`) are filled by the modules that define the
things, when those are imported; ``import fuzzy_sm`` imports none of them (it is
lazy: docs/performance.md, "Import time"). What reads or extends a registry from
outside those modules calls :func:`load_builtins` first: ``fuzzy_sm.register_*``
and ``fuzzy_sm.load_plugin`` (so that a plugin's name that clashes with a built-in
one is refused at once), ``fuzzy-sm`` before it loads plugins, ``fuzzy-sm list``.
"""

from __future__ import annotations


def load_builtins() -> None:
    """Import every module that registers built-in controllers, plants, families, metrics and scenario kinds."""
    from .. import control, metrics, plants  # noqa: F401 -- controllers, metrics, plant models
    from ..plants import families  # noqa: F401 -- plant families
    from . import disturbances, references, signals  # noqa: F401 -- the scenario kinds


__all__ = ["load_builtins"]
