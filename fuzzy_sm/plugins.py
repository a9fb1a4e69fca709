"""Plugins: your own controllers, metrics, disturbances and more, registered without editing fuzzy_sm.

A plugin is ordinary Python that registers things when it is imported, with any
registration the package offers (see :mod:`fuzzy_sm.registry`): controllers
(:func:`fuzzy_sm.register_controller`), metrics (:func:`fuzzy_sm.register_metric`),
disturbance, reference and signal kinds (:func:`fuzzy_sm.register_disturbance`,
:func:`fuzzy_sm.register_reference`, :func:`fuzzy_sm.register_signal`), analytic plant
models (:func:`fuzzy_sm.register_plant`) and plant families
(:func:`fuzzy_sm.registry.register_family`). Examples: ``docs/examples/my_controller.py``
(a controller and a metric), ``docs/examples/my_disturbance.py`` (a disturbance kind).
A plugin is loaded as

* a file, ``fuzzy-sm run my.yaml --plugin my_controllers.py`` (or
  ``fuzzy_sm.load_plugin("my_controllers.py")`` in Python);
* an importable module, ``--plugin my_package.controllers``;
* an installed package that declares an entry point in the ``fuzzy_sm.plugins``
  group (``[project.entry-points."fuzzy_sm.plugins"] mine = "my_package.plugin"``),
  loaded once per process, by the command line at start and by the Python API's
  first :func:`fuzzy_sm.load` (every API function loads through it), with this
  module's :func:`load_installed`. An entry point that names a function is called
  once, with no arguments.

A scenario file never names importable code: only a plugin you passed or
installed adds types, so YAML still cannot execute anything. A plugin that cannot
be loaded is one line (exit 2) naming it and the reason.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

from .errors import FuzzySmError, InputError

ENTRY_POINT_GROUP = "fuzzy_sm.plugins"

#: Plugins loaded in this process, in order, as they were named (worker processes load the same).
_loaded: list[str] = []
_installed_done = False


def load_plugin(spec: str | Path) -> ModuleType:
    """Import a plugin from a ``.py`` file or a module name; loading one twice is harmless.

    Raises :class:`~fuzzy_sm.errors.InputError` when the file is missing or the
    plugin raises while it is imported.
    """
    text = str(spec)
    path = Path(text)
    as_file = text.endswith(".py") or "/" in text or "\\" in text
    try:
        key = str(path.resolve()) if as_file else text
    except (OSError, RuntimeError, ValueError) as err:  # a name too long, a symlink loop, a NUL
        raise InputError(f"{text!r}: --plugin: cannot look up the file: {err}") from None
    if key in _loaded and _module_name(key, as_file) in sys.modules:
        return sys.modules[_module_name(key, as_file)]
    if as_file:
        module = _load_file(text, path, _module_name(key, True))
    else:
        module = _import(text)
    if key not in _loaded:
        _loaded.append(key)
    return module


def _module_name(key: str, as_file: bool) -> str:
    return "fuzzy_sm_plugin_" + hashlib.sha256(key.encode()).hexdigest()[:12] if as_file else key


def _load_file(text: str, path: Path, name: str) -> ModuleType:
    try:
        found = path.is_file()
    except OSError as err:
        raise InputError(f"{text}: --plugin: {err.strerror or err}") from None
    if not found:
        raise InputError(f"{text}: --plugin: file not found")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except FuzzySmError:
        sys.modules.pop(name, None)
        raise
    except BaseException as err:  # a plugin is user code: whatever it raises is said in one line
        sys.modules.pop(name, None)
        if isinstance(err, KeyboardInterrupt):
            raise
        raise InputError(f"{text}: --plugin: loading it failed: {type(err).__name__}: {_one_line(err)}") from None
    return module


def _import(text: str) -> ModuleType:
    try:
        return importlib.import_module(text)
    except FuzzySmError:
        raise
    except ImportError as err:
        raise InputError(f"{text}: --plugin: neither a .py file nor a module Python can import ({_one_line(err)})") from None
    except Exception as err:  # noqa: BLE001 -- user code
        raise InputError(f"{text}: --plugin: loading it failed: {type(err).__name__}: {_one_line(err)}") from None


def load_installed() -> list[str]:
    """Load every plugin installed under the ``fuzzy_sm.plugins`` entry-point group (once per process)."""
    global _installed_done
    if _installed_done:
        return []
    _installed_done = True
    from importlib.metadata import entry_points

    names = []
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        try:
            loaded = entry.load()
            if callable(loaded) and not isinstance(loaded, ModuleType):
                loaded()
        except FuzzySmError:
            raise
        except Exception as err:  # noqa: BLE001 -- user code
            raise InputError(f"entry point {entry.name} ({entry.value}) of {ENTRY_POINT_GROUP}: loading it failed: "
                             f"{type(err).__name__}: {_one_line(err)}") from None
        names.append(entry.name)
    return names


def loaded() -> tuple[str, ...]:
    """The plugins loaded in this process (files by absolute path), for worker processes to load too."""
    return tuple(_loaded)


def load_all(specs) -> None:
    """Load installed plugins and then ``specs`` (what a worker process does with :func:`loaded`)."""
    load_installed()
    for spec in specs:
        load_plugin(spec)


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split())[:300]


__all__ = ["ENTRY_POINT_GROUP", "load_all", "load_installed", "load_plugin", "loaded"]
