"""Hierarchical sliding-mode control of under-actuated SIMO chains (spec cartpole.md §3).

One core serves the family: the model-based hierarchical SMC (true ``f, b``) and
the adaptive fuzzy HFSMC of seed 001, which learns ``f_i, b_i`` and the
disturbance bounds ``rho_i`` with fuzzy approximators. They differ only in where
the estimates come from and whether anything adapts.

For subsystem ``i`` (the pole first, then the cart) with errors ``e_i = x_pos - r``,
``e_dot_i = x_vel - r_dot``:

* surface ``s_i = e_dot_i + c_i e_i`` (spec §3.2),
* hierarchy ``S = sum_r A_r s_r``, for n = 2 ``S = a1 s1 + s2`` (§3.3),
* equivalent controls ``u_eq_i = -(c_i e_dot_i + f_i - r_ddot_i) / b_i`` (§3.4),
* the layered law (the form verified in the spec, with the guard)::

      D   = sum_r A_r b_r,   D_g = min(D, -D_min) if a1 < 0 else max(D, D_min)   (§3.7)
      eta = w + sum_r |A_r| rho_r
      u   = sum_l u_eq_l - [sum_r A_r b_r sum_{l != r} u_eq_l + k S + eta sat(S/eps)] / D_g

Sign of ``a1`` (spec §3.7, ambiguity A1): on the printed plant the sliding manifold
has stable zero dynamics only for ``a1 < 0`` (``-a1 > 4l/3``, ``c1 > c2 > 0``,
``-a1 c1 > (4l/3) c2``). The papers print ``a1 = +1.1``, which diverges;
``scenarios/cartpole_hfsmc_printed.yaml`` shows it. :func:`zero_dynamics_polynomial`
gives the polynomial so the rule can be checked for any gains.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from .._arrays import stack_last, unstack
from ..fuzzy import AdaptiveApproximators
from ..schema import (
    FuzzyPartition,
    NonNegativeNumber,
    Number,
    PositiveNumber,
    Strict,
    per_subsystem,
)
from .base import Controller

PerSubsystem = Number | list[Number]


def zero_dynamics_polynomial(a1: float, c1: float, c2: float, half_length: float, gravity: float) -> np.ndarray:
    """Coefficients (highest power first) of the cart-pole's zero dynamics on ``S = 0`` (spec §3.7).

    ``(4l/3 + a1) s^3 + ((4l/3) c2 + a1 c1) s^2 - g s - g c2``, for the
    linearisation about the upright equilibrium of a uniform pole.
    """
    h = 4.0 * half_length / 3.0
    return np.array([h + a1, h * c2 + a1 * c1, -gravity, -gravity * c2])


class LearningRates(Strict):
    """Learning rates gamma (one value for every subsystem, or one per subsystem)."""

    f: PerSubsystem = 0.5
    b: PerSubsystem = 0.5
    rho: PerSubsystem = 0.5
    w: NonNegativeNumber = 0.2


class InitialParameters(Strict):
    """Constant initial values of theta_f, theta_b, theta_rho (so f_hat(0) = f, ...) and w_hat(0)."""

    f: PerSubsystem = 0.0
    b: PerSubsystem = 5.0
    rho: PerSubsystem = 0.0
    w: Number = 0.0


class ProjectionBounds(Strict):
    """Projection bounds (spec §3.5; not printed in the papers, ambiguity A7) and the guard D_min."""

    f: PositiveNumber = Field(1e4, description="N_f: ball radius of theta_f")
    b: PositiveNumber = Field(1e4, description="N_b: ball radius of theta_b")
    rho: PositiveNumber = Field(1e4, description="N_rho: ball radius of theta_rho")
    b_floor: PositiveNumber = Field(0.05, description="delta: theta_b >= delta element-wise")
    d_min: NonNegativeNumber = Field(0.2, description="D_min: guard of the estimated top-surface gain")
    w: PositiveNumber = Field(1e3, description="N_w: leak threshold of w_hat")
    w_leak: NonNegativeNumber = Field(1.0, description="delta_w: leak rate of w_hat beyond N_w")


class HierarchicalSMC(Controller):
    """Model-based hierarchical SMC: the layered law with the plant's true ``f, b`` (spec §3.4, §7)."""

    type_name = "hsmc"
    title = "hierarchical SMC (model-based, true f and b)"

    class Config(Strict):
        type: Literal["hsmc"]
        surface_slopes: list[PositiveNumber] = Field(description="c_i of s_i = e_dot_i + c_i e_i, pole first")
        a1: Number = Field(description="hierarchy coefficient of S = a1 s1 + s2 (negative: spec §3.7)")
        k: NonNegativeNumber = Field(description="top-surface gain k (k_2)")
        switching_gain: NonNegativeNumber = Field(0.0, description="eta of eta sat(S/eps)")
        boundary_layer: PositiveNumber = Field(0.03, description="eps of sat(S/eps)")
        d_min: NonNegativeNumber = Field(0.0, description="guard |D| >= d_min (0: no guard)")

    def __init__(self, plant, control_period, surface_slopes, a1, k, boundary_layer, d_min, switching_gain=0.0):
        super().__init__(plant, control_period)
        if not hasattr(plant, "subsystems") or not hasattr(plant, "control_affine"):
            raise ValueError(f"{self.type_name} needs an under-actuated SIMO plant (x2' = f1 + b1 u, ...)")
        if len(plant.subsystems) != 2:
            raise ValueError(f"{self.type_name} is written for two subsystems (spec §3.4, n = 2); "
                             f"the plant has {len(plant.subsystems)}")
        self.n = 2
        self.c1, self.c2 = per_subsystem(surface_slopes, 2)
        self.a1 = float(a1)
        #: A_r of S = sum_r A_r s_r (spec §3.3); for n = 2, A = (a1, 1).
        self.A = np.array([self.a1, 1.0])
        self.k = float(k)
        self.eps = float(boundary_layer)
        self.d_min = float(d_min)
        self.switching_gain = float(switching_gain)
        (self._p1, self._v1), (self._p2, self._v2) = plant.subsystems
        self.signal_names = ("s1", "s2", "S", "D_hat", "eta")

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.surface_slopes, config.a1, config.k,
                   config.boundary_layer, config.d_min, config.switching_gain)

    def reset(self, batch_shape=()):
        self.signals = np.zeros(tuple(batch_shape) + (len(self.signal_names),))

    # --- hooks --------------------------------------------------------------
    def estimates(self, x):
        """``(f1, f2, b1, b2, eta)``: here the true model and the fixed switching gain."""
        f, b = self.plant.control_affine(x)
        (f1, f2), (b1, b2) = unstack(f), unstack(b)
        return f1, f2, b1, b2, self.switching_gain

    def adapt(self, S, u):
        """Advance adaptive parameters by one control period (nothing adapts here)."""

    def extra_signals(self):
        """Values of the signals after the common five, ``(..., k)`` (none here)."""
        return None

    # --- the law (spec §3.4, explicit n = 2 form) ----------------------------
    def compute(self, t, x, reference):
        r, r_dot, r_ddot = reference
        c1, c2, a1 = self.c1, self.c2, self.a1
        state = unstack(x)
        e1_dot = state[self._v1] - r_dot[0]
        e2_dot = state[self._v2] - r_dot[1]
        s1 = e1_dot + c1 * (state[self._p1] - r[0])
        s2 = e2_dot + c2 * (state[self._p2] - r[1])
        S = a1 * s1 + s2
        f1, f2, b1, b2, eta = self.estimates(x)
        u_eq1 = -(c1 * e1_dot + f1 - r_ddot[0]) / b1
        u_eq2 = -(c2 * e2_dot + f2 - r_ddot[1]) / b2
        D = a1 * b1 + b2
        # Guard (spec §3.7, ambiguity A2): keep the estimated gain of S beyond D_min
        # on the side the sign of a1 puts it.
        D_guarded = np.minimum(D, -self.d_min) if a1 < 0 else np.maximum(D, self.d_min)
        saturated = np.minimum(np.maximum(S / self.eps, -1.0), 1.0)
        u = u_eq1 + u_eq2 - (a1 * b1 * u_eq2 + b2 * u_eq1 + self.k * S + eta * saturated) / D_guarded
        # Every signal is recorded at time t, before the adaptive step.
        common = stack_last(s1, s2, S, D, eta)
        extra = self.extra_signals()
        self.signals = common if extra is None else np.concatenate([common, extra], axis=-1)
        self.adapt(S, u)
        return u[..., None]

    def plot_panels(self):
        return [("subsystem surfaces", ("s1", "s2")), ("top surface S = a1 s1 + s2", ("S",))]


