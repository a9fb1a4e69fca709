"""Compiled kernels of the cart with an n-link pendulum (docs/models/families.md §4-§5), one simulation per call.

Each function is the numba twin of a
:class:`~fuzzy_sm.plants.families.cart_pendulum.CartPendulum` method, with the plant's
constants as trailing arguments (handed out by its ``compiled_*`` methods, in the order
of :data:`ARGUMENTS`) and the result written into output arrays (docs/compiled_kernels.md,
"Plant kernels"). The arithmetic is the numpy method's, in the same order: the
cumulative sums of the links' rotations from the first link on, the Jacobians
``J_k`` built from the tail of the chain, the mass matrix and bias forces summed link by
link, ``matvec``'s rows in numpy's summation order (:func:`~fuzzy_sm.plants.kernel_parts.row_dot`)
and the elimination of :func:`fuzzy_sm._arrays.solve_by_elimination` for ``(f, b)``.
Results are bit-identical except where numba's libm ``sin``/``cos`` differ from numpy's
by an ulp.

Shapes, with ``n`` links and ``m = n + 1`` degrees of freedom (the slide first): ``qpos,
qvel`` ``(m,)``, ``x`` ``(2 m,)`` (link angles and rates interleaved, then the cart's),
``M`` ``(m, m)``, ``bias``, ``tau``, ``qacc``, ``f``, ``b`` ``(m,)``.
"""

from __future__ import annotations

import math

import numpy as np

from ...fuzzy.kernels import njit
from ..kernel_parts import row_dot

#: Each kernel's constants, by the plant's attribute names (``CartPendulum.compiled_*`` hands them out).
ARGUMENTS = {
    "observe": ("qpos0", "signs", "convention", "upright"),
    "joint_state": ("qpos0", "signs", "convention", "upright"),
    "mass_matrix": ("qpos0", "signs", "com_offsets", "hinge_offsets", "masses", "inertias", "cart_mass",
                    "armature"),
    "bias_force": ("qpos0", "signs", "com_offsets", "hinge_offsets", "masses", "cart_mass", "gravity_vector"),
    "actuator_force": (),
    "disturbance_to_qacc": ("_joints_from_paper",),
    "control_affine": ("qpos0", "signs", "convention", "upright", "com_offsets", "hinge_offsets", "masses",
                       "inertias", "cart_mass", "armature", "gravity_vector", "damping", "stiffness",
                       "spring_reference", "_paper_from_joints"),
}


#: How many axes each constant has for one simulation (a merged sweep plant's carry one more).
NDIM = {"qpos0": 1, "signs": 1, "convention": 0, "upright": 1, "com_offsets": 2, "hinge_offsets": 2, "masses": 1,
        "inertias": 1, "cart_mass": 0, "armature": 1, "gravity_vector": 1, "damping": 1, "stiffness": 1,
        "spring_reference": 1, "_joints_from_paper": 2, "_paper_from_joints": 2}


def arguments(plant, kernel: str) -> tuple | None:
    """The constants of ``kernel`` for ``plant`` (floats and C-contiguous float64 arrays), or ``None`` for a merged
    sweep plant whose constants carry a batch axis (each run's own plant gives its simulation's)."""
    values = []
    for name in ARGUMENTS[kernel]:
        value = getattr(plant, name)
        if np.ndim(value) != NDIM[name]:
            return None
        values.append(float(value) if NDIM[name] == 0 else np.ascontiguousarray(value, dtype=float))
    return tuple(values)


@njit
def _cumulative(signs, values, offsets, out):
    """``out = cumsum(signs * (values[1:] - offsets[1:]))`` in numpy's order (``offsets`` None: no offset)."""
    total = 0.0
    for k in range(signs.shape[0]):
        term = signs[k] * (values[k + 1] - offsets[k + 1]) if offsets is not None else signs[k] * values[k + 1]
        total = term if k == 0 else total + term  # cumsum starts from the first term, not from 0.0
        out[k] = total


@njit
def observe(qpos, qvel, x, qpos0, signs, convention, upright):
    """The paper state (absolute link angles from the upright and rates, then the cart) into ``x``."""
    n = signs.shape[0]
    phi, rates = np.empty(n), np.empty(n)
    _cumulative(signs, qpos, qpos0, phi)
    _cumulative(signs, qvel, None, rates)
    for k in range(n):
        x[2 * k] = convention * (phi[k] - upright[k])
        x[2 * k + 1] = convention * rates[k]
    x[2 * n], x[2 * n + 1] = qpos[0], qvel[0]


