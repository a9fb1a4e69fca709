"""A plugin: a super-twisting sliding-mode controller with a compiled step, at the bundled controllers' speed.

Run it on the bundled cart-pole, with no edit to fuzzy_sm::

    fuzzy-sm run docs/examples/super_twisting.yaml --plugin docs/examples/super_twisting.py

``run.json`` then says ``"engine": {"path": "compiled", "reason": null}``. The controller
has both forms of its law (docs/examples/README.md, "A compiled step"):

* :meth:`SuperTwistingSMC.compute`, numpy and batch-first: what a sweep on
  ``mujoco.batch`` and ``FUZZY_SM_BACKEND=numpy`` run, and the reference;
* :meth:`SuperTwistingSMC.compiled_step`, the same arithmetic for one simulation as a
  numba function (:func:`super_twisting_step`), which the compiled closed loop calls
  once per control period without returning to Python.

The law (Levant's super-twisting algorithm on the aggregated surface of a hierarchical
SMC, docs/controllers/hierarchical_smc.md): per tracked output ``s_i = c_i e_i + e_dot_i``
(``e = x_out - r``), ``S = a1 s1 + s2``, and

    u = -k1 sqrt(|S|) sign(S) + v,        v' = -k2 sign(S)

with ``k1, k2`` taking the sign of ``dS/du`` (``direction``: on the cart-pole near upright
``a1 b1 + b2 < 0`` for ``a1 = -1.1``, docs/models/cartpole.md §6, so ``direction: -1``).

``v`` advanced by one explicit Euler step of the control period after ``u`` is computed
(the order every controller here follows). The discontinuity acts on ``v'`` only, so
``u`` is continuous: no boundary layer is needed.
"""

from typing import Literal

import numpy as np

from fuzzy_sm import register_controller
from fuzzy_sm.compiled import CompiledPart
from fuzzy_sm.control import Controller
from fuzzy_sm.control.base import TracksOutputs
from fuzzy_sm.fuzzy.kernels import njit
from fuzzy_sm.schema import Number, PositiveNumber, Strict


@njit
def super_twisting_step(t, x, r, r_dot, r_ddot, u, signals, outputs, rates, slopes, a1, k1, k2, dt, v):
    """One control period of :meth:`SuperTwistingSMC.compute` for one simulation, in its order of operations.

    Parameters (the loop's seven, then ``CompiledPart.args`` in order)
    ------------------------------------------------------------------
    t : float64
    x : float64 (n_states,)                 the paper's state, read
    r, r_dot, r_ddot : float64 (2,)         the reference of the two outputs, read
    u : float64 (1,)                        written: the force
    signals : float64 (4,)                  written: s1, s2, S, v
    outputs, rates : int64 (2,)             the columns of x of the outputs and of their rates
    slopes : float64 (2,)                   c1, c2
    a1, k1, k2, dt : float                  constants (k1, k2 carry the sign of the control direction)
    v : float64 (1,)                        the integral term: the controller's own array, advanced in place
    """
    s1 = slopes[0] * (x[outputs[0]] - r[0]) + (x[rates[0]] - r_dot[0])
    s2 = slopes[1] * (x[outputs[1]] - r[1]) + (x[rates[1]] - r_dot[1])
    surface = a1 * s1 + s2
    sign = np.sign(surface)
    u[0] = -k1 * np.sqrt(np.abs(surface)) * sign + v[0]
    signals[0], signals[1], signals[2], signals[3] = s1, s2, surface, v[0]
    v[0] = v[0] - dt * k2 * sign


class SuperTwistingSMC(TracksOutputs, Controller):
    """Super-twisting SMC on ``S = a1 s1 + s2`` (two tracked outputs, one input): a plugin with a compiled step."""

    title = "super-twisting SMC (a plugin)"

    class Config(Strict):  # the scenario's `controller:` block; `type` names the controller
        type: Literal["super_twisting"]
        surface_slopes: tuple[PositiveNumber, PositiveNumber]  # c1, c2
        a1: Number  # S = a1 s1 + s2
        k1: PositiveNumber  # gain of sqrt(|S|) sign(S)
        k2: PositiveNumber  # gain of the integral of sign(S)
        direction: Literal[-1, 1] = 1  # the sign of dS/du = a1 b1 + b2 (the cart-pole's is negative near upright)

    def __init__(self, plant, control_period, surface_slopes, a1, k1, k2, direction=1):
        super().__init__(plant, control_period)
        if len(plant.output_names) != 2 or plant.n_inputs != 1:
            raise ValueError("super_twisting needs a plant with two tracked outputs and one input (the cart-pole)")
        self.slopes = np.array(surface_slopes, dtype=float)
        # u must push S towards zero: the gains take the sign of dS/du
        self.a1, self.k1, self.k2 = float(a1), float(direction * k1), float(direction * k2)
        self._init_tracking(plant)
        self.signal_names = ("s1", "s2", "S", "v")

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.surface_slopes, config.a1, config.k1, config.k2, config.direction)

    def reset(self, batch_shape=()):
        shape = tuple(batch_shape)
        self.v = np.zeros(shape + (1,))  # the integral term, (..., 1): a single run's is the step's own array
        self.signals = np.zeros(shape + (len(self.signal_names),))

    def compute(self, t, x, reference):
        e, e_dot = self.errors(x, reference)  # (..., 2) each
        s = self.slopes * e + e_dot  # s_i = c_i e_i + e_dot_i, the products and sums of the step
        surface = self.a1 * s[..., 0] + s[..., 1]
        sign = np.sign(surface)
        u = -self.k1 * np.sqrt(np.abs(surface)) * sign + self.v[..., 0]
        self.signals = np.stack([s[..., 0], s[..., 1], surface, self.v[..., 0]], axis=-1)
        self.v = self.v - (self.dt * self.k2 * sign)[..., None]
        return u[..., None]

    def compiled_step(self):
        # After reset(()): the constants as the step's types (int64 columns, float64 arrays, floats) and
        # self.v itself, which the step advances in place, so that self holds what compute would leave.
        return CompiledPart(super_twisting_step, (
            self._outputs.astype(np.int64), self._rates.astype(np.int64), np.ascontiguousarray(self.slopes),
            self.a1, self.k1, self.k2, self.dt, self.v))

    def plot_panels(self):
        return [("sliding surfaces", ("s1", "s2", "S")), ("integral term v", ("v",))]


register_controller(SuperTwistingSMC, "super_twisting")
