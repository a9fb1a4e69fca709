"""Compiled kernels of paper 004's three-module continuum robot (docs/models/continuum3.md), one simulation.

Each function is the numba twin of a :class:`~fuzzy_sm.plants.continuum.Continuum3`
method or of an equation of :mod:`~fuzzy_sm.plants.continuum_equations`, with the
plant's constants as trailing arguments (handed out by its ``compiled_*`` methods)
and results written into output arrays (docs/compiled_kernels.md, "Plant kernels").
The arithmetic is numpy's, in the same order (``B q'`` summed from the first column,
as numpy sums six entries): bit-identical except where numba's libm ``sin``/``cos``
differ from numpy's by an ulp. :func:`inputs_from_generalized` solves
``F_coeff(q) u = Q`` by back-substitution through the matrix's blocks, as
``Continuum3.inputs_from_generalized`` does.

The constants: ``masses, inertias, link_inertias, k1, k2, rest`` ``(3,)`` per module,
``damping`` ``(6, 6)`` (``B``), ``width`` ``d`` and ``gravity``. Paper order
``q = (s1, s2, s3, theta1, theta2, theta3)``; MuJoCo's dofs are ``(s1, th1, s2, th2, s3, th3)``:
paper coordinate ``i`` is MuJoCo dof ``to_mujoco[i]``; MuJoCo dof ``a`` is paper coordinate ``to_paper[a]``.
"""

from __future__ import annotations

import math

import numpy as np

from ..fuzzy.kernels import njit


@njit
def observe(qpos, qvel, x, to_mujoco):
    """``x = (q, q')`` in the paper's order into ``x`` (``(12,)``)."""
    for i in range(6):
        x[i] = qpos[to_mujoco[i]]
        x[6 + i] = qvel[to_mujoco[i]]


@njit
def joint_state(x, qpos, qvel, to_paper):
    """MuJoCo's ``(qpos, qvel)`` (``(6,)`` each) from the paper's state ``x``, the inverse of :func:`observe`."""
    for a in range(6):
        qpos[a] = x[to_paper[a]]
        qvel[a] = x[6 + to_paper[a]]


@njit
def inertia_matrix(q, D, masses, inertias, link_inertias):
    """``D(q)`` (paper order) into ``D`` (``(6, 6)``), as :func:`~.continuum_equations.inertia_matrix`."""
    s2, s3, t1, t2 = q[1], q[2], q[3], q[4]
    m1, m2, m3 = masses[0], masses[1], masses[2]
    i1, i2, i3 = inertias[0], inertias[1], inertias[2]
    m23 = m2 + m3
    c1, sn1, c12, sn12 = math.cos(t1), math.sin(t1), math.cos(t1 + t2), math.sin(t1 + t2)
    c2, sn2 = math.cos(t2), math.sin(t2)
    d14 = -m23 * s2 * sn1 - m3 * s3 * sn12
    d15 = -m3 * s3 * sn12
    d24 = -m3 * s3 * sn2
    d34 = m3 * s2 * sn2
    d44 = i1 + i2 + i3 + m2 * s2 * s2 + m3 * (s2 * s2 + s3 * s3 + 2 * s2 * s3 * c2)
    d45 = i2 + i3 + m3 * s3 * s3 + m3 * s2 * s3 * c2
    d55 = i2 + i3 + m3 * s3 * s3
    l2, l3 = link_inertias[1], link_inertias[2]
    d44, d45, d55 = d44 + l2 + l3, d45 + l3, d55 + l3
    D[:, :] = 0.0
    D[0, 0], D[0, 1], D[0, 2], D[0, 3], D[0, 4] = m1 + m2 + m3, m23 * c1, m3 * c12, d14, d15
    D[1, 0], D[1, 1], D[1, 2], D[1, 3], D[1, 4] = m23 * c1, m23, m3 * c2, d24, d24
    D[2, 0], D[2, 1], D[2, 2], D[2, 3] = m3 * c12, m3 * c2, m3, d34
    D[3, 0], D[3, 1], D[3, 2], D[3, 3], D[3, 4], D[3, 5] = d14, d24, d34, d44, d45, i3
    D[4, 0], D[4, 1], D[4, 3], D[4, 4], D[4, 5] = d15, d24, d45, d55, i3
    D[5, 3], D[5, 4], D[5, 5] = i3, i3, i3


