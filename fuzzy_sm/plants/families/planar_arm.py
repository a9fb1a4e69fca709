"""The planar serial arm with two hinges, identified by structure: docs/models/planar_arm.md.

Any MJCF model whose moving part is a chain ``world -> hinge 1 -> hinge 2`` with
parallel hinge axes (Gymnasium's ``reacher.xml``, our ``two_link_arm.xml``) gets
this analytic plant; :func:`identify_planar_arm` finds the chain from the kinematic
tree, never from names, and refuses anything else with a one-line reason
(:class:`~fuzzy_sm.plants.base.ModelStructureError`).

Each link is the set of bodies that move rigidly with its hinge (the reacher's
jointless ``fingertip`` belongs to link 2). Every parameter is read from the
compiled model at its reference configuration (``qpos0``): the links' masses,
centres of mass anywhere in the plane (and off it), rotational inertias about the
hinge axis, joint damping, stiffness and armature, gravity projected on the plane of
motion (zero for the horizontal reacher) and the motors' gear (§2 of the page).
With ``theta_i = q_i - ref_i`` and ``s = +-1`` the second axis's sign against the
first (docs/models/planar_arm.md §3)::

    w(theta2)  = kc cos theta2 - s ks sin theta2          h = dw/dtheta2
    M11 = A + 2 w + a1     M12 = s (B + w)     M22 = B + a2
    bias1 = 2 h q1' q2' + s h q2'^2 + G1      bias2 = -h q1'^2 + G2

Other kinematic trees whose joints are all slides (the reacher's target, a marker on
two slide joints) are *passengers*: they take no part in the arm's state or inputs.
The plant's vectors are MuJoCo's (``nq``, ``nv`` wide, as every plant's), so
``observe`` picks the arm's joints by address, ``joint_state`` puts passengers at
``qpos0`` at rest, and the mass matrix and forces carry the passengers' constant
block (§4 of the page), which is what lets ``mj_fullM`` and ``qfrc_bias`` be checked
whole. ``joint_space_model`` gives the arm's own ``(M, bias)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..._arrays import stack_last, unstack
from ...registry import register_family
from ..base import ModelStructureError, Parameter, Plant, require

_HINGE, _SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
_PARALLEL = 1e-9  # |n1 x n2| of unit axes: MuJoCo's own rounding of a rotated axis is ~1e-16


@dataclass(frozen=True)
class ArmStructure:
    """What :func:`arm_structure` found: joint and body ids of the compiled model."""

    hinges: tuple[int, int]  # shoulder, elbow (joint ids)
    links: tuple[tuple[int, ...], tuple[int, ...]]  # bodies moving rigidly with each hinge
    passengers: tuple[int, ...]  # slide joints of the other kinematic trees


def _name(model, kind, index: int) -> str:
    return mujoco.mj_id2name(model, kind, index) or f"#{index}"


def _joint(model, joint: int) -> str:
    return repr(_name(model, mujoco.mjtObj.mjOBJ_JOINT, joint))


def _above(model, ancestor: int, body: int) -> bool:
    """Whether ``ancestor`` is ``body`` or one of its ancestors."""
    while body != ancestor and body != 0:
        body = model.body_parentid[body]
    return body == ancestor


def _subtree(model, root: int) -> tuple[int, ...]:
    return tuple(b for b in range(model.nbody) if _above(model, root, b))


def arm_structure(model: mujoco.MjModel) -> ArmStructure:
    """The arm's hinges, links and passengers, or :class:`ModelStructureError` saying what was found."""
    types, bodies = model.jnt_type, model.jnt_bodyid
    for j in range(model.njnt):
        kind = mujoco.mjtJoint(types[j]).name[6:].lower()  # mjJNT_BALL -> ball
        require(types[j] in (_HINGE, _SLIDE), f"joint {_joint(model, j)} is a {kind} joint; "
                "a planar arm has two hinges (and other chains of slides only)")
    hinges = [j for j in range(model.njnt) if types[j] == _HINGE]
    found = ", ".join(_joint(model, j) for j in hinges) or "none"
    require(len(hinges) == 2, f"found {len(hinges)} hinge joint(s) ({found}); a planar arm needs exactly two")
    shoulder, elbow = hinges if _above(model, bodies[hinges[0]], bodies[hinges[1]]) else hinges[::-1]
    require(bodies[shoulder] != bodies[elbow] and _above(model, bodies[shoulder], bodies[elbow]),
            f"hinges {_joint(model, shoulder)} and {_joint(model, elbow)} are not in series "
            "(a planar arm's elbow hinge sits on a body below the shoulder's)")
    tree = model.body_rootid
    in_arm = [j for j in range(model.njnt) if tree[bodies[j]] == tree[bodies[shoulder]] and j not in hinges]
    require(not in_arm, f"the arm's chain also has slide joint {_joint(model, in_arm[0]) if in_arm else ''} "
            "(a cart?); a planar arm's chain holds its two hinges only")
    link2 = _subtree(model, bodies[elbow])
    link1 = tuple(b for b in _subtree(model, bodies[shoulder]) if b not in link2)
    passengers = tuple(j for j in range(model.njnt) if tree[bodies[j]] != tree[bodies[shoulder]])
    return ArmStructure((shoulder, elbow), (link1, link2), passengers)


