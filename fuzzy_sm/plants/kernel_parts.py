"""What the plants' compiled kernels share: the part they are handed out as, and when they apply.

A compiled part is a numba function and the tuple of its trailing arguments (the
plant's constants), for one simulation: the compiled closed loop calls
``function(<fixed leading arguments>, *args)`` (docs/compiled_kernels.md,
"Plant kernels"). The plants' ``compiled_*`` methods return one, or ``None`` where the
plant has no compiled form of that term (numba missing, ``FUZZY_SM_BACKEND=numpy``,
or a merged sweep plant whose parameters carry a batch axis: each run's own plant
gives its simulation's constants). :func:`row_dot` is one row of ``_arrays.matvec`` in
numpy's summation order, for the kernels (the plants' and the disturbances') that
multiply a matrix by a vector.
"""

from __future__ import annotations

import numpy as np

from ..compiled import CompiledPart
from ..fuzzy.kernels import njit, resolve_backend

__all__ = ["MAX_ROW", "CompiledPart", "compiled_available", "part", "row_dot", "scalars"]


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


class KernelModuleForms:
    """The compiled forms of a plant whose kernels sit in one module, ``KERNELS``: each form is that
    module's function of the same name with the plant's arguments, ``KERNELS.arguments(plant, name)``
    (docs/compiled_kernels.md, "Plant kernels"). Mixed in before :class:`~fuzzy_sm.plants.base.Plant`,
    whose forms are ``None``; a plant adds the forms only it has."""

    KERNELS = None

    def _part(self, kernel: str):
        return part(getattr(self.KERNELS, kernel), self.KERNELS.arguments(self, kernel))

    def compiled_observe(self):
        return self._part("observe")

    def compiled_joint_state(self):
        return self._part("joint_state")

    def compiled_mass_matrix(self):
        return self._part("mass_matrix")

    def compiled_bias_force(self):
        return self._part("bias_force")

    def compiled_actuator_force(self):
        return self._part("actuator_force")

    def compiled_disturbance_to_qacc(self):
        return self._part("disturbance_to_qacc")


#: Longest row :func:`row_dot` sums in numpy's order (numpy's pairwise block; beyond it numpy splits the row).
MAX_ROW = 128


@njit
def row_dot(row, vector, n):
    """``sum(row[:n] * vector[:n])`` in numpy's order (``matvec`` of one row; ``n <= MAX_ROW``).

    numpy sums fewer than 8 terms one after another from 0.0, and up to 128 in 8
    interleaved partial sums added as a tree, then the remainder.
    """
    if n < 8:
        total = 0.0
        for j in range(n):
            total += row[j] * vector[j]
        return total
    r0, r1, r2, r3 = row[0] * vector[0], row[1] * vector[1], row[2] * vector[2], row[3] * vector[3]
    r4, r5, r6, r7 = row[4] * vector[4], row[5] * vector[5], row[6] * vector[6], row[7] * vector[7]
    end = n - n % 8
    for i in range(8, end, 8):
        r0, r1, r2, r3 = r0 + row[i] * vector[i], r1 + row[i + 1] * vector[i + 1], \
            r2 + row[i + 2] * vector[i + 2], r3 + row[i + 3] * vector[i + 3]
        r4, r5, r6, r7 = r4 + row[i + 4] * vector[i + 4], r5 + row[i + 5] * vector[i + 5], \
            r6 + row[i + 6] * vector[i + 6], r7 + row[i + 7] * vector[i + 7]
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for i in range(end, n):
        total += row[i] * vector[i]
    return total
