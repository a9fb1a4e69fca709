"""The cart with an n-link pendulum, identified by structure: docs/models/families.md §3-§5.

A model belongs to the family when it has one slide joint moving a body carried by
the world (the cart) and that body carries a chain of n >= 1 hinges whose axes are
parallel to each other and perpendicular to the slide; bodies without joints are
welded to the link above them. Everything else (masses, centres of mass anywhere
in the plane of motion, inertias, hinge axis signs, the zero angle of each hinge,
joint damping, stiffness and armature, the gravity vector, the motor's gear) is
read from the compiled model.

The equations are the Lagrangian of the planar chain (docs/models/families.md §4):
with ``phi_k`` link k's rotation from ``qpos0`` about the plane's normal and
``p_k`` its centre of mass in the plane,

    M(q) = m_0 e e^T + sum_k (m_k J_k^T J_k + I_k j_k j_k^T) + diag(armature)
    bias(q, q') = sum_k m_k J_k^T (a_k - g) - m_0 (g . e) e

where ``J_k = dp_k/dq``, ``j_k = dphi_k/dq`` and ``a_k = -sum_j w_kj phi_j'^2`` is the
velocity-product part of link k's acceleration.

The paper state is the one of :class:`~fuzzy_sm.plants.cartpole.CartPole` (n = 1) and
:class:`~fuzzy_sm.plants.double_pendulum.DoublePendulumCart` (n >= 2): absolute angles
from the upright, then the cart (docs/models/families.md §5), so the same controllers run.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..._arrays import matvec, solve_by_elimination, stack_last
from ...registry import register_family
from ..base import ModelStructureError, Parameter, Plant
from ..kernel_parts import KernelModuleForms
from . import cart_pendulum_kernels as kernels
from . import chain as tree
from .chain import PASSIVE
from .equilibrium import lean_sign, upright_angles


def _cart_body(model: mujoco.MjModel) -> int:
    slides = np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE)
    return int(model.jnt_bodyid[slides[0]])


def _set_gravity_magnitude(model: mujoco.MjModel, value: float) -> None:
    model.opt.gravity[:] *= value / np.linalg.norm(model.opt.gravity)


class CartPendulum(KernelModuleForms, Plant):
    """A cart with an n-link planar pendulum (docs/models/families.md), parameters from the compiled model."""

    model_name = "cart_pendulum"  # the family's name: it realises models of any <mujoco model=...> name
    family = "cart_pendulum"
    parameters = {
        "cart_mass": Parameter("mass of the body the slide joint moves [kg]",
                               lambda m: float(m.body_mass[_cart_body(m)]),
                               lambda m, v: m.body_mass.__setitem__(_cart_body(m), v)),
        "gravity": Parameter("magnitude of gravity [m/s^2] (its direction kept)",
                             lambda m: float(np.linalg.norm(m.opt.gravity)), _set_gravity_magnitude),
        "passive": PASSIVE,  # the one switch of the joints' damping and springs (docs/models/families.md §4)
    }
    validation_ranges: dict  # per model: see _validation_ranges
    #: What the ``paper`` check of :func:`~fuzzy_sm.plants.validation.cross_check` compares for a family.
    check_names = {"paper": "qacc vs f + b u (the controllers' form)"}

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "CartPendulum":
        """Identify the cart and the hinge chain, and read their parameters (raises ModelStructureError)."""
        return cls(model)

    def __init__(self, model: mujoco.MjModel):
        cart, links = _identify(model)
        chain = [cart] + links
        n = len(links)
        data = mujoco.MjData(model)
        data.qpos[:] = model.qpos0
        mujoco.mj_kinematics(model, data)
        joints = [int(model.body_jntadr[b]) for b in chain]
        plane = _plane(model, data, joints)
        composite = tree.composite_links(model, data, chain, plane)
        anchors = plane.coordinates(data.xanchor[joints[1:]])
        #: Number of links; the links' masses ``(n,)`` and inertias about their centres ``(n,)``, the cart's mass.
        self.n = n
        self.cart_mass = composite[0].mass
        self.masses = np.array([link.mass for link in composite[1:]])
        self.inertias = np.array([link.inertia for link in composite[1:]])
        #: At qpos0, in the plane: hinge k -> link k's centre ``(n, 2)``, hinge k -> hinge k+1 ``(n-1, 2)``.
        self.com_offsets = plane.coordinates(np.array([link.com for link in composite[1:]])) - anchors
        self.hinge_offsets = np.diff(anchors, axis=0)
        #: Each hinge's axis along (+1) or against (-1) the plane's normal ``(n,)``.
        self.signs = np.sign(data.xaxis[joints[1:]] @ plane.normal)
        self.qpos0 = model.qpos0.copy()
        self.gravity_vector = plane.coordinates(tree.gravity(model))
        self.gravity = float(np.linalg.norm(self.gravity_vector))
        self.armature = model.dof_armature.copy()
        self.damping, self.stiffness = tree.passive_coefficients(model)
        self.spring_reference = model.qpos_spring.copy()
        #: ``u`` is the force on the cart [N]; the loop writes ``ctrl = u / (gear * gain)`` (docs/engine.md).
        self.actuator_gear = (float(model.actuator_gear[0, 0] * model.actuator_gainprm[0, 0]),)
        #: Link k's rotation from qpos0 at which the links from k on stand upright ``(n,)``.
        self.upright = upright_angles(self.masses, self.com_offsets, self.hinge_offsets, self.gravity_vector)
        #: +1 or -1: paper angle = convention * (phi - upright) (docs/models/families.md §5).
        self.convention = (-1.0 if n == 1 else 1.0) * lean_sign(self.gravity_vector)
        self.joint_names = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}" for j in joints)
        self._paper_from_joints = self._paper_matrix()
        self._joints_from_paper = np.linalg.inv(self._paper_from_joints)
        self._names()
        self.validation_ranges = _validation_ranges(model)

    def _names(self) -> None:
        n = self.n
        self.state_names = tuple(f"x{i + 1}" for i in range(2 * n + 2))
        links = ["pole"] if n == 1 else [f"link {k + 1}" for k in range(n)]
        kind = " theta" if n == 1 else ", absolute"
        pairs = [(f"{link} angle{kind} [rad]", f"{link} rate [rad/s]") for link in links]
        self.state_descriptions = tuple(d for pair in pairs for d in pair) + ("cart position [m]", "cart velocity [m/s]")
        self.output_names = tuple(f"x{2 * i + 1}" for i in range(n + 1))
        self.output_rates = tuple(f"x{2 * i + 2}" for i in range(n + 1))
        self.reference_names = tuple(f"r{i + 1}" for i in range(n + 1))
        self.disturbance_names = tuple(f"d{i + 1}" for i in range(n + 1))
        self.subsystems = tuple((2 * i, 2 * i + 1) for i in range(n + 1))
        #: The bundled plant whose paper state this one exposes (controllers written for it accept this plant).
        self.paper_state = {1: "cartpole", 2: "double_pendulum_cart"}.get(n)
        self.input_names = ("u",)
        self.input_descriptions = ("force on the cart [N] (ctrl = u / gear)",)

    def describe(self) -> str:
        """One line: the structure found and the convention applied (for ``fuzzy-sm validate``)."""
        hinges = ", ".join(repr(name) for name in self.joint_names[1:])
        return (f"cart + {self.n}-link pendulum: slide {self.joint_names[0]!r} carrying hinge(s) {hinges}; "
                f"upright at phi = {np.array2string(self.upright + 0.0, precision=4)} rad from qpos0, "
                f"paper angle = {self.convention:+.0f} (phi - upright)")

    # --- paper state <-> MuJoCo ---------------------------------------------
    def _paper_matrix(self) -> np.ndarray:
        """P ``(n+1, n+1)``: paper second-order coordinates (angles..., cart) = P q + offset."""
        n = self.n
        P = np.zeros((n + 1, n + 1))
        for k in range(n):
            P[k, 1:k + 2] = self.convention * self.signs[:k + 1]
        P[n, 0] = 1.0
        return P

    def _absolute(self, hinge_values: np.ndarray) -> np.ndarray:
        """Links' rotations ``(..., n)`` from the hinges' (relative) coordinates ``(..., n)``."""
        return np.cumsum(self.signs * hinge_values, axis=-1)

    def observe(self, qpos, qvel):
        qpos, qvel = np.asarray(qpos, dtype=float), np.asarray(qvel, dtype=float)
        angles = self.convention * (self._absolute(qpos[..., 1:] - self.qpos0[1:]) - self.upright)
        rates = self.convention * self._absolute(qvel[..., 1:])
        return _interleave(np.concatenate((angles, qpos[..., :1]), axis=-1),
                           np.concatenate((rates, qvel[..., :1]), axis=-1))

    def joint_state(self, x):
        x = np.asarray(x, dtype=float)
        phi = self.convention * x[..., 0:2 * self.n:2] + self.upright
        rate = self.convention * x[..., 1:2 * self.n:2]
        hinges = self.qpos0[1:] + self.signs * _relative(phi)
        qpos = np.concatenate((x[..., 2 * self.n:2 * self.n + 1], hinges), axis=-1)
        qvel = np.concatenate((x[..., 2 * self.n + 1:], self.signs * _relative(rate)), axis=-1)
        return qpos, qvel

    def state_derivative(self, x, u, tau=None):
        # observe() has an offset (the upright angles): map rates and accelerations by its linear part.
        qpos, qvel = self.joint_state(x)
        P = self._paper_from_joints
        return _interleave(matvec(P, qvel), matvec(P, self.qacc(qpos, qvel, u, tau)))

    # --- the Lagrangian in MuJoCo's coordinates -----------------------------
    def _kinematics(self, qpos):
        """Link Jacobians ``(..., n, 2, nv)`` and the rotated offsets ``w`` of each link's centre."""
        qpos = np.asarray(qpos, dtype=float)
        phi = self._absolute(qpos[..., 1:] - self.qpos0[1:])
        c, s = np.cos(phi), np.sin(phi)
        rotated_com = _rotate(c, s, self.com_offsets)  # (..., n, 2)
        rotated_hinge = _rotate(c[..., :-1], s[..., :-1], self.hinge_offsets)  # (..., n-1, 2)
        n = self.n
        J = np.zeros(phi.shape[:-1] + (n, 2, n + 1))
        J[..., :, 0, 0] = 1.0
        for k in range(n):
            tail = _perp(rotated_com[..., k, :])
            J[..., k, :, k + 1] = self.signs[k] * tail
            for i in range(k - 1, -1, -1):
                tail = tail + _perp(rotated_hinge[..., i, :])
                J[..., k, :, i + 1] = self.signs[i] * tail
        return J, rotated_com, rotated_hinge

    def mass_matrix(self, qpos):
        J, _, _ = self._kinematics(qpos)
        M = np.zeros(J.shape[:-3] + (self.n + 1, self.n + 1))
        for k in range(self.n):  # elementwise sums in a fixed order: a batch row gets the bits of a single run
            a, b = J[..., k, 0, :], J[..., k, 1, :]
            M = M + self.masses[k] * (a[..., :, None] * a[..., None, :] + b[..., :, None] * b[..., None, :])
        rotation = np.zeros(self.n + 1)
        for k in range(self.n):  # j_k = d(phi_k)/dq = (0, s_1, ..., s_k, 0, ...)
            rotation[1:] = np.where(np.arange(self.n) <= k, self.signs, 0.0)
            M = M + self.inertias[k] * np.outer(rotation, rotation)
        M[..., 0, 0] += self.cart_mass
        return M + np.diag(self.armature)

    def bias_force(self, qpos, qvel):
        J, rotated_com, rotated_hinge = self._kinematics(qpos)
        squared = self._absolute(np.asarray(qvel, dtype=float)[..., 1:]) ** 2  # phi_k'^2, (..., n)
        acceleration = -rotated_com * squared[..., :, None]  # a_k = -sum_{j<=k} w_kj phi_j'^2
        centripetal_hinges = np.cumsum(rotated_hinge * squared[..., :-1, None], axis=-2)
        acceleration[..., 1:, :] -= centripetal_hinges
        weighted = self.masses[:, None] * (acceleration - self.gravity_vector)  # m_k (a_k - g), (..., n, 2)
        bias = np.zeros(J.shape[:-3] + (self.n + 1,))
        for k in range(self.n):
            bias = bias + J[..., k, 0, :] * weighted[..., k, 0:1] + J[..., k, 1, :] * weighted[..., k, 1:2]
        bias[..., 0] -= self.cart_mass * self.gravity_vector[0]
        return bias

    def joint_passive_force(self, qpos, qvel):
        """MuJoCo's ``qfrc_passive``: ``-stiffness (q - qpos_spring) - damping q'``, ``(..., nv)``."""
        return tree.joint_passive_force(self.damping, self.stiffness, self.spring_reference, qpos, qvel)

    def qacc(self, qpos, qvel, u, tau=None):
        passive = self.joint_passive_force(qpos, qvel)
        return super().qacc(qpos, qvel, u, passive if tau is None else passive + tau)

    def actuator_force(self, u):
        u = np.asarray(u, dtype=float)[..., 0]
        return np.concatenate((u[..., None], np.zeros(u.shape + (self.n,))), axis=-1)

    # --- the SIMO form the controllers use ----------------------------------
    def control_affine(self, x):
        """``(f, b)``, each ``(..., n+1)`` ordered (link 1, ..., link n, cart): ``x_{2i}' = f_i + b_i u``.

        Solved from the Lagrangian (joint damping and springs included), mapped to the paper's coordinates; the
        solve is an elimination whose bits the compiled kernel repeats (:func:`~fuzzy_sm._arrays.solve_by_elimination`).
        """
        qpos, qvel = self.joint_state(x)
        free = self.joint_passive_force(qpos, qvel) - self.bias_force(qpos, qvel)
        inputs = np.broadcast_to(self.actuator_force(np.ones(1)), free.shape)
        solved = solve_by_elimination(self.mass_matrix(qpos), np.stack((free, inputs), axis=-1))
        P = self._paper_from_joints
        return matvec(P, solved[..., 0]), matvec(P, solved[..., 1])

    def paper_qacc(self, qpos, qvel, u):
        """``f + b u`` of :meth:`control_affine` (what the controllers see), in MuJoCo's order."""
        f, b = self.control_affine(self.observe(qpos, qvel))
        return self.disturbance_to_qacc(f + b * np.asarray(u, dtype=float)[..., :1])

    def disturbance_to_qacc(self, d):
        # d_i adds to the i-th paper acceleration (links' absolute angles, then the cart). Products by matvec
    # here and above: a simulation of a batch gets the bits it gets alone.
        return matvec(self._joints_from_paper, np.asarray(d, dtype=float))

    # --- compiled forms: the common ones from .cart_pendulum_kernels (KernelModuleForms), then this family's own
    # (docs/compiled_kernels.md "Plant kernels")
    KERNELS = kernels

    def compiled_control_affine(self):
        """``control_affine(x, f (n+1,) OUT, b (n+1,) OUT, *args)``: the model of the SIMO controllers."""
        return self._part("control_affine")


