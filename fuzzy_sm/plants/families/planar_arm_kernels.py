"""Compiled kernels of the planar arm family (docs/models/planar_arm.md §3-§4), one simulation per call.

Each function is the numba twin of a :class:`~fuzzy_sm.plants.families.planar_arm.PlanarArm`
method, with the plant's constants as trailing arguments (handed out by its ``compiled_*``
methods, in the order of :data:`ARGUMENTS`) and the result written into output arrays
(docs/compiled_kernels.md, "Plant kernels"). The arithmetic is the numpy method's, in the
same order; results are bit-identical except where numba's libm ``sin``/``cos`` differ
from numpy's by an ulp.

Vectors in MuJoCo's coordinates are ``nq = nv`` wide: the arm's two dofs at ``arm_dofs``,
the passengers' (slide joints of other trees, the reacher's target) at ``passenger_dofs``
with their constant mass block and gravity force (docs/models/planar_arm.md §4). Shapes:
``qpos, qvel`` ``(nv,)``, ``x`` ``(4,)`` (``q1, q2, q1', q2'``), ``u``, ``d`` ``(2,)``, ``M``
``(nv, nv)``; the arm's own model of :func:`joint_space_model` ``(2, 2)`` and ``(2,)`` (its ``h`` with the joints'
damping and springs: docs/models/planar_arm.md §3).
"""

from __future__ import annotations

import math

import numpy as np

from ...fuzzy.kernels import njit

_COUPLING = ("ref", "kc", "ks", "sign")
#: Each kernel's constants, by the plant's attribute names (``PlanarArm.compiled_*`` hands them out).
ARGUMENTS = {
    "observe": ("arm_dofs",),
    "joint_state": ("arm_dofs", "qpos0"),
    "mass_matrix": ("arm_dofs", "passenger_dofs", "passenger_mass", *_COUPLING, "A", "B", "armature1", "armature2"),
    "bias_force": ("arm_dofs", "passenger_dofs", "passenger_bias", *_COUPLING, "gravity_cos1", "gravity_sin1",
                   "gravity_cos2", "gravity_sin2"),
    "joint_space_model": (*_COUPLING, "A", "B", "armature1", "armature2", "gravity_cos1", "gravity_sin1",
                          "gravity_cos2", "gravity_sin2", "arm_dofs", "damping", "stiffness", "spring_reference"),
    "passive": ("arm_dofs", "viscous", "coulomb"),
    "actuator_force": ("arm_dofs",),
    "disturbance_to_qacc": ("arm_dofs",),
}
#: How many axes each constant has for one simulation (a merged sweep plant's carry one more).
NDIM = {"arm_dofs": 1, "passenger_dofs": 1, "qpos0": 1, "passenger_mass": 2, "passenger_bias": 1, "ref": 1,
        "viscous": 1, "coulomb": 1, "damping": 1, "stiffness": 1, "spring_reference": 1}
_INTEGERS = ("arm_dofs", "passenger_dofs")


def arguments(plant, kernel: str) -> tuple | None:
    """The constants of ``kernel`` for ``plant`` (floats, C-contiguous arrays), or ``None`` for a merged sweep
    plant whose constants carry a batch axis (each run's own plant gives its simulation's)."""
    values = []
    for name in ARGUMENTS[kernel]:
        value = getattr(plant, name)
        ndim = NDIM.get(name, 0)
        if np.ndim(value) != ndim:
            return None
        dtype = np.int64 if name in _INTEGERS else float
        values.append(float(value) if ndim == 0 else np.ascontiguousarray(value, dtype=dtype))
    return tuple(values)


@njit
def observe(qpos, qvel, x, arm_dofs):
    """``x = (q1, q2, q1', q2')`` of the arm's dofs."""
    x[0], x[1] = qpos[arm_dofs[0]], qpos[arm_dofs[1]]
    x[2], x[3] = qvel[arm_dofs[0]], qvel[arm_dofs[1]]


@njit
def joint_state(x, qpos, qvel, arm_dofs, qpos0):
    """MuJoCo's ``(qpos, qvel)`` from ``x``: the arm's dofs from ``x``, the passengers at ``qpos0`` at rest."""
    qpos[:] = qpos0
    qvel[:] = 0.0
    qpos[arm_dofs[0]], qpos[arm_dofs[1]] = x[0], x[1]
    qvel[arm_dofs[0]], qvel[arm_dofs[1]] = x[2], x[3]


@njit
def _coupling(q2, ref, kc, ks, sign):
    """``(w, h)`` of the elbow angle: ``w = kc cos theta2 - s ks sin theta2``, ``h = dw/dtheta2``."""
    theta2 = q2 - ref[1]
    c, s = math.cos(theta2), math.sin(theta2)
    return kc * c - sign * ks * s, -kc * s - sign * ks * c


