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
whole. ``joint_space_model`` gives the arm's own ``(M, h)``, the model the arm controllers invert: ``h`` is the
bias less MuJoCo's ``qfrc_passive`` (the joints' damping and springs, §3), and the switch ``passive``
(``controller.nominal: {passive: 0}``) leaves those out.

A file that declares the friction of docs/models/two_link_arm.md §2 (5) in
``<custom><numeric name="viscous_friction"/"coulomb_friction">`` gets it as the
plant's ``passive_force``, as the bundled arm's own plant does. The structure checks
are in :mod:`.planar_arm_tree`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..._arrays import stack_last, unstack
from ...registry import register_family
from ..base import Parameter, Plant, require
from ..kernel_parts import KernelModuleForms
from . import planar_arm_kernels as kernels
from .chain import PASSIVE, joint_passive_force
from .planar_arm_tree import (ArmStructure, arm_structure, ctrl_bound, joint_name, motor_gains,
                              require_modelled_physics, sampling_box, structure_words, subtree)

_PARALLEL = 1e-9  # |n1 x n2| of unit axes: MuJoCo's own rounding of a rotated axis is ~1e-16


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


def _custom_numbers(model: mujoco.MjModel, name: str) -> np.ndarray:
    """A ``<custom><numeric name=...>`` of two numbers, zeros where the file has none."""
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if index < 0:
        return np.zeros(2)
    start, size = model.numeric_adr[index], model.numeric_size[index]
    require(size == 2, f"<numeric name={name!r}> has {size} numbers; the arm's friction needs one per joint")
    return model.numeric_data[start : start + size].copy()


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _passenger_block(model, data, joints, gravity):
    """Constant mass matrix and gravity force of slide-only passengers (``(p, p)``, ``(p,)``)."""
    axes = data.xaxis[list(joints)]
    below = [set(subtree(model, model.jnt_bodyid[j])) for j in joints]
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
            f"hinges {joint_name(model, j1)} and {joint_name(model, j2)} have axes {np.round(axis, 6).tolist()} and "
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