@njit
def coriolis_force(q, q_dot, out, masses):
    """``C(q, q') q'`` (paper order) into ``out`` (``(6,)``), as :func:`~.continuum_equations.coriolis_force`."""
    s2, s3, t1, t2 = q[1], q[2], q[3], q[4]
    v2, v3, w1, w2 = q_dot[1], q_dot[2], q_dot[3], q_dot[4]
    m2, m3 = masses[1], masses[2]
    m23 = m2 + m3
    sn1, c1, sn12, c12 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2)
    sn2, c2 = math.sin(t2), math.cos(t2)
    w12 = w1 + w2
    out[0] = -2 * m23 * sn1 * w1 * v2 - 2 * m3 * sn12 * w12 * v3 - m23 * s2 * c1 * w1 * w1 - m3 * s3 * c12 * w12 * w12
    out[1] = -2 * m3 * sn2 * w12 * v3 - m23 * s2 * w1 * w1 - m3 * s3 * c2 * w12 * w12
    out[2] = m3 * (2 * sn2 * w1 * v2 - s2 * c2 * w1 * w1 - s3 * w12 * w12)
    out[3] = (2 * w1 * v2 * (m23 * s2 + m3 * s3 * c2) + 2 * m3 * w12 * v3 * (s2 * c2 + s3)
              - m3 * s2 * s3 * sn2 * (2 * w1 * w2 + w2 * w2))
    f5 = m3 * s3 * (2 * c2 * w1 * v2 + 2 * w12 * v3 + s2 * sn2 * w1 * w1)
    out[4], out[5] = f5, 0.0 * f5


@njit
def gravity_force(q, out, masses, gravity):
    """The gravity part of ``G`` (paper order) into ``out`` (``(6,)``), as ``continuum_equations.gravity_force``."""
    s2, s3, t1, t2 = q[1], q[2], q[3], q[4]
    m1, m2, m3 = masses[0], masses[1], masses[2]
    g, m23 = gravity, m2 + m3
    sn12 = math.sin(t1 + t2)
    g4 = g * (m23 * s2 * math.sin(t1) + m3 * s3 * sn12)
    out[0] = -(m1 + m2 + m3) * g + 0.0 * g4
    out[1] = -m23 * g * math.cos(t1)
    out[2] = -m3 * g * math.cos(t1 + t2)
    out[3], out[4], out[5] = g4, g * m3 * s3 * sn12, 0.0 * g4


@njit
def add_spring_force(q, out, k1, k2, rest, width):
    """Adds the springs' part of ``G`` (paper order, :func:`~.continuum_equations.spring_force`) to ``out``."""
    for i in range(3):
        one = q[i] + width / 2 * q[3 + i] - rest[i]
        two = q[i] - width / 2 * q[3 + i] - rest[i]
        f1, f2 = k1[i] * one, k2[i] * two
        out[i] = out[i] + (f1 + f2)
        out[3 + i] = out[3 + i] + width / 2 * (f1 - f2)


@njit
def joint_space_model(x, D, h, masses, inertias, link_inertias, k1, k2, rest, damping, width, gravity):
    """``(D(q), C q' + B q' + G(q))`` at the state ``x`` (``(12,)``), paper order, into ``D`` (``(6, 6)``)
    and ``h`` (``(6,)``), as ``Continuum3.joint_space_model``."""
    q, q_dot = x[:6], x[6:]
    inertia_matrix(q, D, masses, inertias, link_inertias)
    coriolis_force(q, q_dot, h, masses)
    potential = np.empty(6)
    gravity_force(q, potential, masses, gravity)
    add_spring_force(q, potential, k1, k2, rest, width)
    for i in range(6):
        total = 0.0
        for j in range(6):
            total += damping[i, j] * q_dot[j]
        h[i] = (h[i] + total) + potential[i]