def identify_cart_pendulum(model: mujoco.MjModel) -> CartPendulum:
    """The family's identification (registered in :data:`fuzzy_sm.registry.FAMILIES`)."""
    return CartPendulum(model)


def _identify(model: mujoco.MjModel) -> tuple[int, list[int]]:
    """``(cart body, [link bodies])`` of a cart-pendulum, or ModelStructureError saying what was found."""
    need = "the cart-pendulum family needs one slide joint carrying a chain of hinges"
    slides = np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE)
    found = tree.joint_summary(model)
    if len(slides) != 1:
        raise ModelStructureError(f"{'no slide joint' if not len(slides) else f'{len(slides)} slide joints'} "
                                  f"({found}); {need}")
    if not np.all(np.isin(model.jnt_type, [int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE)])):
        raise ModelStructureError(f"found {found}; {need}, and no other kind of joint")
    cart = int(model.jnt_bodyid[slides[0]])
    if tree._carrier(model, cart) != 0:
        raise ModelStructureError(f"the slide joint {tree.joint_label(model, slides[0])} moves a body carried by "
                                  "another "
                                  f"joint; {need}, the slide's body carried by the world")
    chain = tree.moving_chain(model, cart)
    if len(chain) == 1:
        raise ModelStructureError(f"the slide joint carries no hinge ({found}); {need}")
    jointed = int(np.count_nonzero(model.body_jntnum[1:]))
    if jointed != len(chain) or any(model.body_jntnum[b] != 1 for b in chain):
        raise ModelStructureError(f"found {found}, not all on one chain below the slide with one joint per body; "
                                  f"{need}")
    if model.nu != 1:
        raise ModelStructureError(f"{model.nu} actuators; the family needs one motor on the slide joint")
    _require_motor_on_slide(model, int(slides[0]))
    tree.require_no_foreign_forces(model)
    return cart, chain[1:]