class PlanarArm(KernelModuleForms, Plant):
    """Planar serial arm with two parallel hinges, any MJCF file of that structure (docs/models/planar_arm.md)."""

    model_name = "planar_arm"  # a family: chosen by structure (identify_planar_arm), not by this name
    state_names = ("x1", "x2", "x1_dot", "x2_dot")
    state_descriptions = ("shoulder joint angle [rad]", "elbow joint angle relative to link 1 [rad]",
                          "shoulder joint rate [rad/s]", "elbow joint rate [rad/s]")
    output_names = ("x1", "x2")
    output_rates = ("x1_dot", "x2_dot")
    reference_names = ("r1", "r2")
    input_names = ("tau1", "tau2")
    input_descriptions = ("shoulder torque [N m] (ctrl = u / gear)", "elbow torque [N m] (ctrl = u / gear)")
    disturbance_names = ("d1", "d2")
    parameters = {
        "link1_mass": Parameter("mass of the body carrying the shoulder hinge [kg]", *_body_mass(0)),
        "link2_mass": Parameter("mass of the body carrying the elbow hinge [kg]", *_body_mass(1)),
        **{f"{field}{k + 1}": Parameter(f"joint {field} of hinge {k + 1}", *_dof_field(f"dof_{field}", k),
                                        positive=False)
           for field in ("damping", "armature") for k in range(2)},
        "passive": PASSIVE,  # the one switch of the joints' damping and springs (docs/models/planar_arm.md §3)
    }
    #: What the ``paper`` check of :func:`~fuzzy_sm.plants.validation.cross_check` compares for a family.
    check_names = {"paper": "qacc vs M^-1 (u - h) (the controllers' form)"}

    def __init__(self, **constants):
        #: Equation constants (floats; a batch's merged plant holds ``(nsim,)`` arrays): see :meth:`from_model`.
        self.__dict__.update(constants)

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "PlanarArm":
        arm = arm_structure(model)
        require_modelled_physics(model)
        gear = motor_gains(model, arm.hinges)
        data = mujoco.MjData(model)
        data.qpos[:] = model.qpos0
        mujoco.mj_kinematics(model, data)  # the reference configuration: the model's geometry, nothing simulated
        disabled = model.opt.disableflags
        gravity = np.zeros(3) if disabled & mujoco.mjtDisableBit.mjDSBL_GRAVITY else model.opt.gravity.copy()
        damper = 0.0 if disabled & mujoco.mjtDisableBit.mjDSBL_DAMPER else 1.0
        spring = 0.0 if disabled & mujoco.mjtDisableBit.mjDSBL_SPRING else 1.0
        passenger_mass, passenger_bias = _passenger_block(model, data, arm.passengers, gravity)
        return cls(
            **_arm_constants(model, data, arm, gravity), _actuator_gear=gear.copy(),
            ref=model.qpos0[model.jnt_qposadr[list(arm.hinges)]].copy(),
            damping=damper * model.dof_damping, stiffness=spring * model.jnt_stiffness[model.dof_jntid],
            spring_reference=model.qpos_spring.copy(), qpos0=model.qpos0.copy(),
            arm_dofs=model.jnt_dofadr[list(arm.hinges)].astype(np.int64),
            passenger_dofs=model.jnt_dofadr[list(arm.passengers)].astype(np.int64),
            passenger_mass=passenger_mass, passenger_bias=passenger_bias,
            viscous=_custom_numbers(model, "viscous_friction"), coulomb=_custom_numbers(model, "coulomb_friction"),
            qpos_box=sampling_box(model), ctrl_bound=ctrl_bound(model), structure=structure_words(model, arm),
            masses=np.array([model.body_mass[list(link)].sum() for link in arm.links]),
            in_plane_gravity=_in_plane(gravity, data.xaxis[arm.hinges[0]]))

    def describe(self) -> str:
        """One line: what :func:`arm_structure` found and the numbers read (for ``fuzzy-sm validate``)."""
        numbers = (f"link masses {np.round(self.masses, 6).tolist()} kg, armature [{self.armature1:g}, "
                   f"{self.armature2:g}], damping {self.damping[self.arm_dofs].tolist()}, gear {self.actuator_gear.tolist()}, "
                   f"gravity in the plane {self.in_plane_gravity:.4g} m/s^2")
        if np.any(self.viscous) or np.any(self.coulomb):
            numbers += f", friction data: viscous {self.viscous.tolist()}, coulomb {self.coulomb.tolist()}"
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
        """The arm's own ``(M, h)``, ``(..., 2, 2)`` and ``(..., 2)``, from the state x (passengers left out), with
        ``M q'' + h = u`` the arm's part of (4a) in docs/models/planar_arm.md §3: ``M`` with the armature,
        ``h = C q' + G + k (q - q_spring) + b q'`` (MuJoCo's bias less its ``qfrc_passive``). The file's friction
        data (5) is not in it (paper 002's controllers do not know it); ``passive: 0`` leaves the damping and
        springs out (§3)."""
        x = np.asarray(x, dtype=float)
        q1, q2, v1, v2 = unstack(x)
        arm = self.arm_dofs
        passive = joint_passive_force(self.damping[..., arm], self.stiffness[..., arm], self.spring_reference[..., arm],
                                      x[..., :2], x[..., 2:])
        return self._arm_mass(q2), self._arm_bias(q1, q2, v1, v2) - passive

    def paper_qacc(self, qpos, qvel, u):
        """``qacc`` of the controllers' form: the arm's ``M^-1 (u - h + F)`` of :meth:`joint_space_model` at its dofs
        (``F`` the file's friction (5) where it declares any, which the closed loop applies), the passengers' from the
        Lagrangian (they are no part of the controllers' model)."""
        mass, h = self.joint_space_model(self.observe(qpos, qvel))
        rhs = np.asarray(u, dtype=float) - h
        friction = self.passive_force(qpos, qvel)
        if friction is not None:
            rhs = rhs + friction[..., self.arm_dofs]
        arm = np.linalg.solve(mass, rhs[..., None])[..., 0]
        if self.passenger_dofs.size == 0:
            return arm
        full = self.qacc(qpos, qvel, u)
        full[..., self.arm_dofs] = arm
        return full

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
        return joint_passive_force(self.damping, self.stiffness, self.spring_reference, qpos, qvel)

    def friction_force(self, qpos, qvel):
        """``F_d(q) q' + F_s(q')`` from the file's friction data: docs/models/planar_arm.md §3 (5)."""
        (q1, q2), (v1, v2) = self._arm_part(qpos), self._arm_part(qvel)
        kv, kc = self.viscous, self.coulomb  # (2,), or (batch, 2) in a sweep
        return stack_last(kv[..., 0] * np.cos(q1) * v1 + kc[..., 0] * np.sign(v1),
                          kv[..., 1] * np.cos(q2) * v2 + kc[..., 1] * np.sign(v2))

    def passive_force(self, qpos, qvel):
        """Minus :meth:`friction_force` where the file declares it (docs/models/planar_arm.md §3), else None.

        MJCF cannot express that friction: the closed loop applies it through ``qfrc_applied``.
        """
        if not (np.any(self.viscous) or np.any(self.coulomb)):
            return None
        friction = -self.friction_force(qpos, qvel)
        return friction if self.passenger_dofs.size == 0 else self._widen(friction, 0.0, np.shape(qvel))

    def actuator_force(self, u):
        force = np.asarray(u, dtype=float)  # u is the joint torques: the loop writes ctrl = u / gear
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
        friction = self.passive_force(qpos, qvel)
        if friction is not None:
            rhs = rhs + friction
        if tau is not None:
            rhs = rhs + tau
        return np.linalg.solve(self.mass_matrix(qpos), rhs[..., None])[..., 0]

    # --- compiled forms: the common ones from .planar_arm_kernels (KernelModuleForms), then this family's own
    # (docs/compiled_kernels.md "Plant kernels")
    KERNELS = kernels

    def compiled_joint_space_model(self):
        """``model(x (4,), M (2, 2) OUT, h (2,) OUT, *args)``: the arm's own ``M(q)`` and ``h`` of
        :meth:`joint_space_model` (damping and springs included)."""
        return self._part("joint_space_model")

    def compiled_passive(self):
        """The file's friction (None where it declares none, as :meth:`passive_force`)."""
        if not (np.any(self.viscous) or np.any(self.coulomb)):
            return None
        return self._part("passive")

    @property
    def validation_ranges(self):
        return {"qpos": [tuple(row) for row in np.asarray(self.qpos_box)], "qvel": 10.0,
                # the torques u = gear x ctrl that no motor's clamp touches (the cross-check writes ctrl = u / gear)
                "ctrl": float(np.min(self.ctrl_bound * np.abs(self.actuator_gear))), "disturbance": 20.0}


register_family("planar_arm", identify_planar_arm,
                label="planar serial arm with two hinges (docs/models/planar_arm.md)")