def _require_modelled_physics(model: mujoco.MjModel) -> None:
    """Refuse the MJCF effects the analytic model does not have (joint limits are physics, allowed)."""
    present = [
        ("equality constraints", model.neq), ("tendons", model.ntendon),
        ("joint frictionloss", np.any(model.dof_frictionloss)),
        ("polynomial damping", np.any(model.dof_dampingpoly)),
        ("polynomial stiffness", np.any(model.jnt_stiffnesspoly)),
        ("spring yield", np.any(model.jnt_springyield)), ("gravity compensation", np.any(model.body_gravcomp)),
        ("fluid forces (density or viscosity)", model.opt.density or model.opt.viscosity),
        ("flexes", model.nflex), ("engine plugins", model.nplugin),
        ("actuation disabled", model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_ACTUATION),
    ]
    found = [name for name, value in present if value]
    require(not found, f"the model has {', '.join(found)}, which a planar arm's analytic model does not include")


def _motor_gains(model: mujoco.MjModel, hinges: tuple[int, int]) -> np.ndarray:
    """Generalized force per unit ``ctrl`` of the two motors (``gear * gain``), shoulder's first."""
    names = [_joint(model, j) for j in hinges]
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


def _link(model, data, bodies, axis):
    """Mass, centre of mass (world) and inertia about the COM around ``axis`` of rigidly joined bodies."""
    mass = model.body_mass[list(bodies)]
    total = float(mass.sum())
    require(total > 0, "a link of the arm has no mass")
    com = (mass[:, None] * data.xipos[list(bodies)]).sum(axis=0) / total
    inertia = 0.0
    for body in bodies:
        local = data.ximat[body].reshape(3, 3).T @ axis  # the axis in the body's inertial frame
        offset = data.xipos[body] - com
        across = offset - (offset @ axis) * axis
        inertia += float(local @ (model.body_inertia[body] * local) + model.body_mass[body] * (across @ across))
    return total, com, inertia


def _plane(normal, towards):
    """An orthonormal in-plane basis ``(e1, e2)`` with ``e1 x e2 = normal``; e1 along ``towards`` if it can be."""
    flat = towards - (towards @ normal) * normal
    if np.linalg.norm(flat) < 1e-12:  # the elbow sits on the shoulder's axis: any in-plane direction
        flat = np.eye(3)[np.argmin(np.abs(normal))]
        flat = flat - (flat @ normal) * normal
    e1 = flat / np.linalg.norm(flat)
    return e1, np.cross(normal, e1)


def _in_plane(vector, normal) -> float:
    """The length of ``vector``'s projection on the plane of unit ``normal``."""
    return float(np.linalg.norm(vector - (vector @ normal) * normal))


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _passenger_block(model, data, joints, gravity):
    """Constant mass matrix and gravity force of slide-only passengers (``(p, p)``, ``(p,)``)."""
    axes = data.xaxis[list(joints)]
    below = [set(_subtree(model, model.jnt_bodyid[j])) for j in joints]
    mass = np.diag(model.dof_armature[model.jnt_dofadr[list(joints)]]).astype(float)
    bias = np.zeros(len(joints))
    for i, below_i in enumerate(below):
        bias[i] = -sum(model.body_mass[b] for b in below_i) * float(gravity @ axes[i])
        for j, below_j in enumerate(below):
            mass[i, j] += sum(model.body_mass[b] for b in below_i & below_j) * float(axes[i] @ axes[j])
    return mass, bias