@njit
def mass_matrix(qpos, M, to_mujoco, to_paper, masses, inertias, link_inertias):
    """``M(q)`` in MuJoCo's dof order into ``M`` (``(6, 6)``)."""
    q, D = np.empty(6), np.empty((6, 6))
    for i in range(6):
        q[i] = qpos[to_mujoco[i]]
    inertia_matrix(q, D, masses, inertias, link_inertias)
    for a in range(6):
        for b in range(6):
            M[a, b] = D[to_paper[a], to_paper[b]]


@njit
def bias_force(qpos, qvel, bias, to_mujoco, to_paper, masses, gravity):
    """``C q' + G_gravity`` (MuJoCo's ``qfrc_bias``) in MuJoCo's dof order into ``bias`` (``(6,)``)."""
    q, q_dot, coriolis, weight = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    for i in range(6):
        q[i], q_dot[i] = qpos[to_mujoco[i]], qvel[to_mujoco[i]]
    coriolis_force(q, q_dot, coriolis, masses)
    gravity_force(q, weight, masses, gravity)
    for a in range(6):
        bias[a] = coriolis[to_paper[a]] + weight[to_paper[a]]


@njit
def disturbance_to_qacc(d, qacc, to_paper):
    """``d`` (paper order) into MuJoCo's ``qacc`` order."""
    for a in range(6):
        qacc[a] = d[to_paper[a]]


@njit
def input_wrenches(qpos, u, xfrc, bodies, tips, half_width):
    """Adds the actuator forces ``u`` (``(6,)``) as body wrenches to ``xfrc`` (``(nbody, 6)``).

    As ``Continuum3.input_wrenches``: module ``j``'s push ``u_{2j-1} + u_{2j}`` along its axis
    (``-z`` turned about ``+y`` by the bending below it) on its slide body, the couple
    ``(d/2)(u_{2j-1} - u_{2j})`` about ``y`` on its tip body.
    """
    heading = 0.0
    for j in range(3):
        push = u[2 * j] + u[2 * j + 1]
        body, tip = bodies[j], tips[j]
        xfrc[body, 0] = xfrc[body, 0] + -math.sin(heading) * push
        xfrc[body, 2] = xfrc[body, 2] + -math.cos(heading) * push
        xfrc[tip, 4] = xfrc[tip, 4] + half_width * (u[2 * j] - u[2 * j + 1])
        heading += qpos[2 * j + 1]


@njit
def inputs_from_generalized(x, Q, u, half_width):
    """The actuator forces ``u`` (``(6,)``) with ``F_coeff(q) u = Q`` (paper order), as
    ``Continuum3.inputs_from_generalized``.

    ``F_coeff`` acts on the pushes ``P_j = u_{2j-1} + u_{2j}`` and the couples
    ``C_j = u_{2j-1} - u_{2j}`` through two triangular blocks (docs/models/continuum3.md):
    ``Q_{1..3}`` are the pushes along the chain, ``Q_{4..6}`` the couples, plus the
    lever ``s2 sin(theta2)`` of the last push on module 1's bending.
    """
    s2, t1, t2 = x[1], x[3], x[4]
    c1, c12, c2, lever = math.cos(t1), math.cos(t1 + t2), math.cos(t2), s2 * math.sin(t2)
    push3 = Q[2]
    push2 = Q[1] - c2 * push3
    push1 = Q[0] - c1 * push2 - c12 * push3
    couple3 = Q[5] / half_width
    couple2 = Q[4] / half_width - couple3
    couple1 = (Q[3] - lever * push3) / half_width - couple2 - couple3
    u[0], u[1] = (push1 + couple1) / 2, (push1 - couple1) / 2
    u[2], u[3] = (push2 + couple2) / 2, (push2 - couple2) / 2
    u[4], u[5] = (push3 + couple3) / 2, (push3 - couple3) / 2
