"""Compiled kernels of the cart-pole (docs/models/cartpole.md §2), one simulation per call.

Each function is the numba twin of a :class:`~fuzzy_sm.plants.cartpole.CartPole`
method, with the plant's constants as trailing arguments (handed out by its
``compiled_*`` methods) and the result written into an output array
(docs/compiled_kernels.md, "Plant kernels"). The arithmetic is the numpy
method's, in the same order: results are bit-identical except where numba's libm
``sin``/``cos`` differ from numpy's by an ulp (≈ 1e-16 relative).

Shapes: ``qpos, qvel`` ``(2,)`` (slider, hinge), ``x`` ``(4,)`` (the paper's state).
"""

from __future__ import annotations

import math

from ..fuzzy.kernels import njit


@njit
def observe(qpos, qvel, x):
    """The paper's state ``(theta, theta_dot, x, x_dot)`` into ``x`` (``(4,)``)."""
    x[0], x[1], x[2], x[3] = qpos[1], qvel[1], qpos[0], qvel[0]


@njit
def joint_state(x, qpos, qvel):
    """MuJoCo's ``(qpos, qvel)`` (``(2,)`` each) from the paper's state ``x``, the inverse of :func:`observe`."""
    qpos[0], qpos[1], qvel[0], qvel[1] = x[2], x[0], x[3], x[1]


@njit
def mass_matrix(qpos, M, total_mass, neg_pole_moment, hinge_inertia):
    """``M(q)`` into ``M`` (``(2, 2)``); ``neg_pole_moment = -m_p l``."""
    coupling = neg_pole_moment * math.cos(qpos[1])
    M[0, 0], M[0, 1], M[1, 0], M[1, 1] = total_mass, coupling, coupling, hinge_inertia


@njit
def bias_force(qpos, qvel, bias, pole_moment, gravity):
    """MuJoCo's ``qfrc_bias`` into ``bias`` (``(2,)``); ``pole_moment = m_p l``."""
    s = math.sin(qpos[1])
    bias[0] = pole_moment * s * qvel[1] ** 2
    bias[1] = -pole_moment * gravity * s


@njit
def actuator_force(u, tau, gear):
    """The slider force ``gear u`` into ``tau`` (``(2,)``)."""
    tau[0] = gear * u[0]
    tau[1] = 0.0


@njit
def disturbance_to_qacc(d, qacc):
    """``d = (d1, d2)`` (pole, cart accelerations) into MuJoCo's ``qacc`` order ``(x'', theta'')``."""
    qacc[0], qacc[1] = d[1], d[0]


@njit
def control_affine(x, f, b, total_mass, pole_mass, half_length, gravity, hinge_inertia, gear):
    """``(f, b)`` of paper 001 eq. (62) into ``f, b`` (``(2,)``, pole then cart), as ``CartPole.control_affine``."""
    angle, rate = x[0], x[1]
    s, c = math.sin(angle), math.cos(angle)
    rate2 = rate * rate
    mt, mp, l, g, jh = total_mass, pole_mass, half_length, gravity, hinge_inertia
    det = mt * jh - (mp * l * c) ** 2
    f[0] = (mt * mp * g * l * s - (mp * l) ** 2 * s * c * rate2) / det
    f[1] = (-jh * mp * l * s * rate2 + mp**2 * l**2 * g * s * c) / det
    b[0] = gear * mp * l * c / det
    b[1] = gear * jh / det
