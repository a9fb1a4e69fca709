"""Decoupled sliding-mode control of the double inverted pendulum on a cart (paper 003).

docs/controllers/decoupled_smc.md §3 (framework) and §6-§7 (the network). Regulation to the
origin, ``e = x``. Three subsystem surfaces, folded into one through an
intermediate variable ``lambda``::

    s1 = c1 (x1 - lambda) + x2,     s2 = c2 x3 + x4,     s_c = c_c x5 + x6

* ``surface: paper`` (§3.1, as printed): ``lambda = sigma sat(l) lambda_u`` with the
  switch ``l = s_c/Phi_c`` if ``|s2| <= s_t`` else ``s2/Phi_2``. Its zero dynamics have
  a root with positive real part in both modes, whatever the sign (§3.3,
  :func:`zero_dynamics`): this surface **cannot** stabilise the plant, and
  ``scenarios/dip_paper_dsmc.yaml`` shows it falling.
* ``surface: summed`` (§3.4, the project's correction and default):
  ``lambda = lambda_u sat(s2/Phi_2 + s_c/Phi_c)``, gains placed for stable zeros.

``lambda_dot`` depends on ``u`` (through ``s2_dot`` or ``s_c_dot``); it is solved
analytically (§3.2): with ``lambda_dot = G2 s2_dot + Gc s_c_dot``,
``D = b1 - c1 (G2 b2 + Gc b3)`` is ``d s1_dot / du`` and

* :class:`DecoupledSMC` (§4): ``u = [-c1 x2 - f1 + c1 (G2 (c2 x4 + f2) + Gc (c_c x6 + f3)) - K sat(s1/phi)] / D``
  with the model's ``f, b``;
* :class:`TET2FNNControl` (§6-§8, §5): model-free, ``u = u_TET2FNN + u_rc`` with the
  network of :mod:`fuzzy_sm.fuzzy.type2` on the clipped surfaces and the adaptive
  robust compensator ``u_rc = -sgn(D0) Xi sat(s1/eps)``, ``Xi' = zeta |s1|``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from .._arrays import stack_last, unstack
from ..fuzzy.kernels import flat, per_simulation, resolve_backend
from ..fuzzy.type2 import GROUPS, TET2FNN, preset
from ..fuzzy.type2_kernels import SET_GROUPS
from ..registry import CONTROLLERS
from ..schema import MAX_SETS_PER_INPUT, NonNegativeNumber, Number, PositiveNumber, Strict
from .base import Controller, compiled_law_applies, saturate
from . import simo_steps
from .decoupled_kernels import decoupled_smc_step, surface_constants, tet2fnn_control_step

_D_FLOOR = 1e-3  # |D| is kept at least this (decoupled_smc.md §3.2)


class SurfaceConfig(Strict):
    """Paper 003's decoupled surface: the printed switch or the corrected summed saturation."""

    kind: Literal["paper", "summed"] = "summed"
    c1: PositiveNumber = 23.0
    c2: PositiveNumber = 4.2
    c_cart: PositiveNumber = Field(0.36, description="c_lambda of s_c = c_c x5 + x6")
    phi2: PositiveNumber = Field(1.5, description="Phi_2")
    phi_cart: PositiveNumber = Field(12.0, description="Phi_lambda")
    lambda_max: PositiveNumber = Field(0.547, description="lambda_u, 0 < lambda_u < 1")
    switch: PositiveNumber = Field(0.5, description="s_t of the paper's switch (paper surface only)")
    sign: Literal[1, -1] = Field(1, description="sigma of the paper's lambda (printed +1; paper surface only)")
    lambda_dot: Literal["analytic", "none"] = Field("analytic", description="lambda_dot solved exactly, or ignored")
    # The defaults are the corrected gains (decoupled_smc.md §3.4, ambiguity 10). The printed ones (§3.1),
    # for kind: paper, are c1 = 5, c2 = 20, c_cart = 0.6, phi2 = 25, phi_cart = 5, lambda_max = 0.547.


