"""numba's on-disk cache of compiled code, made safe for processes that compile at the same time.

numba keeps every specialisation of a cached function in one index file (which key is in
which data file) and numbered data files beside it, and saves a new one by loading the index,
taking the first unused number, saving the index, then the data, with nothing in between
processes: two processes that compile different specialisations of one function at once can
take the same number, and the index then maps one key to the other's machine code. A later
process loads that code without a sign (docs/performance.md, "The compiled-code cache").
Every kernel of this package (:func:`fuzzy_sm.fuzzy.kernels.njit`) uses :class:`SafeCache`
instead, which closes that race three ways:

* **its own names and files per structure.** A function made in a factory (a closure over other
  kernels, as the compiled closed loop is) is keyed by its bytecode and a stable description of
  what it closes over (:func:`closure_key`); the SHA-256 of both, its *structure digest*, is also in
  its qualified name (:func:`named_by_structure`), hence in the name of its index and data files
  and of its machine-code symbols: each structure's specialisations have files of their own, one
  structure's compile never writes where another's is kept, and two structures' cached code loaded
  into one process never link to each other's functions;
* **a lock.** Loading an entry and saving one hold an exclusive ``fcntl`` lock on one file of the
  cache folder (``fuzzy_sm-cache.lock``), so that the index's load, the choice of a data file and
  both saves are one step for every other process (where ``fcntl`` does not exist, Windows, the
  two other guards remain);
* **a check.** Each data file carries a digest of the full key it was saved for; a load whose data
  was saved for another key is refused, the entry removed from the index, the function compiled
  again, and one line says so on stderr (once per process).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import sys

try:  # POSIX; elsewhere the per-structure files and the check on load remain
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

#: The format of a data file's payload: ``(FORMAT, key digest, numba's payload)``. In the name of
#: the files too, so that files numba wrote without the digest are never read.
FORMAT = 1
LOCK_NAME = "fuzzy_sm-cache.lock"
_SAID: set[str] = set()


def say_once(text: str) -> None:
    """``text`` on stderr, once per process."""
    if text not in _SAID:
        _SAID.add(text)
        print(f"fuzzy_sm: {text}", file=sys.stderr, flush=True)


def closure_key(value) -> bytes:
    """Bytes that name a closure variable of a compiled function the same way in every process.

    A numba dispatcher is named by its module, qualified name, bytecode and, recursively, its own
    closure; an external function by its symbol and signature; numbers and flags by their pickled
    value. (numba hashes the pickled dispatcher, which carries a random id: a closure over kernels
    would never be found in the disk cache by another process.)
    """
    from numba.core import types
    from numba.core.dispatcher import Dispatcher
    from numba.core.serialize import dumps

    if isinstance(value, Dispatcher):
        function = value.py_func
        cells = function.__closure__ or ()
        return b"|".join([function.__module__.encode(), function.__qualname__.encode(),
                          hashlib.sha256(function.__code__.co_code).hexdigest().encode()]
                         + [closure_key(cell.cell_contents) for cell in cells])
    if isinstance(value, types.Type):  # an external C function: its symbol and signature
        return f"{type(value).__name__}:{value}".encode()
    if isinstance(value, tuple):
        return b"(" + b",".join(closure_key(item) for item in value) + b")"
    return dumps(value)


def structure_digest(function) -> str:
    """SHA-256 (hex) of a Python function's bytecode and of what it closes over (:func:`closure_key`)."""
    cells = b"(" + b",".join(closure_key(c.cell_contents) for c in (function.__closure__ or ())) + b")"
    return hashlib.sha256(function.__code__.co_code + b"\0" + cells).hexdigest()


def named_by_structure(function):
    """``function`` (a Python function about to be compiled) with its structure digest in its qualified name.

    numba names a compiled function's machine-code symbol by its module, qualified name, argument types and
    a counter of this process. Two closures of one factory compiled in two processes can get the same
    symbol; once both cached libraries are loaded into one process, a caller in one can be linked to the
    other's callee, with no error: the second of two dip_smc runs in one process computed with the first
    one's disturbances (issue 26). A digest of what the closure closes over in its name makes the symbols of
    different structures different. Functions without a closure are left as they are (one code per types).
    """
    if function.__closure__:
        function.__qualname__ = f"{function.__qualname__}__{structure_digest(function)[:16]}"
    return function


def stamp(*values) -> int:
    """A positive 56-bit number naming ``values`` (as :func:`closure_key` does): compiled into a function as
    a constant, it lets its caller check that the machine code it runs was built for those values."""
    return int.from_bytes(hashlib.sha256(closure_key(tuple(values))).digest()[:7], "big")


def _key_digest(key) -> str:
    """A data file's claim about the key it was saved for: the index key's text (signature, target, hashes)."""
    return hashlib.sha256(repr(key).encode()).hexdigest()


