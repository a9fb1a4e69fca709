"""Two-link planar arm of paper 002: docs/models/two_link_arm.md §2 (equations), §4 (MJCF).

Paper coordinates ``x = (x1, x2)``: link 1's angle from the horizontal
(counter-clockwise positive) and link 2's angle relative to link 1; MuJoCo's
``qpos`` is the same. The state here is ``(x1, x2, x1_dot, x2_dot)``.

Point masses ``m1`` at the elbow and ``m2`` at the tip on massless links of lengths
``l1, l2``, in a vertical plane. Paper 002's equation (1) and Appendix A::

    M(x) x'' + C(x, x') x' + G(x) + F_d(x) x' + F_s(x') + T_d = tau

with ``h = m2 l1 l2 sin x2``::

    M11 = (m1+m2) l1^2 + m2 l2^2 + 2 m2 l1 l2 cos x2   M12 = m2 l2^2 + m2 l1 l2 cos x2   M22 = m2 l2^2
    C11 = -2 h x2'   C12 = -h x2'   C21 = h x1'   C22 = 0    (signs the OCR lost, docs/models/two_link_arm.md §8.3)
    G1 = (m1+m2) g l1 cos x1 + m2 g l2 cos(x1 + x2)         G2 = m2 g l2 cos(x1 + x2)
    F_d = diag(5 cos x1, 3 cos x2)   F_s = (1.8 sgn x1', 1.2 sgn x2')

The Lagrangian form here adds the rotational inertias ``I1, I2`` of the two link
bodies (MuJoCo needs them positive; 1e-12 in the bundled model) to ``M``, so it
equals MuJoCo to rounding; Appendix A is its ``I = 0`` case (``paper_qacc``).

The friction coefficients are paper 002's, stored in the MJCF as ``<custom>``
numerics (``viscous_friction``, ``coulomb_friction``) so that every number of the
plant lives in the model file. MJCF has no joint friction of this form, so the
closed loop applies ``-(F_d x' + F_s)`` through ``qfrc_applied`` (the plant's own
physics; disturbances such as ``T_d`` go through ``xfrc_applied``).
"""

from __future__ import annotations

import mujoco
import numpy as np

from .._arrays import stack_last, unstack
from ..registry import register_plant
from . import two_link_arm_kernels as kernels
from .base import ModelStructureError, Parameter, Plant, axis_inertia, model_name, require
from .kernel_parts import part, scalars

_HINGE_AXIS = np.array([0.0, -1.0, 0.0])
_FRICTION = ("viscous_friction", "coulomb_friction")


def _numeric(model: mujoco.MjModel, name: str, default) -> np.ndarray:
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if index < 0:
        return np.asarray(default, dtype=float)
    start, size = model.numeric_adr[index], model.numeric_size[index]
    return model.numeric_data[start : start + size].copy()


def _set_numeric(name: str, entry: int):
    def setter(model: mujoco.MjModel, value: float) -> None:
        index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
        if index < 0:
            raise ValueError(f"the model has no <numeric name={name!r}>")
        model.numeric_data[model.numeric_adr[index] + entry] = value
    return setter


def _set_length(link: str):
    def setter(model: mujoco.MjModel, length: float) -> None:
        body = model.body(link).id
        model.body_ipos[body, 0] = length
        if link == "link1":
            model.body_pos[model.body("link2").id, 0] = length
        for suffix, half in (("_rod", True), ("_mass", False)):
            geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, link + suffix)
            if geom >= 0:
                model.geom_pos[geom, 0] = length / 2 if half else length
                if half:
                    model.geom_size[geom, 1] = length / 2
    return setter


