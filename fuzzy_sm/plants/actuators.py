"""The model's actuators as MuJoCo realises them: gear, and the clamps of ``ctrlrange`` and ``forcerange``.

A controller's ``u`` is a generalized force (N on a slide, N m on a hinge). The closed
loop writes ``ctrl = u / (gear * gain)`` (docs/engine.md; a ``<motor>``'s gain is 1), and MuJoCo then applies, for a
``<motor>`` on a joint (``mj_fwdActuation``):

1. ``ctrl`` clamped to ``ctrlrange`` when the actuator is ``ctrllimited`` (unless the
   model disables ``clampctrl``);
2. the actuator force ``gain * ctrl``, clamped to ``forcerange`` when ``forcelimited``
   (``data.actuator_force``);
3. the generalized force ``gear * force``, clamped to the joint's ``actuatorfrcrange``
   when the joint is ``actuatorfrclimited`` (``data.qfrc_actuator``).

:meth:`Actuator.applied` computes that chain from a logged ``u``, in the same
operations, so the saturation metrics (docs/metrics.md, "Actuator saturation") say
what MuJoCo applied without a second simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

_UNLIMITED = (-math.inf, math.inf)


@dataclass(frozen=True)
class Actuator:
    """One input's actuator: a fixed-gain motor on one hinge or slide joint.

    Ranges are ``(low, high)``, ``(-inf, inf)`` where MuJoCo does not clamp.
    """

    name: str
    gear: float
    gain: float
    ctrl_range: tuple[float, float] = _UNLIMITED
    force_range: tuple[float, float] = _UNLIMITED
    joint_range: tuple[float, float] = _UNLIMITED
    #: The scenario's own actuator before MuJoCo's (``actuators:``, docs/bench.md): a dead zone and a bound
    #: in physical units, applied to the command in that order before ``ctrl = u / gear``.
    dead_zone: float = 0.0
    bound: tuple[float, float] = _UNLIMITED

    @property
    def limited(self) -> bool:
        """Whether the scenario's bound or MuJoCo clamps anything of this actuator."""
        return any(math.isfinite(v) for v in (*self.bound, *self.ctrl_range, *self.force_range, *self.joint_range))

    def shaped(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(dead-zoned u, bounded u)`` ``(...,)``: the scenario's dead zone, then its bound (docs/bench.md)."""
        u = np.asarray(u, dtype=float)
        d = self.dead_zone
        if d:
            u = np.where(u > d, u - d, np.where(u < -d, u + d, 0.0))
        return u, np.minimum(np.maximum(u, self.bound[0]), self.bound[1])

    def stages(self, u: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(ctrl, clamped ctrl, force, clamped force, generalized force, clamped generalized force)`` of ``u``
        ``(...,)``, each ``(...,)``: the steps of the module docstring, in MuJoCo's order."""
        ctrl = np.asarray(u, dtype=float) / (self.gear * self.gain)  # gain 1 (a <motor>): u / gear, bit for bit
        held = np.clip(ctrl, *self.ctrl_range)
        force = self.gain * held
        limited = np.clip(force, *self.force_range)
        generalized = self.gear * limited
        return ctrl, held, force, limited, generalized, np.clip(generalized, *self.joint_range)

    def applied(self, u: np.ndarray) -> np.ndarray:
        """The generalized force MuJoCo applies for the command ``u`` ``(...,)``: ``qfrc_actuator`` of the joint
        (after the scenario's dead zone and bound, where it has them)."""
        return self.stages(self.shaped(u)[1])[-1]

    def saturated(self, u: np.ndarray) -> np.ndarray:
        """Where the scenario's bound or any clamp of MuJoCo's chain changes the command ``u``, ``(...,)`` booleans."""
        shaped, bounded = self.shaped(u)
        ctrl, held, force, limited, generalized, applied = self.stages(bounded)
        return (bounded != shaped) | (held != ctrl) | (limited != force) | (applied != generalized)

    def ranges(self) -> dict:
        """The finite ranges, as ``metrics.json`` records them (``bound``: the scenario's saturation)."""
        named = {"bound": self.bound, "ctrlrange": self.ctrl_range, "forcerange": self.force_range,
                 "actuatorfrcrange": self.joint_range}
        return {"gear": self.gear, **{key: list(value) for key, value in named.items() if value != _UNLIMITED}}


def _range(limited: bool, bounds) -> tuple[float, float]:
    return (float(bounds[0]), float(bounds[1])) if limited else _UNLIMITED


#: The actuator dynamics :func:`actuators_of` accepts: none (a ``<motor>``), and the first-order filters a
#: scenario's ``actuators.lag`` puts on the motors (docs/bench.md, "Actuators"), whose clamps are the same.
_DYNAMICS = (int(mujoco.mjtDyn.mjDYN_NONE), int(mujoco.mjtDyn.mjDYN_FILTER), int(mujoco.mjtDyn.mjDYN_FILTEREXACT))


def actuators_of(model: mujoco.MjModel) -> tuple[Actuator, ...] | None:
    """Every actuator of ``model``, in ``ctrl`` order; ``None`` unless each is a fixed-gain, bias-free
    actuator on a hinge or slide joint (a ``<motor>``, or one lagged by a first-order filter, whose
    clamps are the same but whose force follows the command: :meth:`Actuator.applied` is then the
    force the held command tends to), whose applied force :class:`Actuator` realises."""
    clamp_ctrl = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL
    found = []
    for i in range(model.nu):
        joint = int(model.actuator_trnid[i, 0])
        # int(): a numpy integer is not `in` a tuple of MuJoCo's enums (their __eq__ only runs one way)
        motor = (int(model.actuator_trntype[i]) == mujoco.mjtTrn.mjTRN_JOINT
                 and int(model.jnt_type[joint]) in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
                 and int(model.actuator_dyntype[i]) in _DYNAMICS
                 and int(model.actuator_gaintype[i]) == mujoco.mjtGain.mjGAIN_FIXED
                 and int(model.actuator_biastype[i]) == mujoco.mjtBias.mjBIAS_NONE)
        if not motor or list(model.actuator_trnid[:, 0]).count(joint) > 1:  # the joint clamp acts on a sum
            return None
        found.append(Actuator(
            model.actuator(i).name or f"actuator {i}", float(model.actuator_gear[i, 0]),
            float(model.actuator_gainprm[i, 0]),
            _range(clamp_ctrl and bool(model.actuator_ctrllimited[i]), model.actuator_ctrlrange[i]),
            _range(bool(model.actuator_forcelimited[i]), model.actuator_forcerange[i]),
            _range(bool(model.jnt_actfrclimited[joint]), model.jnt_actfrcrange[joint])))
    return tuple(found)


def actuator_gear(model: mujoco.MjModel) -> np.ndarray:
    """The gear of each actuator, ``(nu,)``: what the closed loop divides ``u`` by to get ``ctrl``."""
    return model.actuator_gear[:, 0].astype(float)


__all__ = ["Actuator", "actuator_gear", "actuators_of"]