def _require_motor_on_slide(model: mujoco.MjModel, slide: int) -> None:
    motor = (model.actuator_trntype[0] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[0, 0] == slide
             and model.actuator_dyntype[0] == mujoco.mjtDyn.mjDYN_NONE
             and model.actuator_gaintype[0] == mujoco.mjtGain.mjGAIN_FIXED
             and model.actuator_biastype[0] == mujoco.mjtBias.mjBIAS_NONE)
    if not motor:
        raise ModelStructureError("the actuator is not a <motor> on the slide joint (force = gear * gain * ctrl); "
                                  "the family's input is one force on the cart")


def _plane(model: mujoco.MjModel, data: mujoco.MjData, joints: list[int]) -> tree.Plane:
    """The plane of motion, with ``e_a`` along the slide; refuses hinges that are not parallel or not
    perpendicular to the slide."""
    slide_axis, normal = data.xaxis[joints[0]].copy(), data.xaxis[joints[1]].copy()
    for joint in joints[2:]:
        if np.linalg.norm(np.cross(data.xaxis[joint], normal)) > tree.AXIS_TOLERANCE:
            angle = np.degrees(np.arccos(np.clip(abs(data.xaxis[joint] @ normal), 0, 1)))
            first, other = tree.joint_label(model, joints[1]), tree.joint_label(model, joint)
            raise ModelStructureError(f"hinges {first} and {other} "
                                      f"are {angle:.3g} deg from parallel; the cart-pendulum family needs parallel "
                                      "hinge axes (a planar chain)")
    if abs(slide_axis @ normal) > tree.AXIS_TOLERANCE:
        raise ModelStructureError(f"the slide {tree.joint_label(model, joints[0])} is not perpendicular to the hinge "
                                  "axes; the cart-pendulum family needs the cart to move in the pendulum's plane")
    return tree.Plane(normal, slide_axis, np.cross(normal, slide_axis))