class DecoupledSurface:
    """``s1, s2, s_c``, ``lambda`` and the gains ``G2, Gc`` of ``lambda_dot`` (batch-first)."""

    def __init__(self, config: SurfaceConfig):
        self.config = config
        self.kind = config.kind
        self.c1, self.c2, self.cc = config.c1, config.c2, config.c_cart
        self.phi2, self.phic, self.lu = config.phi2, config.phi_cart, config.lambda_max
        self.analytic = config.lambda_dot == "analytic"

    def __call__(self, x):
        """``(s1, s2, s_c, lambda, G2, Gc)``."""
        x1, x2, x3, x4, x5, x6 = unstack(x)
        s2 = self.c2 * x3 + x4
        sc = self.cc * x5 + x6
        if self.kind == "summed":
            level = s2 / self.phi2 + sc / self.phic
            linear = np.abs(level) < 1.0
            lam = self.lu * saturate(level)
            G2 = np.where(linear, self.lu / self.phi2, 0.0)
            Gc = np.where(linear, self.lu / self.phic, 0.0)
        else:
            sigma, pole2 = self.config.sign, np.abs(s2) > self.config.switch
            level = np.where(pole2, s2 / self.phi2, sc / self.phic)
            linear = np.abs(level) < 1.0
            lam = sigma * saturate(level) * self.lu
            G2 = np.where(pole2 & linear, sigma * self.lu / self.phi2, 0.0)
            Gc = np.where(~pole2 & linear, sigma * self.lu / self.phic, 0.0)
        if not self.analytic:
            G2, Gc = 0.0 * G2, 0.0 * Gc
        s1 = self.c1 * (x1 - lam) + x2
        return s1, s2, sc, lam, G2, Gc

    def linear_gain(self, mode: str | None = None) -> np.ndarray:
        """``C`` of the linearised ``s1 = C x`` about the upright state (in the given branch of the paper's switch)."""
        c1 = self.c1
        if self.kind == "summed":
            g2, gc = self.lu / self.phi2, self.lu / self.phic
        else:
            sigma = self.config.sign
            g2 = sigma * self.lu / self.phi2 if mode == "pole2" else 0.0
            gc = sigma * self.lu / self.phic if mode != "pole2" else 0.0
        return np.array([c1, 1.0, -c1 * g2 * self.c2, -c1 * g2, -c1 * gc * self.cc, -c1 * gc])


def zero_dynamics(A, B, C, reaching=5.0) -> np.ndarray:
    """Eigenvalues of the linear plant under ideal sliding on ``s = C x`` with ``s_dot = -k s``.

    ``u = -(C A x + k C x) / (C B)``: the closed loop's eigenvalues are the transmission
    zeros of ``(A, B, C)`` plus ``-k`` (decoupled_smc.md §3.3).
    """
    C = np.asarray(C, dtype=float)[None, :]
    closed = A - B @ ((C @ A + reaching * C) / (C @ B))
    return np.linalg.eigvals(closed)


class _DecoupledBase(Controller):
    def __init__(self, plant, control_period, surface: SurfaceConfig):
        super().__init__(plant, control_period)
        if getattr(plant, "model_name", None) != "double_pendulum_cart":
            raise ValueError("the decoupled controllers of paper 003 are written for the double pendulum on a cart")
        self.surface = DecoupledSurface(surface)
        self.signal_names = ("s1", "s2", "s_cart", "lambda", "D")

    def plot_panels(self):
        return [("surfaces s1 = c1 (x1 - lambda) + x2, s2, s_cart", ("s1", "s2", "s_cart")),
                ("intermediate variable lambda", ("lambda",))]

    @staticmethod
    def _guard(D):
        return np.where(np.abs(D) < _D_FLOOR, np.where(D < 0, -_D_FLOOR, _D_FLOOR), D)


