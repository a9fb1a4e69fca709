"""Paper 004: classical variable-structure control and fuzzy backstepping adaptive VSC.

docs/controllers/vsc.md (on the two-link arm, §1 there). The paper's control
equations are badly garbled; the structure kept here, per joint, with
``e = q - q_d``, ``S = e_dot + lambda e`` (paper eqs. 9, 44) and the controller's
nominal model ``D_hat = M(q)``, ``h_hat = C q' + G`` (nominal parameters; friction
unknown):

* :class:`VSC` (§3, eqs. 6-14)::

      Q = D_hat (q_ddot_d - lambda e_dot) + h_hat - K1 sat(S/phi) - K2 S - K3 int S

* :class:`FBSAVSC` (§4)::

      Q = D_hat I + h_hat + theta^T zeta(S) - K1 alpha(S/phi)
      I = q_ddot_d - lambda e_dot - k2 S - e                 (two-step backstepping, z2 = S)
      theta' = -gamma S zeta(S)                              (7 normalised triangles of S/phi)

  with ``alpha`` paper 004's seven-rule Mamdani table replacing the saturation
  (:func:`fuzzy_sm.fuzzy.seven_set_saturation`, tabulated). The printed ``+K sgn``
  and ``+gamma S zeta`` belong to the opposite error sign (ambiguities A19, A21).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from .._arrays import matvec
from ..fuzzy import FuzzyBasis, Triangular, seven_set_saturation
from ..fuzzy.kernels import basis_tables, flat, per_simulation, resolve_backend
from ..registry import CONTROLLERS
from ..schema import NonNegativeNumber, Number, Strict, per_subsystem
from . import joint_steps
from .arm_kernels import fbsa_vsc_step, vsc_step
from .base import Controller, TracksOutputs, compiled_law_applies, saturate

PerJoint = Number | list[Number]


class _ModelBasedJointControl(TracksOutputs, Controller):
    """``S = e_dot + lambda e`` and the nominal model ``D_hat``, ``h_hat``."""

    def __init__(self, plant, control_period, slope, boundary_layer, K1, backend=None):
        super().__init__(plant, control_period)
        #: ``numba`` (the compiled law of :mod:`.arm_kernels`) or ``numpy`` (the reference, the classes' code).
        self.backend = resolve_backend(backend)
        n = len(plant.output_names)
        if plant.n_inputs != n or plant.n_states != 2 * n:
            raise ValueError(f"{type(self).__name__} needs a fully actuated plant (one input per joint)")
        self.n = n
        self.slope = np.array(per_subsystem(slope, n))
        self.phi = np.array(per_subsystem(boundary_layer, n))
        self.K1 = np.array(per_subsystem(K1, n))
        self._init_tracking(plant)

    def model(self, x):
        joint_space = getattr(self.plant, "joint_space_model", None)
        if joint_space is not None:  # the plant's own (D, h) in its output order: the continuum robot
            return joint_space(x)
        qpos, qvel = self.plant.joint_state(x)
        return self.plant.mass_matrix(qpos), self.plant.bias_force(qpos, qvel)

    def torque(self, Q, x):
        """The inputs realising the generalized force ``Q``: ``Q / gear``, or for the continuum
        robot the actuator forces ``F_coeff(q)^-1 Q`` (docs/models/continuum3.md)."""
        to_inputs = getattr(self.plant, "inputs_from_generalized", None)
        if to_inputs is not None:
            return to_inputs(x, Q)
        gear = getattr(self.plant, "gear", 1.0)
        return Q / gear

    def _kernel_arguments(self, batch_shape, gains, tail=(), tail_ndims=()):
        """The constants of the kernel, one row per simulation (a sweep's batch may vary them)."""
        # A plant that maps generalized forces to its inputs itself (the continuum robot's
        # F_coeff(q)^-1) gets the kernel's Q unscaled, and the mapping after it (see torque()).
        mapped = getattr(self.plant, "inputs_from_generalized", None) is not None
        gear = np.asarray(1.0 if mapped else getattr(self.plant, "gear", 1.0), dtype=float)
        gear = gear if gear.ndim > 1 else np.broadcast_to(gear, (self.n,))
        head = (self._outputs.astype(np.int64), self._rates.astype(np.int64), *gains, gear, self.dt)
        ndims = (None, None) + (1,) * (len(gains) + 1) + (0,)
        n = int(np.prod(batch_shape, dtype=int))
        self._kernel_head = per_simulation(head, ndims, n)
        self._kernel_tail = per_simulation(tail, tail_ndims, n)

    def _run_kernel(self, kernel, x, reference, state):
        """One compiled step for the batch: the nominal model from the plant (numpy), the law in ``kernel``."""
        batch, n = x.shape[:-1], self.n
        mass, bias = self.model(x)
        torque, signals = np.empty(batch + (n,)), np.empty(batch + (len(self.signal_names),))
        r, r_dot, r_ddot = reference
        kernel(flat(x).reshape(-1, x.shape[-1]), flat(r), flat(r_dot), flat(r_ddot), *self._kernel_head,
               flat(mass).reshape(-1, n, n), flat(bias).reshape(-1, n), *self._kernel_tail, *state,
               torque.reshape(-1, n), signals.reshape(-1, signals.shape[-1]))
        self.signals = signals
        to_inputs = getattr(self.plant, "inputs_from_generalized", None)
        return torque if to_inputs is None else to_inputs(x, torque)


class VSC(_ModelBasedJointControl):
    """Classical VSC of paper 004 (docs/controllers/vsc.md §3)."""

    title = "VSC: classical variable-structure control (paper 004)"

    class Config(Strict):
        type: Literal["vsc"]
        slope: PerJoint = Field(10.0, description="lambda of S = e_dot + lambda e")
        boundary_layer: PerJoint = Field(0.2, description="phi of sat(S/phi)")
        K1: PerJoint = 30.0
        K2: PerJoint = 20.0
        K3: PerJoint = Field(35.0, description="gain of the integral term (its wind-up gives the overshoot)")
        nominal: dict[str, Number] = Field(default_factory=dict, description="plant parameters of D_hat, h_hat")

    def __init__(self, plant, control_period, slope, boundary_layer, K1, K2, K3):
        super().__init__(plant, control_period, slope, boundary_layer, K1)
        self.K2 = np.array(per_subsystem(K2, self.n))
        self.K3 = np.array(per_subsystem(K3, self.n))
        n = self.n
        self.signal_names = (tuple(f"S{i + 1}" for i in range(n)) + tuple(f"e{i + 1}" for i in range(n))
                             + tuple(f"int_S{i + 1}" for i in range(n)))

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.slope, config.boundary_layer, config.K1, config.K2, config.K3)

    def reset(self, batch_shape=()):
        self._compiled = compiled_law_applies(self, VSC, ("errors", "torque"))
        if self._compiled:
            self._kernel_arguments(batch_shape, (self.slope, self.phi, self.K1, self.K2, self.K3))
        self.integral = np.zeros(tuple(batch_shape) + (self.n,))
        self.signals = np.zeros(tuple(batch_shape) + (len(self.signal_names),))

    def compute(self, t, x, reference):
        if self._compiled:
            self.integral = flat(self.integral)
            return self._run_kernel(vsc_step, np.asarray(x, dtype=float), reference,
                                    (self.integral.reshape(-1, self.n),))
        e, e_dot = self.errors(x, reference)
        S = e_dot + self.slope * e
        mass, bias = self.model(x)
        demand = reference.acceleration - self.slope * e_dot
        Q = (matvec(mass, demand) + bias - self.K1 * saturate(S / self.phi) - self.K2 * S
             - self.K3 * self.integral)
        self.signals = np.concatenate([S, e, self.integral], axis=-1)
        self.integral = self.integral + self.dt * S
        return self.torque(Q, x)

    def compiled_step(self):
        """The law for the compiled closed loop (:func:`.joint_steps.model_based`), after ``reset(())``;
        ``None`` where :meth:`compute` runs the numpy reference. ``integral`` advances in place."""
        if not self._compiled or not joint_steps.law_is_the_class_own(self, VSC, ("compute", "model")):
            return None
        if self.integral.ndim != 1:
            return None
        self.integral = flat(self.integral)
        return joint_steps.model_based_part(self, "vsc", self._kernel_head, self._kernel_tail, (self.integral,))

    def plot_panels(self):
        n = self.n
        return [("sliding surfaces S = e_dot + lambda e", self.signal_names[:n]),
                ("position errors e = q - q_d [rad]", self.signal_names[n : 2 * n]),
                ("integral of S (wind-up)", self.signal_names[2 * n :])]


