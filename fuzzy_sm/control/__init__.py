"""Controllers, one module per family, behind the small interface of :mod:`.base`."""

from .arm_smc import AFSMC, ArmSMC
from .base import Controller
from .decoupled import DecoupledSMC, TET2FNNControl, zero_dynamics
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
    "dsmc": DecoupledSMC,
    "tet2fnn": TET2FNNControl,
}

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
