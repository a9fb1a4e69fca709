"""Paper 004's three-module planar continuum robot as an analytic plant (docs/models/continuum3.md).

The paper's coordinates are ``q = (s1, s2, s3, theta1, theta2, theta3)``; MuJoCo's
``qpos`` is in tree order ``(s1, th1, s2, th2, s3, th3)``, and every matrix here is
permuted between the two by joint name. The state is ``x = (q, q_dot)`` in the
paper's order. The equations are :mod:`fuzzy_sm.plants.continuum_equations`; the
parameters are read from the compiled ``models/continuum3.xml`` (written by
:mod:`fuzzy_sm.plants.continuum_mjcf`): point masses and rotational inertias from
the tip bodies, the sides' stiffness, damping, rest length and lever ``d/2`` from the
fixed tendons, gravity from the options.

MuJoCo realises the springs and dampers itself (the tendons), so the plant applies
no passive force. The six actuator forces ``u`` are body wrenches, written into
``xfrc_applied`` by :meth:`Continuum3.input_wrenches` every physics step: on module
``j``'s slide body, the force ``(u_{2j-1} + u_{2j})`` along its axis at the tip; on
its tip body, the couple ``(d/2)(u_{2j-1} - u_{2j})`` about the hinge axis. Their
generalized force is ``F_coeff(q) u`` exactly (checked by ``fuzzy-sm validate``).
"""

from __future__ import annotations

import mujoco
import numpy as np

from .._arrays import matvec, stack_last, unstack
from ..registry import register_plant
from . import continuum_equations as eq
from . import continuum_kernels as kernels
from .base import ModelStructureError, Parameter, Plant, axis_inertia, model_name, require
from .kernel_parts import part

_HINGE_AXIS = np.array([0.0, 1.0, 0.0])
_SLIDE_AXIS = np.array([0.0, 0.0, -1.0])
_MODULES = (1, 2, 3)
#: Paper coordinate i is MuJoCo dof PAPER_TO_MUJOCO[i] (the tree order is checked by from_model).
PAPER_TO_MUJOCO = np.array([0, 2, 4, 1, 3, 5])
MUJOCO_TO_PAPER = np.argsort(PAPER_TO_MUJOCO)


def _tendon(model, side, j):
    return model.tendon(f"spring{side}_{j}").id


def _set_tendon(field: str, side: int, j: int, both: bool = False):
    def setter(model: mujoco.MjModel, value: float) -> None:
        array = getattr(model, field)
        array[_tendon(model, side, j)] = (value, value) if both else value
    return setter


def _set_inertia(j: int):
    def setter(model: mujoco.MjModel, value: float) -> None:
        model.body_inertia[model.body(f"module{j}_tip").id] = value
    return setter


def _parameters() -> dict[str, Parameter]:
    found: dict[str, Parameter] = {}
    for j in _MODULES:
        found[f"mass{j}"] = Parameter(f"point mass at module {j}'s tip [kg]",
                                      lambda m, j=j: float(m.body(f"module{j}_tip").mass[0]),
                                      lambda m, v, j=j: m.body_mass.__setitem__(m.body(f"module{j}_tip").id, v))
        found[f"inertia{j}"] = Parameter(f"rotational inertia of module {j} [kg m^2]",
                                         lambda m, j=j: float(m.body(f"module{j}_tip").inertia[1]), _set_inertia(j))
        for side in (1, 2):
            found[f"stiffness{side}_{j}"] = Parameter(
                f"stiffness of side {side} of module {j} [N/m]",
                lambda m, side=side, j=j: float(m.tendon_stiffness[_tendon(m, side, j)]),
                _set_tendon("tendon_stiffness", side, j))
            found[f"damping{side}_{j}"] = Parameter(
                f"damping of side {side} of module {j} [N s/m]",
                lambda m, side=side, j=j: float(m.tendon_damping[_tendon(m, side, j)]),
                _set_tendon("tendon_damping", side, j), positive=False)
    found["gravity"] = Parameter("gravity g [m/s^2]", lambda m: float(-m.opt.gravity[2]),
                                 lambda m, g: m.opt.gravity.__setitem__(slice(None), (0.0, 0.0, -g)))
    return found