def _arm_constants(model, data, arm: ArmStructure, gravity) -> dict[str, float]:
    """The constants of docs/models/planar_arm.md §3 from the reference configuration held in ``data``."""
    (j1, j2), axis = arm.hinges, data.xaxis[arm.hinges[0]].copy()
    require(np.linalg.norm(np.cross(axis, data.xaxis[j2])) <= _PARALLEL,
            f"hinges {_joint(model, j1)} and {_joint(model, j2)} have axes {np.round(axis, 6).tolist()} and "
            f"{np.round(data.xaxis[j2], 6).tolist()}; a planar arm needs parallel hinge axes")
    (m1, c1, i1), (m2, c2, i2) = (_link(model, data, bodies, axis) for bodies in arm.links)
    p1, p2 = data.xanchor[j1], data.xanchor[j2]
    e1, e2 = _plane(axis, p2 - p1)

    def planar(v):
        return np.array([v @ e1, v @ e2])

    r1, d, r2, g = planar(c1 - p1), planar(p2 - p1), planar(c2 - p2), planar(gravity)
    first1, first2 = m1 * r1 + m2 * d, m2 * r2  # first moments of mass, turning with theta1 and with phi
    dofs = model.jnt_dofadr[list(arm.hinges)]
    return dict(A=float(i1 + m1 * (r1 @ r1) + i2 + m2 * (d @ d + r2 @ r2)), B=float(i2 + m2 * (r2 @ r2)),
                kc=float(m2 * (d @ r2)), ks=m2 * _cross(d, r2), sign=float(np.sign(axis @ data.xaxis[j2])),
                armature1=float(model.dof_armature[dofs[0]]), armature2=float(model.dof_armature[dofs[1]]),
                gravity_cos1=_cross(first1, g), gravity_sin1=float(first1 @ g),
                gravity_cos2=_cross(first2, g), gravity_sin2=float(first2 @ g))


def _structure_words(model, arm: ArmStructure) -> str:
    """``shoulder 'a' -> elbow 'b'; link 1 = ..., ...``: names only (equal across a sweep's runs)."""
    def bodies(link):
        return " + ".join(_name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in link)

    passengers = ", ".join(_joint(model, j) for j in arm.passengers) or "none"
    return (f"shoulder {_joint(model, arm.hinges[0])} -> elbow {_joint(model, arm.hinges[1])}; "
            f"link 1 = {bodies(arm.links[0])}, link 2 = {bodies(arm.links[1])}; passenger joints: {passengers}")


def identify_planar_arm(model: mujoco.MjModel) -> "PlanarArm":
    """The :class:`PlanarArm` of a compiled model, or :class:`ModelStructureError` with a one-line reason."""
    return PlanarArm.from_model(model)


def _body_mass(hinge: int):
    """Get and set the mass of the body carrying a hinge, found by structure on the model at hand."""
    def get(model):
        return float(model.body_mass[model.jnt_bodyid[arm_structure(model).hinges[hinge]]])

    def put(model, value):
        model.body_mass[model.jnt_bodyid[arm_structure(model).hinges[hinge]]] = value
    return get, put


def _dof_field(field: str, hinge: int):
    def get(model):
        return float(getattr(model, field)[model.jnt_dofadr[arm_structure(model).hinges[hinge]]])

    def put(model, value):
        getattr(model, field)[model.jnt_dofadr[arm_structure(model).hinges[hinge]]] = value
    return get, put


