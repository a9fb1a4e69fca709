"""Cross-check an analytic plant against MuJoCo over random states.

Used by ``fuzzy-sm validate MODEL`` (so that whoever edits an MJCF file can see
at once whether the analytic model still equals the physics) and by the tests.
Each check reports its worst error over all samples, measured as
``|MuJoCo - analytic| / max(1, |analytic|)``: absolute for small values, relative
for large ones (accelerations of a light link reach 1e3).

* ``paper``: ``qacc`` after ``mj_forward`` vs the paper's printed equations
  (``f + b u`` of the SIMO papers, Appendix A of paper 002), where the plant has them
  (a family plant's ``f + b u``, what the controllers use; its ``check_names`` says so);
* ``lagrange``: vs ``M(q)^-1 (B u - bias + passive)``;
* ``mass``: ``mj_fullM`` vs ``M(q)``; ``bias``: ``qfrc_bias`` vs ``bias(q, qdot)``;
* ``disturbance``: the papers' acceleration disturbance d written as body wrenches
  into ``xfrc_applied`` shifts ``qacc`` by exactly d (mapped to MuJoCo's coordinates);
* ``applyft``: the generalized force of those wrenches, computed independently by
  ``mj_applyFT``, equals ``tau = M(q) delta``;
* ``passive``: ``qfrc_passive`` vs the plant's spring and damper forces, where MuJoCo
  computes them itself (the continuum robot's tendons: ``joint_passive_force``);
* ``inputs``: for a plant whose inputs are body wrenches (``inputs_as_wrenches``),
  the generalized force of those wrenches by ``mj_applyFT`` vs ``actuator_force(u, q)``.

The plant's passive joint forces (paper 002's friction) are applied through
``qfrc_applied`` in every check, as in a simulation.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .actuators import actuators_of
from .base import Plant

NAMES = {
    "paper": "qacc vs the paper's printed equations",
    "lagrange": "qacc vs the Lagrangian M(q), bias, passive",
    "mass": "mass matrix (mj_fullM)",
    "bias": "bias force (qfrc_bias)",
    "disturbance": "disturbance d as body wrenches (delta qacc)",
    "applyft": "wrenches vs mj_applyFT (generalized force)",
    "passive": "spring and damper forces (qfrc_passive)",
    "inputs": "input wrenches vs mj_applyFT (F(q) u)",
}
DEFAULT_TOLERANCE = 1e-10


@dataclass
class Check:
    key: str
    name: str
    worst: float
    tolerance: float

    @property
    def passed(self) -> bool:
        return bool(self.worst <= self.tolerance)


def random_states(plant: Plant, model: mujoco.MjModel, rng: np.random.Generator, n: int):
    """``(qpos, qvel, ctrl, d)`` samples from the plant's validation ranges."""
    ranges = plant.validation_ranges
    qpos = np.stack([rng.uniform(lo, hi, n) for lo, hi in ranges["qpos"]], axis=-1)
    qvel = rng.uniform(-ranges["qvel"], ranges["qvel"], (n, model.nv))
    ctrl = rng.uniform(-ranges["ctrl"], ranges["ctrl"], (n, plant.n_inputs))
    d = rng.uniform(-ranges["disturbance"], ranges["disturbance"], (n, len(plant.disturbance_names)))
    return qpos, qvel, ctrl, d


def scaled_error(actual, expected) -> float:
    expected = np.asarray(expected)
    return float((np.abs(np.asarray(actual) - expected) / np.maximum(1.0, np.abs(expected))).max())


