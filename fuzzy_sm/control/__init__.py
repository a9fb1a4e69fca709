"""Controllers, one module per family, behind the small interface of :mod:`.base`."""

from .arm_smc import AFSMC, ArmSMC
from .base import Controller
from .hierarchical import HierarchicalFuzzySMC, HierarchicalSMC, zero_dynamics_polynomial
from .linear import LQR, ComputedTorquePD
from .surfaces import LinearSurface, TerminalSurface, real_power
from .vsc import FBSAVSC, VSC

#: ``controller.type`` in a scenario -> controller class (one class may serve several types).
CONTROLLERS: dict[str, type[Controller]] = {
    "hsmc": HierarchicalSMC,
    "hfsmc": HierarchicalFuzzySMC,
    "afhsmc": HierarchicalFuzzySMC,
    "afhtsmc": HierarchicalFuzzySMC,
    "lqr": LQR,
    "computed_torque_pd": ComputedTorquePD,
    "smc": ArmSMC,
    "afsmc": AFSMC,
    "vsc": VSC,
    "fbsa_vsc": FBSAVSC,
}

__all__ = [
    "AFSMC",
    "ArmSMC",
    "CONTROLLERS",
    "FBSAVSC",
    "VSC",
    "ComputedTorquePD",
    "Controller",
    "LQR",
    "HierarchicalFuzzySMC",
    "HierarchicalSMC",
    "LinearSurface",
    "TerminalSurface",
    "real_power",
    "zero_dynamics_polynomial",
]
