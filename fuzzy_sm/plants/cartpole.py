"""Cart-pole of papers 001 and 000: docs/models/cartpole.md §2 (equations) and §4 (MJCF).

Paper state ``x = (x1, x2, x3, x4) = (theta, theta_dot, x, x_dot)``: pole angle from
the upward vertical (positive = leaning toward -x), its rate, cart position and
velocity. MuJoCo's coordinates are ``q = (x, theta)`` (slider, then hinge).

SIMO form (paper 001 eq. (62), docs/models/cartpole.md §2)::

    x2' = f1(x) + b1(x) u + d1        x4' = f2(x) + b2(x) u + d2

Paper 001 prints it for a uniform pole (inertia ``m_p l^2 / 3`` about its centre of
mass). The functions below are the same Lagrangian with the pole inertia ``J``
read from the model, ``J_h = J + m_p l^2`` about the hinge and
``det = m_t J_h - (m_p l cos x1)^2``; with ``J = m_p l^2 / 3`` they reduce
term by term to the printed formulas (``det = m_p l^2 Delta``, checked in the
tests). Editing the pole's inertia in the MJCF therefore keeps the analytic model
equal to MuJoCo instead of silently diverging from it.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .._arrays import stack_last, unstack
from ..registry import register_plant
from . import cartpole_kernels as kernels
from .base import (
    ModelStructureError,
    Parameter,
    Plant,
    axis_inertia,
    model_name,
    require,
)
from .kernel_parts import part, scalars

_SLIDE_AXIS = np.array([1.0, 0.0, 0.0])
_HINGE_AXIS = np.array([0.0, -1.0, 0.0])


def _set_pole_mass(model: mujoco.MjModel, mass: float) -> None:
    # Keep the pole what it is (a uniform rod, in the bundled model): its inertia
    # scales with its mass.
    pole = model.body("pole").id
    model.body_inertia[pole] *= mass / model.body_mass[pole]
    model.body_mass[pole] = mass


def _set_pole_half_length(model: mujoco.MjModel, half_length: float) -> None:
    pole = model.body("pole").id
    old = model.body_ipos[pole, 2]
    model.body_ipos[pole, 2] = half_length
    model.body_inertia[pole, :2] *= (half_length / old) ** 2
    geom = model.geom("pole").id if _has_geom(model, "pole") else None
    if geom is not None:  # the visual capsule follows the pole's length
        model.geom_pos[geom, 2] = half_length
        model.geom_size[geom, 1] = half_length


def _has_geom(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name) >= 0


def _set_gravity(model: mujoco.MjModel, g: float) -> None:
    model.opt.gravity[:] = (0.0, 0.0, -g)


class CartPole(Plant):
    """Analytic cart-pole (docs/models/cartpole.md §2), parameters from the compiled model."""

    model_name = "cartpole"
    state_names = ("x1", "x2", "x3", "x4")
    state_descriptions = (
        "pole angle theta [rad]",
        "pole rate [rad/s]",
        "cart position [m]",
        "cart velocity [m/s]",
    )
    output_names = ("x1", "x3")
    output_rates = ("x2", "x4")
    reference_names = ("r1", "r2")
    input_names = ("u",)
    input_descriptions = ("force on the cart [N]",)
    disturbance_names = ("d1", "d2")
    #: Subsystems (position index, velocity index) in x: the pole first, then the cart.
    subsystems = ((0, 1), (2, 3))
    # docs/models/cartpole.md §7: x in [-2, 2], theta in [-pi, pi], qvel in [-5, 5], ctrl in [-50, 50], d in [-20, 20].
    validation_ranges = {"qpos": [(-2.0, 2.0), (-np.pi, np.pi)], "qvel": 5.0, "ctrl": 50.0, "disturbance": 20.0}
    parameters = {
        "cart_mass": Parameter(
            "cart mass m_c [kg]",
            lambda m: float(m.body_mass[m.body("cart").id]),
            lambda m, v: m.body_mass.__setitem__(m.body("cart").id, v),
        ),
        "pole_mass": Parameter(
            "pole mass m_p [kg] (its inertia scales with it)",
            lambda m: float(m.body_mass[m.body("pole").id]),
            _set_pole_mass,
        ),
        "pole_half_length": Parameter(
            "pole half-length l [m] (centre of mass, inertia and visual follow)",
            lambda m: float(m.body_ipos[m.body("pole").id, 2]),
            _set_pole_half_length,
        ),
        "gravity": Parameter("gravity g [m/s^2]", lambda m: float(-m.opt.gravity[2]), _set_gravity),
    }

    def __init__(self, cart_mass, pole_mass, half_length, pole_inertia, gravity, gear=1.0):
        self.cart_mass = cart_mass
        self.pole_mass = pole_mass
        self.half_length = half_length
        #: Pole inertia about its centre of mass, around the hinge axis.
        self.pole_inertia = pole_inertia
        self.gravity = gravity
        #: ``u`` is the cart's force; the loop writes ``ctrl = u / gear`` (docs/models/cartpole.md §3).
        self.actuator_gear = (gear,)

    @property
    def total_mass(self):
        return self.cart_mass + self.pole_mass

    @property
    def hinge_inertia(self):
        """Pole inertia about the hinge, ``J + m_p l^2`` (``4/3 m_p l^2`` for a uniform rod)."""
        return self.pole_inertia + self.pole_mass * self.half_length**2

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "CartPole":
        require(model_name(model) == cls.model_name, f"model name is {model_name(model)!r}, expected 'cartpole'")
        try:
            cart, pole = model.body("cart").id, model.body("pole").id
            slider, hinge = model.joint("slider").id, model.joint("hinge").id
        except KeyError as err:
            raise ModelStructureError(f"cart-pole needs bodies cart, pole and joints slider, hinge ({err})") from None
        require(model.nbody == 3 and model.njnt == 2 and model.nv == 2, "cart-pole must have exactly the bodies cart and pole and two joints")
        require(model.body_parentid[cart] == 0 and model.body_parentid[pole] == cart, "the pole must hang from the cart, the cart from the world")
        require(model.jnt_type[slider] == mujoco.mjtJoint.mjJNT_SLIDE and model.jnt_bodyid[slider] == cart, "joint 'slider' must be a slide joint of body 'cart'")
        require(model.jnt_type[hinge] == mujoco.mjtJoint.mjJNT_HINGE and model.jnt_bodyid[hinge] == pole, "joint 'hinge' must be a hinge joint of body 'pole'")
        require(model.jnt_qposadr[slider] == 0 and model.jnt_qposadr[hinge] == 1, "joint order must be slider, then hinge")
        for body in (cart, pole):
            require(np.allclose(model.body_quat[body], (1, 0, 0, 0)), "cart and pole bodies must not be rotated")
        require(np.allclose(model.jnt_axis[slider], _SLIDE_AXIS), "slider axis must be 1 0 0")
        require(np.allclose(model.jnt_axis[hinge], _HINGE_AXIS), "hinge axis must be 0 -1 0 (positive angle leans toward -x, docs/models/cartpole.md §4)")
        require(np.allclose(model.jnt_pos[hinge], 0), "the hinge must sit at the pole body's origin")
        com = model.body_ipos[pole]
        require(np.allclose(com[:2], 0) and com[2] > 0, "the pole's centre of mass must lie on its +z axis above the hinge")
        for name, values in (("damping", model.dof_damping), ("armature", model.dof_armature), ("frictionloss", model.dof_frictionloss), ("stiffness", model.jnt_stiffness)):
            require(not np.any(values), f"joint {name} must be 0 (the papers' plant has none)")
        require(np.allclose(model.opt.gravity[:2], 0) and model.opt.gravity[2] < 0, "gravity must point along -z")
        require(model.nu == 1 and model.actuator_trnid[0, 0] == slider, "one actuator, on the slider")
        require(
            model.actuator_dyntype[0] == mujoco.mjtDyn.mjDYN_NONE
            and model.actuator_gaintype[0] == mujoco.mjtGain.mjGAIN_FIXED
            and model.actuator_biastype[0] == mujoco.mjtBias.mjBIAS_NONE
            and model.actuator_gainprm[0, 0] == 1.0,
            "the actuator must be a <motor> (force = gear * ctrl; ctrlrange and forcerange are MuJoCo's clamps)",
        )
        contact_off = bool(model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT)
        require(contact_off or not np.any(model.geom_contype | model.geom_conaffinity), "contacts must be disabled")
        return cls(
            cart_mass=float(model.body_mass[cart]),
            pole_mass=float(model.body_mass[pole]),
            half_length=float(com[2]),
            pole_inertia=axis_inertia(model, pole, _HINGE_AXIS),
            gravity=float(-model.opt.gravity[2]),
            gear=float(model.actuator_gear[0, 0]),
        )

    # --- paper state <-> MuJoCo ---------------------------------------------
    _FROM_JOINTS = np.array([1, 3, 0, 2])  # x = (qpos, qvel)[[theta, theta_dot, x, x_dot]]

    def observe(self, qpos, qvel):
        return np.concatenate((qpos, qvel), axis=-1)[..., self._FROM_JOINTS]

    def joint_state(self, x):
        x = np.asarray(x, dtype=float)
        return x[..., [2, 0]], x[..., [3, 1]]

    # --- SIMO form of the papers -------------------------------------------
    def control_affine(self, x):
        """``(f, b)``, each ``(..., 2)`` ordered (pole, cart): ``x2' = f1 + b1 u``, ``x4' = f2 + b2 u``."""
        angle, rate = unstack(x)[:2]
        s, c = np.sin(angle), np.cos(angle)
        rate2 = rate * rate
        mp, l, g = self.pole_mass, self.half_length, self.gravity
        jh = self.hinge_inertia
        det = self.total_mass * jh - (mp * l * c) ** 2
        f1 = (self.total_mass * mp * g * l * s - (mp * l) ** 2 * s * c * rate2) / det
        f2 = (-jh * mp * l * s * rate2 + mp**2 * l**2 * g * s * c) / det
        b1 = mp * l * c / det
        b2 = jh / det
        return stack_last(f1, f2), stack_last(b1, b2)

    # --- Lagrangian form in MuJoCo's coordinates ---------------------------
    def mass_matrix(self, qpos):
        coupling = -self.pole_mass * self.half_length * np.cos(unstack(qpos)[1])
        return stack_last(self.total_mass, coupling, coupling, self.hinge_inertia).reshape(np.shape(coupling) + (2, 2))

    def bias_force(self, qpos, qvel):
        s = np.sin(unstack(qpos)[1])
        mpl = self.pole_mass * self.half_length
        return stack_last(mpl * s * unstack(qvel)[1] ** 2, -mpl * self.gravity * s)

    def actuator_force(self, u):
        return stack_last(unstack(u)[0], 0.0)

    def paper_qacc(self, qpos, qvel, u):
        """Paper 001 eq. (62) (``f + b u``, docs/models/cartpole.md §2), in MuJoCo's order ``(x'', theta'')``."""
        f, b = self.control_affine(self.observe(qpos, qvel))
        return self.disturbance_to_qacc(f + b * np.asarray(u, dtype=float)[..., :1])

    def disturbance_to_qacc(self, d):
        # d1 adds to theta'' (MuJoCo's qacc[1]), d2 to x'' (qacc[0]): docs/models/cartpole.md §5.
        return np.asarray(d, dtype=float)[..., ::-1]

    # --- compiled forms (fuzzy_sm.plants.cartpole_kernels) ----------------------
    def compiled_observe(self):
        return part(kernels.observe)

    def compiled_joint_state(self):
        return part(kernels.joint_state)

    def compiled_mass_matrix(self):
        return part(kernels.mass_matrix, scalars(self.total_mass, -self.pole_mass * self.half_length,
                                                 self.hinge_inertia))

    def compiled_bias_force(self):
        return part(kernels.bias_force, scalars(self.pole_mass * self.half_length, self.gravity))

    def compiled_actuator_force(self):
        return part(kernels.actuator_force)

    def compiled_disturbance_to_qacc(self):
        return part(kernels.disturbance_to_qacc)

    def compiled_control_affine(self):
        """``control_affine(x (4,), f (2,) OUT, b (2,) OUT, *args)``: :meth:`control_affine` compiled."""
        return part(kernels.control_affine, scalars(self.total_mass, self.pole_mass, self.half_length,
                                                    self.gravity, self.hinge_inertia))


register_plant(CartPole)  # the analytic model of MJCF files of its model_name (fuzzy_sm.registry)
