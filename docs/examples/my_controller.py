"""A plugin: a fuzzy sliding-mode controller and a metric of your own, for any fully actuated plant.

Run it on the bundled two-link arm, with no edit to fuzzy_sm::

    fuzzy-sm run docs/examples/my_controller.yaml --plugin docs/examples/my_controller.py

or from Python: ``fuzzy_sm.load_plugin("docs/examples/my_controller.py")``.

The controller's contract (:class:`fuzzy_sm.control.Controller`): it sees the paper's
state ``x`` ``(..., n_states)``, the time and the reference sample (``value``, ``rate``,
``acceleration``, each ``(..., n_outputs)``), never MuJoCo, and returns ``u``
``(..., n_inputs)``, held over one control period. Everything is batch-first: a
single run is a batch of shape ``()``, a sweep a batch of ``(B,)``.

It has no compiled step, so its runs take the Python path (``run.json``:
``"engine": {"path": "interpreted", ...}``, said once on stderr), several times slower than
the bundled controllers; ``docs/examples/super_twisting.py`` adds the compiled step that
puts a plugin on the compiled closed loop (docs/examples/README.md, "A compiled step").
"""

from typing import Literal

import numpy as np

from fuzzy_sm import register_controller, register_metric
from fuzzy_sm.control import Controller
from fuzzy_sm.control.base import TracksOutputs
from fuzzy_sm.fuzzy import FuzzyBasis, Gaussian
from fuzzy_sm.schema import PositiveNumber, Strict, per_subsystem


class BoundaryLayerSMC(TracksOutputs, Controller):
    """A fuzzy SMC: per joint, u = -(k f(s / phi) + d s) on the surface s = lambda e + e_dot.

    f is a five-rule fuzzy system of the scaled surface z = s / phi (Gaussian sets
    NB, NS, ZE, PS, PB; singleton consequents -1, -0.5, 0, 0.5, 1; centre-average
    defuzzification): a smooth switching term in place of sign(s).
    """

    title = "fuzzy boundary-layer SMC (a plugin)"

    class Config(Strict):  # the scenario's `controller:` block, validated; `type` names the controller
        type: Literal["boundary_layer_smc"]
        lam: PositiveNumber | list[PositiveNumber]
        k: PositiveNumber | list[PositiveNumber]
        d: PositiveNumber | list[PositiveNumber] = 10.0
        phi: PositiveNumber = 0.05

    def __init__(self, plant, control_period, lam, k, d, phi):
        super().__init__(plant, control_period)
        n = len(plant.output_names)
        self.lam, self.k, self.d = (np.array(per_subsystem(v, n)) for v in (lam, k, d))
        self.phi = phi
        self.rules = FuzzyBasis([[Gaussian(c, 0.4) for c in (-1.0, -0.5, 0.0, 0.5, 1.0)]])  # xi(z) (..., 5)
        self.consequents = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
        self._init_tracking(plant)
        self.signal_names = tuple(f"s{i + 1}" for i in range(n))  # logged, plotted, in trajectory.csv

    @classmethod
    def from_config(cls, config, plant, control_period):
        return cls(plant, control_period, config.lam, config.k, config.d, config.phi)

    def reset(self, batch_shape=()):
        self.signals = np.zeros(tuple(batch_shape) + (len(self.signal_names),))

    def compute(self, t, x, reference):
        e, e_dot = self.errors(x, reference)  # (..., n_outputs) each
        s = self.lam * e + e_dot
        z = np.clip(s / self.phi, -1.0, 1.0)[..., None]  # (..., n_outputs, 1): one fuzzy input per joint
        switching = self.rules(z) @ self.consequents  # (..., n_outputs)
        self.signals = s
        return -(self.k * switching + self.d * s)

    def plot_panels(self):
        return [("sliding surfaces", self.signal_names)]


register_controller(BoundaryLayerSMC, "boundary_layer_smc")

# A metric of every tracked output's error e (n,): the mean of |e|, shown in compare's table too.
register_metric("mean_abs_error", lambda t, e, context: float(np.mean(np.abs(e))) if len(e) else None,
                label="mean |e|", row="mean |e|", rank=7)
