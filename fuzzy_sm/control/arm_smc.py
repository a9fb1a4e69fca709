"""Paper 002 (Sharkawy & Salman 2011): classical SMC and adaptive fuzzy SMC of a robot arm.

docs/controllers/arm_smc.md. Both use, per joint, the integral sliding surface
(paper eqs. 3, 12, 13)::

    s_i = e_dot_i + c1_i e_i + c2_i int_0^t e_i dt,    e = x - x_d

with the boundary layer ``sat(s/Phi)`` for ``sgn(s)``, and advance ``int e`` (and their
adaptive states) by one explicit Euler step per control period after computing
the torque (§5 there, update order).

* :class:`ArmSMC` (§3): ``tau = f_hat(x, x') + M_hat (x_ddot_d - c1 e_dot - c2 e) - K sat(s/Phi)``
  with ``M_hat = 5 I``, ``K = 70 I``, and a pluggable ``f_hat``: ``printed`` (the default
  reading of the mangled print, ``0.5 x' + [2, 1]``, ambiguity A7), ``zero``,
  ``nominal_model`` (``C x' + G`` of the controller's nominal plant), ``half_model``.
* :class:`AFSMC` (§4): model-free, one single-input fuzzy system per joint on
  ``s_i`` (two Gaussians at ``+-U``, crossing at 0.5)::

      tau_i    = theta_i^T xi(s_i) + E_i sat(s_i/Phi)
      theta_i' = -alpha1_i s_i xi(s_i)
      E_i'     = -alpha2_i |s_i|,        E(0) = [-300, -100]

  The signs are derived from the paper's Lyapunov function (eq. 26)
  with ``e = x - x_d`` (ambiguity A10): the print lost them. ``E`` is the paper's
  (negative) uncertainty bound, so ``E sat(s)`` is a restoring term.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from ..fuzzy import FuzzyBasis, Gaussian
from ..fuzzy.kernels import basis_tables, flat, per_simulation, resolve_backend
from ..registry import CONTROLLERS
from ..schema import Number, PositiveNumber, Strict, per_subsystem
from . import joint_steps
from .arm_kernels import afsmc_step
from .base import Controller, TracksOutputs, compiled_law_applies, saturate

PerJoint = Number | list[Number]


class _IntegralSurface(TracksOutputs, Controller):
    """The shared surface ``s = e_dot + c1 e + c2 int e`` and its integral state."""

    def __init__(self, plant, control_period, c1, c2, boundary_layer):
        super().__init__(plant, control_period)
        n = len(plant.output_names)
        if plant.n_inputs != n:
            raise ValueError(f"{type(self).__name__} needs one torque per joint (a fully actuated arm)")
        self.n = n
        self.c1 = np.array(per_subsystem(c1, n))
        self.c2 = np.array(per_subsystem(c2, n))
        self.phi = np.array(per_subsystem(boundary_layer, n))
        self._init_tracking(plant)
        self.signal_names = (tuple(f"s{i + 1}" for i in range(n)) + tuple(f"e{i + 1}" for i in range(n))
                             + tuple(f"e{i + 1}_dot" for i in range(n)))

    def reset(self, batch_shape=()):
        self.integral = np.zeros(tuple(batch_shape) + (self.n,))
        self.signals = np.zeros(tuple(batch_shape) + (len(self.signal_names),))

    def surface(self, x, reference):
        e, e_dot = self.errors(x, reference)
        return e, e_dot, e_dot + self.c1 * e + self.c2 * self.integral

    def plot_panels(self):
        n = self.n
        return [
            ("sliding surfaces s = e_dot + c1 e + c2 int e", self.signal_names[:n]),
            ("position errors e = x - x_d [rad]", self.signal_names[n : 2 * n]),
            ("velocity errors [rad/s]", self.signal_names[2 * n : 3 * n]),
        ]


class ArmSMC(_IntegralSurface):
    """Classical SMC of paper 002 (docs/controllers/arm_smc.md §3)."""

    title = "SMC: classical sliding-mode control (paper 002)"

    class Config(Strict):
        type: Literal["smc"]
        c1: PerJoint = Field(40.0, description="c1 of s = e_dot + c1 e + c2 int e")
        c2: PerJoint = Field(3.0, description="c2 of s")
        mass_estimate: PositiveNumber = Field(5.0, description="M_hat = mass_estimate * I")
        K: PerJoint = Field(70.0, description="hitting gain K (per joint)")
        boundary_layer: PerJoint = Field(1.0, description="Phi of sat(s/Phi)")
        f_hat: Literal["printed", "zero", "nominal_model", "half_model"] = "printed"
        nominal: dict[str, Number] = Field(default_factory=dict, description="plant parameters of the f_hat models")

    def __init__(self, plant, control_period, c1, c2, mass_estimate, K, boundary_layer, f_hat, backend=None):
        super().__init__(plant, control_period, c1, c2, boundary_layer)
        #: ``numba`` (a compiled step for the compiled loop, :meth:`compiled_step`) or ``numpy``; ``compute`` is numpy.
        self.backend = resolve_backend(backend)
        self.mass_estimate = float(mass_estimate)
        self.K = np.array(per_subsystem(K, self.n))
        self.f_hat_kind = f_hat

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.c1, config.c2, config.mass_estimate, config.K,
                   config.boundary_layer, config.f_hat)

    def f_hat(self, x):
        qpos, qvel = self.plant.joint_state(x)
        if self.f_hat_kind == "printed":
            return 0.5 * qvel + np.array([2.0, 1.0])
        if self.f_hat_kind == "zero":
            return 0.0 * qvel
        model = self.plant.bias_force(qpos, qvel)  # C x' + G of the nominal plant
        return model if self.f_hat_kind == "nominal_model" else 0.5 * model

    def compute(self, t, x, reference):
        e, e_dot, s = self.surface(x, reference)
        tau = (self.f_hat(x) + self.mass_estimate * (reference.acceleration - self.c1 * e_dot - self.c2 * e)
               - self.K * saturate(s / self.phi))
        self.signals = np.concatenate([s, e, e_dot], axis=-1)
        self.integral = self.integral + self.dt * e
        return tau

    def compiled_step(self):
        """The law for the compiled closed loop (:mod:`.joint_steps`), after ``reset(())``; ``None`` on the
        numpy backend, for an overridden hook, or a nominal plant without compiled terms."""
        if not compiled_law_applies(self, ArmSMC, ("surface", "errors", "f_hat", "compute")) or self.integral.ndim != 1:
            return None
        self.integral = flat(self.integral)  # advanced in place from here on
        return joint_steps.arm_smc_part(self)


class AFSMCRates(Strict):
    theta: PerJoint = Field([15.0, 1.5], description="alpha1 of theta' = -alpha1 s xi")
    E: PerJoint = Field([45.0, 6.0], description="alpha2 of E' = -alpha2 |s|")


class AFSMCInitial(Strict):
    theta: PerJoint = 0.0
    E: PerJoint = Field([-300.0, -100.0], description="E(0), the paper's negative bound")


class AFSMC(_IntegralSurface):
    """Adaptive fuzzy SMC of paper 002 (docs/controllers/arm_smc.md §4): no model knowledge at all."""

    title = "AFSMC: adaptive fuzzy sliding-mode control (paper 002)"

    class Config(Strict):
        type: Literal["afsmc"]
        c1: PerJoint = 40.0
        c2: PerJoint = 3.0
        boundary_layer: PerJoint = 1.0
        universe: PositiveNumber = Field(20.0, description="U: the two sets sit at +-U (ambiguity A9)")
        sigma: PositiveNumber | None = Field(None, description="their width; default U / sqrt(2 ln 2): crossing at 0.5")
        learning_rates: AFSMCRates = Field(default_factory=AFSMCRates)
        initial: AFSMCInitial = Field(default_factory=AFSMCInitial)

    def __init__(self, plant, control_period, c1, c2, boundary_layer, universe, sigma, rates, initial, backend=None):
        super().__init__(plant, control_period, c1, c2, boundary_layer)
        n = self.n
        #: ``numba`` (the compiled law of :mod:`.arm_kernels`) or ``numpy`` (the reference, this class's code).
        self.backend = resolve_backend(backend)
        sigma = sigma or universe / math.sqrt(2 * math.log(2))
        self.basis = FuzzyBasis([[Gaussian(-universe, sigma), Gaussian(universe, sigma)]])
        self.alpha1 = np.array(per_subsystem(rates.theta, n))
        self.alpha2 = np.array(per_subsystem(rates.E, n))
        self.theta0 = np.array(per_subsystem(initial.theta, n))
        self.E0 = np.array(per_subsystem(initial.E, n))
        self.signal_names = self.signal_names + tuple(
            f"theta{i + 1}_{k + 1}" for i in range(n) for k in range(2)) + tuple(f"E_hat{i + 1}" for i in range(n))
        tables = basis_tables(self.basis)
        self._kernel_constants = (self._outputs.astype(np.int64), self._rates.astype(np.int64), self.c1, self.c2,
                                  self.phi, self.alpha1, self.alpha2, self.dt,
                                  *(tables[key] for key in ("kind", "center", "gain", "low", "high", "sizes")))

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.c1, config.c2, config.boundary_layer, config.universe,
                   config.sigma, config.learning_rates, config.initial)

    def reset(self, batch_shape=()):
        super().reset(batch_shape)
        self._compiled = compiled_law_applies(self, AFSMC, ("surface", "errors"))
        if self._compiled:  # one row of constants per simulation (a sweep's batch may vary them)
            ndims = (None, None, 1, 1, 1, 1, 1, 0, None, 2, 2, 1, 1, None)
            self._kernel_args = per_simulation(self._kernel_constants, ndims, int(np.prod(batch_shape, dtype=int)))
        shape = tuple(batch_shape) + (self.n, 2)
        self.theta = np.broadcast_to(self.theta0[:, None], shape).copy()
        self.E = np.broadcast_to(self.E0, tuple(batch_shape) + (self.n,)).copy()

    def compute(self, t, x, reference):
        if self._compiled:
            return self._compute_compiled(np.asarray(x, dtype=float), reference)
        e, e_dot, s = self.surface(x, reference)
        xi = self.basis(s[..., None])  # one single-input fuzzy system per joint: (..., joints, 2 rules)
        tau = (self.theta * xi).sum(axis=-1) + self.E * saturate(s / self.phi)
        self.signals = np.concatenate([s, e, e_dot, self.theta.reshape(self.theta.shape[:-2] + (-1,)), self.E], axis=-1)
        self.theta = self.theta - self.dt * (self.alpha1 * s)[..., None] * xi
        self.E = self.E - self.dt * self.alpha2 * np.abs(s)
        self.integral = self.integral + self.dt * e
        return tau

    def _compute_compiled(self, x, reference):
        """The same law as :meth:`compute`'s numpy code, one kernel call for the batch."""
        batch, n = x.shape[:-1], self.n
        self.integral, self.theta, self.E = flat(self.integral), flat(self.theta), flat(self.E)
        tau, signals = np.empty(x.shape[:-1] + (n,)), np.empty(x.shape[:-1] + (len(self.signal_names),))
        r, r_dot, r_ddot = reference
        afsmc_step(flat(x).reshape(-1, x.shape[-1]), flat(r), flat(r_dot), flat(r_ddot),
                   *self._kernel_args, self.integral.reshape(-1, n), self.theta.reshape(-1, n, 2),
                   self.E.reshape(-1, n), tau.reshape(-1, n), signals.reshape(-1, signals.shape[-1]),
                   np.zeros((1, 2)))
        self.signals = signals
        return tau.reshape(batch + (n,))

    def compiled_step(self):
        """The law for the compiled closed loop (:func:`.joint_steps.afsmc`), after ``reset(())``; ``None``
        where :meth:`compute` runs the numpy reference. ``integral``, ``theta`` and ``E`` advance in place."""
        if not self._compiled or not joint_steps.law_is_the_class_own(self, AFSMC) or self.integral.ndim != 1:
            return None
        self.integral, self.theta, self.E = flat(self.integral), flat(self.theta), flat(self.E)
        return joint_steps.CompiledPart(joint_steps.afsmc, (*self._kernel_args, self.integral, self.theta, self.E,
                                                            np.zeros((1, 2))))

    def plot_panels(self):
        n = self.n
        return super().plot_panels() + [
            ("fuzzy consequents theta (Fig. 5)", self.signal_names[3 * n : 5 * n]),
            ("uncertainty bounds E_hat (Fig. 6)", self.signal_names[5 * n :]),
        ]

# ``controller.type`` names of this module's controllers (fuzzy_sm.registry).
CONTROLLERS.register("smc", ArmSMC)
CONTROLLERS.register("afsmc", AFSMC)
