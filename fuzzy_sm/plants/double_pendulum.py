"""Double inverted pendulum on a cart of paper 003: docs/models/double_pendulum.md §2 (equations), §4 (MJCF).

Paper state ``x = (x1, ..., x6)``: pole 1's angle from the upward vertical and its
rate, pole 2's *absolute* angle and its rate, the cart position and velocity.
Positive angles tilt toward +x. MuJoCo's coordinates are
``q = (cart, hinge1, hinge2)`` with a *relative* second hinge (§4)::

    qpos = (x5, x1, x3 - x1)        qvel = (x6, x2, x4 - x2)

The plant is a cart carrying two point masses on massless rods. Two forms:

* the printed tension form of the paper (§2.1): rod tensions ``tau_i = A_i1 + A_i2 u``
  and ``f_i, b_i`` of ``x2' = f1 + b1 u + d1``, ... (``control_affine``); it is
  the point-mass model exactly;
* the Lagrangian ``M(q) q'' = r(q, q') + e3 u`` in absolute coordinates (§2.2),
  here with the rotational inertias ``I1, I2`` of the two tip bodies read from the
  model: MuJoCo needs a positive inertia (1e-9 in the bundled model), and keeping
  it makes this form equal MuJoCo to rounding, while the printed point-mass form
  differs from MuJoCo by about ``I / (m l^2)`` (1e-7 here).
"""

from __future__ import annotations

import mujoco
import numpy as np

from .._arrays import stack_last, unstack
from ..registry import register_plant
from . import double_pendulum_kernels as kernels
from .base import ModelStructureError, Parameter, Plant, axis_inertia, model_name, require
from .kernel_parts import part, scalars

_SLIDE_AXIS = np.array([1.0, 0.0, 0.0])
_HINGE_AXIS = np.array([0.0, 1.0, 0.0])
# q_absolute = (theta1, theta2, x) = T q_mujoco with q_mujoco = (x, hinge1, hinge2).
_T = np.array([[0.0, 1.0, 0.0], [0.0, 1.0, 1.0], [1.0, 0.0, 0.0]])


def _set_length(pole: str):
    def setter(model: mujoco.MjModel, length: float) -> None:
        body = model.body(pole).id
        model.body_ipos[body, 2] = length
        if pole == "pole1":  # pole 2 hangs at pole 1's tip
            model.body_pos[model.body("pole2").id, 2] = length
        geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{pole}_rod")
        if geom >= 0:
            model.geom_pos[geom, 2] = length / 2
            model.geom_size[geom, 1] = length / 2
        tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{pole}_tip")
        if tip >= 0:
            model.geom_pos[tip, 2] = length
    return setter


def _mass(body: str) -> Parameter:
    return Parameter(f"{body} mass [kg]", lambda m: float(m.body(body).mass[0]),
                     lambda m, v: m.body_mass.__setitem__(m.body(body).id, v))