@njit
def _arm_mass(q2, M, ref, kc, ks, sign, A, B, armature1, armature2):
    """The arm's ``(2, 2)`` mass matrix into ``M``."""
    w, _ = _coupling(q2, ref, kc, ks, sign)
    m12 = sign * (B + w)
    M[0, 0], M[0, 1], M[1, 0], M[1, 1] = A + 2 * w + armature1, m12, m12, B + armature2


@njit
def _arm_bias(q1, q2, v1, v2, ref, kc, ks, sign, gravity_cos1, gravity_sin1, gravity_cos2, gravity_sin2):
    """The arm's two bias forces ``(C q' + G)``."""
    _, h = _coupling(q2, ref, kc, ks, sign)
    theta1 = q1 - ref[0]
    phi = theta1 + sign * (q2 - ref[1])
    outer = gravity_cos2 * math.cos(phi) - gravity_sin2 * math.sin(phi)
    g1 = -(gravity_cos1 * math.cos(theta1) - gravity_sin1 * math.sin(theta1)) - outer
    return 2 * h * v1 * v2 + sign * h * v2 * v2 + g1, -h * v1 * v1 - sign * outer


@njit
def joint_space_model(x, M, h, ref, kc, ks, sign, A, B, armature1, armature2, gravity_cos1, gravity_sin1,
                      gravity_cos2, gravity_sin2, arm_dofs, damping, stiffness, spring_reference):
    """The arm's own ``(M (2, 2), h (2,))`` at the state ``x``, ``h = C q' + G - qfrc_passive`` (the joints'
    damping and springs): the model joint-space controllers invert (``PlanarArm.joint_space_model``)."""
    _arm_mass(x[1], M, ref, kc, ks, sign, A, B, armature1, armature2)
    bias1, bias2 = _arm_bias(x[0], x[1], x[2], x[3], ref, kc, ks, sign, gravity_cos1, gravity_sin1, gravity_cos2,
                             gravity_sin2)
    a1, a2 = arm_dofs[0], arm_dofs[1]  # the order of PlanarArm.joint_space_model (chain.joint_passive_force)
    h[0] = bias1 - (-(stiffness[a1] * (x[0] - spring_reference[a1])) - damping[a1] * x[2])
    h[1] = bias2 - (-(stiffness[a2] * (x[1] - spring_reference[a2])) - damping[a2] * x[3])


@njit
def mass_matrix(qpos, M, arm_dofs, passenger_dofs, passenger_mass, ref, kc, ks, sign, A, B, armature1, armature2):
    """``mj_fullM``: the arm's block at its dofs, the passengers' constant block at theirs, zero between."""
    arm = np.empty((2, 2))
    _arm_mass(qpos[arm_dofs[1]], arm, ref, kc, ks, sign, A, B, armature1, armature2)
    M[:, :] = 0.0
    for i in range(2):
        for j in range(2):
            M[arm_dofs[i], arm_dofs[j]] = arm[i, j]
    for i in range(passenger_dofs.shape[0]):
        for j in range(passenger_dofs.shape[0]):
            M[passenger_dofs[i], passenger_dofs[j]] = passenger_mass[i, j]


@njit
def bias_force(qpos, qvel, bias, arm_dofs, passenger_dofs, passenger_bias, ref, kc, ks, sign, gravity_cos1,
               gravity_sin1, gravity_cos2, gravity_sin2):
    """MuJoCo's ``qfrc_bias``: the arm's, and the passengers' constant gravity force."""
    a1, a2 = arm_dofs[0], arm_dofs[1]
    bias[:] = 0.0
    bias[a1], bias[a2] = _arm_bias(qpos[a1], qpos[a2], qvel[a1], qvel[a2], ref, kc, ks, sign, gravity_cos1,
                                   gravity_sin1, gravity_cos2, gravity_sin2)
    for i in range(passenger_dofs.shape[0]):
        bias[passenger_dofs[i]] = passenger_bias[i]


@njit
def _sign(v):
    """``np.sign``: 0 stays 0 and NaN stays NaN."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else v)


@njit
def passive(qpos, qvel, qfrc, arm_dofs, viscous, coulomb):
    """The file's friction ``-(F_d(q) q' + F_s(q'))`` on the arm's dofs, zero elsewhere, into ``qfrc`` (overwritten)."""
    qfrc[:] = 0.0
    for i in range(2):
        q, v = qpos[arm_dofs[i]], qvel[arm_dofs[i]]
        qfrc[arm_dofs[i]] = -(viscous[i] * math.cos(q) * v + coulomb[i] * _sign(v))


@njit
def actuator_force(u, tau, arm_dofs):
    """The joint torques ``u`` at the arm's dofs (the loop writes ``ctrl = u / gear``), zero elsewhere."""
    tau[:] = 0.0
    tau[arm_dofs[0]], tau[arm_dofs[1]] = u[0], u[1]


@njit
def disturbance_to_qacc(d, qacc, arm_dofs):
    """``d`` adds to the arm joints' accelerations as it is, nothing to the passengers'."""
    qacc[:] = 0.0
    qacc[arm_dofs[0]], qacc[arm_dofs[1]] = d[0], d[1]
