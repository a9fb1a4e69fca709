"""Kernels written as source text by our generators, cached on disk and imported for numba.

A compiled disturbance set or reference is one numba function whose body depends on
the scenario's structure (which channels, which expressions, which plant kernels).
Its generator (:mod:`.disturbance_kernels`, :mod:`.references`) writes the function as
Python source from validated objects only (see :mod:`.expression_kernels` for why no
text of a scenario reaches it), and :class:`KernelSource` turns it into a module:

* the text's SHA-256 names the file, written once (atomically) into the cache
  folder: ``$FUZZY_SM_KERNEL_CACHE``, else ``$NUMBA_CACHE_DIR/fuzzy_sm``, else
  ``$XDG_CACHE_HOME/fuzzy_sm/kernels`` (``~/.cache``), else a folder in the
  temporary directory;
* the module is imported from that file and its function compiled with
  ``cache=True``, so that numba keeps the machine code beside it and a later process
  with the same structure loads it instead of compiling (docs/compiled_expressions.md,
  "Costs", gives both).

Numbers that may change between runs of one structure (gains, windows, seeds'
tables) are arguments, not literals, so that a sweep compiles once. The plant's
kernels are called through their importable names (``module.function``): a numba
function captured by a closure is not found again in numba's cache by a new process
(the captured dispatcher is keyed by a random id), one imported by name is. numba
does not notice when a function called from cached code changes, so the source
carries a digest of the files of every module it calls into: a new version of a
helper or a plant kernel gives a new file, compiled afresh.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import re
import sys
import tempfile
from pathlib import Path

from ..files import write_text

#: Bumped when the generators change what a given structure produces (old files are then unused).
GENERATION = 1
_LOADED: dict[str, object] = {}
_DIGESTS: dict[str, str] = {}
#: Modules every generated kernel depends on (compile options, helpers, MuJoCo's C bindings).
BASE_MODULES = ("fuzzy_sm.fuzzy.kernels", "fuzzy_sm.sim.expression_kernels", "fuzzy_sm.compiled")
_IMPORTED = re.compile(r"^\s*(?:import|from)\s+(fuzzy_sm[\w.]*)", re.MULTILINE)


def _module_digest(module: str) -> str:
    """SHA-256 (16 hex digits) of ``module``'s source file: what cached code compiled against it depends on."""
    if module not in _DIGESTS:
        path = importlib.import_module(module).__file__
        _DIGESTS[module] = hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    return _DIGESTS[module]


def cache_folder() -> Path:
    """Where generated kernels and their machine code are kept (see the module docstring)."""
    for variable, below in (("FUZZY_SM_KERNEL_CACHE", ()), ("NUMBA_CACHE_DIR", ("fuzzy_sm",))):
        if os.environ.get(variable):
            return Path(os.environ[variable], *below)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base, "fuzzy_sm", "kernels")


def _writable(folder: Path) -> Path:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if os.access(folder, os.W_OK):
            return folder
    except OSError:
        pass
    return Path(tempfile.mkdtemp(prefix="fuzzy_sm_kernels_"))  # compiled in this process only


def importable_name(function) -> str | None:
    """``"package.module.name"`` of a numba function defined at a module's top level, else ``None``."""
    python = getattr(function, "py_func", None)
    if python is None or "<locals>" in python.__qualname__ or "." in python.__qualname__:
        return None
    try:
        found = getattr(importlib.import_module(python.__module__), python.__qualname__, None)
    except ImportError:
        return None
    return f"{python.__module__}.{python.__qualname__}" if found is function else None


class KernelSource:
    """One generated numba function: its fixed leading arguments, its trailing ones (values), its body.

    ``argument(value)`` adds a trailing argument and returns its name in the source;
    ``line(text)`` adds a line to the body (indented by ``depth`` levels);
    ``use(function)`` imports a top-level numba function by name and returns the alias
    to call it by (``None`` if it has no importable name); ``function()`` writes,
    imports and returns the numba dispatcher, ``args`` the values in order.
    """

    def __init__(self, kind: str, fixed: tuple[str, ...], imports: str = ""):
        self.kind, self.fixed, self.imports = kind, fixed, imports
        self.names: list[str] = []
        self.args: list = []
        self.body: list[str] = []
        self._aliases: dict[str, str] = {}

    def argument(self, value, prefix: str = "a") -> str:
        name = f"{prefix}{len(self.args)}"
        self.names.append(name)
        self.args.append(value)
        return name

    def arguments(self, values, prefix: str = "a") -> list[str]:
        return [self.argument(v, prefix) for v in values]

    def line(self, text: str, depth: int = 1) -> None:
        self.body.append("    " * depth + text)

    def use(self, function) -> str | None:
        name = importable_name(function)
        if name is None:
            return None
        if name not in self._aliases:
            self._aliases[name] = f"_k{len(self._aliases)}"
        return self._aliases[name]

    def source(self) -> str:
        modules = sorted(set(BASE_MODULES) | set(_IMPORTED.findall(self.imports))
                         | {name.rsplit(".", 1)[0] for name in self._aliases})
        header = [f"# A {self.kind} kernel generated by fuzzy_sm (generation {GENERATION}); do not edit.",
                  *(f"# compiled against {m} {_module_digest(m)}" for m in modules),
                  "from fuzzy_sm.fuzzy.kernels import njit", self.imports.rstrip()]
        header += [f"from {name.rsplit('.', 1)[0]} import {name.rsplit('.', 1)[1]} as {alias}"
                   for name, alias in self._aliases.items()]
        signature = ", ".join(self.fixed + tuple(self.names))
        return "\n".join([*filter(None, header), "", "", "@njit", f"def kernel({signature}):",
                          *(self.body or ["    pass"]), ""])

    def function(self):
        """The numba dispatcher of this source (imported once per process; compiled once per cache)."""
        return load(self.source(), self.kind)


def load(source: str, kind: str):
    """Import the generated ``source`` (written once under its hash) and return its ``kernel``."""
    digest = hashlib.sha256(source.encode()).hexdigest()[:24]
    if digest in _LOADED:
        return _LOADED[digest]
    name = f"fuzzy_sm_generated_{kind}_{digest}"
    path = _writable(cache_folder()) / f"{name}.py"
    if not (path.exists() and path.read_text() == source):
        write_text(path, source, shared=True)  # a sweep's worker processes may generate the same kernel at once
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _LOADED[digest] = module.kernel
    return module.kernel


__all__ = ["GENERATION", "KernelSource", "cache_folder", "importable_name", "load"]