class DoublePendulumCart(Plant):
    """Analytic double inverted pendulum on a cart (point masses on massless rods)."""

    model_name = "double_pendulum_cart"
    state_names = ("x1", "x2", "x3", "x4", "x5", "x6")
    state_descriptions = (
        "pole 1 angle [rad]", "pole 1 rate [rad/s]",
        "pole 2 angle, absolute [rad]", "pole 2 rate [rad/s]",
        "cart position [m]", "cart velocity [m/s]",
    )
    output_names = ("x1", "x3", "x5")
    output_rates = ("x2", "x4", "x6")
    reference_names = ("r1", "r2", "r3")
    input_names = ("u",)
    input_descriptions = ("force on the cart [N]",)
    disturbance_names = ("d1", "d2", "d3")
    #: Subsystems (position index, velocity index) in x: pole 1, pole 2, cart.
    subsystems = ((0, 1), (2, 3), (4, 5))
    validation_ranges = {"qpos": [(-2.0, 2.0), (-np.pi, np.pi), (-np.pi, np.pi)], "qvel": 2 * np.pi,
                         "ctrl": 50.0, "disturbance": 20.0}
    # The printed form is the point-mass model; MuJoCo's tips carry I = 1e-9 (docs/models/double_pendulum.md §7).
    validation_tolerances = {"paper": 1e-5}
    parameters = {
        "cart_mass": _mass("cart"),
        "pole1_mass": _mass("pole1"),
        "pole2_mass": _mass("pole2"),
        "pole1_length": Parameter("pole 1 length l1 [m]", lambda m: float(m.body("pole1").ipos[2]), _set_length("pole1")),
        "pole2_length": Parameter("pole 2 length l2 [m]", lambda m: float(m.body("pole2").ipos[2]), _set_length("pole2")),
        "gravity": Parameter("gravity g [m/s^2]", lambda m: float(-m.opt.gravity[2]),
                             lambda m, g: m.opt.gravity.__setitem__(slice(None), (0.0, 0.0, -g))),
    }

    def __init__(self, cart_mass, m1, m2, l1, l2, gravity, inertia1=0.0, inertia2=0.0, gear=1.0):
        self.cart_mass, self.m1, self.m2, self.l1, self.l2 = cart_mass, m1, m2, l1, l2
        self.gravity = gravity
        #: Rotational inertias of the tip bodies about their centres, around the hinge axis.
        self.inertia1, self.inertia2 = inertia1, inertia2
        #: ``u`` is the cart's force; the loop writes ``ctrl = u / gear``.
        self.actuator_gear = (gear,)

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "DoublePendulumCart":
        require(model_name(model) == cls.model_name, f"model name is {model_name(model)!r}, expected {cls.model_name!r}")
        try:
            cart, pole1, pole2 = (model.body(n).id for n in ("cart", "pole1", "pole2"))
            slider, hinge1, hinge2 = (model.joint(n).id for n in ("slider", "hinge1", "hinge2"))
        except KeyError as err:
            raise ModelStructureError(f"needs bodies cart, pole1, pole2 and joints slider, hinge1, hinge2 ({err})") from None
        require(model.nbody == 4 and model.njnt == 3 and model.nv == 3, "exactly the bodies cart, pole1, pole2")
        require(model.body_parentid[pole1] == cart and model.body_parentid[pole2] == pole1, "chain cart -> pole1 -> pole2")
        require([model.jnt_qposadr[j] for j in (slider, hinge1, hinge2)] == [0, 1, 2], "joint order slider, hinge1, hinge2")
        require(model.jnt_type[slider] == mujoco.mjtJoint.mjJNT_SLIDE and np.allclose(model.jnt_axis[slider], _SLIDE_AXIS),
                "slider: a slide joint along 1 0 0")
        for hinge, body in ((hinge1, pole1), (hinge2, pole2)):
            require(model.jnt_type[hinge] == mujoco.mjtJoint.mjJNT_HINGE and model.jnt_bodyid[hinge] == body
                    and np.allclose(model.jnt_axis[hinge], _HINGE_AXIS) and np.allclose(model.jnt_pos[hinge], 0),
                    "hinges: axis 0 1 0 at the pole body's origin (positive angles tilt toward +x)")
        for body in (cart, pole1, pole2):
            require(np.allclose(model.body_quat[body], (1, 0, 0, 0)), "bodies must not be rotated")
        l1, l2 = model.body_ipos[pole1, 2], model.body_ipos[pole2, 2]
        require(np.allclose(model.body_ipos[pole1, :2], 0) and np.allclose(model.body_ipos[pole2, :2], 0)
                and l1 > 0 and l2 > 0, "each pole's mass must sit on its +z axis")
        require(np.allclose(model.body_pos[pole2], (0, 0, l1)), "pole 2 must hang at pole 1's point mass (0 0 l1)")
        for name, values in (("damping", model.dof_damping), ("armature", model.dof_armature),
                             ("frictionloss", model.dof_frictionloss), ("stiffness", model.jnt_stiffness)):
            require(not np.any(values), f"joint {name} must be 0")
        require(np.allclose(model.opt.gravity[:2], 0) and model.opt.gravity[2] < 0, "gravity must point along -z")
        require(model.nu == 1 and model.actuator_trnid[0, 0] == slider and model.actuator_gainprm[0, 0] == 1.0
                and model.actuator_biastype[0] == mujoco.mjtBias.mjBIAS_NONE,
                "one <motor> on the slider (its ctrlrange and forcerange are MuJoCo's clamps)")
        return cls(float(model.body_mass[cart]), float(model.body_mass[pole1]), float(model.body_mass[pole2]),
                   float(l1), float(l2), float(-model.opt.gravity[2]), axis_inertia(model, pole1, _HINGE_AXIS),
                   axis_inertia(model, pole2, _HINGE_AXIS), float(model.actuator_gear[0, 0]))

    # --- paper state <-> MuJoCo ---------------------------------------------
    def observe(self, qpos, qvel):
        q, v = unstack(qpos), unstack(qvel)
        return stack_last(q[1], v[1], q[1] + q[2], v[1] + v[2], q[0], v[0])

    def joint_state(self, x):
        x = unstack(np.asarray(x, dtype=float))
        return stack_last(x[4], x[0], x[2] - x[0]), stack_last(x[5], x[1], x[3] - x[1])

    # --- the printed tension form (docs/models/double_pendulum.md §2.1) --------
    def control_affine(self, x):
        """``(f, b)``, each ``(..., 3)`` ordered (pole 1, pole 2, cart): ``x2' = f1 + b1 u``, ...

        Paper 003 eq. (13) with the minus signs the OCR lost restored (docs/models/double_pendulum.md §2.1).
        """
        x1, x2, x3, x4, _, _ = unstack(x)
        mc, m1, m2, l1, l2, g = self.cart_mass, self.m1, self.m2, self.l1, self.l2, self.gravity
        s1, c1 = np.sin(x1), np.cos(x1)
        s21, c21 = np.sin(x3 - x1), np.cos(x3 - x1)
        a11 = 1 / m1 + s1 * s1 / mc
        a12 = -c21 / m1
        a22 = 1 / m1 + 1 / m2
        delta = a11 * a22 - a12 * a12
        r1 = l1 * x2 * x2 - g * c1
        r2 = l2 * x4 * x4
        A11 = (a22 * r1 - a12 * r2) / delta  # tension of rod 1 = A11 + A12 u
        A12 = -a22 * s1 / (delta * mc)
        A21 = (a11 * r2 - a12 * r1) / delta  # tension of rod 2 = A21 + A22 u
        A22 = a12 * s1 / (delta * mc)
        f1 = A21 * s21 / (l1 * m1) + g * s1 / l1 - A11 * c1 * s1 / (l1 * mc)
        b1 = A22 * s21 / (l1 * m1) - c1 / (l1 * mc) - A12 * c1 * s1 / (l1 * mc)
        f2 = -A11 * s21 / (l2 * m1)
        b2 = -A12 * s21 / (l2 * m1)
        f3 = A11 * s1 / mc
        b3 = 1 / mc + A12 * s1 / mc
        return stack_last(f1, f2, f3), stack_last(b1, b2, b3)

    def paper_qacc(self, qpos, qvel, u):
        f, b = self.control_affine(self.observe(qpos, qvel))
        return self.disturbance_to_qacc(f + b * np.asarray(u, dtype=float)[..., :1])

    # --- the Lagrangian (docs/models/double_pendulum.md §2.2) in absolute coordinates, then MuJoCo's
    def absolute_mass_matrix(self, theta1, theta2):
        """M of ``q_abs = (theta1, theta2, x)`` (docs/models/double_pendulum.md (6)), with the tips' inertias."""
        m1, m2, l1, l2 = self.m1, self.m2, self.l1, self.l2
        m12 = m2 * l1 * l2 * np.cos(theta1 - theta2)
        m13 = (m1 + m2) * l1 * np.cos(theta1)
        m23 = m2 * l2 * np.cos(theta2)
        m11 = (m1 + m2) * l1 * l1 + self.inertia1
        m22 = m2 * l2 * l2 + self.inertia2
        m33 = m1 + m2 + self.cart_mass
        return stack_last(m11, m12, m13, m12, m22, m23, m13, m23, m33).reshape(np.shape(m12) + (3, 3))

    def absolute_forces(self, theta1, theta2, rate1, rate2):
        """``r`` of ``M q_abs'' = r + e3 u`` (docs/models/double_pendulum.md §2.2)."""
        m1, m2, l1, l2, g = self.m1, self.m2, self.l1, self.l2, self.gravity
        s12 = np.sin(theta1 - theta2)
        r1 = l1 * ((m1 + m2) * g * np.sin(theta1) - m2 * l2 * rate2 * rate2 * s12)
        r2 = m2 * l2 * (g * np.sin(theta2) + l1 * rate1 * rate1 * s12)
        r3 = (m1 + m2) * l1 * rate1 * rate1 * np.sin(theta1) + m2 * l2 * rate2 * rate2 * np.sin(theta2)
        return stack_last(r1, r2, r3)

    def mass_matrix(self, qpos):
        q = unstack(qpos)
        return _T.T @ self.absolute_mass_matrix(q[1], q[1] + q[2]) @ _T

    def bias_force(self, qpos, qvel):
        q, v = unstack(qpos), unstack(qvel)
        r = self.absolute_forces(q[1], q[1] + q[2], v[1], v[1] + v[2])
        return -(r @ _T)  # -T^T r

    def actuator_force(self, u):
        return stack_last(unstack(u)[0], 0.0, 0.0)

    def disturbance_to_qacc(self, d):
        # (d1, d2, d3) add to (x1'', x3'', x5''): qacc = (x5'', x1'', x3'' - x1''), docs/models/double_pendulum.md §5.
        d1, d2, d3 = unstack(np.asarray(d, dtype=float))
        return stack_last(d3, d1, d2 - d1)

    # --- compiled forms (fuzzy_sm.plants.double_pendulum_kernels) ---------------
    def compiled_observe(self):
        return part(kernels.observe)

    def compiled_joint_state(self):
        return part(kernels.joint_state)

    def compiled_mass_matrix(self):
        return part(kernels.mass_matrix, scalars(self.cart_mass, self.m1, self.m2, self.l1, self.l2,
                                                 self.inertia1, self.inertia2))

    def compiled_bias_force(self):
        return part(kernels.bias_force, scalars(self.m1, self.m2, self.l1, self.l2, self.gravity))

    def compiled_actuator_force(self):
        return part(kernels.actuator_force)

    def compiled_disturbance_to_qacc(self):
        return part(kernels.disturbance_to_qacc)

    def compiled_control_affine(self):
        """``control_affine(x (6,), f (3,) OUT, b (3,) OUT, *args)``: :meth:`control_affine` compiled."""
        return part(kernels.control_affine, scalars(self.cart_mass, self.m1, self.m2, self.l1, self.l2,
                                                    self.gravity))


register_plant(DoublePendulumCart)  # the analytic model of MJCF files of its model_name (fuzzy_sm.registry)
