"""Cross-check an analytic plant against MuJoCo over random states.

Used by ``fuzzy-sm validate MODEL`` (so that whoever edits an MJCF file can see
at once whether the analytic model still equals the physics) and by the tests.
Every check reports the worst absolute error over all samples:

* ``qacc (paper form)``: ``qacc`` after ``mj_forward`` vs the papers' ``f + b u``
  (for plants written in SIMO form);
* ``qacc (Lagrangian)``: vs ``M(q)^-1 (B u - bias)``;
* ``mass matrix``: ``mj_fullM`` vs ``M(q)``; ``bias force``: ``qfrc_bias`` vs ``bias(q, qdot)``;
* ``disturbance as wrenches``: the papers' acceleration disturbance d written as
  body wrenches into ``xfrc_applied`` shifts ``qacc`` by exactly d (mapped to
  MuJoCo's coordinates);
* ``wrenches vs mj_applyFT``: the generalized force of those wrenches, computed
  independently by ``mj_applyFT``, equals ``tau = M(q) delta``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .base import Plant


@dataclass
class Check:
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
    ctrl = rng.uniform(-ranges["ctrl"], ranges["ctrl"], (n, model.nu))
    d = rng.uniform(-ranges["disturbance"], ranges["disturbance"], (n, len(plant.disturbance_names)))
    return qpos, qvel, ctrl, d


def cross_check(model: mujoco.MjModel, plant: Plant, samples: int = 2000, seed: int = 0) -> list[Check]:
    from ..sim.wrenches import WrenchMap  # the one mechanism the simulations use

    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    wrench_map = WrenchMap(model)
    qpos, qvel, ctrl, d = random_states(plant, model, rng, samples)
    tol = plant.validation_tolerance
    worst = dict.fromkeys(["paper", "lagrange", "mass", "bias", "disturbance", "applyft"], 0.0)
    full = np.zeros((model.nv, model.nv))
    applied = np.zeros(model.nv)
    for i in range(samples):
        data.qpos[:], data.qvel[:], data.ctrl[:] = qpos[i], qvel[i], ctrl[i]
        data.xfrc_applied[:] = 0.0
        mujoco.mj_forward(model, data)
        qacc = data.qacc.copy()
        if hasattr(plant, "control_affine"):
            f, b = plant.control_affine(plant.observe(qpos[i], qvel[i]))
            worst["paper"] = max(worst["paper"], np.abs(qacc - plant.disturbance_to_qacc(f + b * ctrl[i])).max())
        worst["lagrange"] = max(worst["lagrange"], np.abs(qacc - plant.qacc(qpos[i], qvel[i], ctrl[i])).max())
        mujoco.mj_fullM(model, data, full)
        mass = plant.mass_matrix(qpos[i])
        worst["mass"] = max(worst["mass"], np.abs(full - mass).max())
        worst["bias"] = max(worst["bias"], np.abs(data.qfrc_bias - plant.bias_force(qpos[i], qvel[i])).max())

        delta = plant.disturbance_to_qacc(d[i])
        tau = mass @ delta
        wrenches = wrench_map.wrenches(tau, data)
        data.xfrc_applied[:] = wrenches
        mujoco.mj_forward(model, data)
        worst["disturbance"] = max(worst["disturbance"], np.abs(data.qacc - qacc - delta).max())
        applied[:] = 0.0
        for body in range(1, model.nbody):
            if np.any(wrenches[body]):
                mujoco.mj_applyFT(model, data, wrenches[body, :3], wrenches[body, 3:], data.xipos[body], body, applied)
        worst["applyft"] = max(worst["applyft"], np.abs(applied - tau).max())
    checks = [
        Check("qacc (paper form f + b u)", worst["paper"], tol),
        Check("qacc (Lagrangian M, bias)", worst["lagrange"], tol),
        Check("mass matrix (mj_fullM)", worst["mass"], tol),
        Check("bias force (qfrc_bias)", worst["bias"], tol),
        Check("disturbance d as body wrenches (delta qacc)", worst["disturbance"], tol),
        Check("wrenches vs mj_applyFT (generalized force)", worst["applyft"], tol),
    ]
    return [c for c in checks if c.name != checks[0].name or hasattr(plant, "control_affine")]
