"""Equations of motion of paper 004's three-module planar continuum robot.

docs/models/continuum3.md derives them; in the paper's coordinates
``q = (s1, s2, s3, theta1, theta2, theta3)`` (module lengths, then bending angles)
and paper 004's eq. (1)::

    D(q) q'' + C(q, q') q' + B q' + G(q) = F_coeff(q) u

``G`` holds gravity and the springs of the two sides of every module, ``B`` their
dampers (paper 004 folds ``B`` into its ``C``), ``u`` the six actuator forces, two
per module. Every function is batch-first: ``q``, ``q_dot`` are ``(..., 6)``;
parameters are floats (or arrays broadcasting against the batch).

The paper's printed ``D`` (eq. 3) and ``G`` (eq. 5) are kept as they are printed,
as :func:`printed_inertia_matrix` and :func:`printed_potential_gradient`, so that
tests can say where they differ from the chain's (docs page, "The printed
matrices").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import stack_last, unstack


@dataclass(frozen=True)
class Constants:
    """Per-module numbers, each a tuple of three (module 1 at the base), and the lever and gravity.

    ``k1, c1`` belong to side 1, of length ``s + (d/2) theta``; ``k2, c2`` to side 2,
    of length ``s - (d/2) theta``; ``rest`` is both sides' rest length.
    """

    masses: tuple
    inertias: tuple
    k1: tuple
    k2: tuple
    c1: tuple
    c2: tuple
    rest: tuple
    width: float
    gravity: float
    #: Rotational inertias of the slide links (MuJoCo needs them positive; about 1e-14), each
    #: turning with the bending of the modules below it.
    link_inertias: tuple = (0.0, 0.0, 0.0)


def _matrix(rows, like) -> np.ndarray:
    """``(..., 6, 6)`` from 36 entries broadcasting against ``like``; one state skips the broadcasting."""
    if np.ndim(like) == 0:
        return np.array(rows, dtype=float)
    return stack_last(*(entry for row in rows for entry in row)).reshape(np.shape(like) + (6, 6))


def _angles(q):
    s1, s2, s3, t1, t2, t3 = unstack(q)
    return s1, s2, s3, t1, t2, t3


def inertia_matrix(p: Constants, q) -> np.ndarray:
    """``D(q)``, ``(..., 6, 6)``, symmetric positive definite (docs page, "Inertia")."""
    _, s2, s3, t1, t2, _ = _angles(q)
    m1, m2, m3 = p.masses
    i1, i2, i3 = p.inertias
    m23 = m2 + m3
    c1, sn1, c12, sn12, c2, sn2 = np.cos(t1), np.sin(t1), np.cos(t1 + t2), np.sin(t1 + t2), np.cos(t2), np.sin(t2)
    zero = 0.0 * c1
    d14 = -m23 * s2 * sn1 - m3 * s3 * sn12
    d15 = -m3 * s3 * sn12
    d24 = -m3 * s3 * sn2
    d34 = m3 * s2 * sn2
    d44 = i1 + i2 + i3 + m2 * s2 * s2 + m3 * (s2 * s2 + s3 * s3 + 2 * s2 * s3 * c2)
    d45 = i2 + i3 + m3 * s3 * s3 + m3 * s2 * s3 * c2
    d55 = i2 + i3 + m3 * s3 * s3
    _, l2, l3 = p.link_inertias
    d44, d45, d55 = d44 + l2 + l3, d45 + l3, d55 + l3
    rows = (
        (m1 + m2 + m3 + zero, m23 * c1, m3 * c12, d14, d15, zero),
        (m23 * c1, m23 + zero, m3 * c2, d24, d24, zero),
        (m3 * c12, m3 * c2, m3 + zero, d34, zero, zero),
        (d14, d24, d34, d44, d45, i3 + zero),
        (d15, d24, zero, d45, d55, i3 + zero),
        (zero, zero, zero, i3 + zero, i3 + zero, i3 + zero),
    )
    return _matrix(rows, c1)


def coriolis_force(p: Constants, q, q_dot) -> np.ndarray:
    """``C(q, q') q'`` of the Christoffel symbols of ``D``, ``(..., 6)`` (docs page, "Coriolis")."""
    _, s2, s3, t1, t2, _ = _angles(q)
    _, v2, v3, w1, w2, _ = unstack(q_dot)
    _, m2, m3 = p.masses
    m23 = m2 + m3
    sn1, c1, sn12, c12, sn2, c2 = np.sin(t1), np.cos(t1), np.sin(t1 + t2), np.cos(t1 + t2), np.sin(t2), np.cos(t2)
    w12 = w1 + w2
    f1 = -2 * m23 * sn1 * w1 * v2 - 2 * m3 * sn12 * w12 * v3 - m23 * s2 * c1 * w1 * w1 - m3 * s3 * c12 * w12 * w12
    f2 = -2 * m3 * sn2 * w12 * v3 - m23 * s2 * w1 * w1 - m3 * s3 * c2 * w12 * w12
    f3 = m3 * (2 * sn2 * w1 * v2 - s2 * c2 * w1 * w1 - s3 * w12 * w12)
    f4 = (2 * w1 * v2 * (m23 * s2 + m3 * s3 * c2) + 2 * m3 * w12 * v3 * (s2 * c2 + s3)
          - m3 * s2 * s3 * sn2 * (2 * w1 * w2 + w2 * w2))
    f5 = m3 * s3 * (2 * c2 * w1 * v2 + 2 * w12 * v3 + s2 * sn2 * w1 * w1)
    return stack_last(f1, f2, f3, f4, f5, 0.0 * f5)


def gravity_force(p: Constants, q) -> np.ndarray:
    """The gravity part of ``G``: ``dV_gravity/dq``, ``(..., 6)``; gravity pulls along the base axis."""
    _, s2, s3, t1, t2, _ = _angles(q)
    m1, m2, m3 = p.masses
    g, m23 = p.gravity, m2 + m3
    sn12 = np.sin(t1 + t2)
    g4 = g * (m23 * s2 * np.sin(t1) + m3 * s3 * sn12)
    return stack_last(-(m1 + m2 + m3) * g + 0.0 * g4, -m23 * g * np.cos(t1), -m3 * g * np.cos(t1 + t2), g4,
                      g * m3 * s3 * sn12, 0.0 * g4)


def side_stretches(p: Constants, q) -> tuple[np.ndarray, np.ndarray]:
    """How far each module's two sides are from their rest length: ``(..., 3)`` each."""
    s, theta = np.asarray(q)[..., :3], np.asarray(q)[..., 3:]
    rest = np.asarray(p.rest)
    return s + p.width / 2 * theta - rest, s - p.width / 2 * theta - rest


def spring_force(p: Constants, q) -> np.ndarray:
    """The spring part of ``G``: ``dV_springs/dq``, ``(..., 6)``."""
    one, two = side_stretches(p, q)
    f1, f2 = np.asarray(p.k1) * one, np.asarray(p.k2) * two
    return np.concatenate([f1 + f2, p.width / 2 * (f1 - f2)], axis=-1)


def potential_gradient(p: Constants, q) -> np.ndarray:
    """``G(q)``, gravity and springs, ``(..., 6)``."""
    return gravity_force(p, q) + spring_force(p, q)


def damping_matrix(p: Constants) -> np.ndarray:
    """``B`` of the Rayleigh function of the sides' dampers, ``(6, 6)`` (constant)."""
    c1, c2, h = np.asarray(p.c1, dtype=float), np.asarray(p.c2, dtype=float), p.width / 2
    B = np.zeros((6, 6))
    for i in range(3):
        B[i, i] = c1[i] + c2[i]
        B[i, 3 + i] = B[3 + i, i] = h * (c1[i] - c2[i])
        B[3 + i, 3 + i] = h * h * (c1[i] + c2[i])
    return B


def input_matrix(p: Constants, q) -> np.ndarray:
    """``F_coeff(q)`` of paper 004's eq. (2), ``(..., 6, 6)``: generalized force per actuator force.

    Actuators ``2j-1, 2j`` push at module ``j``'s tip along the module's axis, ``d/2``
    to either side of it: a force ``u_{2j-1} + u_{2j}`` along the axis and a couple
    ``(d/2)(u_{2j-1} - u_{2j})``. Its determinant is ``d^3`` for every ``q`` (1 as printed).
    """
    _, s2, _, t1, t2, _ = _angles(q)
    h = p.width / 2
    c1, c12, c2, lever = np.cos(t1), np.cos(t1 + t2), np.cos(t2), s2 * np.sin(t2)
    one, zero = 1.0 + 0.0 * c1, 0.0 * c1
    rows = (
        (one, one, c1, c1, c12, c12),
        (zero, zero, one, one, c2, c2),
        (zero, zero, zero, zero, one, one),
        (h + zero, -h + zero, h + zero, -h + zero, h + lever, -h + lever),
        (zero, zero, h + zero, -h + zero, h + zero, -h + zero),
        (zero, zero, zero, zero, h + zero, -h + zero),
    )
    return _matrix(rows, c1)


# --- the matrices as paper 004 prints them (eqs. 3 and 5), typos included ------------------------
def printed_inertia_matrix(p: Constants, q) -> np.ndarray:
    """Paper 004's eq. (3) entry by entry as printed, ``(..., 6, 6)``.

    Row 3, column 4 is printed ``m3 s3 sin(theta2)`` (the chain has ``m3 s2 sin(theta2)``,
    and the printed row 4, column 3 has it): the printed ``D`` is not even symmetric.
    Row 5, column 4 carries a stray factor ``I`` in print, left out here.
    """
    _, s2, s3, t1, t2, _ = _angles(q)
    m1, m2, m3 = p.masses
    i1, i2, i3 = p.inertias
    c1, sn1, c12, sn12, c2, sn2 = np.cos(t1), np.sin(t1), np.cos(t1 + t2), np.sin(t1 + t2), np.cos(t2), np.sin(t2)
    z = 0.0 * c1
    r14 = -m2 * s2 * sn1 - m3 * s2 * sn1 - m3 * s3 * sn12
    r45 = i2 + m3 * s3 ** 2 + i3 + m3 * s3 * c2 * s2
    rows = (
        (m1 + m2 + m3 + z, m2 * c1 + m3 * c1, m3 * c12, r14, -m3 * s3 * sn12, z),
        (m2 * c1 + m3 * c1, m2 + m3 + z, m3 * c2, -m3 * s3 * sn2, -m3 * s3 * sn2, z),
        (m3 * c12, m3 * c2, m3 + z, m3 * s3 * sn2, z, z),
        (r14, -m3 * s3 * sn2, m3 * s2 * sn2, m2 * s2 ** 2 + i1 + i2 + i3 + m3 * s2 ** 2 + m3 * s3 ** 2
         + 2 * m3 * s3 * c2 * s2, r45, i3 + z),
        (-m3 * s3 * sn12, -m3 * s3 * sn2, z, r45, i2 + m3 * s3 ** 2 + i3 + z, i3 + z),
        (z, z, z, i3 + z, i3 + z, i3 + z),
    )
    return _matrix(rows, c1)


def printed_potential_gradient(p: Constants, q) -> np.ndarray:
    """Paper 004's eq. (5) term by term as printed, ``(..., 6)``."""
    s1, s2, s3, t1, t2, t3 = _angles(q)
    m1, m2, m3 = p.masses
    (k11, k12, k13), (k21, k22, k23), (s01, s02, s03) = p.k1, p.k2, p.rest
    g, h = p.gravity, p.width / 2
    a1, b1 = s1 + h * t1 - s01, s1 - h * t1 - s01
    a2, b2 = s2 + h * t2 - s02, s2 - h * t2 - s02
    a3, b3 = s3 + h * t3 - s03, s3 - h * t3 - s03
    return stack_last(
        -m1 * g - m2 * g + k11 * a1 + k21 * b1 - m3 * g,
        -m2 * g * np.cos(t1) + k12 * a2 + k22 * b2 - m3 * g * np.cos(t1),
        -m3 * g * np.cos(t1 + t2) + k13 * a3 + k23 * b3,
        m2 * s2 * g * np.sin(t1) + m3 * s3 * g * np.sin(t1 + t2) + m3 * s2 * g * np.sin(t1) + k11 * a1 * h
        + k21 * b1 * (-h),
        m3 * s3 * g * np.sin(t1 + t2) + k12 * a2 * h + k22 * b2 * (-h),
        k13 * a3 * h + k23 * b3 * (-h),
    )
