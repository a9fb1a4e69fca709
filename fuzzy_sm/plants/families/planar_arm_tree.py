"""The planar arm family's structure: which joints and bodies make the arm (docs/models/planar_arm.md §1).

Everything here reads the compiled model's tree and options, never its names; each
refusal is one :class:`~fuzzy_sm.plants.base.ModelStructureError` line saying what was
found and what the family needs. :mod:`.planar_arm` builds the plant on what it finds.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..base import ModelStructureError, require
from .chain import colliding_pair, unmodelled_passive

_HINGE, _SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)


@dataclass(frozen=True)
class ArmStructure:
    """What :func:`arm_structure` found: joint and body ids of the compiled model."""

    hinges: tuple[int, int]  # shoulder, elbow (joint ids)
    links: tuple[tuple[int, ...], tuple[int, ...]]  # bodies moving rigidly with each hinge
    passengers: tuple[int, ...]  # slide joints of the other kinematic trees


def object_name(model, kind, index: int) -> str:
    return mujoco.mj_id2name(model, kind, index) or f"#{index}"


def joint_name(model, joint: int) -> str:
    return repr(object_name(model, mujoco.mjtObj.mjOBJ_JOINT, joint))


def _above(model, ancestor: int, body: int) -> bool:
    """Whether ``ancestor`` is ``body`` or one of its ancestors."""
    while body != ancestor and body != 0:
        body = model.body_parentid[body]
    return body == ancestor


def subtree(model, root: int) -> tuple[int, ...]:
    """``root`` and every body below it, in body order."""
    return tuple(b for b in range(model.nbody) if _above(model, root, b))


def arm_structure(model: mujoco.MjModel) -> ArmStructure:
    """The arm's hinges, links and passengers, or :class:`ModelStructureError` saying what was found."""
    types, bodies = model.jnt_type, model.jnt_bodyid
    for j in range(model.njnt):
        kind = mujoco.mjtJoint(types[j]).name[6:].lower()  # mjJNT_BALL -> ball
        require(types[j] in (_HINGE, _SLIDE), f"joint {joint_name(model, j)} is a {kind} joint; "
                "a planar arm has two hinges (and other chains of slides only)")
    hinges = [j for j in range(model.njnt) if types[j] == _HINGE]
    found = ", ".join(joint_name(model, j) for j in hinges) or "none"
    require(len(hinges) == 2, f"found {len(hinges)} hinge joint(s) ({found}); a planar arm needs exactly two")
    shoulder, elbow = hinges if _above(model, bodies[hinges[0]], bodies[hinges[1]]) else hinges[::-1]
    require(bodies[shoulder] != bodies[elbow] and _above(model, bodies[shoulder], bodies[elbow]),
            f"hinges {joint_name(model, shoulder)} and {joint_name(model, elbow)} are not in series "
            "(a planar arm's elbow hinge sits on a body below the shoulder's)")
    tree = model.body_rootid
    in_arm = [j for j in range(model.njnt) if tree[bodies[j]] == tree[bodies[shoulder]] and j not in hinges]
    require(not in_arm, f"the arm's chain also has slide joint {joint_name(model, in_arm[0]) if in_arm else ''} "
            "(a cart?); a planar arm's chain holds its two hinges only")
    link2 = subtree(model, bodies[elbow])
    link1 = tuple(b for b in subtree(model, bodies[shoulder]) if b not in link2)
    passengers = tuple(j for j in range(model.njnt) if tree[bodies[j]] != tree[bodies[shoulder]])
    return ArmStructure((shoulder, elbow), (link1, link2), passengers)


def require_modelled_physics(model: mujoco.MjModel) -> None:
    """Refuse the MJCF effects the analytic model does not have (joint limits are physics, allowed)."""
    present = [
        ("equality constraints", model.neq), ("tendons", model.ntendon),
        ("joint frictionloss", np.any(model.dof_frictionloss)),
        *unmodelled_passive(model),  # the passive forces beyond linear damping and springs (shared with the carts)
        ("gravity compensation", np.any(model.body_gravcomp)),
        ("fluid forces (density or viscosity)", model.opt.density or model.opt.viscosity),
        ("flexes", model.nflex), ("engine plugins", model.nplugin),
        ("actuation disabled", model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_ACTUATION),
    ]
    found = [name for name, value in present if value]
    require(not found, f"the model has {', '.join(found)}, which a planar arm's analytic model does not include")
    pair = colliding_pair(model)  # the same test as the cart family's (docs/models/families.md)
    if pair is not None:
        raise ModelStructureError(f"geoms {pair[0]!r} and {pair[1]!r} can collide; a planar arm's analytic "
                                  "model has no contacts (<flag contact=\"disable\"/>, or contype/conaffinity "
                                  "that never match)")