class PlanarArm(Plant):
    """Planar serial arm with two parallel hinges, any MJCF file of that structure (docs/models/planar_arm.md)."""

    model_name = "planar_arm"  # a family: chosen by structure (identify_planar_arm), not by this name
    state_names = ("x1", "x2", "x1_dot", "x2_dot")
    state_descriptions = ("shoulder joint angle [rad]", "elbow joint angle relative to link 1 [rad]",
                          "shoulder joint rate [rad/s]", "elbow joint rate [rad/s]")
    output_names = ("x1", "x2")
    output_rates = ("x1_dot", "x2_dot")
    reference_names = ("r1", "r2")
    input_names = ("tau1", "tau2")
    input_descriptions = ("shoulder motor command: ctrl, giving gear x ctrl [N m]",
                          "elbow motor command: ctrl, giving gear x ctrl [N m]")
    disturbance_names = ("d1", "d2")
    parameters = {
        "link1_mass": Parameter("mass of the body carrying the shoulder hinge [kg]", *_body_mass(0)),
        "link2_mass": Parameter("mass of the body carrying the elbow hinge [kg]", *_body_mass(1)),
        **{f"{field}{k + 1}": Parameter(f"joint {field} of hinge {k + 1}", *_dof_field(f"dof_{field}", k),
                                        positive=False)
           for field in ("damping", "armature") for k in range(2)},
    }

    def __init__(self, **constants):
        #: Equation constants (floats; a batch's merged plant holds ``(nsim,)`` arrays): see :meth:`from_model`.
        self.__dict__.update(constants)

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "PlanarArm":
        arm = arm_structure(model)
        _require_modelled_physics(model)
        gear = _motor_gains(model, arm.hinges)
        data = mujoco.MjData(model)
        data.qpos[:] = model.qpos0
        mujoco.mj_kinematics(model, data)  # the reference configuration: the model's geometry, nothing simulated
        disabled = model.opt.disableflags
        gravity = np.zeros(3) if disabled & mujoco.mjtDisableBit.mjDSBL_GRAVITY else model.opt.gravity.copy()
        damper = 0.0 if disabled & mujoco.mjtDisableBit.mjDSBL_DAMPER else 1.0
        spring = 0.0 if disabled & mujoco.mjtDisableBit.mjDSBL_SPRING else 1.0
        passenger_mass, passenger_bias = _passenger_block(model, data, arm.passengers, gravity)
        return cls(
            **_arm_constants(model, data, arm, gravity), gear=gear.copy(),
            ref=model.qpos0[model.jnt_qposadr[list(arm.hinges)]].copy(),
            damping=damper * model.dof_damping, stiffness=spring * model.jnt_stiffness[model.dof_jntid],
            spring=model.qpos_spring.copy(), qpos0=model.qpos0.copy(),
            arm_dofs=model.jnt_dofadr[list(arm.hinges)].astype(np.int64),
            passenger_dofs=model.jnt_dofadr[list(arm.passengers)].astype(np.int64),
            passenger_mass=passenger_mass, passenger_bias=passenger_bias,
            qpos_box=_sampling_box(model), ctrl_bound=_ctrl_bound(model), structure=_structure_words(model, arm),
            masses=np.array([model.body_mass[list(link)].sum() for link in arm.links]),
            in_plane_gravity=_in_plane(gravity, data.xaxis[arm.hinges[0]]))

    def describe(self) -> str:
        """One line: what :func:`arm_structure` found and the numbers read (for ``fuzzy-sm validate``)."""
        numbers = (f"link masses {np.round(self.masses, 6).tolist()} kg, armature [{self.armature1:g}, "
                   f"{self.armature2:g}], damping {self.damping[self.arm_dofs].tolist()}, gear {self.gear.tolist()}, "
                   f"gravity in the plane {self.in_plane_gravity:.4g} m/s^2")
        return f"planar arm: {self.structure}; {numbers}"

    # --- state --------------------------------------------------------------------
    def observe(self, qpos, qvel):
        if self.passenger_dofs.size == 0:  # qpos is the arm's (q1, q2): the common case, no indexing
            return np.concatenate((qpos, qvel), axis=-1)
        return np.concatenate((qpos[..., self.arm_dofs], qvel[..., self.arm_dofs]), axis=-1)

    def joint_state(self, x):
        x = np.asarray(x, dtype=float)
        if self.passenger_dofs.size == 0:
            return x[..., :2], x[..., 2:]
        qpos = np.broadcast_to(self.qpos0, x.shape[:-1] + self.qpos0.shape).copy()
        qvel = np.zeros_like(qpos)
        qpos[..., self.arm_dofs], qvel[..., self.arm_dofs] = x[..., :2], x[..., 2:]
        return qpos, qvel

    # --- the arm's equations (docs/models/planar_arm.md §3) ---------------------------
    def _coupling(self, q2):
        """``w`` and ``h = dw/dtheta2`` of the elbow angle ``q2``."""
        theta2 = q2 - self.ref[..., 1]
        c, s = np.cos(theta2), np.sin(theta2)
        return self.kc * c - self.sign * self.ks * s, -self.kc * s - self.sign * self.ks * c

    def _arm_mass(self, q2):
        w, _ = self._coupling(q2)
        m12 = self.sign * (self.B + w)
        m11, m22 = self.A + 2 * w + self.armature1, self.B + self.armature2
        return stack_last(m11, m12, m12, m22).reshape(np.shape(w) + (2, 2))

    def _arm_bias(self, q1, q2, v1, v2):
        _, h = self._coupling(q2)
        theta1 = q1 - self.ref[..., 0]
        phi = theta1 + self.sign * (q2 - self.ref[..., 1])
        outer = self.gravity_cos2 * np.cos(phi) - self.gravity_sin2 * np.sin(phi)
        g1 = -(self.gravity_cos1 * np.cos(theta1) - self.gravity_sin1 * np.sin(theta1)) - outer
        return stack_last(2 * h * v1 * v2 + self.sign * h * v2 * v2 + g1, -h * v1 * v1 - self.sign * outer)

    def joint_space_model(self, x):
        """The arm's own ``(M, bias)``, ``(..., 2, 2)`` and ``(..., 2)``, from the state x (passengers left out)."""
        q1, q2, v1, v2 = unstack(np.asarray(x, dtype=float))
        return self._arm_mass(q2), self._arm_bias(q1, q2, v1, v2)

    # --- in MuJoCo's coordinates ------------------------------------------------------
    def _arm_part(self, v):
        """The arm's two components of an ``nv``-wide vector, as a leading axis."""
        v = np.asarray(v, dtype=float)
        return unstack(v if self.passenger_dofs.size == 0 else v[..., self.arm_dofs])

    def mass_matrix(self, qpos):
        qpos = np.asarray(qpos, dtype=float)
        arm = self._arm_mass(self._arm_part(qpos)[1])
        if self.passenger_dofs.size == 0:
            return arm
        nv, a, p = qpos.shape[-1], self.arm_dofs, self.passenger_dofs
        full = np.zeros(qpos.shape[:-1] + (nv, nv))
        full[..., a[:, None], a] = arm
        full[..., p[:, None], p] = self.passenger_mass
        return full

    def bias_force(self, qpos, qvel):
        (q1, q2), (v1, v2) = self._arm_part(qpos), self._arm_part(qvel)
        arm = self._arm_bias(q1, q2, v1, v2)
        return arm if self.passenger_dofs.size == 0 else self._widen(arm, self.passenger_bias, np.shape(qvel))

    def joint_passive_force(self, qpos, qvel):
        """MuJoCo's ``qfrc_passive``: ``-k (q - q_spring) - b q'`` on every dof, ``(..., nv)``."""
        return -(self.stiffness * (np.asarray(qpos) - self.spring)) - self.damping * np.asarray(qvel)

    def actuator_force(self, u):
        force = self.gear * np.asarray(u, dtype=float)
        return force if self.passenger_dofs.size == 0 else self._widen(force, 0.0, force.shape[:-1] + self.qpos0.shape)

    def disturbance_to_qacc(self, d):
        d = np.asarray(d, dtype=float)
        return d if self.passenger_dofs.size == 0 else self._widen(d, 0.0, d.shape[:-1] + self.qpos0.shape)

    def _widen(self, arm, passengers, shape):
        out = np.zeros(shape)
        out[..., self.arm_dofs] = arm
        out[..., self.passenger_dofs] = passengers
        return out

    def qacc(self, qpos, qvel, u, tau=None):
        rhs = self.actuator_force(u) - self.bias_force(qpos, qvel) + self.joint_passive_force(qpos, qvel)
        if tau is not None:
            rhs = rhs + tau
        return np.linalg.solve(self.mass_matrix(qpos), rhs[..., None])[..., 0]

    @property
    def validation_ranges(self):
        return {"qpos": [tuple(row) for row in np.asarray(self.qpos_box)], "qvel": 10.0,
                "ctrl": float(np.min(self.ctrl_bound)), "disturbance": 20.0}


