"""Controllers, one module per family, behind the small interface of :mod:`.base`.

Each module registers its controllers' ``controller.type`` names in
:data:`fuzzy_sm.registry.CONTROLLERS`; a plugin registers its own the same way.
"""

from ..registry import CONTROLLERS  # filled by the modules below as they are imported
from .arm_smc import AFSMC, ArmSMC
from .base import Controller
from .decoupled import DecoupledSMC, TET2FNNControl, zero_dynamics
from .hierarchical import HierarchicalFuzzySMC, HierarchicalSMC, zero_dynamics_polynomial
from .linear import LQR, ComputedTorquePD
from .surfaces import LinearSurface, TerminalSurface, real_power
from .vsc import FBSAVSC, VSC

__all__ = [
    "AFSMC",
    "ArmSMC",
    "CONTROLLERS",
    "FBSAVSC",
    "VSC",
    "ComputedTorquePD",
    "Controller",
    "DecoupledSMC",
    "TET2FNNControl",
    "LQR",
    "HierarchicalFuzzySMC",
    "HierarchicalSMC",
    "LinearSurface",
    "TerminalSurface",
    "real_power",
    "zero_dynamics",
    "zero_dynamics_polynomial",
]
