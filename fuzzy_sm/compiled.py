"""Compiled forms of a run's parts, and MuJoCo's C functions callable from numba.

A part of a closed loop (a plant's state map, a controller's law, a reference, the
disturbances) offers a compiled form as a :class:`CompiledPart`: a numba function and
the arrays and numbers it takes after its fixed leading arguments. The compiled
closed loop (docs/engine.md, "The compiled path") calls every part's function once per
control period, and MuJoCo's ``mj_step`` through the C symbols bound here, so that a
whole run steps without returning to Python.

The bindings are numba external functions resolved by symbol name in MuJoCo's shared
library (``libmujoco.so*`` next to the ``mujoco`` package, loaded once at import):
they take the ``MjModel._address`` and ``MjData._address`` pointers as ``int64`` and
are cacheable on disk like any other kernel. Where numba or the library is missing,
:data:`UNAVAILABLE` says why in one line and every run takes the Python path.
"""

from __future__ import annotations

import glob
import os
from typing import NamedTuple

from .kernel_cache import closure_key, make_safe  # noqa: F401 - closure_key: named here before


class CompiledPart(NamedTuple):
    """A part's compiled form: ``function(<fixed leading arguments>, *args)``.

    ``function`` is a numba dispatcher (cached, no GIL); ``args`` its constants and
    persistent state: C-contiguous float64 arrays unless said, Python floats and ints.
    State arrays are the Python object's own, advanced in place, so that after a
    compiled run the object holds what the Python path would leave.
    """

    function: object
    args: tuple


def cache_closure(dispatcher):
    """The dispatcher with this package's safe disk cache (:func:`fuzzy_sm.kernel_cache.make_safe`)."""
    return make_safe(dispatcher)


def _library_path() -> tuple[str | None, str | None]:
    """``(path of MuJoCo's shared library, None)`` or ``(None, why it cannot be used)``."""
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - mujoco is a dependency
        return None, f"mujoco does not import ({exc})"
    folder = os.path.dirname(mujoco.__file__)
    found = sorted(glob.glob(os.path.join(folder, "libmujoco.so*")) + glob.glob(os.path.join(folder, "libmujoco*.dylib"))
                   + glob.glob(os.path.join(folder, "mujoco*.dll")))
    if not found:
        return None, f"MuJoCo's shared library (libmujoco.so*) is not in {folder}"
    return found[0], None


def _bind():
    """The four C functions as numba external functions, or the reason they are not available."""
    try:
        import llvmlite.binding as llvm
        from numba import types
    except ImportError:
        return None, "numba is not installed on this platform"
    path, reason = _library_path()
    if path is None:
        return None, reason
    try:
        llvm.load_library_permanently(path)
    except RuntimeError as exc:  # pragma: no cover - a library that does not load
        return None, f"MuJoCo's shared library {path} does not load ({exc})"
    # void f(const mjModel*, mjData*): pointers passed as int64 (same registers on every 64-bit ABI)
    signature = types.void(types.int64, types.int64)
    return tuple(types.ExternalFunction(name, signature)
                 for name in ("mj_step", "mj_forward", "mj_kinematics", "mj_comPos")), None


_BOUND, UNAVAILABLE = _bind()
#: ``mj_step(model_ptr, data_ptr)`` and friends, callable from numba code (None where unavailable).
mj_step, mj_forward, mj_kinematics, mj_comPos = _BOUND if _BOUND is not None else (None,) * 4


def available() -> bool:
    """Whether compiled loops can run here (numba and MuJoCo's C library both found)."""
    return UNAVAILABLE is None
