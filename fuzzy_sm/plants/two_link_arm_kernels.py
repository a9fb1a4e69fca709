"""Compiled kernels of the two-link arm of paper 002 (docs/models/two_link_arm.md §2-§3), one simulation.

Each function is the numba twin of a :class:`~fuzzy_sm.plants.two_link_arm.TwoLinkArm`
method, with the plant's constants as trailing arguments (handed out by its
``compiled_*`` methods) and the result written into output arrays
(docs/compiled_kernels.md, "Plant kernels"). The arithmetic is the numpy method's,
in the same order: results are bit-identical except where numba's libm
``sin``/``cos`` differ from numpy's by an ulp (≈ 1e-16 relative).

Shapes: ``qpos, qvel`` ``(2,)``, ``x`` ``(4,)`` (``(qpos, qvel)``), ``u`` ``(2,)``.
"""

from __future__ import annotations

import math

from ..fuzzy.kernels import njit


@njit
def observe(qpos, qvel, x):
    """``x = (qpos, qvel)`` into ``x`` (``(4,)``)."""
    x[0], x[1], x[2], x[3] = qpos[0], qpos[1], qvel[0], qvel[1]


@njit
def joint_state(x, qpos, qvel):
    """``(qpos, qvel)`` (``(2,)`` each) from ``x``, the inverse of :func:`observe`."""
    qpos[0], qpos[1], qvel[0], qvel[1] = x[0], x[1], x[2], x[3]


@njit
def mass_matrix(qpos, M, m1, m2, l1, l2, inertia1, inertia2):
    """``M(q)`` of Appendix A plus the links' inertias into ``M`` (``(2, 2)``)."""
    c2 = math.cos(qpos[1])
    m22 = m2 * l2 * l2 + inertia2
    m12 = m22 + m2 * l1 * l2 * c2
    m11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2 * m2 * l1 * l2 * c2 + inertia1 + inertia2
    M[0, 0], M[0, 1], M[1, 0], M[1, 1] = m11, m12, m12, m22


@njit
def bias_force(qpos, qvel, bias, m1, m2, l1, l2, gravity):
    """``C(q, q') q' + G(q)`` (MuJoCo's ``qfrc_bias``) into ``bias`` (``(2,)``)."""
    x1, x2 = qpos[0], qpos[1]
    v1, v2 = qvel[0], qvel[1]
    h = m2 * l1 * l2 * math.sin(x2)
    g2 = m2 * gravity * l2 * math.cos(x1 + x2)
    g1 = (m1 + m2) * gravity * l1 * math.cos(x1) + g2
    bias[0] = (-2 * h * v1 * v2 - h * v2 * v2) + g1
    bias[1] = h * v1 * v1 + g2


@njit
def joint_space_model(x, M, h, m1, m2, l1, l2, inertia1, inertia2, gravity):
    """``(M(q), C q' + G)`` at the state ``x`` (``(4,)``) into ``M`` (``(2, 2)``) and ``h`` (``(2,)``):
    the nominal model the joint-space controllers invert."""
    mass_matrix(x[:2], M, m1, m2, l1, l2, inertia1, inertia2)
    bias_force(x[:2], x[2:], h, m1, m2, l1, l2, gravity)


@njit
def _sign(v):
    """``np.sign``: 0 stays 0 and NaN stays NaN."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else v)


@njit
def passive(qpos, qvel, qfrc, viscous1, viscous2, coulomb1, coulomb2):
    """Paper 002's friction ``-(F_d(x) x' + F_s(x'))`` into ``qfrc`` (``(2,)``), overwriting it."""
    qfrc[0] = -(viscous1 * math.cos(qpos[0]) * qvel[0] + coulomb1 * _sign(qvel[0]))
    qfrc[1] = -(viscous2 * math.cos(qpos[1]) * qvel[1] + coulomb2 * _sign(qvel[1]))


@njit
def actuator_force(u, tau, gear1, gear2):
    """The joint torques ``gear u`` into ``tau`` (``(2,)``)."""
    tau[0], tau[1] = gear1 * u[0], gear2 * u[1]


@njit
def disturbance_to_qacc(d, qacc):
    """``d`` adds to the joints' accelerations as it is: ``qacc = d`` (``(2,)``)."""
    qacc[0], qacc[1] = d[0], d[1]