class HFSMC(HierarchicalSMC):
    """Hierarchical fuzzy SMC of seed 001 (Chiang & Yeh 2014): spec cartpole.md §3-§4.

    Six approximators ``f_hat_i, b_hat_i, rho_hat_i = theta^T xi(x)`` share one fuzzy
    basis on the full state. Adaptive laws (§3.5, paper 001 eqs. (34)-(37); ``|S|``
    and ``|A_r|`` as ambiguity A5)::

        theta_f_r'   = gamma_f   S   A_r  xi(x)
        theta_b_r'   = gamma_b   S   A_r  xi(x) u
        theta_rho_r' = gamma_rho |S| |A_r| xi(x)
        w_hat'       = gamma_w |S|   (minus delta_w |S| w_hat once |w_hat| >= N_w, seed 000 eq. (19))

    with projection onto ``||theta|| <= N`` and ``theta_b >= delta`` (§3.5).
    """

    type_name = "hfsmc"
    title = "HFSMC: hierarchical fuzzy SMC (seed 001)"

    class Config(Strict):
        type: Literal["hfsmc"]
        surface_slopes: list[PositiveNumber]
        a1: Number
        k: NonNegativeNumber
        boundary_layer: PositiveNumber = 0.03
        learning_rates: LearningRates = Field(default_factory=LearningRates)
        initial: InitialParameters = Field(default_factory=InitialParameters)
        bounds: ProjectionBounds = Field(default_factory=ProjectionBounds)
        fuzzy: FuzzyPartition

    #: Rows of the approximator stack.
    ROWS = ("f_hat1", "f_hat2", "b_hat1", "b_hat2", "rho_hat1", "rho_hat2")

    def __init__(self, plant, control_period, surface_slopes, a1, k, boundary_layer, basis,
                 learning_rates: LearningRates, initial: InitialParameters, bounds: ProjectionBounds):
        super().__init__(plant, control_period, surface_slopes, a1, k, boundary_layer, bounds.d_min)
        self.basis = basis
        rates = (per_subsystem(learning_rates.f, 2) + per_subsystem(learning_rates.b, 2)
                 + per_subsystem(learning_rates.rho, 2))
        self.gamma_w = learning_rates.w
        self.w_initial = initial.w
        self.w_bound, self.w_leak = bounds.w, bounds.w_leak
        self.approximators = AdaptiveApproximators(
            basis,
            initial=per_subsystem(initial.f, 2) + per_subsystem(initial.b, 2) + per_subsystem(initial.rho, 2),
            radius=[bounds.f] * 2 + [bounds.b] * 2 + [bounds.rho] * 2,
            floor=[-np.inf] * 2 + [bounds.b_floor] * 2 + [-np.inf] * 2,
        )
        # Adaptive-law weights of each row: gamma A_r for f and b, gamma |A_r| for rho.
        self._row_weights = np.array(rates) * np.concatenate([self.A, self.A, np.abs(self.A)])
        self.signal_names = self.signal_names + ("w_hat",) + self.ROWS + tuple(
            f"norm_theta_{row.split('_')[0]}{row[-1]}" for row in self.ROWS)
        self._xi = self._estimate = None

    @classmethod
    def from_config(cls, config, plant, control_period):
        basis = config.fuzzy.build(plant.n_states)
        return cls(plant, control_period, config.surface_slopes, config.a1, config.k, config.boundary_layer,
                   basis, config.learning_rates, config.initial, config.bounds)

    def reset(self, batch_shape=()):
        super().reset(batch_shape)
        self.approximators.reset(batch_shape)
        self.w_hat = np.full(batch_shape, float(self.w_initial))[()]

    def estimates(self, x):
        self._xi = xi = self.basis(x)
        self._estimate = self.approximators.estimate(xi)
        f1, f2, b1, b2, rho1, rho2 = unstack(self._estimate)
        return f1, f2, b1, b2, self.w_hat + abs(self.a1) * rho1 + rho2

    def extra_signals(self):
        return np.concatenate([self.w_hat[..., None], self._estimate,
                               self.approximators.norms], axis=-1)

    def adapt(self, S, u):
        abs_S = abs(S)
        # Row factors: S for f, S u for b, |S| for rho (times gamma and A_r).
        Su = S * u
        self.approximators.update(self._row_weights * stack_last(S, S, Su, Su, abs_S, abs_S), self._xi, self.dt)
        leak = (abs(self.w_hat) >= self.w_bound) * self.w_leak
        self.w_hat = self.w_hat + self.dt * (self.gamma_w - leak * self.w_hat) * abs_S

    def plot_panels(self):
        return super().plot_panels() + [("estimated gains b_hat", ("b_hat1", "b_hat2"))]