def cross_check(model: mujoco.MjModel, plant: Plant, samples: int = 2000, seed: int = 0) -> list[Check]:
    from .wrenches import WrenchMap  # the one mechanism the simulations use

    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    wrench_map = WrenchMap(model)
    qpos, qvel, ctrl, d = random_states(plant, model, rng, samples)
    # The samples are inputs u (generalized forces): MuJoCo gets ctrl = u / gear, and the analytic
    # model the force MuJoCo's clamps leave of u (ctrlrange, forcerange: plants/actuators.py).
    commands, ctrl = ctrl / plant.actuator_gear, _applied_inputs(model, ctrl)
    has_paper = plant.paper_qacc(qpos[0], qvel[0], ctrl[0]) is not None
    wrenched = getattr(plant, "inputs_as_wrenches", False)
    has_passive = hasattr(plant, "joint_passive_force")
    worst = dict.fromkeys(NAMES, 0.0)
    full = np.zeros((model.nv, model.nv))
    for i in range(samples):
        data.qpos[:], data.qvel[:] = qpos[i], qvel[i]
        passive = plant.passive_force(qpos[i], qvel[i])
        data.qfrc_applied[:] = 0.0 if passive is None else passive
        if wrenched:
            inputs = plant.input_wrenches(qpos[i], ctrl[i])
            data.xfrc_applied[:] = inputs
        else:
            data.ctrl[:] = commands[i]
            data.xfrc_applied[:] = 0.0
        mujoco.mj_forward(model, data)
        qacc = data.qacc.copy()
        if has_paper:
            worst["paper"] = max(worst["paper"], scaled_error(qacc, plant.paper_qacc(qpos[i], qvel[i], ctrl[i])))
        worst["lagrange"] = max(worst["lagrange"], scaled_error(qacc, plant.qacc(qpos[i], qvel[i], ctrl[i])))
        mujoco.mj_fullM(model, data, full)
        mass = plant.mass_matrix(qpos[i])
        worst["mass"] = max(worst["mass"], scaled_error(full, mass))
        worst["bias"] = max(worst["bias"], scaled_error(data.qfrc_bias, plant.bias_force(qpos[i], qvel[i])))
        if has_passive:
            worst["passive"] = max(worst["passive"], scaled_error(data.qfrc_passive,
                                                                  plant.joint_passive_force(qpos[i], qvel[i])))
        if wrenched:
            worst["inputs"] = max(worst["inputs"], scaled_error(_applied(model, data, inputs),
                                                                plant.actuator_force(ctrl[i], qpos[i])))

        delta = plant.disturbance_to_qacc(d[i])
        tau = mass @ delta
        wrenches = wrench_map.wrenches(tau, data)
        data.xfrc_applied[:] += wrenches
        mujoco.mj_forward(model, data)
        worst["disturbance"] = max(worst["disturbance"], scaled_error(data.qacc - qacc, delta))
        worst["applyft"] = max(worst["applyft"], scaled_error(_applied(model, data, wrenches), tau))
    skipped = {"paper": not has_paper, "passive": not has_passive, "inputs": not wrenched}
    return [
        Check(key, getattr(plant, "check_names", {}).get(key, NAMES[key]), worst[key],
              plant.validation_tolerances.get(key, DEFAULT_TOLERANCE))
        for key in NAMES if not skipped.get(key, False)
    ]


def _applied_inputs(model: mujoco.MjModel, u: np.ndarray) -> np.ndarray:
    """The inputs ``(n, n_inputs)`` as MuJoCo's actuator clamps leave them (``u`` where nothing clamps)."""
    actuators = actuators_of(model)
    if not actuators or len(actuators) != u.shape[-1] or not any(a.limited for a in actuators):
        return u
    return np.stack([a.applied(u[:, i]) for i, a in enumerate(actuators)], axis=-1)


def _applied(model: mujoco.MjModel, data: mujoco.MjData, wrenches: np.ndarray) -> np.ndarray:
    """The generalized force of body wrenches (``(nbody, 6)``, at the centres of mass) by ``mj_applyFT``."""
    applied = np.zeros(model.nv)
    for body in range(1, model.nbody):
        if np.any(wrenches[body]):
            mujoco.mj_applyFT(model, data, wrenches[body, :3], wrenches[body, 3:], data.xipos[body], body, applied)
    return applied
