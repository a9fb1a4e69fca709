"""Compiled kernels of the double inverted pendulum on a cart (docs/models/double_pendulum.md §2), one simulation.

Each function is the numba twin of a
:class:`~fuzzy_sm.plants.double_pendulum.DoublePendulumCart` method, with the
plant's constants as trailing arguments (handed out by its ``compiled_*`` methods)
and the result written into output arrays (docs/compiled_kernels.md, "Plant
kernels"). The arithmetic is the numpy method's, in the same order (the products with
the 0/1 matrix ``T`` of the absolute coordinates written out as the sums they are):
results are bit-identical except where numba's libm ``sin``/``cos`` differ from
numpy's by an ulp (≈ 1e-16 relative).

Shapes: ``qpos, qvel`` ``(3,)`` (cart, hinge 1, relative hinge 2), ``x`` ``(6,)``.
"""

from __future__ import annotations

import math

import numpy as np

from ..fuzzy.kernels import njit


@njit
def observe(qpos, qvel, x):
    """The paper's state ``(x1, ..., x6)`` (absolute pole angles) into ``x`` (``(6,)``)."""
    x[0], x[1] = qpos[1], qvel[1]
    x[2], x[3] = qpos[1] + qpos[2], qvel[1] + qvel[2]
    x[4], x[5] = qpos[0], qvel[0]


@njit
def joint_state(x, qpos, qvel):
    """MuJoCo's ``(qpos, qvel)`` (``(3,)`` each, relative hinge 2) from the paper's state (inverse of observe)."""
    qpos[0], qpos[1], qpos[2] = x[4], x[0], x[2] - x[0]
    qvel[0], qvel[1], qvel[2] = x[5], x[1], x[3] - x[1]


@njit
def _absolute_mass_matrix(theta1, theta2, A, cart_mass, m1, m2, l1, l2, inertia1, inertia2):
    """M of ``q_abs = (theta1, theta2, x)`` into ``A`` (``(3, 3)``), as ``absolute_mass_matrix``."""
    m12 = m2 * l1 * l2 * math.cos(theta1 - theta2)
    m13 = (m1 + m2) * l1 * math.cos(theta1)
    m23 = m2 * l2 * math.cos(theta2)
    A[0, 0], A[0, 1], A[0, 2] = (m1 + m2) * l1 * l1 + inertia1, m12, m13
    A[1, 0], A[1, 1], A[1, 2] = m12, m2 * l2 * l2 + inertia2, m23
    A[2, 0], A[2, 1], A[2, 2] = m13, m23, m1 + m2 + cart_mass


@njit
def mass_matrix(qpos, M, cart_mass, m1, m2, l1, l2, inertia1, inertia2):
    """``M(q) = T^T M_abs T`` into ``M`` (``(3, 3)``), the products in numpy's order ``(T^T M_abs) T``."""
    A = np.empty((3, 3))
    _absolute_mass_matrix(qpos[1], qpos[1] + qpos[2], A, cart_mass, m1, m2, l1, l2, inertia1, inertia2)
    # Rows of T^T A: (A[2], A[0] + A[1], A[1]); then columns of (.) T: (B[:, 2], B[:, 0] + B[:, 1], B[:, 1]).
    for j in range(3):
        b0, b1, b2 = A[2, j], A[0, j] + A[1, j], A[1, j]
        A[0, j], A[1, j], A[2, j] = b0, b1, b2
    for i in range(3):
        M[i, 0], M[i, 1], M[i, 2] = A[i, 2], A[i, 0] + A[i, 1], A[i, 1]


@njit
def bias_force(qpos, qvel, bias, m1, m2, l1, l2, gravity):
    """MuJoCo's ``qfrc_bias = -T^T r`` into ``bias`` (``(3,)``), ``r`` as ``absolute_forces``."""
    theta1, theta2 = qpos[1], qpos[1] + qpos[2]
    rate1, rate2 = qvel[1], qvel[1] + qvel[2]
    g = gravity
    s12 = math.sin(theta1 - theta2)
    r1 = l1 * ((m1 + m2) * g * math.sin(theta1) - m2 * l2 * rate2 * rate2 * s12)
    r2 = m2 * l2 * (g * math.sin(theta2) + l1 * rate1 * rate1 * s12)
    r3 = (m1 + m2) * l1 * rate1 * rate1 * math.sin(theta1) + m2 * l2 * rate2 * rate2 * math.sin(theta2)
    bias[0], bias[1], bias[2] = -r3, -(r1 + r2), -r2


@njit
def actuator_force(u, tau, gear):
    """The cart force ``gear u`` into ``tau`` (``(3,)``)."""
    tau[0], tau[1], tau[2] = gear * u[0], 0.0, 0.0


@njit
def disturbance_to_qacc(d, qacc):
    """``(d1, d2, d3)`` (pole 1, pole 2, cart accelerations) into MuJoCo's ``qacc``: ``(d3, d1, d2 - d1)``."""
    qacc[0], qacc[1], qacc[2] = d[2], d[0], d[1] - d[0]


@njit
def control_affine(x, f, b, cart_mass, m1, m2, l1, l2, gravity, gear):
    """``(f, b)`` of paper 003 eq. (13) into ``f, b`` (``(3,)``), as ``DoublePendulumCart.control_affine``."""
    x1, x2, x3, x4 = x[0], x[1], x[2], x[3]
    mc, g = cart_mass, gravity
    s1, c1 = math.sin(x1), math.cos(x1)
    s21, c21 = math.sin(x3 - x1), math.cos(x3 - x1)
    a11 = 1 / m1 + s1 * s1 / mc
    a12 = -c21 / m1
    a22 = 1 / m1 + 1 / m2
    delta = a11 * a22 - a12 * a12
    r1 = l1 * x2 * x2 - g * c1
    r2 = l2 * x4 * x4
    A11 = (a22 * r1 - a12 * r2) / delta
    A12 = -a22 * s1 / (delta * mc)
    A21 = (a11 * r2 - a12 * r1) / delta
    A22 = a12 * s1 / (delta * mc)
    f[0] = A21 * s21 / (l1 * m1) + g * s1 / l1 - A11 * c1 * s1 / (l1 * mc)
    b1 = A22 * s21 / (l1 * m1) - c1 / (l1 * mc) - A12 * c1 * s1 / (l1 * mc)
    f[1] = -A11 * s21 / (l2 * m1)
    b2 = -A12 * s21 / (l2 * m1)
    f[2] = A11 * s1 / mc
    b3 = 1 / mc + A12 * s1 / mc
    b[0], b[1], b[2] = gear * b1, gear * b2, gear * b3