@njit
def joint_state(x, qpos, qvel, qpos0, signs, convention, upright):
    """MuJoCo's ``(qpos, qvel)`` from the paper state ``x``, the inverse of :func:`observe`."""
    n = signs.shape[0]
    previous_phi = previous_rate = 0.0
    for k in range(n):
        phi = convention * x[2 * k] + upright[k]
        rate = convention * x[2 * k + 1]
        qpos[k + 1] = qpos0[k + 1] + signs[k] * (phi - previous_phi)
        qvel[k + 1] = signs[k] * (rate - previous_rate)
        previous_phi, previous_rate = phi, rate
    qpos[0], qvel[0] = x[2 * n], x[2 * n + 1]


@njit
def _kinematics(qpos, qpos0, signs, com_offsets, hinge_offsets):
    """``(J (n, 2, m), rotated_com (n, 2), rotated_hinge (n-1, 2))`` as ``CartPendulum._kinematics``."""
    n = signs.shape[0]
    phi = np.empty(n)
    _cumulative(signs, qpos, qpos0, phi)
    rotated_com, rotated_hinge = np.empty((n, 2)), np.empty((max(n - 1, 0), 2))
    for k in range(n):
        c, s = math.cos(phi[k]), math.sin(phi[k])
        rotated_com[k, 0] = c * com_offsets[k, 0] - s * com_offsets[k, 1]
        rotated_com[k, 1] = s * com_offsets[k, 0] + c * com_offsets[k, 1]
        if k < n - 1:
            rotated_hinge[k, 0] = c * hinge_offsets[k, 0] - s * hinge_offsets[k, 1]
            rotated_hinge[k, 1] = s * hinge_offsets[k, 0] + c * hinge_offsets[k, 1]
    J = np.zeros((n, 2, n + 1))
    for k in range(n):
        J[k, 0, 0] = 1.0
        tail0, tail1 = -rotated_com[k, 1], rotated_com[k, 0]  # perp: turned by +90 deg
        J[k, 0, k + 1], J[k, 1, k + 1] = signs[k] * tail0, signs[k] * tail1
        for i in range(k - 1, -1, -1):
            tail0, tail1 = tail0 + -rotated_hinge[i, 1], tail1 + rotated_hinge[i, 0]
            J[k, 0, i + 1], J[k, 1, i + 1] = signs[i] * tail0, signs[i] * tail1
    return J, rotated_com, rotated_hinge


@njit
def mass_matrix(qpos, M, qpos0, signs, com_offsets, hinge_offsets, masses, inertias, cart_mass, armature):
    """``M(q) = m_0 e e^T + sum_k (m_k J_k^T J_k + I_k j_k j_k^T) + diag(armature)`` into ``M``."""
    n, m = signs.shape[0], signs.shape[0] + 1
    J, _, _ = _kinematics(qpos, qpos0, signs, com_offsets, hinge_offsets)
    M[:, :] = 0.0
    for k in range(n):
        for i in range(m):
            for j in range(m):
                M[i, j] = M[i, j] + masses[k] * (J[k, 0, i] * J[k, 0, j] + J[k, 1, i] * J[k, 1, j])
    rotation = np.zeros(m)
    for k in range(n):  # j_k = d(phi_k)/dq = (0, s_1, ..., s_k, 0, ...)
        for j in range(n):
            rotation[j + 1] = signs[j] if j <= k else 0.0
        for i in range(m):
            for j in range(m):
                M[i, j] = M[i, j] + inertias[k] * (rotation[i] * rotation[j])
    M[0, 0] += cart_mass
    for i in range(m):
        for j in range(m):
            M[i, j] = M[i, j] + (armature[i] if i == j else 0.0)