class DecoupledSMC(_DecoupledBase):
    """Paper 003's classical decoupled SMC (decoupled_smc.md §4), on the paper's or the corrected surface."""

    title = "decoupled SMC (paper 003)"

    class Config(Strict):
        type: Literal["dsmc"]
        surface: SurfaceConfig = Field(default_factory=SurfaceConfig)
        K: NonNegativeNumber = Field(20.0, description="switching gain of -K sat(s1/phi)")
        boundary_layer: PositiveNumber = Field(0.5, description="phi")
        nominal: dict[str, Number] = Field(default_factory=dict, description="plant parameters of f, b")

    def __init__(self, plant, control_period, surface, K, boundary_layer, backend=None):
        super().__init__(plant, control_period, surface)
        #: ``numba`` (the compiled law of :mod:`.decoupled_kernels`) or ``numpy`` (the reference, this class's code).
        self.backend = resolve_backend(backend)
        self.K, self.phi = float(K), float(boundary_layer)
        self._surface_constants = surface_constants(self.surface)
        self.title = f"decoupled SMC, {surface.kind} surface (paper 003)"

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.surface, config.K, config.boundary_layer)

    def reset(self, batch_shape=()):
        self._compiled = compiled_law_applies(self, DecoupledSMC, ("_guard",),
                                              [(self.surface, DecoupledSurface, ("__call__",))])
        if self._compiled:  # one row of constants per simulation (a sweep's batch may vary them)
            self._kernel_args = per_simulation((self._surface_constants, self.K, self.phi), (1, 0, 0),
                                               int(np.prod(batch_shape, dtype=int)))
        self.signals = np.zeros(tuple(batch_shape) + (len(self.signal_names),))

    def compute(self, t, x, reference):
        if self._compiled:
            x = flat(x)
            batch = x.shape[:-1]
            f, b = self.plant.control_affine(x)  # the model's f, b (numpy); the law compiled
            u, signals = np.empty(batch), np.empty(batch + (len(self.signal_names),))
            K, phi = self._kernel_args[1:]
            decoupled_smc_step(x.reshape(-1, x.shape[-1]), self._kernel_args[0], K, phi, _D_FLOOR,
                               flat(f).reshape(-1, 3), flat(b).reshape(-1, 3), u.reshape(-1),
                               signals.reshape(-1, signals.shape[-1]))
            self.signals = signals
            return u[..., None]
        s1, s2, sc, lam, G2, Gc = self.surface(x)
        _, x2, _, x4, _, x6 = unstack(x)
        f, b = self.plant.control_affine(x)
        (f1, f2, f3), (b1, b2, b3) = unstack(f), unstack(b)
        c1 = self.surface.c1
        D = self._guard(b1 - c1 * (G2 * b2 + Gc * b3))
        numerator = (-c1 * x2 - f1 + c1 * (G2 * (self.surface.c2 * x4 + f2) + Gc * (self.surface.cc * x6 + f3))
                     - self.K * saturate(s1 / self.phi))
        self.signals = stack_last(s1, s2, sc, lam, D)
        return (numerator / D)[..., None]

    def compiled_step(self):
        """The law for the compiled closed loop (:func:`.simo_steps.decoupled_smc`), after ``reset(())``;
        ``None`` where :meth:`compute` runs the numpy reference or the plant has no compiled ``f, b``."""
        if not self._compiled or not simo_steps.law_is_the_class_own(self, DecoupledSMC) or self.signals.ndim != 1:
            return None
        return simo_steps.decoupled_smc_part(self, _D_FLOOR)


class TET2FNNConfig(Strict):
    preset: Literal["normalized", "paper_table2"] = "normalized"
    sets: int = Field(5, ge=1, le=MAX_SETS_PER_INPUT, description="n_q, sets per input (paper 003 uses 5)")
    input_scales: tuple[PositiveNumber, PositiveNumber, PositiveNumber] = (1.0, 1.0, 1.0)
    learning_rate: NonNegativeNumber | dict[str, NonNegativeNumber] = Field(0.01, description="eta, per group or one")
    clamp: bool | None = Field(None, description="the bounds of decoupled_smc.md §7.3 (default: on for normalized)")


class CompensatorConfig(Strict):
    """The adaptive robust compensator u_rc = -sgn(D0) Xi sat(s1/eps), Xi' = zeta |s1| (decoupled_smc.md §5)."""

    initial: NonNegativeNumber = Field(50.0, description="Xi(0) [N] (printed 0.5, which cannot hold the DIP)")
    rate: NonNegativeNumber = Field(1.0, description="zeta_Xi [1/s] (printed 0.01)")
    boundary_layer: NonNegativeNumber = Field(1.0, description="eps (0: sgn)")


