"""Hierarchical sliding-mode control of under-actuated SIMO chains (docs/controllers/hierarchical_smc.md).

One core serves the whole family; the subsystem *surface* is the only difference
between its members (§1 of that page):

=========  ==========================================  =========  ==========
type       what                                        surface    estimates
=========  ==========================================  =========  ==========
hsmc       model-based baseline                        either     true f, b
hfsmc      paper 001, regulation (Chiang & Yeh 2014)     linear     fuzzy
afhsmc     paper 000's comparison, tracking             linear     fuzzy
afhtsmc    paper 000 (Vaghei & Farshidianfar)            terminal   fuzzy
=========  ==========================================  =========  ==========

HFSMC is AFHSMC with ``r = 0``: both names select the same law.

For subsystem ``i`` (the pole first, then the cart) with ``e_i = x_pos - r_i``,
``e_dot_i = x_vel - r_dot_i`` and a surface ``s_i`` (:mod:`.surfaces`: its value,
its factor ``phi_i = ds_i/de_dot_i`` and its equivalent-control term ``q_i``):

* hierarchy ``S = a1 s1 + s2`` (§4, n = 2),
* equivalent controls ``u_eq_i = -(q_i(e_dot_i) + f_i - r_ddot_i + k_s sat(s_i/eps)) / b_i``
  (§5.1; ``q = c e_dot`` linear, ``(c/gamma) e_dot^(5/7)`` terminal; ``k_s`` is paper 000's
  per-subsystem reaching term, 0 for the linear controllers),
* the layered law (§5.3), with the guard::

      D   = a1 b1 + b2,   D_g = min(D, -D_min) if a1 < 0 else max(D, D_min)   (§7)
      eta = w + |a1| rho1 + rho2
      u   = u_eq1 + u_eq2 - [a1 b1 u_eq2 + b2 u_eq1 + k S + eta sat(S/eps)] / D_g

The guard is **not in the papers** (ambiguity A2): with ``a1 < 0`` the estimate ``D``
is a difference of two positive estimates and can cross zero; paper 000's scenario
diverges without it (§7).

Sign of ``a1`` (A1): on the printed plant the sliding manifold has stable zero
dynamics only for ``a1 < 0`` (``-a1 > 4l/3``, ``c1 > c2 > 0``, ``-a1 c1 > (4l/3) c2``).
The papers print ``a1 = +1.1``, which diverges (``scenarios/cartpole_hfsmc_printed.yaml``);
:func:`zero_dynamics_polynomial` gives the polynomial to check any gains.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from .._arrays import stack_last, unstack
from ..fuzzy import AdaptiveApproximators
from ..fuzzy.kernels import basis_tables, flat, per_simulation, resolve_backend
from ..registry import CONTROLLERS
from ..schema import FuzzyPartition, NonNegativeNumber, Number, PositiveNumber, Strict, per_subsystem
from .base import Controller, compiled_law_applies
from ..compiled import CompiledPart
from .kernels import N_HIERARCHICAL_SIGNALS, hierarchical_constants, hierarchical_fuzzy_run_step, hierarchical_fuzzy_step
from .surfaces import LinearSurface, TerminalSurface

PerSubsystem = Number | list[Number]


def zero_dynamics_polynomial(a1: float, c1: float, c2: float, half_length: float, gravity: float) -> np.ndarray:
    """Coefficients (highest power first) of the cart-pole's zero dynamics on ``S = 0`` (hierarchical_smc.md §6).

    ``(4l/3 + a1) s^3 + ((4l/3) c2 + a1 c1) s^2 - g s - g c2``, for the
    linearisation about the upright equilibrium of a uniform pole.
    """
    h = 4.0 * half_length / 3.0
    return np.array([h + a1, h * c2 + a1 * c1, -gravity, -gravity * c2])


# --- configuration -----------------------------------------------------------
class SurfaceConfig(Strict):
    """``linear``: s = e_dot + c e; ``terminal``: s = e_dot^(p/q) + c e (odd q, 1 < p/q < 2)."""

    kind: Literal["linear", "terminal"] = "linear"
    #: The exponent p/q of a terminal surface; small integers (paper 000's 9/7), bounded so that
    #: ``e_dot^(p/q)`` stays an odd root of a moderate power.
    p: int = Field(9, ge=1, le=99)
    q: int = Field(7, ge=1, le=99)

    def build(self, slope: float):
        return LinearSurface(slope) if self.kind == "linear" else TerminalSurface(slope, self.p, self.q)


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
    """Projection bounds (hierarchical_smc.md §9.3; not printed in the papers, ambiguity A7) and the guard D_min."""

    f: PositiveNumber = Field(1e4, description="N_f: ball radius of theta_f")
    b: PositiveNumber = Field(1e4, description="N_b: ball radius of theta_b")
    rho: PositiveNumber = Field(1e4, description="N_rho: ball radius of theta_rho")
    b_floor: PositiveNumber = Field(0.05, description="delta: theta_b >= delta element-wise")
    d_min: NonNegativeNumber = Field(0.2, description="D_min: guard of the estimated top-surface gain (not in the papers)")
    w: PositiveNumber = Field(1e3, description="N_w: leak threshold of w_hat")
    w_leak: NonNegativeNumber = Field(1.0, description="delta_w: leak rate of w_hat beyond N_w")


class _CommonConfig(Strict):
    surface_slopes: list[PositiveNumber] = Field(description="c_i of the subsystem surfaces, pole first")
    a1: Number = Field(description="hierarchy coefficient of S = a1 s1 + s2 (negative: hierarchical_smc.md §6)")
    k: NonNegativeNumber = Field(description="top-surface gain k (k_2)")
    reaching_gain: NonNegativeNumber = Field(0.0, description="k_s of k_s sat(s_i/eps) in u_eq_i (paper 000)")
    boundary_layer: PositiveNumber = Field(0.03, description="eps of sat(./eps)")
    surface: SurfaceConfig | None = None  # default: terminal for afhtsmc, linear otherwise

    @model_validator(mode="after")
    def _default_surface(self):
        if self.surface is None:
            object.__setattr__(self, "surface", SurfaceConfig(kind="terminal" if self.type == "afhtsmc" else "linear"))
        return self


# --- the core ----------------------------------------------------------------
class HierarchicalSMC(Controller):
    """Model-based hierarchical SMC: the layered law with the plant's true ``f, b`` (hierarchical_smc.md §10)."""

    title = "hierarchical SMC (model-based, true f and b)"

    class Config(_CommonConfig):
        type: Literal["hsmc"]
        switching_gain: NonNegativeNumber = Field(0.0, description="eta of eta sat(S/eps)")
        d_min: NonNegativeNumber = Field(0.0, description="guard |D| >= d_min (0: no guard)")

    def __init__(self, plant, control_period, surface_slopes, a1, k, boundary_layer, d_min,
                 switching_gain=0.0, surface: SurfaceConfig | None = None, reaching_gain=0.0, title=None):
        super().__init__(plant, control_period)
        if not hasattr(plant, "subsystems") or not hasattr(plant, "control_affine"):
            raise ValueError("the hierarchical controllers need an under-actuated SIMO plant (x2' = f1 + b1 u, ...)")
        if len(plant.subsystems) != 2:
            raise ValueError(f"the hierarchical law is written for two subsystems (hierarchical_smc.md §5.3, n = 2); "
                             f"the plant has {len(plant.subsystems)}")
        surface = surface or SurfaceConfig()
        c1, c2 = per_subsystem(surface_slopes, 2)
        self.surface1, self.surface2 = surface.build(c1), surface.build(c2)
        self.terminal = surface.kind == "terminal"
        self.a1 = float(a1)
        #: A_r of S = sum_r A_r s_r (hierarchical_smc.md §4): (a1, 1).
        self.A = np.array([self.a1, 1.0])
        self.k = float(k)
        self.reaching_gain = float(reaching_gain)
        self.eps = float(boundary_layer)
        self.d_min = float(d_min)
        self.switching_gain = float(switching_gain)
        if title:
            self.title = title
        (self._p1, self._v1), (self._p2, self._v2) = plant.subsystems
        self.signal_names = ("s1", "s2", "S", "D_hat", "eta")

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.surface_slopes, config.a1, config.k, config.boundary_layer,
                   config.d_min, config.switching_gain, config.surface, config.reaching_gain)

    def reset(self, batch_shape=()):
        self.signals = np.zeros(tuple(batch_shape) + (len(self.signal_names),))

    # --- hooks ----------------------------------------------------------------
    def estimates(self, x):
        """``(f1, f2, b1, b2, eta)``: here the true model and the fixed switching gain."""
        f, b = self.plant.control_affine(x)
        (f1, f2), (b1, b2) = unstack(f), unstack(b)
        return f1, f2, b1, b2, self.switching_gain

    def compiled_step(self):
        """The law for the compiled closed loop (docs/engine.md) over the plant's compiled ``f, b``, or None
        (the numpy backend, overridden hooks or surfaces: :func:`.simo_steps.hierarchical_smc_part`)."""
        from .simo_steps import hierarchical_smc_part

        return hierarchical_smc_part(self)

    def adapt(self, S, u, phi1, phi2):
        """Advance adaptive parameters by one control period (nothing adapts here)."""

    def extra_signals(self):
        """Values of the signals after the common five, ``(..., k)`` (none here)."""
        return None

    def _saturate(self, z):
        return np.minimum(np.maximum(z / self.eps, -1.0), 1.0)

    # --- the law (hierarchical_smc.md §5.3, explicit n = 2 form) ----------------
    def compute(self, t, x, reference):
        r, r_dot, r_ddot = reference
        state = unstack(x)
        e1_dot, e2_dot = state[self._v1] - r_dot[0], state[self._v2] - r_dot[1]
        s1 = self.surface1.value(state[self._p1] - r[0], e1_dot)
        s2 = self.surface2.value(state[self._p2] - r[1], e2_dot)
        a1 = self.a1
        S = a1 * s1 + s2
        f1, f2, b1, b2, eta = self.estimates(x)
        q1 = self.surface1.equivalent_term(e1_dot) + f1 - r_ddot[0]
        q2 = self.surface2.equivalent_term(e2_dot) + f2 - r_ddot[1]
        if self.reaching_gain:
            q1 = q1 + self.reaching_gain * self._saturate(s1)
            q2 = q2 + self.reaching_gain * self._saturate(s2)
        u_eq1, u_eq2 = -q1 / b1, -q2 / b2
        D = a1 * b1 + b2
        D_guarded = np.minimum(D, -self.d_min) if a1 < 0 else np.maximum(D, self.d_min)
        u = u_eq1 + u_eq2 - (a1 * b1 * u_eq2 + b2 * u_eq1 + self.k * S + eta * self._saturate(S)) / D_guarded
        # Every signal is recorded at time t, before the adaptive step.
        common = stack_last(s1, s2, S, D, eta)
        extra = self.extra_signals()
        self.signals = common if extra is None else np.concatenate([common, extra], axis=-1)
        self.adapt(S, u, self.surface1.factor(e1_dot), self.surface2.factor(e2_dot))
        return u[..., None]

    def plot_panels(self):
        return [("subsystem surfaces", ("s1", "s2")), ("top surface S = a1 s1 + s2", ("S",))]

    #: The top sliding surface, for the ``transition_time`` metric.
    top_surface = "S"
    metric_signals = ("S", "D_hat")

    def run_metrics(self, log, transition_bands=(0.05, 0.01), late_window=10.0) -> dict:
        """Controller metrics of a run: transition times of ``S``, late ``max |S|``, guard activity."""
        from ..metrics import late_max_abs, settling_time  # the same definitions as the outputs'

        t, S = log.t, log[self.top_surface]
        metrics = {f"transition_time_{band:g}": settling_time(t, S, band) for band in transition_bands}
        metrics["transition_time"] = metrics[f"transition_time_{transition_bands[0]:g}"]
        metrics["late_max_abs_S"] = late_max_abs(t, S, late_window)
        if self.d_min > 0 and len(t):
            D = log["D_hat"]
            metrics["guard_active_fraction"] = float(np.mean(D > -self.d_min if self.a1 < 0 else D < self.d_min))
        return metrics