def _validation_ranges(model: mujoco.MjModel) -> dict:
    """Samples of ``fuzzy-sm validate``: inside the joint limits (no limit force), the force ``u`` (ctrl = u /
    gear) inside ctrlrange and forcerange (no clamping), where the analytic model is MuJoCo exactly."""
    qpos = []
    for joint in range(model.njnt):
        centre = model.qpos0[model.jnt_qposadr[joint]]
        low, high = (centre - 2.0, centre + 2.0) if model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_SLIDE \
            else (centre - np.pi, centre + np.pi)
        if model.jnt_limited[joint]:
            lo, hi = model.jnt_range[joint] + np.array([1, -1]) * model.jnt_margin[joint]
            inset = 0.01 * (hi - lo)  # the soft limit acts from `margin` on: stay clear of it
            low, high = max(low, lo + inset), min(high, hi - inset)
        qpos.append((float(low), float(high)))
    gear = abs(model.actuator_gear[0, 0] * model.actuator_gainprm[0, 0])
    force = 50.0
    if model.actuator_ctrllimited[0]:
        force = min(force, float(np.abs(model.actuator_ctrlrange[0]).min()) * gear)
    if model.actuator_forcelimited[0]:
        force = min(force, float(np.abs(model.actuator_forcerange[0]).min()) * abs(model.actuator_gear[0, 0]))
    return {"qpos": qpos, "qvel": 5.0, "ctrl": force, "disturbance": 20.0}


def _rotate(c, s, vectors):
    """``R(phi_k) v_k`` for each k: ``c, s`` ``(..., k)``, ``vectors`` ``(k, 2)`` -> ``(..., k, 2)``."""
    return np.stack((c * vectors[:, 0] - s * vectors[:, 1], s * vectors[:, 0] + c * vectors[:, 1]), axis=-1)


def _perp(v):
    """``v`` turned by +90 deg in the plane (``d R(phi) v / d phi`` at ``R v``), ``(..., 2)``."""
    return stack_last(-v[..., 1], v[..., 0])


def _relative(absolute):
    """Differences of consecutive links' values ``(..., n)`` (the first one against the cart's 0)."""
    return np.diff(absolute, axis=-1, prepend=0.0)


def _interleave(positions, rates):
    """``(p1, r1, p2, r2, ...)`` from positions and rates ``(..., m)`` each -> ``(..., 2m)``."""
    return np.stack((positions, rates), axis=-1).reshape(positions.shape[:-1] + (2 * positions.shape[-1],))


register_family("cart_pendulum", identify_cart_pendulum, label="cart with an n-link pendulum (docs/models/families.md)")