@njit
def bias_force(qpos, qvel, bias, qpos0, signs, com_offsets, hinge_offsets, masses, cart_mass, gravity_vector):
    """``sum_k m_k J_k^T (a_k - g) - m_0 (g . e) e`` (MuJoCo's ``qfrc_bias``) into ``bias``."""
    n, m = signs.shape[0], signs.shape[0] + 1
    J, rotated_com, rotated_hinge = _kinematics(qpos, qpos0, signs, com_offsets, hinge_offsets)
    squared = np.empty(n)
    _cumulative(signs, qvel, None, squared)
    for k in range(n):
        squared[k] = squared[k] * squared[k]
    bias[:] = 0.0
    hinge0 = hinge1 = 0.0  # the centripetal terms of the hinges below link k, summed from the first
    for k in range(n):
        a0, a1 = -rotated_com[k, 0] * squared[k], -rotated_com[k, 1] * squared[k]
        if k > 0:
            term0, term1 = rotated_hinge[k - 1, 0] * squared[k - 1], rotated_hinge[k - 1, 1] * squared[k - 1]
            hinge0, hinge1 = (term0, term1) if k == 1 else (hinge0 + term0, hinge1 + term1)
            a0, a1 = a0 - hinge0, a1 - hinge1
        weighted0 = masses[k] * (a0 - gravity_vector[0])
        weighted1 = masses[k] * (a1 - gravity_vector[1])
        for j in range(m):
            bias[j] = bias[j] + J[k, 0, j] * weighted0 + J[k, 1, j] * weighted1
    bias[0] -= cart_mass * gravity_vector[0]


@njit
def actuator_force(u, tau):
    """The cart force ``u`` into ``tau``: ``u`` is the force, the loop writes ``ctrl = u / gear``."""
    tau[:] = 0.0
    tau[0] = u[0]


@njit
def disturbance_to_qacc(d, qacc, joints_from_paper):
    """``qacc = P^-1 d``: the paper's accelerations (links' absolute angles, then the cart) in MuJoCo's order."""
    m = qacc.shape[0]
    for i in range(m):
        qacc[i] = row_dot(joints_from_paper[i], d, m)


@njit
def solve_by_elimination(A, B, X):
    """``X = A^-1 B`` (``(m, m)``, ``(m, k)``, ``(m, k)``) as :func:`fuzzy_sm._arrays.solve_by_elimination`;
    overwrites ``A`` and ``B``."""
    m, columns = A.shape[0], B.shape[1]
    for k in range(m - 1):
        for i in range(k + 1, m):
            factor = A[i, k] / A[k, k]
            for j in range(k + 1, m):
                A[i, j] = A[i, j] - factor * A[k, j]
            for c in range(columns):
                B[i, c] = B[i, c] - factor * B[k, c]
    for i in range(m - 1, -1, -1):
        for c in range(columns):
            total = B[i, c]
            for j in range(i + 1, m):
                total = total - A[i, j] * X[j, c]
            X[i, c] = total / A[i, i]


@njit
def control_affine(x, f, b, qpos0, signs, convention, upright, com_offsets, hinge_offsets, masses, inertias,
                   cart_mass, armature, gravity_vector, damping, stiffness, spring_reference, paper_from_joints):
    """``(f, b)`` of ``x_{2i}' = f_i + b_i u`` (links, then the cart) into ``f, b``, as ``CartPendulum.control_affine``:
    ``M^-1 (qfrc_passive - bias)`` and ``M^-1 e_1`` mapped by ``P``."""
    m = signs.shape[0] + 1
    qpos, qvel = np.empty(m), np.empty(m)
    joint_state(x, qpos, qvel, qpos0, signs, convention, upright)
    M, bias = np.empty((m, m)), np.empty(m)
    mass_matrix(qpos, M, qpos0, signs, com_offsets, hinge_offsets, masses, inertias, cart_mass, armature)
    bias_force(qpos, qvel, bias, qpos0, signs, com_offsets, hinge_offsets, masses, cart_mass, gravity_vector)
    columns, solved = np.empty((m, 2)), np.empty((m, 2))
    for i in range(m):
        columns[i, 0] = (-(stiffness[i] * (qpos[i] - spring_reference[i])) - damping[i] * qvel[i]) - bias[i]
        columns[i, 1] = 1.0 if i == 0 else 0.0
    solve_by_elimination(M, columns, solved)
    free, inputs = np.ascontiguousarray(solved[:, 0]), np.ascontiguousarray(solved[:, 1])
    for i in range(m):
        f[i] = row_dot(paper_from_joints[i], free, m)
        b[i] = row_dot(paper_from_joints[i], inputs, m)
