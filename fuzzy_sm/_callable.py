"""Modules that are also functions: ``fuzzy_sm.compare([a, b])`` beside ``import fuzzy_sm.compare``.

``fuzzy_sm.compare``, ``fuzzy_sm.sweep``, ``fuzzy_sm.tune`` and ``fuzzy_sm.ladder`` are the
modules of those commands (the CLI and the tests import them: ``import fuzzy_sm.sweep as
sweeps``), and the Python API wants them callable (``fuzzy_sm.compare([a, b])``). A function
bound on the package would be replaced by the module as soon as the module is imported, or
would hide it. So each of those modules calls :func:`make_callable` at its end: it is callable
however it was first imported, and ``import fuzzy_sm`` imports none of them.

The function a call runs is named by a string (``"fuzzy_sm.api:compare"``) and imported at
the first call: the API (the front layer, tests/test_layers.py) calls down into these
modules, so they do not import it themselves.
"""

from __future__ import annotations

import sys
import types
from importlib import import_module


class CallableModule(types.ModuleType):
    """A module whose call is the function named by its ``__call_target__`` (``"module:function"``)."""

    def __call__(self, *args, **kwargs):
        module, _, name = self.__dict__["__call_target__"].partition(":")
        return getattr(import_module(module), name)(*args, **kwargs)


def make_callable(module_name: str, target: str) -> None:
    """Make the module ``module_name`` (already in :data:`sys.modules`) call ``target`` when called."""
    module = sys.modules[module_name]
    module.__call_target__ = target
    module.__class__ = CallableModule


__all__ = ["CallableModule", "make_callable"]
