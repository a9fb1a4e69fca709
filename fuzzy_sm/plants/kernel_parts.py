"""What the plants' compiled kernels share: the part they are handed out as, and when they apply.

A compiled part is a numba function and the tuple of its trailing arguments (the
plant's constants), for one simulation: the compiled closed loop calls
``function(<fixed leading arguments>, *args)`` (docs/compiled_kernels.md,
"Plant kernels"). The plants' ``compiled_*`` methods return one, or ``None`` where the
plant has no compiled form of that term (numba missing, ``FUZZY_SM_BACKEND=numpy``,
or a merged sweep plant whose parameters carry a batch axis: each run's own plant
gives its simulation's constants).
"""

from __future__ import annotations

import numpy as np

from ..compiled import CompiledPart
from ..fuzzy.kernels import resolve_backend

__all__ = ["CompiledPart", "compiled_available", "part", "scalars"]


def compiled_available() -> bool:
    """Whether compiled parts are handed out: numba imports and the backend is not forced to numpy."""
    return resolve_backend() == "numba"


def scalars(*values) -> tuple | None:
    """``values`` as Python floats, or ``None`` if one of them has a batch axis (a merged sweep plant)."""
    out = []
    for value in values:
        if np.ndim(value) != 0:
            return None
        out.append(float(value))
    return tuple(out)


def part(function, args: tuple | None = ()) -> CompiledPart | None:
    """``CompiledPart(function, args)`` when compiled parts apply and ``args`` are one simulation's (not ``None``)."""
    if args is None or not compiled_available():
        return None
    return CompiledPart(function, tuple(args))