@contextlib.contextmanager
def folder_lock(folder: str):
    """An exclusive lock on ``folder``'s :data:`LOCK_NAME`, held by one process at a time (released on close)."""
    if fcntl is None:  # pragma: no cover
        yield
        return
    try:
        handle = os.open(os.path.join(folder, LOCK_NAME), os.O_RDWR | os.O_CREAT, 0o666)
    except OSError:  # a folder we can read but not lock in: the check on load still holds
        yield
        return
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield
    finally:
        os.close(handle)


@functools.cache
def _classes():
    """:class:`SafeCache` and its file class (numba is imported only where a kernel is made)."""
    from numba.core.caching import FunctionCache, IndexDataCacheFile

    class LockedCacheFile(IndexDataCacheFile):
        """numba's index and data files, every load and save under :func:`folder_lock`."""

        def save(self, key, data):
            with folder_lock(self._cache_path):
                super().save(key, data)

        def load(self, key):
            with folder_lock(self._cache_path):
                return super().load(key)

        def forget(self, key) -> None:
            with folder_lock(self._cache_path):
                overloads = self._load_index()
                if overloads.pop(key, None) is not None:
                    self._save_index(overloads)

        def keys(self) -> list:
            return list(self._load_index())  # the index is replaced atomically: readable without the lock

    class SafeCache(FunctionCache):
        """numba's cache of one function, with per-structure files, a lock and a check (module docstring)."""

        def __init__(self, py_func):
            super().__init__(py_func)
            self.structure = structure_digest(py_func) if py_func.__closure__ else None
            base = f"{self._impl.filename_base}.fsm{FORMAT}"  # a closure's name carries its structure's digest
            self._cache_file = LockedCacheFile(self._cache_path, base, self._impl.locator.get_source_stamp())

        def _index_key(self, sig, codegen):
            if self.structure is None:
                return super()._index_key(sig, codegen)
            return sig, codegen.magic_tuple(), (self.structure,)

        def _save_overload(self, sig, data):
            if not self._enabled or not self._impl.check_cachable(data):
                return
            self._impl.locator.ensure_cache_path()
            key = self._index_key(sig, data.codegen)
            self._cache_file.save(key, (FORMAT, _key_digest(key), self._impl.reduce(data)))

        def _load_overload(self, sig, target_context):
            if not self._enabled:
                return None
            key = self._index_key(sig, target_context.codegen())
            payload = self._cache_file.load(key)
            if payload is None:
                return None
            if not (isinstance(payload, tuple) and len(payload) == 3 and payload[:2] == (FORMAT, _key_digest(key))):
                self._cache_file.forget(key)
                say_once(f"the compiled-code cache in {self._cache_path} held machine code saved for another "
                         f"specialisation of {self._py_func.__qualname__}; the entry was removed and the function "
                         "is compiled again")
                return None
            return self._impl.rebuild(target_context, payload[2])

        def forget_all(self) -> None:
            """Remove every entry of this function's index (its structure's, for a closure)."""
            for key in self._cache_file.keys():
                self._cache_file.forget(key)

        def holds_code_for_this_machine(self) -> bool:
            """Whether the index has an entry compiled for this machine's target (a load, not a compile, is likely)."""
            from numba.core.registry import cpu_target

            magic = cpu_target.target_context.codegen().magic_tuple()
            return any(key[1] == magic for key in self._cache_file.keys())

    return SafeCache


def make_safe(dispatcher):
    """Give a numba dispatcher made with ``cache=True`` a :class:`SafeCache` (module docstring); returns it.

    Where no cache folder is writable numba refuses ``cache=True`` (:class:`RuntimeError`): the
    dispatcher stays as it is.
    """
    try:
        dispatcher._cache = _classes()(dispatcher.py_func)
    except RuntimeError:  # no writable cache folder: compiled in every process
        pass
    return dispatcher


def is_cached(dispatcher) -> bool:
    """Whether calling ``dispatcher`` will likely not compile: it has compiled code in this process, or
    its disk cache holds an entry for this machine."""
    if dispatcher.signatures:
        return True
    cache = getattr(dispatcher, "_cache", None)
    holds = getattr(cache, "holds_code_for_this_machine", None)
    try:
        return bool(holds and holds())
    except (OSError, EOFError, ValueError):  # an unreadable index: it will be compiled
        return False


def forget(dispatcher) -> None:
    """Remove ``dispatcher``'s entries from its disk cache (the engine's answer to a wrong loop)."""
    forget_all = getattr(getattr(dispatcher, "_cache", None), "forget_all", None)
    if forget_all is not None:
        forget_all()


__all__ = ["FORMAT", "closure_key", "folder_lock", "forget", "is_cached", "make_safe", "named_by_structure",
           "say_once", "stamp", "structure_digest"]