def motor_gains(model: mujoco.MjModel, hinges: tuple[int, int]) -> np.ndarray:
    """Generalized force per unit ``ctrl`` of the two motors (``gear * gain``), shoulder's first."""
    names = [joint_name(model, j) for j in hinges]
    require(model.nu == 2, f"found {model.nu} actuator(s) for hinges {' and '.join(names)}; a planar arm needs "
            "one motor on each hinge (an under-actuated arm such as the acrobot is not this family)")
    targets = [int(model.actuator_trnid[k, 0]) for k in range(2)]
    require(all(model.actuator_trntype[k] == mujoco.mjtTrn.mjTRN_JOINT for k in range(2)) and targets == list(hinges),
            f"actuators drive {targets} (joint ids); a planar arm needs a motor on {names[0]} then on {names[1]}")
    motor = all(model.actuator_dyntype[k] == mujoco.mjtDyn.mjDYN_NONE
                and model.actuator_gaintype[k] == mujoco.mjtGain.mjGAIN_FIXED
                and model.actuator_biastype[k] == mujoco.mjtBias.mjBIAS_NONE for k in range(2))
    require(motor and not (np.any(model.actuator_damping) or np.any(model.actuator_armature)
                           or np.any(model.actuator_delay)),
            "the actuators must be plain <motor>s (no dynamics, bias, damping, armature or delay)")
    return model.actuator_gear[:, 0] * model.actuator_gainprm[:, 0]


def structure_words(model, arm: ArmStructure) -> str:
    """``shoulder 'a' -> elbow 'b'; link 1 = ..., ...``: names only (equal across a sweep's runs)."""
    def bodies(link):
        return " + ".join(object_name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in link)

    passengers = ", ".join(joint_name(model, j) for j in arm.passengers) or "none"
    return (f"shoulder {joint_name(model, arm.hinges[0])} -> elbow {joint_name(model, arm.hinges[1])}; "
            f"link 1 = {bodies(arm.links[0])}, link 2 = {bodies(arm.links[1])}; passenger joints: {passengers}")


def sampling_box(model: mujoco.MjModel) -> np.ndarray:
    """``(nq, 2)`` ranges of the cross-check's positions: inside joint limits (a limit's force is not modelled)."""
    box = np.stack([model.qpos0 - np.pi, model.qpos0 + np.pi], axis=-1)
    for j in range(model.njnt):
        address = model.jnt_qposadr[j]
        if model.jnt_type[j] == _SLIDE:
            box[address] = model.qpos0[address] - 1.0, model.qpos0[address] + 1.0
        if model.jnt_limited[j]:
            low, high = model.jnt_range[j]
            inset = 0.02 * (high - low) + model.jnt_margin[j]
            box[address] = low + inset, high - inset
    return box


def ctrl_bound(model: mujoco.MjModel) -> np.ndarray:
    """Each motor's symmetric ``ctrl`` bound that no ``ctrlrange``, ``forcerange`` or ``actuatorfrcrange``
    clips (else 50), ``(nu,)``."""
    bounds = np.full(model.nu, 50.0)
    for k in range(model.nu):
        if model.actuator_ctrllimited[k]:
            bounds[k] = min(bounds[k], -model.actuator_ctrlrange[k, 0], model.actuator_ctrlrange[k, 1])
        if model.actuator_forcelimited[k]:
            low, high = model.actuator_forcerange[k]
            bounds[k] = min(bounds[k], -low / abs(model.actuator_gainprm[k, 0]), high / abs(model.actuator_gainprm[k, 0]))
        joint = model.actuator_trnid[k, 0]
        if model.jnt_actfrclimited[joint]:  # the joint's actuatorfrcrange clips the gear times the force
            low, high = model.jnt_actfrcrange[joint] / abs(model.actuator_gear[k, 0] * model.actuator_gainprm[k, 0])
            bounds[k] = min(bounds[k], -low, high)
    if np.any(bounds <= 0):
        raise ModelStructureError("an actuator's ctrlrange, forcerange or its joint's actuatorfrcrange does not "
                                  "contain 0")
    return bounds

