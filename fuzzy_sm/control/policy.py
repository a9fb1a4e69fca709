"""A controller as a policy of a :mod:`fuzzy_sm.envs` environment (docs/envs.md).

An environment's observation carries what :meth:`Controller.compute` reads: the
control instant ``t``, the paper's state ``x`` and the reference sample; the policy
hands them to the controller and returns its ``u`` as the action. The keys are named
here, in the controllers' layer, so that the environment (which builds on the
scenario) and the policy agree on one spelling.
"""

from __future__ import annotations

import numpy as np

from ..sim.references import ReferenceSample

#: The control instant ``t = k T`` [s], shape ``()``.
TIME = "time"
#: The paper's state ``x``, shape ``(n_states,)``, in the plant's ``state_names`` order.
STATE = "state"
#: The reference sample ``r, r_dot, r_ddot`` at ``t``, each ``(n_outputs,)``, in ``output_names`` order.
REFERENCE, REFERENCE_RATE, REFERENCE_ACCELERATION = "reference", "reference_rate", "reference_acceleration"


class ControllerPolicy:
    """``policy(time_step) -> u``: a controller driven by an environment's time steps.

    The first time step of an episode (``time_step.first()``) restarts the
    controller (:meth:`~fuzzy_sm.control.base.Controller.reset`, batch shape ``()``);
    every call then returns ``controller.compute(t, x, r)`` for the observation's
    instant, state and reference, as the actuator command a run writes into ``ctrl``
    for it; the call also advances the controller's adaptive parameters by one
    control period, exactly as in a run (docs/envs.md).
    """

    def __init__(self, controller):
        self.controller = controller
        plant = controller.plant
        # The action is the actuator command: a run writes ``ctrl = u / gear`` where the plant says what
        # its actuators' gear is (the same division here, so the command is the run's to the bit); a plant
        # whose inputs are body wrenches takes u itself.
        wrenched = getattr(plant, "inputs_as_wrenches", False)
        self._gear = None if wrenched else getattr(plant, "actuator_gear", None)

    def __call__(self, time_step) -> np.ndarray:
        """The action for ``time_step`` (a ``dm_env.TimeStep``), ``(n_inputs,)`` float64, a fresh array.

        ``observation`` must hold the keys of this module (an environment of :mod:`fuzzy_sm.envs`).
        """
        observation = time_step.observation
        if time_step.first():
            self.controller.reset(())
        reference = ReferenceSample(np.asarray(observation[REFERENCE], dtype=float),
                                    np.asarray(observation[REFERENCE_RATE], dtype=float),
                                    np.asarray(observation[REFERENCE_ACCELERATION], dtype=float))
        u = self.controller.compute(float(observation[TIME]), np.asarray(observation[STATE], dtype=float), reference)
        if self._gear is not None:
            return u / self._gear
        return np.array(u, dtype=float)  # a copy: a controller may hand out a buffer it overwrites next call

    def __repr__(self) -> str:
        return f"<ControllerPolicy of {type(self.controller).__name__}>"


__all__ = ["REFERENCE", "REFERENCE_ACCELERATION", "REFERENCE_RATE", "STATE", "TIME", "ControllerPolicy"]
