"""Plant families: analytic plants chosen by a model's structure, not its name (docs/models/families.md).

A family is one function ``identify(model) -> Plant`` that either returns the
analytic plant of a compiled :class:`mujoco.MjModel` (its parameters read from the
model) or raises :class:`~fuzzy_sm.plants.base.ModelStructureError` with a one-line
reason saying what it found and what it needs. The plant class it returns has a
``from_model`` that identifies the same way (scenarios and ``refresh`` call it).

A family's module, in this package, registers it with one line::

    register_family("cart_pendulum", identify_cart_pendulum, label="cart with an n-link pendulum")

Every module of the package is imported here (in name order), so a new family is
its module and that line. :func:`identify` asks the families in registration order.
"""

from __future__ import annotations

import importlib
import pkgutil

import mujoco

from ...registry import FAMILIES
from ..base import ModelStructureError, Plant

for _module in sorted(info.name for info in pkgutil.iter_modules(__path__)):
    importlib.import_module(f"{__name__}.{_module}")  # each family module registers itself


def identify(model: mujoco.MjModel) -> Plant:
    """The plant of the first family that accepts ``model``; else ModelStructureError with every family's reason."""
    reasons = []
    for entry in FAMILIES.entries():
        try:
            return entry.value(model)
        except ModelStructureError as err:
            reasons.append((entry.name, " ".join(str(err).split())))
    if not reasons:
        raise ModelStructureError("no plant family is registered")
    if len(reasons) == 1:
        raise ModelStructureError(reasons[0][1])
    raise ModelStructureError("fits no plant family (" + "; ".join(f"{name}: {why}" for name, why in reasons) + ")")


__all__ = ["FAMILIES", "identify"]