class FBSAVSC(_ModelBasedJointControl):
    """Fuzzy backstepping adaptive VSC of paper 004 (docs/controllers/vsc.md §4)."""

    title = "FBSA-VSC: fuzzy backstepping adaptive VSC (paper 004)"

    class Config(Strict):
        type: Literal["fbsa_vsc"]
        slope: PerJoint = Field(10.0, description="lambda of S = e_dot + lambda e (k1 of the backstepping)")
        boundary_layer: PerJoint = Field(0.2, description="phi of alpha(S/phi)")
        K1: PerJoint = 30.0
        k2: PerJoint = Field(10.0, description="backstepping gain of the second step")
        gamma: NonNegativeNumber | list[NonNegativeNumber] = Field(20.0, description="rate of theta' = -gamma S zeta")
        table_points: int = Field(2001, ge=11, le=1_000_001,
                                  description="points of the tabulated Mamdani saturation on [-1, 1]")
        nominal: dict[str, Number] = Field(default_factory=dict, description="plant parameters of D_hat, h_hat")

    def __init__(self, plant, control_period, slope, boundary_layer, K1, k2, gamma, table_points=2001):
        super().__init__(plant, control_period, slope, boundary_layer, K1)
        n = self.n
        self.k2 = np.array(per_subsystem(k2, n))
        self.gamma = np.array(per_subsystem(gamma, n))
        # The centroid tabulated on 2001 points: interpolation error 5e-6 (docs/controllers/fuzzy_systems.md §3).
        self.alpha = seven_set_saturation().tabulate(-1.0, 1.0, table_points)
        centres = [k / 3 for k in range(-3, 4)]
        self.zeta = FuzzyBasis([[Triangular(c, 1 / 3) for c in centres]], [(-1.0, 1.0)])
        self._zeta_tables = basis_tables(self.zeta)
        self.signal_names = (tuple(f"S{i + 1}" for i in range(n)) + tuple(f"e{i + 1}" for i in range(n))
                             + tuple(f"alpha{i + 1}" for i in range(n)) + tuple(f"tau_fz{i + 1}" for i in range(n))
                             + tuple(f"norm_theta{i + 1}" for i in range(n)))

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.slope, config.boundary_layer, config.K1, config.k2, config.gamma,
                   config.table_points)

    def reset(self, batch_shape=()):
        self._compiled = compiled_law_applies(self, FBSAVSC, ("errors", "torque"))
        if self._compiled:
            tables = self._zeta_tables
            self._kernel_arguments(batch_shape, (self.slope, self.phi, self.K1, self.k2, self.gamma),
                                   (*(tables[key] for key in ("kind", "center", "gain", "low", "high", "sizes")),
                                    self.alpha.z, self.alpha.y), (None, 2, 2, 1, 1, None, None, None))
        self.theta = np.zeros(tuple(batch_shape) + (self.n, 7))
        self.signals = np.zeros(tuple(batch_shape) + (len(self.signal_names),))

    def compute(self, t, x, reference):
        if self._compiled:
            self.theta = flat(self.theta)
            return self._run_kernel(fbsa_vsc_step, np.asarray(x, dtype=float), reference,
                                    (self.theta.reshape(-1, self.n, 7), np.zeros((1, 7))))
        e, e_dot = self.errors(x, reference)
        S = e_dot + self.slope * e
        sigma = S / self.phi
        zeta = self.zeta(sigma[..., None])  # (..., joints, 7)
        tau_fz = (self.theta * zeta).sum(axis=-1)
        alpha = self.alpha(sigma)
        mass, bias = self.model(x)
        demand = reference.acceleration - self.slope * e_dot - self.k2 * S - e
        Q = matvec(mass, demand) + bias + tau_fz - self.K1 * alpha
        self.signals = np.concatenate([S, e, alpha, tau_fz, np.linalg.norm(self.theta, axis=-1)], axis=-1)
        self.theta = self.theta - self.dt * (self.gamma * S)[..., None] * zeta
        return self.torque(Q, x)

    def compiled_step(self):
        """The law for the compiled closed loop (:func:`.joint_steps.model_based`), after ``reset(())``;
        ``None`` where :meth:`compute` runs the numpy reference. ``theta`` advances in place."""
        if not self._compiled or not joint_steps.law_is_the_class_own(self, FBSAVSC, ("compute", "model")):
            return None
        if self.theta.ndim != 2:
            return None
        self.theta = flat(self.theta)
        return joint_steps.model_based_part(self, "fbsa_vsc", self._kernel_head, self._kernel_tail,
                                            (self.theta, np.zeros((1, 7))))

    def plot_panels(self):
        n = self.n
        return [("sliding surfaces S = e_dot + lambda e", self.signal_names[:n]),
                ("position errors e = q - q_d [rad]", self.signal_names[n : 2 * n]),
                ("fuzzy saturation alpha(S/phi)", self.signal_names[2 * n : 3 * n]),
                ("adaptive fuzzy estimate theta^T zeta", self.signal_names[3 * n : 4 * n])]

# ``controller.type`` names of this module's controllers (fuzzy_sm.registry).
CONTROLLERS.register("vsc", VSC)
CONTROLLERS.register("fbsa_vsc", FBSAVSC)
