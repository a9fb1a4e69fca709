"""The kinematic tree of a compiled model read as a planar chain: docs/models/families.md §2.

A family is recognised by structure, never by names: which joints there are, which
body each moves, which moving body hangs from which, and the joint axes in the
world frame at ``qpos0``. This module reads that much once, and folds every body
without a joint into the moving body it is welded to (a "link"), so that a pole
drawn as three geoms on two bodies is one rigid link with one mass, one centre of
mass and one inertia about the hinge axis.

Geometry is kept in the plane of motion: 2-D coordinates ``(a, b)`` on an
orthonormal basis ``(e_a, e_b)`` of the plane normal to the hinge axis ``n``, with
``e_a x e_b = n``, so that a positive rotation about ``n`` turns ``e_a`` toward ``e_b``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..base import ModelStructureError, Parameter

_HINGE, _SLIDE = mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE
_TYPE_NAMES = {mujoco.mjtJoint.mjJNT_FREE: "free", mujoco.mjtJoint.mjJNT_BALL: "ball",
               _SLIDE: "slide", _HINGE: "hinge"}
#: Axes within this of parallel (or perpendicular) count as parallel (perpendicular): the compiler
#: normalises axes to about 1e-16, and a file's "0 1 0" is exact.
AXIS_TOLERANCE = 1e-9


def joint_summary(model: mujoco.MjModel) -> str:
    """``"2 hinge joints"``, ``"1 slide and 2 hinge joints"``, ``"no joints"``: what a refusal says was found."""
    counts: dict[str, int] = {}
    for kind in model.jnt_type:
        counts[_TYPE_NAMES[int(kind)]] = counts.get(_TYPE_NAMES[int(kind)], 0) + 1
    if not counts:
        return "no joints"
    return " and ".join(f"{n} {kind}" for kind, n in counts.items()) + (" joint" if model.njnt == 1 else " joints")


def joint_label(model: mujoco.MjModel, joint: int) -> str:
    """The joint's name where it has one (messages), else its index."""
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    return repr(name) if name else f"#{joint}"


def moving_chain(model: mujoco.MjModel, root: int) -> list[int]:
    """The bodies with joints below ``root`` (itself first), in order, if they form one chain.

    Each jointed body's *carrier* is its nearest ancestor with a joint; the chain is
    ``root``, the one body it carries, the one body that one carries, and so on.
    Raises :class:`ModelStructureError` at a branch (two moving bodies carried by one).
    """
    jointed = [b for b in range(1, model.nbody) if model.body_jntnum[b] > 0]
    carrier = {b: _carrier(model, b) for b in jointed}
    chain = [root]
    while True:
        carried = [b for b in jointed if carrier[b] == chain[-1]]
        if not carried:
            return chain
        if len(carried) > 1:
            names = ", ".join(repr(model.body(b).name or f"#{b}") for b in carried)
            raise ModelStructureError(f"bodies {names} both hang from body {model.body(chain[-1]).name!r}: "
                                      "a branch, not a chain")
        chain.append(carried[0])


def _carrier(model: mujoco.MjModel, body: int) -> int:
    parent = int(model.body_parentid[body])
    while parent != 0 and model.body_jntnum[parent] == 0:
        parent = int(model.body_parentid[parent])
    return parent


def link_of_bodies(model: mujoco.MjModel, chain: list[int]) -> np.ndarray:
    """For every body, the index in ``chain`` of the link it is welded to; -1 for the static world."""
    link = np.full(model.nbody, -1)
    position = {body: i for i, body in enumerate(chain)}
    for body in range(1, model.nbody):  # parents come before children in MuJoCo's body order
        link[body] = position.get(body, link[model.body_parentid[body]])
    return link


@dataclass(frozen=True)
class Plane:
    """The plane of motion: its normal ``n`` and the basis ``(e_a, e_b)``, all ``(3,)`` world vectors."""

    normal: np.ndarray
    e_a: np.ndarray
    e_b: np.ndarray

    def coordinates(self, vectors: np.ndarray) -> np.ndarray:
        """In-plane coordinates ``(..., 2)`` of world vectors ``(..., 3)`` (the normal part dropped)."""
        return np.stack((vectors @ self.e_a, vectors @ self.e_b), axis=-1)


