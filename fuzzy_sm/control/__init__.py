"""Controllers, one module per family, behind the small interface of :mod:`.base`."""

from .base import Controller
from .hierarchical import HierarchicalFuzzySMC, HierarchicalSMC, zero_dynamics_polynomial
from .surfaces import LinearSurface, TerminalSurface, real_power

#: ``controller.type`` in a scenario -> controller class (one class may serve several types).
CONTROLLERS: dict[str, type[Controller]] = {
    "hsmc": HierarchicalSMC,
    "hfsmc": HierarchicalFuzzySMC,
    "afhsmc": HierarchicalFuzzySMC,
    "afhtsmc": HierarchicalFuzzySMC,
}

__all__ = [
    "CONTROLLERS",
    "Controller",
    "HierarchicalFuzzySMC",
    "HierarchicalSMC",
    "LinearSurface",
    "TerminalSurface",
    "real_power",
    "zero_dynamics_polynomial",
]