class TwoLinkArm(Plant):
    """Analytic two-link planar arm with paper 002's friction (docs/models/two_link_arm.md §2-§3)."""

    model_name = "two_link_arm"
    state_names = ("x1", "x2", "x1_dot", "x2_dot")
    state_descriptions = ("joint 1 angle from the horizontal [rad]", "joint 2 angle relative to link 1 [rad]",
                          "joint 1 rate [rad/s]", "joint 2 rate [rad/s]")
    output_names = ("x1", "x2")
    output_rates = ("x1_dot", "x2_dot")
    reference_names = ("r1", "r2")
    input_names = ("tau1", "tau2")
    input_descriptions = ("joint 1 torque [N m]", "joint 2 torque [N m]")
    disturbance_names = ("d1", "d2")
    validation_ranges = {"qpos": [(-np.pi, np.pi), (-np.pi, np.pi)], "qvel": 10.0, "ctrl": 50.0, "disturbance": 20.0}
    # Appendix A has point masses; the model's links carry I = 1e-12 (docs/models/two_link_arm.md §4, §7).
    validation_tolerances = {"paper": 1e-9}
    parameters = {
        "link1_mass": Parameter("mass m1 at the elbow [kg]", lambda m: float(m.body("link1").mass[0]),
                                lambda m, v: m.body_mass.__setitem__(m.body("link1").id, v)),
        "link2_mass": Parameter("mass m2 at the tip [kg]", lambda m: float(m.body("link2").mass[0]),
                                lambda m, v: m.body_mass.__setitem__(m.body("link2").id, v)),
        "link1_length": Parameter("link 1 length l1 [m]", lambda m: float(m.body("link1").ipos[0]), _set_length("link1")),
        "link2_length": Parameter("link 2 length l2 [m]", lambda m: float(m.body("link2").ipos[0]), _set_length("link2")),
        "gravity": Parameter("gravity g [m/s^2]", lambda m: float(-m.opt.gravity[2]),
                             lambda m, g: m.opt.gravity.__setitem__(slice(None), (0.0, 0.0, -g))),
        **{f"{kind}_friction{j + 1}": Parameter(
            f"{kind} friction coefficient of joint {j + 1}" + (" [N m s/rad] (times cos x)" if kind == "viscous" else " [N m]"),
            lambda m, kind=kind, j=j: float(_numeric(m, f"{kind}_friction", (0.0, 0.0))[j]),
            _set_numeric(f"{kind}_friction", j), positive=False)
           for kind in ("viscous", "coulomb") for j in range(2)},
    }

    def __init__(self, m1, m2, l1, l2, gravity, inertia1=0.0, inertia2=0.0, viscous=(0.0, 0.0), coulomb=(0.0, 0.0),
                 gear=(1.0, 1.0)):
        self.m1, self.m2, self.l1, self.l2, self.gravity = m1, m2, l1, l2, gravity
        self.inertia1, self.inertia2 = inertia1, inertia2
        self.viscous = np.asarray(viscous, dtype=float)
        self.coulomb = np.asarray(coulomb, dtype=float)
        #: ``u`` are the joint torques; the loop writes ``ctrl = u / gear``.
        self.actuator_gear = gear

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "TwoLinkArm":
        require(model_name(model) == cls.model_name, f"model name is {model_name(model)!r}, expected {cls.model_name!r}")
        try:
            link1, link2 = model.body("link1").id, model.body("link2").id
            j1, j2 = model.joint("j1").id, model.joint("j2").id
        except KeyError as err:
            raise ModelStructureError(f"needs bodies link1, link2 and joints j1, j2 ({err})") from None
        require(model.nbody == 3 and model.njnt == 2 and model.nv == 2, "exactly the bodies link1 and link2")
        require(model.body_parentid[link1] == 0 and model.body_parentid[link2] == link1, "chain world -> link1 -> link2")
        for joint, body in ((j1, link1), (j2, link2)):
            require(model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_HINGE and model.jnt_bodyid[joint] == body
                    and np.allclose(model.jnt_axis[joint], _HINGE_AXIS) and np.allclose(model.jnt_pos[joint], 0),
                    "j1, j2: hinges about 0 -1 0 at the link body's origin (counter-clockwise positive in x-z)")
            require(np.allclose(model.body_quat[body], (1, 0, 0, 0)), "link bodies must not be rotated")
        l1, l2 = model.body_ipos[link1, 0], model.body_ipos[link2, 0]
        require(np.allclose(model.body_ipos[link1, 1:], 0) and np.allclose(model.body_ipos[link2, 1:], 0)
                and l1 > 0 and l2 > 0, "each link's mass must sit on its +x axis")
        require(np.allclose(model.body_pos[link2], (l1, 0, 0)), "link 2 must start at link 1's mass (l1 0 0)")
        for name, values in (("damping", model.dof_damping), ("armature", model.dof_armature),
                             ("frictionloss", model.dof_frictionloss), ("stiffness", model.jnt_stiffness)):
            require(not np.any(values), f"joint {name} must be 0 (paper 002's friction is applied by the plant)")
        require(np.allclose(model.opt.gravity[:2], 0) and model.opt.gravity[2] < 0, "gravity must point along -z")
        require(model.nu == 2 and list(model.actuator_trnid[:, 0]) == [j1, j2]
                and np.all(model.actuator_gainprm[:, 0] == 1.0),
                "two <motor>s, on j1 then j2 (their ctrlrange and forcerange are MuJoCo's clamps)")
        return cls(float(model.body_mass[link1]), float(model.body_mass[link2]), float(l1), float(l2),
                   float(-model.opt.gravity[2]), axis_inertia(model, link1, _HINGE_AXIS),
                   axis_inertia(model, link2, _HINGE_AXIS), _numeric(model, "viscous_friction", (0.0, 0.0)),
                   _numeric(model, "coulomb_friction", (0.0, 0.0)), model.actuator_gear[:, 0].copy())

    # --- state ------------------------------------------------------------------
    def observe(self, qpos, qvel):
        return np.concatenate((qpos, qvel), axis=-1)

    def joint_state(self, x):
        x = np.asarray(x, dtype=float)
        return x[..., :2], x[..., 2:]

    # --- Appendix A (+ the links' rotational inertias) ---------------------------
    def mass_matrix(self, qpos, inertia=True):
        x1, x2 = unstack(qpos)
        m1, m2, l1, l2 = self.m1, self.m2, self.l1, self.l2
        i1, i2 = (self.inertia1, self.inertia2) if inertia else (0.0, 0.0)
        c2 = np.cos(x2)
        m22 = m2 * l2 * l2 + i2
        m12 = m22 + m2 * l1 * l2 * c2
        m11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2 * m2 * l1 * l2 * c2 + i1 + i2
        return stack_last(m11, m12, m12, m22).reshape(np.shape(c2) + (2, 2))

    def coriolis_matrix(self, qpos, qvel):
        """Appendix A's ``C`` (a valid factorisation: ``C x'`` is right, ``C`` is not Christoffel's)."""
        _, x2 = unstack(qpos)
        v1, v2 = unstack(qvel)
        h = self.m2 * self.l1 * self.l2 * np.sin(x2)
        return stack_last(-2 * h * v2, -h * v2, h * v1, 0.0 * h).reshape(np.shape(h) + (2, 2))

    def gravity_force(self, qpos):
        x1, x2 = unstack(qpos)
        g2 = self.m2 * self.gravity * self.l2 * np.cos(x1 + x2)
        return stack_last((self.m1 + self.m2) * self.gravity * self.l1 * np.cos(x1) + g2, g2)

    def bias_force(self, qpos, qvel):
        _, x2 = unstack(qpos)
        v1, v2 = unstack(qvel)
        h = self.m2 * self.l1 * self.l2 * np.sin(x2)
        return stack_last(-2 * h * v1 * v2 - h * v2 * v2, h * v1 * v1) + self.gravity_force(qpos)

    def friction_force(self, qpos, qvel):
        """``F_d(x) x' + F_s(x')`` of paper 002 (it opposes motion: the plant applies its negative)."""
        x1, x2 = unstack(qpos)
        v1, v2 = unstack(qvel)
        kv, kc = self.viscous, self.coulomb  # (2,), or (batch, 2) in a sweep
        return stack_last(kv[..., 0] * np.cos(x1) * v1 + kc[..., 0] * np.sign(v1),
                          kv[..., 1] * np.cos(x2) * v2 + kc[..., 1] * np.sign(v2))

    def passive_force(self, qpos, qvel):
        if not (np.any(self.viscous) or np.any(self.coulomb)):
            return None
        return -self.friction_force(qpos, qvel)

    def actuator_force(self, u):
        return np.asarray(u, dtype=float)

    def paper_qacc(self, qpos, qvel, u):
        """Paper 002 eq. (1) with Appendix A (point masses, I = 0), friction included, T_d = 0."""
        rhs = self.actuator_force(u) - self.bias_force(qpos, qvel) - self.friction_force(qpos, qvel)
        return np.linalg.solve(self.mass_matrix(qpos, inertia=False), rhs[..., None])[..., 0]

    def disturbance_to_qacc(self, d):
        return np.asarray(d, dtype=float)

    # --- compiled forms (fuzzy_sm.plants.two_link_arm_kernels) -------------------
    def _constants(self, *names):
        """The named parameters as one simulation's floats; ``None`` for a merged sweep plant."""
        return scalars(*(getattr(self, name) for name in names))

    def compiled_observe(self):
        return part(kernels.observe)

    def compiled_joint_state(self):
        return part(kernels.joint_state)

    def compiled_mass_matrix(self):
        return part(kernels.mass_matrix, self._constants("m1", "m2", "l1", "l2", "inertia1", "inertia2"))

    def compiled_bias_force(self):
        return part(kernels.bias_force, self._constants("m1", "m2", "l1", "l2", "gravity"))

    def compiled_joint_space_model(self):
        """``model(x (4,), M (2, 2) OUT, h (2,) OUT, *args)``: ``M(q)`` and ``C q' + G`` at the state."""
        return part(kernels.joint_space_model,
                    self._constants("m1", "m2", "l1", "l2", "inertia1", "inertia2", "gravity"))

    def compiled_passive(self):
        if not (np.any(self.viscous) or np.any(self.coulomb)):
            return None
        friction = None if self.viscous.ndim != 1 or self.coulomb.ndim != 1 else scalars(
            *self.viscous, *self.coulomb)
        return part(kernels.passive, friction)

    def compiled_actuator_force(self):
        return part(kernels.actuator_force)

    def compiled_disturbance_to_qacc(self):
        return part(kernels.disturbance_to_qacc)


register_plant(TwoLinkArm)  # the analytic model of MJCF files of its model_name (fuzzy_sm.registry)