@dataclass(frozen=True)
class Link:
    """One rigid link of a planar chain, at ``qpos0``: mass, centre of mass (world ``(3,)``) and the
    rotational inertia about the plane's normal through that centre (bodies folded in)."""

    mass: float
    com: np.ndarray
    inertia: float


def composite_links(model: mujoco.MjModel, data: mujoco.MjData, chain: list[int], plane: Plane) -> list[Link]:
    """Mass, centre of mass and inertia about ``plane.normal`` of each link, from the bodies' own.

    ``data`` holds the kinematics at ``qpos0``. Each body's inertia about the normal is
    ``n^T R diag(I) R^T n`` (``R`` its inertial frame); the parallel-axis term uses the
    distance *in the plane* from the link's centre of mass.
    """
    owner = link_of_bodies(model, chain)
    links = []
    for i in range(len(chain)):
        bodies = np.flatnonzero(owner == i)
        masses = model.body_mass[bodies]
        mass = float(masses.sum())
        com = (masses[:, None] * data.xipos[bodies]).sum(axis=0) / mass if mass > 0 else data.xipos[chain[i]].copy()
        inertia = 0.0
        for body, m in zip(bodies, masses):
            axis = data.ximat[body].reshape(3, 3).T @ plane.normal  # the normal in the body's inertial frame
            offset = plane.coordinates(data.xipos[body] - com)
            inertia += float(axis @ (model.body_inertia[body] * axis)) + float(m) * float(offset @ offset)
        links.append(Link(mass, com, inertia))
    return links


def require_no_foreign_forces(model: mujoco.MjModel) -> None:
    """Refuse what adds forces the chain's equations do not have: tendons, equality constraints,
    joint friction, the passive forces beyond linear damping and springs (docs/models/families.md §3),
    gravity compensation, fluid forces and geoms that can collide."""
    checks = (
        (model.ntendon, f"{model.ntendon} tendon(s)"),
        (model.neq, f"{model.neq} equality constraint(s)"),
        (np.any(model.dof_frictionloss) and not _disabled(model, mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS),
         "joint frictionloss (a constraint force)"),
        *((found, what) for what, found in unmodelled_passive(model)),
        (np.any(model.body_gravcomp), "gravity compensation (gravcomp)"),
        (model.opt.density or model.opt.viscosity or np.any(model.opt.wind), "fluid forces (density, viscosity, wind)"),
        (model.nflex, "flexes"), (model.nplugin, "engine plugins"),
    )
    for found, what in checks:
        if found:
            raise ModelStructureError(f"the model has {what}; the family's equations have none")
    pair = colliding_pair(model)
    if pair is not None:
        raise ModelStructureError(f"geoms {pair[0]!r} and {pair[1]!r} can collide; the family needs contacts "
                                  "off (<flag contact=\"disable\"/>, or contype/conaffinity that match only "
                                  "between a body and its parent)")


def colliding_pair(model: mujoco.MjModel) -> tuple[str, str] | None:
    """Two geoms MuJoCo may test for contact, if contacts are on: an explicit ``<pair>``, or geoms of two bodies
    whose contype/conaffinity match and that MuJoCo does not filter (same weld, a body and its parent unless
    the parent is the world, an ``<exclude>``)."""
    flags = mujoco.mjtDisableBit
    if _disabled(model, flags.mjDSBL_CONTACT) or _disabled(model, flags.mjDSBL_CONSTRAINT):
        return None
    if model.npair:
        return _geom_name(model, model.pair_geom1[0]), _geom_name(model, model.pair_geom2[0])
    kind, affinity = model.geom_contype, model.geom_conaffinity
    weld = model.body_weldid[model.geom_bodyid]
    parent = model.body_weldid[model.body_parentid[weld]]
    can = ((kind[:, None] & affinity[None, :]) | (kind[None, :] & affinity[:, None])) != 0
    can &= weld[:, None] != weld[None, :]
    if not _disabled(model, flags.mjDSBL_FILTERPARENT):
        both_moving = (weld[:, None] != 0) & (weld[None, :] != 0)
        can &= ~(both_moving & ((parent[:, None] == weld[None, :]) | (parent[None, :] == weld[:, None])))
    body = model.geom_bodyid
    for signature in model.exclude_signature:  # (body1 << 16) + body2
        first, second = int(signature) >> 16, int(signature) & 0xFFFF
        one_way = (body[:, None] == first) & (body[None, :] == second)
        can &= ~(one_way | one_way.T)
    pairs = np.argwhere(np.triu(can, 1))
    return None if not len(pairs) else (_geom_name(model, pairs[0][0]), _geom_name(model, pairs[0][1]))


