"""Controllers, one module per family, behind the small interface of :mod:`.base`."""

from .base import Controller
from .hierarchical import HFSMC, HierarchicalSMC, zero_dynamics_polynomial

#: ``controller.type`` in a scenario -> controller class.
CONTROLLERS: dict[str, type[Controller]] = {cls.type_name: cls for cls in (HFSMC, HierarchicalSMC)}

__all__ = ["CONTROLLERS", "Controller", "HFSMC", "HierarchicalSMC", "zero_dynamics_polynomial"]