class HierarchicalFuzzySMC(HierarchicalSMC):
    """Adaptive fuzzy hierarchical SMC: HFSMC (paper 001), AFHSMC and AFHTSMC (paper 000).

    Six approximators ``f_hat_i, b_hat_i, rho_hat_i = theta^T xi(x)`` share one fuzzy
    basis on the full state. Adaptive laws (hierarchical_smc.md §9; paper 001 eqs. (34)-(37) with
    ``|S|``, ``|A_r|`` as ambiguity A5; the terminal factor ``phi_r`` of paper 000, A9)::

        theta_f_r'   = gamma_f   S   A_r  phi_r xi(x)
        theta_b_r'   = gamma_b   S   A_r  phi_r xi(x) u
        theta_rho_r' = gamma_rho |S| |A_r| phi_r xi(x)
        w_hat'       = gamma_w |S|   (minus delta_w |S| w_hat once |w_hat| >= N_w, paper 000 eq. (19))

    ``phi_r = 1`` for linear surfaces; ``(9/7)|e_dot_r|^(2/7)`` for the terminal one,
    where it is required (without it paper 000's scenario diverges, §9.2 there). Paper 000
    prints no learning laws at all ("as in [19, 20]"): these are paper 001's laws with
    that factor. Projection onto ``||theta|| <= N`` and ``theta_b >= delta`` (§9.3).
    """

    TITLES = {
        "hfsmc": "HFSMC: hierarchical fuzzy SMC (paper 001)",
        "afhsmc": "AFHSMC: adaptive fuzzy hierarchical SMC (paper 000's comparison)",
        "afhtsmc": "AFHTSMC: adaptive fuzzy hierarchical terminal SMC (paper 000)",
    }
    title = TITLES["hfsmc"]

    class Config(_CommonConfig):
        type: Literal["hfsmc", "afhsmc", "afhtsmc"]
        learning_rates: LearningRates = Field(default_factory=LearningRates)
        initial: InitialParameters = Field(default_factory=InitialParameters)
        bounds: ProjectionBounds = Field(default_factory=ProjectionBounds)
        fuzzy: FuzzyPartition

    #: Rows of the approximator stack.
    ROWS = ("f_hat1", "f_hat2", "b_hat1", "b_hat2", "rho_hat1", "rho_hat2")

    def __init__(self, plant, control_period, surface_slopes, a1, k, boundary_layer, basis,
                 learning_rates: LearningRates, initial: InitialParameters, bounds: ProjectionBounds,
                 surface: SurfaceConfig | None = None, reaching_gain=0.0, title=None, backend=None):
        super().__init__(plant, control_period, surface_slopes, a1, k, boundary_layer, bounds.d_min,
                         surface=surface, reaching_gain=reaching_gain, title=title)
        self.basis = basis
        #: ``numba`` (the compiled law of :mod:`.kernels`) or ``numpy`` (the reference, this module's code).
        self.backend = resolve_backend(backend)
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
        approximators = self.approximators
        tables = basis_tables(basis)
        self._kernel_constants = (
            np.array([self._p1, self._v1, self._p2, self._v2], dtype=np.int64), hierarchical_constants(self),
            *(tables[key] for key in ("kind", "center", "gain", "low", "high", "sizes")),
            self._row_weights, approximators.radius, approximators.floor)
        #: Dimensions of each constant for one run (None: structure, the same in every batch).
        self._kernel_ndims = (None, 1, None, 2, 2, 1, 1, None, 1, 1, 1)
        #: Shapes of the kernel's work arrays, allocated by reset(): scratch is a run's state, never
        #: shared with the controller a batch merged it from (its values would then differ between runs).
        self._scratch_shapes = (tables["kind"].shape, (2, approximators.n_functions))

    @classmethod
    def from_config(cls, config, plant, control_period):
        basis = config.fuzzy.build(plant.n_states)
        return cls(plant, control_period, config.surface_slopes, config.a1, config.k, config.boundary_layer,
                   basis, config.learning_rates, config.initial, config.bounds, config.surface,
                   config.reaching_gain, cls.TITLES[config.type])

    def reset(self, batch_shape=()):
        super().reset(batch_shape)
        self.approximators.reset(batch_shape)
        surface_methods = ("value", "factor", "equivalent_term")
        self._compiled = compiled_law_applies(
            self, HierarchicalFuzzySMC, ("estimates", "adapt", "extra_signals", "_saturate"),
            [(s, type(s) if type(s) in (LinearSurface, TerminalSurface) else None, surface_methods)
             for s in (self.surface1, self.surface2)])
        if self._compiled:
            self._kernel_args = per_simulation(self._kernel_constants, self._kernel_ndims,
                                               int(np.prod(batch_shape, dtype=int)))
            self._scratch = tuple(np.zeros(shape) for shape in self._scratch_shapes)
        self.w_hat = np.broadcast_to(self.w_initial, tuple(batch_shape)).astype(float).copy()[()]

    def compute(self, t, x, reference):
        if not self._compiled:  # the numpy reference, or hooks of a subclass or an ablation
            return super().compute(t, x, reference)
        return self._compute_compiled(np.asarray(x, dtype=float), reference)

    def _compute_compiled(self, x, reference):
        """The same law as the numpy reference, one kernel call for the whole batch (:mod:`.kernels`).

        The kernel advances the approximators' own arrays in place, through views; it holds each
        adaptive step back until the next call (:attr:`AdaptiveApproximators.pending`).
        """
        batch, approximators = x.shape[:-1], self.approximators
        n, rules = approximators.n_functions, self.basis.n_rules
        theta, norms = approximators._theta, approximators._norms
        if not (theta.flags.c_contiguous and isinstance(norms, np.ndarray) and norms.flags.c_contiguous):
            approximators._theta = theta = np.ascontiguousarray(theta, dtype=float)
            approximators._norms = norms = np.ascontiguousarray(norms, dtype=float)
        w_hat = np.array(self.w_hat, dtype=float).reshape(-1)
        u, signals = np.empty(w_hat.shape[0]), np.empty((w_hat.shape[0], N_HIERARCHICAL_SIGNALS))
        r, r_dot, r_ddot = reference
        hierarchical_fuzzy_step(flat(x).reshape(-1, x.shape[-1]), flat(r), flat(r_dot), flat(r_ddot),
                                *self._kernel_args, theta.reshape(-1, n, rules), w_hat, norms.reshape(-1, n),
                                approximators.pending.reshape(-1, n + 1), approximators.bases.reshape(-1, 2, rules),
                                u, signals, *self._scratch)
        self.w_hat = w_hat.reshape(batch)[()]
        self.signals = signals.reshape(batch + (N_HIERARCHICAL_SIGNALS,))
        return u.reshape(batch + (1,))

    def compiled_step(self) -> CompiledPart | None:
        """The law for the compiled closed loop (docs/engine.md), after ``reset(())``; None where
        :meth:`compute` runs the numpy reference (that backend, or overridden hooks).

        The adaptive state it advances is this object's own: ``theta``, the norms and the pending
        step through views with a batch axis of one, ``w_hat`` as a 0-d view of a one-element array.
        """
        approximators = self.approximators
        if not self._compiled or approximators.theta.ndim != 2:
            return None
        approximators.theta = theta = np.ascontiguousarray(approximators.theta, dtype=float)
        approximators.norms = norms = np.array(approximators.norms, dtype=float)
        w_hat = np.array(self.w_hat, dtype=float).reshape(1)
        self.w_hat = w_hat.reshape(())
        return CompiledPart(hierarchical_fuzzy_run_step, (
            *self._kernel_args, theta.reshape((1,) + theta.shape), w_hat, norms.reshape(1, -1),
            approximators.pending.reshape(1, -1), approximators.bases.reshape((1,) + approximators.bases.shape),
            *self._scratch))

    def estimates(self, x):
        self._xi = xi = self.basis(x)
        self._estimate = self.approximators.estimate(xi)
        f1, f2, b1, b2, rho1, rho2 = unstack(self._estimate)
        return f1, f2, b1, b2, self.w_hat + abs(self.a1) * rho1 + rho2

    def extra_signals(self):
        return np.concatenate([self.w_hat[..., None], self._estimate, self.approximators.norms], axis=-1)

    def adapt(self, S, u, phi1, phi2):
        abs_S = abs(S)
        if self.terminal:  # the subsystems' estimation errors enter S_dot weighted by phi_r
            f1, f2 = S * phi1, S * phi2
            factors = stack_last(f1, f2, f1 * u, f2 * u, abs_S * phi1, abs_S * phi2)
        else:
            Su = S * u
            factors = stack_last(S, S, Su, Su, abs_S, abs_S)
        self.approximators.update(self._row_weights * factors, self._xi, self.dt)
        leak = (abs(self.w_hat) >= self.w_bound) * self.w_leak
        self.w_hat = self.w_hat + self.dt * (self.gamma_w - leak * self.w_hat) * abs_S

    def plot_panels(self):
        return super().plot_panels() + [("estimated gains b_hat", ("b_hat1", "b_hat2"))]

# ``controller.type`` names of this module's controllers (fuzzy_sm.registry).
CONTROLLERS.register("hsmc", HierarchicalSMC)
CONTROLLERS.register("hfsmc", HierarchicalFuzzySMC)
CONTROLLERS.register("afhsmc", HierarchicalFuzzySMC, label="AFHSMC: adaptive fuzzy hierarchical SMC (paper 000)")
CONTROLLERS.register("afhtsmc", HierarchicalFuzzySMC,
                     label="AFHTSMC: adaptive fuzzy hierarchical terminal SMC (paper 000)")