def _geom_name(model: mujoco.MjModel, geom: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or f"#{geom}"


def _disabled(model: mujoco.MjModel, flag) -> bool:
    return bool(model.opt.disableflags & flag)


def gravity(model: mujoco.MjModel) -> np.ndarray:
    """The gravity MuJoCo applies, ``(3,)``: zero when the model disables it."""
    return np.zeros(3) if _disabled(model, mujoco.mjtDisableBit.mjDSBL_GRAVITY) else model.opt.gravity.copy()


def passive_coefficients(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """``(damping, stiffness)`` per degree of freedom ``(nv,)`` as MuJoCo applies them (its flags honoured).

    Only for models whose joints are hinges and slides (one dof per joint).
    """
    damping = np.zeros(model.nv) if _disabled(model, mujoco.mjtDisableBit.mjDSBL_DAMPER) else model.dof_damping.copy()
    stiffness = model.jnt_stiffness[model.dof_jntid].copy()
    if _disabled(model, mujoco.mjtDisableBit.mjDSBL_SPRING):
        stiffness[:] = 0.0
    return damping, stiffness


def unmodelled_passive(model: mujoco.MjModel) -> list[tuple[str, bool]]:
    """``(what, present)`` for each of MuJoCo's passive forces (``qfrc_passive``) beyond the linear joint damping
    and springs that both families model: polynomial damping and stiffness, spring yield, and the actuators' own
    damping (the actuators' armature goes to the mass matrix). The families refuse a model that has one."""
    return [("polynomial damping", bool(np.any(model.dof_dampingpoly))),
            ("polynomial stiffness", bool(np.any(model.jnt_stiffnesspoly))),
            ("spring yield", bool(np.any(model.jnt_springyield))),
            ("actuator damping or armature", bool(np.any(model.actuator_damping) or np.any(model.actuator_dampingpoly)
                                                  or np.any(model.actuator_armature)))]


def joint_passive_force(damping, stiffness, spring_reference, qpos, qvel):
    """MuJoCo's ``qfrc_passive`` of linear joints: ``-stiffness (q - q_spring) - damping q'`` per dof, ``(..., nv)``
    (docs/models/families.md §4; both families, the order of the compiled kernels)."""
    return -(stiffness * (np.asarray(qpos) - spring_reference)) - damping * np.asarray(qvel)


_NO_PASSIVE = mujoco.mjtDisableBit.mjDSBL_DAMPER | mujoco.mjtDisableBit.mjDSBL_SPRING


def _passive_on(model: mujoco.MjModel) -> float:
    return 0.0 if (model.opt.disableflags & _NO_PASSIVE) == _NO_PASSIVE else 1.0


def _set_passive(model: mujoco.MjModel, value: float) -> None:
    if value:
        model.opt.disableflags &= ~_NO_PASSIVE
    else:
        model.opt.disableflags |= _NO_PASSIVE


#: The one switch of both families' passive forces (docs/models/families.md §4, docs/models/planar_arm.md §3): 1,
#: MuJoCo applies the joints' damping and springs as the file gives them; 0, MuJoCo's ``damper`` and ``spring`` flags
#: are disabled, so a plant read from that model has none. ``controller.nominal: {passive: 0}`` gives a controller
#: the model without them (a deliberate mismatch); ``plant: {passive: 0}`` removes them from the physics.
PASSIVE = Parameter("1: the joints' damping and springs as the file gives them; 0: none (MuJoCo's damper and "
                    "spring flags disabled)", _passive_on, _set_passive, positive=False, choices=(0.0, 1.0))