class TET2FNNControl(_DecoupledBase):
    """Paper 003's controller: the TET2FNN plus the adaptive robust compensator, model-free."""

    title = "TET2FNN + robust compensator (paper 003)"

    class Config(Strict):
        type: Literal["tet2fnn"]
        surface: SurfaceConfig = Field(default_factory=SurfaceConfig)
        use_nn: bool = Field(True, description="false: the compensator alone (the ablation)")
        network: TET2FNNConfig = Field(default_factory=TET2FNNConfig)
        compensator: CompensatorConfig = Field(default_factory=CompensatorConfig)
        ds_du_sign: Literal[1, -1] = Field(-1, description="sgn(D0): d s1_dot / du at upright (-1 here)")

    def __init__(self, plant, control_period, surface, use_nn, network: TET2FNNConfig, compensator, ds_du_sign,
                 backend=None):
        super().__init__(plant, control_period, surface)
        #: ``numba`` (the compiled law of :mod:`.decoupled_kernels`) or ``numpy`` (the reference, this class's code).
        self.backend = resolve_backend(backend)
        self.use_nn = use_nn
        clamp = network.clamp if network.clamp is not None else network.preset == "normalized"
        self.net = TET2FNN(preset(network.preset, 3, network.sets, 1), clamp=clamp)
        rates = network.learning_rate
        self.rates = {g: float(rates if not isinstance(rates, dict) else rates.get(g, 0.0)) for g in GROUPS}
        if isinstance(rates, dict) and set(rates) - set(GROUPS):
            raise ValueError(f"unknown learning-rate groups {sorted(set(rates) - set(GROUPS))}; expected {GROUPS}")
        self.scales = np.array(network.input_scales)
        self.xi0, self.zeta, self.eps = compensator.initial, compensator.rate, compensator.boundary_layer
        self.sign = float(ds_du_sign)
        self.signal_names = self.signal_names[:4] + ("u_nn", "u_rc", "Xi_hat")
        if not use_nn:
            self.title = "robust compensator only (paper 003's ablation)"
        self._kernel_constants = (surface_constants(self.surface), bool(use_nn), self.scales,
                                  np.array([self.rates[g] for g in GROUPS]), self.sign, bool(clamp), self.dt,
                                  self.zeta, self.eps)

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.surface, config.use_nn, config.network, config.compensator,
                   config.ds_du_sign)

    def reset(self, batch_shape=()):
        self._compiled = compiled_law_applies(self, TET2FNNControl, (), [
            (self.surface, DecoupledSurface, ("__call__",)),
            (self.net, TET2FNN, ("forward", "learn", "gradients", "apply_bounds"))])
        if self._compiled:  # one row of constants per simulation (a sweep's batch may vary them)
            self._kernel_args = per_simulation(self._kernel_constants, (1, None, 1, 1, 0, None, 0, 0, 0),
                                               int(np.prod(batch_shape, dtype=int)))
        self.net.reset(batch_shape)
        self.xi = np.broadcast_to(self.xi0, tuple(batch_shape)).astype(float).copy()[()]
        self.signals = np.zeros(tuple(batch_shape) + (len(self.signal_names),))
        # The kernel advances the network's parameters packed; its groups are views of the packs.
        p = self.net.p
        self._sets = np.stack([getattr(p, name) for name in SET_GROUPS], axis=-3)
        self._weights = np.stack([p.omega, p.chi], axis=-3)
        for i, name in enumerate(SET_GROUPS):
            setattr(p, name, self._sets[..., i, :, :])
        p.omega, p.chi = self._weights[..., 0, :, :], self._weights[..., 1, :, :]

    def compute(self, t, x, reference):
        if self._compiled:
            return self._compute_compiled(flat(x))
        s1, s2, sc, lam, _, _ = self.surface(x)
        switching = np.sign(s1) if self.eps == 0 else saturate(s1 / self.eps)
        u_rc = -self.sign * self.xi * switching
        if self.use_nn:
            inputs = np.clip(stack_last(s1, s2, sc) / self.scales, -1.0, 1.0)
            u_nn = self.net.forward(inputs)[..., 0]
            self.net.learn(s1, self.rates, self.sign)
        else:
            u_nn = 0.0 * s1
        self.signals = stack_last(s1, s2, sc, lam, u_nn, u_rc, self.xi)
        self.xi = self.xi + self.dt * self.zeta * np.abs(s1)
        return (u_nn + u_rc)[..., None]

    def _compute_compiled(self, x):
        """The same law as :meth:`compute`'s numpy code, one kernel call for the batch."""
        batch = x.shape[:-1]
        xi = np.array(self.xi, dtype=float).reshape(-1)
        u, signals = np.empty(xi.shape[0]), np.empty((xi.shape[0], len(self.signal_names)))
        tet2fnn_control_step(x.reshape(-1, x.shape[-1]), *self._kernel_args,
                             self._sets.reshape((-1,) + self._sets.shape[-3:]),
                             self._weights.reshape((-1,) + self._weights.shape[-3:]), xi, u, signals)
        self.xi = xi.reshape(batch)[()]
        self.signals = signals.reshape(batch + (len(self.signal_names),))
        return u.reshape(batch + (1,))

    def compiled_step(self):
        """The law for the compiled closed loop (:func:`.simo_steps.tet2fnn`), after ``reset(())``; ``None``
        where :meth:`compute` runs the numpy reference. The network's packs and ``Xi`` advance in place."""
        if not self._compiled or not simo_steps.law_is_the_class_own(self, TET2FNNControl) or self.signals.ndim != 1:
            return None
        return simo_steps.tet2fnn_part(self)

    def plot_panels(self):
        return super().plot_panels() + [("control parts: network and compensator", ("u_nn", "u_rc")),
                                        ("compensator gain Xi_hat", ("Xi_hat",))]

# ``controller.type`` names of this module's controllers (fuzzy_sm.registry).
CONTROLLERS.register("dsmc", DecoupledSMC)
CONTROLLERS.register("tet2fnn", TET2FNNControl)