class Continuum3(Plant):
    """Analytic three-module planar continuum robot of paper 004 (docs/models/continuum3.md)."""

    model_name = "continuum3"
    state_names = ("s1", "s2", "s3", "theta1", "theta2", "theta3",
                   "s1_dot", "s2_dot", "s3_dot", "theta1_dot", "theta2_dot", "theta3_dot")
    state_descriptions = tuple(
        [f"length of module {j} [m]" for j in _MODULES] + [f"bending angle of module {j} [rad]" for j in _MODULES]
        + [f"rate of the length of module {j} [m/s]" for j in _MODULES]
        + [f"rate of the bending of module {j} [rad/s]" for j in _MODULES])
    output_names = state_names[:6]
    output_rates = state_names[6:]
    reference_names = ("r_s1", "r_s2", "r_s3", "r_theta1", "r_theta2", "r_theta3")
    input_names = ("u1", "u2", "u3", "u4", "u5", "u6")
    input_descriptions = tuple(f"actuator {i} force, side {2 - i % 2} of module {(i + 1) // 2} [N]" for i in range(1, 7))
    disturbance_names = ("d1", "d2", "d3", "d4", "d5", "d6")
    validation_ranges = {"qpos": [(0.1, 0.6), (-1.5, 1.5)] * 3, "qvel": 3.0, "ctrl": 20.0, "disturbance": 5.0}
    # The docs page's tolerances: bias and passive forces within 1e-9, everything else within 1e-10;
    # the printed D has no slide-link inertias (1e-14 in D, up to ~1e-10 in qacc): 1e-9.
    validation_tolerances = {"bias": 1e-9, "passive": 1e-9, "paper": 1e-9}
    parameters = _parameters()
    #: The inputs are body wrenches the plant computes (:meth:`input_wrenches`), not MJCF actuators.
    inputs_as_wrenches = True

    def __init__(self, constants: eq.Constants, bodies: np.ndarray, tips: np.ndarray, nbody: int):
        self.constants = constants
        self.bodies, self.tips, self.nbody = bodies, tips, nbody
        self.damping = eq.damping_matrix(constants)

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "Continuum3":
        require(model_name(model) == cls.model_name, f"model name is {model_name(model)!r}, expected {cls.model_name!r}")
        try:
            bodies = np.array([model.body(f"module{j}").id for j in _MODULES])
            tips = np.array([model.body(f"module{j}_tip").id for j in _MODULES])
            slides = [model.joint(f"s{j}").id for j in _MODULES]
            hinges = [model.joint(f"th{j}").id for j in _MODULES]
            springs = [[_tendon(model, side, j) for j in _MODULES] for side in (1, 2)]
        except KeyError as err:
            raise ModelStructureError(f"needs bodies module1..3, module1..3_tip, joints s1..3, th1..3 and "
                                      f"fixed tendons spring1_1..spring2_3 ({err})") from None
        require(model.njnt == 6 and model.nv == 6 and model.nu == 0, "exactly the six joints and no actuators")
        order = [joint for pair in zip(slides, hinges) for joint in pair]
        require(list(model.jnt_dofadr[order]) == list(range(6)), "dofs in tree order s1, th1, s2, th2, s3, th3")
        parent = 0
        for j, body, tip, slide, hinge in zip(_MODULES, bodies, tips, slides, hinges):
            require(model.body_parentid[body] == parent and model.body_parentid[tip] == body,
                    f"chain ... -> module{j} -> module{j}_tip -> ...")
            for b in (body, tip):
                require(np.allclose(model.body_pos[b], 0) and np.allclose(model.body_quat[b], (1, 0, 0, 0))
                        and np.allclose(model.body_ipos[b], 0), f"bodies of module {j} at their parent's origin, "
                        "unrotated, with the mass at the origin")
            require(model.jnt_type[slide] == mujoco.mjtJoint.mjJNT_SLIDE and model.jnt_bodyid[slide] == body
                    and np.allclose(model.jnt_axis[slide], _SLIDE_AXIS), f"s{j}: a slide along 0 0 -1 on module{j}")
            require(model.jnt_type[hinge] == mujoco.mjtJoint.mjJNT_HINGE and model.jnt_bodyid[hinge] == tip
                    and np.allclose(model.jnt_axis[hinge], _HINGE_AXIS) and np.allclose(model.jnt_pos[hinge], 0),
                    f"th{j}: a hinge about 0 1 0 at module{j}_tip's origin")
            require(model.body_mass[body] < 1e-12 and axis_inertia(model, body, _HINGE_AXIS) < 1e-12,
                    f"module{j} (the slide) is massless: module{j}_tip carries the point mass and the inertia")
            parent = tip
        for name, values in (("damping", model.dof_damping), ("armature", model.dof_armature),
                             ("frictionloss", model.dof_frictionloss), ("stiffness", model.jnt_stiffness)):
            require(not np.any(values), f"joint {name} must be 0 (the sides are the tendons)")
        levers = cls._levers(model, springs, slides, hinges)
        others = np.setdiff1d(np.arange(model.ntendon), np.ravel(springs))
        require(not (np.any(model.tendon_stiffness[others]) or np.any(model.tendon_damping[others])),
                "tendons other than the springs are drawing only (no stiffness or damping)")
        rest = model.tendon_lengthspring[np.ravel(springs)]
        require(np.allclose(rest[:, 0], rest[:, 1]) and np.allclose(rest[:3, 0], rest[3:, 0]),
                "both sides of a module share one rest length (springlength L L)")
        require(np.allclose(model.opt.gravity[:2], 0) and model.opt.gravity[2] < 0, "gravity must point along -z")
        k, c = model.tendon_stiffness, model.tendon_damping
        constants = eq.Constants(
            masses=tuple(float(model.body_mass[t] + model.body_mass[b]) for t, b in zip(tips, bodies)),
            inertias=tuple(axis_inertia(model, t, _HINGE_AXIS) for t in tips),
            k1=tuple(float(k[t]) for t in springs[0]), k2=tuple(float(k[t]) for t in springs[1]),
            c1=tuple(float(c[t]) for t in springs[0]), c2=tuple(float(c[t]) for t in springs[1]),
            rest=tuple(float(r) for r in rest[:3, 0]), width=2 * levers, gravity=float(-model.opt.gravity[2]),
            link_inertias=tuple(axis_inertia(model, b, _HINGE_AXIS) for b in bodies))
        return cls(constants, bodies, tips, model.nbody)

    @staticmethod
    def _levers(model, springs, slides, hinges) -> float:
        """The half width ``d/2``: each side is ``s_j +- (d/2) theta_j``, one ``d`` for all modules."""
        found = set()
        for side, sign in ((0, 1.0), (1, -1.0)):
            for tendon, slide, hinge in zip(springs[side], slides, hinges):
                adr, num = model.tendon_adr[tendon], model.tendon_num[tendon]
                require(model.tendon_limited[tendon] == 0 and num == 2
                        and np.all(model.wrap_type[adr : adr + 2] == mujoco.mjtWrap.mjWRAP_JOINT),
                        "each spring is a fixed tendon on its module's slide and hinge")
                coef = dict(zip(model.wrap_objid[adr : adr + 2], model.wrap_prm[adr : adr + 2]))
                require(coef.get(slide) == 1.0 and hinge in coef and sign * coef[hinge] > 0,
                        "spring1_j is s_j + (d/2) th_j and spring2_j is s_j - (d/2) th_j")
                found.add(round(abs(float(coef[hinge])), 15))
        require(len(found) == 1, "one lever d/2 for every side")
        return found.pop()

    # --- state ------------------------------------------------------------------
    def observe(self, qpos, qvel):
        return np.concatenate((np.asarray(qpos)[..., PAPER_TO_MUJOCO], np.asarray(qvel)[..., PAPER_TO_MUJOCO]), axis=-1)

    def joint_state(self, x):
        x = np.asarray(x, dtype=float)
        return x[..., :6][..., MUJOCO_TO_PAPER], x[..., 6:][..., MUJOCO_TO_PAPER]

    # --- the paper's coordinates ---------------------------------------------------
    def joint_space_model(self, x):
        """``(D(q), C q' + B q' + G(q))`` in the paper's order, ``(..., 6, 6)`` and ``(..., 6)``.

        The model a joint-space controller inverts: everything but the inputs.
        """
        x = np.asarray(x, dtype=float)
        q, q_dot = x[..., :6], x[..., 6:]
        p = self.constants
        h = eq.coriolis_force(p, q, q_dot) + matvec(self.damping, q_dot) + eq.potential_gradient(p, q)
        return eq.inertia_matrix(p, q), h

    def inputs_from_generalized(self, x, Q):
        """The actuator forces ``u = F_coeff(q)^-1 Q`` giving the generalized force ``Q`` (paper order).

        ``F_coeff`` acts on the pushes ``P_j = u_{2j-1} + u_{2j}`` and the couples
        ``C_j = u_{2j-1} - u_{2j}`` through two triangular blocks (see :func:`eq.input_matrix`):
        ``Q_1..Q_3`` are the pushes along the chain, ``Q_4..Q_6`` the couples plus the lever
        ``s2 sin(theta2)`` of the last push on module 1's bending. Back-substitution through
        them is exact where a general solve is not, and is what the compiled kernel does
        (:func:`fuzzy_sm.plants.continuum_kernels.inputs_from_generalized`), operation for operation.
        """
        _, s2, _, t1, t2 = unstack(np.asarray(x, dtype=float))[:5]
        Q = unstack(np.asarray(Q, dtype=float))
        h = self.constants.width / 2
        c1, c12, c2, lever = np.cos(t1), np.cos(t1 + t2), np.cos(t2), s2 * np.sin(t2)
        push3 = Q[2]
        push2 = Q[1] - c2 * push3
        push1 = Q[0] - c1 * push2 - c12 * push3
        couple3 = Q[5] / h
        couple2 = Q[4] / h - couple3
        couple1 = (Q[3] - lever * push3) / h - couple2 - couple3
        return stack_last((push1 + couple1) / 2, (push1 - couple1) / 2, (push2 + couple2) / 2,
                          (push2 - couple2) / 2, (push3 + couple3) / 2, (push3 - couple3) / 2)

    # --- dynamics in MuJoCo's coordinates ----------------------------------------------
    def _to_mujoco(self, paper):
        return paper[..., MUJOCO_TO_PAPER]

    def mass_matrix(self, qpos):
        D = eq.inertia_matrix(self.constants, np.asarray(qpos)[..., PAPER_TO_MUJOCO])
        return D[..., MUJOCO_TO_PAPER, :][..., MUJOCO_TO_PAPER]

    def bias_force(self, qpos, qvel):
        q, q_dot = np.asarray(qpos)[..., PAPER_TO_MUJOCO], np.asarray(qvel)[..., PAPER_TO_MUJOCO]
        p = self.constants
        return self._to_mujoco(eq.coriolis_force(p, q, q_dot) + eq.gravity_force(p, q))

    def joint_passive_force(self, qpos, qvel):
        """What MuJoCo's tendons apply, ``-(G_springs + B q')``: its ``qfrc_passive``, ``(..., 6)``."""
        q, q_dot = np.asarray(qpos)[..., PAPER_TO_MUJOCO], np.asarray(qvel)[..., PAPER_TO_MUJOCO]
        return self._to_mujoco(-(eq.spring_force(self.constants, q) + matvec(self.damping, q_dot)))

    def actuator_force(self, u, qpos=None):
        """``F_coeff(q) u`` in MuJoCo's order (the input matrix depends on the configuration)."""
        if qpos is None:
            raise ValueError("the continuum robot's input matrix depends on the configuration: pass qpos")
        F = eq.input_matrix(self.constants, np.asarray(qpos)[..., PAPER_TO_MUJOCO])
        return self._to_mujoco(matvec(F, np.asarray(u, dtype=float)))

    def input_wrenches(self, qpos, u) -> np.ndarray:
        """The actuator forces ``u`` (``(..., 6)``) as ``xfrc_applied`` rows, ``(..., nbody, 6)``.

        Module ``j``'s axis points along ``-z`` turned about ``+y`` by
        ``theta_1 + ... + theta_{j-1}``: the force goes on the slide body (applied at
        its centre of mass, the tip), the couple on the tip body.
        """
        qpos, u = np.asarray(qpos, dtype=float), np.asarray(u, dtype=float)
        h = self.constants.width / 2
        if qpos.ndim == 1 and u.ndim == 1:  # one run: plain floats, no array arithmetic per entry
            return self._one_wrench(qpos.tolist(), u.tolist(), h)
        wrenches = np.zeros(np.broadcast_shapes(qpos.shape[:-1], u.shape[:-1]) + (self.nbody, 6))
        heading = 0.0 * qpos[..., 1]
        for j in range(3):
            push, couple = u[..., 2 * j] + u[..., 2 * j + 1], h * (u[..., 2 * j] - u[..., 2 * j + 1])
            wrenches[..., self.bodies[j], 0] = -np.sin(heading) * push
            wrenches[..., self.bodies[j], 2] = -np.cos(heading) * push
            wrenches[..., self.tips[j], 4] = couple
            heading = heading + qpos[..., 2 * j + 1]
        return wrenches

    def _one_wrench(self, qpos: list, u: list, h: float) -> np.ndarray:
        wrenches = np.zeros((self.nbody, 6))
        heading = 0.0
        for j in range(3):
            push = u[2 * j] + u[2 * j + 1]
            wrenches[self.bodies[j], 0] = -np.sin(heading) * push  # numpy's sin, as the batch path
            wrenches[self.bodies[j], 2] = -np.cos(heading) * push
            wrenches[self.tips[j], 4] = h * (u[2 * j] - u[2 * j + 1])
            heading += qpos[2 * j + 1]
        return wrenches

    def qacc(self, qpos, qvel, u, tau=None):
        rhs = self.actuator_force(u, qpos) - self.bias_force(qpos, qvel) + self.joint_passive_force(qpos, qvel)
        if tau is not None:
            rhs = rhs + tau
        return np.linalg.solve(self.mass_matrix(qpos), rhs[..., None])[..., 0]

    def paper_qacc(self, qpos, qvel, u):
        """Paper 004's eq. (1) with its printed ``D`` (the row 3, column 4 typo corrected) and printed ``G``;
        ``C q'`` and ``B`` from the Lagrangian (the printed ``C`` is wrong, docs page)."""
        p = self.constants
        q, q_dot = np.asarray(qpos)[..., PAPER_TO_MUJOCO], np.asarray(qvel)[..., PAPER_TO_MUJOCO]
        D = eq.printed_inertia_matrix(p, q)
        D[..., 2, 3] = p.masses[2] * q[..., 1] * np.sin(q[..., 4])
        rhs = (matvec(eq.input_matrix(p, q), np.asarray(u, dtype=float)) - eq.coriolis_force(p, q, q_dot)
               - matvec(self.damping, q_dot) - eq.printed_potential_gradient(p, q))
        return self._to_mujoco(np.linalg.solve(D, rhs[..., None])[..., 0])

    def disturbance_to_qacc(self, d):
        return self._to_mujoco(np.asarray(d, dtype=float))

    # --- compiled forms (fuzzy_sm.plants.continuum_kernels) ----------------------
    # No compiled actuator_force: the inputs are body wrenches (compiled_input_wrenches), and no
    # compiled passive force: MuJoCo's tendons are the springs and dampers.
    def _arrays(self, *names) -> tuple | None:
        """The named constants as contiguous float arrays of one simulation; ``None`` for a merged sweep plant."""
        p = self.constants
        values = [np.ascontiguousarray(getattr(p, name), dtype=float) for name in names]
        return None if any(v.shape != (3,) for v in values) else tuple(values)

    def _scalars(self) -> tuple | None:
        p = self.constants
        return None if np.ndim(p.width) or np.ndim(p.gravity) else (float(p.width), float(p.gravity))

    def compiled_observe(self):
        return part(kernels.observe, (PAPER_TO_MUJOCO,))

    def compiled_joint_state(self):
        return part(kernels.joint_state, (MUJOCO_TO_PAPER,))

    def compiled_mass_matrix(self):
        arrays = self._arrays("masses", "inertias", "link_inertias")
        return part(kernels.mass_matrix, None if arrays is None else (PAPER_TO_MUJOCO, MUJOCO_TO_PAPER, *arrays))

    def compiled_bias_force(self):
        arrays, numbers = self._arrays("masses"), self._scalars()
        return part(kernels.bias_force, None if arrays is None or numbers is None else (
            PAPER_TO_MUJOCO, MUJOCO_TO_PAPER, *arrays, numbers[1]))

    def compiled_disturbance_to_qacc(self):
        return part(kernels.disturbance_to_qacc, (MUJOCO_TO_PAPER,))

    def compiled_joint_space_model(self):
        """``model(x (12,), D (6, 6) OUT, h (6,) OUT, *args)``: :meth:`joint_space_model` compiled."""
        arrays, numbers = self._arrays("masses", "inertias", "link_inertias", "k1", "k2", "rest"), self._scalars()
        damping = np.ascontiguousarray(self.damping, dtype=float)
        if arrays is None or numbers is None or damping.shape != (6, 6):
            return None
        return part(kernels.joint_space_model, (*arrays, damping, *numbers))

    def compiled_input_wrenches(self):
        """``input_wrenches(qpos (6,), u (6,), xfrc (nbody, 6) INOUT, *args)``: adds :meth:`input_wrenches`."""
        numbers = self._scalars()
        return part(kernels.input_wrenches, None if numbers is None else (
            self.bodies.astype(np.int64), self.tips.astype(np.int64), numbers[0] / 2))

    def compiled_inputs_from_generalized(self):
        """``inputs(x (12,), Q (6,), u (6,) OUT, *args)``: :meth:`inputs_from_generalized` compiled."""
        numbers = self._scalars()
        return part(kernels.inputs_from_generalized, None if numbers is None else (numbers[0] / 2,))

register_plant(Continuum3)  # the analytic model of MJCF files of its model_name (fuzzy_sm.registry)