def _sampling_box(model: mujoco.MjModel) -> np.ndarray:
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


def _ctrl_bound(model: mujoco.MjModel) -> float:
    """A symmetric ``ctrl`` bound that no ``ctrlrange``, ``forcerange`` or ``actuatorfrcrange`` clips (else 50)."""
    bound = 50.0
    for k in range(model.nu):
        if model.actuator_ctrllimited[k]:
            bound = min(bound, -model.actuator_ctrlrange[k, 0], model.actuator_ctrlrange[k, 1])
        if model.actuator_forcelimited[k]:
            low, high = model.actuator_forcerange[k]
            bound = min(bound, -low / abs(model.actuator_gainprm[k, 0]), high / abs(model.actuator_gainprm[k, 0]))
        joint = model.actuator_trnid[k, 0]
        if model.jnt_actfrclimited[joint]:  # the joint's actuatorfrcrange clips the gear times the force
            low, high = model.jnt_actfrcrange[joint] / abs(model.actuator_gear[k, 0] * model.actuator_gainprm[k, 0])
            bound = min(bound, -low, high)
    if bound <= 0:
        raise ModelStructureError("an actuator's ctrlrange, forcerange or its joint's actuatorfrcrange does not "
                                  "contain 0")
    return float(bound)


register_family("planar_arm", identify_planar_arm, label="planar serial arm with two hinges (docs/models/planar_arm.md)")
