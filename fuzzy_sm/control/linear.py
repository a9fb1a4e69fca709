"""Classical baselines that hold each plant: LQR on the linearisation, computed-torque PD.

They are the yardsticks of the fuzzy sliding-mode controllers: a well-tuned
linear design on the very same MuJoCo plant, disturbances and references.

* :class:`LQR`: ``u = -K (x - x_ref)`` with ``K`` from python-control's ``lqr`` on
  the plant's linearisation about the origin (``Plant.linearize``); ``x_ref`` holds
  the references of the tracked outputs and their rates, zero elsewhere.
* :class:`ComputedTorquePD`: ``tau = M^(q) (q_ddot_d - K_d e_dot - K_p e) + bias^(q, q_dot)``
  for fully actuated plants, with the model built from *nominal* parameters
  (``nominal:`` in the scenario), so it does not see time-varying masses, friction
  or disturbances.
"""

from __future__ import annotations

import warnings
from typing import Literal

import numpy as np
from pydantic import Field

from .._arrays import matvec
from ..fuzzy.kernels import resolve_backend
from ..registry import CONTROLLERS
from ..schema import NonNegativeNumber, Number, PositiveNumber, Strict, per_subsystem
from ..compiled import CompiledPart
from .base import Controller
from .joint_steps import computed_torque_pd_part, law_is_the_class_own
from .kernels import lqr_step


def _matrix(spec, n: int, name: str) -> np.ndarray:
    """A weight matrix from a scalar (times I), a diagonal (n values) or a full n x n list."""
    try:
        value = np.asarray(spec, dtype=float)
    except ValueError:  # rows of different lengths
        value = np.asarray(spec, dtype=object)
    if value.ndim == 0:
        return value * np.eye(n)
    if value.shape == (n,):
        return np.diag(value)
    if value.shape == (n, n):
        return value
    raise ValueError(f"{name}: expected a number, {n} diagonal entries or an {n}x{n} matrix, got shape {value.shape}")


class LQR(Controller):
    """Linear-quadratic regulator on the plant's linearisation about the origin."""

    title = "LQR on the linearisation (python-control)"

    class Config(Strict):
        type: Literal["lqr"]
        Q: Number | list[Number] | list[list[Number]] = Field(description="state weight (scalar, diagonal or matrix)")
        R: Number | list[Number] | list[list[Number]] = Field(1.0, description="input weight")
        nominal: dict[str, Number] = Field(default_factory=dict, description="plant parameters the design assumes")

    def __init__(self, plant, control_period, Q, R):
        super().__init__(plant, control_period)
        import control  # python-control: a well-kept LQR beats a hand-written Riccati solver

        n, m = plant.n_states, plant.n_inputs
        self.A, self.B = plant.linearize()
        self.Q, self.R = _matrix(Q, n, "Q"), _matrix(R, m, "R")
        try:
            # A design that is only numerically bad (an ill-conditioned Riccati solution)
            # warns instead of raising: that is a failed design too, not a warning on stderr.
            with warnings.catch_warnings():
                warnings.simplefilter("error", RuntimeWarning)
                warnings.simplefilter("ignore", DeprecationWarning)
                K, _, poles = control.lqr(self.A, self.B, self.Q, self.R)
        except Exception as err:  # python-control raises several types for unstabilisable designs
            raise ValueError(f"LQR design failed: {' '.join(str(err).split())}") from None
        if not np.all(np.isfinite(K)):
            raise ValueError("LQR design failed: the gain is not finite")
        self.K = np.asarray(K)
        self.closed_loop_poles = np.asarray(poles)
        names = plant.state_names
        self._outputs = np.array([names.index(o) for o in plant.output_names])
        self._rates = np.array([names.index(r) for r in plant.output_rates])
        self.signal_names = ()

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.Q, config.R)

    def reset(self, batch_shape=()):
        self.signals = np.zeros(tuple(batch_shape) + (0,))

    def compute(self, t, x, reference):
        error = np.array(x, dtype=float)
        error[..., self._outputs] -= reference.value
        error[..., self._rates] -= reference.rate
        return -matvec(self.K, error)

    def compiled_step(self) -> CompiledPart | None:
        """The law for the compiled closed loop (docs/engine.md); None for a subclass that overrides :meth:`compute`."""
        if type(self).compute is not LQR.compute or "compute" in vars(self):
            return None
        return CompiledPart(lqr_step, (np.ascontiguousarray(self.K, dtype=float), self._outputs.astype(np.int64),
                                       self._rates.astype(np.int64), np.zeros(self.plant.n_states)))


class ComputedTorquePD(Controller):
    """Computed-torque PD tracking for fully actuated plants (nominal model)."""

    title = "computed-torque PD (nominal model)"

    class Config(Strict):
        type: Literal["computed_torque_pd"]
        kp: PositiveNumber | list[PositiveNumber] = Field(description="position gains K_p, per joint")
        kd: NonNegativeNumber | list[NonNegativeNumber] = Field(description="rate gains K_d, per joint")
        nominal: dict[str, Number] = Field(default_factory=dict, description="plant parameters of the model")

    def __init__(self, plant, control_period, kp, kd):
        super().__init__(plant, control_period)
        n = len(plant.output_names)
        if plant.n_inputs != n or plant.n_states != 2 * n:
            raise ValueError("computed-torque control needs a fully actuated plant (one input per joint)")
        self.kp = np.array(per_subsystem(kp, n))
        self.kd = np.array(per_subsystem(kd, n))
        names = plant.state_names
        self._outputs = np.array([names.index(o) for o in plant.output_names])
        self._rates = np.array([names.index(r) for r in plant.output_rates])
        self.signal_names = tuple(f"e{i + 1}" for i in range(n))

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.kp, config.kd)

    def reset(self, batch_shape=()):
        self.signals = np.zeros(tuple(batch_shape) + (len(self.signal_names),))

    def compute(self, t, x, reference):
        qpos, qvel = self.plant.joint_state(x)
        e = x[..., self._outputs] - reference.value
        e_dot = x[..., self._rates] - reference.rate
        acceleration = reference.acceleration - self.kd * e_dot - self.kp * e
        mass = self.plant.mass_matrix(qpos)
        tau = matvec(mass, acceleration) + self.plant.bias_force(qpos, qvel)
        self.signals = e
        return tau / self.plant.gear if hasattr(self.plant, "gear") else tau

    def compiled_step(self):
        """The law for the compiled closed loop (:func:`.joint_steps.computed_torque_pd`); ``None`` on the
        numpy backend (``FUZZY_SM_BACKEND``), for an overridden :meth:`compute`, or a plant without compiled terms."""
        if resolve_backend() != "numba" or not law_is_the_class_own(self, ComputedTorquePD):
            return None
        return computed_torque_pd_part(self)

    def plot_panels(self):
        return [("tracking errors e = x - r", self.signal_names)]

# ``controller.type`` names of this module's controllers (fuzzy_sm.registry).
CONTROLLERS.register("lqr", LQR)
CONTROLLERS.register("computed_torque_pd", ComputedTorquePD)
